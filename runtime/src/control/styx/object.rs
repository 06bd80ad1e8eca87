//! Hand dynamics in object coordinates (Murray 1989 §2.4, eq. 2.28–2.34), for point
//! contacts at the fingertip centres as the Styx controllers model them (§4,
//! assumption 3):
//!
//! `M_h Ẍ + C_h Ẋ + N_h = G J_h⁻ᵀ τ`, with `W = J_h⁻¹ Gᵀ` (θ̇ = W Ẋ),
//! `M_h = Wᵀ M W + M_o`, `C_h = C_o + Wᵀ (C W + M Ẇ)`, `Ẇ = J_h⁻¹ (Ġᵀ − J̇_h W)`,
//! `N_h = Wᵀ N` (N = 0 on Styx: horizontal plane, friction not modelled, §4
//! assumption 1), C_o = 0 in the plane (eq. 2.35). The object frame is the
//! controllers' estimate: centre = midpoint of the fingertip centres, φ = angle of
//! the line from the left to the right fingertip, contact offsets ±d/2 along it
//! (`dynamic_size` of App. B).

use nalgebra::{Matrix3, Matrix4, Matrix4x3, Vector3, Vector4};

use super::model::{
    block_diag, grasp_map_offsets, hand_jacobian, object_mass, pseudo_inverse, Disc, PlanarPose,
    PlanarTwist, StyxFinger,
};
use super::StyxError;

/// The object pose the controllers see: the midpoint of the fingertip centres and
/// the angle of the line from the left to the right fingertip.
pub fn grasp_pose(fingers: &[StyxFinger; 2], q: &[f64; 4]) -> PlanarPose {
    let pl = fingers[0].tip([q[0], q[1]]);
    let pr = fingers[1].tip([q[2], q[3]]);
    PlanarPose {
        x: 0.5 * (pl[0] + pr[0]),
        y: 0.5 * (pl[1] + pr[1]),
        phi: (pr[1] - pl[1]).atan2(pr[0] - pl[0]),
    }
}

/// The terms of the hand dynamics in object coordinates at one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct HandInObject {
    /// The object pose estimated from the fingertips.
    pub pose: PlanarPose,
    /// Unit vector from the left to the right fingertip centre (the squeeze line).
    pub line: [f64; 2],
    /// Grasp map G (eq. A.1 with the measured contact offsets).
    pub g: nalgebra::Matrix3x4<f64>,
    /// G⁺ = Gᵀ (G Gᵀ)⁻¹.
    pub g_pinv: Matrix4x3<f64>,
    /// Hand Jacobian J_h.
    pub jh: Matrix4<f64>,
    /// J_h⁻¹.
    pub jh_inv: Matrix4<f64>,
    /// Finger mass matrix M(θ) = diag(M_1, M_2).
    pub m: Matrix4<f64>,
    /// Coriolis torques C(θ, θ̇) θ̇.
    pub c_qdot: Vector4<f64>,
    /// W = J_h⁻¹ Gᵀ: joint velocities per object velocity.
    pub w: Matrix4x3<f64>,
    /// M_h (kg, kg m, kg m²).
    pub mh: Matrix3<f64>,
    /// C_h(X, Ẋ) as a matrix (C_h Ẋ is the velocity-product force).
    pub ch: Matrix3<f64>,
    /// The torque map J_hᵀ G⁺ from object forces to joint torques (eq. 3.6–3.11).
    pub torque_map: Matrix4x3<f64>,
}

impl HandInObject {
    /// Evaluates the terms at joint positions `q` and velocities `qd` for an object
    /// of mass/inertia `object` (its radius is not used: the contact offsets come
    /// from the fingertips).
    pub fn new(
        fingers: &[StyxFinger; 2],
        object: &Disc,
        q: &[f64; 4],
        qd: &[f64; 4],
    ) -> Result<HandInObject, StyxError> {
        let pl = fingers[0].tip([q[0], q[1]]);
        let pr = fingers[1].tip([q[2], q[3]]);
        let pose = grasp_pose(fingers, q);
        let (dx, dy) = (pr[0] - pl[0], pr[1] - pl[1]);
        let d = dx.hypot(dy);
        if d <= 1e-9 || !d.is_finite() {
            return Err(StyxError::Singular {
                what: "fingertips coincide",
            });
        }
        let line = [dx / d, dy / d];
        let rl = [pl[0] - pose.x, pl[1] - pose.y];
        let rr = [pr[0] - pose.x, pr[1] - pose.y];
        let g = grasp_map_offsets(rl, rr);
        let g_pinv = pseudo_inverse(&g)?;
        let jh = hand_jacobian(fingers, q);
        for (i, f) in fingers.iter().enumerate() {
            let det = f.l1 * f.l2 * q[2 * i + 1].sin();
            if det.abs() < 1e-6 {
                return Err(StyxError::Singular {
                    what: if i == 0 {
                        "left finger Jacobian (θ12 = 0 or π)"
                    } else {
                        "right finger Jacobian (θ22 = 0 or π)"
                    },
                });
            }
        }
        let jh_inv = jh.try_inverse().ok_or(StyxError::Singular {
            what: "hand Jacobian",
        })?;
        let ql = [q[0], q[1]];
        let qr = [q[2], q[3]];
        let (qdl, qdr) = ([qd[0], qd[1]], [qd[2], qd[3]]);
        let m = block_diag(fingers[0].mass(ql), fingers[1].mass(qr));
        let cm = block_diag(
            fingers[0].coriolis_matrix(ql, qdl),
            fingers[1].coriolis_matrix(qr, qdr),
        );
        let jd = block_diag(
            fingers[0].jacobian_dot(ql, qdl),
            fingers[1].jacobian_dot(qr, qdr),
        );
        let gt = g.transpose();
        let w = jh_inv * gt;
        // Angular velocity of the squeeze line from the fingertip velocities.
        let qdv = Vector4::from_column_slice(qd);
        let pd = jh * qdv;
        let (ddx, ddy) = (pd[2] - pd[0], pd[3] - pd[1]);
        let omega = (dx * ddy - dy * ddx) / (d * d);
        // Ġᵀ: the third column of each contact block is d/dt (k × r_i) = −ω r_i.
        let mut gdt = Matrix4x3::zeros();
        gdt[(0, 2)] = -omega * rl[0];
        gdt[(1, 2)] = -omega * rl[1];
        gdt[(2, 2)] = -omega * rr[0];
        gdt[(3, 2)] = -omega * rr[1];
        let wd = jh_inv * (gdt - jd * w);
        let mh = w.transpose() * m * w + object_mass(object);
        let ch = w.transpose() * (cm * w + m * wd);
        let c_qdot = cm * qdv;
        Ok(HandInObject {
            pose,
            line,
            g,
            g_pinv,
            jh,
            jh_inv,
            m,
            c_qdot,
            w,
            mh,
            ch,
            torque_map: jh.transpose() * g_pinv,
        })
    }

    /// The object velocity Ẋ implied by joint velocities θ̇ under the point-contact
    /// model (least squares on θ̇ = W Ẋ).
    pub fn object_velocity(&self, qd: &[f64; 4]) -> PlanarTwist {
        let wt = self.w.transpose();
        let v = (wt * self.w)
            .try_inverse()
            .map(|inv| inv * wt * Vector4::from_column_slice(qd))
            .unwrap_or_else(Vector3::zeros);
        PlanarTwist {
            vx: v[0],
            vy: v[1],
            omega: v[2],
        }
    }
}
