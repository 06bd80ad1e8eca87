//! Natural control (Murray 1989 §3.5, eq. 3.10, after Koditschek):
//! `τ = J_hᵀ G⁺ [M_h Ẍ_d + C_h(X, Ẋ) Ẋ_d + K_v ė + K_p e + N_h] (+ J_hᵀ f_N)`;
//! stable for any K_p, K_v > 0 by the skew symmetry of Ṁ_h − 2C_h, but the gains
//! are forces per metre, not frequencies (§4.1.4), hence the "equivalent gain"
//! scaling K ← diag(M_h) K of §4.2.

use nalgebra::{Vector3, Vector4};

use super::object::HandInObject;
use super::sim::{tracking_errors, Desired, Estimate};

/// The natural controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Natural {
    /// K_p (diagonal, N/m and N m/rad).
    pub kp: Vector3<f64>,
    /// K_v (diagonal, N s/m and N m s/rad).
    pub kv: Vector3<f64>,
}

impl Natural {
    /// The object force of eq. 3.10 (N_h = 0 on Styx).
    pub fn force(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector3<f64> {
        let (e, ed) = tracking_errors(est, des);
        held.mh * des.accel.vector()
            + held.ch * des.twist.vector()
            + self.kv.component_mul(&ed)
            + self.kp.component_mul(&e)
    }

    /// The tracking torques (without J_hᵀ f_N).
    pub fn torque(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector4<f64> {
        held.torque_map * self.force(held, est, des)
    }
}
