//! Individual joint control (Murray 1989 §3.2, eq. 3.4): the desired object motion is
//! turned into joint trajectories by the inverse kinematics of the grasp — which
//! needs the object radius — and each finger runs a computed-torque law in joint
//! space, `τ = M(θ)(θ̈_d + K_v ė_θ + K_p e_θ) + C(θ, θ̇)θ̇ + N + J_hᵀ f_N`
//! (f_N is added by the loop, [`super::sim`]).
//!
//! Setpoints: fingertip centres at `X_d ∓ (r̂ + r_f)(cos φ_d, sin φ_d)` with the
//! controller's radius r̂; `θ̇_d = J⁻¹ ṗ_d`, `θ̈_d = J⁻¹ (p̈_d − J̇ θ̇_d)` — §3.2's
//! `θ̈_d = Gᵀ J⁻¹ Ẍ_d + d/dt(Gᵀ J⁻¹) Ẋ_d` written per fingertip.

use nalgebra::Vector4;

use super::model::StyxFinger;
use super::object::HandInObject;
use super::sim::{Desired, Estimate};
use super::StyxError;

/// The joint controller.
#[derive(Debug, Clone, PartialEq)]
pub struct JointControl {
    /// The controller's finger model.
    pub fingers: [StyxFinger; 2],
    /// The object radius r̂ the inverse kinematics assumes (m).
    pub model_radius: f64,
    /// Fingertip radius r_f (m).
    pub tip_radius: f64,
    /// K_p = ω_n² (1/s²).
    pub kp: f64,
    /// K_v = 2ζω_n (1/s).
    pub kv: f64,
}

/// Joint setpoints θ_d, θ̇_d, θ̈_d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSetpoint {
    /// θ_d (rad).
    pub q: [f64; 4],
    /// θ̇_d (rad/s).
    pub qd: [f64; 4],
    /// θ̈_d (rad/s²).
    pub qdd: [f64; 4],
}

fn solve2(j: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    [
        (j[1][1] * b[0] - j[0][1] * b[1]) / det,
        (-j[1][0] * b[0] + j[0][0] * b[1]) / det,
    ]
}

impl JointControl {
    /// The joint setpoints for a desired object motion.
    pub fn setpoint(&self, des: &Desired) -> Result<JointSetpoint, StyxError> {
        let rho = self.model_radius + self.tip_radius;
        let (s, c) = des.pose.phi.sin_cos();
        let (w, al) = (des.twist.omega, des.accel.omega);
        let mut out = JointSetpoint {
            q: [0.0; 4],
            qd: [0.0; 4],
            qdd: [0.0; 4],
        };
        for (i, f) in self.fingers.iter().enumerate() {
            let sign = if i == 0 { -1.0 } else { 1.0 };
            let r = [sign * rho * c, sign * rho * s];
            let p = [des.pose.x + r[0], des.pose.y + r[1]];
            let pd = [des.twist.vx - w * r[1], des.twist.vy + w * r[0]];
            let pdd = [
                des.accel.vx - al * r[1] - w * w * r[0],
                des.accel.vy + al * r[0] - w * w * r[1],
            ];
            let q = f.inverse(i, p)?;
            let j = f.jacobian(q);
            if (j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs() < 1e-9 {
                return Err(StyxError::Singular {
                    what: "finger Jacobian at the joint setpoint",
                });
            }
            let qd = solve2(j, pd);
            let jd = f.jdot_qdot(q, qd);
            let qdd = solve2(j, [pdd[0] - jd[0], pdd[1] - jd[1]]);
            out.q[2 * i..2 * i + 2].copy_from_slice(&q);
            out.qd[2 * i..2 * i + 2].copy_from_slice(&qd);
            out.qdd[2 * i..2 * i + 2].copy_from_slice(&qdd);
        }
        Ok(out)
    }

    /// The tracking torques of eq. 3.4 (without J_hᵀ f_N), with M and C θ̇ held
    /// from the last update.
    pub fn torque(
        &self,
        held: &HandInObject,
        est: &Estimate,
        des: &Desired,
    ) -> Result<Vector4<f64>, StyxError> {
        let sp = self.setpoint(des)?;
        let mut a = Vector4::zeros();
        for k in 0..4 {
            let e = sp.q[k] - est.q[k];
            let ed = sp.qd[k] - est.qd[k];
            a[k] = sp.qdd[k] + self.kv * ed + self.kp * e;
        }
        Ok(held.m * a + held.c_qdot)
    }
}
