//! Tests of the rapier world on its own: a 40 g cylinder held by three fingertips
//! 120° apart (the peg of the Karlsruhe paper §7), squeezed with hand-computed forces.

use super::*;
use crate::backend::fixtures::Fixtures;
use crate::backend::{ContactCommand, WorldContact, WorldObject};
use crate::geometry::body::{uniform_inertia, Body};
use crate::geometry::{Shape, Solid};
use std::rc::Rc;

const MASS: f64 = 0.040;
const RADIUS: f64 = 0.006;
const G: f64 = 9.81;

fn peg_world() -> World {
    let solid = Solid::Cylinder {
        radius: RADIUS,
        half_height: 0.030,
    };
    let body = Body {
        name: "peg".into(),
        shape: Shape::new(solid).unwrap(),
        offset: Pose::identity(),
    };
    let pose = Pose::translation(0.0, 0.0, -0.150);
    let contacts = [270.0_f64, 30.0, 150.0]
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let n = Vector3::new(a.to_radians().cos(), a.to_radians().sin(), 0.0);
            WorldContact {
                name: format!("f{}", i + 1),
                finger: None,
                mu: 0.5,
                point: (pose * nalgebra::Point3::from(n * RADIUS + Vector3::z() * 0.010)).coords,
                normal: n,
            }
        })
        .collect();
    World {
        t: 0.0,
        dt: 1e-3,
        gravity: Vector3::new(0.0, 0.0, -G),
        object: WorldObject {
            inertia: uniform_inertia(&solid, MASS),
            body: body.clone(),
            mass_kg: MASS,
            center_of_mass: Vector3::zeros(),
            pose,
        },
        fixtures: Rc::new(Fixtures::new(body, Vec::new())),
        hand: None,
        contacts,
        squeeze_n: None,
    }
}

/// Each finger pushes inwards with `squeeze` and carries a third of the weight.
fn commands(world: &World, squeeze: f64) -> Vec<ContactCommand> {
    world
        .contacts
        .iter()
        .map(|c| ContactCommand {
            force: -c.normal * squeeze + Vector3::z() * (MASS * G / 3.0),
            point: c.point,
            normal: c.normal.normalize(),
        })
        .collect()
}

/// Holds for `steps` steps; returns every snapshot.
fn hold(squeeze: f64, steps: usize) -> (World, Vec<Sensors>) {
    let world = peg_world();
    let mut b = RapierBackend::from_world(&world).unwrap();
    let cmds = commands(&world, squeeze);
    let mut out = Vec::with_capacity(steps);
    for k in 1..=steps {
        let cmd = StepCommand {
            t: k as f64 * world.dt,
            dt: world.dt,
            object_pose: world.object.pose,
            object_twist: Twist::zero(),
            stiffness: None,
            contacts: &cmds,
            joints: &[],
        };
        out.push(b.step(&cmd).unwrap());
    }
    (world, out)
}

#[test]
fn a_squeezed_peg_is_held_for_two_seconds() {
    // 1 N squeeze, μ = 0.5: friction can carry 0.5 N per finger, the weight asks
    // 0.131 N. Over 2 s the peg drifts < 1 mm and turns < 1°.
    let (world, s) = hold(1.0, 2000);
    let last = s.last().unwrap();
    let d = (last.object_pose.translation.vector - world.object.pose.translation.vector).norm();
    let r = last
        .object_pose
        .rotation
        .angle_to(&world.object.pose.rotation);
    assert!(d < 1e-3, "drift {d} m");
    assert!(r < 1f64.to_radians(), "turn {r} rad");
    assert!(s
        .iter()
        .skip(10)
        .all(|x| x.contacts.iter().all(|c| !c.slipping)));
}

#[test]
fn measured_forces_are_within_ten_percent_of_the_commanded_ones() {
    let (world, s) = hold(1.0, 500);
    let cmds = commands(&world, 1.0);
    for snap in &s[100..] {
        for (c, cmd) in snap.contacts.iter().zip(&cmds) {
            let err = (c.force - cmd.force).norm() / cmd.force.norm();
            assert!(
                err < 0.10,
                "t = {}: measured {:?}, commanded {:?}",
                snap.t,
                c.force,
                cmd.force
            );
            // The manifold's normal impulse / dt is the normal part of the momentum balance.
            assert!((c.normal_n - 1.0).abs() < 0.1, "normal {}", c.normal_n);
        }
    }
}

#[test]
fn measured_wrenches_balance_m_a_on_every_step() {
    // Σ f_i + m g = m a for the held peg, each f_i measured from its own tip.
    let (_, s) = hold(1.0, 500);
    for w in s.windows(2) {
        let a = (w[1].object_twist.linear - w[0].object_twist.linear) / 1e-3;
        let sum: Vector3<f64> = w[1].contacts.iter().map(|c| c.force).sum();
        let residual = sum + Vector3::new(0.0, 0.0, -G) * MASS - a * MASS;
        assert!(
            residual.norm() < 1e-3,
            "t = {}: residual {residual:?}",
            w[1].t
        );
    }
}

#[test]
fn a_squeeze_below_friction_lets_the_peg_slip() {
    // 0.2 N squeeze: μ f_n = 0.1 N per finger < 0.131 N of weight.
    let (world, s) = hold(0.2, 300);
    assert!(s.iter().any(|x| x.contacts.iter().any(|c| c.slipping)));
    let last = s.last().unwrap();
    let d = world.object.pose.translation.vector.z - last.object_pose.translation.vector.z;
    assert!(d > 1e-3, "fell only {d} m");
}

#[test]
fn a_peg_on_a_table_measures_its_weight() {
    // No fingers: a peg standing on a table pushes with its weight.
    let mut world = peg_world();
    world.contacts.clear();
    let table = crate::geometry::body::FixtureBody {
        body: Body {
            name: "table".into(),
            shape: Shape::new(Solid::Cuboid {
                half: Vector3::new(0.04, 0.04, 0.005),
            })
            .unwrap(),
            offset: Pose::identity(),
        },
        pose: Pose::translation(0.0, 0.0, -0.185),
        stiffness: 1e5,
    };
    world.fixtures = Rc::new(Fixtures::new(world.object.body.clone(), vec![table]));
    let mut b = RapierBackend::from_world(&world).unwrap();
    let mut last = None;
    for k in 1..=300 {
        let cmd = StepCommand {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            object_pose: world.object.pose,
            object_twist: Twist::zero(),
            stiffness: None,
            contacts: &[],
            joints: &[],
        };
        last = Some(b.step(&cmd).unwrap());
    }
    let s = last.unwrap();
    let fz = s.env_wrench.force.z;
    assert!(
        (fz - MASS * G).abs() < 0.02 * MASS * G,
        "table force {fz} N"
    );
    assert!((s.object_pose.translation.vector.z + 0.150).abs() < 1e-4);
}
