//! Backends: the worlds a program runs on (kinematic, rapier, styx) behind one seam (docs/design.md §5).
//!
//! The interpreter describes the world as a move begins in a [`World`] (the grasped
//! object with its mass properties, the fixtures, the hand and its joint state, the
//! grasp's contacts, gravity, the timestep) and asks the chosen backend to build
//! itself from it ([`build`]). Each step it sends a [`StepCommand`] (the planned
//! object pose and twist, the object stiffness of a compliant move, and per contact
//! the finger's joint positions, velocities and torques and the desired contact
//! force) and the backend answers with what it sensed, a [`Sensors`] snapshot. Stop
//! conditions are pure functions of that snapshot.
//!
//! A backend says what it is ([`BackendKind`]): a kinematic backend's contact forces
//! are the plan's (the interpreter fills them in from the force solution), a dynamic
//! backend's are its own. A backend that can say what it would sense at a command
//! without advancing ([`Backend::preview`]) lets the interpreter find the exact time
//! inside a step at which a guarded move's condition first holds.

pub mod fixtures;
pub mod kinematic;
pub mod rapier;
pub mod rapier_chains;
pub mod rapier_manifolds;
pub mod styx;

use crate::control::stiffness::EnvContact;
use crate::geometry::body::Body;
use crate::hand::HandModel;
use crate::math::{Pose, Twist, Wrench};
use fixtures::Fixtures;
use nalgebra::{DVector, Matrix3, Matrix6, Vector3};
use std::rc::Rc;

/// What a backend is: whose forces it measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// The commanded motion happens exactly; the contact forces are the plan's.
    Kinematic,
    /// The world integrates its own dynamics; its contact forces are measured.
    Dynamic,
}

/// The grasped object as a backend sees it.
#[derive(Clone)]
pub struct WorldObject {
    /// The body (solid and script frame).
    pub body: Body,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the object's frame (m).
    pub center_of_mass: Vector3<f64>,
    /// Inertia about the centre of mass, object axes (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Pose in the world as the move begins.
    pub pose: Pose,
}

/// One contact of the grasp as a backend sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldContact {
    /// The contact's name in the script (`f1`).
    pub name: String,
    /// Index of its finger in the hand, when a finger makes it.
    pub finger: Option<usize>,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// The contact point on the object (world, m).
    pub point: Vector3<f64>,
    /// The object's outward normal there (world).
    pub normal: Vector3<f64>,
}

/// The hand of the grasp and its joint state.
#[derive(Clone)]
pub struct WorldHand {
    /// The kinematic model.
    pub model: HandModel,
    /// Joint positions per finger.
    pub q: Vec<DVector<f64>>,
    /// Joint velocities per finger.
    pub qdot: Vec<DVector<f64>>,
}

/// Everything a backend is built from: the world as a move begins.
#[derive(Clone)]
pub struct World {
    /// Simulated time (s).
    pub t: f64,
    /// Timestep of the program (s).
    pub dt: f64,
    /// Gravity (m/s², world).
    pub gravity: Vector3<f64>,
    /// The grasped object.
    pub object: WorldObject,
    /// The fixtures around it (shared with the interpreter's distance queries).
    pub fixtures: Rc<Fixtures>,
    /// The hand holding it (none for analysis grasps).
    pub hand: Option<WorldHand>,
    /// The grasp's contacts, in the grasp's order.
    pub contacts: Vec<WorldContact>,
    /// The squeeze the move asks for (`internal (λ, …)`, its first entry, N), for
    /// backends whose controllers choose their own internal forces.
    pub squeeze_n: Option<f64>,
}

/// What the interpreter commands at one contact in one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactCommand {
    /// Desired force on the object at the contact (world, N).
    pub force: Vector3<f64>,
    /// The contact point (world, m).
    pub point: Vector3<f64>,
    /// The planned contact's normal, out of the object (world, unit).
    pub normal: Vector3<f64>,
}

/// What the interpreter commands for one finger's joints in one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointCommand {
    /// Joint positions (rad or m).
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qdot: Vec<f64>,
    /// Joint torques τ = Jᵀ f (N·m or N); empty when the plan has none.
    pub tau: Vec<f64>,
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
    /// Per-contact commands, in the grasp's contact order.
    pub contacts: &'a [ContactCommand],
    /// Per-finger joint commands, in the hand's finger order.
    pub joints: &'a [JointCommand],
}

/// What was sensed at one contact.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactSensor {
    /// Force on the object at the contact (world, N).
    pub force: Vector3<f64>,
    /// Moment on the object about the contact point (world, N·m).
    pub moment: Vector3<f64>,
    /// Normal component of the force (N).
    pub normal_n: f64,
    /// Tangential magnitude of the force (N).
    pub tangential_n: f64,
    /// Sliding velocity of the fingertip over the object (world, m/s).
    pub slip_velocity: Vector3<f64>,
    /// Whether the contact slips (its force left the friction cone, or it slides).
    pub slipping: bool,
}

/// What was sensed at one finger's joints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointSensor {
    /// Joint positions (rad or m).
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qdot: Vec<f64>,
    /// Joint torques applied in the step (N·m or N); empty when the backend does
    /// not drive the joints (only rapier's chains do).
    pub tau: Vec<f64>,
}

/// What a backend sensed at the end of a step: the value stop conditions read.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// Simulated time (s).
    pub t: f64,
    /// Object pose.
    pub object_pose: Pose,
    /// Object velocity (centre of mass, world axes).
    pub object_twist: Twist,
    /// Wrench of all fixtures on the object, about the object's origin, world axes.
    pub env_wrench: Wrench,
    /// The same per fixture, in the fixtures' order.
    pub fixture_wrenches: Vec<Wrench>,
    /// Penetrating contacts with fixtures, each with the fixture's index.
    pub env_contacts: Vec<(usize, EnvContact)>,
    /// Per grasp contact, in the grasp's order.
    pub contacts: Vec<ContactSensor>,
    /// Per finger of the hand, in the hand's order.
    pub joints: Vec<JointSensor>,
    /// Body–body distances and depths the interpreter asked for, in its order (m).
    pub probes: Vec<f64>,
}

impl Sensors {
    /// The wrench of each of `n` fixtures from the penetrating contacts, about `at`.
    pub fn fixture_wrenches(
        n: usize,
        contacts: &[(usize, EnvContact)],
        at: &Vector3<f64>,
    ) -> Vec<Wrench> {
        let mut out = Vec::with_capacity(n);
        Self::fixture_wrenches_into(n, contacts, at, &mut out);
        out
    }

    /// [`Sensors::fixture_wrenches`] written into `out` (its vector reused).
    pub fn fixture_wrenches_into(
        n: usize,
        contacts: &[(usize, EnvContact)],
        at: &Vector3<f64>,
        out: &mut Vec<Wrench>,
    ) {
        out.clear();
        out.resize(n, Wrench::zero());
        for (i, c) in contacts {
            if let Some(w) = out.get_mut(*i) {
                *w = *w + Wrench::force_at(c.force(), &(c.point - at));
            }
        }
    }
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
    /// The backend cannot hold this world (e.g. Styx and an object that is not a disc).
    Unsupported {
        /// What it cannot hold.
        reason: String,
        /// What to do instead.
        help: String,
    },
    /// A finger's joints stayed at their torque limits.
    Saturated {
        /// Simulated time (s).
        t: f64,
        /// Index of the finger in the hand.
        finger: usize,
        /// Steps in a row at the limit.
        steps: usize,
        /// Index of the joint most over its limit in the last step.
        joint: usize,
        /// By how much the torque asked of it exceeded its limit (N·m or N).
        excess: f64,
    },
    /// A contact of the plant lost: its force pulled (the tip left the object) or
    /// stayed outside its friction cone for `ticks` control ticks.
    ContactLost {
        /// Time (s).
        t: f64,
        /// The contact's name.
        contact: String,
        /// Whether the force pulled (the tip leaves the object).
        leaving: bool,
        /// Normal force (N), positive pushing.
        normal_n: f64,
        /// |tangential force| (N).
        tangential_n: f64,
        /// Friction coefficient.
        mu: f64,
        /// Control ticks in a row.
        ticks: usize,
    },
    /// The backend is not part of this build.
    Unavailable {
        /// The backend's name.
        backend: &'static str,
    },
}

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BackendError::Diverged { t } => write!(f, "the simulation diverged at t = {t} s"),
            BackendError::Model { backend, t, reason } => {
                write!(f, "the {backend} backend failed at t = {t} s: {reason}")
            }
            BackendError::Unsupported { reason, .. } => f.write_str(reason),
            BackendError::Saturated {
                t,
                finger,
                steps,
                joint,
                excess,
            } => write!(
                f,
                "finger {} stayed at its joint torque limits for {steps} steps (until t = {t:.4} s): joint {} asked for {excess:.4} N·m (N) more than its limit",
                finger + 1,
                joint + 1
            ),
            BackendError::ContactLost {
                t,
                contact,
                leaving,
                normal_n,
                tangential_n,
                mu,
                ticks,
            } => {
                if *leaving {
                    write!(
                        f,
                        "contact `{contact}` left the object at t = {t:.4} s: its force pulled ({normal_n:.3} N normal) for {ticks} control ticks"
                    )
                } else {
                    write!(
                        f,
                        "contact `{contact}` left its friction cone at t = {t:.4} s for {ticks} control ticks: |f_t| = {tangential_n:.3} N > μ f_n = {:.3} N, by {:.3} N",
                        mu * normal_n,
                        tangential_n - mu * normal_n
                    )
                }
            }
            BackendError::Unavailable { backend } => {
                write!(f, "the {backend} backend is not available in this build")
            }
        }
    }
}

impl std::error::Error for BackendError {}

/// A world a program runs on.
pub trait Backend {
    /// The backend's name as written in scripts (`kinematic`, `rapier`, `styx`).
    fn name(&self) -> &'static str;

    /// Whether its measured forces are its own.
    fn kind(&self) -> BackendKind;

    /// Advances the world to `cmd.t` and reports what was sensed.
    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Sensors, BackendError>;

    /// What the world would sense if the current step ended at `cmd`, without
    /// advancing it: `None` when the backend cannot know without simulating. A
    /// guarded move on a backend that answers stops at the exact time its
    /// condition first holds instead of at the end of the step that crossed it.
    fn preview(&self, cmd: &StepCommand<'_>) -> Option<Result<Sensors, BackendError>> {
        let _ = cmd;
        None
    }

    /// [`Backend::preview`] given a spent snapshot `spare` whose vectors the
    /// preview may fill instead of allocating its own (the kinematic world's does).
    fn preview_with(
        &self,
        cmd: &StepCommand<'_>,
        spare: Sensors,
    ) -> Option<Result<Sensors, BackendError>> {
        let _ = spare;
        self.preview(cmd)
    }

    /// A snapshot of an earlier step the interpreter no longer reads: a backend may
    /// keep its vectors for the snapshots of its next steps (the kinematic world
    /// does, so that its step allocates nothing).
    fn recycle(&mut self, spent: Sensors) {
        let _ = spent;
    }

    /// What settling the grasp did before the first step, for backends that settle.
    fn settle(&self) -> Option<Settle> {
        None
    }

    /// Whether this is a physics world of the grasp's own (rapier): it lives from
    /// move to move of one grasp, is pushed with the planned forces from its first
    /// step, and its departures from the plan are observed. Styx runs its own
    /// controller and the kinematic world is the plan, so they say no.
    fn is_physical(&self) -> bool {
        false
    }

    /// Whether a contact declared `rolls` rolls in this world. Rapier's tip model
    /// holds each fingertip ball at a point fixed on the object it holds, so the
    /// interpreter keeps such a contact at its grasped point there (its forces are
    /// then planned at the point where the ball touches); the kinematic world and
    /// rapier's chains (real fingers) roll them by Montana's equations.
    fn contacts_roll(&self) -> bool {
        true
    }

    /// The contact forces the backend's own controller planned this step, per
    /// grasp contact in world axes (N); `None` when the plan is the interpreter's
    /// (Styx plans its own, Murray 1989 §3).
    fn planned_forces(&self) -> Option<&[Vector3<f64>]> {
        None
    }

    /// The tracking errors of the move so far, on Styx.
    fn styx_tracking(&self) -> Option<styx::StyxTracking> {
        None
    }
}

/// What a physics backend's settling did before its first step: the fingers
/// squeezed with the object held, then the object was left to them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    /// Simulated settle time (s).
    pub time_s: f64,
    /// How far the object moved once left to the fingers (m).
    pub drift_m: f64,
    /// How far it turned (rad).
    pub turn_rad: f64,
}

/// The backends a script may choose (`use backend …`, `--backend …`).
pub use dexl_lang::program::Backend as Choice;

/// Builds the chosen backend from the world as a move begins.
pub fn build(choice: Choice, world: &World) -> Result<Box<dyn Backend>, BackendError> {
    build_with(
        choice,
        &dexl_lang::program::StyxSettings::default(),
        &dexl_lang::program::RapierSettings::default(),
        world,
    )
}

/// [`build`] with the Styx and rapier backends' settings (`use backend styx(…)`,
/// `use backend rapier(…)`).
pub fn build_with(
    choice: Choice,
    styx: &dexl_lang::program::StyxSettings,
    rapier_settings: &dexl_lang::program::RapierSettings,
    world: &World,
) -> Result<Box<dyn Backend>, BackendError> {
    if !choice.available() {
        return Err(BackendError::Unavailable {
            backend: choice_name(choice),
        });
    }
    match choice {
        Choice::Kinematic => Ok(Box::new(kinematic::KinematicBackend::from_world(world))),
        Choice::Styx => Ok(Box::new(styx::StyxBackend::from_world_with(world, styx)?)),
        Choice::Rapier => Ok(Box::new(rapier::RapierBackend::with_params(
            world,
            rapier::RapierParams {
                fingers: match rapier_settings.fingers {
                    dexl_lang::program::RapierFingers::Tips => rapier::Fingers::Tips,
                    dexl_lang::program::RapierFingers::Chains => rapier::Fingers::Chains,
                },
                ..rapier::RapierParams::default()
            },
        )?)),
    }
}

/// The name a choice is written with.
pub fn choice_name(choice: Choice) -> &'static str {
    choice.name()
}
