//! Backends: the worlds a program runs on (kinematic, rapier, styx) behind one trait (DESIGN.md §5).
//!
//! Each step the interpreter sends the planned object pose and twist, the object
//! stiffness of a compliant move, and the commanded finger joint positions, velocities,
//! torques and contact forces; the backend returns what was measured: the object's
//! pose, the environment wrench and contacts, and each finger's joints, contact force
//! and slip flag.

pub mod fixtures;
pub mod kinematic;
pub mod styx;

use crate::control::stiffness::EnvContact;
use crate::math::{Pose, Twist, Wrench};
use nalgebra::{Matrix6, Vector3};

/// What the interpreter commands for one finger in one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FingerCommand {
    /// Joint positions (rad or m).
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qdot: Vec<f64>,
    /// Joint torques τ = Jᵀ f (N·m or N).
    pub tau: Vec<f64>,
    /// Desired force on the object at the contact (world, N).
    pub force: Vector3<f64>,
    /// The contact point (world, m).
    pub point: Vector3<f64>,
}

/// One step's command.
#[derive(Debug, Clone, PartialEq)]
pub struct StepCommand<'a> {
    /// Time at the end of the step (s).
    pub t: f64,
    /// Step length (s).
    pub dt: f64,
    /// The planned object pose at `t`.
    pub object_pose: Pose,
    /// The planned object velocity at `t` (velocity of the centre of mass and angular
    /// velocity, world axes).
    pub object_twist: Twist,
    /// Object stiffness about the centre of mass (world axes) in a compliant move.
    pub stiffness: Option<&'a Matrix6<f64>>,
    /// Per-finger commands, in the hand's finger order.
    pub fingers: &'a [FingerCommand],
}

/// One finger's measurement.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FingerMeasurement {
    /// Joint positions.
    pub q: Vec<f64>,
    /// Force the finger applies to the object (world, N).
    pub force: Vector3<f64>,
    /// Whether the contact slips.
    pub slipping: bool,
}

/// What a backend measured at the end of a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Object pose.
    pub object_pose: Pose,
    /// Object velocity (centre of mass, world axes).
    pub object_twist: Twist,
    /// Wrench of the fixtures on the object, about its centre of mass, world axes.
    pub env_wrench: Wrench,
    /// Penetrating contacts with fixtures, each with the fixture's index.
    pub env_contacts: Vec<(usize, EnvContact)>,
    /// Per-finger measurements.
    pub fingers: Vec<FingerMeasurement>,
}

/// Failures of a backend.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BackendError {
    /// The simulation produced a non-finite state.
    Diverged {
        /// Simulated time (s).
        t: f64,
    },
    /// The backend's model rejected a command or its state (e.g. an unreachable
    /// or singular grasp on the Styx hand).
    Model {
        /// The backend's name.
        backend: &'static str,
        /// Simulated time (s).
        t: f64,
        /// What failed.
        reason: String,
    },
}

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BackendError::Diverged { t } => write!(f, "the simulation diverged at t = {t} s"),
            BackendError::Model { backend, t, reason } => {
                write!(f, "the {backend} backend failed at t = {t} s: {reason}")
            }
        }
    }
}

impl std::error::Error for BackendError {}

/// A world a program runs on.
pub trait Backend {
    /// The backend's name as written in scripts (`kinematic`, `rapier`, `styx`).
    fn name(&self) -> &'static str;

    /// Advances the world to `cmd.t` and reports what was measured.
    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Measurement, BackendError>;
}
