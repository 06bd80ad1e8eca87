//! Grasp analysis: the grip matrix G and null matrix N (seed 003 §4, seed 001 §2),
//! force closure and prehensility, grasp force optimisation (seed 003 §5–6),
//! Barkat's hyperstatic grasp (seed 002) and Montana's contact stability (seed 004).

mod grip;
mod interval_search;
mod stability;
mod task_polytope;

pub use grip::{squeeze_basis, GripMatrix};
pub mod montana;

pub use interval_search::{
    interval_search, AreaGraspForce, BisectionOracle, FirstRun, IntervalSearchParams,
};
pub use montana::{MontanaContact, MontanaError, MontanaGrasp, MontanaReport};
pub use stability::{
    pair_squeezes, security_search, stability_search, ConeShape, GraspCones, GraspForce,
    PairSqueeze, Stability, StabilityError, TruncatedCone,
};
pub use task_polytope::{ForceArea, GraspForceArea, TaskAreaError, TaskPolytope, WrenchComponent};
pub mod barkat;
pub use barkat::{
    evaluate as evaluate_barkat, solve as solve_barkat, solve_from as solve_barkat_from,
    BarkatContact, BarkatError, BarkatFinger, BarkatJoint, BarkatModel, BarkatProblem,
    BarkatSolution, Compliance, ContactForce, FingerBeam, FingerSolution, JointKind,
    ObjectDisplacement,
};
