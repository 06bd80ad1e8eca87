//! The world a program runs in, built from the checked program: the grasped object
//! and the fixtures as solids (geometry), the hand as a `HandModel` (hand), and the
//! fixtures' stiffness model that the kinematic backend pushes back with. Also the
//! body queries that stop conditions read: distance, contact and insertion depth.

use super::error::RunError;
use crate::backend::kinematic::Environment;
use crate::control::stiffness::EnvContact;
use crate::geometry::{to_parry, Shape, Solid};
use crate::hand::{FingerModel, HandModel, Joint, JointLimits};
use crate::math::Pose;
use crate::program::{self, Program, Span};
use nalgebra::{Translation3, Vector3};

/// Contact stiffness of a fixture when the script gives none (N/m): a stiff
/// aluminium-on-steel contact; penetrations stay at micrometres for newton loads.
pub const DEFAULT_FIXTURE_STIFFNESS: f64 = 1e6;

/// Distance (m) below which two bodies count as touching for `contact(a, b)`.
pub const CONTACT_DISTANCE: f64 = 1e-6;

/// A solid with its program frame: `program_from_solid` maps the geometry module's
/// solid frame to the frame the script's pose refers to.
#[derive(Clone)]
pub struct Body {
    /// Name in the script.
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// `program_frame_from_solid_frame`.
    pub offset: Pose,
}

impl Body {
    /// The solid's pose for a script pose of the body.
    pub fn solid_pose(&self, pose: &Pose) -> Pose {
        pose * self.offset
    }
}

/// The solid for a program shape, and where its frame sits in the script's frame.
pub fn solid_of(shape: &program::Shape) -> (Solid, Pose) {
    use program::Shape as S;
    let id = Pose::identity();
    match *shape {
        S::Sphere { radius_m } => (Solid::Sphere { radius: radius_m }, id),
        S::Cylinder { radius_m, height_m } => (
            Solid::Cylinder {
                radius: radius_m,
                half_height: height_m / 2.0,
            },
            id,
        ),
        S::Ellipsoid {
            semi_axes_m: [a, b, c],
        } => (Solid::Ellipsoid { a, b, c }, id),
        S::Box { size_m } => (
            Solid::Cuboid {
                half: Vector3::from(size_m) / 2.0,
            },
            id,
        ),
        S::Plane => (Solid::HalfSpace, id),
        // The script's cone has its base in z = 0; the solid's is centred.
        S::Cone { radius_m, height_m } => (
            Solid::Cone {
                radius: radius_m,
                height: height_m,
            },
            Pose::from_parts(
                Translation3::new(0.0, 0.0, height_m / 2.0),
                Default::default(),
            ),
        ),
        S::Torus {
            major_radius_m,
            minor_radius_m,
        } => (
            Solid::Torus {
                major: major_radius_m,
                minor: minor_radius_m,
            },
            id,
        ),
        S::PlateWithHole {
            size_m,
            hole_radius_m,
        } => (
            Solid::PlateWithHole {
                half_x: size_m[0] / 2.0,
                half_y: size_m[1] / 2.0,
                half_thickness: size_m[2] / 2.0,
                hole_radius: hole_radius_m,
            },
            id,
        ),
    }
}

/// Builds the body of an object or fixture.
pub fn body(name: &str, shape: &program::Shape, span: Span) -> Result<Body, RunError> {
    let (solid, offset) = solid_of(shape);
    let shape = Shape::new(solid).map_err(|e| {
        RunError::new(
            "dexl::run::geometry",
            format!("`{name}` has no valid geometry: {e}"),
            "check the shape's dimensions",
        )
        .at(span)
    })?;
    Ok(Body {
        name: name.to_string(),
        shape,
        offset,
    })
}

/// A fixture: a body at a fixed pose with a contact stiffness.
#[derive(Clone)]
pub struct FixtureBody {
    /// Geometry.
    pub body: Body,
    /// Pose in the world.
    pub pose: Pose,
    /// Contact stiffness k_e (N/m).
    pub stiffness: f64,
}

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
    /// The fixtures of `program` around `object`.
    pub fn new(program: &Program, object: Body) -> Result<Self, RunError> {
        let fixtures = program
            .fixtures
            .iter()
            .map(|f| {
                Ok(FixtureBody {
                    body: body(&f.name, &f.shape, f.span)?,
                    pose: f.pose.to_pose(),
                    stiffness: f.stiffness_n_m.unwrap_or(DEFAULT_FIXTURE_STIFFNESS),
                })
            })
            .collect::<Result<Vec<_>, RunError>>()?;
        let (c, off) = object.shape.collider();
        let aabb = c.compute_aabb(&to_parry(&(object.offset * off)));
        let radius = [aabb.mins, aabb.maxs]
            .iter()
            .flat_map(|a| [a.x.abs(), a.y.abs(), a.z.abs()])
            .fold(0.0_f64, f64::max)
            * 3f64.sqrt();
        let n = fixtures.len();
        Ok(Self {
            object,
            fixtures,
            radius,
            cache: std::cell::RefCell::new(vec![None; n]),
        })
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
    pub fn distance(&self, i: usize, pose: &Pose) -> Result<f64, RunError> {
        let f = &self.fixtures[i];
        let d = distance(&self.object, pose, &f.body, &f.pose)?;
        self.cache.borrow_mut()[i] = Some((*pose, d));
        Ok(d)
    }

    /// Whether the object at `pose` touches fixture `i` (within [`CONTACT_DISTANCE`]).
    pub fn touches(&self, i: usize, pose: &Pose) -> Result<bool, RunError> {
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
    fn contacts(&self, object_pose: &Pose) -> Vec<(usize, EnvContact)> {
        let (oc, ooff) = self.object.shape.collider();
        let po = to_parry(&(self.object.solid_pose(object_pose) * ooff));
        let mut out = Vec::new();
        for (i, f) in self.fixtures.iter().enumerate() {
            if self.lower_bound(i, object_pose) > 0.0 {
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

/// Smallest distance between two posed bodies (m), 0 when they touch or overlap.
pub fn distance(a: &Body, pose_a: &Pose, b: &Body, pose_b: &Pose) -> Result<f64, RunError> {
    crate::geometry::distance(
        &a.shape,
        &a.solid_pose(pose_a),
        &b.shape,
        &b.solid_pose(pose_b),
    )
    .map_err(|e| {
        RunError::new(
            "dexl::run::geometry",
            format!(
                "cannot measure the distance of `{}` and `{}`: {e}",
                a.name, b.name
            ),
            "use distance and contact conditions between solids dexl can measure",
        )
    })
}

/// Insertion depth of `a` into `b` (m): how far the lowest point of `a` lies below
/// the top face of `b`, both along `b`'s z axis; negative while `a` is above `b`.
pub fn depth(a: &Body, pose_a: &Pose, b: &Body, pose_b: &Pose) -> f64 {
    let (ac, aoff) = a.shape.collider();
    let (bc, boff) = b.shape.collider();
    let b_solid = b.solid_pose(pose_b);
    let a_in_b = b_solid.inverse() * a.solid_pose(pose_a) * aoff;
    let a_box = ac.compute_aabb(&to_parry(&a_in_b));
    let b_box = bc.compute_aabb(&to_parry(boff));
    b_box.maxs.z - a_box.mins.z
}

/// The runtime hand model of a program hand. The hand's base frame is the world.
pub fn hand_model(hand: &program::Hand) -> Result<HandModel, RunError> {
    let base = hand.pose.to_pose();
    let fingers = hand
        .fingers
        .iter()
        .map(|f| {
            let mut fm = FingerModel::new(f.name.clone(), base * f.base.to_pose());
            for j in &f.joints {
                let limits = JointLimits::new(j.limits[0], j.limits[1]);
                let effort = j.effort_limit.unwrap_or(f64::INFINITY);
                let axis = Vector3::from(j.axis);
                let offset = j.offset.to_pose();
                fm = fm.joint(match j.kind {
                    program::JointKind::Revolute => Joint::revolute(axis, offset, limits, effort),
                    program::JointKind::Prismatic => Joint::prismatic(axis, offset, limits, effort),
                });
            }
            let (radius, offset) = match f.tip {
                program::Tip::Point { offset_m } => (0.0, offset_m),
                program::Tip::Hemisphere { offset_m, radius_m } => (radius_m, offset_m),
            };
            Ok(fm.tip(
                radius,
                Pose::from_parts(
                    Translation3::from(Vector3::from(offset)),
                    Default::default(),
                ),
            ))
        })
        .collect::<Result<Vec<_>, RunError>>()?;
    HandModel::new(hand.name.clone(), fingers).map_err(|e| {
        RunError::new(
            "dexl::run::hand",
            format!("hand `{}` is not a valid kinematic chain: {e}", hand.name),
            "check the finger's joints, axes and limits",
        )
        .at(hand.span)
    })
}
