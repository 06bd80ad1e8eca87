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
        let d = match peg_in_hole_distance(&self.object, pose, f) {
            Some(d) => d,
            None => distance(&self.object, pose, &f.body, &f.pose)?,
        };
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

/// The exact distance of a cylinder standing in the hole of a plate, axis parallel
/// to the hole's and its footprint inside the hole (the peg-in-hole of seed 003 §7):
/// the radial clearance while the peg is level with the plate, else the distance
/// from its end face's rim to the hole's rim. `None` in every other configuration,
/// which the colliders answer. Exact for the true circular hole, where the collider's
/// 128-gon is smaller by up to r (1 − cos(π/128)).
fn peg_in_hole_distance(object: &Body, pose: &Pose, fixture: &FixtureBody) -> Option<f64> {
    let Solid::Cylinder {
        radius: rp,
        half_height: hp,
    } = *object.shape.solid()
    else {
        return None;
    };
    let Solid::PlateWithHole {
        half_thickness: t,
        hole_radius: rh,
        ..
    } = *fixture.body.shape.solid()
    else {
        return None;
    };
    let rel = fixture.body.solid_pose(&fixture.pose).inverse() * object.solid_pose(pose);
    let axis = rel.rotation * Vector3::z();
    if 1.0 - axis.z.abs() > 1e-12 {
        return None;
    }
    let c = rel.translation.vector;
    let clearance = rh - rp - c.x.hypot(c.y);
    if clearance <= 0.0 {
        return None;
    }
    let (lo, hi) = (c.z - hp, c.z + hp);
    let gap = if lo > t {
        lo - t
    } else if hi < -t {
        -t - hi
    } else {
        0.0
    };
    Some(gap.hypot(clearance))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Shape as S;

    /// The analytic peg-in-hole distance agrees with the colliders' to the 128-gon's
    /// inscription error plus GJK's tolerance, level with the plate and above it.
    #[test]
    fn peg_in_hole_distance_matches_the_colliders() {
        let span = Span::default();
        let peg = body(
            "peg",
            &S::Cylinder {
                radius_m: 0.006,
                height_m: 0.06,
            },
            span,
        )
        .unwrap();
        let plate = FixtureBody {
            body: body(
                "block",
                &S::PlateWithHole {
                    size_m: [0.08, 0.08, 0.02],
                    hole_radius_m: 0.0062,
                },
                span,
            )
            .unwrap(),
            pose: Pose::translation(0.0, 0.0, -0.205),
            stiffness: DEFAULT_FIXTURE_STIFFNESS,
        };
        let polygon = 0.0062 * (1.0 - (std::f64::consts::PI / 128.0).cos());
        for (x, y, z) in [
            (0.0, 0.0, -0.2),
            (0.0001, -0.00005, -0.21),
            (0.0, 0.0, -0.16),
            (0.00012, 0.0, -0.17),
        ] {
            let pose = Pose::translation(x, y, z);
            let exact =
                peg_in_hole_distance(&peg, &pose, &plate).expect("the peg stands in the hole");
            let parry = distance(&peg, &pose, &plate.body, &plate.pose).unwrap();
            assert!(
                parry <= exact + 1e-6,
                "collider {parry} m beyond exact {exact} m"
            );
            assert!(
                exact - parry <= polygon + 1e-6,
                "collider {parry} m, exact {exact} m"
            );
        }
        // A tilted peg is left to the colliders.
        let tilted = Pose::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, -0.2),
            nalgebra::UnitQuaternion::from_euler_angles(0.01, 0.0, 0.0),
        );
        assert!(peg_in_hole_distance(&peg, &tilted, &plate).is_none());
    }
}
