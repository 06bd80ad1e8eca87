//! The rapier backend's fingers as multibody chains (docs/running.md "The physical
//! model", "The fingers"): each finger of the hand a rapier multibody rooted at a
//! fixed body at its base, one link body per joint with the link's mass, centre of
//! mass and inertia ([`servo::with_default_masses`] where the hand gives none), one
//! revolute or prismatic multibody joint per joint with the hand's axis and limits,
//! and the fingertip a ball collider of the hand's tip radius on the last link.
//!
//! Joints are torque-controlled: each step
//! τ = τ_plan + RNEA(q_d, q̇_d, q̈_d) + K_p (q_d − q) + K_d (q̇_d − q̇), saturated at
//! each joint's torque limit, where τ_plan = Jᵀ f_planned is the interpreter's (the
//! planned contact forces at the planned contact points), q_d and q̇_d the plan's
//! joint trajectory (q̈_d its difference quotient), the RNEA the hand's
//! ([`rnea`]: gravity and the links' own dynamics as feed-forward) and the gains
//! the hand's ([`servo::gains`]). The feed-forward is applied explicitly: multibody
//! joints have no torque setter, and a joint torque is applied as equal and opposite
//! torques on the two links it joins (a prismatic joint's force as equal and
//! opposite forces at the child's centre of mass), which is exact. The PD is each
//! joint's multibody motor (force-based, limited to the torque the feed-forward
//! leaves under the limit), which rapier's solver integrates implicitly: no gain is
//! too high for the step. A new force plan's step of τ_plan (more than
//! [`PLAN_JUMP`] of a joint's limit in one step) is blended in over
//! [`PLAN_BLEND_S`]. Rapier's default joint damping is removed (the PD's is the
//! only damping), the hand's armature is the multibody's.
//!
//! Measured: the joint positions and velocities are the multibody's coordinates;
//! the applied torques are the saturated feed-forward plus the motor's PD at the
//! step's end, within its share of the limit; the fingertip's force on the object is
//! read from the tip–object manifold, the step's total normal impulse and total
//! friction impulse (the solver's tangent impulses in its own tangent basis, which
//! is a function of the normal, rebuilt here) per dt.

use nalgebra::{DVector, Matrix3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::Vector as RVec;
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, GenericJointBuilder, JointAxesMask, JointAxis, MassProperties,
    MotorModel, MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use super::BackendError;
use crate::geometry::to_parry;
use crate::hand::kinematics::chain;
use crate::hand::servo::{self, JointGains};
use crate::hand::{point_jacobian, rnea, FingerModel, JointKind};
use crate::math::Pose;

/// A step of a joint's planned torque (Jᵀ f_planned) larger than this fraction of
/// its torque limit is a new force plan, not the plan's own motion: a move's first
/// plan or a re-plan. A plan that changed this fast for real (10 torque limits a
/// second at 1 ms) would not be trackable anyway.
const PLAN_JUMP: f64 = 0.01;
/// Time constant with which a new plan's step is blended in (s). The fingers
/// respond to a step with their own dynamics, each at its own pace: stepped at once,
/// the squeeze of `examples/peg_in_hole.dex` going from 6.7 to 8.4 N between its
/// approach and its guarded move pushed the peg sideways at 5 mm/s in one step and
/// slid a fingertip over it.
const PLAN_BLEND_S: f64 = 0.03;

/// Smallest principal inertia of a link body (kg·m² per kg of its mass): a thin
/// rod has none about its own axis, which the multibody cannot invert.
const MIN_GYRATION_M2: f64 = 1e-6;

/// One finger as a multibody.
pub(super) struct Chain {
    /// The finger's index in the hand.
    pub(super) finger: usize,
    /// The finger as simulated (masses filled in): the RNEA's model.
    pub(super) model: FingerModel,
    /// Its joint gains.
    pub(super) gains: Vec<JointGains>,
    /// Link bodies, base outwards.
    pub(super) links: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    /// Joint positions at which the chain was built: its coordinates' origin.
    q0: DVector<f64>,
    /// The feed-forward torques applied in the last step (N·m or N), saturated.
    ff: DVector<f64>,
    /// The torque each joint's motor had left under its limit in the last step.
    room: DVector<f64>,
    /// The motors' targets in the last step: joint position and velocity.
    target: Vec<(f64, f64)>,
    /// The plan's joint velocities of the last step, for q̈_d.
    qd_plan_prev: Option<DVector<f64>>,
    /// The plan's torques (Jᵀ f_planned) of the last step, to see a new plan's step.
    plan_prev: Option<DVector<f64>>,
    /// What is left of the steps of new plans, blended out over [`PLAN_BLEND_S`].
    blend: DVector<f64>,
    /// Steps in a row with a joint at its torque limit.
    pub(super) saturated: usize,
    /// The joint most over its limit in the last saturated step, and by how much
    /// the torque asked for exceeded it (N·m or N).
    pub(super) worst: (usize, f64),
}

fn rv(v: &Vector3<f64>) -> RVec {
    RVec::new(v.x, v.y, v.z)
}

fn nv(v: RVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// The rotation that takes +x to `axis` (a unit vector).
fn x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// The locked axes of a joint moving along or about +x, and its free axis.
fn joint_axes(kind: JointKind) -> (JointAxesMask, JointAxis) {
    match kind {
        JointKind::Revolute => (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX),
        JointKind::Prismatic => (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX),
    }
}

/// The motion of a joint along or about +x.
fn along_x(kind: JointKind, q: f64) -> Pose {
    match kind {
        JointKind::Revolute => Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q),
        ),
        JointKind::Prismatic => Pose::translation(q, 0.0, 0.0),
    }
}

impl Chain {
    /// Builds finger `finger` of the hand at joint positions `q` into `pw`, its
    /// fingertip the collider `tip` on the last link; returns the chain and the
    /// tip's collider.
    pub(super) fn build(
        pw: &mut PhysicsWorld,
        finger: usize,
        fm: &FingerModel,
        q: &DVector<f64>,
        tip: ColliderBuilder,
    ) -> Result<(Self, ColliderHandle), BackendError> {
        let mut model = servo::with_default_masses(fm);
        for j in &mut model.joints {
            let floor = j.inertia.mass * MIN_GYRATION_M2;
            j.inertia.inertia += Matrix3::identity() * floor;
        }
        let gains = servo::gains(&model);
        let k = chain(&model, q);
        let base = pw.insert_body(RigidBodyBuilder::fixed().pose(to_parry(&model.base)));
        let mut parent = base;
        let mut links = Vec::with_capacity(model.dof());
        let mut joints = Vec::with_capacity(model.dof());
        for (i, j) in model.joints.iter().enumerate() {
            let li = &j.inertia;
            let body = pw.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_parry(&k.links[i]))
                    .additional_mass_properties(MassProperties::with_inertia_matrix(
                        rv(&li.com),
                        li.mass,
                        rapier3d_f64::math::Matrix::from_cols(
                            rv(&li.inertia.column(0).into()),
                            rv(&li.inertia.column(1).into()),
                            rv(&li.inertia.column(2).into()),
                        ),
                    ))
                    .can_sleep(false),
            );
            let ra = x_to(&j.axis);
            let ra_pose = Pose::from_parts(Translation3::identity(), ra);
            let frame1 = j.offset * ra_pose * along_x(j.kind, q[i]);
            let (mask, axis) = joint_axes(j.kind);
            // The joint's PD is its motor, in physical units (`Chain::drive`).
            let mut joint = GenericJointBuilder::new(mask)
                .local_frame1(to_parry(&frame1))
                .local_frame2(to_parry(&ra_pose))
                .motor_model(axis, MotorModel::ForceBased);
            if j.limits.lo.is_finite() && j.limits.hi.is_finite() {
                joint = joint.limits(axis, [j.limits.lo - q[i], j.limits.hi - q[i]]);
            }
            let handle = pw
                .insert_multibody_joint(parent, body, joint.build())
                .ok_or_else(|| BackendError::Unsupported {
                    reason: format!(
                        "finger `{}`: rapier refused joint {} of its chain",
                        model.name,
                        i + 1
                    ),
                    help: "run with `use backend rapier(fingers = tips)`".into(),
                })?;
            links.push(body);
            joints.push(handle);
            parent = body;
        }
        // No damping but the PD's; the hand's rotor inertias.
        if let Some((mb, _)) = joints.first().and_then(|h| pw.multibody_joints.get_mut(*h)) {
            mb.damping_mut().fill(0.0);
            for (a, j) in mb.armature_mut().iter_mut().zip(model.joints.iter()) {
                *a = j.armature;
            }
        }
        let collider = pw.insert_collider(
            tip.position(to_parry(&model.tip.offset)),
            Some(*links.last().expect("a finger has joints")),
        );
        let n = model.dof();
        Ok((
            Self {
                finger,
                model,
                gains,
                links,
                joints,
                q0: q.clone(),
                qd_plan_prev: None,
                plan_prev: None,
                blend: DVector::zeros(n),
                ff: DVector::zeros(n),
                room: DVector::zeros(n),
                target: vec![(0.0, 0.0); n],
                saturated: 0,
                worst: (0, 0.0),
            },
            collider,
        ))
    }

    /// The measured joint positions and velocities.
    pub(super) fn state(&self, pw: &PhysicsWorld) -> (DVector<f64>, DVector<f64>) {
        let n = self.joints.len();
        let mut q = self.q0.clone();
        let mut qd = DVector::zeros(n);
        for (i, h) in self.joints.iter().enumerate() {
            if let Some((mb, id)) = pw.multibody_joints.get(*h) {
                if let Some(link) = mb.link(id) {
                    let c = link.joint().coords();
                    q[i] += match self.model.joints[i].kind {
                        JointKind::Revolute => c[3],
                        JointKind::Prismatic => c[0],
                    };
                    qd[i] = mb.joint_velocity(link)[0];
                }
            }
        }
        (q, qd)
    }

    /// Applies this step's joint torques: the plan's `tau_plan` (Jᵀ f_planned, may be
    /// empty) and `extra` (a force at the tip centre, N) fed forward with the
    /// RNEA of the planned motion, a PD towards `q_plan + dq` and `qd_plan`,
    /// saturated at the limits. `gravity` in the world (= hand) frame.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn drive(
        &mut self,
        pw: &mut PhysicsWorld,
        q_plan: &DVector<f64>,
        qd_plan: &DVector<f64>,
        tau_plan: &[f64],
        dq: &DVector<f64>,
        extra: &Vector3<f64>,
        gravity: &Vector3<f64>,
        dt: f64,
    ) {
        let (q, qd) = self.state(pw);
        let n = q.len();
        let qdd = match &self.qd_plan_prev {
            Some(prev) if dt > 0.0 => (qd_plan - prev) / dt,
            _ => DVector::zeros(n),
        };
        self.qd_plan_prev = Some(qd_plan.clone());
        let ff =
            rnea(&self.model, q_plan, qd_plan, &qdd, gravity).unwrap_or_else(|_| DVector::zeros(n));
        let extra_tau = if extra.norm() > 0.0 {
            point_jacobian(&self.model, q_plan, &Vector3::zeros())
                .map(|j| j.tr_mul(extra))
                .unwrap_or_else(|_| DVector::zeros(n))
        } else {
            DVector::zeros(n)
        };
        // A new force plan (a move's first, a re-plan) may step the planned torques:
        // the step is blended in (the last applied plus a decaying difference), the
        // plan's own continuous change passes at once.
        let target =
            DVector::from_iterator(n, (0..n).map(|i| tau_plan.get(i).copied().unwrap_or(0.0)));
        if let Some(prev) = self.plan_prev.as_ref().filter(|p| p.len() == n) {
            for i in 0..n {
                let jump = target[i] - prev[i];
                if !tau_plan.is_empty() && jump.abs() > PLAN_JUMP * self.model.joints[i].effort_max
                {
                    self.blend[i] -= jump;
                }
            }
        }
        self.blend *= (-dt / PLAN_BLEND_S).exp();
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..n {
            let g = self.gains[i];
            let max = self.model.joints[i].effort_max;
            let ffi = target[i] + self.blend[i] + extra_tau[i] + ff[i];
            self.target[i] = (q_plan[i] + dq[i], qd_plan[i]);
            let want = ffi + g.kp * (q_plan[i] + dq[i] - q[i]) + g.kd * (qd_plan[i] - qd[i]);
            let over = want.abs() - max;
            if over > 0.0 && worst.is_none_or(|(_, w)| over > w) {
                worst = Some((i, over));
            }
            // The PD is the joint's motor, which the solver integrates implicitly
            // (stable at any gains), with the torque the feed-forward leaves it.
            self.ff[i] = ffi.clamp(-max, max);
            self.room[i] = (max - ffi.abs()).max(0.0);
            let (_, axis) = joint_axes(self.model.joints[i].kind);
            if let Some(link) = pw
                .multibody_joints
                .get_mut(self.joints[i])
                .and_then(|(mb, id)| mb.link_mut(id))
            {
                let d = &mut link.joint.data;
                d.set_motor(axis, q_plan[i] + dq[i] - self.q0[i], qd_plan[i], g.kp, g.kd);
                d.set_motor_max_force(axis, self.room[i]);
            }
        }
        self.plan_prev = Some(target);
        match worst {
            Some(w) => {
                self.saturated += 1;
                self.worst = w;
            }
            None => self.saturated = 0,
        }
        // The torques as equal and opposite pairs on the links each joint joins, about
        // (along) the joint's axis at the measured configuration.
        let k = chain(&self.model, &q);
        for &l in &self.links {
            pw.bodies[l].reset_forces(false);
            pw.bodies[l].reset_torques(false);
        }
        for i in 0..n {
            let a = k.axes[i] * self.ff[i];
            let child = self.links[i];
            match self.model.joints[i].kind {
                JointKind::Revolute => {
                    pw.bodies[child].add_torque(rv(&a), true);
                    if i > 0 {
                        pw.bodies[self.links[i - 1]].add_torque(rv(&-a), true);
                    }
                }
                JointKind::Prismatic => {
                    let at = pw.bodies[child].center_of_mass();
                    pw.bodies[child].add_force(rv(&a), true);
                    if i > 0 {
                        pw.bodies[self.links[i - 1]].add_force_at_point(rv(&-a), at, true);
                    }
                }
            }
        }
    }

    /// The joint torques applied in the last step: the feed-forward plus what the
    /// motor's implicit PD gave at the step's end (its spring and damper at the
    /// joints as they ended), within the torque the feed-forward left it.
    pub(super) fn applied(&self, pw: &PhysicsWorld) -> DVector<f64> {
        let (q, qd) = self.state(pw);
        DVector::from_iterator(
            q.len(),
            (0..q.len()).map(|i| {
                let g = self.gains[i];
                let (qt, qdt) = self.target[i];
                let pd = g.kp * (qt - q[i]) + g.kd * (qdt - qd[i]);
                self.ff[i] + pd.clamp(-self.room[i], self.room[i])
            }),
        )
    }

    /// The joint displacement that moves the tip centre by `dx` at `q` (least
    /// squares, damped).
    pub(super) fn joint_shift(&self, q: &DVector<f64>, dx: &Vector3<f64>) -> DVector<f64> {
        let n = q.len();
        let Ok(j) = point_jacobian(&self.model, q, &Vector3::zeros()) else {
            return DVector::zeros(n);
        };
        let jjt = &j * j.transpose() + Matrix3::identity() * 1e-12;
        match jjt.try_inverse() {
            Some(inv) => j.transpose() * (inv * dx),
            None => DVector::zeros(n),
        }
    }
}

/// The world-space contact force on `object` of `tip` from their manifolds in the
/// last step (N), its normal magnitude (N), the unit normal (from the tip into the
/// object) and a solved contact point; zeros when they do not touch.
pub(super) fn tip_force(
    pw: &PhysicsWorld,
    tip: ColliderHandle,
    object: ColliderHandle,
    dt: f64,
) -> (Vector3<f64>, f64, Vector3<f64>, Option<Vector3<f64>>) {
    let mut force = Vector3::zeros();
    let mut normal_n = 0.0;
    let mut normal = Vector3::zeros();
    let mut point = None;
    let Some(pair) = pw.narrow_phase.contact_pair(tip, object) else {
        return (force, normal_n, normal, point);
    };
    // The solver's forces act along force_dir1 = −n on the first collider's body;
    // on the object, the second's or the first's.
    let sign = if pair.collider2 == object { 1.0 } else { -1.0 };
    let c1 = &pw.colliders[pair.collider1];
    for m in pair.manifolds() {
        let n = nv(m.data.normal);
        let dir1 = -n;
        let t1 = orthonormal_vector(&dir1);
        let t2 = dir1.cross(&t1);
        let mut any = false;
        for p in super::rapier::solved(m) {
            let d = &p.data;
            // On the first body: −n·λ_n + t1 λ_1 + t2 λ_2 (dir1 = −n); on the second
            // the opposite.
            let on1 = dir1 * d.impulse + t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y;
            force -= on1 * (sign / dt);
            if d.impulse > 0.0 {
                normal_n += d.impulse / dt;
                any = true;
            }
            if point.is_none() {
                point = Some(nv(c1.position().transform_point(p.local_p1)));
            }
        }
        if any {
            normal = n * sign;
        }
    }
    (force, normal_n, normal, point)
}

/// Rapier's `OrthonormalBasis::orthonormal_vector` (Pixar's branchless basis): the
/// first tangent of its contact constraints, rebuilt to read their friction
/// impulses in world axes.
fn orthonormal_vector(v: &Vector3<f64>) -> Vector3<f64> {
    let sign = 1f64.copysign(v.z);
    let a = -1.0 / (sign + v.z);
    let b = v.x * v.y * a;
    Vector3::new(b, sign + v.y * v.y * a, -v.y)
}

/// The tip centre of `c` at joint positions `q` (world).
pub(super) fn tip_centre(c: &Chain, q: &DVector<f64>) -> Vector3<f64> {
    chain(&c.model, q).tip.translation.vector
}

/// The orientation of the fingertip frame of `c` at joint positions `q` (world).
pub(super) fn tip_rotation(c: &Chain, q: &DVector<f64>) -> UnitQuaternion<f64> {
    chain(&c.model, q).tip.rotation
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::HandModel;
    use rapier3d_f64::prelude::SharedShape;

    fn finger_world(q: &DVector<f64>, g: Vector3<f64>) -> (PhysicsWorld, Chain) {
        let hand = HandModel::karlsruhe();
        let mut pw = PhysicsWorld::new();
        pw.gravity = rv(&g);
        pw.integration_parameters.dt = 1e-3;
        let (ch, _) = Chain::build(
            &mut pw,
            0,
            &hand.fingers()[0],
            q,
            ColliderBuilder::new(SharedShape::ball(0.01)).density(0.0),
        )
        .unwrap();
        (pw, ch)
    }

    /// Built at q, the links sit on the hand's forward kinematics and the chain
    /// reads q back.
    #[test]
    fn a_chain_is_built_where_the_hand_model_puts_it() {
        let q = DVector::from_vec(vec![0.2, 0.5, 0.9]);
        let (pw, ch) = finger_world(&q, Vector3::zeros());
        let k = chain(&ch.model, &q);
        for (l, pose) in ch.links.iter().zip(&k.links) {
            let p = nv(pw.bodies[*l].translation());
            assert!((p - pose.translation.vector).norm() < 1e-12, "{p} {pose}");
        }
        let (qm, qd) = ch.state(&pw);
        assert!((&qm - &q).norm() < 1e-12, "{qm}");
        assert!(qd.norm() < 1e-12);
    }

    /// Under gravity, the RNEA feed-forward and the PD hold the finger where it is:
    /// after 0.5 s every joint is within 1e-3 rad of its place.
    #[test]
    fn gravity_compensation_holds_a_finger() {
        let q = DVector::from_vec(vec![0.2, 0.5, 0.9]);
        let (mut pw, mut ch) = finger_world(&q, Vector3::new(0.0, 0.0, -9.81));
        let z = DVector::zeros(3);
        for _ in 0..500 {
            ch.drive(
                &mut pw,
                &q,
                &z,
                &[],
                &z,
                &Vector3::zeros(),
                &Vector3::new(0.0, 0.0, -9.81),
                1e-3,
            );
            pw.step();
        }
        let (qm, _) = ch.state(&pw);
        assert!((&qm - &q).amax() < 1e-3, "{qm}");
    }

    /// A new plan's step of the planned torques is blended in with the time constant
    /// [`PLAN_BLEND_S`]; the plan's own small changes pass at once.
    #[test]
    fn a_new_plans_step_is_blended_in() {
        let q = DVector::from_vec(vec![0.2, 0.5, 0.9]);
        let (mut pw, mut ch) = finger_world(&q, Vector3::zeros());
        let z = DVector::zeros(3);
        let drive = |ch: &mut Chain, pw: &mut PhysicsWorld, tau: &[f64]| {
            ch.drive(
                pw,
                &q,
                &z,
                tau,
                &z,
                &Vector3::zeros(),
                &Vector3::zeros(),
                1e-3,
            );
        };
        drive(&mut ch, &mut pw, &[0.0, 0.0, 0.0]);
        drive(&mut ch, &mut pw, &[0.0, 0.5, 0.0]);
        let first = 0.5 * (1.0 - (-1e-3 / PLAN_BLEND_S).exp());
        assert!((ch.ff[1] - first).abs() < 1e-12, "{}", ch.ff[1]);
        for _ in 1..30 {
            drive(&mut ch, &mut pw, &[0.0, 0.5, 0.0]);
        }
        let after = 0.5 * (1.0 - (-30e-3 / PLAN_BLEND_S).exp());
        assert!((ch.ff[1] - after).abs() < 1e-12, "{}", ch.ff[1]);
        // A change below PLAN_JUMP of the 1 N·m limit is the plan's own: at once.
        let before = ch.ff[0];
        drive(&mut ch, &mut pw, &[0.005, 0.5, 0.0]);
        assert!((ch.ff[0] - before - 0.005).abs() < 1e-12, "{}", ch.ff[0]);
    }

    /// A torque asked beyond a joint's limit is applied at the limit, and the chain
    /// counts the steps and names the joint most over and by how much: 2 N·m asked
    /// of joint 2 (limit 1 N·m) plus its gravity feed-forward.
    #[test]
    fn torques_saturate_at_the_limits_and_say_by_how_much() {
        let q = DVector::from_vec(vec![0.2, 0.5, 0.9]);
        let g = Vector3::new(0.0, 0.0, -9.81);
        let (mut pw, mut ch) = finger_world(&q, g);
        let z = DVector::zeros(3);
        let ff = rnea(&ch.model, &q, &z, &z, &g).unwrap();
        ch.drive(
            &mut pw,
            &q,
            &z,
            &[0.0, 2.0, 0.0],
            &z,
            &Vector3::zeros(),
            &g,
            1e-3,
        );
        assert_eq!(ch.saturated, 1);
        assert_eq!(ch.worst.0, 1);
        assert!(
            (ch.worst.1 - (2.0 + ff[1] - 1.0)).abs() < 1e-9,
            "{:?}",
            ch.worst
        );
        // The feed-forward at the limit leaves joint 2's motor nothing.
        assert!((ch.ff[1] - 1.0).abs() < 1e-12 && ch.room[1] == 0.0);
        assert!((ch.ff[0] - ff[0]).abs() < 1e-12 && (ch.ff[2] - ff[2]).abs() < 1e-12);
        assert!((ch.applied(&pw)[1] - 1.0).abs() < 1e-12);
        ch.drive(
            &mut pw,
            &q,
            &z,
            &[0.0, 2.0, 0.0],
            &z,
            &Vector3::zeros(),
            &g,
            1e-3,
        );
        assert_eq!(ch.saturated, 2);
        let (mut pw, mut fresh) = finger_world(&q, g);
        fresh.drive(&mut pw, &q, &z, &[], &z, &Vector3::zeros(), &g, 1e-3);
        assert_eq!(fresh.saturated, 0);
    }
}
