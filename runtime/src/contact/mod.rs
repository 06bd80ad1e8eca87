//! Contacts: contact models P / PF / SF with their wrench bases Q_i (the Karlsruhe paper §4.1),
//! and the rolling and slipping contact kinematics (the Karlsruhe paper §3.2–3.3, Montana §2).

mod force;
mod kinematics;
mod model;
mod rolling;

#[cfg(test)]
mod rolling_tests;

pub use force::ContactForce;
pub use kinematics::{
    contact_angle, contact_rates, initial_contact, montana_rates, object_contact_frame, pose_from,
    project, r_psi, r_psi3, tip_contact_frame, wrap_angle, ContactError, ContactRates,
    ContactState, Projection,
};
pub use model::{frame_from_normal, ConeRow, Contact, ContactModel, PyramidRows};
pub use rolling::{
    fingertip_pose, relative_twist, rk4_relative_step, rk4_rolling_step, rk4_rolling_step_kept,
    AtRest, DrivenFinger, Finger, FingerMotion, FingerStep, KeptGeometry, ScrewTrajectory,
    TipConstraint, Trajectory, DOMAIN_TOL,
};
