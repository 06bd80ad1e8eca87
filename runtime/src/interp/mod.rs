//! The interpreter: executes a checked program move by move on a backend, evaluates
//! stop conditions on what the backend sensed, checks the grasp forces of every
//! step, streams traces, reports; and the session that feeds it fragment by fragment.

pub mod analysis;
mod checks;
pub mod error;
pub mod forces;
mod grasp;
pub mod motion;
pub mod physics;
pub mod report;
pub mod run;
mod sense;
pub mod session;
mod step;
pub mod trace;
pub mod tracking;
mod trial;
pub mod verdict;
pub mod world;

pub use error::RunError;
pub use report::{Held, RunReport, StopReason};
pub use run::{Interpreter, Paused, RunOptions, StopFlag};
pub use session::{Output, Session};
