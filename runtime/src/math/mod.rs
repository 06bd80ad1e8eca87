//! Rigid-body mathematics: SE(3) poses, twists, wrenches and their adjoints,
//! screw motions (the Karlsruhe paper §3.1) and velocity profiles. SI units, `f64`, nalgebra.

pub(crate) mod buffers;
pub(crate) mod dense;
mod profile;
mod screw;
mod se3;

pub use profile::Profile;
pub use screw::ScrewMotion;
pub use se3::{hat, wrench_matrix, Pose, Twist, Wrench};
