//! The step loop of one move (docs/design.md §1): per step the planned object motion
//! (the Karlsruhe paper §3.1) → rolling contacts (Montana's equations) → the backend, which
//! answers with a `Sensors` snapshot → the fingers projected onto the object as it
//! is → grasp forces for the load as sensed and their checks → one trace record →
//! the stop condition, a pure function of the snapshot. On a backend that can
//! preview a command, a guarded move stops at the time inside the step at which its
//! condition first holds (bisection of the step on the plan).

use super::checks::{scale_of, slips};
use super::error::RunError;
use super::forces::{ForcePlan, StepBuffers};
use super::motion::PlannedMotion;
use super::physics::Observer;
use super::report::{Held, MoveSummary, StopReason};
use super::run::Interpreter;
use super::sense::{measure_probes, Watch};
use super::trace::{FingerRecord, TraceRecord, TraceSink};
use crate::backend::{
    self, Backend, BackendError, BackendKind, ContactCommand, ContactSensor, JointCommand,
    JointSensor, Sensors, StepCommand,
};
use crate::contact::Contact;
use crate::contact::{FingerStep, Trajectory};
use crate::grasp::ContactLimits;
use crate::math::{Pose, Twist, Wrench};
use dexl_lang::program::{self, ContactMode, ForceSpec, MoveKind};
use dexl_lang::run_error::RunCode;
use nalgebra::Matrix6;

/// The most steps one move may take (a 10⁷-step move is about 3 hours at 1 ms).
const MAX_STEPS_PER_MOVE: usize = 10_000_000;

/// A move under way: everything its step loop carries from one step to the next,
/// so that a move can advance a few steps at a time (the REPL's `:step N`) and stop
/// between two steps with the world as of the last completed one.
pub(super) struct MoveRun {
    m: program::Move,
    oi: usize,
    motion: PlannedMotion,
    spec: ForceSpec,
    planned_once: bool,
    bounds: program::Bounds,
    plan: ForcePlan,
    /// The force solutions' buffers: the grip matrix of the last step, rebuilt
    /// only when G changes, and the vectors of the last solution.
    buffers: StepBuffers,
    /// The contacts (object frame) and limits of a step, reused by the next: the
    /// grasp keeps the last step's contacts, this the ones before.
    spare_contacts: Vec<Contact>,
    limits: Vec<ContactLimits>,
    /// The trace record, refilled every step.
    record: TraceRecord,
    backend: Box<dyn Backend>,
    watch: Option<Watch>,
    summary: MoveSummary,
    n_steps: usize,
    /// The next step to take (1-based).
    k: usize,
    t_prev: f64,
    stop: Option<Vec<Held>>,
    /// The stop's atoms are written here, sized for all of them when the move
    /// begins, so that the step that stops allocates nothing either.
    held: Vec<Held>,
    steps_out: Vec<FingerStep>,
    contact_cmds: Vec<ContactCommand>,
    joint_cmds: Vec<JointCommand>,
    scratch: Scratch,
    /// Plan versus physics on a physics world.
    observer: Option<Observer>,
    /// Whether the backend had settled before this move began.
    settled_before: bool,
}

impl MoveRun {
    /// Steps taken so far and steps the motion plans.
    pub(super) fn progress(&self) -> (usize, usize) {
        (self.k - 1, self.n_steps)
    }

    /// The move's index in execution order.
    pub(super) fn index(&self) -> usize {
        self.summary.index
    }

    /// The tracking errors of the move so far, on Styx.
    pub(super) fn styx_tracking(&self) -> Option<crate::backend::styx::StyxTracking> {
        self.backend.styx_tracking()
    }
}

impl Interpreter {
    /// The load a move's force plan is made for, as it is now
    /// ([`super::forces::planning_load`]).
    fn planning_load(&self, spec: &ForceSpec, extra: Option<&program::WrenchSi>) -> Wrench {
        *super::forces::planning_load(spec, &self.own_load(extra), &self.external_wrench(extra))
    }

    /// Plans a move from the world as it is: its motion, force plan, backend and
    /// stop condition; no step is taken.
    pub(super) fn begin_move(&mut self, m: &program::Move) -> Result<MoveRun, RunError> {
        if self.grasp.as_ref().map(|g| g.index) != Some(m.grasp.index()) {
            self.establish(m.grasp, m.span)?;
        }
        let backend_kind = self.backend();
        if backend_kind != program::Backend::Kinematic {
            let sliding = self
                .grasp
                .as_ref()
                .and_then(|g| g.contacts.iter().find(|c| c.slide.is_some()));
            if let Some(c) = sliding {
                return Err(RunError::new(
                    RunCode::Sliding,
                    format!(
                        "contact `{}` slides, and the {} backend cannot prescribe a slide",
                        c.name,
                        backend_kind.name()
                    ),
                    "run sliding contacts on the kinematic world (the default backend)",
                )
                .at(m.span));
            }
        }
        let g = self.grasp.as_mut().expect("established above");
        if g.fixtures.fixtures.len() != self.program.fixtures.len() {
            // Fixtures a later fragment of a session defined join the grasp's world.
            g.fixtures = std::rc::Rc::new(
                super::world::fixtures(&self.program, g.body.clone()).map_err(|e| e.at(m.span))?,
            );
        }
        let oi = g.object;
        let start = self.poses[oi];
        let motion = PlannedMotion::new(&m.motion, &m.timing, m.profile, &start, m.span)?;
        let dt = self.program.settings.timestep_s;
        let stiffness = m.stiffness.as_ref().map(|s| {
            // Rows/columns (x, y, z, rx, ry, rz) in world axes about the object origin.
            Matrix6::from_fn(|i, j| s.matrix[i][j])
        });
        let spec = m.force.clone().unwrap_or(ForceSpec::MinNormal);
        // Searches plan their internal forces once per move; the others solve each step.
        let planned_once = matches!(
            spec,
            ForceSpec::Stable { .. }
                | ForceSpec::Secure { .. }
                | ForceSpec::OptimalOver { .. }
                | ForceSpec::Barkat { .. }
        );
        let contacts = self.contacts_obj();
        let bounds = self.program[m.grasp].normal_force_n;
        let gripper = self.program[self.program[m.grasp].object].pose.to_pose();
        let w0 = self.planning_load(&spec, m.load.as_ref());
        let limits0 = self.contact_limits(&contacts)?;
        let mut plan = ForcePlan::new(
            &spec,
            &contacts,
            &w0,
            &bounds,
            &limits0,
            &self.program.force_areas,
            &gripper,
            m.span,
        )?;
        // A physics world lives from move to move of its grasp; the others are built
        // from the world as each move begins.
        let backend = match self.live.take() {
            Some((gi, b)) if gi == m.grasp.index() => b,
            _ => backend::build_with(
                self.backend(),
                &self.styx_settings(),
                &self.rapier_settings(),
                &self.world(m),
            )
            .map_err(|e| backend_error(e, m.span))?,
        };
        let settled_before = backend.settle().is_some();
        let physical = backend.is_physical();
        if physical {
            // A physics world is pushed with the plan's forces from its first step:
            // solve them for the grasp as it is.
            let limits = self.contact_limits(&contacts)?;
            let sol = plan
                .solve(&contacts, &w0, &bounds, &limits, m.span)
                .map_err(|e| e.when(self.t))?;
            self.grasp.as_mut().expect("established").forces = Some(sol);
        }
        // Plan versus physics on the physics world (Styx runs its own controller).
        let observer = match &self.grasp {
            Some(g) if physical => Some(Observer::new(g, None)),
            _ => None,
        };
        let watch = match &m.until {
            Some(c) => Some(self.watch(c)?),
            None => None,
        };
        let summary =
            MoveSummary::new(&self.program, self.moves_done, m, self.t, motion.duration());
        let t0 = self.t;
        let steps_f = (motion.duration() / dt).ceil().max(1.0);
        if steps_f > MAX_STEPS_PER_MOVE as f64 {
            return Err(RunError::new(
                RunCode::TooLong,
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
        let atoms = watch.as_ref().map_or(0, Watch::atoms);
        Ok(MoveRun {
            m: m.clone(),
            oi,
            motion,
            spec,
            planned_once,
            bounds,
            plan,
            buffers: StepBuffers::default(),
            spare_contacts: Vec::new(),
            limits: Vec::new(),
            record: TraceRecord::empty(),
            backend,
            watch,
            summary,
            n_steps: steps_f as usize,
            k: 1,
            t_prev: 0.0,
            stop: None,
            held: Vec::with_capacity(atoms),
            steps_out: vec![
                FingerStep::default();
                self.grasp.as_ref().map_or(0, |g| g.contacts.len())
            ],
            contact_cmds: Vec::new(),
            joint_cmds: Vec::new(),
            scratch: Scratch {
                t0,
                stiffness,
                span: m.span,
                contacts: Vec::new(),
                joints: Vec::new(),
                probes: Vec::new(),
                fixture_wrenches: Vec::new(),
                env_contacts: Vec::new(),
            },
            observer,
            settled_before,
        })
    }

    /// Takes at most `budget` more steps of `run`, fewer when its motion ends, its
    /// condition holds or the interrupt flag is raised; returns whether the move is
    /// over. Every step taken is complete: the world is as of the last one.
    pub(super) fn advance_move(
        &mut self,
        run: &mut MoveRun,
        budget: usize,
        sink: &mut dyn TraceSink,
    ) -> Result<bool, RunError> {
        let MoveRun {
            m,
            oi,
            motion,
            spec,
            planned_once,
            bounds,
            plan,
            buffers,
            spare_contacts,
            limits,
            record,
            backend,
            watch,
            summary,
            n_steps,
            k,
            t_prev,
            stop,
            held,
            steps_out,
            contact_cmds,
            joint_cmds,
            scratch,
            observer,
            ..
        } = run;
        let (m, oi, n_steps, planned_once) = (&*m, *oi, *n_steps, *planned_once);
        let dt = self.program.settings.timestep_s;
        let (t0, stiffness) = (scratch.t0, scratch.stiffness);
        let no_slip = vec![false; steps_out.len()];
        let watched = watch.as_ref().map_or(&no_slip[..], |w| &w.slip[..]);
        let mut taken = 0;
        if *k == 1 && self.t == 0.0 && self.steps == 0 && !self.options.feasibility_only {
            // The run's first record, t = 0: the forces the first move plans there.
            let w0 = self.external_wrench(m.load.as_ref());
            self.record_start(plan, bounds, &w0, m, sink)?;
        }
        while *k <= n_steps && stop.is_none() {
            if taken == budget || self.pause_requested() {
                return Ok(false);
            }
            taken += 1;
            let mut tl = (*k as f64 * dt).min(motion.duration());
            if let Some(w) = &watch {
                // A guarded move stops where its condition first holds, not at the
                // end of the step that crossed it: bisect the step on the plan.
                if self.previewed(&**backend, motion, tl, w, scratch)? == Some(true) {
                    let (mut lo, mut hi) = (*t_prev, tl);
                    // 24 halvings resolve the stop time to dt·6e-8 (60 ps at 1 ms).
                    for _ in 0..24 {
                        let mid = 0.5 * (lo + hi);
                        if self.previewed(&**backend, motion, mid, w, scratch)? == Some(true) {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    tl = hi;
                }
            }
            let h = tl - *t_prev;
            if backend.contacts_roll() {
                self.roll_contacts(motion, *t_prev, h, steps_out, m.span)?;
            }
            let (planned, twist) = motion.at(tl);
            self.commands_into(contact_cmds, joint_cmds);
            let mut sensed = backend
                .step(&StepCommand {
                    t: t0 + tl,
                    dt: h,
                    object_pose: planned,
                    object_twist: twist,
                    stiffness: stiffness.as_ref(),
                    contacts: contact_cmds,
                    joints: joint_cmds,
                })
                .map_err(|e| backend_error(e, m.span))?;
            self.poses[oi] = sensed.object_pose;
            self.env_wrench = sensed.env_wrench;
            self.t = t0 + tl;
            if let Some(tr) = self.env_track.as_mut() {
                let r = sensed.object_pose.rotation.inverse();
                let (f, m) = (r * sensed.env_wrench.force, r * sensed.env_wrench.moment);
                tr.add(self.t, &[f.x, f.y, f.z, m.x, m.y, m.z]);
            }
            self.steps += 1;
            summary.steps += 1;
            summary.max_env_force_n = summary.max_env_force_n.max(sensed.env_wrench.force.norm());
            // Fingers follow the object as it is, not as planned.
            {
                let pose = self.poses[oi];
                let g = self.grasp.as_mut().expect("established");
                match g.hand.and_then(|hi| self.hands[hi].as_mut()) {
                    Some(hr) => super::grasp::project_fingers(g, hr, &pose, m.span, Some(h))?,
                    None => super::grasp::update_fixed(g, &pose),
                }
            }
            // Forces for the load as sensed, in the last step but one's vectors.
            let mut contacts = std::mem::take(spare_contacts);
            self.contacts_obj_into(&mut contacts);
            let w = self.external_wrench(m.load.as_ref());
            self.contact_limits_into(&contacts, limits)?;
            let mut sol = plan
                .solve_in(buffers, &contacts, &w, bounds, limits, m.span)
                .map_err(|e| e.when(self.t))?;
            if planned_once && sol.margin.iter().any(|mg| *mg < 0.0) {
                // The planned internal forces no longer hold the object here: re-plan.
                let w_plan = self.planning_load(spec, m.load.as_ref());
                *plan = ForcePlan::new(
                    spec,
                    &contacts,
                    &w_plan,
                    bounds,
                    limits,
                    &self.program.force_areas,
                    &self.program[self.program[m.grasp].object].pose.to_pose(),
                    m.span,
                )
                .map_err(|e| e.when(self.t))?;
                buffers.spare = Some(sol);
                sol = plan
                    .solve_in(buffers, &contacts, &w, bounds, limits, m.span)
                    .map_err(|e| e.when(self.t))?;
            }
            let slipped = self.check_forces(&sol, limits, m.span, watched)?;
            // The worst margin of the move, and the contact that has it: margins
            // within rounding of each other (MARGIN_TIE) are a tie, which names the
            // first such contact of the first such step, not whichever rounding
            // favours.
            let lowest = sol.margin.iter().copied().fold(f64::INFINITY, f64::min);
            let tie = MARGIN_TIE * (1.0 + lowest.abs());
            if let Some(i) = sol.margin.iter().position(|mg| *mg <= lowest + tie) {
                let margin = lowest;
                if summary.worst_margin_n.is_none_or(|w| margin < w - tie) {
                    summary.worst_margin_n = Some(margin);
                    // The name is copied only when the worst contact changes, into
                    // the last one's string.
                    let name = &contacts[i].name;
                    match &mut summary.worst_margin_contact {
                        Some(worst) => {
                            if worst != name {
                                worst.clone_from(name);
                            }
                        }
                        None => summary.worst_margin_contact = Some(name.clone()),
                    }
                }
            }
            let g = self.grasp.as_mut().expect("established");
            // The next step writes into this step's spare vectors; where there were
            // none (the grasp's first step), into a copy of this step's, so that
            // only a move's first step allocates them.
            buffers.spare = g.forces.replace(sol).or_else(|| g.forces.clone());
            *spare_contacts = match g.forces_for.replace((contacts, w)) {
                Some((last, _)) => last,
                None => g
                    .forces_for
                    .as_ref()
                    .map_or_else(Vec::new, |(c, _)| c.clone()),
            };
            if backend.kind() == BackendKind::Kinematic {
                // Reuse the last snapshot's vectors: no allocation per step.
                if let Some(last) = self.sensors.take() {
                    sensed.contacts = last.contacts;
                    sensed.joints = last.joints;
                    sensed.probes = last.probes;
                    // The rest goes back to the backend for its next snapshot.
                    backend.recycle(Sensors {
                        contacts: Vec::new(),
                        joints: Vec::new(),
                        probes: Vec::new(),
                        ..last
                    });
                } else {
                    // No snapshot yet (the run's first step): the backend's next
                    // snapshot gets vectors of this one's size, made in this step.
                    backend.recycle(Sensors {
                        t: sensed.t,
                        object_pose: sensed.object_pose,
                        object_twist: sensed.object_twist,
                        env_wrench: sensed.env_wrench,
                        fixture_wrenches: Vec::with_capacity(sensed.fixture_wrenches.len()),
                        env_contacts: Vec::with_capacity(sensed.env_contacts.capacity()),
                        contacts: Vec::new(),
                        joints: Vec::new(),
                        probes: Vec::new(),
                    });
                }
                self.sense_plan(&mut sensed);
            }
            if let (Some(o), Some(g)) = (observer.as_mut(), &self.grasp) {
                o.observe(
                    g,
                    &self.program[m.object].name,
                    &planned,
                    &sensed,
                    contact_cmds,
                    watched,
                    m.span,
                )?;
            }
            if let Some(w) = &watch {
                measure_probes(&w.probes, self, &mut sensed)?;
                // The stop's atoms are named only at the step that stops.
                if w.met(&sensed, self.t - t0) && w.holds_into(&sensed, self.t - t0, held) {
                    *stop = Some(std::mem::take(held));
                }
            }
            self.sensors = Some(sensed);
            if let (Some(e), None) = (slipped, &stop) {
                // A watched contact left its cone but the condition does not stop
                // the move here: the grasp cannot go on.
                return Err(e);
            }
            let measured = backend.kind() == BackendKind::Dynamic;
            self.trace_record_into(record, self.moves_done, m.load.as_ref(), measured);
            if let Some(planned) = backend.planned_forces() {
                // The backend's controller plans its own forces (Styx).
                for (f, p) in record.fingers.iter_mut().zip(planned) {
                    f.planned_force = (*p).into();
                }
            }
            sink.record(record).map_err(|e| {
                RunError::new(
                    RunCode::Trace,
                    format!("cannot write the trace: {e}"),
                    "check the trace file",
                )
            })?;
            if let Some(e) = self.interrupted() {
                return Err(e.at(m.span));
            }
            *t_prev = tl;
            *k += 1;
        }
        Ok(true)
    }

    /// Ends a move whose steps are all taken: its stop reason and summary.
    pub(super) fn finish_move(&mut self, run: MoveRun) -> Result<MoveSummary, RunError> {
        let MoveRun {
            m,
            oi,
            motion,
            watch,
            mut summary,
            stop,
            observer,
            settled_before,
            backend,
            ..
        } = run;
        summary.end_s = self.t;
        self.moves_done += 1;
        if let Some(mut o) = observer {
            if let (false, Some(st)) = (settled_before, backend.settle()) {
                o.summary.settle_s = Some(st.time_s);
                o.summary.settle_drift_m = Some(st.drift_m);
            }
            summary.physics = Some(Box::new(o.summary));
        }
        summary.styx = backend.styx_tracking().map(Box::new);
        if let Some(t) = &summary.styx {
            self.tracked.push((summary.index, (**t).clone()));
        }
        if backend.is_physical() {
            self.live = Some((m.grasp.index(), backend));
        }
        let has_timeout = watch.as_ref().and_then(Watch::timeout);
        let reason = match (stop, m.kind, has_timeout) {
            (Some(held), _, _) => StopReason::Held(held),
            (None, MoveKind::Guarded, Some(to)) => StopReason::MotionEnded { timeout_s: to },
            (None, MoveKind::Guarded, None) => {
                return Err(RunError::new(
                    RunCode::GuardNotMet,
                    format!(
                        "the guarded move ended after {:.3} s without its condition holding",
                        motion.duration()
                    ),
                    "lengthen the motion, check the condition, or add `or timeout T` to accept it",
                )
                .at(m.span)
                .when(self.t));
            }
            (None, _, _) => StopReason::Completed,
        };
        summary.stop = reason;
        summary.final_position_m = self.poses[oi].translation.vector.into();
        Ok(summary)
    }

    /// Whether the condition would hold if the step ended at move time `tl` with
    /// the object at its planned pose (the forces and joints of the last step);
    /// `None` when the backend cannot tell without advancing.
    fn previewed(
        &self,
        backend: &dyn Backend,
        motion: &PlannedMotion,
        tl: f64,
        w: &Watch,
        scratch: &mut Scratch,
    ) -> Result<Option<bool>, RunError> {
        if w.reads_forces && !self.forces_planned() {
            // Before the move's first plan the forces are unknown, not zero.
            return Ok(None);
        }
        let (t0, stiffness, span) = (scratch.t0, scratch.stiffness, scratch.span);
        let (pose, twist) = motion.at(tl);
        // A preview asks where the object would be and what the fixtures would do;
        // the fingers' commands are the last step's, held by the interpreter.
        let cmd = StepCommand {
            t: t0 + tl,
            dt: 0.0,
            object_pose: pose,
            object_twist: twist,
            stiffness: stiffness.as_ref(),
            contacts: &[],
            joints: &[],
        };
        // The last preview's vectors, filled again.
        let spare = Sensors {
            t: 0.0,
            object_pose: Pose::identity(),
            object_twist: Twist::zero(),
            env_wrench: Wrench::zero(),
            fixture_wrenches: std::mem::take(&mut scratch.fixture_wrenches),
            env_contacts: std::mem::take(&mut scratch.env_contacts),
            contacts: Vec::new(),
            joints: Vec::new(),
            probes: Vec::new(),
        };
        let Some(seen) = backend.preview_with(&cmd, spare) else {
            return Ok(None);
        };
        let mut seen = seen.map_err(|e| backend_error(e, span))?;
        if backend.kind() == BackendKind::Kinematic {
            seen.contacts = std::mem::take(&mut scratch.contacts);
            seen.joints = std::mem::take(&mut scratch.joints);
            self.sense_plan(&mut seen);
        }
        seen.probes = std::mem::take(&mut scratch.probes);
        measure_probes(&w.probes, self, &mut seen)?;
        let holds = w.met(&seen, tl);
        scratch.contacts = seen.contacts;
        scratch.joints = seen.joints;
        scratch.probes = seen.probes;
        scratch.fixture_wrenches = seen.fixture_wrenches;
        scratch.env_contacts = seen.env_contacts;
        Ok(Some(holds))
    }

    /// Completes a kinematic world's snapshot with the plan: its contact forces are
    /// the planned ones (and slip where they leave their cones), its joints the
    /// fingers' as projected onto the object.
    pub(super) fn sense_plan(&self, s: &mut Sensors) {
        let Some(g) = &self.grasp else { return };
        let pose = self.poses[g.object];
        s.contacts
            .resize_with(g.contacts.len(), ContactSensor::default);
        let scale = g.forces.as_ref().map_or(0.0, scale_of);
        for (i, (c, gc)) in s.contacts.iter_mut().zip(&g.contacts).enumerate() {
            *c = match &g.forces {
                Some(f) => ContactSensor {
                    force: pose.rotation * f.forces[i],
                    moment: pose.rotation * f.moments[i],
                    normal_n: f.normal[i],
                    tangential_n: f.tangential[i],
                    slipping: slips(gc, f, i, scale),
                    ..Default::default()
                },
                None => ContactSensor::default(),
            };
        }
        if let Some(h) = self.active_hand() {
            s.joints.resize_with(h.state.q.len(), JointSensor::default);
            for ((q, qd), j) in h.state.q.iter().zip(&h.state.qd).zip(s.joints.iter_mut()) {
                j.q.clear();
                j.q.extend_from_slice(q.as_slice());
                j.qdot.clear();
                j.qdot.extend_from_slice(qd.as_slice());
            }
        }
    }

    /// A snapshot of the world as the interpreter holds it now: the last one a
    /// backend sensed, else the plan's.
    pub(super) fn snapshot(&self) -> Sensors {
        let pose = self
            .grasp
            .as_ref()
            .map_or_else(Pose::identity, |g| self.poses[g.object]);
        let mut s = Sensors {
            t: self.t,
            object_pose: pose,
            object_twist: Twist::zero(),
            env_wrench: self.env_wrench,
            fixture_wrenches: Vec::new(),
            env_contacts: Vec::new(),
            contacts: Vec::new(),
            joints: Vec::new(),
            probes: Vec::new(),
        };
        if let Some(last) = &self.sensors {
            s.object_twist = last.object_twist;
            s.fixture_wrenches.clone_from(&last.fixture_wrenches);
            s.env_contacts.clone_from(&last.env_contacts);
        }
        self.sense_plan(&mut s);
        s
    }

    /// The run's first record: the state at t = 0, before the first step, with
    /// the forces the move's plan gives there. None when those forces fail their
    /// checks (the first step reports it).
    fn record_start(
        &mut self,
        plan: &mut ForcePlan,
        bounds: &program::Bounds,
        w: &Wrench,
        m: &program::Move,
        sink: &mut dyn TraceSink,
    ) -> Result<(), RunError> {
        let contacts = self.contacts_obj();
        let Ok(limits) = self.contact_limits(&contacts) else {
            return Ok(());
        };
        let Ok(sol) = plan.solve(&contacts, w, bounds, &limits, m.span) else {
            return Ok(());
        };
        if !matches!(self.check_forces(&sol, &limits, m.span, &[]), Ok(None)) {
            return Ok(());
        }
        let g = self.grasp.as_mut().expect("established");
        let saved = g.forces.replace(sol);
        let record = self.trace_record(self.moves_done, m.load.as_ref(), false);
        self.grasp.as_mut().expect("established").forces = saved;
        sink.record(&record).map_err(|e| {
            RunError::new(
                RunCode::Trace,
                format!("cannot write the trace: {e}"),
                "check the trace file",
            )
        })
    }

    pub(super) fn trace_record(
        &self,
        step_move: usize,
        load: Option<&program::WrenchSi>,
        measured: bool,
    ) -> TraceRecord {
        let mut r = TraceRecord::empty();
        self.trace_record_into(&mut r, step_move, load, measured);
        r
    }

    /// [`Interpreter::trace_record`] written into `rec`, its fingers' names and
    /// joint vectors reused: the step loop's record allocates nothing once sized.
    pub(super) fn trace_record_into(
        &self,
        rec: &mut TraceRecord,
        step_move: usize,
        load: Option<&program::WrenchSi>,
        measured: bool,
    ) {
        let sensed = self.sensors.as_ref().filter(|_| measured);
        let g = self.grasp.as_ref();
        let pose = g
            .map(|g| self.poses[g.object])
            .unwrap_or_else(Pose::identity);
        // The external wrench in world axes about the object origin.
        let w = self.external_wrench(load);
        let ext = Wrench::new(pose.rotation * w.force, pose.rotation * w.moment);
        let q = pose.rotation.quaternion();
        let hand = self.active_hand();
        // A finger's joints as the backend measured them, where it simulates them.
        let measured_joint = |finger: Option<usize>| {
            sensed
                .and_then(|s| s.joints.get(finger?))
                .filter(|j| !j.tau.is_empty())
        };
        rec.t = self.t;
        rec.step_move = step_move;
        rec.position = pose.translation.vector.into();
        rec.quaternion = [q.w, q.i, q.j, q.k];
        rec.env_force = self.env_wrench.force.into();
        rec.external_force = ext.force.into();
        rec.external_moment = ext.moment.into();
        let Some(g) = g else {
            rec.fingers.clear();
            return;
        };
        rec.fingers.truncate(g.contacts.len());
        while rec.fingers.len() < g.contacts.len() {
            rec.fingers.push(FingerRecord::empty());
        }
        for (i, (c, f)) in g.contacts.iter().zip(rec.fingers.iter_mut()).enumerate() {
            let joint = measured_joint(c.finger);
            f.name.clone_from(&c.name);
            f.q.clear();
            match (hand, c.finger, joint) {
                (_, _, Some(j)) => f.q.extend_from_slice(&j.q),
                (Some(h), Some(fi), None) => f.q.extend_from_slice(h.state.q[fi].as_slice()),
                _ => {}
            }
            f.qdot.clear();
            f.tau.clear();
            if let Some(j) = joint {
                f.qdot.extend_from_slice(&j.qdot);
                f.tau.extend_from_slice(&j.tau);
            }
            f.tip_point = c.tip_point.into();
            f.object_point = c.world_point.into();
            f.normal = c.world_normal.into();
            f.tip_normal = c.tip_normal.into();
            f.force = match sensed.and_then(|s| s.contacts.get(i)) {
                Some(c) => c.force.into(),
                None => g
                    .forces
                    .as_ref()
                    .map(|f| (pose.rotation * f.forces[i]).into())
                    .unwrap_or([0.0; 3]),
            };
            f.planned_force = g
                .forces
                .as_ref()
                .map(|f| (pose.rotation * f.forces[i]).into())
                .unwrap_or([0.0; 3]);
            f.moment = g
                .forces
                .as_ref()
                .map(|f| (pose.rotation * f.moments[i]).into())
                .unwrap_or([0.0; 3]);
            f.mu = c.mu;
            f.eta_finger = [c.state.eta_f.x, c.state.eta_f.y];
            f.eta_object = [c.state.eta_o.x, c.state.eta_o.y];
            f.psi = c.state.psi;
            f.mode = match c.mode {
                ContactMode::Rolls => "rolling",
                ContactMode::Slips => "slipping",
                ContactMode::Fixed => "fixed",
            };
            f.margin = g.forces.as_ref().map_or(0.0, |f| f.margin[i]);
            f.slide = super::grasp::slide_in_object(g, c).map(|u| (pose.rotation * u).into());
        }
    }
}

/// What every preview of a move shares: its start time, stiffness and span, and
/// the vectors a preview's snapshot reuses from one preview to the next.
struct Scratch {
    t0: f64,
    stiffness: Option<Matrix6<f64>>,
    span: dexl_lang::program::Span,
    contacts: Vec<ContactSensor>,
    joints: Vec<JointSensor>,
    probes: Vec<f64>,
    fixture_wrenches: Vec<Wrench>,
    env_contacts: Vec<(usize, crate::control::stiffness::EnvContact)>,
}

/// Margins (N) closer than this, relative to 1 N plus their size, are a tie for
/// the move's worst: far below the 1 mN a summary prints, far above rounding.
const MARGIN_TIE: f64 = 1e-9;

/// A backend failure as a run error at the move.
fn backend_error(e: BackendError, span: dexl_lang::program::Span) -> RunError {
    match e {
        BackendError::Unsupported { reason, help } => {
            RunError::new(RunCode::Backend, reason, help).at(span)
        }
        BackendError::Unavailable { .. } => RunError::new(
            RunCode::Backend,
            e.to_string(),
            "run on the kinematic backend: `--backend kinematic` or `use backend kinematic`",
        ),
        BackendError::Diverged { .. } => {
            RunError::new(RunCode::Diverged, e.to_string(), "reduce the timestep").at(span)
        }
        BackendError::Saturated { t, .. } => RunError::new(
            RunCode::Saturated,
            e.to_string(),
            "lower the squeeze or the load, or move the grasp where the fingers have more leverage",
        )
        .at(span)
        .when(t),
        BackendError::ContactLost { t, leaving, .. } => RunError::new(
            if leaving {
                RunCode::LostContact
            } else {
                RunCode::PhysicsSlip
            },
            e.to_string(),
            "raise the squeeze (`force internal …`), slow the motion, or choose another law: `use backend styx(controller = computed_torque)`",
        )
        .at(span)
        .when(t),
        e => RunError::new(RunCode::Backend, e.to_string(), "reduce the timestep").at(span),
    }
}
