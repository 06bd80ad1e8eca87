//! Hands: kinematic chains of the fingers, forward kinematics, Jacobians, inverse kinematics, dynamics (the Karlsruhe paper §7, Murray 1989 App. A, Barkat & Lallemand 1994 §4.1).
//!
//! Model/Data split after Pinocchio: [`HandModel`] is the constant description
//! (fingers as serial chains of revolute/prismatic joints, base poses `hA_b`,
//! fingertips, limits, inertias), [`HandState`] the per-step joint positions,
//! velocities and kinematics workspace. One algorithm per file:
//! [`kinematics`] (FK), [`jacobian`] (spatial, body and point Jacobians),
//! [`ik`] (damped least squares with limits), [`dynamics`] (RNEA, CRBA);
//! [`presets`] holds the papers' hands (`karlsruhe`, `styx`, `barkat`); [`servo`] the
//! joint gains and default link masses a physics backend drives a finger with.

pub mod dynamics;
pub mod ik;
pub mod jacobian;
pub mod kinematics;
mod model;
pub mod presets;
pub mod servo;
#[cfg(test)]
mod testutil;

pub use dynamics::{crba, gravity_torques, nonlinear_effects, potential_energy, rnea};
pub use ik::{
    solve as solve_ik, solve_in as solve_ik_in, twist_step, velocity_step, IkError, IkOptions,
    IkSolution, IkTarget, IkWorkspace,
};
pub use jacobian::{
    body_jacobian, hand_point_jacobian, point_force_torques, point_jacobian, spatial_jacobian,
    wrench_torques,
};
pub use kinematics::{forward_kinematics, tip_pose, FingerKinematics};
pub use model::{
    FingerModel, Fingertip, HandError, HandModel, HandState, Joint, JointKind, JointLimits,
    LinkInertia,
};
