//! The interpreter loop (DESIGN.md §1): executes a checked program statement by
//! statement. Per move and per step: the planned object motion (seed 003 §3.1) →
//! rolling contacts (Montana's equations, seed 003 §3.3) → the backend → projection
//! of every contact back onto the constraint through the fingers' inverse kinematics
//! → grasp forces (seed 003 §4–6) and their checks → stop conditions → one trace
//! record. Everything the run computed is streamed to the trace before an error is
//! returned.

use super::error::RunError;
use super::forces::{ForcePlan, ForceSolution};
use super::motion::PlannedMotion;
use super::report::{self, ExpectOutcome, MoveSummary, RunReport};
use super::trace::{FingerRecord, TraceRecord, TraceSink};
use super::world;
use crate::backend::fixtures::Fixtures;
use crate::backend::kinematic::{Environment, KinematicBackend};
use crate::backend::styx::{planar_pose, Disc, InternalForce, StyxBackend, StyxConfig};
use crate::backend::{Backend, FingerCommand, StepCommand};
use crate::contact::{
    contact_angle, rk4_rolling_step, Contact, ContactModel, ContactState, Finger, FingerMotion,
    FingerStep, TipConstraint, Trajectory,
};
use crate::control::stiffness::{env_wrench, EnvContact};
use crate::geometry::body::{Body, CONTACT_DISTANCE};
use crate::geometry::{Placed, Sphere, Surface, SurfaceKind};
use crate::grasp::{ContactLimits, TorqueLimit};
use crate::hand::jacobian::{point_jacobian_of, spatial_jacobian_of};
use crate::hand::{forward_kinematics, solve_ik, HandModel, IkError, IkOptions, IkTarget};
use crate::math::{Pose, Twist, Wrench};
use dexl_lang::program::{
    self, CompareOp, Condition, ContactMode, ExpectCheck, ForceSpec, Measured, MoveKind, Program,
    SensorTest, Span, Statement,
};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use std::rc::Rc;

/// Tolerance of the fingertip inverse kinematics (m): the contact invariant is 1e-9 m,
/// and the tip point error is at most the tip-centre error.
const IK_TOL: f64 = 1e-10;

/// The most steps one move may take (a 10⁷-step move is about 3 hours at 1 ms).
const MAX_STEPS_PER_MOVE: usize = 10_000_000;

/// Relative slack on cone, bound and torque checks (rounding of the solvers).
const CHECK_TOL: f64 = 1e-7;

/// How a run is configured beyond the script.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Backend chosen on the command line; overrides `use backend`.
    pub backend: Option<program::Backend>,
    /// Only establish grasps and execute moves, skipping reports and expectations:
    /// `dexl check`'s physical feasibility pass (reach, cones, bounds, torques over
    /// every step of every move).
    pub feasibility_only: bool,
}

/// One contact of the active grasp and its state.
struct GraspContact {
    name: String,
    finger: Option<usize>,
    /// Object patch index, when the contact lies on one.
    patch: Option<usize>,
    /// Fingertip surface in tip-frame coordinates (hemisphere with its pole on +x).
    tip: Option<Placed<SurfaceKind>>,
    tip_radius: f64,
    state: ContactState,
    mode: ContactMode,
    model: ContactModel,
    mu: f64,
    mu_torsion: f64,
    /// Contact point and inward normal in the object's script frame (fixed contacts).
    point: Vector3<f64>,
    normal_in: Vector3<f64>,
    /// World contact point on the object surface and on the fingertip (FK), outward normal.
    world_point: Vector3<f64>,
    tip_point: Vector3<f64>,
    world_normal: Vector3<f64>,
    tip_normal: Vector3<f64>,
    bounds: program::Bounds,
}

struct ActiveGrasp {
    index: usize,
    object: usize,
    /// Index of the grasp's hand in `Interpreter::hands` (None for analysis grasps).
    hand: Option<usize>,
    body: Body,
    /// Shared with the kinematic backend, so both use one query cache.
    fixtures: Rc<Fixtures>,
    contacts: Vec<GraspContact>,
    /// The last forces (object frame per contact) and their solution.
    forces: Option<ForceSolution>,
}

struct HandRuntime {
    model: HandModel,
    name: String,
    q: Vec<DVector<f64>>,
    qdot: Vec<DVector<f64>>,
}

/// Executes checked programs.
pub struct Interpreter<'p> {
    program: &'p Program,
    options: RunOptions,
    t: f64,
    poses: Vec<Pose>,
    loads: Vec<Wrench>,
    hands: Vec<Option<HandRuntime>>,
    grasp: Option<ActiveGrasp>,
    env_wrench: Wrench,
    moves_done: usize,
    steps: usize,
}

fn ik_error(e: IkError, span: Span) -> RunError {
    let (msg, help) = match &e {
        IkError::Unreachable { finger, distance_m } => (
            format!(
                "finger `{finger}` cannot reach its contact: the closest it gets is {:.3} mm away",
                distance_m * 1e3
            ),
            "move the object or the contact point into the finger's workspace",
        ),
        IkError::JointLimit { .. } => (
            e.to_string(),
            "the contact is reachable only past a joint limit: move the object or widen the limit",
        ),
        _ => (e.to_string(), "check the finger's kinematic chain"),
    };
    RunError::new("dexl::run::unreachable", msg, help).at(span)
}

/// World-frame gravity wrench of an object about its origin, in object coordinates.
fn gravity_wrench(obj: &program::Object, pose: &Pose, g: &Vector3<f64>) -> Wrench {
    let f = pose.rotation.inverse() * (g * obj.mass_kg);
    Wrench::force_at(f, &Vector3::from(obj.center_of_mass_m))
}

impl<'p> Interpreter<'p> {
    /// An interpreter for `program` with every body at its initial pose.
    pub fn new(program: &'p Program, options: RunOptions) -> Self {
        Self {
            program,
            options,
            t: 0.0,
            poses: program.objects.iter().map(|o| o.pose.to_pose()).collect(),
            loads: vec![Wrench::zero(); program.objects.len()],
            hands: program.hands.iter().map(|_| None).collect(),
            grasp: None,
            env_wrench: Wrench::zero(),
            moves_done: 0,
            steps: 0,
        }
    }

    /// The backend the run uses.
    pub fn backend(&self) -> program::Backend {
        self.options
            .backend
            .unwrap_or(self.program.settings.backend)
    }

    /// Runs every statement, streaming steps to `sink`. The report lists what was
    /// done; on failure it holds the error and everything before it.
    pub fn run(&mut self, sink: &mut dyn TraceSink) -> RunReport {
        let mut rep = RunReport {
            backend: match self.backend() {
                program::Backend::Kinematic => "kinematic",
                program::Backend::Rapier => "rapier",
                program::Backend::Styx => "styx",
            }
            .to_string(),
            ..Default::default()
        };
        if self.backend() == program::Backend::Rapier {
            rep.error = Some(RunError::new(
                "dexl::run::backend",
                format!("the {} backend is not available in this build", rep.backend),
                "run on the kinematic backend: `--backend kinematic` or `use backend kinematic`",
            ));
            return rep;
        }
        let mut deferred = Vec::new();
        for st in &self.program.statements {
            let r = match st {
                Statement::Grasp { grasp, span } => self.establish(*grasp, *span),
                Statement::Move(m) => self.run_move(m, sink).map(|s| {
                    rep.order.push(report::Entry::Move(rep.moves.len()));
                    rep.moves.push(s)
                }),
                Statement::Report(_) | Statement::Expect(_) if self.options.feasibility_only => {
                    Ok(())
                }
                Statement::Report(r) => self.report(r).map(|v| {
                    rep.order.push(report::Entry::Report(rep.reports.len()));
                    rep.reports.push(v)
                }),
                Statement::Expect(e) if e.at_end => {
                    deferred.push(e);
                    Ok(())
                }
                Statement::Expect(e) => self.expect(e).map(|o| {
                    rep.order.push(report::Entry::Expect(rep.expects.len()));
                    rep.expects.push(o)
                }),
                Statement::Load(l) => self.load(l),
            };
            let flushed = sink.flush();
            if let Err(e) = r {
                rep.error = Some(e.when(self.t));
                break;
            }
            if let Err(e) = flushed {
                rep.error = Some(RunError::new(
                    "dexl::run::trace",
                    format!("cannot write the trace: {e}"),
                    "check the trace file's folder and free space",
                ));
                break;
            }
        }
        if rep.error.is_none() {
            for e in deferred {
                match self.expect(e) {
                    Ok(o) => rep.expects.push(o),
                    Err(err) => {
                        rep.error = Some(err);
                        break;
                    }
                }
            }
        }
        rep.t_end_s = self.t;
        rep.steps = self.steps;
        rep.final_poses = self
            .program
            .objects
            .iter()
            .zip(&self.poses)
            .map(|(o, p)| report::BodyPose::new(&o.name, p))
            .collect();
        rep
    }

    fn object_index(&self, name: &str) -> Option<usize> {
        self.program.objects.iter().position(|o| o.name == name)
    }

    fn load(&mut self, l: &program::Load) -> Result<(), RunError> {
        let i = self
            .object_index(&l.object)
            .ok_or_else(|| unknown(&l.object, l.span))?;
        self.loads[i] = Wrench::new(
            Vector3::from(l.wrench.force_n),
            Vector3::from(l.wrench.moment_n_m),
        );
        Ok(())
    }

    fn hand_runtime(&mut self, name: &str, span: Span) -> Result<usize, RunError> {
        let hi = self
            .program
            .hands
            .iter()
            .position(|h| h.name == name)
            .ok_or_else(|| unknown(name, span))?;
        if self.hands[hi].is_none() {
            let ph = &self.program.hands[hi];
            let model = world::hand_model(ph)?;
            let q: Vec<DVector<f64>> = ph
                .fingers
                .iter()
                .map(|f| DVector::from_iterator(f.joints.len(), f.joints.iter().map(|j| j.home)))
                .collect();
            let qdot = q.iter().map(|q| DVector::zeros(q.len())).collect();
            self.hands[hi] = Some(HandRuntime {
                model,
                name: name.to_string(),
                q,
                qdot,
            });
        }
        Ok(hi)
    }

    /// Puts the fingers of a grasp on the object: contact coordinates on the object
    /// patch, inverse kinematics for each fingertip, contact coordinates on the tip.
    fn establish(&mut self, gi: usize, span: Span) -> Result<(), RunError> {
        let g = &self.program.grasps[gi];
        let oi = self
            .object_index(&g.object)
            .ok_or_else(|| unknown(&g.object, span))?;
        let obj = &self.program.objects[oi];
        let body = world::body(&obj.name, &obj.shape, obj.span)?;
        let fixtures = Rc::new(world::fixtures(self.program, body.clone())?);
        let hi = match &g.hand {
            Some(h) => Some(self.hand_runtime(h, g.span)?),
            None => None,
        };
        let pose = self.poses[oi];
        let mut contacts = Vec::with_capacity(g.contacts.len());
        for c in &g.contacts {
            let point = Vector3::from(c.point_m);
            let normal_in = Vector3::from(c.normal).normalize();
            let p_solid = body.offset.inverse_transform_point(&point.into()).coords;
            let patch = body
                .shape
                .closest_patch(&p_solid, 1e-9)
                .and_then(|(i, eta, d)| (d < 1e-7).then_some((i, eta)));
            let finger = match (&c.finger, hi) {
                (Some(f), Some(hi)) => {
                    let hr = self.hands[hi].as_ref().expect("hand runtime built above");
                    Some(hr.model.finger_index(f).map_err(|e| {
                        RunError::new(
                            "dexl::name::unknown",
                            e.to_string(),
                            "name a finger of the hand",
                        )
                        .at(c.span)
                    })?)
                }
                _ => None,
            };
            let tip_radius = match (finger, hi) {
                (Some(fi), Some(hi)) => {
                    self.hands[hi].as_ref().expect("built").model.fingers()[fi]
                        .tip
                        .radius
                }
                _ => 0.0,
            };
            // The fingertip as a ball in the contact kinematics: the latitude–longitude
            // chart of `geometry::Sphere` with its poles on the tip frame's z axis, the
            // last joint's axis, where a finger never touches (contacts lie in the
            // plane the finger bends in). The hemisphere's pole is +x, along the link.
            let tip = (tip_radius > 0.0)
                .then(|| {
                    Sphere::new(tip_radius).map(|h| Placed {
                        pose: Pose::identity(),
                        surface: SurfaceKind::Sphere(h),
                    })
                })
                .transpose()
                .map_err(|e| {
                    RunError::new(
                        "dexl::run::geometry",
                        e.to_string(),
                        "give the fingertip a positive radius",
                    )
                    .at(c.span)
                })?;
            let mode = if patch.is_none() || tip.is_none() || finger.is_none() {
                // Without a surface chart on both sides the contact cannot roll.
                if c.mode == ContactMode::Rolls {
                    ContactMode::Fixed
                } else {
                    c.mode
                }
            } else {
                c.mode
            };
            contacts.push(GraspContact {
                name: c.name.clone(),
                finger,
                patch: patch.map(|p| p.0),
                tip,
                tip_radius,
                state: ContactState {
                    eta_f: Default::default(),
                    eta_o: patch.map(|p| p.1).unwrap_or_default(),
                    psi: 0.0,
                },
                mode,
                model: match c.model {
                    program::ContactModelKind::P => ContactModel::P,
                    program::ContactModelKind::PF => ContactModel::PF,
                    program::ContactModelKind::SF => ContactModel::SF,
                },
                mu: c.mu,
                mu_torsion: c.mu_torsion_m,
                point,
                normal_in,
                world_point: pose.transform_point(&point.into()).coords,
                tip_point: pose.transform_point(&point.into()).coords,
                world_normal: pose.rotation * -normal_in,
                tip_normal: pose.rotation * normal_in,
                bounds: c.normal_force_n.unwrap_or(g.normal_force_n),
            });
        }
        let mut ag = ActiveGrasp {
            index: gi,
            object: oi,
            hand: hi,
            body,
            fixtures,
            contacts,
            forces: None,
        };
        if let Some(hi) = hi {
            let hr = self.hands[hi].as_mut().expect("built");
            project_fingers(&mut ag, hr, &pose, span, None)?;
        }
        self.grasp = Some(ag);
        Ok(())
    }

    /// The hand of the active grasp.
    fn active_hand(&self) -> Option<&HandRuntime> {
        self.hands[self.grasp.as_ref()?.hand?].as_ref()
    }

    /// Contacts of the active grasp in the object frame, for the grip matrix.
    fn contacts_obj(&self) -> Vec<Contact> {
        let Some(g) = &self.grasp else {
            return Vec::new();
        };
        g.contacts
            .iter()
            .map(|c| {
                let (p, n_in) = contact_in_object(g, c);
                let mut k = Contact::new(c.name.clone(), p, n_in, c.model, c.mu);
                k.mu_torsion = c.mu_torsion;
                k
            })
            .collect()
    }

    /// External wrench on the grasped object (object frame, about its origin):
    /// gravity, the persistent load, the move's load and the environment.
    fn external_wrench(&self, extra: Option<&program::WrenchSi>) -> Wrench {
        let Some(g) = &self.grasp else {
            return Wrench::zero();
        };
        let obj = &self.program.objects[g.object];
        let pose = &self.poses[g.object];
        let grav = Vector3::from(self.program.settings.gravity_m_s2);
        let mut w = gravity_wrench(obj, pose, &grav) + self.loads[g.object];
        if let Some(l) = extra {
            w = w + Wrench::new(Vector3::from(l.force_n), Vector3::from(l.moment_n_m));
        }
        let rinv = pose.rotation.inverse();
        w + Wrench::new(rinv * self.env_wrench.force, rinv * self.env_wrench.moment)
    }

    fn run_move(
        &mut self,
        m: &program::Move,
        sink: &mut dyn TraceSink,
    ) -> Result<MoveSummary, RunError> {
        if self.grasp.as_ref().map(|g| g.index) != Some(m.grasp) {
            self.establish(m.grasp, m.span)?;
        }
        let oi = self.grasp.as_ref().expect("established above").object;
        let start = self.poses[oi];
        let motion = PlannedMotion::new(&m.motion, &m.timing, m.profile, &start, m.span)?;
        let dt = self.program.settings.timestep_s;
        let stiffness = m.stiffness.as_ref().map(|s| {
            // Rows/columns (x, y, z, rx, ry, rz) in world axes about the object origin.
            Matrix6::from_fn(|i, j| s.matrix[i][j])
        });
        let spec = m.force.clone().unwrap_or(ForceSpec::MinNormal);
        let contacts = self.contacts_obj();
        let bounds = self.program.grasps[m.grasp].normal_force_n;
        let w0 = self.external_wrench(m.load.as_ref());
        let mut plan = ForcePlan::new(
            &spec,
            &contacts,
            &w0,
            &bounds,
            &self.program.force_areas,
            m.span,
        )?;
        let env = Rc::clone(&self.grasp.as_ref().expect("established").fixtures);
        let mut backend: Box<dyn Backend> = match self.backend() {
            program::Backend::Styx => Box::new(self.styx_backend(m, &start)?),
            _ => Box::new(KinematicBackend::new(env)),
        };
        let dynamic = backend.name() == "styx";
        let has_timeout = m.until.as_ref().and_then(timeout_of);
        let watches_slip = m.until.as_ref().is_some_and(has_slip);
        let mut summary = MoveSummary::new(self.moves_done, m, self.t, motion.duration());
        let t0 = self.t;
        let steps_f = (motion.duration() / dt).ceil().max(1.0);
        if steps_f > MAX_STEPS_PER_MOVE as f64 {
            return Err(RunError::new(
                "dexl::run::too_long",
                format!(
                    "this move would take {:.3e} steps of {} s ({:.3e} s)",
                    steps_f,
                    dt,
                    motion.duration()
                ),
                format!("a move may take at most {MAX_STEPS_PER_MOVE} steps: shorten it or raise the timestep"),
            )
            .at(m.span));
        }
        let n_steps = steps_f as usize;
        let mut t_prev = 0.0;
        let mut stop: Option<String> = None;
        let mut steps_out =
            vec![FingerStep::default(); self.grasp.as_ref().map_or(0, |g| g.contacts.len())];
        for k in 1..=n_steps {
            let mut tl = (k as f64 * dt).min(motion.duration());
            if let (Some(c), None, false) = (&m.until, &stiffness, dynamic) {
                // A rigid guarded move stops where its condition first holds, not at
                // the end of the step that crossed it: bisect the step on the plan.
                if self.probe(&motion, t0, tl, c)? {
                    let (mut lo, mut hi) = (t_prev, tl);
                    // 24 halvings resolve the stop time to dt·6e-8 (60 ps at 1 ms).
                    for _ in 0..24 {
                        let mid = 0.5 * (lo + hi);
                        if self.probe(&motion, t0, mid, c)? {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    tl = hi;
                }
            }
            let h = tl - t_prev;
            self.roll_contacts(&motion, t_prev, h, &mut steps_out, m.span)?;
            let (planned, twist) = motion.at(tl);
            let cmds = self.finger_commands();
            let meas = backend
                .step(&StepCommand {
                    t: t0 + tl,
                    dt: h,
                    object_pose: planned,
                    object_twist: twist,
                    stiffness: stiffness.as_ref(),
                    fingers: &cmds,
                })
                .map_err(|e| {
                    RunError::new("dexl::run::backend", e.to_string(), "reduce the timestep")
                        .at(m.span)
                })?;
            self.poses[oi] = meas.object_pose;
            self.env_wrench = meas.env_wrench;
            let measured_slip = meas
                .fingers
                .iter()
                .zip(&self.grasp.as_ref().expect("established").contacts)
                .find(|(f, _)| f.slipping)
                .map(|(_, c)| c.name.clone());
            self.t = t0 + tl;
            self.steps += 1;
            summary.steps += 1;
            summary.max_env_force_n = summary.max_env_force_n.max(meas.env_wrench.force.norm());
            // Fingers follow the object as it is, not as planned.
            {
                let pose = self.poses[oi];
                let g = self.grasp.as_mut().expect("established");
                match g.hand.and_then(|hi| self.hands[hi].as_mut()) {
                    Some(hr) => project_fingers(g, hr, &pose, m.span, Some(h))?,
                    None => update_fixed(g, &pose),
                }
            }
            // Forces for the load as measured.
            let contacts = self.contacts_obj();
            let w = self.external_wrench(m.load.as_ref());
            let limits = self.contact_limits(&contacts, m.span)?;
            let mut sol = plan
                .solve(&contacts, &w, &bounds, &limits, m.span)
                .map_err(|e| e.when(self.t))?;
            let planned_once = matches!(
                spec,
                ForceSpec::Stable { .. }
                    | ForceSpec::Secure { .. }
                    | ForceSpec::OptimalOver { .. }
                    | ForceSpec::Barkat { .. }
            );
            if planned_once && sol.margin.iter().any(|mg| *mg < 0.0) {
                // The planned internal forces no longer hold the object here: re-plan.
                plan = ForcePlan::new(
                    &spec,
                    &contacts,
                    &w,
                    &bounds,
                    &self.program.force_areas,
                    m.span,
                )
                .map_err(|e| e.when(self.t))?;
                sol = plan
                    .solve(&contacts, &w, &bounds, &limits, m.span)
                    .map_err(|e| e.when(self.t))?;
            }
            let slip = self.check_forces(&sol, &limits, m.span, watches_slip)?;
            if let Some((name, margin)) = sol
                .margin
                .iter()
                .enumerate()
                .map(|(i, mg)| (contacts[i].name.clone(), *mg))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            {
                if summary.worst_margin_n.is_none_or(|w| margin < w) {
                    summary.worst_margin_n = Some(margin);
                    summary.worst_margin_contact = Some(name);
                }
            }
            self.grasp.as_mut().expect("established").forces = Some(sol);
            let record = self.trace_record(self.moves_done, m.load.as_ref());
            sink.record(&record).map_err(|e| {
                RunError::new(
                    "dexl::run::trace",
                    format!("cannot write the trace: {e}"),
                    "check the trace file",
                )
            })?;
            if let Some(s) = slip {
                stop = Some(s);
                break;
            }
            if let Some(name) = measured_slip.filter(|_| watches_slip) {
                stop = Some(format!("slip({name})"));
                break;
            }
            if let Some(c) = &m.until {
                if let Some(why) = self.condition(c, self.t - t0)? {
                    stop = Some(why);
                    break;
                }
            }
            t_prev = tl;
        }
        summary.end_s = self.t;
        self.moves_done += 1;
        let reason = match (stop, m.kind, has_timeout) {
            (Some(s), _, _) => s,
            (None, MoveKind::Guarded, Some(to)) => {
                format!("timeout {to:.3} s: the motion ended without the condition")
            }
            (None, MoveKind::Guarded, None) => {
                return Err(RunError::new(
                    "dexl::run::guard_not_met",
                    format!(
                        "the guarded move ended after {:.3} s without its condition holding",
                        motion.duration()
                    ),
                    "lengthen the motion, check the condition, or add `or timeout T` to accept it",
                )
                .at(m.span)
                .when(self.t));
            }
            (None, _, _) => "completed".to_string(),
        };
        summary.stop = reason;
        summary.final_position_m = self.poses[oi].translation.vector.into();
        Ok(summary)
    }

    /// The Styx backend for move `m` (seed 001 §4): the grasped object as a disc of its
    /// radius and mass, the contacts' friction, the move's internal force as the
    /// squeeze (or the adaptive choice of §3.6), Murray's computed-torque controller.
    fn styx_backend(&self, m: &program::Move, start: &Pose) -> Result<StyxBackend, RunError> {
        let g = self.grasp.as_ref().expect("established");
        let obj = &self.program.objects[g.object];
        let radius =
            match obj.shape {
                program::Shape::Cylinder { radius_m, .. } | program::Shape::Sphere { radius_m } => {
                    radius_m
                }
                _ => return Err(RunError::new(
                    "dexl::run::backend",
                    format!(
                        "the Styx backend holds discs; `{}` is not a cylinder or sphere",
                        obj.name
                    ),
                    "grasp a cylinder (a disc in the Styx plane) or run on the kinematic backend",
                )
                .at(m.span)),
            };
        let mut cfg = StyxConfig {
            object: Disc::uniform(radius, obj.mass_kg),
            model_radius: radius,
            mu: g
                .contacts
                .iter()
                .map(|c| c.mu)
                .fold(f64::INFINITY, f64::min),
            initial: planar_pose(start),
            ..StyxConfig::default()
        };
        if let Some(ForceSpec::Internal { lambda_n }) = &m.force {
            if let Some(&s) = lambda_n.first() {
                cfg.internal = InternalForce::Constant { force: s };
            }
        }
        StyxBackend::new(cfg).map_err(|e| {
            RunError::new(
                "dexl::run::backend",
                format!("Styx: {e}"),
                "check the object and the grasp",
            )
            .at(m.span)
        })
    }

    /// Whether condition `c` would hold with the object at its planned pose at move
    /// time `tl` (the environment measured there, the forces of the last step).
    fn probe(
        &mut self,
        motion: &PlannedMotion,
        t0: f64,
        tl: f64,
        c: &Condition,
    ) -> Result<bool, RunError> {
        let Some(g) = &self.grasp else {
            return Ok(false);
        };
        let oi = g.object;
        let pose = motion.pose(tl);
        let plain: Vec<EnvContact> = g
            .fixtures
            .contacts(&pose)
            .into_iter()
            .map(|(_, c)| c)
            .collect();
        let env = env_wrench(&plain, &pose.translation.vector);
        let saved = (self.poses[oi], self.env_wrench, self.t);
        self.poses[oi] = pose;
        self.env_wrench = env;
        self.t = t0 + tl;
        let r = self.condition(c, tl);
        (self.poses[oi], self.env_wrench, self.t) = saved;
        Ok(r?.is_some())
    }

    /// Advances the rolling contacts of the active grasp by Montana's equations.
    fn roll_contacts(
        &mut self,
        motion: &PlannedMotion,
        t: f64,
        h: f64,
        out: &mut [FingerStep],
        span: Span,
    ) -> Result<(), RunError> {
        let Some(hi) = self.grasp.as_ref().and_then(|g| g.hand) else {
            return Ok(());
        };
        let hr = self.hands[hi]
            .as_ref()
            .expect("hand runtime of the active grasp");
        let g = self.grasp.as_mut().expect("checked above");
        let offset = g.body.offset;
        let traj = |t: f64| {
            let (p, tw) = motion.at(t);
            let ps = p * offset;
            let r = ps.translation.vector - p.translation.vector;
            (ps, Twist::new(tw.linear + tw.angular.cross(&r), tw.angular))
        };
        let mut idx = Vec::new();
        let mut fingers = Vec::new();
        let mut states = Vec::new();
        for (i, c) in g.contacts.iter().enumerate() {
            if c.mode != ContactMode::Rolls {
                continue;
            }
            let (Some(fi), Some(pi), Some(tip)) = (c.finger, c.patch, c.tip.as_ref()) else {
                continue;
            };
            let fm = &hr.model.fingers()[fi];
            let q = &hr.q[fi];
            let kin = forward_kinematics(fm, q).map_err(|e| {
                RunError::new("dexl::run::hand", e.to_string(), "check the hand").at(span)
            })?;
            let js = spatial_jacobian_of(fm, &kin);
            let jv = point_jacobian_of(fm, &kin, &Vector3::zeros());
            let jw = js.rows(3, 3).into_owned();
            let w_tip = jw.clone() * &hr.qdot[fi];
            let w_tip = Vector3::new(w_tip[0], w_tip[1], w_tip[2]);
            let constraint = if fm.dof() == 3 {
                let jv3 = Matrix3::from_iterator(jv.iter().copied());
                let jw3 = Matrix3::from_iterator(jw.iter().copied());
                match jv3.try_inverse() {
                    Some(inv) => TipConstraint::Coupled(jw3 * inv),
                    None => TipConstraint::Angular(w_tip),
                }
            } else {
                TipConstraint::Angular(w_tip)
            };
            idx.push(i);
            fingers.push(Finger {
                tip: tip as &dyn Surface,
                object: &g.body.shape.patches()[pi].surface as &dyn Surface,
                motion: FingerMotion::rolling(constraint),
            });
            states.push(c.state);
        }
        if fingers.is_empty() {
            return Ok(());
        }
        let out = &mut out[..fingers.len()];
        rk4_rolling_step(&fingers, &mut states, &traj, t, h, out).map_err(|e| {
            let who = e
                .finger()
                .and_then(|k| idx.get(k))
                .map_or("a", |&i| g.contacts[i].name.as_str());
            RunError::new(
                "dexl::contact::rolling",
                format!("rolling contact `{who}`: {e}"),
                "the contact rolled off its surface patch: shorten the motion or move the contact",
            )
            .at(span)
        })?;
        drop(fingers);
        for (k, i) in idx.into_iter().enumerate() {
            g.contacts[i].state = states[k];
        }
        Ok(())
    }

    /// Normal bounds and joint torque limits of each contact of the active grasp:
    /// `τ = J_pᵀ R f` maps a contact's force components (contact frame) to its
    /// finger's joint torques, J_p the point Jacobian at the contact.
    fn contact_limits(
        &self,
        contacts: &[Contact],
        span: Span,
    ) -> Result<Vec<ContactLimits>, RunError> {
        let g = self.grasp.as_ref().expect("active grasp");
        let pose = self.poses[g.object];
        let hand = self.active_hand();
        g.contacts
            .iter()
            .zip(contacts)
            .map(|(c, k)| {
                let mut l = ContactLimits {
                    f_min: c.bounds.min,
                    f_max: c.bounds.max,
                    torque: None,
                };
                if let (Some(hr), Some(fi)) = (hand, c.finger) {
                    let fm = &hr.model.fingers()[fi];
                    let lim = fm.effort_limits();
                    if lim.iter().any(|x| x.is_finite()) {
                        let kin = forward_kinematics(fm, &hr.q[fi]).map_err(|e| {
                            RunError::new("dexl::run::hand", e.to_string(), "check the hand")
                                .at(span)
                        })?;
                        let p_tip = kin.tip.inverse_transform_point(&c.tip_point.into()).coords;
                        let jp = point_jacobian_of(fm, &kin, &p_tip);
                        let r = (pose.rotation * k.frame.rotation)
                            .to_rotation_matrix()
                            .into_inner();
                        let jr = jp.transpose() * r;
                        let mut jt = DMatrix::zeros(fm.dof(), k.model.dof());
                        match k.model {
                            ContactModel::P => jt.set_column(0, &jr.column(2)),
                            _ => jt.view_mut((0, 0), (fm.dof(), 3)).copy_from(&jr),
                        }
                        let tau_max = DVector::from_iterator(
                            lim.len(),
                            lim.iter().map(|x| if x.is_finite() { *x } else { 1e12 }),
                        );
                        l.torque = Some(TorqueLimit { jt, tau_max });
                    }
                }
                Ok(l)
            })
            .collect()
    }

    fn finger_commands(&self) -> Vec<FingerCommand> {
        let Some(g) = &self.grasp else {
            return Vec::new();
        };
        g.contacts
            .iter()
            .enumerate()
            .map(|(i, c)| FingerCommand {
                force: g
                    .forces
                    .as_ref()
                    .map(|f| self.poses[g.object].rotation * f.forces[i])
                    .unwrap_or_default(),
                point: c.world_point,
                ..Default::default()
            })
            .collect()
    }

    /// Cone, normal-bound and torque checks of a solution. Returns the stop reason
    /// when a contact slips and the move watches for slip.
    fn check_forces(
        &self,
        sol: &ForceSolution,
        limits: &[ContactLimits],
        span: Span,
        watches_slip: bool,
    ) -> Result<Option<String>, RunError> {
        let g = self.grasp.as_ref().expect("active grasp");
        let scale = sol.normal.iter().fold(1e-3_f64, |a, b| a.max(b.abs()));
        for (i, c) in g.contacts.iter().enumerate() {
            let m = sol.margin[i];
            if m < -CHECK_TOL * scale {
                if watches_slip {
                    return Ok(Some(format!("slip({})", c.name)));
                }
                return Err(RunError::new(
                    "dexl::grasp::cone",
                    format!(
                        "`{}`'s force is {:.4} N outside its friction cone (tangential {:.4} N, μ·normal {:.4} N)",
                        c.name,
                        -m,
                        sol.tangential[i],
                        c.mu * sol.normal[i]
                    ),
                    "raise the internal forces, add friction, or choose `min_normal` / `max_margin`",
                )
                .at(span));
            }
            if c.model == ContactModel::SF {
                // The soft finger's torsional friction: |m_n| ≤ μ_torsion · f_n.
                let m_n = sol.moments[i].norm();
                let limit = c.mu_torsion * sol.normal[i];
                if m_n > limit.max(0.0) * (1.0 + CHECK_TOL) + CHECK_TOL * scale * c.mu_torsion {
                    if watches_slip {
                        return Ok(Some(format!("slip({})", c.name)));
                    }
                    return Err(RunError::new(
                        "dexl::grasp::cone",
                        format!(
                            "`{}`'s torsional moment {:.4} N·mm is {:.4} N·mm over its torsional friction limit (μ_torsion·normal {:.4} N·mm)",
                            c.name,
                            m_n * 1e3,
                            (m_n - limit) * 1e3,
                            limit * 1e3
                        ),
                        "raise the internal forces or mu_torsion, or choose `min_normal` / `max_margin`",
                    )
                    .at(span));
                }
            }
            let n = sol.normal[i];
            let b = c.bounds;
            if n > b.max * (1.0 + CHECK_TOL) || n < b.min - CHECK_TOL * scale {
                let (by, which) = if n > b.max {
                    (n - b.max, "above its upper")
                } else {
                    (b.min - n, "below its lower")
                };
                return Err(RunError::new(
                    "dexl::grasp::normal_bound",
                    format!(
                        "`{}`'s normal force {n:.4} N is {by:.4} N {which} bound",
                        c.name
                    ),
                    "change the normal force bounds of the grasp or the internal forces",
                )
                .at(span));
            }
        }
        // Joint torques τ = J_pᵀ R f_i with the maps `contact_limits` built this step.
        let mut k = 0;
        for (c, l) in g.contacts.iter().zip(limits) {
            let dof = c.model.dof();
            let fi = sol.f.rows(k, dof);
            k += dof;
            let Some(tl) = &l.torque else { continue };
            let tau = &tl.jt * fi;
            for (j, (t, lim)) in tau.iter().zip(tl.tau_max.iter()).enumerate() {
                if t.abs() > lim * (1.0 + CHECK_TOL) {
                    return Err(RunError::new(
                        "dexl::grasp::torque_limit",
                        format!(
                            "finger `{}` joint {} needs {:.4} N·m, {:.0}% over its limit of {lim:.4} N·m",
                            c.name,
                            j + 1,
                            t.abs(),
                            (t.abs() / lim - 1.0) * 100.0
                        ),
                        "lower the internal forces or move the contacts so the fingers work with better leverage",
                    )
                    .at(span));
                }
            }
        }
        Ok(None)
    }

    fn trace_record(&self, step_move: usize, load: Option<&program::WrenchSi>) -> TraceRecord {
        let g = self.grasp.as_ref();
        let pose = g
            .map(|g| self.poses[g.object])
            .unwrap_or_else(Pose::identity);
        // The external wrench in world axes about the object origin.
        let w = self.external_wrench(load);
        let ext = Wrench::new(pose.rotation * w.force, pose.rotation * w.moment);
        let q = pose.rotation.quaternion();
        let hand = self.active_hand();
        let fingers = g
            .map(|g| {
                g.contacts
                    .iter()
                    .enumerate()
                    .map(|(i, c)| FingerRecord {
                        name: c.name.clone(),
                        q: match (hand, c.finger) {
                            (Some(h), Some(fi)) => h.q[fi].iter().copied().collect(),
                            _ => Vec::new(),
                        },
                        tip_point: c.tip_point.into(),
                        object_point: c.world_point.into(),
                        normal: c.world_normal.into(),
                        tip_normal: c.tip_normal.into(),
                        force: g
                            .forces
                            .as_ref()
                            .map(|f| (pose.rotation * f.forces[i]).into())
                            .unwrap_or([0.0; 3]),
                        moment: g
                            .forces
                            .as_ref()
                            .map(|f| (pose.rotation * f.moments[i]).into())
                            .unwrap_or([0.0; 3]),
                        mu: c.mu,
                        eta_finger: [c.state.eta_f.x, c.state.eta_f.y],
                        eta_object: [c.state.eta_o.x, c.state.eta_o.y],
                        psi: c.state.psi,
                        mode: match c.mode {
                            ContactMode::Rolls => "rolling",
                            ContactMode::Slips => "slipping",
                            ContactMode::Fixed => "fixed",
                        },
                        margin: g.forces.as_ref().map_or(0.0, |f| f.margin[i]),
                    })
                    .collect()
            })
            .unwrap_or_default();
        TraceRecord {
            t: self.t,
            step_move,
            position: pose.translation.vector.into(),
            quaternion: [q.w, q.i, q.j, q.k],
            env_force: self.env_wrench.force.into(),
            external_force: ext.force.into(),
            external_moment: ext.moment.into(),
            fingers,
        }
    }

    /// The body (object or fixture) with this name and its pose. Bodies of the active
    /// grasp's world are reused (building a plate's collider takes milliseconds).
    fn body_of(&self, name: &str, span: Span) -> Result<(Body, Pose), RunError> {
        if let Some(g) = &self.grasp {
            if self.program.objects[g.object].name == name {
                return Ok((g.body.clone(), self.poses[g.object]));
            }
            if let Some(f) = g.fixtures.fixture(name) {
                return Ok((f.body.clone(), f.pose));
            }
        }
        if let Some(i) = self.object_index(name) {
            let o = &self.program.objects[i];
            return Ok((world::body(&o.name, &o.shape, o.span)?, self.poses[i]));
        }
        if let Some(f) = self.program.fixtures.iter().find(|f| f.name == name) {
            return Ok((world::body(&f.name, &f.shape, f.span)?, f.pose.to_pose()));
        }
        Err(unknown(name, span))
    }

    /// The value of a measured quantity now (SI).
    fn measure(&mut self, q: &Measured, span: Span) -> Result<f64, RunError> {
        use program::{Axis, FingerForcePart, WrenchComponent as C};
        Ok(match q {
            Measured::ObjectWrench { component } => {
                let w = self.env_wrench;
                match component {
                    C::Fx => w.force.x,
                    C::Fy => w.force.y,
                    C::Fz => w.force.z,
                    C::Mx => w.moment.x,
                    C::My => w.moment.y,
                    C::Mz => w.moment.z,
                }
            }
            Measured::FingerForce { finger, part } => {
                let g = self.grasp.as_ref().ok_or_else(|| no_grasp(span))?;
                // The active grasp's contacts are in the program grasp's order.
                let i = self.program.grasps[g.index]
                    .contacts
                    .iter()
                    .position(|pc| &pc.name == finger || pc.finger.as_deref() == Some(finger))
                    .ok_or_else(|| unknown(finger, span))?;
                let Some(f) = &g.forces else { return Ok(0.0) };
                match part {
                    FingerForcePart::Normal => f.normal[i],
                    FingerForcePart::Tangential => f.tangential[i],
                    FingerForcePart::Magnitude => f.forces[i].norm(),
                }
            }
            Measured::JointValue { finger, joint } => {
                let ph = self
                    .program
                    .hands
                    .iter()
                    .find(|h| h.finger(finger).is_some())
                    .ok_or_else(|| unknown(finger, span))?;
                let fi = ph
                    .fingers
                    .iter()
                    .position(|f| &f.name == finger)
                    .expect("found above");
                let ji = ph.fingers[fi]
                    .joints
                    .iter()
                    .position(|j| &j.name == joint)
                    .ok_or_else(|| unknown(joint, span))?;
                let name = ph.name.clone();
                let hi = self.hand_runtime(&name, span)?;
                self.hands[hi].as_ref().expect("built").q[fi][ji]
            }
            Measured::Distance { a, b } => {
                let (ba, pa) = self.body_of(a, span)?;
                let (bb, pb) = self.body_of(b, span)?;
                crate::geometry::body::distance(&ba, &pa, &bb, &pb)
                    .map_err(|e| world::distance_error(&ba, &bb, e).at(span))?
            }
            Measured::Depth { a, b } => {
                let (ba, pa) = self.body_of(a, span)?;
                let (bb, pb) = self.body_of(b, span)?;
                crate::geometry::body::depth(&ba, &pa, &bb, &pb)
            }
            Measured::Position { body, axis } => {
                let (_, p) = self.body_of(body, span)?;
                let v = p.translation.vector;
                match axis {
                    Axis::X => v.x,
                    Axis::Y => v.y,
                    Axis::Z => v.z,
                }
            }
        })
    }

    /// Evaluates a stop condition; `Some(reason)` when it holds.
    fn condition(&mut self, c: &Condition, elapsed: f64) -> Result<Option<String>, RunError> {
        Ok(match c {
            Condition::Or { terms, .. } => {
                for t in terms {
                    if let Some(r) = self.condition(t, elapsed)? {
                        return Ok(Some(r));
                    }
                }
                None
            }
            Condition::And { terms, .. } => {
                let mut rs = Vec::new();
                for t in terms {
                    match self.condition(t, elapsed)? {
                        Some(r) => rs.push(r),
                        None => return Ok(None),
                    }
                }
                Some(rs.join(" and "))
            }
            Condition::Atom(a) => match &a.test {
                SensorTest::Contact { a: x, b: y } => {
                    let fingers_touch = self.grasp.as_ref().is_some_and(|g| {
                        let obj = &self.program.objects[g.object].name;
                        g.contacts
                            .iter()
                            .any(|c| (&c.name == x && obj == y) || (&c.name == y && obj == x))
                    });
                    let fixture_touch = self.grasp.as_ref().and_then(|g| {
                        let obj = &self.program.objects[g.object].name;
                        let other = if obj == x {
                            y
                        } else if obj == y {
                            x
                        } else {
                            return None;
                        };
                        let i = g.fixtures.index(other)?;
                        Some(g.fixtures.touches(i, &self.poses[g.object]).map_err(|e| {
                            world::distance_error(&g.body, &g.fixtures.fixtures[i].body, e)
                        }))
                    });
                    if fingers_touch {
                        Some(format!("contact({x}, {y})"))
                    } else if let Some(t) = fixture_touch {
                        t.map_err(|e| e.at(a.span))?
                            .then(|| format!("contact({x}, {y})"))
                    } else {
                        let d = self.measure(
                            &Measured::Distance {
                                a: x.clone(),
                                b: y.clone(),
                            },
                            a.span,
                        )?;
                        (d <= CONTACT_DISTANCE).then(|| format!("contact({x}, {y})"))
                    }
                }
                SensorTest::Compare {
                    quantity,
                    op,
                    value_si,
                } => {
                    let v = self.measure(quantity, a.span)?;
                    op.holds(v, *value_si).then(|| {
                        format!(
                            "{} {} {}",
                            report::measured_name(quantity),
                            op_str(*op),
                            report::si_in(self.program, *value_si, quantity)
                        )
                    })
                }
                SensorTest::Slip { .. } => None,
                SensorTest::Timeout { duration_s } => {
                    (elapsed >= *duration_s - 1e-12).then(|| format!("timeout {duration_s:.3} s"))
                }
            },
        })
    }

    fn expect(&mut self, e: &program::Expect) -> Result<ExpectOutcome, RunError> {
        let (passed, measured, text, shown) = match &e.check {
            ExpectCheck::Within {
                quantity,
                target_si,
                tolerance_si,
            } => {
                let v = self.measure(quantity, e.span)?;
                (
                    (v - target_si).abs() <= *tolerance_si,
                    Some(v),
                    format!(
                        "{} within {} of {}",
                        report::measured_name(quantity),
                        report::si_in(self.program, *tolerance_si, quantity),
                        report::si_in(self.program, *target_si, quantity)
                    ),
                    Some(report::si_in(self.program, v, quantity)),
                )
            }
            ExpectCheck::Compare {
                quantity,
                op,
                value_si,
            } => {
                let v = self.measure(quantity, e.span)?;
                (
                    op.holds(v, *value_si),
                    Some(v),
                    format!(
                        "{} {} {}",
                        report::measured_name(quantity),
                        op_str(*op),
                        report::si_in(self.program, *value_si, quantity)
                    ),
                    Some(report::si_in(self.program, v, quantity)),
                )
            }
            other => {
                let r = report::grasp_property(
                    self.program,
                    &self.contacts_obj(),
                    other,
                    &self.external_wrench(None),
                )
                .map_err(|err| err.at(e.span))?;
                (r.0, None, r.1, None)
            }
        };
        let outcome = ExpectOutcome {
            passed,
            check: text,
            measured,
            span: e.span,
        };
        if passed {
            Ok(outcome)
        } else {
            Err(RunError::new(
                "dexl::run::expect",
                format!(
                    "expectation failed: {}{}",
                    outcome.check,
                    shown
                        .map(|v| format!(" (measured {v})"))
                        .unwrap_or_default()
                ),
                "the run did not reach the state the script expects",
            )
            .at(e.span))
        }
    }

    fn report(&mut self, r: &program::Report) -> Result<serde_json::Value, RunError> {
        let contacts = self.contacts_obj();
        let w = self.external_wrench(None);
        // `report forces` after a move: the forces that move applied at its last step.
        if let (program::ReportKind::Forces { method: None }, Some(g)) = (&r.kind, &self.grasp) {
            if let Some(f) = &g.forces {
                return Ok(report::applied_forces_json(&contacts, f));
            }
        }
        report::report(self.program, r, &contacts, &w, &self.poses, self.hands_q())
            .map_err(|e| e.at(r.span))
    }

    fn hands_q(&self) -> Vec<report::FingerJoints> {
        self.hands
            .iter()
            .flatten()
            .flat_map(|h| {
                h.model
                    .fingers()
                    .iter()
                    .zip(&h.q)
                    .map(|(f, q)| report::FingerJoints {
                        hand: h.name.clone(),
                        name: f.name.clone(),
                        q: q.iter().copied().collect(),
                        prismatic: f
                            .joints
                            .iter()
                            .map(|j| j.kind == crate::hand::JointKind::Prismatic)
                            .collect(),
                    })
            })
            .collect()
    }
}

/// Contact point and inward normal of a contact in the object's script frame.
fn contact_in_object(g: &ActiveGrasp, c: &GraspContact) -> (Vector3<f64>, Vector3<f64>) {
    match c.patch {
        Some(pi) if c.mode == ContactMode::Rolls => {
            let s = &g.body.shape.patches()[pi].surface;
            match s.geometry(&c.state.eta_o) {
                Ok(geo) => (
                    (g.body.offset * nalgebra::Point3::from(geo.point)).coords,
                    -(g.body.offset.rotation * geo.normal()),
                ),
                Err(_) => (c.point, c.normal_in),
            }
        }
        _ => (c.point, c.normal_in),
    }
}

/// World points of contacts without fingers (analysis grasps).
fn update_fixed(g: &mut ActiveGrasp, pose: &Pose) {
    for c in &mut g.contacts {
        c.world_point = pose.transform_point(&c.point.into()).coords;
        c.tip_point = c.world_point;
        c.world_normal = pose.rotation * -c.normal_in;
        c.tip_normal = -c.world_normal;
    }
}

/// Places every fingertip on its object contact for the object at `pose`: the tip
/// centre one radius out along the outward normal (inverse kinematics), then the
/// contact coordinates on the tip and the contact angle from the finger's frames.
/// This is the projection onto the contact constraint after each rolling step;
/// `step` is the step length (None when the grasp is first established), from which
/// the joint velocities are updated.
fn project_fingers(
    g: &mut ActiveGrasp,
    hr: &mut HandRuntime,
    pose: &Pose,
    span: Span,
    step: Option<f64>,
) -> Result<(), RunError> {
    let opts = IkOptions {
        tolerance_m: IK_TOL,
        restarts: if step.is_none() { 8 } else { 2 },
        ..Default::default()
    };
    let solid_pose = pose * g.body.offset;
    for ci in 0..g.contacts.len() {
        let (p_obj, n_in) = contact_in_object(g, &g.contacts[ci]);
        let c = &mut g.contacts[ci];
        let p_w = pose.transform_point(&p_obj.into()).coords;
        let n_out = pose.rotation * -n_in;
        c.world_point = p_w;
        c.world_normal = n_out;
        let Some(fi) = c.finger else {
            c.tip_point = p_w;
            c.tip_normal = -n_out;
            continue;
        };
        let fm = &hr.model.fingers()[fi];
        let target = p_w + n_out * c.tip_radius;
        let sol = solve_ik(
            fm,
            &IkTarget::Position(target.into()),
            &Vector3::zeros(),
            &hr.q[fi],
            &opts,
        )
        .map_err(|e| ik_error(e, span))?;
        hr.qdot[fi] = match step {
            Some(h) if h > 0.0 => (&sol.q - &hr.q[fi]) / h,
            _ => DVector::zeros(sol.q.len()),
        };
        hr.q[fi] = sol.q;
        let kin = forward_kinematics(fm, &hr.q[fi]).map_err(|e| {
            RunError::new("dexl::run::hand", e.to_string(), "check the hand").at(span)
        })?;
        let centre = kin.tip.translation.vector;
        // The contact point of a spherical tip is one radius from its centre against
        // the object's normal: the normals are opposite by construction and the
        // points coincide to the inverse kinematics' tolerance.
        let dir = -n_out;
        c.tip_point = centre + dir * c.tip_radius;
        c.tip_normal = dir;
        if let (Some(tip), Some(pi)) = (c.tip.as_ref(), c.patch) {
            let local = kin.tip.inverse_transform_vector(&(dir * c.tip_radius));
            let eta_f = tip.coordinates(&local).map_err(|e| {
                RunError::new(
                    "dexl::contact::fingertip",
                    format!("`{}`'s contact left its fingertip: {e}", c.name),
                    "the finger turned too far relative to the object: shorten the motion or move the contact",
                )
                .at(span)
            })?;
            tip.check(&eta_f, 1e-9).map_err(|e| {
                RunError::new(
                    "dexl::contact::fingertip",
                    format!("`{}`'s contact left its fingertip hemisphere: {e}", c.name),
                    "the finger turned too far relative to the object: shorten the motion or move the contact",
                )
                .at(span)
            })?;
            c.state.eta_f = eta_f;
            let gf = tip.geometry(&eta_f);
            let go = g.body.shape.patches()[pi].surface.geometry(&c.state.eta_o);
            if let (Ok(gf), Ok(go)) = (gf, go) {
                let rf = kin.tip.rotation.to_rotation_matrix().into_inner() * gf.frame;
                let ro = solid_pose.rotation.to_rotation_matrix().into_inner() * go.frame;
                c.state.psi = contact_angle(&rf, &ro);
            }
        }
    }
    Ok(())
}

fn unknown(name: &str, span: Span) -> RunError {
    RunError::new(
        "dexl::name::unknown",
        format!("`{name}` is not defined"),
        "check the name",
    )
    .at(span)
}

fn no_grasp(span: Span) -> RunError {
    RunError::new(
        "dexl::run::no_grasp",
        "no grasp is active here",
        "write a `grasp` before reading finger forces",
    )
    .at(span)
}

fn op_str(op: CompareOp) -> &'static str {
    match op {
        CompareOp::Lt => "<",
        CompareOp::Le => "<=",
        CompareOp::Gt => ">",
        CompareOp::Ge => ">=",
    }
}

fn timeout_of(c: &Condition) -> Option<f64> {
    match c {
        Condition::Or { terms, .. } | Condition::And { terms, .. } => {
            terms.iter().find_map(timeout_of)
        }
        Condition::Atom(a) => match a.test {
            SensorTest::Timeout { duration_s } => Some(duration_s),
            _ => None,
        },
    }
}

fn has_slip(c: &Condition) -> bool {
    match c {
        Condition::Or { terms, .. } | Condition::And { terms, .. } => terms.iter().any(has_slip),
        Condition::Atom(a) => matches!(a.test, SensorTest::Slip { .. }),
    }
}
