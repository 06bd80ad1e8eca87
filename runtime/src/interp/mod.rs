//! The interpreter: executes a checked program move by move, evaluates stop
//! conditions, checks the grasp forces of every step, streams traces, reports.

pub mod error;
pub mod forces;
pub mod motion;
pub mod report;
pub mod run;
pub mod trace;
pub mod world;

pub use error::RunError;
pub use report::RunReport;
pub use run::{Interpreter, RunOptions};
