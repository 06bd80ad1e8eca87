//! The fixtures around a grasped object as the kinematic backend's environment:
//! penetrating contacts with their stiffness (docs/design.md §5), and distance and
//! touch queries made exact but skipped while conservative advancement proves the
//! object cannot have reached a fixture.

use super::kinematic::Environment;
use crate::control::stiffness::EnvContact;
use crate::geometry::body::{distance, peg_in_hole_distance, Body, FixtureBody, CONTACT_DISTANCE};
use crate::geometry::{to_parry, GeometryError};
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
        Self {
            object,
            fixtures,
            radius,
            cache: std::cell::RefCell::new(vec![None; n]),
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

    fn contacts(&self, object_pose: &Pose) -> Vec<(usize, EnvContact)> {
        let (oc, ooff) = self.object.shape.collider();
        let po = to_parry(&(self.object.solid_pose(object_pose) * ooff));
        let mut out = Vec::new();
        for (i, f) in self.fixtures.iter().enumerate() {
            if self.lower_bound(i, object_pose) > 0.0 {
                continue;
            }
            if let Some(d) = peg_in_hole_distance(&self.object, object_pose, f) {
                self.cache.borrow_mut()[i] = Some((*object_pose, d));
                continue;
            }
            let (fc, foff) = f.body.shape.collider();
            let pf = to_parry(&(f.body.solid_pose(&f.pose) * foff));
            let found = parry3d_f64::query::contact(&po, oc.as_ref(), &pf, fc.as_ref(), PREDICTION);
            let c = match found {
                Ok(Some(c)) => c,
                Ok(None) => {
                    self.cache.borrow_mut()[i] = Some((*object_pose, PREDICTION));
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
        out
    }
}
