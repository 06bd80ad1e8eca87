//! Rolling and slipping fingertips (the Karlsruhe paper §3.3–3.4): integrates Montana's contact
//! equations ([`super::kinematics`]) for several fingers at once with one RK4 step,
//! then puts every contact back onto the constraint, and returns the new fingertip
//! frames the hand's inverse kinematics must reach.
//!
//! Symbols kept from the papers: η_f, η_o, ψ (contact coordinates, Montana §3 /
//! the Karlsruhe paper §3.3 η_i, ξ_i, ϑ_i), (v, ω) the relative twist, v_x, v_y the sliding
//! velocity of the Karlsruhe paper §3.4.
//!
//! # API for the interpreter, per step and per finger
//!
//! *Object-driven rolling* ([`rk4_rolling_step`]): the object's motion is known
//! (a [`Trajectory`]: pose and twist at any time, world frame, twist = velocity of the
//! object origin and angular velocity, as [`crate::math::ScrewMotion::velocity_at`]),
//! and each finger says how its tip may turn ([`TipConstraint`]) and how fast it
//! slips ([`FingerMotion::slip`], zero = rolling without slipping). The contact point
//! then follows from the object: the fingertip's material point at the contact moves
//! with the object's (minus the slip), its normal stays opposite the object's. RK4
//! advances (η_f, η_o, ψ) over [t, t + h]; then the fingertip frame is rebuilt from
//! the contact ([`fingertip_pose`]): tip point = object point and normals opposite
//! hold to rounding. The result per finger ([`FingerStep`]) is the new state, the
//! fingertip pose and twist (world) for the hand IK, the contact point and normal.
//!
//! *Both motions known* ([`rk4_relative_step`]): the fingertip's motion is also given
//! (e.g. from the hand's forward kinematics); the relative twist drives the contact
//! equations, and [`super::kinematics::project`] re-solves the contact for the end poses
//! (tangential residual ≤ 1e-10 m; the normal gap, fixed by the poses, is reported).
//!
//! Setting up: [`super::kinematics::initial_contact`] finds (η_f, η_o, ψ) from a
//! fingertip pose and an object pose that touch; [`fingertip_pose`] is its inverse.
//!
//! Both steps write into caller-provided slices and allocate nothing.

use nalgebra::{Matrix3, Point3, Vector2, Vector3};

use super::kinematics::{
    geo, montana_rates_r, project, r_psi3, r_psi3_sc, wrap_angle, ContactError, ContactRates,
    ContactState,
};
use crate::geometry::{Coords, LocalGeometry, Surface};
use crate::math::{hat, Pose, ScrewMotion, Twist};

/// A rigid-body motion: pose and twist (world axes; `linear` = velocity of the body
/// origin) at time t. Closures `Fn(f64) -> (Pose, Twist)` are trajectories.
pub trait Trajectory {
    /// Pose and twist at time `t`.
    fn at(&self, t: f64) -> (Pose, Twist);
}

impl<F: Fn(f64) -> (Pose, Twist)> Trajectory for F {
    fn at(&self, t: f64) -> (Pose, Twist) {
        self(t)
    }
}

/// A screw motion from its start pose, t measured from the start of the motion.
#[derive(Debug, Clone, PartialEq)]
pub struct ScrewTrajectory<'a> {
    /// The motion.
    pub motion: &'a ScrewMotion,
    /// Pose at t = 0.
    pub start: Pose,
}

impl Trajectory for ScrewTrajectory<'_> {
    fn at(&self, t: f64) -> (Pose, Twist) {
        self.motion.motion_at(&self.start, t)
    }
}

/// A body at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtRest(pub Pose);

impl Trajectory for AtRest {
    fn at(&self, _t: f64) -> (Pose, Twist) {
        (self.0, Twist::zero())
    }
}

/// How a fingertip may turn while its contact point follows the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TipConstraint {
    /// The tip moves rigidly with the object: no rolling (ω_tip = ω_object).
    Fixed,
    /// The tip's angular velocity (world, rad/s) is given, e.g. zero for a tip that
    /// keeps its orientation, or from the finger Jacobian and the last joint rates.
    Angular(Vector3<f64>),
    /// The tip's angular velocity is `A v` with v the velocity of the fingertip frame
    /// origin (world): for a 3-joint finger A = J_ω J_v⁻¹ at the current joints.
    Coupled(Matrix3<f64>),
}

/// One finger's contact for [`rk4_rolling_step`].
#[derive(Debug, Clone, Copy)]
pub struct Finger<'a> {
    /// The fingertip surface in fingertip-frame coordinates.
    pub tip: &'a dyn Surface,
    /// The object patch it touches, in object coordinates.
    pub object: &'a dyn Surface,
    /// How it turns and slips.
    pub motion: FingerMotion,
}

/// How a finger moves relative to the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerMotion {
    /// Rotation freedom of the tip.
    pub tip: TipConstraint,
    /// Sliding velocity (m/s) of the object relative to the tip at the contact, in
    /// the tip's contact frame L_f (x, y); zero = rolling without slipping.
    pub slip: Vector2<f64>,
    /// Sliding velocity (m/s) of the tip over the object at the contact, in the
    /// object's contact frame C_o = the Gauss frame F_o at η_o (x, y; the Karlsruhe
    /// paper §3.4): a slide that keeps its direction on the object's surface
    /// coordinates while L_f turns. It is turned into L_f with the state's ψ at each
    /// stage and adds −(it) to `slip` (object relative to tip).
    pub slide_o: Vector2<f64>,
}

impl FingerMotion {
    /// Rolling without slipping under `tip`.
    pub fn rolling(tip: TipConstraint) -> Self {
        Self {
            tip,
            slip: Vector2::zeros(),
            slide_o: Vector2::zeros(),
        }
    }

    /// Sliding over the object at `slide_o` (C_o axes, tip relative to object) under `tip`.
    pub fn sliding(tip: TipConstraint, slide_o: Vector2<f64>) -> Self {
        Self {
            tip,
            slip: Vector2::zeros(),
            slide_o,
        }
    }

    /// The slip (object relative to tip, L_f axes) at contact angle ψ: `slip`
    /// minus `slide_o` turned from C_o into L_f (x_Lf = x_o cos ψ − y_o sin ψ,
    /// y_Lf = −x_o sin ψ − y_o cos ψ).
    pub fn slip_at(&self, psi: f64) -> Vector2<f64> {
        let (sn, cs) = psi.sin_cos();
        self.slip_at_sc(sn, cs)
    }

    /// [`FingerMotion::slip_at`] from `(sin ψ, cos ψ)`, for a caller that has them.
    fn slip_at_sc(&self, sn: f64, cs: f64) -> Vector2<f64> {
        let u = self.slide_o;
        self.slip - Vector2::new(u.x * cs - u.y * sn, -u.x * sn - u.y * cs)
    }
}

/// A surface's local geometry at the coordinates η it was evaluated at, kept by a
/// caller that evaluates the same surface at the same η again: the rolling step
/// returns the geometry at each contact's end state ([`FingerStep::tip_geometry`],
/// [`FingerStep::object_geometry`]) and takes it back for its next first stage
/// ([`rk4_rolling_step_kept`]). It is used only at exactly its η (bit for bit),
/// where it is what the surface's `geometry` gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeptGeometry {
    /// Where it was evaluated.
    pub eta: Coords,
    /// `surface.geometry(&eta)`.
    pub geometry: LocalGeometry,
}

impl KeptGeometry {
    /// The kept geometry if it was evaluated at exactly `eta` (bit for bit).
    pub fn at(&self, eta: &Coords) -> Option<&LocalGeometry> {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        (same(self.eta.x, eta.x) && same(self.eta.y, eta.y)).then_some(&self.geometry)
    }
}

/// `surface`'s geometry at `eta`: `kept`'s when it was evaluated there, else the
/// surface's, evaluated into `fresh` and read there (not copied out).
fn geometry_or_kept<'a>(
    surface: &dyn Surface,
    kept: Option<&'a KeptGeometry>,
    eta: &Coords,
    fresh: &'a mut Option<LocalGeometry>,
) -> Result<&'a LocalGeometry, ContactError> {
    match kept.and_then(|k| k.at(eta)) {
        Some(g) => Ok(g),
        None => Ok(fresh.insert(surface.geometry(eta).map_err(geo)?)),
    }
}

/// The outcome of a step for one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerStep {
    /// Contact coordinates at t + h (wrapped into the charts' domains).
    pub state: ContactState,
    /// `world_from_tip` at t + h.
    pub tip_pose: Pose,
    /// The fingertip's twist at t + h (world; linear = velocity of the tip origin).
    pub tip_twist: Twist,
    /// Contact point (world).
    pub point: Vector3<f64>,
    /// Outward object normal at the contact (world).
    pub normal: Vector3<f64>,
    /// |tip surface point − object surface point| (m).
    pub residual: f64,
    /// Signed normal gap (m): 0 by construction for rolling steps, from the poses for
    /// relative steps.
    pub gap: f64,
    /// The tip surface's geometry at `state.eta_f` (rolling steps; `None` for
    /// relative steps, which do not evaluate it).
    pub tip_geometry: Option<KeptGeometry>,
    /// The object patch's geometry at `state.eta_o`.
    pub object_geometry: Option<KeptGeometry>,
}

impl Default for FingerStep {
    fn default() -> Self {
        Self {
            state: ContactState::default(),
            tip_pose: Pose::identity(),
            tip_twist: Twist::zero(),
            point: Vector3::zeros(),
            normal: Vector3::z(),
            residual: 0.0,
            gap: 0.0,
            tip_geometry: None,
            object_geometry: None,
        }
    }
}

/// `world_from_tip` that realises the contact `state` on the object at `object_pose`:
/// L_f is built on the object side and the tip frame placed so that c_f(η_f) lies on
/// it with n_f = −n_o.
pub fn fingertip_pose<F: Surface + ?Sized, O: Surface + ?Sized>(
    tip: &F,
    object: &O,
    object_pose: &Pose,
    state: &ContactState,
) -> Result<Pose, ContactError> {
    let gf = tip.geometry(&state.eta_f).map_err(geo)?;
    let go = object.geometry(&state.eta_o).map_err(geo)?;
    let (p, r) = tip_pose_parts(
        object_pose,
        &gf.point,
        &gf.frame,
        &go.point,
        &go.frame,
        state.psi,
    );
    Ok(super::kinematics::pose_from(p, r))
}

/// (p_tip, R_tip) in world from the two Gauss frames: R_Lf = R_o F_o diag(R_ψ, −1),
/// R_tip = R_Lf F_fᵀ, p_tip = p_c − R_tip c_f.
fn tip_pose_parts(
    object_pose: &Pose,
    cf: &Vector3<f64>,
    ff: &Matrix3<f64>,
    co: &Vector3<f64>,
    fo: &Matrix3<f64>,
    psi: f64,
) -> (Vector3<f64>, Matrix3<f64>) {
    let ro = object_pose.rotation.to_rotation_matrix().into_inner();
    let pc = (object_pose * Point3::from(*co)).coords;
    let r_lf = ro * fo * r_psi3(psi);
    let r_tip = r_lf * ff.transpose();
    (pc - r_tip * cf, r_tip)
}

/// The object's state at one instant, with its rotation as a matrix.
#[derive(Clone, Copy)]
struct ObjectAt {
    rot: Matrix3<f64>,
    origin: Vector3<f64>,
    twist: Twist,
}

impl ObjectAt {
    fn new(pose: &Pose, twist: Twist) -> Self {
        Self {
            rot: pose.rotation.to_rotation_matrix().into_inner(),
            origin: pose.translation.vector,
            twist,
        }
    }
}

/// Rates of one finger under object-driven rolling at one instant, its surfaces'
/// geometry taken from `kept` where it was evaluated at `s`.
fn rolling_rates(
    finger: &Finger<'_>,
    s: &ContactState,
    obj: &ObjectAt,
    kept: (Option<&KeptGeometry>, Option<&KeptGeometry>),
) -> Result<ContactRates, ContactError> {
    let (mut fresh_f, mut fresh_o) = (None, None);
    let gf = geometry_or_kept(finger.tip, kept.0, &s.eta_f, &mut fresh_f)?;
    let go = geometry_or_kept(finger.object, kept.1, &s.eta_o, &mut fresh_o)?;
    let (rates, _) = rolling_rates_at(finger, s.psi.sin_cos(), gf, go, obj, true)?;
    Ok(rates)
}

/// Rates (if `with_rates`) and the tip twist from evaluated local geometries at
/// a state whose ψ has `(sn, cs) = ψ.sin_cos()`, evaluated once by the caller for
/// each use of ψ.
fn rolling_rates_at(
    finger: &Finger<'_>,
    (sn, cs): (f64, f64),
    gf: &crate::geometry::LocalGeometry,
    go: &crate::geometry::LocalGeometry,
    obj: &ObjectAt,
    with_rates: bool,
) -> Result<(ContactRates, Twist), ContactError> {
    let twist = &obj.twist;
    // R_Lf = R_o F_o diag(R_ψ, −1), column by column.
    let ro_fo = obj.rot * go.frame;
    let (xo, yo) = (ro_fo.column(0), ro_fo.column(1));
    let r_lf = Matrix3::from_columns(&[xo * cs - yo * sn, -(xo * sn) - yo * cs, -ro_fo.column(2)]);
    let coupled = matches!(finger.motion.tip, TipConstraint::Coupled(_));
    let slip = finger.motion.slip_at_sc(sn, cs);
    // The tip's linear velocity is needed for the output twist and for the coupling.
    let (w_tip, v_tip) = if !with_rates || coupled {
        let pc = obj.rot * go.point + obj.origin;
        // Object material point at the contact, and the tip's (object minus slip).
        let v_obj_c = twist.point_velocity(&(pc - obj.origin));
        let slip3 = Vector3::new(slip.x, slip.y, 0.0);
        let v_tip_c = v_obj_c - r_lf * slip3;
        // r = tip origin − contact point = −R_tip c_f = −R_Lf (F_fᵀ c_f).
        let r = -(r_lf * (gf.frame.transpose() * gf.point));
        match finger.motion.tip {
            TipConstraint::Fixed => (twist.angular, v_tip_c + twist.angular.cross(&r)),
            TipConstraint::Angular(w) => (w, v_tip_c + w.cross(&r)),
            TipConstraint::Coupled(a) => {
                // v = v_c + (A v) × r  ⇔  (I + [r]× A) v = v_c.
                let m = Matrix3::identity() + hat(&r) * a;
                let v = m
                    .try_inverse()
                    .ok_or_else(|| ContactError::CouplingSingular {
                        finger: 0,
                        det: m.determinant(),
                    })?
                    * v_tip_c;
                (a * v, v)
            }
        }
    } else {
        let w = match finger.motion.tip {
            TipConstraint::Fixed => twist.angular,
            TipConstraint::Angular(w) => w,
            // Unreachable: `coupled` took the branch above.
            TipConstraint::Coupled(_) => twist.angular,
        };
        (w, Vector3::zeros())
    };
    let rates = if with_rates {
        // Montana's (v, ω): the tip's twist relative to the object, in L_f.
        let w_m = r_lf.transpose() * (w_tip - twist.angular);
        let v_m = -slip;
        let r2 = nalgebra::Matrix2::new(cs, -sn, -sn, -cs);
        montana_rates_r(gf, go, &r2, &v_m, &w_m)?
    } else {
        ContactRates::default()
    };
    Ok((rates, Twist::new(v_tip, w_tip)))
}

fn check_lengths(n: usize, s: usize, o: usize) -> Result<(), ContactError> {
    if n == s && n == o {
        Ok(())
    } else {
        Err(ContactError::LengthMismatch {
            fingers: n,
            states: s,
            outputs: o,
        })
    }
}

/// Tolerance (chart units) by which a contact may pass its patch's edge.
pub const DOMAIN_TOL: f64 = 1e-9;

/// Wraps a state into its charts' domains and fails if it left a patch.
fn settle(
    tip: &dyn Surface,
    obj: &dyn Surface,
    s: &ContactState,
) -> Result<ContactState, ContactError> {
    let eta_f = tip.domain().wrap(&s.eta_f);
    let eta_o = obj.domain().wrap(&s.eta_o);
    tip.check(&eta_f, DOMAIN_TOL).map_err(geo)?;
    obj.check(&eta_o, DOMAIN_TOL).map_err(geo)?;
    Ok(ContactState {
        eta_f,
        eta_o,
        psi: wrap_angle(s.psi),
    })
}

/// One RK4 step of object-driven rolling/slipping for all fingers, from `t` to
/// `t + h`: updates `states` and writes each finger's [`FingerStep`] into `out`.
/// On error `states` is left unchanged and the error names the finger.
pub fn rk4_rolling_step<T: Trajectory + ?Sized>(
    fingers: &[Finger<'_>],
    states: &mut [ContactState],
    object: &T,
    t: f64,
    h: f64,
    out: &mut [FingerStep],
) -> Result<(), ContactError> {
    rk4_rolling_step_kept(fingers, states, &[], object, t, h, out)
}

/// [`rk4_rolling_step`] with geometry kept from before: `kept[i]` is finger `i`'s
/// (tip, object) geometry evaluated on its own two surfaces (a previous step's
/// [`FingerStep::tip_geometry`] and [`FingerStep::object_geometry`], or the
/// caller's own evaluation), used for the first stage where its η is the state's
/// bit for bit, so that the result is the same as without it. `kept` may be
/// shorter than `fingers` (empty: nothing kept).
pub fn rk4_rolling_step_kept<T: Trajectory + ?Sized>(
    fingers: &[Finger<'_>],
    states: &mut [ContactState],
    kept: &[(Option<KeptGeometry>, Option<KeptGeometry>)],
    object: &T,
    t: f64,
    h: f64,
    out: &mut [FingerStep],
) -> Result<(), ContactError> {
    check_lengths(fingers.len(), states.len(), out.len())?;
    let (p0, v0) = object.at(t);
    let (pm, vm) = object.at(t + 0.5 * h);
    let (p1, v1) = object.at(t + h);
    let (o0, om, o1) = (
        ObjectAt::new(&p0, v0),
        ObjectAt::new(&pm, vm),
        ObjectAt::new(&p1, v1),
    );
    for (i, f) in fingers.iter().enumerate() {
        // Written into `out[i]` in place (its last statement: on error it is left
        // as it was), not returned and copied there.
        let run = |out: &mut FingerStep| -> Result<(), ContactError> {
            let s = states[i];
            let k0 = kept
                .get(i)
                .map_or((None, None), |(a, b)| (a.as_ref(), b.as_ref()));
            let k1 = rolling_rates(f, &s, &o0, k0)?;
            let k2 = rolling_rates(f, &s.advanced(&k1, 0.5 * h), &om, (None, None))?;
            let k3 = rolling_rates(f, &s.advanced(&k2, 0.5 * h), &om, (None, None))?;
            let k4 = rolling_rates(f, &s.advanced(&k3, h), &o1, (None, None))?;
            let next = ContactState {
                eta_f: s.eta_f + (k1.eta_f + 2.0 * (k2.eta_f + k3.eta_f) + k4.eta_f) * (h / 6.0),
                eta_o: s.eta_o + (k1.eta_o + 2.0 * (k2.eta_o + k3.eta_o) + k4.eta_o) * (h / 6.0),
                psi: s.psi + (k1.psi + 2.0 * (k2.psi + k3.psi) + k4.psi) * (h / 6.0),
            };
            let next = settle(f.tip, f.object, &next)?;
            // Projection: rebuild the tip frame from the contact at t + h.
            let gf = f.tip.geometry(&next.eta_f).map_err(geo)?;
            let go = f.object.geometry(&next.eta_o).map_err(geo)?;
            let sc = next.psi.sin_cos();
            let r_lf = o1.rot * go.frame * r_psi3_sc(sc);
            let rt = r_lf * gf.frame.transpose();
            let point = o1.rot * go.point + o1.origin;
            let pt = point - rt * gf.point;
            let (_, tip_twist) = rolling_rates_at(f, sc, &gf, &go, &o1, false)?;
            let tip_point = pt + rt * gf.point;
            *out = FingerStep {
                state: next,
                tip_pose: super::kinematics::pose_from(pt, rt),
                tip_twist,
                point,
                normal: o1.rot * go.normal(),
                residual: (tip_point - point).norm(),
                gap: 0.0,
                tip_geometry: Some(KeptGeometry {
                    eta: next.eta_f,
                    geometry: gf,
                }),
                object_geometry: Some(KeptGeometry {
                    eta: next.eta_o,
                    geometry: go,
                }),
            };
            Ok(())
        };
        run(&mut out[i]).map_err(|e| e.at_finger(i))?;
    }
    for (s, o) in states.iter_mut().zip(out.iter()) {
        *s = o.state;
    }
    Ok(())
}

/// One finger for [`rk4_relative_step`]: surfaces and the fingertip's own motion.
#[derive(Clone, Copy)]
pub struct DrivenFinger<'a> {
    /// Fingertip surface (fingertip coordinates).
    pub tip: &'a dyn Surface,
    /// Object patch (object coordinates).
    pub object: &'a dyn Surface,
    /// The fingertip frame's motion (world).
    pub motion: &'a dyn Trajectory,
}

/// The object's twist relative to the tip at the contact of `s`, in L_f axes.
pub fn relative_twist<F: Surface + ?Sized>(
    tip: &F,
    s: &ContactState,
    tip_pose: &Pose,
    tip_twist: &Twist,
    object_pose: &Pose,
    object_twist: &Twist,
) -> Result<Twist, ContactError> {
    let gf = tip.geometry(&s.eta_f).map_err(geo)?;
    let rt = tip_pose.rotation.to_rotation_matrix().into_inner();
    let r_lf = rt * gf.frame;
    let pc = (tip_pose * Point3::from(gf.point)).coords;
    let vo = object_twist.point_velocity(&(pc - object_pose.translation.vector));
    let vf = tip_twist.point_velocity(&(pc - tip_pose.translation.vector));
    Ok(Twist::new(
        r_lf.transpose() * (vo - vf),
        r_lf.transpose() * (object_twist.angular - tip_twist.angular),
    ))
}

/// One RK4 step when both the object's and each fingertip's motions are known:
/// integrates the contact equations under the relative twist, then projects onto
/// the contact at the end poses. `out[i].gap` reports any normal gap the given poses
/// imply (inconsistent motions), `out[i].residual` the remaining point mismatch.
pub fn rk4_relative_step<T: Trajectory + ?Sized>(
    fingers: &[DrivenFinger<'_>],
    states: &mut [ContactState],
    object: &T,
    t: f64,
    h: f64,
    out: &mut [FingerStep],
) -> Result<(), ContactError> {
    check_lengths(fingers.len(), states.len(), out.len())?;
    let obj = [object.at(t), object.at(t + 0.5 * h), object.at(t + h)];
    for (i, f) in fingers.iter().enumerate() {
        let run = || -> Result<FingerStep, ContactError> {
            let tipm = [f.motion.at(t), f.motion.at(t + 0.5 * h), f.motion.at(t + h)];
            let rate = |s: &ContactState, k: usize| -> Result<ContactRates, ContactError> {
                let rel = relative_twist(f.tip, s, &tipm[k].0, &tipm[k].1, &obj[k].0, &obj[k].1)?;
                super::kinematics::contact_rates(f.tip, f.object, s, &rel)
            };
            let s = states[i];
            let k1 = rate(&s, 0)?;
            let k2 = rate(&s.advanced(&k1, 0.5 * h), 1)?;
            let k3 = rate(&s.advanced(&k2, 0.5 * h), 1)?;
            let k4 = rate(&s.advanced(&k3, h), 2)?;
            let next = ContactState {
                eta_f: s.eta_f + (k1.eta_f + 2.0 * (k2.eta_f + k3.eta_f) + k4.eta_f) * (h / 6.0),
                eta_o: s.eta_o + (k1.eta_o + 2.0 * (k2.eta_o + k3.eta_o) + k4.eta_o) * (h / 6.0),
                psi: s.psi + (k1.psi + 2.0 * (k2.psi + k3.psi) + k4.psi) * (h / 6.0),
            };
            let (pf, vf) = tipm[2];
            let (po, _) = obj[2];
            let proj = project(f.tip, f.object, &(pf.inverse() * po), &next)?;
            let next = settle(f.tip, f.object, &proj.state)?;
            let go = f.object.geometry(&next.eta_o).map_err(geo)?;
            let ro = po.rotation.to_rotation_matrix().into_inner();
            Ok(FingerStep {
                state: next,
                tip_pose: pf,
                tip_twist: vf,
                point: (po * Point3::from(go.point)).coords,
                normal: ro * go.normal(),
                residual: proj.residual,
                gap: proj.gap,
                tip_geometry: None,
                object_geometry: Some(KeptGeometry {
                    eta: next.eta_o,
                    geometry: go,
                }),
            })
        };
        out[i] = run().map_err(|e| e.at_finger(i))?;
    }
    for (s, o) in states.iter_mut().zip(out.iter()) {
        *s = o.state;
    }
    Ok(())
}
