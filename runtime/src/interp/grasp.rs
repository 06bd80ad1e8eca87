//! The active grasp and its per-step contact state: puts the fingers on the object
//! (inverse kinematics, contact coordinates on both surfaces), advances rolling
//! contacts by Montana's equations (the Karlsruhe paper §3.3, Montana §2) and projects them
//! back onto the contact constraint, on top of `hand::HandState` with one forward
//! kinematics pass per finger per step; the torque maps τ = J_pᵀ R f of each
//! contact (the Karlsruhe paper §6); the world a backend is built from.

use super::error::RunError;
use super::forces::ForceSolution;
use super::motion::PlannedMotion;
use super::run::Interpreter;
use super::world;
use crate::backend::fixtures::Fixtures;
use crate::backend::{ContactCommand, JointCommand, World, WorldContact, WorldHand, WorldObject};
use crate::contact::{
    contact_angle, rk4_rolling_step_kept, Contact, ContactModel, ContactState, Finger,
    FingerMotion, FingerStep, KeptGeometry, TipConstraint, Trajectory,
};
use crate::geometry::body::Body;
use crate::geometry::{Coords, LocalGeometry, Placed, Sphere, Surface, SurfaceKind};
use crate::grasp::{ContactLimits, TorqueLimit};
use crate::hand::{
    solve_ik_in, HandError, HandModel, HandState, IkError, IkOptions, IkTarget, IkWorkspace,
    JointKind,
};
use crate::math::{Pose, Twist, Wrench};
use dexl_lang::program::{self, ContactMode, ForceSpec, GraspId, HandId, Span};
use dexl_lang::run_error::RunCode;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, Vector2, Vector3};
use std::rc::Rc;

/// Tolerance of the fingertip inverse kinematics (m): the contact invariant is 1e-9 m,
/// and the tip point error is at most the tip-centre error.
const IK_TOL: f64 = 1e-10;

/// One contact of the active grasp and its state.
pub(super) struct GraspContact {
    pub(super) name: String,
    pub(super) finger: Option<usize>,
    /// Object patch index, when the contact lies on one.
    pub(super) patch: Option<usize>,
    /// Fingertip surface in tip-frame coordinates (hemisphere with its pole on +x).
    pub(super) tip: Option<Placed<SurfaceKind>>,
    pub(super) tip_radius: f64,
    pub(super) state: ContactState,
    pub(super) mode: ContactMode,
    pub(super) model: ContactModel,
    pub(super) mu: f64,
    pub(super) mu_torsion: f64,
    /// Contact point and inward normal in the object's script frame (fixed contacts).
    pub(super) point: Vector3<f64>,
    pub(super) normal_in: Vector3<f64>,
    /// World contact point on the object surface and on the fingertip (FK), outward normal.
    pub(super) world_point: Vector3<f64>,
    pub(super) tip_point: Vector3<f64>,
    pub(super) world_normal: Vector3<f64>,
    pub(super) tip_normal: Vector3<f64>,
    pub(super) bounds: program::Bounds,
    /// A sliding contact's velocity of the tip over the object, in the object's
    /// contact frame C_o (the patch's Gauss frame at η_o; x, y), m/s.
    pub(super) slide: Option<Vector2<f64>>,
    /// `tip`'s geometry where it was last evaluated, and patch `p`'s as `(p, it)`:
    /// the rolling step, the projection and the contact lists evaluate them at the
    /// same η several times a step, and reuse them where η is the same bit for bit.
    pub(super) kept_tip: Option<KeptGeometry>,
    pub(super) kept_object: Option<(usize, KeptGeometry)>,
}

impl GraspContact {
    /// The geometry of the object's patch `pi` at `eta`, kept or evaluated.
    fn object_geometry(
        &self,
        surface: &dyn Surface,
        pi: usize,
        eta: &Coords,
    ) -> Result<LocalGeometry, crate::geometry::GeometryError> {
        match self.kept_object_at(pi, eta) {
            Some(g) => Ok(*g),
            None => surface.geometry(eta),
        }
    }

    /// The kept geometry of patch `pi` if it was evaluated at exactly `eta`.
    fn kept_object_at(&self, pi: usize, eta: &Coords) -> Option<&LocalGeometry> {
        match &self.kept_object {
            Some((p, k)) if *p == pi => k.at(eta),
            _ => None,
        }
    }
}

pub(super) struct ActiveGrasp {
    pub(super) index: usize,
    pub(super) object: usize,
    /// Index of the grasp's hand in `Interpreter::hands` (None for analysis grasps).
    pub(super) hand: Option<usize>,
    pub(super) body: Body,
    /// Shared with the kinematic backend, so both use one query cache.
    pub(super) fixtures: Rc<Fixtures>,
    pub(super) contacts: Vec<GraspContact>,
    /// The last forces (object frame per contact) and their solution.
    pub(super) forces: Option<ForceSolution>,
    /// The contacts (object frame) and the external wrench those forces balance.
    pub(super) forces_for: Option<(Vec<Contact>, Wrench)>,
    /// The rolling step's vectors, kept from step to step.
    pub(super) roll: RollBuffers,
}

/// What [`Interpreter::roll_contacts`] reuses from one step to the next: the
/// rolling contacts' indices and states, a finger's angular Jacobian, and the
/// fingers' vector (kept empty: a step's fingers borrow its surfaces).
#[derive(Default)]
pub(super) struct RollBuffers {
    idx: Vec<usize>,
    states: Vec<ContactState>,
    kept: Vec<(Option<KeptGeometry>, Option<KeptGeometry>)>,
    jw: Option<Matrix3xX<f64>>,
    fingers: Vec<Finger<'static>>,
}

/// `v` emptied, as a vector of fingers of any lifetime with its allocation: the
/// standard library collects a vector's `into_iter` in place when the element
/// types have one layout, as `Finger<'a>` and `Finger<'b>` have (no element is
/// left to convert, so nothing outlives its borrow).
#[allow(clippy::unnecessary_filter_map)] // `filter` would keep the lifetime
fn recycle<'b>(mut v: Vec<Finger<'_>>) -> Vec<Finger<'b>> {
    v.clear();
    v.into_iter().filter_map(|_| None).collect()
}

/// A hand of the program with its model (constant) and its state (per step): the
/// joints and, computed once per step, every finger's forward kinematics.
#[derive(Clone)]
pub(super) struct HandRuntime {
    pub(super) model: HandModel,
    pub(super) name: String,
    pub(super) state: HandState,
    /// The inverse kinematics' buffers, one per finger, kept from step to step:
    /// each keeps its finger's last solution and chain, the next step's warm start.
    pub(super) ik: Vec<IkWorkspace>,
}

pub(super) fn ik_error(e: IkError, span: Span, fm: &crate::hand::FingerModel) -> RunError {
    let (msg, help) = match &e {
        IkError::JointLimit {
            finger,
            joint,
            required,
            lo,
            hi,
            distance_m,
        } => {
            // In the units joint limits are written in: degrees, or mm for a slide.
            let prismatic = fm
                .joints
                .get(*joint)
                .is_some_and(|j| j.kind == crate::hand::JointKind::Prismatic);
            let (k, u) = if prismatic {
                (1e3, "mm")
            } else {
                (180.0 / std::f64::consts::PI, "deg")
            };
            (
                format!(
                    "finger `{finger}` reaches its contact only with joint {} at {:.2} {u}, outside its limits [{:.2}, {:.2}] {u}; within them it stays {:.3} mm away",
                    joint + 1,
                    required * k,
                    lo * k,
                    hi * k,
                    distance_m * 1e3
                ),
                "the contact is reachable only past a joint limit: move the object or the contact, or widen the limit",
            )
        }
        IkError::Unreachable { finger, distance_m } => (
            format!(
                "finger `{finger}` cannot reach its contact: the closest it gets is {:.3} mm away",
                distance_m * 1e3
            ),
            "move the object or the contact point into the finger's workspace",
        ),
        _ => (e.to_string(), "check the finger's kinematic chain"),
    };
    RunError::new(RunCode::Unreachable, msg, help).at(span)
}

impl Interpreter {
    pub(super) fn hand_runtime(&mut self, hand: HandId) -> Result<usize, RunError> {
        let hi = hand.index();
        if self.hands[hi].is_none() {
            let ph = &self.program.hands[hi];
            let model = world::hand_model(ph)?;
            let mut state = HandState::new(&model);
            for (fi, f) in ph.fingers.iter().enumerate() {
                let home = DVector::from_iterator(f.joints.len(), f.joints.iter().map(|j| j.home));
                state
                    .set_q(&model, fi, home)
                    .map_err(|e| hand_error(e, ph.span))?;
            }
            let ik = model.fingers().iter().map(|_| IkWorkspace::new()).collect();
            self.hands[hi] = Some(HandRuntime {
                model,
                name: ph.name.clone(),
                state,
                ik,
            });
        }
        Ok(hi)
    }

    /// Puts the fingers of a grasp on the object: contact coordinates on the object
    /// patch, inverse kinematics for each fingertip, contact coordinates on the tip.
    pub(super) fn establish(&mut self, gid: GraspId, span: Span) -> Result<(), RunError> {
        let program = std::sync::Arc::clone(&self.program);
        let gi = gid.index();
        let g = &program[gid];
        let oi = g.object.index();
        // A new grasp is a new physical world.
        self.live = None;
        let obj = &self.program.objects[oi];
        let body = world::body(&obj.name, &obj.shape, obj.span)?;
        let fixtures = Rc::new(world::fixtures(&self.program, body.clone())?);
        let hi = match g.hand {
            Some(h) => Some(self.hand_runtime(h)?),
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
            // The hand model keeps the program hand's finger order.
            let finger = c.finger.map(|f| f.finger as usize);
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
                    Sphere::new(tip_radius)
                        .map(|h| Placed::new(Pose::identity(), SurfaceKind::Sphere(h)))
                })
                .transpose()
                .map_err(|e| {
                    RunError::new(
                        RunCode::Geometry,
                        e.to_string(),
                        "give the fingertip a positive radius",
                    )
                    .at(c.span)
                })?;
            let slide = match (c.slide, patch) {
                (None, _) => None,
                (Some(sl), Some((pi, eta))) if tip.is_some() && finger.is_some() => Some(
                    slide_in_patch(&body, pi, &eta, point, normal_in, sl.velocity_m_s),
                ),
                (Some(sl), _) => {
                    return Err(RunError::new(
                        RunCode::Sliding,
                        format!(
                            "contact `{}` cannot slide: it lies on no smooth surface patch of the object (an edge or a vertex), or no fingertip surface makes it",
                            c.name
                        ),
                        "put a sliding contact on a face of the object, made by a finger with `tip hemisphere(…)`",
                    )
                    .at(sl.span));
                }
            };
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
                slide,
                kept_tip: None,
                kept_object: None,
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
            forces_for: None,
            roll: RollBuffers::default(),
        };
        if let Some(hi) = hi {
            let hr = self.hands[hi].as_mut().expect("built");
            project_fingers(&mut ag, hr, &pose, span, None)?;
        }
        self.grasp = Some(ag);
        Ok(())
    }

    /// The hand of the active grasp.
    pub(super) fn active_hand(&self) -> Option<&HandRuntime> {
        self.hands[self.grasp.as_ref()?.hand?].as_ref()
    }

    /// Contacts of the active grasp in the object frame, for the grip matrix.
    pub(super) fn contacts_obj(&self) -> Vec<Contact> {
        let mut out = Vec::new();
        self.contacts_obj_into(&mut out);
        out
    }

    /// [`Interpreter::contacts_obj`] written into `out`, its contacts' names
    /// reused: the step loop rebuilds the contacts every step without allocating.
    pub(super) fn contacts_obj_into(&self, out: &mut Vec<Contact>) {
        let Some(g) = &self.grasp else {
            out.clear();
            return;
        };
        out.truncate(g.contacts.len());
        for (i, c) in g.contacts.iter().enumerate() {
            let (p, n_in) = contact_in_object(g, c);
            let name = match out.get_mut(i) {
                Some(old) => {
                    let mut name = std::mem::take(&mut old.name);
                    name.clone_from(&c.name);
                    name
                }
                None => c.name.clone(),
            };
            let mut k = Contact::new(name, p, n_in, c.model, c.mu);
            k.mu_torsion = c.mu_torsion;
            k.sliding = sliding_direction(g, c, &k);
            match out.get_mut(i) {
                Some(old) => *old = k,
                None => out.push(k),
            }
        }
    }

    /// Advances the rolling contacts of the active grasp by Montana's equations.
    pub(super) fn roll_contacts(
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
        let RollBuffers {
            idx,
            states,
            kept: geometry,
            jw,
            fingers: kept,
        } = &mut g.roll;
        idx.clear();
        states.clear();
        geometry.clear();
        let mut fingers = recycle(std::mem::take(kept));
        for (i, c) in g.contacts.iter().enumerate() {
            if c.mode != ContactMode::Rolls && c.slide.is_none() {
                continue;
            }
            let (Some(fi), Some(pi), Some(tip)) = (c.finger, c.patch, c.tip.as_ref()) else {
                continue;
            };
            let fm = &hr.model.fingers()[fi];
            let kin = &hr.state.kinematics[fi];
            // The angular rows of the spatial Jacobian (`spatial_jacobian_of`):
            // column i the axis of revolute joint i, zero for a prismatic one.
            let n = fm.dof();
            let jw_col = |j: usize| match fm.joints[j].kind {
                JointKind::Revolute => kin.axes[j],
                JointKind::Prismatic => Vector3::zeros(),
            };
            // ω_tip = J_ω q̇, for a tip whose rotation is not coupled to its motion.
            let mut angular = || {
                let jw = match jw.take() {
                    Some(m) if m.ncols() == n => jw.insert(m),
                    _ => jw.insert(Matrix3xX::zeros(n)),
                };
                for j in 0..n {
                    jw.set_column(j, &jw_col(j));
                }
                TipConstraint::Angular(&*jw * &hr.state.qd[fi])
            };
            let constraint = if n == 3 {
                // The tip centre's point Jacobian (`point_jacobian_of` at 0).
                let x = kin.tip_point(&Vector3::zeros()).coords;
                let col = |j: usize| match fm.joints[j].kind {
                    JointKind::Revolute => kin.axes[j].cross(&(x - kin.origins[j])),
                    JointKind::Prismatic => kin.axes[j],
                };
                let jv3 = Matrix3::from_columns(&[col(0), col(1), col(2)]);
                let jw3 = Matrix3::from_columns(&[jw_col(0), jw_col(1), jw_col(2)]);
                match jv3.try_inverse() {
                    Some(inv) => TipConstraint::Coupled(jw3 * inv),
                    None => angular(),
                }
            } else {
                angular()
            };
            idx.push(i);
            fingers.push(Finger {
                tip: tip as &dyn Surface,
                object: &g.body.shape.patches()[pi].surface as &dyn Surface,
                motion: match c.slide {
                    Some(u) => FingerMotion::sliding(constraint, u),
                    None => FingerMotion::rolling(constraint),
                },
            });
            states.push(c.state);
            geometry.push((
                c.kept_tip,
                c.kept_object.filter(|(p, _)| *p == pi).map(|(_, k)| k),
            ));
        }
        if fingers.is_empty() {
            *kept = recycle(fingers);
            return Ok(());
        }
        let out = &mut out[..fingers.len()];
        let stepped = rk4_rolling_step_kept(&fingers, states, geometry, &traj, t, h, out);
        *kept = recycle(fingers);
        stepped.map_err(|e| {
            let who = e
                .finger()
                .and_then(|k| idx.get(k))
                .map_or("a", |&i| g.contacts[i].name.as_str());
            RunError::new(
                RunCode::ContactRolling,
                format!("rolling contact `{who}`: {e}"),
                "the contact rolled off its surface patch: shorten the motion or move the contact",
            )
            .at(span)
        })?;
        for (k, &i) in idx.iter().enumerate() {
            let c = &mut g.contacts[i];
            c.state = states[k];
            c.kept_tip = out[k].tip_geometry;
            if let (Some(pi), Some(kg)) = (c.patch, out[k].object_geometry) {
                c.kept_object = Some((pi, kg));
            }
        }
        Ok(())
    }

    /// Normal bounds and joint torque limits of each contact of the active grasp:
    /// `τ = J_pᵀ R f` maps a contact's force components (contact frame) to its
    /// finger's joint torques, J_p the point Jacobian at the contact.
    pub(super) fn contact_limits(
        &self,
        contacts: &[Contact],
    ) -> Result<Vec<ContactLimits>, RunError> {
        let mut out = Vec::new();
        self.contact_limits_into(contacts, &mut out)?;
        Ok(out)
    }

    /// [`Interpreter::contact_limits`] written into `out` (reused from step to step).
    pub(super) fn contact_limits_into(
        &self,
        contacts: &[Contact],
        out: &mut Vec<ContactLimits>,
    ) -> Result<(), RunError> {
        let g = self.grasp.as_ref().expect("active grasp");
        let pose = self.poses[g.object];
        let hand = self.active_hand();
        let n_contacts = g.contacts.len().min(contacts.len());
        out.truncate(n_contacts);
        for (ci, (c, k)) in g.contacts.iter().zip(contacts).enumerate() {
            // The last step's torque map of this contact, refilled when it fits.
            let old = out.get_mut(ci).and_then(|l| l.torque.take());
            let mut l = ContactLimits {
                f_min: c.bounds.min,
                f_max: c.bounds.max,
                torque: None,
            };
            if let (Some(hr), Some(fi)) = (hand, c.finger) {
                let fm = &hr.model.fingers()[fi];
                // Torque maps only for a finger with a finite effort limit.
                if fm.joints.iter().any(|j| j.effort_max.is_finite()) {
                    let (n, dof) = (fm.dof(), k.model.dof());
                    let mut tl = match old {
                        Some(t) if t.jt.shape() == (n, dof) && t.tau_max.len() == n => t,
                        _ => TorqueLimit {
                            jt: DMatrix::zeros(n, dof),
                            tau_max: DVector::zeros(n),
                        },
                    };
                    tl.jt.as_mut_slice().fill(0.0);
                    let kin = &hr.state.kinematics[fi];
                    let p_tip = kin.tip.inverse_transform_point(&c.tip_point.into()).coords;
                    let x = kin.tip_point(&p_tip).coords;
                    let r = (pose.rotation * k.frame.rotation)
                        .to_rotation_matrix()
                        .into_inner();
                    for (i, joint) in fm.joints.iter().enumerate() {
                        // Column i of the point Jacobian J_p (`point_jacobian_of`) …
                        let a = kin.axes[i];
                        let col = match joint.kind {
                            JointKind::Revolute => a.cross(&(x - kin.origins[i])),
                            JointKind::Prismatic => a,
                        };
                        // … is row i of J_pᵀ R, summed in the order `jp.transpose() * r` sums.
                        let jr =
                            |m: usize| col[0] * r[(0, m)] + col[1] * r[(1, m)] + col[2] * r[(2, m)];
                        match k.model {
                            ContactModel::P => tl.jt[(i, 0)] = jr(2),
                            _ => {
                                for m in 0..3 {
                                    tl.jt[(i, m)] = jr(m);
                                }
                            }
                        }
                        let e = joint.effort_max;
                        tl.tau_max[i] = if e.is_finite() { e } else { 1e12 };
                    }
                    l.torque = Some(tl);
                }
            }
            match out.get_mut(ci) {
                Some(slot) => *slot = l,
                None => out.push(l),
            }
        }
        Ok(())
    }

    /// This step's commands, written into `contacts` and `joints` (reused from step
    /// to step): the desired force at each contact (world), and each finger's joints
    /// with the torques τ = J_pᵀ f with which it applies its planned force at its
    /// contact (the Karlsruhe paper §6), J_p the point Jacobian there.
    pub(super) fn commands_into(
        &self,
        contacts: &mut Vec<ContactCommand>,
        joints: &mut Vec<JointCommand>,
    ) {
        let Some(g) = &self.grasp else {
            contacts.clear();
            joints.clear();
            return;
        };
        contacts.resize_with(g.contacts.len(), Default::default);
        for (i, (c, cmd)) in g.contacts.iter().zip(contacts.iter_mut()).enumerate() {
            cmd.force = g
                .forces
                .as_ref()
                .map(|f| self.poses[g.object].rotation * f.forces[i])
                .unwrap_or_default();
            cmd.point = c.world_point;
            cmd.normal = c.world_normal;
        }
        let Some(h) = self.active_hand() else {
            joints.clear();
            return;
        };
        joints.resize_with(h.state.q.len(), Default::default);
        for ((q, qd), cmd) in h.state.q.iter().zip(&h.state.qd).zip(joints.iter_mut()) {
            cmd.q.clear();
            cmd.q.extend_from_slice(q.as_slice());
            cmd.qdot.clear();
            cmd.qdot.extend_from_slice(qd.as_slice());
            cmd.tau.clear();
            cmd.tau.resize(q.len(), 0.0);
        }
        if g.forces.is_none() {
            return;
        }
        for (c, cmd) in g.contacts.iter().zip(contacts.iter()) {
            let Some(fi) = c.finger else { continue };
            let fm = &h.model.fingers()[fi];
            let kin = &h.state.kinematics[fi];
            let p_tip = kin.tip.inverse_transform_point(&c.tip_point.into()).coords;
            // τ = J_pᵀ f column by column (`point_jacobian_of(…).tr_mul(f)`).
            let x = kin.tip_point(&p_tip).coords;
            for (j, (t, joint)) in joints[fi].tau.iter_mut().zip(&fm.joints).enumerate() {
                let a = kin.axes[j];
                let col = match joint.kind {
                    JointKind::Revolute => a.cross(&(x - kin.origins[j])),
                    JointKind::Prismatic => a,
                };
                *t += col.dot(&cmd.force);
            }
        }
    }

    /// [`Interpreter::commands_into`] into new vectors.
    #[cfg(test)]
    pub(super) fn commands(&self) -> (Vec<ContactCommand>, Vec<JointCommand>) {
        let (mut c, mut j) = (Vec::new(), Vec::new());
        self.commands_into(&mut c, &mut j);
        (c, j)
    }

    /// The world of the active grasp as move `m` begins, for its backend to build
    /// itself from.
    pub(super) fn world(&self, m: &program::Move) -> World {
        let g = self
            .grasp
            .as_ref()
            .expect("a move runs on an established grasp");
        let obj = &self.program.objects[g.object];
        let pose = self.poses[g.object];
        World {
            t: self.t,
            dt: self.program.settings.timestep_s,
            gravity: Vector3::from(self.program.settings.gravity_m_s2),
            object: WorldObject {
                body: g.body.clone(),
                mass_kg: obj.mass_kg,
                center_of_mass: Vector3::from(obj.center_of_mass_m),
                inertia: world::inertia_of(obj),
                pose,
            },
            fixtures: Rc::clone(&g.fixtures),
            hand: self.active_hand().map(|h| WorldHand {
                model: h.model.clone(),
                q: h.state.q.clone(),
                qdot: h.state.qd.clone(),
            }),
            contacts: g
                .contacts
                .iter()
                .map(|c| WorldContact {
                    name: c.name.clone(),
                    finger: c.finger,
                    mu: c.mu,
                    point: c.world_point,
                    normal: c.world_normal,
                })
                .collect(),
            squeeze_n: match &m.force {
                Some(ForceSpec::Internal { lambda_n }) => lambda_n.first().copied(),
                _ => None,
            },
        }
    }
}

/// Contact point and inward normal of a contact in the object's script frame.
pub(super) fn contact_in_object(g: &ActiveGrasp, c: &GraspContact) -> (Vector3<f64>, Vector3<f64>) {
    match c.patch {
        Some(pi) if c.mode == ContactMode::Rolls || c.slide.is_some() => {
            let s = &g.body.shape.patches()[pi].surface;
            let at = |geo: &LocalGeometry| {
                (
                    (g.body.offset * nalgebra::Point3::from(geo.point)).coords,
                    -(g.body.offset.rotation * geo.normal()),
                )
            };
            match c.kept_object_at(pi, &c.state.eta_o) {
                Some(geo) => at(geo),
                None => match s.geometry(&c.state.eta_o) {
                    Ok(geo) => at(&geo),
                    Err(_) => (c.point, c.normal_in),
                },
            }
        }
        _ => (c.point, c.normal_in),
    }
}

/// The tip's velocity over the object `v` (contact-frame x, y at the declared
/// `point` with inward normal `normal_in`, the frame of `Contact::new`) in the
/// patch's Gauss frame C_o at `eta` (x, y): the components the slide keeps while
/// it goes (the Karlsruhe paper §3.4).
fn slide_in_patch(
    body: &Body,
    pi: usize,
    eta: &nalgebra::Vector2<f64>,
    point: Vector3<f64>,
    normal_in: Vector3<f64>,
    v: [f64; 2],
) -> Vector2<f64> {
    let frame = crate::contact::frame_from_normal(point, normal_in).rotation;
    let u_obj = frame * Vector3::new(v[0], v[1], 0.0);
    let u_solid = body.offset.rotation.inverse() * u_obj;
    match body.shape.patches()[pi].surface.geometry(eta) {
        Ok(go) => {
            let t = go.frame.transpose() * u_solid;
            Vector2::new(t.x, t.y)
        }
        Err(_) => Vector2::new(v[0], v[1]),
    }
}

/// The unit direction (object's script frame) in which the tip of a sliding
/// contact slides over the object now: its slide turned from C_o at η_o; `None`
/// for a contact that sticks.
pub(super) fn slide_in_object(g: &ActiveGrasp, c: &GraspContact) -> Option<Vector3<f64>> {
    let u = c.slide?;
    let pi = c.patch?;
    let go = c
        .object_geometry(&g.body.shape.patches()[pi].surface, pi, &c.state.eta_o)
        .ok()?;
    let u_obj = g.body.offset.rotation * (go.frame * Vector3::new(u.x, u.y, 0.0));
    let n = u_obj.norm();
    (n > 0.0).then(|| u_obj / n)
}

/// The unit direction ŝ in which the object slides relative to the finger at a
/// sliding contact, in the axes of its force frame `k` (x, y): minus the tip's
/// slide ([`slide_in_object`]); `None` for a contact that sticks.
fn sliding_direction(g: &ActiveGrasp, c: &GraspContact, k: &Contact) -> Option<Vector2<f64>> {
    let t = k.frame.rotation.inverse() * slide_in_object(g, c)?;
    let s = -Vector2::new(t.x, t.y);
    let n = s.norm();
    (n > 0.0).then(|| s / n)
}

/// World points of contacts without fingers (analysis grasps).
pub(super) fn update_fixed(g: &mut ActiveGrasp, pose: &Pose) {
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
pub(super) fn project_fingers(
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
        let ik = &mut hr.ik[fi];
        solve_ik_in(
            ik,
            fm,
            &IkTarget::Position(target.into()),
            &Vector3::zeros(),
            &hr.state.q[fi],
            &opts,
        )
        .map_err(|e| ik_error(e, span, fm))?;
        let qd = &mut hr.state.qd[fi];
        match step {
            // (q_new − q) / h, in place.
            Some(h) if h > 0.0 && qd.len() == ik.q().len() => {
                let q = hr.state.q[fi].as_slice();
                for ((v, q_new), q) in qd.as_mut_slice().iter_mut().zip(ik.q().as_slice()).zip(q) {
                    *v = (q_new - q) / h;
                }
            }
            Some(h) if h > 0.0 => *qd = (ik.q() - &hr.state.q[fi]) / h,
            _ => *qd = DVector::zeros(ik.q().len()),
        }
        // The finger's kinematics from the solve's last iterate (no pass of their
        // own): the rolling contacts, the torque maps and the trace read them until
        // the next projection, whose solve starts from the chain `ik` kept.
        hr.state
            .set_q_solved(&hr.model, fi, ik)
            .map_err(|e| hand_error(e, span))?;
        let kin = &hr.state.kinematics[fi];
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
                    RunCode::ContactFingertip,
                    format!("`{}`'s contact left its fingertip: {e}", c.name),
                    "the finger turned too far relative to the object: shorten the motion or move the contact",
                )
                .at(span)
            })?;
            tip.check(&eta_f, 1e-9).map_err(|e| {
                RunError::new(
                    RunCode::ContactFingertip,
                    format!("`{}`'s contact left its fingertip hemisphere: {e}", c.name),
                    "the finger turned too far relative to the object: shorten the motion or move the contact",
                )
                .at(span)
            })?;
            c.state.eta_f = eta_f;
            c.kept_tip = tip.geometry(&eta_f).ok().map(|geometry| KeptGeometry {
                eta: eta_f,
                geometry,
            });
            let fo = match c.kept_object_at(pi, &c.state.eta_o) {
                Some(go) => Some(go.frame),
                None => g.body.shape.patches()[pi]
                    .surface
                    .geometry(&c.state.eta_o)
                    .ok()
                    .map(|go| go.frame),
            };
            if let (Some(kf), Some(fo)) = (&c.kept_tip, fo) {
                let rf = kin.tip.rotation.to_rotation_matrix().into_inner() * kf.geometry.frame;
                let ro = solid_pose.rotation.to_rotation_matrix().into_inner() * fo;
                c.state.psi = contact_angle(&rf, &ro);
            }
        }
    }
    Ok(())
}

/// A hand failure as a run error at `span`.
pub(super) fn hand_error(e: HandError, span: Span) -> RunError {
    RunError::new(RunCode::Hand, e.to_string(), "check the hand").at(span)
}

#[cfg(test)]
mod tests {
    use crate::interp::trace::NullSink;
    use crate::interp::{Interpreter, RunOptions};

    /// The commanded joint torques τ = J_pᵀ f are the torques the torque check maps
    /// from the contact-frame forces (J_pᵀ R f), summed per finger.
    #[test]
    fn commanded_torques_are_the_checked_ones() {
        let text = "use hand karlsruhe
set timestep = 10 ms
object peg = cylinder(radius = 6 mm, height = 60 mm) {
    mass = 40 g
    pose = at (0, 0, -150) mm
}
grasp peg with karlsruhe {
    f1: PF at surface(angle = 270 deg, z = 10 mm) mu = 0.5
    f2: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5
    f3: PF at surface(angle = 150 deg, z = 10 mm) mu = 0.5
    normal_force <= 10 N
}
FREE_MOVE translate (0, 0, -1) mm in 0.05 s
    force internal (1, 1, 1) N
";
        let program = dexl_lang::check_source("t.dex", text).expect("checks");
        let mut interp = Interpreter::new(program, RunOptions::default());
        let rep = interp.run(&mut NullSink);
        assert!(rep.ok(), "{:?}", rep.error);
        let (_, joints) = interp.commands();
        let contacts = interp.contacts_obj();
        let g = interp.grasp.as_ref().expect("a grasp");
        let sol = g.forces.as_ref().expect("forces");
        let hand = interp.active_hand().expect("a hand");
        let mut expected: Vec<Vec<f64>> = hand.state.q.iter().map(|q| vec![0.0; q.len()]).collect();
        for (i, (c, k)) in g.contacts.iter().zip(&contacts).enumerate() {
            let fi = c.finger.expect("fingers");
            let fm = &hand.model.fingers()[fi];
            let kin = &hand.state.kinematics[fi];
            let p_tip = kin.tip.inverse_transform_point(&c.tip_point.into()).coords;
            let jp = crate::hand::jacobian::point_jacobian_of(fm, kin, &p_tip);
            let r = (interp.poses[g.object].rotation * k.frame.rotation).to_rotation_matrix();
            let f = nalgebra::Vector3::new(sol.f[3 * i], sol.f[3 * i + 1], sol.f[3 * i + 2]);
            let tau = jp.transpose() * (r * f);
            for (e, t) in expected[fi].iter_mut().zip(tau.iter()) {
                *e += t;
            }
        }
        let mut any = 0.0_f64;
        for (cmd, exp) in joints.iter().zip(&expected) {
            for (a, b) in cmd.tau.iter().zip(exp) {
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
                any = any.max(a.abs());
            }
        }
        assert!(any > 1e-4, "the squeeze needs torque: {any} N·m");
    }
}
