//! The kinematic backend (DESIGN.md §5): exact, no dynamics. The commanded motion
//! happens; the fixtures push back through a stiffness model, so guarded moves see
//! contact forces and compliant moves yield to the environment through the object
//! stiffness (`control::stiffness::comply`). Measured finger forces are the
//! commanded ones: the interpreter already balanced the environment wrench.

use super::{Backend, BackendError, FingerMeasurement, Measurement, StepCommand};
use crate::control::stiffness::{comply, env_wrench, EnvContact};
use crate::math::{Pose, Twist};

/// Where the object touches the fixtures: penetrating contacts at an object pose.
pub trait Environment {
    /// Penetrating contacts (fixture index, contact) of the object at `object_pose`.
    fn contacts(&self, object_pose: &Pose) -> Vec<(usize, EnvContact)>;
}

impl<E: Environment + ?Sized> Environment for std::rc::Rc<E> {
    fn contacts(&self, object_pose: &Pose) -> Vec<(usize, EnvContact)> {
        (**self).contacts(object_pose)
    }
}

/// An environment without fixtures.
#[derive(Debug, Default, Clone, Copy)]
pub struct FreeSpace;

impl Environment for FreeSpace {
    fn contacts(&self, _: &Pose) -> Vec<(usize, EnvContact)> {
        Vec::new()
    }
}

/// Force residual (N) to which compliant poses are solved.
const COMPLIANCE_TOL: f64 = 1e-9;

/// The exact kinematic world.
pub struct KinematicBackend<E: Environment> {
    env: E,
    last_pose: Option<Pose>,
}

impl<E: Environment> KinematicBackend<E> {
    /// A kinematic world with fixtures `env`.
    pub fn new(env: E) -> Self {
        Self {
            env,
            last_pose: None,
        }
    }

    /// The environment.
    pub fn environment(&self) -> &E {
        &self.env
    }
}

impl<E: Environment> Backend for KinematicBackend<E> {
    fn name(&self) -> &'static str {
        "kinematic"
    }

    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Measurement, BackendError> {
        let (pose, env_contacts) = match cmd.stiffness {
            Some(k) => {
                let c = comply(&cmd.object_pose, k, COMPLIANCE_TOL, |p| {
                    self.env.contacts(p).into_iter().map(|(_, c)| c).collect()
                });
                let contacts = self.env.contacts(&c.pose);
                (c.pose, contacts)
            }
            None => (cmd.object_pose, self.env.contacts(&cmd.object_pose)),
        };
        let t = pose.translation.vector;
        if !(t.iter().all(|x| x.is_finite()) && pose.rotation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(BackendError::Diverged { t: cmd.t });
        }
        let plain: Vec<EnvContact> = env_contacts.iter().map(|(_, c)| *c).collect();
        let env = env_wrench(&plain, &t);
        // Velocity: the plan's, or the finite difference when compliance moved the pose.
        let twist = match (&self.last_pose, cmd.stiffness) {
            (Some(prev), Some(_)) if cmd.dt > 0.0 => Twist::new(
                (t - prev.translation.vector) / cmd.dt,
                (pose.rotation * prev.rotation.inverse()).scaled_axis() / cmd.dt,
            ),
            _ => cmd.object_twist,
        };
        self.last_pose = Some(pose);
        Ok(Measurement {
            object_pose: pose,
            object_twist: twist,
            env_wrench: env,
            env_contacts,
            fingers: cmd
                .fingers
                .iter()
                .map(|f| FingerMeasurement {
                    q: f.q.clone(),
                    force: f.force,
                    slipping: false,
                })
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector3, Vector6};

    struct Floor;
    impl Environment for Floor {
        fn contacts(&self, p: &Pose) -> Vec<(usize, EnvContact)> {
            let z = p.translation.vector.z;
            if z >= 0.0 {
                return vec![];
            }
            vec![(
                0,
                EnvContact {
                    point: Vector3::new(0.0, 0.0, 0.0),
                    normal: Vector3::z(),
                    depth: -z,
                    stiffness: 1e5,
                },
            )]
        }
    }

    fn cmd<'a>(z: f64, k: Option<&'a Matrix6<f64>>) -> StepCommand<'a> {
        StepCommand {
            t: 0.0,
            dt: 1e-3,
            object_pose: Pose::translation(0.0, 0.0, z),
            object_twist: Twist::zero(),
            stiffness: k,
            fingers: &[],
        }
    }

    #[test]
    fn rigid_motion_measures_the_penetration_force() {
        let mut b = KinematicBackend::new(Floor);
        let m = b.step(&cmd(-1e-5, None)).unwrap();
        assert_eq!(m.object_pose.translation.vector.z, -1e-5);
        assert!((m.env_wrench.force.z - 1.0).abs() < 1e-12);
        assert_eq!(m.env_contacts.len(), 1);
    }

    #[test]
    fn compliant_motion_yields() {
        let k = Matrix6::from_diagonal(&Vector6::new(1e3, 1e3, 1e3, 1.0, 1.0, 1.0));
        let mut b = KinematicBackend::new(Floor);
        let m = b.step(&cmd(-1e-3, Some(&k))).unwrap();
        // Springs in series: the object stops 1e3/(1e5+1e3) of the way in.
        let z = m.object_pose.translation.vector.z;
        assert!((z + 1e-3 * 1e3 / 1.01e5).abs() < 1e-12, "{z}");
        assert!((m.env_wrench.force.z - 1e3 * (z + 1e-3)).abs() < 1e-6);
    }
}
