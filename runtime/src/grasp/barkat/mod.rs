//! Barkat & Lallemand's hyperstatic grasp with finger compliance (Barkat & Lallemand 1994 §2–4):
//! the grasping forces, securing efforts, joint variations and object displacement
//! of a multi-finger gripper whose fingers bend, chosen by the cone-angle criterion.
//!
//! Symbols kept from the paper (all in the gripper frame R, SI units):
//! - `F` grasping forces, `S` securing efforts (joint actuator force or torque),
//!   `δq` joint variations while securing, `d = (GG', θ)` object displacement
//!   (translation of the centre of mass G and small rotation θ);
//! - `J` block Jacobian of the fingertips (eq. 4, 9), `C` block compliance (eq. 6,
//!   9, 27, Appendix), `H` object displacement matrix (eq. 15), `φ_i = arctan μ_i`.
//!
//! Equations: equilibrium (eq. 1–2), continuity of displacements `C F + J δq − H d = 0`
//! (eq. 19), securing `Jᵀ F + S = 0` (eq. 23), bounds `|S_j| ≤ S_j,max` (eq. 26), and
//! the criterion `Σ (arctan(T_i/N_i) − φ_i)²` (eq. 24–25).
//!
//! Sign convention: the paper's `F` is the force of the object on the finger. This
//! module reports `P = −F`, the force each finger applies to the object (normal
//! component N > 0), so securing is `S = Jᵀ P` and continuity reads
//! `J δq − H d = C P`. Forces are additionally kept inside their friction cones
//! (`T ≤ μ N`) and above a small normal force; see `docs/math/barkat.md`.

mod beam;
pub mod lms;
mod securing;

pub use beam::FingerBeam;
pub use securing::{evaluate, solve, solve_from, MAX_ITER as MAX_ITERATIONS};

use crate::contact::ContactForce;
pub use crate::hand::JointKind;
use crate::math::Wrench;
use dexl_lang::run_error::RunCode;
use nalgebra::{Matrix3, Vector3};
use std::fmt;

/// One joint of a finger (one mobility of the kinematic chain C_i).
#[derive(Debug, Clone, PartialEq)]
pub struct BarkatJoint {
    /// Prismatic (`δq` in m, `S` in N) or revolute (`δq` in rad, `S` in N·m).
    pub kind: JointKind,
    /// Unit axis in the gripper frame (translation direction or rotation axis).
    pub axis: Vector3<f64>,
    /// A point on the rotation axis (ignored for prismatic joints), gripper frame.
    pub point: Vector3<f64>,
    /// Bound `S_max` on the securing effort (N or N·m): `f64::INFINITY` for no
    /// bound, `0` for a joint that is not powered (`S = 0`).
    pub s_max: f64,
}

impl BarkatJoint {
    /// A prismatic joint along `axis`.
    pub fn prismatic(axis: Vector3<f64>, s_max: f64) -> Self {
        Self {
            kind: JointKind::Prismatic,
            axis,
            point: Vector3::zeros(),
            s_max,
        }
    }

    /// A revolute joint about `axis` through `point`.
    pub fn revolute(axis: Vector3<f64>, point: Vector3<f64>, s_max: f64) -> Self {
        Self {
            kind: JointKind::Revolute,
            axis,
            point,
            s_max,
        }
    }

    /// Column of the fingertip Jacobian (eq. 4): `∂A/∂q` at the fingertip `a`.
    pub fn jacobian_column(&self, a: &Vector3<f64>) -> Vector3<f64> {
        let u = self.axis.normalize();
        match self.kind {
            JointKind::Prismatic => u,
            JointKind::Revolute => u.cross(&(a - self.point)),
        }
    }
}

/// Compliance of a finger with its joints locked.
#[derive(Debug, Clone, PartialEq)]
pub enum Compliance {
    /// The angled beam of the paper's appendix.
    Beam(FingerBeam),
    /// A given symmetric positive semi-definite 3×3 compliance (m/N), gripper frame.
    Matrix(Matrix3<f64>),
}

impl Compliance {
    /// The 3×3 compliance in the gripper frame, if the description is valid.
    pub fn matrix(&self) -> Option<Matrix3<f64>> {
        match self {
            Compliance::Beam(b) if b.is_valid() => b.compliance(),
            Compliance::Beam(_) => None,
            Compliance::Matrix(m) => {
                let ok = m.iter().all(|v| v.is_finite())
                    && (m - m.transpose()).norm() <= 1e-9 * m.norm()
                    && m.symmetric_eigen()
                        .eigenvalues
                        .iter()
                        .all(|&e| e >= -1e-12 * m.norm());
                ok.then_some(*m)
            }
        }
    }
}

/// One finger: a serial chain of joints ending at one contact, and its compliance.
#[derive(Debug, Clone, PartialEq)]
pub struct BarkatFinger {
    /// Finger name for reports (C1, C2 …).
    pub name: String,
    /// Joints from base to tip.
    pub joints: Vec<BarkatJoint>,
    /// Compliance of the finger with locked joints.
    pub compliance: Compliance,
}

/// The gripper: its fingers, in contact order.
#[derive(Debug, Clone, PartialEq)]
pub struct BarkatModel {
    /// Finger i touches contact i.
    pub fingers: Vec<BarkatFinger>,
}

impl BarkatModel {
    /// Total number of mobilities m.
    pub fn mobilities(&self) -> usize {
        self.fingers.iter().map(|f| f.joints.len()).sum()
    }
}

/// A point contact with friction, in the gripper frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarkatContact {
    /// Initial contact point A_i (m).
    pub point: Vector3<f64>,
    /// Inward normal (the direction the finger pushes; the paper lists outward ones).
    pub normal: Vector3<f64>,
    /// Coulomb coefficient μ_i = tan φ_i (> 0).
    pub mu: f64,
}

/// A grasp to secure: contacts, the object's load and the gripper.
#[derive(Debug, Clone, PartialEq)]
pub struct BarkatProblem {
    /// One contact per finger, in finger order.
    pub contacts: Vec<BarkatContact>,
    /// Centre of mass G (m): the reference point of the object displacement `d`.
    pub centre_of_mass: Vector3<f64>,
    /// Weight `m g` as a force vector (N), acting at G.
    pub weight: Vector3<f64>,
    /// Any further external wrench on the object, about the gripper origin.
    pub load: Wrench,
    /// The gripper.
    pub model: BarkatModel,
    /// Smallest admissible normal force (N); keeps every contact pressed.
    pub min_normal: f64,
    /// Bounds `[lo, hi]` on each contact's normal force (N), in contact order, on
    /// top of `min_normal` (`hi` may be +∞); empty for none.
    pub normal_limits: Vec<[f64; 2]>,
    /// Largest number of optimisation steps (`None`: the solver's own limit, 200).
    pub max_iterations: Option<usize>,
}

impl BarkatProblem {
    /// A problem with weight only and `min_normal` = 0.1 % of the weight.
    pub fn new(
        contacts: Vec<BarkatContact>,
        centre_of_mass: Vector3<f64>,
        weight: Vector3<f64>,
        model: BarkatModel,
    ) -> Self {
        let min_normal = (1e-3 * weight.norm()).max(1e-9);
        Self {
            contacts,
            centre_of_mass,
            weight,
            load: Wrench::zero(),
            model,
            min_normal,
            normal_limits: Vec::new(),
            max_iterations: None,
        }
    }

    /// The bounds on contact `i`'s normal force: `[max(min_normal, lo), hi]` (N).
    pub fn normal_bounds(&self, i: usize) -> [f64; 2] {
        let [lo, hi] = self
            .normal_limits
            .get(i)
            .copied()
            .unwrap_or([0.0, f64::INFINITY]);
        [lo.max(self.min_normal), hi]
    }

    /// External wrench on the object about the gripper origin: weight at G plus load.
    pub fn external_wrench(&self) -> Wrench {
        Wrench::force_at(self.weight, &self.centre_of_mass) + self.load
    }
}

/// Small rigid displacement of the object while securing: `d = (GG', θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectDisplacement {
    /// Translation of the centre of mass GG' (m).
    pub translation: Vector3<f64>,
    /// Small rotation vector θ (rad).
    pub rotation: Vector3<f64>,
}

impl ObjectDisplacement {
    /// Displacement of the object point initially at `a` (eq. 15, `H d`).
    pub fn point_displacement(&self, a: &Vector3<f64>, centre: &Vector3<f64>) -> Vector3<f64> {
        self.translation + self.rotation.cross(&(a - centre))
    }
}

/// Results of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerSolution {
    /// Finger name.
    pub name: String,
    /// Its grasping force on the object (gripper frame; its contact frame has
    /// origin A_i, z = inward normal).
    pub force: ContactForce,
    /// Friction angle φ = arctan μ (rad).
    pub friction_angle: f64,
    /// Securing effort S of each joint (N or N·m), `S = Jᵀ P`.
    pub securing: Vec<f64>,
    /// Joint variation δq of each joint while securing (m or rad).
    pub joint_variations: Vec<f64>,
    /// Deflection of the fingertip due to compliance, `C F = −C P` (m).
    pub deflection: Vector3<f64>,
}

/// The optimal securing of a grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct BarkatSolution {
    /// Per finger, in model order.
    pub fingers: Vec<FingerSolution>,
    /// Object displacement d.
    pub displacement: ObjectDisplacement,
    /// The criterion Σ (arctan(T_i/N_i) − φ_i)² (rad²).
    pub objective: f64,
    /// Optimisation iterations used (0 when the forces were determined).
    pub iterations: usize,
}

impl BarkatSolution {
    /// All securing efforts S, finger by finger.
    pub fn securing(&self) -> Vec<f64> {
        self.fingers
            .iter()
            .flat_map(|f| f.securing.clone())
            .collect()
    }

    /// All joint variations δq, finger by finger.
    pub fn delta_q(&self) -> Vec<f64> {
        self.fingers
            .iter()
            .flat_map(|f| f.joint_variations.clone())
            .collect()
    }

    /// Cone angles arctan(T_i/N_i) (rad).
    pub fn cone_angles(&self) -> Vec<f64> {
        self.fingers.iter().map(|f| f.force.cone_angle()).collect()
    }
}

/// Why a Barkat grasp could not be solved.
#[derive(Debug, Clone, PartialEq)]
pub enum BarkatError {
    /// Contacts and fingers differ in number.
    ContactCount {
        /// Number of contacts.
        contacts: usize,
        /// Number of fingers.
        fingers: usize,
    },
    /// A parameter is out of range (NaN, zero normal, μ ≤ 0, invalid beam …).
    BadInput {
        /// Which finger or contact (index from 1), if any.
        finger: Option<usize>,
        /// What is wrong.
        what: String,
    },
    /// No contact forces at all balance the load (e.g. contacts on one line).
    NoEquilibrium {
        /// Smallest achievable ‖G P + w‖ relative to ‖w‖.
        residual: f64,
    },
    /// With locked joints the object and fingers can still move together, so δq
    /// and d are not determined (`[J  −H]` has a null space).
    Mechanism {
        /// Dimension of the free motion.
        dof: usize,
    },
    /// No equilibrium force lies inside every friction cone and within every
    /// normal-force bound, whatever the securing efforts.
    NoFrictionalEquilibrium,
    /// The load needs a securing effort beyond an actuator bound (eq. 26).
    SecuringLimit {
        /// Finger name.
        finger: String,
        /// Joint index within the finger (from 1).
        joint: usize,
        /// Smallest peak |S| any admissible force distribution needs at this joint.
        required: f64,
        /// The bound S_max.
        limit: f64,
        /// `required − limit`.
        excess: f64,
    },
    /// The convex solver failed.
    Solver {
        /// Which stage ("phase 1", "step").
        stage: &'static str,
        /// Solver status.
        status: String,
    },
}

impl BarkatError {
    /// Diagnostic code.
    pub fn code(&self) -> RunCode {
        match self {
            BarkatError::ContactCount { .. } | BarkatError::BadInput { .. } => {
                RunCode::GraspBarkatInput
            }
            BarkatError::NoEquilibrium { .. } => RunCode::GraspNoEquilibrium,
            BarkatError::Mechanism { .. } => RunCode::GraspBarkatMechanism,
            BarkatError::NoFrictionalEquilibrium | BarkatError::SecuringLimit { .. } => {
                RunCode::GraspInfeasible
            }
            BarkatError::Solver { .. } => RunCode::GraspSolver,
        }
    }
}

impl fmt::Display for BarkatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BarkatError::ContactCount { contacts, fingers } => {
                write!(f, "{contacts} contacts for {fingers} fingers: give one contact per finger")
            }
            BarkatError::BadInput { finger: Some(i), what } => write!(f, "finger {i}: {what}"),
            BarkatError::BadInput { finger: None, what } => write!(f, "{what}"),
            BarkatError::NoEquilibrium { residual } => write!(
                f,
                "the contacts cannot balance the load (relative residual {residual:.3e})"
            ),
            BarkatError::Mechanism { dof } => write!(
                f,
                "with locked joints the grasp still moves ({dof} degrees of freedom): δq and d are undetermined"
            ),
            BarkatError::NoFrictionalEquilibrium => {
                write!(f, "no equilibrium force lies inside every friction cone and within the normal-force bounds")
            }
            BarkatError::SecuringLimit {
                finger,
                joint,
                required,
                limit,
                excess,
            } => write!(
                f,
                "finger {finger} joint {joint} needs |S| = {required:.6} but S_max = {limit:.6} (exceeds by {excess:.6})"
            ),
            BarkatError::Solver { stage, status } => write!(f, "solver failed in {stage}: {status}"),
        }
    }
}

impl std::error::Error for BarkatError {}

#[cfg(test)]
mod tests;
