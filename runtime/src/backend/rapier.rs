//! The rapier backend (docs/design.md §5, docs/running.md "The physical model"): the
//! grasped object a dynamic rigid body of rapier3d-f64 with the script's mass, centre
//! of mass and inertia, the fixtures fixed colliders of the same shapes, gravity on,
//! Coulomb friction, stiff contacts; each grasp contact a force-controlled ball
//! fingertip of the finger's tip radius.
//!
//! The finger is modelled at its tip (not as a multibody chain): each step the tip is
//! pushed with the planned contact force plus a PD on the planned tip trajectory
//! (the tip centre fixed in the commanded object frame) and its own weight, and the
//! joint torques τ = J_pᵀ F that force needs at the commanded joint angles are
//! saturated at the hand's torque limits (the force is scaled down until every
//! joint is within its limit). That is the finger's joint-space impedance law seen
//! at the tip; the links' own dynamics are not simulated. The ball turns with the
//! object it holds (its orientation fixed on the object, as a PF contact at a fixed
//! point): a ball that did not turn would drive the object's twist at
//! (r_object + r_tip) / r_object times the planned rate. The force command is the
//! plan's, turned from the planned contact normal to the one measured in the last
//! step (the finger controls its force in the contact frame it senses), unfiltered: a low-pass filter on it (tried: 5 ms, to blend a new move's
//! plan in) lags the fingertip PD and rocks the peg about its horizontal axes with
//! a growing amplitude (0.01° at 1 s, 5° at 4.7 s of a 10 s hold); the jump at a
//! move boundary is absorbed by judging slip on sustained sliding instead.
//!
//! Measured, not planned: the force of each fingertip on the object is its momentum
//! balance (applied force and weight minus m·a: the sum of the solver's normal and
//! Coulomb friction impulses on the tip, per dt); its normal part is read from the
//! contact manifold (normal impulse / dt); the fixtures' wrench on the object from
//! their manifolds (the step's total normal impulse and the last substep's
//! world-space friction impulse times the substeps, / dt); slip is sustained sliding of the tip
//! over the object at the contact (the sliding speed low-pass filtered over
//! [`RapierParams::slip_s`] above [`RapierParams::slip_speed`]). A compliant move yields:
//! the tips' springs press the object towards its plan with the move's stiffness K
//! (the commanded pose x + K_f⁻¹ K (x_plan − x)), and each tip gives back its share
//! of the measured environment wrench that the planned forces push against, so the
//! object yields by K⁻¹ w_env.

use nalgebra::{Matrix3, Matrix6, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};
use rapier3d_f64::math::{Pose as RPose, Vector as RVec};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, FrictionModel, Group,
    InteractionGroups, InteractionTestMode, MassProperties, PhysicsWorld, RigidBodyBuilder,
    RigidBodyHandle, RigidBodyType, SharedShape, SpringCoefficients,
};

use super::rapier_chains::{self, Chain};
use super::{
    Backend, BackendError, BackendKind, ContactSensor, JointSensor, Sensors, Settle, StepCommand,
    World,
};
use crate::geometry::to_parry;
use crate::hand::kinematics::tip_pose;
use crate::hand::{jacobian::point_jacobian, HandModel};
use crate::math::{Pose, Twist, Wrench};

/// The physical parameters of the rapier world (docs/running.md lists them and how
/// they were chosen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RapierParams {
    /// Contact softness: natural frequency (Hz) of the contact constraint.
    pub contact_hz: f64,
    /// Contact softness: damping ratio.
    pub contact_zeta: f64,
    /// Penetration the contact solver leaves uncorrected (m).
    pub allowed_penetration: f64,
    /// Distance at which contacts are predicted (m).
    pub prediction: f64,
    /// Fingertip position gain (N/m).
    pub kp: f64,
    /// Fingertip velocity gain (N·s/m).
    pub kd: f64,
    /// Mass of each fingertip body (kg).
    pub tip_mass: f64,
    /// Tip radius where the grasp has no hand (m).
    pub default_tip_radius: f64,
    /// Friction coefficient between the object and the fixtures.
    pub fixture_mu: f64,
    /// Time the fingers squeeze with the object held before the first step (s).
    pub squeeze_s: f64,
    /// Time the object is then left to the fingers before the first step (s).
    pub release_s: f64,
    /// Sliding speed above which a contact slips (m/s), compared with the sliding
    /// speed low-pass filtered over [`RapierParams::slip_s`].
    pub slip_speed: f64,
    /// Time constant of the sliding-speed filter (s): a contact slips when it slides
    /// for several of these, not on one step's transient.
    pub slip_s: f64,
    /// How a finger of the hand is modelled.
    pub fingers: Fingers,
    /// Time constant of the low-pass filter on a chain hand's yield K⁻¹ w_env in
    /// a compliant move (s).
    pub chain_yield_s: f64,
}

/// How the rapier backend models a finger of the hand (a contact without a finger
/// is always a force-controlled ball).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fingers {
    /// A force-controlled ball at the fingertip, its torques τ = J_pᵀ F checked.
    Tips,
    /// A torque-controlled multibody chain of the hand's links (`rapier_chains`).
    Chains,
}

impl Default for RapierParams {
    fn default() -> Self {
        Self {
            contact_hz: 500.0,
            contact_zeta: 1.0,
            allowed_penetration: 1e-5,
            prediction: 1e-4,
            kp: 2000.0,
            kd: 4.0,
            tip_mass: 0.010,
            default_tip_radius: 0.005,
            fixture_mu: 0.2,
            squeeze_s: 0.02,
            release_s: 0.03,
            slip_speed: 1e-3,
            slip_s: 0.005,
            fingers: Fingers::Tips,
            chain_yield_s: 0.05,
        }
    }
}

/// One fingertip: a dynamic ball driven by a force.
struct Tip {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// The finger that makes the contact, when a hand does.
    finger: Option<usize>,
    /// The tip centre in the object's frame.
    centre_obj: Vector3<f64>,
    /// The tip's orientation in the object's frame: it turns with the finger, which
    /// holds it fixed on the commanded object.
    rot_obj: UnitQuaternion<f64>,
    /// Sliding speed over the object, low-pass filtered (m/s).
    sliding: f64,
    /// Velocity before the last step (m/s).
    vel_before: Vector3<f64>,
    /// Force applied in the last step (N).
    applied: Vector3<f64>,
    /// Steps in a row at a torque limit.
    saturated: usize,
    /// The contact normal measured in the last step (out of the object, towards
    /// the tip centre), while the tip touches the object.
    normal: Option<Vector3<f64>>,
    /// The joint most over its limit in the last saturated step and by how much.
    worst: (usize, f64),
    /// The finger's multibody chain (an index into `chains`), when it has one.
    chain: Option<usize>,
}

impl Tip {
    /// A tip at rest, its centre and orientation fixed on the object.
    fn new(
        body: RigidBodyHandle,
        collider: ColliderHandle,
        finger: Option<usize>,
        centre_obj: Vector3<f64>,
        rot_obj: UnitQuaternion<f64>,
        chain: Option<usize>,
    ) -> Self {
        Self {
            body,
            collider,
            finger,
            centre_obj,
            rot_obj,
            sliding: 0.0,
            vel_before: Vector3::zeros(),
            applied: Vector3::zeros(),
            saturated: 0,
            normal: None,
            worst: (0, 0.0),
            chain,
        }
    }
}

/// The rapier world.
pub struct RapierBackend {
    world: PhysicsWorld,
    params: RapierParams,
    object: RigidBodyHandle,
    object_collider: ColliderHandle,
    fixtures: Vec<ColliderHandle>,
    tips: Vec<Tip>,
    chains: Vec<Chain>,
    hand: Option<HandModel>,
    gravity: Vector3<f64>,
    dt: f64,
    t: f64,
    settle: Option<Settle>,
    env: Wrench,
    /// Per tip, in a compliant move: the force that gives back the planned forces'
    /// share of the environment's wrench (see `RapierBackend::commanded`).
    give_back: Vec<Vector3<f64>>,
    /// A chain hand's yield from the plan in a compliant move (filtered K⁻¹ w_env).
    yielded: Vector6<f64>,
}

/// Steps in a row at a torque limit that make a saturation failure.
pub const SATURATION_STEPS: usize = 20;

fn rv(v: &Vector3<f64>) -> RVec {
    RVec::new(v.x, v.y, v.z)
}

fn nv(v: RVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn from_rapier(p: &RPose) -> Pose {
    let q = p.rotation;
    Pose::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// A contact's planned force turned from its planned normal onto the normal sensed
/// in the last step (the finger's force control acts in the contact frame it senses).
fn sensed_frame_force(sensed: Option<Vector3<f64>>, c: &super::ContactCommand) -> Vector3<f64> {
    match (sensed, c.normal.try_normalize(1e-12)) {
        (Some(nm), Some(np)) => {
            UnitQuaternion::rotation_between(&np, &nm).map_or(c.force, |r| r * c.force)
        }
        _ => c.force,
    }
}

fn xd_of(p: &Pose) -> Vector3<f64> {
    p.translation.vector
}

fn finite(p: &Pose) -> bool {
    p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

/// The least-squares contact forces, at the commanded contact points, whose wrench
/// about `com` is `w` (G f = w, f = Gᵀ (G Gᵀ)⁻¹ w); none when G has not rank 6.
fn give_back(cmd: &StepCommand<'_>, com: &Vector3<f64>, w: &Vector6<f64>) -> Vec<Vector3<f64>> {
    let n = cmd.contacts.len();
    let mut g = nalgebra::DMatrix::zeros(6, 3 * n);
    for (i, c) in cmd.contacts.iter().enumerate() {
        let r = c.point - com;
        g.view_mut((0, 3 * i), (3, 3))
            .copy_from(&Matrix3::identity());
        g.view_mut((3, 3 * i), (3, 3)).copy_from(&r.cross_matrix());
    }
    let ggt = &g * g.transpose();
    let Some(inv) = ggt.try_inverse() else {
        return Vec::new();
    };
    let f = g.transpose() * (inv * nalgebra::DVector::from_column_slice(w.as_slice()));
    (0..n)
        .map(|i| Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]))
        .collect()
}

/// The points of a manifold the solver used this step (the others keep stale impulses).
pub(super) fn solved(
    m: &rapier3d_f64::geometry::ContactManifold,
) -> impl Iterator<Item = &rapier3d_f64::parry::query::TrackedContact<rapier3d_f64::geometry::ContactData>>
{
    m.data.solver_contacts.iter().filter_map(move |c| {
        let id = (c.contact_id[0] & 0x7fff_ffff) as usize;
        m.points.get(id)
    })
}

const TIPS: Group = Group::GROUP_1;
const OBJECT: Group = Group::GROUP_2;
const FIXTURES: Group = Group::GROUP_3;

impl RapierBackend {
    /// The rapier world of `world` with the default parameters.
    pub fn from_world(world: &World) -> Result<Self, BackendError> {
        Self::with_params(world, RapierParams::default())
    }

    /// The rapier world of `world` with `params`.
    pub fn with_params(world: &World, params: RapierParams) -> Result<Self, BackendError> {
        if !(world.dt > 0.0 && world.dt.is_finite()) {
            return Err(BackendError::Unsupported {
                reason: format!(
                    "the rapier backend needs a positive timestep, not {} s",
                    world.dt
                ),
                help: "set timestep = 1 ms".into(),
            });
        }
        let mut pw = PhysicsWorld::new();
        pw.gravity = rv(&world.gravity);
        let ip = &mut pw.integration_parameters;
        ip.dt = world.dt;
        // The length unit stays 1 m: it also scales the largest corrective velocity,
        // which at 1 mm (3 mm/s) lets a pushed fingertip sink into the object.
        ip.normalized_allowed_linear_error = params.allowed_penetration;
        ip.normalized_prediction_distance = params.prediction;
        ip.contact_softness = SpringCoefficients::new(params.contact_hz, params.contact_zeta);
        ip.static_contact_softness =
            SpringCoefficients::new(params.contact_hz, params.contact_zeta);
        ip.friction_model = FrictionModel::Coulomb;
        ip.contact_recycling = false;
        ip.contact_clustering = false;
        // Every manifold recomputed every step (see `rapier_manifolds`).
        pw.narrow_phase
            .set_query_dispatcher(super::rapier_manifolds::FreshManifolds);

        let o = &world.object;
        let (shape, solid_from_collider) = o.body.shape.collider();
        let local = o.body.offset * solid_from_collider;
        let inertia: Matrix3<f64> = o.inertia;
        let mprops = MassProperties::with_inertia_matrix(
            rv(&o.center_of_mass),
            o.mass_kg,
            rapier3d_f64::math::Matrix::from_cols(
                rv(&inertia.column(0).into()),
                rv(&inertia.column(1).into()),
                rv(&inertia.column(2).into()),
            ),
        );
        let object = pw.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_parry(&o.pose))
                .additional_mass_properties(mprops)
                .can_sleep(false),
        );
        let object_collider = pw.insert_collider(
            ColliderBuilder::new(shape.clone())
                .position(to_parry(&local))
                .density(0.0)
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    OBJECT,
                    TIPS | FIXTURES,
                    InteractionTestMode::And,
                )),
            Some(object),
        );
        let mut fixtures = Vec::new();
        for f in world.fixtures.fixtures.iter() {
            let (shape, solid_from_collider) = f.body.shape.collider();
            let pose = f.pose * f.body.offset * solid_from_collider;
            fixtures.push(
                pw.insert_collider(
                    ColliderBuilder::new(shape.clone())
                        .position(to_parry(&pose))
                        .friction(params.fixture_mu)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .restitution(0.0)
                        .collision_groups(InteractionGroups::new(
                            FIXTURES,
                            OBJECT,
                            InteractionTestMode::And,
                        )),
                    None,
                ),
            );
        }
        let inv = o.pose.inverse();
        let mut tips = Vec::new();
        let mut chains: Vec<Chain> = Vec::new();
        for c in &world.contacts {
            let radius = match (&world.hand, c.finger) {
                (Some(h), Some(fi)) => h.model.fingers()[fi].tip.radius,
                _ => params.default_tip_radius,
            };
            let centre = c.point + c.normal.normalize() * radius;
            // The ball turns as its finger's last link: it starts at its orientation.
            let turned = match (&world.hand, c.finger) {
                (Some(h), Some(fi)) => {
                    h.q.get(fi)
                        .and_then(|q| tip_pose(&h.model.fingers()[fi], q).ok())
                        .map_or_else(UnitQuaternion::identity, |t| t.rotation)
                }
                _ => UnitQuaternion::identity(),
            };
            let tip_collider = || {
                ColliderBuilder::new(SharedShape::ball(radius))
                    .density(0.0)
                    .friction(c.mu)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        TIPS,
                        OBJECT,
                        InteractionTestMode::And,
                    ))
            };
            if let (Fingers::Chains, Some(h), Some(fi)) = (params.fingers, &world.hand, c.finger) {
                let fm = &h.model.fingers()[fi];
                let q = h.q.get(fi).filter(|q| q.len() == fm.dof());
                let (Some(q), true, false) =
                    (q, radius > 0.0, chains.iter().any(|ch| ch.finger == fi))
                else {
                    return Err(BackendError::Unsupported {
                        reason: format!(
                            "finger `{}` cannot be a multibody chain: it needs a fingertip radius, its joint positions and one contact of its own",
                            fm.name
                        ),
                        help: "give the finger a hemispherical tip and one contact, or run with `use backend rapier(fingers = tips)`".into(),
                    });
                };
                let (ch, collider) = Chain::build(&mut pw, fi, fm, q, tip_collider())?;
                let body = *ch.links.last().expect("a finger has joints");
                let turned = rapier_chains::tip_rotation(&ch, q);
                tips.push(Tip::new(
                    body,
                    collider,
                    c.finger,
                    (inv * nalgebra::Point3::from(centre)).coords,
                    inv.rotation * turned,
                    Some(chains.len()),
                ));
                chains.push(ch);
                continue;
            }
            let body = pw.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_parry(&Pose::from_parts(
                        Translation3::from(centre),
                        turned,
                    )))
                    .additional_mass_properties(MassProperties::new(
                        RVec::ZERO,
                        params.tip_mass,
                        RVec::splat(0.4 * params.tip_mass * radius * radius),
                    ))
                    // The tip's orientation is the finger's, set each step
                    // (`drive`): contacts do not turn it.
                    .lock_rotations()
                    .gyroscopic_forces_enabled(false)
                    .can_sleep(false),
            );
            let collider = pw.insert_collider(tip_collider(), Some(body));
            tips.push(Tip::new(
                body,
                collider,
                c.finger,
                (inv * nalgebra::Point3::from(centre)).coords,
                inv.rotation * turned,
                None,
            ));
        }
        Ok(Self {
            world: pw,
            params,
            object,
            object_collider,
            fixtures,
            tips,
            chains,
            hand: world.hand.as_ref().map(|h| h.model.clone()),
            gravity: world.gravity,
            dt: world.dt,
            t: world.t,
            settle: None,
            env: Wrench::zero(),
            give_back: Vec::new(),
            yielded: Vector6::zeros(),
        })
    }

    /// The object's pose in the physics.
    pub fn object_pose(&self) -> Pose {
        from_rapier(self.world.bodies[self.object].position())
    }

    /// Pushes each tip towards its place on the commanded object with its planned
    /// force, saturated at the joints' torque limits.
    fn drive(&mut self, cmd: &StepCommand<'_>, pose: &Pose, twist: &Twist) {
        let local_com = self.world.bodies[self.object]
            .mass_properties()
            .local_mprops
            .local_com;
        let com = pose * nalgebra::Point3::from(nv(local_com));
        let held = from_rapier(self.world.bodies[self.object].position());
        let p = self.params;
        let h = self.world.integration_parameters.dt;
        for (i, tip) in self.tips.iter_mut().enumerate() {
            // The tip's place is fixed on the commanded object, its orientation on the
            // object it holds: a PF contact at a fixed point does not roll over the
            // object. (Turned with the commanded object instead, the balls of a
            // compliant move spun against the object they held whenever the
            // commanded pose moved off it, and slid over it.)
            let goal = Pose::from_parts(
                Translation3::from((pose * nalgebra::Point3::from(tip.centre_obj)).coords),
                held.rotation * tip.rot_obj,
            );
            let extra = self
                .give_back
                .get(i)
                .copied()
                .unwrap_or_else(Vector3::zeros);
            if let (Some(ci), Some(fi)) = (tip.chain, tip.finger) {
                let ch = &mut self.chains[ci];
                let n = ch.model.dof();
                let (q_plan, tau_plan) = match cmd.joints.get(fi) {
                    Some(j) if j.q.len() == n => {
                        (nalgebra::DVector::from_column_slice(&j.q), j.tau.as_slice())
                    }
                    _ => (ch.state(&self.world).0, &[][..]),
                };
                // The interpreter's joint positions project the fingers onto the
                // *measured* object: a PD on them alone would hold the object
                // wherever it is. The joints are commanded to put the tip centre at
                // its place on the commanded object (one Gauss–Newton step from
                // the interpreter's positions, which are near), and to move it with
                // the commanded object's velocity there, through the same Jacobian.
                // (The interpreter's joint velocities are those of its projection:
                // they follow the measured object, and as the desired velocity and
                // the difference quotient of the dynamics feed-forward they closed
                // a loop that turned all three base joints the same way: the peg
                // 8° off its plan 6 ms into a hold.)
                // A chain's ball is fixed on its link and rolls over the object as
                // the finger turns: its centre's place on the object is the one the
                // interpreter's rolling contact gives (contact point plus the tip
                // radius along the normal, on the object as held), carried with
                // the commanded object. (Kept at the grasped place, the fingers
                // pushed the rolling peg 2 mm ahead of its plan in a 10 mm move.)
                let radius = self.world.colliders[tip.collider]
                    .shape()
                    .as_ball()
                    .map_or(0.0, |b| b.radius);
                let centre = match cmd.contacts.get(i) {
                    Some(c) => {
                        let on_held = held.inverse()
                            * nalgebra::Point3::from(c.point + c.normal.normalize() * radius);
                        (pose * on_held).coords
                    }
                    None => xd_of(&goal),
                };
                let here = rapier_chains::tip_centre(ch, &q_plan);
                let dq = ch.joint_shift(&q_plan, &(centre - here));
                let vd = twist.linear + twist.angular.cross(&(centre - com.coords));
                let qd_plan = ch.joint_shift(&(&q_plan + &dq), &vd);
                ch.drive(
                    &mut self.world,
                    &q_plan,
                    &qd_plan,
                    tau_plan,
                    &dq,
                    &extra,
                    &self.gravity,
                    h,
                );
                tip.saturated = ch.saturated;
                tip.worst = ch.worst;
                continue;
            }
            let rb = &mut self.world.bodies[tip.body];
            let x = nv(rb.translation());
            let v = nv(rb.linvel());
            let xd = nalgebra::Point3::from(goal.translation.vector);
            let vd = twist.linear + twist.angular.cross(&(xd - com));
            // The tip turns with its finger: the angular velocity that brings it to
            // its orientation on the commanded object by the step's end.
            let r = rb.rotation();
            let now = UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z));
            let turn = (goal.rotation * now.inverse()).scaled_axis() / h;
            rb.set_angvel(rv(&turn), true);
            // The finger's force control acts in the contact frame it senses: the
            // planned force turned from the planned normal to the measured one. (A
            // force kept along the planned normal while the tip rolls ahead of its
            // planned point pushes the tip on around a convex object: on the peg,
            // 3 × 7 N of squeeze make a negative yaw stiffness of N ρ per tip,
            // 0.28 N·m/rad, which a compliant move's 0.05 N·m/rad cannot hold.)
            let planned = cmd
                .contacts
                .get(i)
                .map_or(Vector3::zeros(), |c| sensed_frame_force(tip.normal, c));
            let target = planned + extra;
            let mut f =
                target + (xd.coords - x) * p.kp + (vd - v) * p.kd - self.gravity * p.tip_mass;
            let mut at_limit = false;
            if let (Some(h), Some(fi), Some(j)) = (
                &self.hand,
                tip.finger,
                tip.finger.and_then(|fi| cmd.joints.get(fi)),
            ) {
                let fm = &h.fingers()[fi];
                if j.q.len() == fm.dof() {
                    let q = nalgebra::DVector::from_column_slice(&j.q);
                    if let Ok(jac) = point_jacobian(fm, &q, &Vector3::zeros()) {
                        let tau = jac.tr_mul(&f);
                        let (mut s, mut worst) = (0.0, (0, 0.0));
                        for (k, (t, jt)) in tau.iter().zip(fm.joints.iter()).enumerate() {
                            if t.abs() / jt.effort_max > s {
                                s = t.abs() / jt.effort_max;
                                worst = (k, t.abs() - jt.effort_max);
                            }
                        }
                        if s > 1.0 {
                            f /= s;
                            at_limit = true;
                            tip.worst = worst;
                        }
                    }
                }
            }
            tip.saturated = if at_limit { tip.saturated + 1 } else { 0 };
            tip.vel_before = v;
            tip.applied = f;
            rb.reset_forces(false);
            rb.add_force(rv(&f), true);
        }
    }

    /// The commanded pose: the plan, or in a compliant move the pose at which the
    /// fingertips' springs press the object towards its plan with the move's
    /// stiffness K instead of their own: x_c = x + K_f⁻¹ K (x_plan − x), K_f the
    /// object stiffness of the tips' position gains (object stiffness control). In
    /// equilibrium the environment's wrench is K (x_plan − x): the pose yields by
    /// K⁻¹ w_env. (Yielding by the *measured* K⁻¹ w_env through a filter closes a loop
    /// of gain K_f / K, 60 sideways for the peg, which chatters on a stiff contact.)
    fn commanded(&mut self, cmd: &StepCommand<'_>) -> Pose {
        self.give_back.clear();
        let Some(k) = cmd.stiffness else {
            return cmd.object_pose;
        };
        let ob = &self.world.bodies[self.object];
        let now = from_rapier(ob.position());
        let com = nv(ob.center_of_mass());
        let plan = cmd.object_pose;
        let local_com = (now.inverse() * nalgebra::Point3::from(com)).coords;
        let com_plan = (plan * nalgebra::Point3::from(local_com)).coords;
        let w = &self.env;
        let m_com = w.moment - (com - now.translation.vector).cross(&w.force);
        let w_env = Vector6::new(w.force.x, w.force.y, w.force.z, m_com.x, m_com.y, m_com.z);
        if !self.chains.is_empty() {
            // Chains yield by the measured environment's wrench, K⁻¹ w_env low-pass
            // filtered over `chain_yield_s`, from the plan (admittance), and give
            // nothing back. The tips' law below assumes that a tip turns with the
            // object it holds, as a tip model's ball does; a chain's ball is fixed
            // on its link, and a finger that follows the object's turn moves its
            // ball by (r + ρ)/r times the object's surface, dragging the object
            // further round: a free-space twist under 50 N·mm/rad turned the peg 5°
            // off its plan in 38 ms.
            let a = cmd.dt / (self.params.chain_yield_s + cmd.dt);
            let target = k.try_inverse().map_or(Vector6::zeros(), |ki| ki * w_env);
            self.yielded += (target - self.yielded) * a;
            let d = self.yielded;
            let rot =
                UnitQuaternion::from_scaled_axis(Vector3::new(d[3], d[4], d[5])) * plan.rotation;
            let origin = com_plan + Vector3::new(d[0], d[1], d[2]) - rot * local_com;
            return Pose::from_parts(Translation3::from(origin), rot);
        }
        let Some(kf_inv) = self.tip_stiffness(&com).try_inverse() else {
            return cmd.object_pose;
        };
        let turn = (plan.rotation * now.rotation.inverse()).scaled_axis();
        let dev = Vector6::new(
            com_plan.x - com.x,
            com_plan.y - com.y,
            com_plan.z - com.z,
            turn.x,
            turn.y,
            turn.z,
        );
        // The planned contact forces balance the environment's wrench as last
        // measured (the interpreter plans for the load as sensed): left alone that is
        // an integrator that holds the object on its plan against any contact. Each
        // tip gives its share back (the least-squares forces at the contact points
        // whose wrench is w_env), so the fingers' net wrench is K (x_plan − x).
        // (Given back through the tips' springs, by moving the commanded pose, the
        // impulses of a contact, which alternate from step to step, turned the balls
        // by up to 0.5° a step and slid them over the object.)
        self.give_back = give_back(cmd, &com, &w_env);
        let d = kf_inv * (k * dev);
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(d[3], d[4], d[5])) * now.rotation;
        // The commanded centre of mass, and the origin placed from it.
        let com_cmd = com + Vector3::new(d[0], d[1], d[2]);
        let origin = com_cmd - rot * local_com;
        Pose::from_parts(Translation3::from(origin), rot)
    }

    /// The object stiffness (about `com`, world axes) of the tips' position gains,
    /// each ball tip held at a point fixed on the commanded object (a hand of
    /// chains yields otherwise, see [`RapierBackend::commanded`]).
    fn tip_stiffness(&self, com: &Vector3<f64>) -> Matrix6<f64> {
        let mut kf = Matrix6::zeros();
        let kt = Matrix3::identity() * self.params.kp;
        for tip in &self.tips {
            // K_t at r from the centre of mass, as an object stiffness:
            // [K_t, −K_t [r]×; [r]× K_t, −[r]× K_t [r]×].
            let rx = (nv(self.world.bodies[tip.body].translation()) - com).cross_matrix();
            let k_rx = kt * rx;
            let mut k = Matrix6::zeros();
            k.fixed_view_mut::<3, 3>(0, 0).copy_from(&kt);
            k.fixed_view_mut::<3, 3>(0, 3).copy_from(&-k_rx);
            k.fixed_view_mut::<3, 3>(3, 0).copy_from(&(rx * kt));
            k.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-rx * k_rx));
            kf += k;
        }
        kf
    }

    /// One physics step with the tips driven towards `pose` moving at `twist`.
    fn advance(
        &mut self,
        cmd: &StepCommand<'_>,
        pose: &Pose,
        twist: &Twist,
    ) -> Result<(), BackendError> {
        self.drive(cmd, pose, twist);
        self.world.step();
        let p = self.object_pose();
        if !finite(&p) {
            return Err(BackendError::Diverged { t: self.t });
        }
        Ok(())
    }

    /// Squeezes with the object held, then lets it go to the fingers.
    fn settle_with(&mut self, cmd: &StepCommand<'_>) -> Result<(), BackendError> {
        let start = self.object_pose();
        let hold = |s: &mut Self, ty| s.world.bodies[s.object].set_body_type(ty, true);
        let n_squeeze = (self.params.squeeze_s / self.dt).ceil() as usize;
        let n_release = (self.params.release_s / self.dt).ceil() as usize;
        hold(self, RigidBodyType::Fixed);
        for _ in 0..n_squeeze {
            self.advance(cmd, &start, &Twist::zero())?;
        }
        hold(self, RigidBodyType::Dynamic);
        for _ in 0..n_release {
            self.advance(cmd, &start, &Twist::zero())?;
        }
        let end = self.object_pose();
        self.settle = Some(Settle {
            time_s: (n_squeeze + n_release) as f64 * self.dt,
            drift_m: (end.translation.vector - start.translation.vector).norm(),
            turn_rad: (end.rotation * start.rotation.inverse()).angle(),
        });
        Ok(())
    }

    fn sense(&mut self, cmd: &StepCommand<'_>, dt: f64) -> Sensors {
        let ob = &self.world.bodies[self.object];
        let pose = from_rapier(ob.position());
        let com = nv(ob.center_of_mass());
        let v = nv(ob.linvel());
        let w = nv(ob.angvel());
        let origin = pose.translation.vector;
        let mut contacts = Vec::with_capacity(self.tips.len());
        for i in 0..self.tips.len() {
            let tip = &self.tips[i];
            let rb = &self.world.bodies[tip.body];
            // The ball's centre (a chain's ball sits on its last link, off the body origin).
            let xt = nv(self.world.colliders[tip.collider].position().translation);
            // A chain's tip: the manifold's impulses. A ball tip: its momentum
            // balance, what the object pushed on it, reversed.
            let (force, normal_n, normal, point) = if tip.chain.is_some() {
                rapier_chains::tip_force(&self.world, tip.collider, self.object_collider, dt)
            } else {
                let force = tip.applied + self.gravity * self.params.tip_mass
                    - (nv(rb.linvel()) - tip.vel_before) * (self.params.tip_mass / dt);
                let mut normal_n = 0.0;
                let mut normal = Vector3::zeros();
                let mut point = None;
                if let Some(pair) = self
                    .world
                    .narrow_phase
                    .contact_pair(tip.collider, self.object_collider)
                {
                    for m in pair.manifolds() {
                        let imp: f64 = solved(m).map(|p| p.data.impulse).sum();
                        if imp > 0.0 {
                            normal_n += imp / dt;
                            normal = nv(m.data.normal);
                            let c1 = &self.world.colliders[pair.collider1];
                            if let Some(p) = solved(m).next() {
                                point = Some(nv(c1.position().transform_point(p.local_p1)));
                            }
                        }
                    }
                }
                (force, normal_n, normal, point)
            };
            let n = if normal.norm() > 0.0 {
                normal.normalize()
            } else {
                Vector3::zeros()
            };
            let tangential = force - n * force.dot(&n);
            let cp = point.unwrap_or(xt);
            // Out of the object towards the tip centre (the manifold's normal has
            // the pair's order; the contact point and the centre do not).
            let measured_normal = point.and_then(|p| (xt - p).try_normalize(1e-12));
            let v_obj = v + w.cross(&(cp - com));
            let rel = nv(rb.velocity_at_point(rv(&cp))) - v_obj;
            let slip_velocity = rel - n * rel.dot(&n);
            // Slip is sustained sliding: the sliding speed filtered over `slip_s`
            // above `slip_speed` (one step's transient is not a slip).
            let a = dt / (self.params.slip_s + dt);
            let speed = if normal_n > 0.0 {
                slip_velocity.norm()
            } else {
                0.0
            };
            let tip = &mut self.tips[i];
            tip.normal = measured_normal;
            tip.sliding += (speed - tip.sliding) * a;
            let slipping = normal_n > 0.0 && tip.sliding > self.params.slip_speed;
            contacts.push(ContactSensor {
                force,
                moment: Vector3::zeros(),
                normal_n,
                tangential_n: tangential.norm(),
                slip_velocity,
                slipping,
            });
        }
        let substeps = self.world.integration_parameters.num_solver_iterations as f64;
        let mut fixture_wrenches = vec![Wrench::zero(); self.fixtures.len()];
        for (fi, &fc) in self.fixtures.iter().enumerate() {
            let Some(pair) = self
                .world
                .narrow_phase
                .contact_pair(fc, self.object_collider)
            else {
                continue;
            };
            let sign = if pair.collider1 == self.object_collider {
                -1.0
            } else {
                1.0
            };
            let c1 = &self.world.colliders[pair.collider1];
            for m in pair.manifolds() {
                let n = nv(m.data.normal);
                for p in solved(m) {
                    // The step's total normal impulse, and the last substep's
                    // friction impulse times the substeps (the solver keeps no
                    // world-space total of friction), per dt.
                    let f = (n * p.data.impulse + nv(p.data.warmstart_tangent_world) * substeps)
                        * (sign / dt);
                    let at = nv(c1.position().transform_point(p.local_p1));
                    fixture_wrenches[fi] =
                        fixture_wrenches[fi] + Wrench::force_at(f, &(at - origin));
                }
            }
        }
        let env = fixture_wrenches.iter().fold(Wrench::zero(), |a, b| a + *b);
        self.env = env;
        // A chain's joints as measured; the others as commanded.
        let mut joints: Vec<JointSensor> = cmd
            .joints
            .iter()
            .map(|j| JointSensor {
                q: j.q.clone(),
                qdot: j.qdot.clone(),
                tau: Vec::new(),
            })
            .collect();
        for ch in &self.chains {
            if let Some(j) = joints.get_mut(ch.finger) {
                let (q, qd) = ch.state(&self.world);
                j.q = q.iter().copied().collect();
                j.qdot = qd.iter().copied().collect();
                j.tau = ch.applied(&self.world).iter().copied().collect();
            }
        }
        Sensors {
            t: self.t,
            object_pose: pose,
            object_twist: Twist {
                linear: v,
                angular: w,
            },
            env_wrench: env,
            fixture_wrenches,
            env_contacts: Vec::new(),
            contacts,
            joints,
            probes: Vec::new(),
        }
    }

    /// The fingers at a torque limit for more than [`SATURATION_STEPS`] steps.
    fn saturation(&self) -> Option<BackendError> {
        let tip = self.tips.iter().find(|t| t.saturated > SATURATION_STEPS)?;
        Some(BackendError::Saturated {
            t: self.t,
            finger: tip.finger.unwrap_or(0),
            steps: tip.saturated,
            joint: tip.worst.0,
            excess: tip.worst.1,
        })
    }
}

impl Backend for RapierBackend {
    fn name(&self) -> &'static str {
        "rapier"
    }

    fn is_physical(&self) -> bool {
        true
    }

    fn contacts_roll(&self) -> bool {
        !self.chains.is_empty()
    }

    fn kind(&self) -> BackendKind {
        BackendKind::Dynamic
    }

    fn settle(&self) -> Option<Settle> {
        self.settle
    }

    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Sensors, BackendError> {
        if self.settle.is_none() {
            self.settle_with(cmd)?;
        }
        let h = cmd.dt;
        if h > 1e-12 {
            // A short last step (a move's duration is not a multiple of dt) is its own.
            self.world.integration_parameters.dt = h;
            let pose = self.commanded(cmd);
            let run = self.advance(cmd, &pose, &cmd.object_twist);
            self.world.integration_parameters.dt = self.dt;
            self.t = cmd.t;
            run?;
            if let Some(e) = self.saturation() {
                return Err(e);
            }
            return Ok(self.sense(cmd, h));
        }
        // A zero-length step (a guarded move that stops at its start): no motion.
        self.t = cmd.t;
        Ok(self.sense(cmd, self.dt))
    }
}

#[cfg(test)]
#[path = "rapier_tests.rs"]
mod tests;
