//! The Styx hand and its object in closed form (Murray 1989 §2, App. A.1–A.3):
//! finger kinematics `K_i`, Jacobians `J_i`, `J̇_i θ̇_i`, the Lagrangian finger
//! dynamics `M_i(θ_i)`, `C_i(θ_i, θ̇_i)` with Murray's coefficients A1, A2, B1, B2
//! (App. A.2), the disc object (m_o, I_o), and the planar grasp map G of eq. A.1
//! with its null space (eq. A.2).
//!
//! Conventions (as `HandModel::styx()`, see docs/math/hand.md): angles from +y,
//! positive clockwise; the fingertip centre of finger i is
//! `(l_i1 sin θ_i1 + l_i2 sin(θ_i1 + θ_i2) ∓ b/2, l_i1 cos θ_i1 + l_i2 cos(θ_i1 + θ_i2))`;
//! finger 0 is the left one (base at −b/2), finger 1 the right one.

use crate::hand::presets::{STYX_BASELINE_M, STYX_LINKS_M, STYX_TAU_MAX_NM, STYX_TIP_RADIUS_M};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector4};

use super::StyxError;

/// A planar pose of the object: centre (x, y) in the hand plane (m) and rotation φ
/// about the plane normal (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarPose {
    /// x of the centre (m).
    pub x: f64,
    /// y of the centre (m).
    pub y: f64,
    /// Rotation about the plane normal (rad).
    pub phi: f64,
}

/// A planar velocity: centre velocity (m/s) and angular velocity (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarTwist {
    /// ẋ (m/s).
    pub vx: f64,
    /// ẏ (m/s).
    pub vy: f64,
    /// φ̇ (rad/s).
    pub omega: f64,
}

impl PlanarPose {
    /// As the vector X = (x, y, φ).
    pub fn vector(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.x, self.y, self.phi)
    }
}

impl PlanarTwist {
    /// As the vector Ẋ = (ẋ, ẏ, φ̇).
    pub fn vector(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.vx, self.vy, self.omega)
    }
}

/// One Styx finger: link lengths, base x, and Murray's dynamic coefficients
/// (App. A.2): `M = [[A1 + B1 + B2 c2, B1 + ½B2 c2], [B1 + ½B2 c2, A2 + B1]]`,
/// `C θ̇ = [B2 s2 (−½θ̇2² − θ̇1θ̇2), ½B2 s2 θ̇1²]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StyxFinger {
    /// Link 1 length l_i1 (m).
    pub l1: f64,
    /// Link 2 length l_i2 (m), base to fingertip centre.
    pub l2: f64,
    /// x of the base (m): −b/2 (left) or +b/2 (right).
    pub base_x: f64,
    /// Sign of θ_i2 in the working ("elbow out") configuration: +1 left, −1 right.
    pub elbow: f64,
    /// A1 = m1 (l1/2)² + M2 l1² + J1 + (m2 + M_f) l1² (kg m²).
    pub a1: f64,
    /// A2 = J2 (kg m²).
    pub a2: f64,
    /// B1 = m2 (l2/2)² + M_f l2² (kg m²).
    pub b1: f64,
    /// B2 = 2 m2 l1 (l2/2) + 2 M_f l1 l2 (kg m²).
    pub b2: f64,
    /// Joint torque limit (N m) at full PWM.
    pub tau_max: f64,
}

impl StyxFinger {
    /// Finger `i` (0 = left; any other index the right finger) with the App. A.3 parameters: l_i1 = 15.24 cm,
    /// l_12 = 12.16 cm, l_22 = 12.55 cm, m_i1 = 53 g, m_12 = 20 g, m_22 = 17 g, motor
    /// M = 328 g, fingertip M_f = 3 g, J_i1 = 18.0 g cm², J_i2 = 1.74 g cm²; b = 10 cm
    /// and τ_max = 1 N m as `HandModel::styx()` assumes.
    pub fn seed001(i: usize) -> StyxFinger {
        let i = i.min(1);
        let [l1, l2] = STYX_LINKS_M[i];
        let m1 = 0.053;
        let m2 = [0.020, 0.017][i];
        let (motor, tip) = (0.328, 0.003);
        let (j1, j2) = (18.0e-7, 1.74e-7);
        StyxFinger {
            l1,
            l2,
            base_x: if i == 0 { -0.5 } else { 0.5 } * STYX_BASELINE_M,
            elbow: if i == 0 { 1.0 } else { -1.0 },
            a1: m1 * (l1 / 2.0).powi(2) + motor * l1 * l1 + j1 + (m2 + tip) * l1 * l1,
            a2: j2,
            b1: m2 * (l2 / 2.0).powi(2) + tip * l2 * l2,
            b2: 2.0 * m2 * l1 * (l2 / 2.0) + 2.0 * tip * l1 * l2,
            tau_max: STYX_TAU_MAX_NM,
        }
    }

    /// Fingertip centre K_i(θ) in the hand plane (m).
    pub fn tip(&self, q: [f64; 2]) -> [f64; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [
            self.base_x + self.l1 * s1 + self.l2 * s12,
            self.l1 * c1 + self.l2 * c12,
        ]
    }

    /// Jacobian J_i = ∂K_i/∂θ (App. A.1), row-major 2×2.
    pub fn jacobian(&self, q: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        [
            [self.l1 * c1 + self.l2 * c12, self.l2 * c12],
            [-self.l1 * s1 - self.l2 * s12, -self.l2 * s12],
        ]
    }

    /// The velocity-product acceleration J̇_i θ̇ of the fingertip (m/s²).
    pub fn jdot_qdot(&self, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (qd[0], qd[0] + qd[1]);
        [
            -self.l1 * s1 * w1 * w1 - self.l2 * s12 * w12 * w12,
            -self.l1 * c1 * w1 * w1 - self.l2 * c12 * w12 * w12,
        ]
    }

    /// The time derivative J̇_i (App. A.1), row-major 2×2.
    pub fn jacobian_dot(&self, q: [f64; 2], qd: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (qd[0], qd[0] + qd[1]);
        [
            [
                -self.l1 * s1 * w1 - self.l2 * s12 * w12,
                -self.l2 * s12 * w12,
            ],
            [
                -self.l1 * c1 * w1 - self.l2 * c12 * w12,
                -self.l2 * c12 * w12,
            ],
        ]
    }

    /// Mass matrix M_i(θ) of App. A.2 (kg m²), row-major 2×2.
    pub fn mass(&self, q: [f64; 2]) -> [[f64; 2]; 2] {
        let c2 = q[1].cos();
        let m12 = self.b1 + 0.5 * self.b2 * c2;
        [
            [self.a1 + self.b1 + self.b2 * c2, m12],
            [m12, self.a2 + self.b1],
        ]
    }

    /// Coriolis and centrifugal torques C_i(θ, θ̇) θ̇ of App. A.2 (N m).
    pub fn coriolis(&self, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        let s2 = q[1].sin();
        [
            self.b2 * s2 * (-0.5 * qd[1] * qd[1] - qd[0] * qd[1]),
            0.5 * self.b2 * s2 * qd[0] * qd[0],
        ]
    }

    /// A matrix C_i(θ, θ̇) with C_i θ̇ as above and Ṁ_i − 2C_i skew-symmetric
    /// (Christoffel form, h = −½ B2 sin θ2): `[[h θ̇2, h (θ̇1 + θ̇2)], [−h θ̇1, 0]]`.
    pub fn coriolis_matrix(&self, q: [f64; 2], qd: [f64; 2]) -> [[f64; 2]; 2] {
        let h = -0.5 * self.b2 * q[1].sin();
        [[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]]
    }

    /// Inverse kinematics of the fingertip centre in the working ("elbow out")
    /// configuration.
    pub fn inverse(&self, finger: usize, tip: [f64; 2]) -> Result<[f64; 2], StyxError> {
        let (x, y) = (tip[0] - self.base_x, tip[1]);
        let d2 = x * x + y * y;
        let c = (d2 - self.l1 * self.l1 - self.l2 * self.l2) / (2.0 * self.l1 * self.l2);
        if !c.is_finite() || c.abs() > 1.0 {
            let d = d2.sqrt();
            let reach = if c > 0.0 {
                d - (self.l1 + self.l2)
            } else {
                (self.l1 - self.l2).abs() - d
            };
            return Err(StyxError::Unreachable {
                finger,
                distance: reach,
            });
        }
        // Standard angles from +x, counter-clockwise: a1 = π/2 − θ1, a2 = −θ2.
        let a2 = -self.elbow * c.acos();
        let a1 = y.atan2(x) - (self.l2 * a2.sin()).atan2(self.l1 + self.l2 * a2.cos());
        Ok([std::f64::consts::FRAC_PI_2 - a1, -a2])
    }
}

/// The grasped object: a disc of radius r, mass m_o and inertia I_o about its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Radius r (m).
    pub radius: f64,
    /// Mass m_o (kg).
    pub mass: f64,
    /// Inertia I_o about the centre (kg m²).
    pub inertia: f64,
}

impl Disc {
    /// A uniform disc: I_o = ½ m_o r².
    pub fn uniform(radius: f64, mass: f64) -> Disc {
        Disc {
            radius,
            mass,
            inertia: 0.5 * mass * radius * radius,
        }
    }

    /// The object of the §4 experiment as assumed here (not in the scan): an
    /// aluminium-like disc of radius 2.5 cm and 50 g, far lighter than the fingers
    /// (§4.1.2: "the mass of the fingers is much heavier than the mass of the object").
    pub fn experiment() -> Disc {
        Disc::uniform(0.025, 0.050)
    }

    /// Checks that the parameters are positive and finite.
    pub fn check(&self) -> Result<(), StyxError> {
        for (what, v) in [
            ("object radius", self.radius),
            ("object mass", self.mass),
            ("object inertia", self.inertia),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(StyxError::BadParameter { what, value: v });
            }
        }
        Ok(())
    }
}

/// Fingertip radius r_f of App. A.3 (m).
pub const TIP_RADIUS_M: f64 = STYX_TIP_RADIUS_M;

/// The planar grasp map of eq. A.1 for contacts at `c ∓ r (cos φ, sin φ)`
/// (left finger first): it maps the finger forces `f_c = (f_1x, f_1y, f_2x, f_2y)`
/// on the object to the object force and torque `(f_x, f_y, τ)` about its centre.
/// Murray labels the finger at `+r(cos φ, sin φ)` "1"; here the left finger (at
/// `−r(cos φ, sin φ)`) comes first, as in the hand's finger order.
pub fn grasp_map(r: f64, phi: f64) -> Matrix3x4<f64> {
    let (s, c) = phi.sin_cos();
    Matrix3x4::new(
        1.0,
        0.0,
        1.0,
        0.0,
        0.0,
        1.0,
        0.0,
        1.0,
        r * s,
        -r * c,
        -r * s,
        r * c,
    )
}

/// The grasp map for point contacts at the given offsets from the object centre
/// (left, right): the third row is `r_i × f_i`.
pub fn grasp_map_offsets(r_left: [f64; 2], r_right: [f64; 2]) -> Matrix3x4<f64> {
    Matrix3x4::new(
        1.0,
        0.0,
        1.0,
        0.0,
        0.0,
        1.0,
        0.0,
        1.0,
        -r_left[1],
        r_left[0],
        -r_right[1],
        r_right[0],
    )
}

/// The null-space vector of eq. A.2, `[cos φ, sin φ, −cos φ, −sin φ]ᵀ`: with the
/// left finger first, positive multiples squeeze the object along the line
/// through the contacts.
pub fn null_vector(phi: f64) -> Vector4<f64> {
    let (s, c) = phi.sin_cos();
    Vector4::new(c, s, -c, -s)
}

/// The least-squares right inverse G⁺ = Gᵀ (G Gᵀ)⁻¹ (§3.3).
pub fn pseudo_inverse(g: &Matrix3x4<f64>) -> Result<Matrix4x3<f64>, StyxError> {
    let ggt = g * g.transpose();
    let inv = ggt.try_inverse().ok_or(StyxError::Singular {
        what: "G Gᵀ (coincident contacts)",
    })?;
    Ok(g.transpose() * inv)
}

/// The stacked hand Jacobian J_h = diag(J_1, J_2) (eq. 2.15).
pub fn hand_jacobian(fingers: &[StyxFinger; 2], q: &[f64; 4]) -> Matrix4<f64> {
    let mut j = Matrix4::zeros();
    for (i, f) in fingers.iter().enumerate() {
        let ji = f.jacobian([q[2 * i], q[2 * i + 1]]);
        for r in 0..2 {
            for c in 0..2 {
                j[(2 * i + r, 2 * i + c)] = ji[r][c];
            }
        }
    }
    j
}

/// Block-diagonal 4×4 from two 2×2 blocks.
pub(crate) fn block_diag(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    for r in 0..2 {
        for c in 0..2 {
            m[(r, c)] = a[r][c];
            m[(2 + r, 2 + c)] = b[r][c];
        }
    }
    m
}

/// The object mass matrix M_o = diag(m_o, m_o, I_o) (eq. 2.35).
pub fn object_mass(disc: &Disc) -> Matrix3<f64> {
    Matrix3::from_diagonal(&nalgebra::Vector3::new(disc.mass, disc.mass, disc.inertia))
}
