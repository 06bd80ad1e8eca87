//! Forward kinematics of a finger: every link frame and the fingertip frame in the
//! hand frame C_h, `hA_f = hA_b · bA_f(θ)` (the Karlsruhe paper §3.2 and §7 "direct
//! kinematics"; Murray 1989 App. A.1 forward kinematic map).
//!
//! Symbols kept from the papers: θ (here `q`), `hA_b` (finger base in the hand
//! frame, [`FingerModel::base`]), `bA_f` (fingertip frame in the base frame).

use nalgebra::{DVector, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::model::{FingerModel, HandError, JointKind};
use crate::math::Pose;

/// Frames of one finger at one configuration, all in the hand frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerKinematics {
    /// Link frame `i` after joint `i` moved (`links.len() == dof`).
    pub links: Vec<Pose>,
    /// Joint axis `i` as a unit vector in the hand frame.
    pub axes: Vec<Vector3<f64>>,
    /// A point on joint axis `i` (the origin of joint frame `i`) in the hand frame.
    pub origins: Vec<Vector3<f64>>,
    /// The fingertip frame: origin at the hemisphere centre.
    pub tip: Pose,
}

impl FingerKinematics {
    /// The fingertip (hemisphere) centre in the hand frame.
    pub fn tip_centre(&self) -> Point3<f64> {
        Point3::from(self.tip.translation.vector)
    }

    /// A point given in tip-frame coordinates, in the hand frame.
    pub fn tip_point(&self, p_tip: &Vector3<f64>) -> Point3<f64> {
        self.tip * Point3::from(*p_tip)
    }

    /// Becomes a copy of `other`, its vectors reused (no allocation once they
    /// are long enough).
    pub fn copy_from(&mut self, other: &FingerKinematics) {
        self.links.clone_from(&other.links);
        self.axes.clone_from(&other.axes);
        self.origins.clone_from(&other.origins);
        self.tip = other.tip;
    }
}

/// The motion of one joint: rotation by `q` about `axis` or translation `q·axis`.
pub(crate) fn joint_motion(kind: JointKind, axis: &Vector3<f64>, q: f64) -> Pose {
    match kind {
        // The axis is a unit vector: `HandModel::new` normalised it.
        JointKind::Revolute => Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Unit::new_unchecked(*axis), q),
        ),
        JointKind::Prismatic => {
            Pose::from_parts(Translation3::from(axis * q), UnitQuaternion::identity())
        }
    }
}

/// The chain for a checked `q` (length = dof, finite). Internal: callers check.
pub(crate) fn chain(finger: &FingerModel, q: &DVector<f64>) -> FingerKinematics {
    let n = finger.dof();
    let mut k = FingerKinematics {
        links: Vec::with_capacity(n),
        axes: Vec::with_capacity(n),
        origins: Vec::with_capacity(n),
        tip: Pose::identity(),
    };
    chain_into(finger, q, &mut k);
    k
}

/// [`chain`] written into `k`, whose vectors are reused: the per-step inverse
/// kinematics evaluates it at every iterate without allocating.
pub(crate) fn chain_into(finger: &FingerModel, q: &DVector<f64>, k: &mut FingerKinematics) {
    k.links.clear();
    k.axes.clear();
    k.origins.clear();
    let mut prev = finger.base;
    for (j, qi) in finger.joints.iter().zip(q.as_slice()) {
        let before = prev * j.offset;
        k.axes.push(before.rotation * j.axis);
        k.origins.push(before.translation.vector);
        prev = before * joint_motion(j.kind, &j.axis, *qi);
        k.links.push(prev);
    }
    k.tip = prev * finger.tip.offset;
}

/// All link frames and the tip frame of `finger` at `q` (hand frame).
pub fn forward_kinematics(
    finger: &FingerModel,
    q: &DVector<f64>,
) -> Result<FingerKinematics, HandError> {
    finger.check_q(q, "joint positions")?;
    Ok(chain(finger, q))
}

/// The fingertip frame `hA_f` of `finger` at `q` (origin = hemisphere centre).
pub fn tip_pose(finger: &FingerModel, q: &DVector<f64>) -> Result<Pose, HandError> {
    Ok(forward_kinematics(finger, q)?.tip)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::model::HandModel;
    use crate::hand::testutil::{random_q, Rng};
    use nalgebra::Matrix3;

    /// The Karlsruhe paper §7, direct kinematics of one Karlsruhe finger in its base frame
    /// (the scan's formula, c_i = cos θ_i, s_i = sin θ_i, c_23 = cos(θ2 + θ3)):
    /// `br_f = (c1 (l3 c23 + l2 c2 + l1), s1 (l3 c23 + l2 c2 + l1), l3 s23 + l2 s2)`,
    /// `bA_f = [[c1 c23, −c1 s23, s1], [s1 c23, −s1 s23, −c1], [s23, c23, 0]]`.
    fn karlsruhe_closed_form(q: &DVector<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        let (l1, l2, l3) = (0.020, 0.055, 0.054);
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let rho = l3 * c23 + l2 * c2 + l1;
        let r = Vector3::new(c1 * rho, s1 * rho, l3 * s23 + l2 * s2);
        let a = Matrix3::new(
            c1 * c23,
            -c1 * s23,
            s1,
            s1 * c23,
            -s1 * s23,
            -c1,
            s23,
            c23,
            0.0,
        );
        (r, a)
    }

    #[test]
    fn karlsruhe_fk_equals_seed003_closed_form() {
        // Source: the Karlsruhe paper §7. 200 random configurations per finger inside the
        // limits; tolerance 1e-12 m on the position, 1e-12 on the rotation entries.
        let hand = HandModel::karlsruhe();
        let mut rng = Rng::new(3);
        for f in hand.fingers() {
            for _ in 0..200 {
                let q = random_q(f, &mut rng);
                let tip = tip_pose(f, &q).unwrap();
                let (r_fb, a_fb) = karlsruhe_closed_form(&q);
                let expected = f.base
                    * Pose::from_parts(
                        Translation3::from(r_fb),
                        UnitQuaternion::from_matrix(&a_fb),
                    );
                let dp = (tip.translation.vector - expected.translation.vector).norm();
                assert!(dp <= 1e-12, "{}: position error {dp} m", f.name);
                let da = (tip.rotation.to_rotation_matrix().matrix()
                    - f.base.rotation.to_rotation_matrix().matrix() * a_fb)
                    .abs()
                    .max();
                assert!(da <= 1e-12, "{}: rotation error {da}", f.name);
            }
        }
    }

    #[test]
    fn karlsruhe_bases_on_50mm_circle_at_minus_80mm() {
        // The Karlsruhe paper §7: bases on the edges of an equilateral triangle, 50 mm from
        // the hand centre, z = −80 mm; 120° apart. Tolerance 1e-12 m.
        let hand = HandModel::karlsruhe();
        let p: Vec<_> = hand
            .fingers()
            .iter()
            .map(|f| f.base.translation.vector)
            .collect();
        for v in &p {
            assert!((v.xy().norm() - 0.050).abs() < 1e-12);
            assert!((v.z + 0.080).abs() < 1e-12);
        }
        for i in 0..3 {
            let d = (p[i] - p[(i + 1) % 3]).norm();
            assert!((d - 0.050 * 3f64.sqrt()).abs() < 1e-12);
        }
    }

    #[test]
    fn styx_fk_equals_seed001_a1() {
        // Murray 1989 App. A.1: x = l1 sin θ1 + l2 sin(θ1+θ2) ∓ b/2,
        // y = l1 cos θ1 + l2 cos(θ1+θ2) (left −b/2, right +b/2);
        // l11 = 15.24 cm, l12 = 12.16 cm, l21 = 15.24 cm, l22 = 12.55 cm.
        // Tolerance 1e-12 m.
        let hand = HandModel::styx();
        let b = crate::hand::presets::STYX_BASELINE_M;
        let lengths = [(0.1524, 0.1216, -b / 2.0), (0.1524, 0.1255, b / 2.0)];
        let mut rng = Rng::new(1);
        for (f, (l1, l2, x0)) in hand.fingers().iter().zip(lengths) {
            for _ in 0..200 {
                let q = random_q(f, &mut rng);
                let c = tip_pose(f, &q).unwrap().translation.vector;
                let x = l1 * q[0].sin() + l2 * (q[0] + q[1]).sin() + x0;
                let y = l1 * q[0].cos() + l2 * (q[0] + q[1]).cos();
                assert!((c.x - x).abs() < 1e-12 && (c.y - y).abs() < 1e-12 && c.z.abs() < 1e-12);
            }
        }
    }

    #[test]
    fn barkat_fk_equals_seed002_fig3() {
        // Barkat & Lallemand 1994 §4.1 (Fig. 3): X_A1 = q1, Y_A1 = 0; X_A2 = r cos q2,
        // Y_A2 = b + r sin q2; X_A3 = r cos q3, Y_A3 = −b + r sin q3; Z = 0.
        let hand = HandModel::barkat();
        let (b, r) = (
            crate::hand::presets::BARKAT_B_M,
            crate::hand::presets::BARKAT_R_M,
        );
        let mut rng = Rng::new(2);
        for _ in 0..100 {
            let qs: Vec<_> = hand
                .fingers()
                .iter()
                .map(|f| random_q(f, &mut rng))
                .collect();
            let a: Vec<_> = hand
                .fingers()
                .iter()
                .zip(&qs)
                .map(|(f, q)| tip_pose(f, q).unwrap().translation.vector)
                .collect();
            let e = [
                Vector3::new(qs[0][0], 0.0, 0.0),
                Vector3::new(r * qs[1][0].cos(), b + r * qs[1][0].sin(), 0.0),
                Vector3::new(r * qs[2][0].cos(), -b + r * qs[2][0].sin(), 0.0),
            ];
            for (x, y) in a.iter().zip(&e) {
                assert!((x - y).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn wrong_length_is_an_error_not_a_panic() {
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[0];
        let err = tip_pose(f, &DVector::zeros(2)).unwrap_err();
        assert_eq!(
            err,
            HandError::DimensionMismatch {
                finger: f.name.clone(),
                expected: 3,
                found: 2
            }
        );
        let err = tip_pose(f, &DVector::from_vec(vec![0.0, f64::NAN, 0.0])).unwrap_err();
        assert!(matches!(err, HandError::NonFinite { .. }));
    }
}
