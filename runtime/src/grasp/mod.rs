//! Grasp analysis: the grip matrix G and null matrix N (the Karlsruhe paper §4, Murray 1989 §2),
//! force closure and prehensility, grasp force optimisation (the Karlsruhe paper §5–6),
//! Barkat's hyperstatic grasp (Barkat & Lallemand 1994) and Montana's contact stability (Montana §3–§6).

mod certificate;
mod conic;
mod dense_conic;
mod grip;
mod interval_search;
mod stability;
mod task_polytope;

pub mod barkat;
pub mod barrier;
pub mod closure;
pub mod gfo;
pub mod hooke_jeeves;
pub mod kinetic;
pub mod lp;
pub mod max_margin;
pub mod min_normal;
pub mod montana;
pub mod primal_dual;

#[cfg(test)]
mod gfo_tests;
#[cfg(test)]
mod testutil;

pub use barkat::{
    evaluate as evaluate_barkat, solve as solve_barkat, solve_from as solve_barkat_from,
    BarkatContact, BarkatError, BarkatFinger, BarkatJoint, BarkatModel, BarkatProblem,
    BarkatSolution, Compliance, FingerBeam, FingerSolution, ObjectDisplacement,
};
pub use barrier::BarrierMinNormal;
pub use closure::{force_closure, force_closure_planar, ClosureReport, PlanarContact, PlanarGrasp};
pub use gfo::{
    ConstraintKind, ContactLimits, ContactSolution, GfoError, GfoMethod, GfoProblem, GfoSolution,
    SolveStatus, TorqueLimit,
};
pub use grip::{
    fill_grip_map, fill_squeeze_basis, grip_map, min_norm_force, min_norm_force_into,
    squeeze_basis, GripMatrix, MinNormBuffers, MAX_FAST_COLS,
};
pub use hooke_jeeves::{hooke_jeeves, HookeJeevesReport, HookeJeevesSettings};
pub use interval_search::{
    interval_search, AreaGraspForce, BisectionOracle, FirstRun, IntervalSearchParams,
};
pub use lp::{DenseLp, LpError, LpStatus};
pub use max_margin::{confirm_with_exact_cones, max_margin_clarabel, MaxMarginSolver};
pub use min_normal::{MinNormalMethod, MinNormalSolver};
pub use montana::{MontanaContact, MontanaError, MontanaGrasp, MontanaReport};
pub use primal_dual::{PrimalDualFailure, PrimalDualMinNormal, PrimalDualOutcome};
pub use stability::{
    pair_squeezes, security_search, stability_search, ConeShape, GraspCones, GraspForce,
    PairSqueeze, Stability, StabilityError, TruncatedCone,
};
pub use task_polytope::{ForceArea, GraspForceArea, TaskAreaError, TaskPolytope, WrenchComponent};
