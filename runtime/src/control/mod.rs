//! Control: object stiffness and admittance for compliant moves, and the Styx controllers (seed 001 §3).

pub mod stiffness;
pub mod styx;
