//! Stiffness control (Murray 1989 §3.5, eq. 3.11, after Sadegh and Slotine–Li):
//! `f = M_h (Ẍ_d + λ ė) + C_h(X, Ẋ)(Ẋ_d + λ e) + N_h + K_p e + K_v ė`,
//! `τ = J_hᵀ G⁺ f (+ J_hᵀ f_N)`. The scan prints Ẍ_o, Ẋ_o in the feedforward
//! terms; the closed loop (3.12) and the Lyapunov argument (3.13–3.17) need the
//! desired Ẍ_d, Ẋ_d (then `M_h (ë + λė) + C_h (ė + λe) + K_p e + K_v ė = 0`), which
//! is what is implemented (see docs/math/styx.md).

use nalgebra::{Vector3, Vector4};

use super::object::HandInObject;
use super::sim::{tracking_errors, Desired, Estimate};

/// The stiffness controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Stiffness {
    /// K_p (diagonal, N/m and N m/rad).
    pub kp: Vector3<f64>,
    /// K_v (diagonal, N s/m and N m s/rad).
    pub kv: Vector3<f64>,
    /// λ > 0 (1/s).
    pub lambda: f64,
}

impl Stiffness {
    /// The object force of eq. 3.11 (N_h = 0 on Styx).
    pub fn force(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector3<f64> {
        let (e, ed) = tracking_errors(est, des);
        held.mh * (des.accel.vector() + ed * self.lambda)
            + held.ch * (des.twist.vector() + e * self.lambda)
            + self.kp.component_mul(&e)
            + self.kv.component_mul(&ed)
    }

    /// The tracking torques (without J_hᵀ f_N).
    pub fn torque(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector4<f64> {
        held.torque_map * self.force(held, est, des)
    }
}
