//! The interpreter: executes a checked program move by move, evaluates stop conditions, streams traces.

pub mod trace;
