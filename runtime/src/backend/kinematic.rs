//! The kinematic backend (docs/design.md §5): exact, no dynamics. The commanded motion
//! happens; the fixtures push back through a stiffness model, so guarded moves see
//! contact forces and compliant moves yield to the environment through the object
//! stiffness (`control::stiffness::comply`). Sensed contact forces and joints are
//! the plan's, which the interpreter fills in: it already balanced the environment
//! wrench.
//! A rigid step has no state, so the backend can [`Backend::preview`] any command.

use super::fixtures::Fixtures;
use super::{Backend, BackendError, BackendKind, Sensors, StepCommand, World};
use crate::control::stiffness::{comply_into, env_wrench_of, EnvContact};
use crate::math::{Pose, Twist, Wrench};
use std::rc::Rc;

/// Where the object touches the fixtures: penetrating contacts at an object pose.
pub trait Environment {
    /// Penetrating contacts (fixture index, contact) of the object at `object_pose`,
    /// written into `out` (cleared first): the step loop's form, which reuses it.
    fn contacts_into(&self, object_pose: &Pose, out: &mut Vec<(usize, EnvContact)>);

    /// [`Environment::contacts_into`] into a new vector.
    fn contacts(&self, object_pose: &Pose) -> Vec<(usize, EnvContact)> {
        let mut out = Vec::new();
        self.contacts_into(object_pose, &mut out);
        out
    }

    /// How many fixtures there are.
    fn count(&self) -> usize;

    /// A query that failed since the last call (and forgets it): the contacts
    /// reported then are not to be trusted.
    fn failure(&self) -> Option<String> {
        None
    }
}

impl<E: Environment + ?Sized> Environment for Rc<E> {
    fn contacts_into(&self, object_pose: &Pose, out: &mut Vec<(usize, EnvContact)>) {
        (**self).contacts_into(object_pose, out)
    }

    fn count(&self) -> usize {
        (**self).count()
    }

    fn failure(&self) -> Option<String> {
        (**self).failure()
    }
}

/// An environment without fixtures.
#[derive(Debug, Default, Clone, Copy)]
pub struct FreeSpace;

impl Environment for FreeSpace {
    fn contacts_into(&self, _: &Pose, out: &mut Vec<(usize, EnvContact)>) {
        out.clear();
    }

    fn count(&self) -> usize {
        0
    }
}

/// Force residual (N) to which compliant poses are solved.
const COMPLIANCE_TOL: f64 = 1e-9;

/// The exact kinematic world.
pub struct KinematicBackend<E: Environment> {
    env: E,
    last_pose: Option<Pose>,
    /// The fixture wrenches' vector of a snapshot given back ([`Backend::recycle`]).
    spare: Vec<Wrench>,
    /// The penetrating contacts' vector of a snapshot given back.
    spare_contacts: Vec<(usize, EnvContact)>,
    /// The compliance solve's buffers, kept from step to step.
    scratch: Scratch,
}

/// The buffers of a compliant step's iterates: the contacts with and without
/// their fixture indices.
#[derive(Debug, Default)]
struct Scratch {
    plain: Vec<EnvContact>,
    indexed: Vec<(usize, EnvContact)>,
}

impl<E: Environment> KinematicBackend<E> {
    /// A kinematic world with fixtures `env`.
    pub fn new(env: E) -> Self {
        Self {
            env,
            last_pose: None,
            spare: Vec::new(),
            spare_contacts: Vec::new(),
            scratch: Scratch::default(),
        }
    }

    /// The environment.
    pub fn environment(&self) -> &E {
        &self.env
    }

    /// Where the object is at the end of the step, and its penetrating contacts
    /// (written into `contacts`); a compliant step iterates in `scratch`.
    fn place(
        &self,
        cmd: &StepCommand<'_>,
        scratch: &mut Scratch,
        mut contacts: Vec<(usize, EnvContact)>,
    ) -> Result<(Pose, Vec<(usize, EnvContact)>), BackendError> {
        let pose = match cmd.stiffness {
            Some(k) => {
                let Scratch { plain, indexed } = scratch;
                let at = |p: &Pose, out: &mut Vec<EnvContact>| {
                    self.env.contacts_into(p, indexed);
                    out.clear();
                    out.reserve(self.env.count());
                    out.extend(indexed.iter().map(|(_, c)| *c));
                };
                let c = comply_into(&cmd.object_pose, k, COMPLIANCE_TOL, at, plain);
                c.pose
            }
            None => cmd.object_pose,
        };
        self.env.contacts_into(&pose, &mut contacts);
        let env_contacts = contacts;
        if let Some(reason) = self.env.failure() {
            return Err(BackendError::Model {
                backend: "kinematic",
                t: cmd.t,
                reason,
            });
        }
        let t = pose.translation.vector;
        if !(t.iter().all(|x| x.is_finite()) && pose.rotation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(BackendError::Diverged { t: cmd.t });
        }
        Ok((pose, env_contacts))
    }

    /// The snapshot at `pose`: the fixtures' wrench, and the commanded contacts.
    fn sense(
        &self,
        cmd: &StepCommand<'_>,
        pose: Pose,
        twist: Twist,
        env_contacts: Vec<(usize, EnvContact)>,
        mut fixture_wrenches: Vec<Wrench>,
    ) -> Sensors {
        let t = pose.translation.vector;
        let env = env_wrench_of(env_contacts.iter().map(|(_, c)| c), &t);
        Sensors::fixture_wrenches_into(self.env.count(), &env_contacts, &t, &mut fixture_wrenches);
        Sensors {
            t: cmd.t,
            object_pose: pose,
            object_twist: twist,
            env_wrench: env,
            fixture_wrenches,
            env_contacts,
            // The contact forces and joints of a kinematic world are the plan's:
            // the interpreter fills them in (`BackendKind::Kinematic`).
            contacts: Vec::new(),
            joints: Vec::new(),
            probes: Vec::new(),
        }
    }
}

impl<E: Environment> KinematicBackend<E> {
    /// The preview of `cmd`, its fixture wrenches written into `fixture_wrenches`.
    fn preview_fill(
        &self,
        cmd: &StepCommand<'_>,
        fixture_wrenches: Vec<Wrench>,
        contacts: Vec<(usize, EnvContact)>,
    ) -> Option<Result<Sensors, BackendError>> {
        // A compliant step depends on where the last one ended; a rigid one does not
        // (and needs no scratch).
        if cmd.stiffness.is_some() {
            return None;
        }
        Some(
            self.place(cmd, &mut Scratch::default(), contacts)
                .map(|(pose, env)| self.sense(cmd, pose, cmd.object_twist, env, fixture_wrenches)),
        )
    }
}

impl KinematicBackend<Rc<Fixtures>> {
    /// The kinematic world of `world`: its fixtures.
    pub fn from_world(world: &World) -> Self {
        Self::new(Rc::clone(&world.fixtures))
    }
}

impl<E: Environment> Backend for KinematicBackend<E> {
    fn name(&self) -> &'static str {
        "kinematic"
    }

    fn kind(&self) -> BackendKind {
        BackendKind::Kinematic
    }

    fn step(&mut self, cmd: &StepCommand<'_>) -> Result<Sensors, BackendError> {
        let mut scratch = std::mem::take(&mut self.scratch);
        let contacts = std::mem::take(&mut self.spare_contacts);
        let placed = self.place(cmd, &mut scratch, contacts);
        self.scratch = scratch;
        let (pose, env_contacts) = placed?;
        let t = pose.translation.vector;
        // Velocity: the plan's, or the finite difference when compliance moved the pose.
        let twist = match (&self.last_pose, cmd.stiffness) {
            (Some(prev), Some(_)) if cmd.dt > 0.0 => Twist::new(
                (t - prev.translation.vector) / cmd.dt,
                (pose.rotation * prev.rotation.inverse()).scaled_axis() / cmd.dt,
            ),
            _ => cmd.object_twist,
        };
        self.last_pose = Some(pose);
        let spare = std::mem::take(&mut self.spare);
        Ok(self.sense(cmd, pose, twist, env_contacts, spare))
    }

    fn recycle(&mut self, spent: Sensors) {
        self.spare = spent.fixture_wrenches;
        self.spare_contacts = spent.env_contacts;
    }

    fn preview(&self, cmd: &StepCommand<'_>) -> Option<Result<Sensors, BackendError>> {
        self.preview_fill(cmd, Vec::new(), Vec::new())
    }

    fn preview_with(
        &self,
        cmd: &StepCommand<'_>,
        spare: Sensors,
    ) -> Option<Result<Sensors, BackendError>> {
        self.preview_fill(cmd, spare.fixture_wrenches, spare.env_contacts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector3, Vector6};

    struct Floor;
    impl Environment for Floor {
        fn contacts_into(&self, p: &Pose, out: &mut Vec<(usize, EnvContact)>) {
            out.clear();
            let z = p.translation.vector.z;
            if z >= 0.0 {
                return;
            }
            out.push((
                0,
                EnvContact {
                    point: Vector3::new(0.0, 0.0, 0.0),
                    normal: Vector3::z(),
                    depth: -z,
                    stiffness: 1e5,
                },
            ));
        }

        fn count(&self) -> usize {
            1
        }
    }

    fn cmd<'a>(z: f64, k: Option<&'a Matrix6<f64>>) -> StepCommand<'a> {
        StepCommand {
            t: 0.0,
            dt: 1e-3,
            object_pose: Pose::translation(0.0, 0.0, z),
            object_twist: Twist::zero(),
            stiffness: k,
            contacts: &[],
            joints: &[],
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

    #[test]
    fn a_rigid_preview_is_the_step_without_advancing() {
        let mut b = KinematicBackend::new(Floor);
        let seen = b.preview(&cmd(-2e-5, None)).unwrap().unwrap();
        assert!((seen.env_wrench.force.z - 2.0).abs() < 1e-12);
        assert_eq!(seen.fixture_wrenches.len(), 1);
        assert_eq!(seen.fixture_wrenches[0], seen.env_wrench);
        assert!(b.last_pose.is_none(), "a preview must not move the world");
        assert_eq!(b.step(&cmd(-2e-5, None)).unwrap(), seen);
        // A compliant step depends on the last pose: no preview.
        let k = Matrix6::identity();
        assert!(b.preview(&cmd(-2e-5, Some(&k))).is_none());
    }
}
