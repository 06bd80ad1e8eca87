//! Force transformation (Murray 1989 §3.3, eq. 3.6): a computed-torque law for the
//! object alone, `F_o = M_o (Ẍ_d + K_v ė_x + K_p e_x)`, mapped to the fingertips by
//! G⁺ and to the joints by J_hᵀ: `τ = J_hᵀ G⁺ F_o (+ J_hᵀ f_N)`. It ignores the
//! finger dynamics, which on Styx dominate (§4.1.2).

use nalgebra::{Vector3, Vector4};

use super::model::{object_mass, Disc};
use super::object::HandInObject;
use super::sim::{tracking_errors, Desired, Estimate};

/// The force-transformation controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceTransform {
    /// The controller's object model (M_o).
    pub object: Disc,
    /// K_p (diagonal, 1/s²).
    pub kp: Vector3<f64>,
    /// K_v (diagonal, 1/s).
    pub kv: Vector3<f64>,
}

impl ForceTransform {
    /// The object force F_o of eq. 3.5.
    pub fn force(&self, est: &Estimate, des: &Desired) -> Vector3<f64> {
        let (e, ed) = tracking_errors(est, des);
        object_mass(&self.object)
            * (des.accel.vector() + self.kv.component_mul(&ed) + self.kp.component_mul(&e))
    }

    /// The tracking torques of eq. 3.6 (without J_hᵀ f_N).
    pub fn torque(&self, held: &HandInObject, est: &Estimate, des: &Desired) -> Vector4<f64> {
        held.torque_map * self.force(est, des)
    }
}
