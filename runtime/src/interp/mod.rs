//! The interpreter: executes a checked program move by move, evaluates stop conditions, streams traces.

pub mod error;
pub mod forces;
pub mod motion;
pub mod trace;
pub mod world;

pub use error::RunError;
