//! Control: object stiffness and admittance for compliant moves, and the Styx controllers (Murray 1989 §3).

pub mod stiffness;
pub mod styx;
