//! The three hands of the source papers as [`HandModel`]s: the Karlsruhe
//! Dextrous Hand (the Karlsruhe paper §7), Murray's planar Styx (Murray 1989 App. A.1, A.3) and
//! Barkat & Lallemand's three-finger gripper (Barkat & Lallemand 1994 §4.1, Fig. 3, Table 2).
//! What the scans do not give (joint limits, most masses, the Styx baseline, the
//! Barkat pivot offset and radius, the Karlsruhe tip radius) is reconstructed or
//! assumed here and documented in `docs/math/hand.md`.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::model::{FingerModel, HandModel, Joint, JointLimits, LinkInertia};
use crate::math::Pose;

/// Karlsruhe link lengths l1, l2, l3 (the Karlsruhe paper §7): 20, 55, 54 mm.
pub const KARLSRUHE_LINKS_M: [f64; 3] = [0.020, 0.055, 0.054];
/// Karlsruhe finger bases: radius of the circle through them (the Karlsruhe paper §7).
pub const KARLSRUHE_BASE_RADIUS_M: f64 = 0.050;
/// Karlsruhe finger bases: height below the hand frame (the Karlsruhe paper §7).
pub const KARLSRUHE_BASE_Z_M: f64 = -0.080;
/// Karlsruhe fingertip hemisphere radius. The scan lost the value ("radius
/// rram@s"); 10 mm is assumed.
pub const KARLSRUHE_TIP_RADIUS_M: f64 = 0.010;
/// Karlsruhe joint torque limit (assumed; not in the Karlsruhe paper).
pub const KARLSRUHE_TAU_MAX_NM: f64 = 1.0;

/// Styx link lengths (Murray 1989 App. A.3): left l11, l12; right l21, l22.
pub const STYX_LINKS_M: [[f64; 2]; 2] = [[0.1524, 0.1216], [0.1524, 0.1255]];
/// Styx fingertip radius r_f = 1.91 cm (Murray 1989 App. A.3).
pub const STYX_TIP_RADIUS_M: f64 = 0.0191;
/// Distance b between the two Styx finger bases (Murray 1989 App. A.1 uses ±b/2;
/// its value, `BASELINE` in `styx.h`, is not in the scan): 10 cm assumed.
pub const STYX_BASELINE_M: f64 = 0.10;
/// Styx joint torque limit (assumed; Murray 1989 gives PWM limits, not torques).
pub const STYX_TAU_MAX_NM: f64 = 1.0;

/// Barkat gripper: offset b of the two revolute pivots from the x axis, at
/// (0, ±b, 0) (Barkat & Lallemand 1994 Fig. 3). Reconstructed from Table 2: the securing torque
/// S2 = 0.081211 N·m of the 3.178 N normal force at A2 = (−31.88, 13.86, 0) mm,
/// normal (0.5, 0.866, 0), about (0, b) gives b = 17.97 mm.
pub const BARKAT_B_M: f64 = 0.01797;
/// Barkat gripper: radius r of the revolute fingers, |A2 − (0, b)| with the
/// Table 2 contact point (Barkat & Lallemand 1994 Fig. 3, Table 2).
pub const BARKAT_R_M: f64 = 0.032_143_840_778_600_18;
/// Barkat bound on the securing force S1max = 10 N (Barkat & Lallemand 1994 Table 1-a).
pub const BARKAT_S1_MAX_N: f64 = 10.0;
/// Barkat bound on the securing torques S2max = S3max = 0.150 N·m (Table 1-a).
pub const BARKAT_S23_MAX_NM: f64 = 0.150;

fn translation(x: f64, y: f64, z: f64) -> Pose {
    Pose::translation(x, y, z)
}

fn pose(r: Vector3<f64>, a: Matrix3<f64>) -> Pose {
    Pose::from_parts(
        Translation3::from(r),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(a)),
    )
}

impl HandModel {
    /// The Karlsruhe Dextrous Hand (the Karlsruhe paper §7): three identical fingers with
    /// three revolute joints each, links 20/55/54 mm, bases on a 50 mm circle at
    /// z = −80 mm, every base z axis (joint 1) pointing horizontally at the hand
    /// centre and every base x axis pointing down (−z_h).
    ///
    /// Joint axes, from the paper's frame rule ("x along the link, z along the
    /// rotation axis") and its closed form `bA_f`: joint 1 turns about z_b; joint 2
    /// sits l1 along x_1 with its z turned +90° about x_1 (so z_2 ⟂ z_b); joint 3 is
    /// parallel to joint 2, l2 along x_2; the tip frame is l3 along x_3. So
    /// joint 1 swings the finger sideways and joints 2–3 bend it towards the
    /// centre (θ2 > 0 inwards). Limits (±90°, ±90°, ±135°), 1 N·m torque limits
    /// and link masses (30/60/50 g rods, 10 g tip) are assumptions.
    pub fn karlsruhe() -> HandModel {
        let [l1, l2, l3] = KARLSRUHE_LINKS_M;
        let (r, z) = (KARLSRUHE_BASE_RADIUS_M, KARLSRUHE_BASE_Z_M);
        let (s30, c30) = (0.5, 3f64.sqrt() / 2.0);
        // The Karlsruhe paper §7, hr_b,h and hA_b,h (rows of the rotation matrices; the
        // scan lost the minus signs of the third rows and of hr_b1 — restored so
        // that every hA_b is a proper rotation, see docs/math/hand.md).
        let bases = [
            pose(
                Vector3::new(0.0, -r, z),
                Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0),
            ),
            pose(
                Vector3::new(r * c30, r * s30, z),
                Matrix3::new(0.0, s30, -c30, 0.0, -c30, -s30, -1.0, 0.0, 0.0),
            ),
            pose(
                Vector3::new(-r * c30, r * s30, z),
                Matrix3::new(0.0, s30, c30, 0.0, c30, -s30, -1.0, 0.0, 0.0),
            ),
        ];
        let z_axis = Vector3::z();
        let rx90 = Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        );
        let tau = KARLSRUHE_TAU_MAX_NM;
        let fingers = bases
            .iter()
            .enumerate()
            .map(|(i, base)| {
                FingerModel::new(format!("f{}", i + 1), *base)
                    .joint(
                        Joint::revolute(
                            z_axis,
                            Pose::identity(),
                            JointLimits::degrees(-90.0, 90.0),
                            tau,
                        )
                        .with_inertia(LinkInertia::rod(0.030, Vector3::new(l1, 0.0, 0.0))),
                    )
                    .joint(
                        Joint::revolute(
                            z_axis,
                            translation(l1, 0.0, 0.0) * rx90,
                            JointLimits::degrees(-90.0, 90.0),
                            tau,
                        )
                        .with_inertia(LinkInertia::rod(0.060, Vector3::new(l2, 0.0, 0.0))),
                    )
                    .joint(
                        Joint::revolute(
                            z_axis,
                            translation(l2, 0.0, 0.0),
                            JointLimits::degrees(-135.0, 135.0),
                            tau,
                        )
                        .with_inertia(
                            LinkInertia::rod(0.050, Vector3::new(l3, 0.0, 0.0)).combine(
                                &LinkInertia::point_masses(&[(0.010, Vector3::new(l3, 0.0, 0.0))]),
                            ),
                        ),
                    )
                    .tip(KARLSRUHE_TIP_RADIUS_M, translation(l3, 0.0, 0.0))
            })
            .collect();
        // The description above is valid by construction (unit axes, intervals,
        // positive limits, distinct names).
        HandModel::new("karlsruhe", fingers).expect("karlsruhe preset is a valid hand")
    }

    /// Murray's Styx (Murray 1989 App. A.1, A.3): two planar fingers of two revolute
    /// joints in the hand's xy plane, bases at (∓b/2, 0, 0), angles measured from
    /// +y and positive clockwise (joint axes −z), so that the fingertip centre is
    /// `(l1 sin θ1 + l2 sin(θ1+θ2) ∓ b/2, l1 cos θ1 + l2 cos(θ1+θ2), 0)`.
    ///
    /// Masses as in App. A.2: link 1 a point mass m_i1 at l1/2 plus the second
    /// motor M_i1 at l1, link 2 a point mass m_i2 at l2/2 plus the fingertip M_f at
    /// l2; motor inertias J_i1, J_i2 as armatures. The plane is horizontal
    /// (U = 0 in App. A.2) when gravity is along ±z of the hand frame. b = 10 cm,
    /// limits ±180° and 1 N·m torque limits are assumed.
    pub fn styx() -> HandModel {
        // App. A.3: link masses (kg), motor mass, fingertip mass, motor inertias (kg m²).
        let link_mass = [[0.053, 0.020], [0.053, 0.017]];
        let motor_mass = 0.328;
        let tip_mass = 0.003;
        let (j1, j2) = (18.0e-7, 1.74e-7);
        let axis = -Vector3::z();
        let tip_rot = Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2),
        );
        let limits = JointLimits::new(-PI, PI);
        let fingers = [("left", -1.0), ("right", 1.0)]
            .iter()
            .enumerate()
            .map(|(i, (name, side))| {
                let [l1, l2] = STYX_LINKS_M[i];
                let [m1, m2] = link_mass[i];
                FingerModel::new(*name, translation(side * STYX_BASELINE_M / 2.0, 0.0, 0.0))
                    .joint(
                        Joint::revolute(axis, Pose::identity(), limits, STYX_TAU_MAX_NM)
                            .with_inertia(LinkInertia::point_masses(&[
                                (m1, Vector3::new(0.0, l1 / 2.0, 0.0)),
                                (motor_mass, Vector3::new(0.0, l1, 0.0)),
                            ]))
                            .with_armature(j1),
                    )
                    .joint(
                        Joint::revolute(axis, translation(0.0, l1, 0.0), limits, STYX_TAU_MAX_NM)
                            .with_inertia(LinkInertia::point_masses(&[
                                (m2, Vector3::new(0.0, l2 / 2.0, 0.0)),
                                (tip_mass, Vector3::new(0.0, l2, 0.0)),
                            ]))
                            .with_armature(j2),
                    )
                    .tip(STYX_TIP_RADIUS_M, translation(0.0, l2, 0.0) * tip_rot)
            })
            .collect();
        // Valid by construction (see above).
        HandModel::new("styx", fingers).expect("styx preset is a valid hand")
    }

    /// Barkat & Lallemand's gripper (Barkat & Lallemand 1994 §4.1, Fig. 3): finger 1 prismatic
    /// along +x (X_A1 = q1, Y_A1 = 0), fingers 2 and 3 revolute about +z through
    /// (0, ±b, 0) with radius r (X_A = r cos q, Y_A = ±b + r sin q), point
    /// fingertips in the plane Z = 0. Effort limits S1max = 10 N, S2max = S3max =
    /// 0.150 N·m (Table 1-a). b and r reconstructed from Table 2 (see the
    /// constants); limits q1 ∈ [−100, 0] mm, q2, q3 ∈ [90°, 270°] and 50 g rod
    /// links are assumptions. The object weight acts along −z.
    pub fn barkat() -> HandModel {
        let (b, r) = (BARKAT_B_M, BARKAT_R_M);
        let arc = JointLimits::new(FRAC_PI_2, 3.0 * FRAC_PI_2);
        let revolute = |name: &str, y: f64| {
            FingerModel::new(name, translation(0.0, y, 0.0))
                .joint(
                    Joint::revolute(Vector3::z(), Pose::identity(), arc, BARKAT_S23_MAX_NM)
                        .with_inertia(LinkInertia::rod(0.050, Vector3::new(r, 0.0, 0.0))),
                )
                .tip(0.0, translation(r, 0.0, 0.0))
        };
        let fingers = vec![
            FingerModel::new("c1", Pose::identity())
                .joint(
                    Joint::prismatic(
                        Vector3::x(),
                        Pose::identity(),
                        JointLimits::new(-0.100, 0.0),
                        BARKAT_S1_MAX_N,
                    )
                    .with_inertia(LinkInertia::rod(0.050, Vector3::new(-0.03, 0.0, 0.0))),
                )
                .tip(0.0, Pose::identity()),
            revolute("c2", b),
            revolute("c3", -b),
        ];
        // Valid by construction (see above).
        HandModel::new("barkat", fingers).expect("barkat preset is a valid hand")
    }
}
