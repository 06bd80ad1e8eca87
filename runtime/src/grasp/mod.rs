//! Grasp analysis: the grip matrix G and null matrix N (seed 003 §4, seed 001 §2),
//! force closure and prehensility, grasp force optimisation (seed 003 §5–6),
//! Barkat's hyperstatic grasp (seed 002) and Montana's contact stability (seed 004).

mod grip;

pub use grip::GripMatrix;

pub mod barkat;

pub use barkat::{
    evaluate as evaluate_barkat, solve as solve_barkat, solve_from as solve_barkat_from,
    BarkatContact, BarkatError, BarkatFinger, BarkatJoint, BarkatModel, BarkatProblem,
    BarkatSolution, Compliance, ContactForce, FingerBeam, FingerSolution, JointKind,
    ObjectDisplacement,
};
