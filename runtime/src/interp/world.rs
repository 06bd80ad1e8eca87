//! The world a program runs in, built from the checked program: the grasped object
//! and the fixtures as bodies (geometry), their fixtures environment (backend), the
//! hand as a `HandModel` (hand). Maps the geometry's errors to run errors.

use super::error::RunError;
use crate::backend::fixtures::Fixtures;
use crate::geometry::body::{Body, FixtureBody};
use crate::geometry::{Shape, Solid};
use crate::hand::{FingerModel, HandModel, Joint, JointLimits};
use crate::math::Pose;
use dexl_lang::program::{self, Program, Span};
use dexl_lang::run_error::RunCode;
use nalgebra::{Matrix3, Translation3, Vector3};

/// Contact stiffness of a fixture when the script gives none (N/m): a stiff
/// aluminium-on-steel contact; penetrations stay at micrometres for newton loads.
pub const DEFAULT_FIXTURE_STIFFNESS: f64 = 1e6;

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
            chamfer_m,
        } => (
            Solid::PlateWithHole {
                half_x: size_m[0] / 2.0,
                half_y: size_m[1] / 2.0,
                half_thickness: size_m[2] / 2.0,
                hole_radius: hole_radius_m,
                chamfer: chamfer_m,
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
            RunCode::Geometry,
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

/// The fixtures of `program` around `object`.
pub fn fixtures(program: &Program, object: Body) -> Result<Fixtures, RunError> {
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
    Ok(Fixtures::new(object, fixtures))
}

/// Inertia of an object about its centre of mass (object axes): the script's, or the
/// solid's closed form for a uniform density.
pub fn inertia_of(o: &program::Object) -> Matrix3<f64> {
    match o.inertia_kg_m2 {
        Some(i) => Matrix3::from_fn(|r, c| i[r][c]),
        None => crate::geometry::body::uniform_inertia(&solid_of(&o.shape).0, o.mass_kg),
    }
}

/// A failed distance query as a run error naming both bodies.
pub fn distance_error(a: &Body, b: &Body, e: crate::geometry::GeometryError) -> RunError {
    RunError::new(
        RunCode::Geometry,
        format!(
            "cannot measure the distance of `{}` and `{}`: {e}",
            a.name, b.name
        ),
        "use distance and contact conditions between solids dexl can measure",
    )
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
            RunCode::Hand,
            format!("hand `{}` is not a valid kinematic chain: {e}", hand.name),
            "check the finger's joints, axes and limits",
        )
        .at(hand.span)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::body::{distance, peg_in_hole_distance};
    use crate::geometry::HOLE_SEGMENTS;
    use dexl_lang::program::Shape as S;

    /// The analytic peg-in-hole distance agrees with the colliders' to the 64-gon's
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
        for chamfer in [0.0, 0.002] {
            let plate = FixtureBody {
                body: body(
                    "block",
                    &S::PlateWithHole {
                        size_m: [0.08, 0.08, 0.02],
                        hole_radius_m: 0.0062,
                        chamfer_m: chamfer,
                    },
                    span,
                )
                .unwrap(),
                pose: Pose::translation(0.0, 0.0, -0.205),
                stiffness: DEFAULT_FIXTURE_STIFFNESS,
            };
            // The collider's polygons are inside the true circles by at most this.
            let polygon =
                (0.0062 + chamfer) * (1.0 - (std::f64::consts::PI / HOLE_SEGMENTS as f64).cos());
            // GJK between a curved cylinder and a prism converges to a few µm when
            // the gap is a fraction of a millimetre.
            let gjk = 5e-6;
            for (x, y, z) in [
                (0.0, 0.0, -0.2),
                (0.0001, -0.00005, -0.21),
                (0.0, 0.0, -0.16),
                (0.00012, 0.0, -0.17),
                // End face above the plate, beside the chamfer, and inside its depth.
                (0.00015, 0.0, -0.1648),
                (0.0, 0.00015, -0.1655),
                (0.0001, 0.0001, -0.1662),
            ] {
                let pose = Pose::translation(x, y, z);
                let exact =
                    peg_in_hole_distance(&peg, &pose, &plate).expect("the peg stands in the hole");
                let parry = distance(&peg, &pose, &plate.body, &plate.pose).unwrap();
                assert!(
                    parry <= exact + gjk,
                    "chamfer {chamfer}: collider {parry} m beyond exact {exact} m at z = {z}"
                );
                assert!(
                    exact - parry <= polygon + gjk,
                    "chamfer {chamfer}: collider {parry} m, exact {exact} m at z = {z}"
                );
            }
        }
        let plate = FixtureBody {
            body: body(
                "block",
                &S::PlateWithHole {
                    size_m: [0.08, 0.08, 0.02],
                    hole_radius_m: 0.0062,
                    chamfer_m: 0.0,
                },
                span,
            )
            .unwrap(),
            pose: Pose::translation(0.0, 0.0, -0.205),
            stiffness: DEFAULT_FIXTURE_STIFFNESS,
        };
        // A tilted peg is left to the colliders.
        let tilted = Pose::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, -0.2),
            nalgebra::UnitQuaternion::from_euler_angles(0.01, 0.0, 0.0),
        );
        assert!(peg_in_hole_distance(&peg, &tilted, &plate).is_none());
    }
}
