//! The styx backend (docs/design.md §5): Murray's planar two-finger hand (Murray 1989)
//! integrated from its own Lagrangian dynamics with rolling fingertips, driven by
//! one of the five controllers of Murray 1989 §3 through the sampled loop of §4
//! (120 Hz control, 25 Hz update, encoders, PWM) — see `control::styx`.
//!
//! The script chooses the law and the loop of Murray 1989 §4 with `use backend
//! styx(controller = …, gains = …, update_rate = …, control_rate = …,
//! radius_estimate = …, internal = …)` ([`StyxSettings`]). The interpreter sends
//! the planned object pose and twist; the plane is the hand's xy plane, so the backend takes x, y and the rotation φ about z, and
//! estimates Ẍ_d by differencing successive planned twists. Between samples of
//! the command the setpoint is extrapolated (second order). The commanded joint
//! values and contact forces of [`StepCommand::joints`] and [`StepCommand::contacts`] are not used: the
//! controller computes its own torques (its internal force comes from
//! [`StyxConfig::internal`]). It returns the true object pose and twist, the
//! encoder joint angles, the plant's contact force of each finger on the object
//! and, beside it, the force the controller planned ([`Backend::planned_forces`]).
//! Per move it sums the tracking errors of every control tick
//! ([`StyxTracking`]); a contact whose plant force pulls (the tip leaves the disc)
//! or leaves its friction cone for [`LOST_TICKS`] control ticks in a row ends the
//! run ([`BackendError::ContactLost`]), naming the contact.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::{
    Backend, BackendError, BackendKind, ContactSensor, JointSensor, Sensors, StepCommand, World,
};
use crate::control::styx::sim::TickRecord;
use crate::control::styx::{Desired, PlanarPose, PlanarTwist, StyxError, StyxSim};
use crate::geometry::Solid;
use crate::math::{Pose, Twist, Wrench};
use dexl_lang::program::{self, StyxController, StyxInternal, StyxSettings};

pub use crate::control::styx::{
    ControllerKind, Disc, GainScaling, InternalForce, StyxConfig, StyxGains,
};

/// Control ticks in a row a contact force may pull or stay outside its friction
/// cone before the grasp counts as lost (3 ticks: 25 ms at 120 Hz; a single tick
/// outside the cone is a force the rubber tip's compliance absorbs, Murray 1989 §4).
pub const LOST_TICKS: usize = 3;

/// The tracking errors of one move on Styx, over every control tick (Murray 1989
/// §4's measures): the true disc centre against the desired one, the grasp line's
/// angle against the desired orientation, the measured squeeze against the
/// commanded one, and the time at the PWM torque limit.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct StyxTracking {
    /// The control law (`joint`, `force_transform`, `computed_torque`, `natural`, `stiffness`).
    pub controller: &'static str,
    /// The gain choice of the natural and stiffness laws (`fixed`, `equivalent`).
    pub gains: &'static str,
    /// Update loop rate (Hz).
    pub update_hz: f64,
    /// Control loop rate (Hz).
    pub control_hz: f64,
    /// The disc's radius (m).
    pub radius_m: f64,
    /// The radius the controller assumed (m).
    pub radius_estimate_m: f64,
    /// Control ticks measured.
    pub ticks: usize,
    /// RMS distance of the disc centre from the desired position (m).
    pub rms_position_m: f64,
    /// Largest such distance (m).
    pub max_position_m: f64,
    /// RMS angle of the grasp line from the desired orientation (rad).
    pub rms_orientation_rad: f64,
    /// Largest such angle (rad).
    pub max_orientation_rad: f64,
    /// RMS of measured − commanded squeeze (N).
    pub rms_internal_n: f64,
    /// Largest |measured − commanded| squeeze (N).
    pub max_internal_n: f64,
    /// Time with a joint torque at its PWM limit (s).
    pub saturated_s: f64,
    /// How the move failed inside a `with backend` block (code, time, message);
    /// the errors above are those up to the failure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
}

#[derive(Debug, Clone, Default)]
struct Sums {
    ticks: usize,
    position: f64,
    orientation: f64,
    internal: f64,
    max_position: f64,
    max_orientation: f64,
    max_internal: f64,
    saturated: usize,
}

/// The Styx world: plant, sampled loop and controller.
#[derive(Debug, Clone)]
pub struct StyxBackend {
    sim: StyxSim,
    /// Interpreter time at the plant's t = 0 (s).
    t0: f64,
    last: Option<(f64, PlanarTwist)>,
    accel: PlanarTwist,
    /// Per grasp contact (grasp order): the Styx finger (0 left, 1 right) and its name.
    contacts: Vec<(usize, String)>,
    /// Grasp line angle minus object orientation at the start (rad).
    line_offset: Option<f64>,
    sums: Sums,
    /// Ticks in a row each finger's force pulled or left its cone.
    outside: [usize; 2],
    planned: Vec<Vector3<f64>>,
}

/// The planar part of a pose: x, y and the rotation about z.
pub fn planar_pose(pose: &Pose) -> PlanarPose {
    let t = pose.translation.vector;
    let x_axis = pose.rotation * Vector3::x();
    PlanarPose {
        x: t.x,
        y: t.y,
        phi: x_axis.y.atan2(x_axis.x),
    }
}

/// The planar part of a twist: (v_x, v_y, ω_z).
pub fn planar_twist(twist: &Twist) -> PlanarTwist {
    PlanarTwist {
        vx: twist.linear.x,
        vy: twist.linear.y,
        omega: twist.angular.z,
    }
}

fn wrap(a: f64) -> f64 {
    use std::f64::consts::PI;
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn model_error(t: f64, e: StyxError) -> BackendError {
    match e {
        StyxError::Diverged => BackendError::Diverged { t },
        other => BackendError::Model {
            backend: "styx",
            t,
            reason: other.to_string(),
        },
    }
}

/// The control law of a script's settings.
pub fn controller_of(c: StyxController) -> ControllerKind {
    match c {
        StyxController::Joint => ControllerKind::Joint,
        StyxController::ForceTransform => ControllerKind::ForceTransform,
        StyxController::ComputedTorque => ControllerKind::ComputedTorque,
        StyxController::Natural => ControllerKind::Natural,
        StyxController::Stiffness => ControllerKind::Stiffness,
    }
}

impl StyxBackend {
    /// A Styx world holding `config.object` at rest at `config.initial`; its
    /// contacts are the left and the right finger, in that order.
    pub fn new(config: StyxConfig) -> Result<StyxBackend, StyxError> {
        Ok(StyxBackend {
            sim: StyxSim::new(config)?,
            t0: 0.0,
            last: None,
            accel: PlanarTwist::default(),
            contacts: vec![(0, "left".into()), (1, "right".into())],
            line_offset: None,
            sums: Sums::default(),
            outside: [0; 2],
            planned: Vec::new(),
        })
    }

    /// The Styx hand holding the grasped object of `world` with Murray's computed
    /// torque and the other defaults of §4 (see [`StyxBackend::from_world_with`]).
    pub fn from_world(world: &World) -> Result<StyxBackend, BackendError> {
        StyxBackend::from_world_with(world, &StyxSettings::default())
    }

    /// The Styx hand holding the grasped object of `world` (Murray 1989 §4): the
    /// object as a disc of its radius and mass, the contacts' smallest friction
    /// coefficient, the law, gains, loop rates, radius estimate and internal force of
    /// `settings` (a constant internal force is the move's squeeze, else 0.3 N),
    /// started at the object's planar pose at the world's time.
    pub fn from_world_with(
        world: &World,
        settings: &StyxSettings,
    ) -> Result<StyxBackend, BackendError> {
        let body = &world.object.body;
        let radius = match *body.shape.solid() {
            Solid::Cylinder { radius, .. } | Solid::Sphere { radius } => radius,
            _ => return Err(BackendError::Unsupported {
                reason: format!(
                    "the Styx backend holds discs; `{}` is not a cylinder or sphere",
                    body.name
                ),
                help: "grasp a cylinder (a disc in the Styx plane) or run on the kinematic backend"
                    .into(),
            }),
        };
        let mut fingers: Vec<(usize, String)> = world
            .contacts
            .iter()
            .filter_map(|c| c.finger.map(|f| (f, c.name.clone())))
            .collect();
        fingers.sort();
        fingers.dedup_by_key(|f| f.0);
        if world.contacts.len() != 2 || fingers.len() != 2 || fingers[1].0 != 1 {
            return Err(BackendError::Unsupported {
                reason: format!(
                    "the Styx backend holds the object between its two fingers; this grasp has {} contacts on {} distinct fingers",
                    world.contacts.len(),
                    fingers.len()
                ),
                help: "grasp with `use hand styx`: one contact on `left`, one on `right`".into(),
            });
        }
        let contacts = world
            .contacts
            .iter()
            .map(|c| (c.finger.unwrap_or(0), c.name.clone()))
            .collect();
        let gains = StyxGains {
            scaling: match settings.gains {
                program::StyxGains::Fixed => GainScaling::Fixed,
                program::StyxGains::Equivalent => GainScaling::Equivalent,
            },
            ..StyxGains::default()
        };
        let internal = match settings.internal {
            StyxInternal::Constant => InternalForce::Constant {
                force: world.squeeze_n.unwrap_or(0.3),
            },
            StyxInternal::Minimum { design_mu, min_n } => InternalForce::Adaptive {
                min: min_n,
                mu: design_mu,
            },
        };
        let cfg = StyxConfig {
            controller: controller_of(settings.controller),
            object: Disc::uniform(radius, world.object.mass_kg),
            model_radius: settings.radius_estimate_m.unwrap_or(radius),
            gains,
            internal,
            mu: world
                .contacts
                .iter()
                .map(|c| c.mu)
                .fold(f64::INFINITY, f64::min),
            initial: planar_pose(&world.object.pose),
            control_hz: settings.control_hz,
            update_hz: settings.update_hz,
            ..StyxConfig::default()
        };
        let mut b = StyxBackend::new(cfg).map_err(|e| BackendError::Unsupported {
            reason: format!("Styx: {e}"),
            help: "check the object and the grasp".into(),
        })?;
        b.t0 = world.t;
        b.contacts = contacts;
        Ok(b)
    }

    /// The simulation (true plant state, configuration, time).
    pub fn sim(&self) -> &StyxSim {
        &self.sim
    }

    /// The tracking errors so far.
    pub fn tracking_summary(&self) -> StyxTracking {
        let s = &self.sums;
        let n = s.ticks.max(1) as f64;
        let c = self.sim.config();
        StyxTracking {
            controller: c.controller.name(),
            gains: match c.gains.scaling {
                GainScaling::Fixed => "fixed",
                GainScaling::Equivalent => "equivalent",
            },
            update_hz: c.update_hz,
            control_hz: c.control_hz,
            radius_m: c.object.radius,
            radius_estimate_m: c.model_radius,
            ticks: s.ticks,
            rms_position_m: (s.position / n).sqrt(),
            max_position_m: s.max_position,
            rms_orientation_rad: (s.orientation / n).sqrt(),
            max_orientation_rad: s.max_orientation,
            rms_internal_n: (s.internal / n).sqrt(),
            max_internal_n: s.max_internal,
            saturated_s: s.saturated as f64 * self.sim.control_period(),
            failed: None,
        }
    }

    /// Adds one tick to the sums; fails when a contact is lost.
    fn account(&mut self, rec: &TickRecord) -> Result<(), BackendError> {
        let d = &rec.desired.pose;
        let offset = *self
            .line_offset
            .get_or_insert_with(|| wrap(rec.line_angle - d.phi));
        let ep = (rec.object.x - d.x).hypot(rec.object.y - d.y);
        let eo = wrap(rec.line_angle - offset - d.phi).abs();
        let ei = (rec.squeeze - rec.squeeze_cmd).abs();
        let s = &mut self.sums;
        s.ticks += 1;
        s.position += ep * ep;
        s.orientation += eo * eo;
        s.internal += ei * ei;
        s.max_position = s.max_position.max(ep);
        s.max_orientation = s.max_orientation.max(eo);
        s.max_internal = s.max_internal.max(ei);
        s.saturated += usize::from(rec.saturated);
        let mu = self.sim.config().mu;
        for k in 0..2 {
            let f = &rec.forces[k];
            self.outside[k] = if f.slips(mu) { self.outside[k] + 1 } else { 0 };
            if self.outside[k] >= LOST_TICKS {
                let name = self
                    .contacts
                    .iter()
                    .find(|(fi, _)| *fi == k)
                    .map_or_else(|| ["left", "right"][k].to_string(), |(_, n)| n.clone());
                return Err(BackendError::ContactLost {
                    t: self.t0 + rec.t,
                    contact: name,
                    leaving: f.normal <= 0.0,
                    normal_n: f.normal,
                    tangential_n: f.tangential.abs(),
                    mu,
                    ticks: self.outside[k],
                });
            }
        }
        Ok(())
    }
}

impl Backend for StyxBackend {
    fn name(&self) -> &'static str {
        "styx"
    }

    fn kind(&self) -> BackendKind {
        BackendKind::Dynamic
    }

    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Sensors, BackendError> {
        let pose = planar_pose(&cmd.object_pose);
        let twist = planar_twist(&cmd.object_twist);
        if let Some((t0, v0)) = self.last {
            let dt = cmd.t - t0;
            if dt > 1e-12 {
                self.accel = PlanarTwist {
                    vx: (twist.vx - v0.vx) / dt,
                    vy: (twist.vy - v0.vy) / dt,
                    omega: (twist.omega - v0.omega) / dt,
                };
            }
        }
        self.last = Some((cmd.t, twist));
        let a = self.accel;
        let mut latest = None;
        while self.t0 + self.sim.time() < cmd.t - 1e-12 {
            let s = self.t0 + self.sim.time() - cmd.t;
            let des = Desired {
                pose: PlanarPose {
                    x: pose.x + twist.vx * s + 0.5 * a.vx * s * s,
                    y: pose.y + twist.vy * s + 0.5 * a.vy * s * s,
                    phi: pose.phi + twist.omega * s + 0.5 * a.omega * s * s,
                },
                twist: PlanarTwist {
                    vx: twist.vx + a.vx * s,
                    vy: twist.vy + a.vy * s,
                    omega: twist.omega + a.omega * s,
                },
                accel: a,
            };
            let rec = self
                .sim
                .tick(&des)
                .map_err(|e| model_error(self.t0 + self.sim.time(), e))?;
            self.account(&rec)?;
            latest = Some(rec.planned);
        }
        let t = self.t0 + self.sim.time();
        let plant = self.sim.plant();
        let obj = plant.object_pose();
        let vel = plant.object_twist();
        let forces = self.sim.contact_forces().map_err(|e| model_error(t, e))?;
        let q = self.sim.encoder_joints();
        let mu = self.sim.config().mu;
        if let Some(p) = latest {
            self.planned.clear();
            self.planned.extend(
                self.contacts
                    .iter()
                    .map(|(k, _)| Vector3::new(p[*k][0], p[*k][1], 0.0)),
            );
        }
        let contacts = self
            .contacts
            .iter()
            .map(|(k, _)| {
                let f = &forces[*k];
                ContactSensor {
                    force: Vector3::new(f.force[0], f.force[1], 0.0),
                    normal_n: f.normal,
                    tangential_n: f.tangential.abs(),
                    slipping: f.slips(mu),
                    ..Default::default()
                }
            })
            .collect();
        let joints = (0..2)
            .map(|i| JointSensor {
                q: vec![q[2 * i], q[2 * i + 1]],
                qdot: Vec::new(),
                tau: Vec::new(),
            })
            .collect();
        Ok(Sensors {
            t,
            object_pose: Pose::from_parts(
                Translation3::new(obj.x, obj.y, cmd.object_pose.translation.vector.z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), obj.phi),
            ),
            object_twist: Twist {
                linear: Vector3::new(vel.vx, vel.vy, 0.0),
                angular: Vector3::new(0.0, 0.0, vel.omega),
            },
            env_wrench: Wrench {
                force: Vector3::zeros(),
                moment: Vector3::zeros(),
            },
            fixture_wrenches: Vec::new(),
            env_contacts: Vec::new(),
            contacts,
            joints,
            probes: Vec::new(),
        })
    }

    fn planned_forces(&self) -> Option<&[Vector3<f64>]> {
        (!self.planned.is_empty()).then_some(&self.planned[..])
    }

    fn styx_tracking(&self) -> Option<StyxTracking> {
        Some(self.tracking_summary())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::styx::CircleTrajectory;

    fn command_at(t: f64, circle: &CircleTrajectory) -> (Pose, Twist) {
        let d = circle.at(t);
        (
            Pose::from_parts(
                Translation3::new(d.pose.x, d.pose.y, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.pose.phi),
            ),
            Twist {
                linear: Vector3::new(d.twist.vx, d.twist.vy, 0.0),
                angular: Vector3::new(0.0, 0.0, d.twist.omega),
            },
        )
    }

    #[test]
    fn backend_tracks_the_planned_circle_with_computed_torque() {
        // The interpreter's view: planned pose/twist every 10 ms along the §4
        // circle (2 s: ramp + half a period). Computed torque keeps the measured
        // object centre within 6 mm of the plan, both contact forces push
        // (normal > 0) and inside μ = 0.8, and the encoder angles are on the
        // 2000-count grid.
        let circle = CircleTrajectory::experiment();
        let mut b = StyxBackend::new(StyxConfig::default()).unwrap();
        assert_eq!(b.name(), "styx");
        let mut worst: f64 = 0.0;
        for k in 1..=200 {
            let t = k as f64 * 0.01;
            let (pose, twist) = command_at(t, &circle);
            let cmd = StepCommand {
                t,
                dt: 0.01,
                object_pose: pose,
                object_twist: twist,
                stiffness: None,
                contacts: &[],
                joints: &[],
            };
            let m = b.step(&cmd).unwrap();
            let d = circle.at(b.sim().time());
            let p = m.object_pose.translation.vector;
            worst = worst.max((p.x - d.pose.x).hypot(p.y - d.pose.y));
            assert_eq!(m.contacts.len(), 2);
            assert_eq!(m.joints.len(), 2);
            for (c, f) in m.contacts.iter().zip(&m.joints) {
                assert!(!c.slipping);
                let count = f.q[0] / (2.0 * std::f64::consts::PI / 2000.0);
                assert!((count - count.round()).abs() < 1e-6);
            }
        }
        assert!(worst < 0.006, "worst {worst}");
    }

    #[test]
    fn planar_parts_of_pose_and_twist() {
        let pose = Pose::from_parts(
            Translation3::new(0.01, 0.2, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
        );
        let p = planar_pose(&pose);
        assert!((p.x - 0.01).abs() < 1e-15 && (p.y - 0.2).abs() < 1e-15);
        assert!((p.phi - 0.4).abs() < 1e-12);
    }

    #[test]
    fn unreachable_grasp_is_an_error() {
        let cfg = StyxConfig {
            initial: PlanarPose {
                x: 0.3,
                y: 0.3,
                phi: 0.0,
            },
            ..StyxConfig::default()
        };
        assert!(matches!(
            StyxBackend::new(cfg),
            Err(StyxError::Unreachable { .. })
        ));
    }
}
