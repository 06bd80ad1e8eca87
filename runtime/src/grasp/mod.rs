//! Grasp analysis: the grip matrix G and null matrix N (seed 003 §4, seed 001 §2),
//! force closure and prehensility, grasp force optimisation (seed 003 §5–6),
//! Barkat's hyperstatic grasp (seed 002) and Montana's contact stability (seed 004).

mod grip;

pub use grip::GripMatrix;

pub mod barrier;
pub mod closure;
pub mod gfo;
pub mod hooke_jeeves;
pub mod lp;
pub mod max_margin;
pub mod min_normal;

#[cfg(test)]
mod gfo_tests;

pub use barrier::BarrierMinNormal;
pub use closure::{force_closure, force_closure_planar, ClosureReport, PlanarContact, PlanarGrasp};
pub use gfo::{
    ConstraintKind, ContactForce, ContactLimits, ForceSolution, GfoError, GfoMethod, GfoProblem,
    SolveStatus, TorqueLimit,
};
pub use hooke_jeeves::{hooke_jeeves, HookeJeevesReport, HookeJeevesSettings};
pub use lp::{DenseLp, LpError, LpStatus};
pub use max_margin::{max_margin_clarabel, MaxMarginSolver};
pub use min_normal::{MinNormalMethod, MinNormalSolver};
