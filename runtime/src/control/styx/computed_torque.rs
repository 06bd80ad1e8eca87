//! Generalised computed torque (Murray 1989 §3.4, eq. 3.7, after Li, Hsu and Sastry):
//! `τ = J_hᵀ G⁺ [M_h (Ẍ_d + K_v ė + K_p e) + C_h Ẋ + N_h] (+ J_hᵀ f_N)`, giving
//! the linear error equation `ë + K_v ė + K_p e = 0` (eq. 3.9) when the model holds.

use nalgebra::{Vector3, Vector4};

use super::object::HandInObject;
use super::sim::{tracking_errors, Desired, Estimate};

/// The computed-torque controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputedTorque {
    /// K_p (diagonal, 1/s²).
    pub kp: Vector3<f64>,
    /// K_v (diagonal, 1/s).
    pub kv: Vector3<f64>,
}

impl ComputedTorque {
    /// The object force of eq. 3.7 (N_h = 0 on Styx).
    pub fn force(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector3<f64> {
        let (e, ed) = tracking_errors(est, des);
        held.mh * (des.accel.vector() + self.kv.component_mul(&ed) + self.kp.component_mul(&e))
            + held.ch * est.twist.vector()
    }

    /// The tracking torques (without J_hᵀ f_N).
    pub fn torque(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector4<f64> {
        held.torque_map * self.force(held, est, des)
    }
}
