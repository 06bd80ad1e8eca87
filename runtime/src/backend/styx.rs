//! The styx backend (docs/design.md §5): Murray's planar two-finger hand (Murray 1989)
//! integrated from its own Lagrangian dynamics with rolling fingertips, driven by
//! one of the five controllers of Murray 1989 §3 through the sampled loop of §4
//! (120 Hz control, 25 Hz update, encoders, PWM) — see `control::styx`.
//!
//! The interpreter sends the planned object pose and twist; the plane is the
//! hand's xy plane, so the backend takes x, y and the rotation φ about z, and
//! estimates Ẍ_d by differencing successive planned twists. Between samples of
//! the command the setpoint is extrapolated (second order). The commanded joint
//! values and contact forces of [`StepCommand::joints`] and [`StepCommand::contacts`] are not used: the
//! controller computes its own torques (its internal force comes from
//! [`StyxConfig::internal`]). It returns the true object pose and twist, the
//! encoder joint angles, the contact force of each finger on the object and a
//! slip flag when that force leaves the friction cone (or pulls).

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::{
    Backend, BackendError, BackendKind, ContactSensor, JointSensor, Sensors, StepCommand, World,
};
use crate::control::styx::{Desired, PlanarPose, PlanarTwist, StyxError, StyxSim};
use crate::geometry::Solid;
use crate::math::{Pose, Twist, Wrench};

pub use crate::control::styx::{
    ControllerKind, Disc, GainScaling, InternalForce, StyxConfig, StyxGains,
};

/// The Styx world: plant, sampled loop and controller.
#[derive(Debug, Clone)]
pub struct StyxBackend {
    sim: StyxSim,
    last: Option<(f64, PlanarTwist)>,
    accel: PlanarTwist,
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

impl StyxBackend {
    /// A Styx world holding `config.object` at rest at `config.initial`.
    pub fn new(config: StyxConfig) -> Result<StyxBackend, StyxError> {
        Ok(StyxBackend {
            sim: StyxSim::new(config)?,
            last: None,
            accel: PlanarTwist::default(),
        })
    }

    /// The Styx hand holding the grasped object of `world` (Murray 1989 §4): the object
    /// as a disc of its radius and mass, the contacts' smallest friction coefficient,
    /// the move's squeeze as the internal force (else the adaptive choice of §3.6),
    /// Murray's computed-torque controller, started at the object's planar pose.
    pub fn from_world(world: &World) -> Result<StyxBackend, BackendError> {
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
        let mut cfg = StyxConfig {
            object: Disc::uniform(radius, world.object.mass_kg),
            model_radius: radius,
            mu: world
                .contacts
                .iter()
                .map(|c| c.mu)
                .fold(f64::INFINITY, f64::min),
            initial: planar_pose(&world.object.pose),
            ..StyxConfig::default()
        };
        if let Some(force) = world.squeeze_n {
            cfg.internal = InternalForce::Constant { force };
        }
        StyxBackend::new(cfg).map_err(|e| BackendError::Unsupported {
            reason: format!("Styx: {e}"),
            help: "check the object and the grasp".into(),
        })
    }

    /// The simulation (true plant state, configuration, time).
    pub fn sim(&self) -> &StyxSim {
        &self.sim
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
        while self.sim.time() < cmd.t - 1e-12 {
            let s = self.sim.time() - cmd.t;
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
            self.sim
                .tick(&des)
                .map_err(|e| model_error(self.sim.time(), e))?;
        }
        let t = self.sim.time();
        let plant = self.sim.plant();
        let obj = plant.object_pose();
        let vel = plant.object_twist();
        let forces = self.sim.contact_forces().map_err(|e| model_error(t, e))?;
        let q = self.sim.encoder_joints();
        let mu = self.sim.config().mu;
        let contacts = (0..2)
            .map(|i| ContactSensor {
                force: Vector3::new(forces[i].force[0], forces[i].force[1], 0.0),
                normal_n: forces[i].normal,
                tangential_n: forces[i].tangential.abs(),
                slipping: forces[i].slips(mu),
                ..Default::default()
            })
            .collect();
        let joints = (0..2)
            .map(|i| JointSensor {
                q: vec![q[2 * i], q[2 * i + 1]],
                qdot: Vec::new(),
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
