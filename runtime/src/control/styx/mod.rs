//! The Styx two-finger planar hand and its controllers (Murray 1989 §2–4, App. A–B):
//! closed-form finger kinematics and Lagrangian dynamics ([`model`]), the grasp
//! map G and its null space (eq. A.1, A.2), the hand dynamics in object
//! coordinates M_h, C_h, N_h ([`object`], eq. 2.34), the rolling-contact plant
//! ([`plant`]), the internal force f_N (§3.6, [`internal`]), the five controllers
//! of §3 — joint control (3.4, [`joint`]), force transformation (3.6,
//! [`force_transform`]), computed torque (3.7, [`computed_torque`]), natural
//! (3.10, [`natural`]) and stiffness (3.11, [`stiffness`]) — and the sampled
//! simulation loop with the §4 circle experiment ([`sim`]).
//!
//! Symbols kept from the paper: θ, X = (x, y, φ), G, G⁺, J_h, M, C, N, M_o,
//! M_h, C_h, N_h, f_N, K_p, K_v, λ, ω_n, ζ.

pub mod computed_torque;
pub mod force_transform;
pub mod internal;
pub mod joint;
pub mod model;
pub mod natural;
pub mod object;
pub mod plant;
pub mod sim;
pub mod stiffness;

#[cfg(test)]
mod tests;

pub use internal::InternalForce;
pub use model::{grasp_map, null_vector, Disc, PlanarPose, PlanarTwist, StyxFinger};
pub use object::HandInObject;
pub use plant::{ContactForce, Plant};
pub use sim::{
    circle_experiment, CircleTrajectory, ControllerKind, Desired, Estimate, ExperimentResult,
    GainScaling, StyxConfig, StyxGains, StyxSim,
};

/// Failures of the Styx model, controllers and simulation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StyxError {
    /// A fingertip target is out of the finger's reach.
    Unreachable {
        /// Finger index (0 left, 1 right).
        finger: usize,
        /// How far outside the workspace the target is (m).
        distance: f64,
    },
    /// A matrix that must be inverted is singular.
    Singular {
        /// Which one.
        what: &'static str,
    },
    /// A parameter is out of range.
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The integration produced a non-finite state.
    Diverged,
}

impl std::fmt::Display for StyxError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StyxError::Unreachable { finger, distance } => write!(
                f,
                "the {} Styx finger cannot reach its target ({:.3} mm outside its workspace)",
                if *finger == 0 { "left" } else { "right" },
                distance * 1e3
            ),
            StyxError::Singular { what } => write!(f, "singular matrix: {what}"),
            StyxError::BadParameter { what, value } => {
                write!(f, "Styx parameter out of range: {what} = {value}")
            }
            StyxError::Diverged => write!(f, "the Styx simulation diverged"),
        }
    }
}

impl std::error::Error for StyxError {}
