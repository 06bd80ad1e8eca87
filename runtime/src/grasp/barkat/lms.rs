//! The three-finger gripper of the L.M.S. Poitiers used in Barkat & Lallemand 1994 §4 (Fig. 2, 3,
//! 11): finger C1 prismatic along x, fingers C2, C3 revolute about z. The scan gives
//! neither the joint positions nor the beam dimensions; the values here are
//! reconstructed from the paper's Tables 1 and 2 (docs/math/barkat.md §3–4).
//!
//! Gripper frame R: x along C1's translation, z vertical (up), the fingertips in the
//! plane z = 0; joints of C2, C3 at (0, ±b, 0), tips at radius r from them.

use super::{BarkatContact, BarkatFinger, BarkatJoint, BarkatModel, Compliance, FingerBeam};
use nalgebra::Vector3;

/// Half distance b between the revolute axes of C2 and C3 (m), from S2 of Table 2;
/// Table 1's S2, S3 confirm it.
pub const JOINT_OFFSET: f64 = 17.965e-3;
/// Young's modulus of the fingers (Pa): aluminium.
pub const YOUNG: f64 = 7.2e10;
/// Poisson ratio; G = E / 2(1 + ν).
pub const POISSON: f64 = 0.33;
/// Side of the square finger section a = b (m).
pub const SECTION: f64 = 5.0e-3;
/// Torsion coefficient of a square section, I₀ = β a⁴.
pub const BETA_SQUARE: f64 = 0.1406;
/// Tip segment h (m), hanging down from the finger arm to the fingertip.
pub const TIP_LENGTH: f64 = 35.0e-3;
/// Clamped arm l of C1 (m), running along −x from its carriage.
pub const C1_ARM: f64 = 15.0e-3;

/// The angled beam of one finger with arm `l` along `l_dir` and the tip hanging (−z).
pub fn finger_beam(l_dir: Vector3<f64>, l: f64) -> FingerBeam {
    FingerBeam {
        l,
        h: TIP_LENGTH,
        a: SECTION,
        b: SECTION,
        young: YOUNG,
        shear: YOUNG / (2.0 * (1.0 + POISSON)),
        beta: BETA_SQUARE,
        l_dir,
        h_dir: -Vector3::z(),
    }
}

/// The gripper for three contacts (C1, C2, C3 order) with bounds `s_max`
/// (N, N·m, N·m). The arms of C2, C3 run from their joints to the contacts, so
/// their length is the joint–tip radius (32.14 mm in both tables of the paper).
pub fn gripper(contacts: &[BarkatContact; 3], s_max: [f64; 3]) -> BarkatModel {
    let j2 = Vector3::new(0.0, JOINT_OFFSET, 0.0);
    let j3 = Vector3::new(0.0, -JOINT_OFFSET, 0.0);
    let arm = |tip: Vector3<f64>, joint: Vector3<f64>| {
        let r = Vector3::new(tip.x - joint.x, tip.y - joint.y, 0.0);
        finger_beam(r.normalize(), r.norm())
    };
    BarkatModel {
        fingers: vec![
            BarkatFinger {
                name: "C1".into(),
                joints: vec![BarkatJoint::prismatic(Vector3::x(), s_max[0])],
                compliance: Compliance::Beam(finger_beam(-Vector3::x(), C1_ARM)),
            },
            BarkatFinger {
                name: "C2".into(),
                joints: vec![BarkatJoint::revolute(Vector3::z(), j2, s_max[1])],
                compliance: Compliance::Beam(arm(contacts[1].point, j2)),
            },
            BarkatFinger {
                name: "C3".into(),
                joints: vec![BarkatJoint::revolute(Vector3::z(), j3, s_max[2])],
                compliance: Compliance::Beam(arm(contacts[2].point, j3)),
            },
        ],
    }
}
