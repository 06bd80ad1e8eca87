//! The fixtures around a grasped object as the kinematic backend's environment:
//! penetrating contacts with their stiffness (docs/design.md §5), and distance and
//! touch queries made exact but skipped while conservative advancement proves the
//! object cannot have reached a fixture.

use super::kinematic::Environment;
use crate::control::stiffness::EnvContact;
use crate::geometry::body::{distance, peg_in_hole_distance, Body, FixtureBody, CONTACT_DISTANCE};
use crate::geometry::{contact, to_parry, GeometryError};
use crate::math::Pose;
use nalgebra::Vector3;

/// How far ahead of touching a fixture the contact query looks (m); a query that
/// finds nothing within it proves the distance is at least this.
const PREDICTION: f64 = 1e-3;

/// The fixtures around one grasped object: the kinematic backend's environment.
///
/// Queries against a fixture are skipped while a conservative bound proves the
/// object cannot have reached it (conservative advancement): the last measured
/// distance minus how far any point of the object has moved since, |Δp| + |Δθ| ρ
/// with ρ the object's bounding radius about its origin. This is exact — a query
/// is made whenever contact is possible — and saves the collider work of the steps
/// in free space or in a hole's clearance.
#[derive(Clone)]
pub struct Fixtures {
    /// The grasped object.
    pub object: Body,
    /// The fixtures in program order.
    pub fixtures: Vec<FixtureBody>,
    /// The object's bounding radius about its script origin (m).
    radius: f64,
    /// Per fixture: the object pose and a lower bound of the distance there.
    cache: std::cell::RefCell<Vec<Option<(Pose, f64)>>>,
    /// A contact query that failed (the collision library gave up), until the
    /// backend asks (`Environment::failure`).
    failed: std::cell::RefCell<Option<String>>,
}

impl Fixtures {
    /// The fixtures around `object`.
    pub fn new(object: Body, fixtures: Vec<FixtureBody>) -> Self {
        let (c, off) = object.shape.collider();
        let aabb = c.compute_aabb(&to_parry(&(object.offset * off)));
        let radius = [aabb.mins, aabb.maxs]
            .iter()
            .flat_map(|a| [a.x.abs(), a.y.abs(), a.z.abs()])
            .fold(0.0_f64, f64::max)
            * 3f64.sqrt();
        let n = fixtures.len();
        // The contact queries' kept workspace is made here, not in a step.
        crate::geometry::prepare_contact_queries();
        Self {
            object,
            fixtures,
            radius,
            cache: std::cell::RefCell::new(vec![None; n]),
            failed: std::cell::RefCell::new(None),
        }
    }

    /// A lower bound of the distance from the object at `pose` to fixture `i`.
    pub fn lower_bound(&self, i: usize, pose: &Pose) -> f64 {
        match self.cache.borrow()[i] {
            Some((p, d)) => {
                let dp = (pose.translation.vector - p.translation.vector).norm();
                let dth = pose.rotation.angle_to(&p.rotation);
                d - dp - dth * self.radius
            }
            None => f64::NEG_INFINITY,
        }
    }

    /// Exact distance from the object at `pose` to fixture `i` (m).
    pub fn distance(&self, i: usize, pose: &Pose) -> Result<f64, GeometryError> {
        let f = &self.fixtures[i];
        let d = match peg_in_hole_distance(&self.object, pose, f) {
            Some(d) => d,
            None => distance(&self.object, pose, &f.body, &f.pose)?,
        };
        self.cache.borrow_mut()[i] = Some((*pose, d));
        Ok(d)
    }

    /// Whether the object at `pose` touches fixture `i` (within [`CONTACT_DISTANCE`]).
    pub fn touches(&self, i: usize, pose: &Pose) -> Result<bool, GeometryError> {
        if self.lower_bound(i, pose) > CONTACT_DISTANCE {
            return Ok(false);
        }
        Ok(self.distance(i, pose)? <= CONTACT_DISTANCE)
    }

    /// Index of the fixture with this name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.fixtures.iter().position(|f| f.body.name == name)
    }

    /// The fixture with this name.
    pub fn fixture(&self, name: &str) -> Option<&FixtureBody> {
        self.fixtures.iter().find(|f| f.body.name == name)
    }
}

impl Environment for Fixtures {
    fn count(&self) -> usize {
        self.fixtures.len()
    }

    fn failure(&self) -> Option<String> {
        self.failed.borrow_mut().take()
    }

    fn contacts_into(&self, object_pose: &Pose, out: &mut Vec<(usize, EnvContact)>) {
        let po = self.object.solid_pose(object_pose);
        out.clear();
        // At most one contact a fixture: sized once, at the vector's first use.
        out.reserve(self.fixtures.len());
        for (i, f) in self.fixtures.iter().enumerate() {
            if self.lower_bound(i, object_pose) > 0.0 {
                continue;
            }
            if let Some(d) = peg_in_hole_distance(&self.object, object_pose, f) {
                self.cache.borrow_mut()[i] = Some((*object_pose, d));
                continue;
            }
            let pf = f.body.solid_pose(&f.pose);
            let found = contact(&self.object.shape, &po, &f.body.shape, &pf, PREDICTION);
            let c = match found {
                Ok(Some(c)) => c,
                Ok(None) => {
                    self.cache.borrow_mut()[i] = Some((*object_pose, PREDICTION));
                    continue;
                }
                Err(e @ GeometryError::QueryFailed { .. }) => {
                    // Not a contact the world lacks: a query that could not be
                    // answered, which the backend reports.
                    *self.failed.borrow_mut() = Some(format!("fixture `{}`: {e}", f.body.name));
                    continue;
                }
                Err(_) => continue,
            };
            self.cache.borrow_mut()[i] = Some((*object_pose, c.dist.max(0.0)));
            if c.dist >= 0.0 {
                continue;
            }
            let p1 = Vector3::new(c.point1.x, c.point1.y, c.point1.z);
            let p2 = Vector3::new(c.point2.x, c.point2.y, c.point2.z);
            out.push((
                i,
                EnvContact {
                    point: (p1 + p2) / 2.0,
                    // normal1 points out of the object towards the fixture.
                    normal: -Vector3::new(c.normal1.x, c.normal1.y, c.normal1.z),
                    depth: -c.dist,
                    stiffness: f.stiffness,
                },
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::kinematic::KinematicBackend;
    use crate::backend::{Backend, StepCommand};
    use crate::geometry::{Shape, Solid};
    use crate::math::Twist;
    use nalgebra::{Translation3, UnitQuaternion};
    use std::f64::consts::PI;

    /// The fixtures' stiffness (N/m): the 1 MN/m default.
    const K: f64 = 1e6;
    /// The half-thickness of the box and plate fixtures (m).
    const T: f64 = 0.005;

    fn body(name: &str, solid: Solid) -> Body {
        Body {
            name: name.into(),
            shape: Shape::new(solid).unwrap(),
            offset: Pose::identity(),
        }
    }

    fn rot(axis: Vector3<f64>, deg: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), deg * PI / 180.0)
    }

    fn pose(t: Vector3<f64>, r: UnitQuaternion<f64>) -> Pose {
        Pose::from_parts(Translation3::from(t), r)
    }

    /// The fixtures under test, each with its top face through the origin of the
    /// surface frame `s` (z along the face's outward normal): a plane; an 80 × 80 ×
    /// 10 mm box; an 80 × 80 × 10 mm plate with a hole of radius 8 mm about its
    /// axis.
    fn fixtures(s: &Pose) -> Vec<FixtureBody> {
        let below = *s * Pose::translation(0.0, 0.0, -T);
        [
            (Solid::HalfSpace, *s),
            (
                Solid::Cuboid {
                    half: Vector3::new(0.04, 0.04, T),
                },
                below,
            ),
            (
                Solid::PlateWithHole {
                    half_x: 0.04,
                    half_y: 0.04,
                    half_thickness: T,
                    hole_radius: 0.008,
                    chamfer: 0.0,
                },
                below,
            ),
        ]
        .into_iter()
        .map(|(solid, pose)| FixtureBody {
            body: body(solid.name(), solid),
            pose,
            stiffness: K,
        })
        .collect()
    }

    /// The objects under test with their orientation in the surface frame and the
    /// hand-computed height h (m) of their centre above their lowest point along
    /// the surface normal z:
    /// - sphere r = 10 mm: h = r = 10 mm;
    /// - cylinder r = 6 mm, height 30 mm, axis tilted 40° about y: h = 15 cos 40° +
    ///   6 sin 40° = 11.4907 + 3.8567 = 15.3474 mm;
    /// - box 12 × 8 × 6 mm turned 30° about z after 20° about x: the z components
    ///   of its axes are (0, sin 20°, cos 20°), so h = 4 sin 20° + 3 cos 20° =
    ///   1.3681 + 2.8191 = 4.1872 mm.
    fn objects() -> Vec<(Body, UnitQuaternion<f64>, f64)> {
        let (s40, c40) = (40f64.to_radians().sin(), 40f64.to_radians().cos());
        let (s20, c20) = (20f64.to_radians().sin(), 20f64.to_radians().cos());
        vec![
            (
                body("ball", Solid::Sphere { radius: 0.01 }),
                rot(Vector3::new(1.0, 2.0, 3.0), 50.0),
                0.010,
            ),
            (
                body(
                    "peg",
                    Solid::Cylinder {
                        radius: 0.006,
                        half_height: 0.015,
                    },
                ),
                rot(Vector3::y(), 40.0),
                0.015 * c40 + 0.006 * s40,
            ),
            (
                body(
                    "block",
                    Solid::Cuboid {
                        half: Vector3::new(0.006, 0.004, 0.003),
                    },
                ),
                rot(Vector3::z(), 30.0) * rot(Vector3::x(), 20.0),
                0.004 * s20 + 0.003 * c20,
            ),
        ]
    }

    /// Surface frames: level 50 mm below the origin (the issue's floor), and one
    /// tilted 30° about x and 15° about z, off the origin.
    fn surfaces() -> Vec<Pose> {
        vec![
            Pose::translation(0.0, 0.0, -0.05),
            pose(
                Vector3::new(0.01, -0.02, -0.05),
                rot(Vector3::z(), 15.0) * rot(Vector3::x(), 30.0),
            ),
        ]
    }

    /// The object with its centre at (20, 10) mm over the face (clear of the
    /// plate's hole by more than its footprint) and its lowest point `gap` above
    /// the face.
    fn place(s: &Pose, r: &UnitQuaternion<f64>, h: f64, gap: f64) -> Pose {
        s * pose(Vector3::new(0.02, 0.01, h + gap), *r)
    }

    fn rigid(object_pose: Pose) -> StepCommand<'static> {
        StepCommand {
            t: 0.0,
            dt: 1e-3,
            object_pose,
            object_twist: Twist::zero(),
            stiffness: None,
            contacts: &[],
            joints: &[],
        }
    }

    /// Tolerance (m) on the distances and depths parry measures by GJK and EPA
    /// (box and plate fixtures); the plane's are closed forms, exact to rounding.
    const GJK: f64 = 1e-7;

    #[test]
    fn the_hand_computed_heights() {
        // The figures in `objects`' table, to their 0.1 µm.
        let h: Vec<f64> = objects().iter().map(|o| o.2).collect();
        for (h, want) in h.iter().zip([0.010, 0.0153474, 0.0041872]) {
            assert!((h - want).abs() <= 5e-8, "{h} vs {want}");
        }
    }

    #[test]
    fn a_body_above_a_fixture_feels_no_force() {
        // 25 mm above (the issue's ball, where parry reported a 75 mm overlap)
        // and 0.5 mm above (inside the contact query's 1 mm prediction).
        for s in surfaces() {
            for f in fixtures(&s) {
                for (o, r, h) in objects() {
                    for gap in [0.025, 0.0005] {
                        let p = place(&s, &r, h, gap);
                        let env = Fixtures::new(o.clone(), vec![f.clone()]);
                        let what = format!("{} over {} at {gap} m", o.name, f.body.name);
                        assert!(env.contacts(&p).is_empty(), "{what}: contact");
                        let d = env.distance(0, &p).unwrap();
                        assert!((d - gap).abs() <= GJK, "{what}: distance {d}");
                        assert!(!env.touches(0, &p).unwrap(), "{what}: touches");
                        let m = KinematicBackend::new(env).step(&rigid(p)).unwrap();
                        assert_eq!(m.env_wrench.force, Vector3::zeros(), "{what}: force");
                        assert!(m.env_contacts.is_empty(), "{what}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_penetrating_body_is_pushed_out_with_k_times_its_depth() {
        // 0.2 mm deep: depth 0.2 mm, force k · depth = 1 MN/m · 0.2 mm = 200 N
        // along the face's normal.
        let depth = 0.0002;
        for s in surfaces() {
            let n = s.rotation * Vector3::z();
            for f in fixtures(&s) {
                for (o, r, h) in objects() {
                    let p = place(&s, &r, h, -depth);
                    let env = Fixtures::new(o.clone(), vec![f.clone()]);
                    let what = format!("{} in {} (tilted {})", o.name, f.body.name, n.z < 1.0);
                    let c = env.contacts(&p);
                    assert_eq!(c.len(), 1, "{what}: {c:?}");
                    let (i, c) = c[0];
                    assert_eq!(i, 0);
                    assert!((c.depth - depth).abs() <= GJK, "{what}: depth {}", c.depth);
                    assert!((c.normal - n).norm() <= 1e-6, "{what}: normal {}", c.normal);
                    assert_eq!(c.stiffness, K);
                    // The contact point lies on the face within the depth.
                    let height = n.dot(&(c.point - s.translation.vector));
                    assert!(height.abs() <= depth, "{what}: point height {height}");
                    assert_eq!(env.distance(0, &p).unwrap(), 0.0, "{what}");
                    assert!(env.touches(0, &p).unwrap(), "{what}");
                    let m = KinematicBackend::new(env).step(&rigid(p)).unwrap();
                    let want = n * (K * depth);
                    assert!(
                        (m.env_wrench.force - want).norm() <= K * GJK,
                        "{what}: force {} want {want}",
                        m.env_wrench.force
                    );
                }
            }
        }
    }

    #[test]
    fn the_issue_ball_over_the_floor() {
        // The issue's ball: radius 25 mm centred at the origin, 25 mm above a
        // plane at z = −50 mm (parry reported it 75 mm deep: 75 kN). No contact;
        // lowered to z = −26 mm it is 1 mm deep and the floor pushes up with
        // 1 MN/m · 1 mm = 1 kN.
        let ball = body("ball", Solid::Sphere { radius: 0.025 });
        let floor = FixtureBody {
            body: body("floor", Solid::HalfSpace),
            pose: Pose::translation(0.0, 0.0, -0.05),
            stiffness: K,
        };
        let env = Fixtures::new(ball, vec![floor]);
        let above = Pose::identity();
        assert!(env.contacts(&above).is_empty());
        assert!((env.distance(0, &above).unwrap() - 0.025).abs() <= 1e-12);
        let m = KinematicBackend::new(env.clone())
            .step(&rigid(above))
            .unwrap();
        assert_eq!(m.env_wrench.force, Vector3::zeros());
        let c = env.contacts(&Pose::translation(0.0, 0.0, -0.026));
        assert_eq!(c.len(), 1);
        let c = c[0].1;
        assert!((c.depth - 0.001).abs() <= 1e-12, "depth {}", c.depth);
        assert!((c.force() - Vector3::new(0.0, 0.0, 1e3)).norm() <= 1e-6);
        // Midway between the ball's lowest point (z = −51 mm) and the floor's.
        assert!((c.point - Vector3::new(0.0, 0.0, -0.0505)).norm() <= 1e-12);
    }
}

#[cfg(test)]
mod failed_queries {
    use super::*;
    use crate::backend::kinematic::KinematicBackend;
    use crate::backend::{Backend, BackendError, StepCommand};
    use crate::geometry::{Shape, Solid};
    use crate::math::Twist;

    /// A box of 1e157 m overlapping a cylinder made parry's EPA panic (index out
    /// of bounds in epa3.rs). The query is a coded error of the step, not a crash,
    /// and not a missing contact either.
    #[test]
    fn a_panicking_collision_query_is_a_backend_error() {
        let body = |name: &str, solid| Body {
            name: name.into(),
            shape: Shape::new(solid).unwrap(),
            offset: Pose::identity(),
        };
        let peg = body(
            "peg",
            Solid::Cylinder {
                radius: 0.006,
                half_height: 0.03,
            },
        );
        let huge = FixtureBody {
            body: body(
                "table",
                Solid::Cuboid {
                    half: Vector3::new(5e156, 5e156, 5e156),
                },
            ),
            pose: Pose::translation(0.0, 0.0, -0.037),
            stiffness: 1e6,
        };
        let env = Fixtures::new(peg, vec![huge]);
        let r = KinematicBackend::new(env).step(&StepCommand {
            t: 0.001,
            dt: 0.001,
            object_pose: Pose::translation(0.0, 0.0, 0.0),
            object_twist: Twist::zero(),
            stiffness: None,
            contacts: &[],
            joints: &[],
        });
        match r {
            Err(BackendError::Model { reason, .. }) => {
                assert!(reason.contains("fixture `table`"), "{reason}")
            }
            // parry may answer this pair: then it must be a finite push.
            Ok(s) => assert!(s.env_wrench.force.norm().is_finite()),
            Err(e) => panic!("unexpected error {e}"),
        }
    }
}
