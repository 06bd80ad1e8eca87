//! Tests of the surface charts: Gauss frame, M, K, T against finite differences of
//! the chart, Montana's closed forms (Montana §2 example 1 / docs/design.md §4), inverse
//! chart round trips, and distance queries between solids.

use super::*;
use crate::math::Pose;
use nalgebra::{Matrix2, RowVector2, Translation3, UnitQuaternion, Vector3};

/// Every patch kind with a length scale and sample coordinates inside its domain.
fn cases() -> Vec<(SurfaceKind, f64, Vec<Coords>)> {
    let c = Coords::new;
    vec![
        (
            SurfaceKind::Sphere(Sphere::new(0.03).unwrap()),
            0.03,
            vec![c(0.0, 0.0), c(0.7, -0.4), c(-2.9, 1.2), c(2.0, 0.3)],
        ),
        (
            SurfaceKind::Hemisphere(Hemisphere::new(0.01).unwrap()),
            0.01,
            vec![c(0.0, 0.0), c(0.5, 0.2), c(-1.1, -0.9), c(0.3, 1.3)],
        ),
        (
            SurfaceKind::CylinderSide(CylinderSide::new(0.02, 0.05, false).unwrap()),
            0.02,
            vec![c(0.0, 0.0), c(1.3, 0.01), c(-2.5, -0.04)],
        ),
        (
            SurfaceKind::CylinderSide(CylinderSide::new(0.005, 0.01, true).unwrap()),
            0.005,
            vec![c(0.4, 0.002), c(-1.9, -0.008)],
        ),
        (
            SurfaceKind::Flat(Flat::rectangle(0.02, 0.03).unwrap()),
            0.02,
            vec![c(0.0, 0.0), c(0.011, -0.02)],
        ),
        (
            SurfaceKind::Ellipsoid(Ellipsoid::new(0.04, 0.03, 0.05).unwrap()),
            0.04,
            vec![c(0.0, 0.0), c(0.6, 0.5), c(-2.2, -1.0), c(3.0, 0.2)],
        ),
        (
            SurfaceKind::ConeSide(ConeSide::new(0.4, 0.1).unwrap()),
            0.05,
            vec![c(0.05, 0.0), c(0.02, 1.7), c(0.09, -2.6)],
        ),
        (
            SurfaceKind::Torus(Torus::new(0.05, 0.02).unwrap()),
            0.02,
            vec![c(0.0, 0.0), c(1.0, 2.0), c(-2.0, -1.2), c(0.3, 3.0)],
        ),
    ]
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// Central finite differences of a vector function of η along u and v.
fn fd(f: &dyn Fn(&Coords) -> Vector3<f64>, e: &Coords, h: f64) -> (Vector3<f64>, Vector3<f64>) {
    let du = Coords::new(h, 0.0);
    let dv = Coords::new(0.0, h);
    (
        (f(&(e + du)) - f(&(e - du))) / (2.0 * h),
        (f(&(e + dv)) - f(&(e - dv))) / (2.0 * h),
    )
}

/// Step for a coordinate: angles in rad, lengths in m.
fn step(s: &SurfaceKind, scale: f64) -> (f64, f64) {
    match s {
        SurfaceKind::Flat(_) => (1e-5 * scale, 1e-5 * scale),
        SurfaceKind::CylinderSide(_) => (1e-5, 1e-5 * scale),
        SurfaceKind::ConeSide(_) => (1e-5 * scale, 1e-5),
        _ => (1e-5, 1e-5),
    }
}

fn fd2(
    f: &dyn Fn(&Coords) -> Vector3<f64>,
    e: &Coords,
    (hu, hv): (f64, f64),
) -> (Vector3<f64>, Vector3<f64>) {
    (fd(f, e, hu).0, fd(f, e, hv).1)
}

/// Frame, M, K, T of every patch against finite differences of its chart
/// (source: Montana's definitions, Montana §3; tolerance 1e-6 relative).
#[test]
fn frame_metric_curvature_torsion_match_finite_differences() {
    for (s, scale, samples) in cases() {
        let h = step(&s, scale);
        for e in &samples {
            let g = s.geometry(e).unwrap();
            // Chart derivatives.
            let (cu, cv) = fd2(&|q| s.point(q), e, h);
            let d = s.derivatives(e);
            let tol = 1e-6;
            assert!(
                (d.cu - cu).norm() <= tol * cu.norm(),
                "{} c_u at {e:?}",
                s.name()
            );
            assert!(
                (d.cv - cv).norm() <= tol * cv.norm(),
                "{} c_v at {e:?}",
                s.name()
            );
            // Gauss frame from the finite-difference tangents.
            let x = cu.normalize();
            let n = cu.cross(&cv).normalize();
            let y = n.cross(&x);
            assert!((g.x() - x).norm() <= tol, "{} x", s.name());
            assert!((g.y() - y).norm() <= tol, "{} y", s.name());
            assert!((g.normal() - n).norm() <= tol, "{} n", s.name());
            // Metric: [c_u c_v] = [x y] M.
            let m = Matrix2::new(cu.norm(), x.dot(&cv), 0.0, y.dot(&cv));
            let ms = m.norm();
            for k in 0..4 {
                assert!(rel(g.metric[k], m[k], ms) <= tol, "{} M", s.name());
            }
            // K = [x y]ᵀ [n_u n_v] M⁻¹ from finite differences of the normal.
            let minv = m.try_inverse().unwrap();
            let (nu, nv) = fd2(&|q| s.geometry(q).unwrap().normal(), e, h);
            let k = Matrix2::new(x.dot(&nu), x.dot(&nv), y.dot(&nu), y.dot(&nv)) * minv;
            let ks = k.norm().max(1.0 / scale);
            for i in 0..4 {
                assert!(
                    rel(g.curvature[i], k[i], ks) <= tol,
                    "{} K at {e:?}: {} vs {}",
                    s.name(),
                    g.curvature,
                    k
                );
            }
            // T = yᵀ [x_u x_v] M⁻¹ from finite differences of x.
            let (xu, xv) = fd2(&|q| s.geometry(q).unwrap().x(), e, h);
            let t = RowVector2::new(y.dot(&xu), y.dot(&xv)) * minv;
            let ts = t.norm().max(1.0 / scale);
            for i in 0..2 {
                assert!(
                    rel(g.torsion[i], t[i], ts) <= tol,
                    "{} T at {e:?}",
                    s.name()
                );
            }
        }
    }
}

/// Closed forms: sphere K = I/R, T = (tan v / R, 0); cylinder K = diag(1/R, 0);
/// ellipsoid at (±a, 0, 0): K = diag(a/b², a/c²) (docs/design.md §4; the scan of Montana
/// ex. 7 prints 1/b, 1/c); torus outer equator K = diag(1/(R + r), 1/r); cone
/// K = diag(0, cos α / (s sin α)). Tolerance 1e-12 relative.
#[test]
fn curvature_closed_forms() {
    let tol = 1e-12;
    let r = 0.03;
    let g = Sphere::new(r)
        .unwrap()
        .geometry(&Coords::new(0.4, 0.3))
        .unwrap();
    assert!((g.curvature - Matrix2::identity() / r).norm() <= tol / r);
    assert!((g.metric - Matrix2::new(r * 0.3f64.cos(), 0.0, 0.0, r)).norm() <= tol * r);
    assert!((g.torsion - RowVector2::new(0.3f64.tan() / r, 0.0)).norm() <= tol / r);

    let g = CylinderSide::new(r, 0.1, false)
        .unwrap()
        .geometry(&Coords::new(1.0, 0.02))
        .unwrap();
    assert!((g.curvature - Matrix2::new(1.0 / r, 0.0, 0.0, 0.0)).norm() <= tol / r);
    let g = CylinderSide::new(r, 0.1, true)
        .unwrap()
        .geometry(&Coords::new(1.0, 0.02))
        .unwrap();
    assert!((g.curvature - Matrix2::new(-1.0 / r, 0.0, 0.0, 0.0)).norm() <= tol / r);

    let (a, b, c) = (0.04, 0.03, 0.05);
    let e = Ellipsoid::new(a, b, c).unwrap();
    for u in [0.0, std::f64::consts::PI] {
        let g = e.geometry(&Coords::new(u, 0.0)).unwrap();
        assert!((g.point.x.abs() - a).abs() <= 1e-15);
        let expect = Matrix2::new(a / (b * b), 0.0, 0.0, a / (c * c));
        assert!(
            (g.curvature - expect).norm() <= tol * expect.norm(),
            "{}",
            g.curvature
        );
    }

    let (big, small) = (0.05, 0.02);
    let g = Torus::new(big, small)
        .unwrap()
        .geometry(&Coords::new(0.7, 0.0))
        .unwrap();
    let expect = Matrix2::new(1.0 / (big + small), 0.0, 0.0, 1.0 / small);
    assert!((g.curvature - expect).norm() <= tol * expect.norm());

    let (alpha, s) = (0.4f64, 0.06);
    let g = ConeSide::new(alpha, 0.1)
        .unwrap()
        .geometry(&Coords::new(s, 1.0))
        .unwrap();
    let expect = Matrix2::new(0.0, 0.0, 0.0, alpha.cos() / (s * alpha.sin()));
    assert!((g.curvature - expect).norm() <= tol * expect.norm());

    let g = Hemisphere::new(0.01)
        .unwrap()
        .geometry(&Coords::zeros())
        .unwrap();
    assert!((g.point - Vector3::new(0.0, 0.0, 0.01)).norm() <= 1e-15);
    assert!((g.curvature - Matrix2::identity() / 0.01).norm() <= tol / 0.01);
}

/// Inverse chart: c⁻¹(c(η)) = η, and points pushed off the surface along the
/// normal project back to η (tolerance 1e-9 in chart units).
#[test]
fn inverse_chart_round_trip() {
    for (s, scale, samples) in cases() {
        for e in &samples {
            let g = s.geometry(e).unwrap();
            for off in [0.0, 0.1 * scale, -0.1 * scale] {
                let p = g.point + off * g.normal();
                let back = s.coordinates(&p).unwrap();
                let want = s.domain().wrap(e);
                assert!(
                    (back - want).norm() <= 1e-9,
                    "{} at {e:?}, offset {off}: got {back:?}",
                    s.name()
                );
            }
        }
    }
}

/// Poles and apexes are reported as singular, not evaluated.
#[test]
fn singular_points_are_errors() {
    let s = Sphere::new(0.02).unwrap();
    let e = s.geometry(&Coords::new(0.3, std::f64::consts::FRAC_PI_2));
    assert!(matches!(e, Err(GeometryError::Singular { .. })));
    let c = ConeSide::new(0.3, 0.1).unwrap();
    assert!(matches!(
        c.geometry(&Coords::new(0.0, 1.0)),
        Err(GeometryError::Singular { .. })
    ));
    assert!(matches!(
        c.check(&Coords::new(0.2, 1.0), 1e-9),
        Err(GeometryError::OutOfDomain { .. })
    ));
    assert!(matches!(
        Sphere::new(-1.0),
        Err(GeometryError::BadParameter { .. })
    ));
    // Periodic coordinates wrap into [−π, π).
    let w = s.domain().wrap(&Coords::new(7.0, 0.1));
    assert!((w.x - (7.0 - 2.0 * std::f64::consts::PI)).abs() <= 1e-15);
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// Every patch of every solid has its normal pointing out of the solid: a point
/// pushed 10 µm along n is outside the collider, 10 µm against n inside.
#[test]
fn patches_are_outward_and_lie_on_the_collider() {
    let solids = [
        Solid::Sphere { radius: 0.02 },
        Solid::Cylinder {
            radius: 0.01,
            half_height: 0.03,
        },
        Solid::Cuboid {
            half: Vector3::new(0.01, 0.02, 0.03),
        },
        Solid::Cone {
            radius: 0.02,
            height: 0.05,
        },
        Solid::PlateWithHole {
            half_x: 0.04,
            half_y: 0.03,
            half_thickness: 0.005,
            hole_radius: 0.006,
            chamfer: 0.0,
        },
    ];
    let probe = Shape::new(Solid::Sphere { radius: 1e-7 }).unwrap();
    for solid in solids {
        let shape = Shape::new(solid).unwrap();
        for p in shape.patches() {
            let e = match p.surface.surface {
                SurfaceKind::ConeSide(c) => Coords::new(0.7 * c.length, 0.5),
                SurfaceKind::CylinderSide(c) => Coords::new(0.5, 0.3 * c.half_height),
                SurfaceKind::Flat(Flat {
                    region: Region::RectWithHole { hole, .. },
                }) => Coords::new(1.5 * hole, 0.2 * hole),
                SurfaceKind::Flat(Flat {
                    region: Region::Rect { u, v },
                }) => Coords::new(0.3 * u.1, -0.2 * v.1),
                _ => Coords::new(0.002, 0.001),
            };
            let g = p.surface.geometry(&e).unwrap();
            // 10 µm: more than the hole polygon's sag (1.8 µm) and GJK's tolerance.
            let out = g.point + 1e-5 * g.normal();
            let inn = g.point - 1e-5 * g.normal();
            let d_out =
                distance(&shape, &Pose::identity(), &probe, &at(out.x, out.y, out.z)).unwrap();
            let d_in =
                distance(&shape, &Pose::identity(), &probe, &at(inn.x, inn.y, inn.z)).unwrap();
            assert!(
                d_out > 5e-6,
                "{} {}: outside probe at {d_out}",
                solid.name(),
                p.name
            );
            assert!(
                d_in == 0.0,
                "{} {}: inside probe at {d_in}",
                solid.name(),
                p.name
            );
        }
    }
}

/// Distances: two balls (exact), a peg in a plate's hole (clearance within the
/// inscribed-polygon bound R(1 − cos(π/HOLE_SEGMENTS)), plus parry's GJK tolerance `GJK` for
/// the compound), and penetration of a ball into a table.
#[test]
fn distances_between_solids() {
    let a = Shape::new(Solid::Sphere { radius: 0.01 }).unwrap();
    let b = Shape::new(Solid::Sphere { radius: 0.02 }).unwrap();
    let d = distance(&a, &at(0.0, 0.0, 0.0), &b, &at(0.05, 0.0, 0.0)).unwrap();
    assert!((d - 0.02).abs() <= 1e-12);

    let hole = 0.005;
    let plate = Shape::new(Solid::PlateWithHole {
        half_x: 0.04,
        half_y: 0.04,
        half_thickness: 0.005,
        hole_radius: hole,
        chamfer: 0.0,
    })
    .unwrap();
    let peg = Shape::new(Solid::Cylinder {
        radius: 0.004,
        half_height: 0.02,
    })
    .unwrap();
    let sag = hole * (1.0 - (std::f64::consts::PI / HOLE_SEGMENTS as f64).cos());
    // parry's GJK distance between a compound of hulls and a cylinder is accurate
    // to about a micrometre.
    const GJK: f64 = 1e-6;
    let d = distance(&plate, &Pose::identity(), &peg, &at(0.0, 0.0, 0.01)).unwrap();
    assert!(
        d <= 0.001 + GJK && d >= 0.001 - sag - GJK,
        "coaxial clearance {d}"
    );
    let d = distance(&plate, &Pose::identity(), &peg, &at(0.0005, 0.0, 0.01)).unwrap();
    assert!(
        d <= 0.0005 + GJK && d >= 0.0005 - sag - GJK,
        "offset clearance {d}"
    );
    // Peg coaxial 3 mm above the plate: its rim is √(1² + 3²) mm from the hole edge.
    let d = distance(&plate, &Pose::identity(), &peg, &at(0.0, 0.0, 0.028)).unwrap();
    let want = 0.001f64.hypot(0.003);
    assert!(
        d <= want + GJK && d >= want - sag - GJK,
        "peg above the hole: {d}"
    );
    let d = distance(&plate, &Pose::identity(), &peg, &at(0.02, 0.0, 0.028)).unwrap();
    assert!((d - 0.003).abs() <= GJK, "peg 3 mm above the plate: {d}");

    let table = Shape::new(Solid::HalfSpace).unwrap();
    let p = penetration_depth(&table, &Pose::identity(), &a, &at(0.0, 0.0, 0.008)).unwrap();
    assert!((p - 0.002).abs() <= 1e-12, "penetration {p}");
    let p = penetration_depth(&table, &Pose::identity(), &a, &at(0.0, 0.0, 0.011)).unwrap();
    assert_eq!(p, 0.0);

    // closest_patch finds the cylinder's top cap for a point above it.
    let (i, e, dist) = peg
        .closest_patch(&Vector3::new(0.001, 0.0, 0.025), 1e-9)
        .unwrap();
    assert_eq!(peg.patches()[i].name, "top");
    assert!((dist - 0.005).abs() <= 1e-12 && (e.x - 0.001).abs() <= 1e-15);
}

/// Closed-form overrides of `geometry` (sphere, hemisphere, cylinder, flat, placed
/// patches) agree with the generic formulas from the chart derivatives (1e-12 relative).
#[test]
fn closed_form_geometry_matches_generic() {
    let mut all: Vec<(Box<dyn Surface>, f64, Vec<Coords>)> = cases()
        .into_iter()
        .map(|(s, l, e)| (Box::new(s) as Box<dyn Surface>, l, e))
        .collect();
    let cyl = Shape::new(Solid::Cylinder {
        radius: 0.01,
        half_height: 0.02,
    })
    .unwrap();
    for p in cyl.patches() {
        all.push((
            Box::new(p.surface.clone()),
            0.01,
            vec![Coords::new(0.3, 0.004)],
        ));
    }
    for (s, scale, samples) in &all {
        for e in samples {
            let a = s.geometry(e).unwrap();
            let b = local_geometry(s.name(), &s.derivatives(e), e).unwrap();
            assert!((a.point - b.point).norm() <= 1e-12 * scale);
            assert!((a.frame - b.frame).norm() <= 1e-12);
            assert!((a.metric - b.metric).norm() <= 1e-12 * scale.max(1.0));
            assert!((a.curvature - b.curvature).norm() <= 1e-12 / scale);
            assert!((a.torsion - b.torsion).norm() <= 1e-12 / scale);
        }
    }
}

/// Sampled colliders of the ellipsoid and torus: distances are within the chord sag
/// of the true ones (source: shape.rs collider notes). On the torus's inner
/// (saddle) equator the mesh chords bulge into the hole, so distances there are
/// short by at most (R − r)(1 − cos(π/64)).
#[test]
fn inscribed_collider_distances() {
    let probe_r = 0.001;
    let probe = Shape::new(Solid::Sphere { radius: probe_r }).unwrap();
    let (a, b, c) = (0.04, 0.03, 0.05);
    let ell = Shape::new(Solid::Ellipsoid { a, b, c }).unwrap();
    // Beyond the vertex (a, 0, 0), which is a hull vertex: exact up to GJK.
    let d = distance(&ell, &Pose::identity(), &probe, &at(0.06, 0.0, 0.0)).unwrap();
    assert!((d - (0.02 - probe_r)).abs() <= 1e-6, "ellipsoid {d}");
    let (big, small) = (0.05, 0.02);
    let torus = Shape::new(Solid::Torus {
        major: big,
        minor: small,
    })
    .unwrap();
    let truth = big - small - probe_r;
    let sag = (big - small) * (1.0 - (std::f64::consts::PI / 64.0).cos());
    let d = distance(&torus, &Pose::identity(), &probe, &Pose::identity()).unwrap();
    assert!(d >= truth - sag - 1e-9 && d <= truth + 1e-9, "torus {d}");
    // The fingertip collides as a ball of its radius.
    let tip = Shape::new(Solid::Fingertip { radius: 0.01 }).unwrap();
    let d = distance(&tip, &at(0.0, 0.0, 0.03), &probe, &Pose::identity()).unwrap();
    assert!((d - (0.02 - probe_r)).abs() <= 1e-12);
}

fn posed(t: Vector3<f64>, axis: Vector3<f64>, deg: f64) -> Pose {
    Pose::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), deg.to_radians()),
    )
}

/// The cause of the false contacts with a plane (issue 12): parry3d-f64 0.31's
/// contact of a support map (first) with a half-space (second) uses the relative
/// pose uninverted. A ball of radius 25 mm at the origin, 25 mm above the plane
/// z = −50 mm, is reported −(gap + 2r) = −75 mm "apart", while parry's distance is
/// the true 25 mm. [`contact`] answers 25 mm. When this test fails parry is fixed
/// and [`contact`]'s closed form for half-spaces may go.
#[test]
fn parry_support_map_half_space_contact_is_wrong() {
    let ball = Shape::new(Solid::Sphere { radius: 0.025 }).unwrap();
    let plane = Shape::new(Solid::HalfSpace).unwrap();
    let floor = at(0.0, 0.0, -0.05);
    let (cb, _) = ball.collider();
    let (cp, _) = plane.collider();
    let (pb, pp) = (to_parry(&Pose::identity()), to_parry(&floor));
    let wrong = parry3d_f64::query::contact(&pb, cb.as_ref(), &pp, cp.as_ref(), 1e-3)
        .unwrap()
        .unwrap();
    assert!((wrong.dist + 0.075).abs() <= 1e-12, "parry: {}", wrong.dist);
    let d = parry3d_f64::query::distance(&pb, cb.as_ref(), &pp, cp.as_ref()).unwrap();
    assert!((d.distance - 0.025).abs() <= 1e-12);
    // dexl's contact: nothing within 1 mm; 25 mm apart within 0.1 m, either order.
    assert!(contact(&ball, &Pose::identity(), &plane, &floor, 1e-3)
        .unwrap()
        .is_none());
    let c = contact(&ball, &Pose::identity(), &plane, &floor, 0.1)
        .unwrap()
        .unwrap();
    assert!((c.dist - 0.025).abs() <= 1e-12);
    assert!((c.normal1.z + 1.0).abs() <= 1e-12, "out of the ball, down");
    assert!((c.point1.z + 0.025).abs() <= 1e-12 && (c.point2.z + 0.05).abs() <= 1e-12);
    let c = contact(&plane, &floor, &ball, &Pose::identity(), 0.1)
        .unwrap()
        .unwrap();
    assert!((c.dist - 0.025).abs() <= 1e-12 && (c.normal1.z - 1.0).abs() <= 1e-12);
    // 1 mm deep (centre at z = −26 mm): depth 1 mm in either order.
    let low = at(0.0, 0.0, -0.026);
    assert!((penetration_depth(&ball, &low, &plane, &floor).unwrap() - 0.001).abs() <= 1e-12);
    assert!((penetration_depth(&plane, &floor, &ball, &low).unwrap() - 0.001).abs() <= 1e-12);
}

/// Every pair of solids, both orders, separated and rotated: the contact query
/// finds the gap the distance query measures (within GJK's 1 µm) when its
/// prediction reaches it, and nothing when it does not. With a plane, also
/// overlapping: the depth is what lifting the body clear along the normal shows,
/// D − distance after a lift D = 0.2 m, in either order.
#[test]
fn distance_and_contact_agree_for_every_pair() {
    const GJK: f64 = 1e-6;
    let solids = [
        Solid::Sphere { radius: 0.01 },
        Solid::Fingertip { radius: 0.01 },
        Solid::Cylinder {
            radius: 0.006,
            half_height: 0.015,
        },
        Solid::Cuboid {
            half: Vector3::new(0.006, 0.004, 0.003),
        },
        Solid::HalfSpace,
        Solid::Ellipsoid {
            a: 0.012,
            b: 0.009,
            c: 0.007,
        },
        Solid::Cone {
            radius: 0.008,
            height: 0.02,
        },
        Solid::Torus {
            major: 0.015,
            minor: 0.004,
        },
        Solid::PlateWithHole {
            half_x: 0.04,
            half_y: 0.04,
            half_thickness: 0.005,
            hole_radius: 0.008,
            chamfer: 0.0,
        },
    ];
    let shapes: Vec<Shape> = solids.iter().map(|s| Shape::new(*s).unwrap()).collect();
    let below = posed(
        Vector3::new(0.01, -0.02, -0.05),
        Vector3::new(1.0, 0.0, 0.2),
        30.0,
    );
    for a in &shapes {
        for b in &shapes {
            // A plane over anything holds it: planes go below, both orders below.
            if *a.solid() == Solid::HalfSpace {
                continue;
            }
            let what = format!("{} over {}", a.solid().name(), b.solid().name());
            let above = below
                * posed(
                    Vector3::new(0.02, 0.01, 0.15),
                    Vector3::new(1.0, -2.0, 0.5),
                    35.0,
                );
            let d = distance(a, &above, b, &below).unwrap();
            assert!(d > 0.01, "{what}: {d}");
            for (x, px, y, py) in [(a, &above, b, &below), (b, &below, a, &above)] {
                let c = contact(x, px, y, py, 2.0 * d).unwrap();
                let c = c.unwrap_or_else(|| panic!("{what}: no contact within 2d"));
                assert!(
                    (c.dist - d).abs() <= GJK,
                    "{what}: contact {} distance {d}",
                    c.dist
                );
                assert!(contact(x, px, y, py, 0.5 * d).unwrap().is_none(), "{what}");
            }
            if *b.solid() == Solid::HalfSpace {
                // The object's centre 1 mm below the plane.
                let n = below.rotation * Vector3::z();
                let deep = Pose::from_parts(
                    Translation3::from(below.translation.vector - n * 0.001),
                    above.rotation,
                );
                let lift = 0.2;
                let clear = Pose::from_parts(
                    Translation3::from(deep.translation.vector + n * lift),
                    above.rotation,
                );
                let want = lift - distance(a, &clear, b, &below).unwrap();
                assert!(want > 0.001, "{what}: {want}");
                assert_eq!(distance(a, &deep, b, &below).unwrap(), 0.0, "{what}");
                for p in [
                    penetration_depth(a, &deep, b, &below).unwrap(),
                    penetration_depth(b, &below, a, &deep).unwrap(),
                ] {
                    assert!((p - want).abs() <= 1e-12, "{what}: depth {p} want {want}");
                }
            }
        }
    }
}

/// `Placed` converts its pose's rotation once: its geometry, point, derivatives
/// and inverse chart are bit for bit those of the pose applied afresh at every
/// evaluation (the rotation converted there), and under the identity pose they are
/// the surface's own.
#[test]
fn placed_surfaces_equal_the_pose_applied_afresh() {
    let bits = |g: &LocalGeometry| -> Vec<u64> {
        g.point
            .iter()
            .chain(g.frame.iter())
            .chain(g.metric.iter())
            .chain(g.curvature.iter())
            .chain(g.torsion.iter())
            .map(|x| x.to_bits())
            .collect()
    };
    let v_bits = |v: &Vector3<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let pose = posed(
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.3, -1.0, 0.5),
        70.0,
    );
    for (s, _, etas) in cases() {
        let placed = Placed::new(pose, s);
        let unplaced = Placed::new(Pose::identity(), s);
        assert_eq!(placed.pose(), &pose);
        for e in &etas {
            let g = s.geometry(e).unwrap();
            let r = pose.rotation.to_rotation_matrix().into_inner();
            let fresh = LocalGeometry {
                point: (pose * nalgebra::Point3::from(g.point)).coords,
                frame: r * g.frame,
                ..g
            };
            assert_eq!(
                bits(&placed.geometry(e).unwrap()),
                bits(&fresh),
                "{}",
                s.name()
            );
            assert_eq!(
                bits(&unplaced.geometry(e).unwrap()),
                bits(&g),
                "{}",
                s.name()
            );
            let p = (pose * nalgebra::Point3::from(s.point(e))).coords;
            assert_eq!(v_bits(&placed.point(e)), v_bits(&p));
            assert_eq!(v_bits(&unplaced.point(e)), v_bits(&s.point(e)));
            assert_eq!(placed.derivatives(e), s.derivatives(e).transform(&pose));
            assert_eq!(unplaced.derivatives(e), s.derivatives(e));
            let local = pose.inverse_transform_point(&nalgebra::Point3::from(p));
            assert_eq!(
                placed
                    .coordinates(&p)
                    .map(|c| [c.x.to_bits(), c.y.to_bits()]),
                s.coordinates(&local.coords)
                    .map(|c| [c.x.to_bits(), c.y.to_bits()]),
            );
        }
    }
}

/// `ChartDomain::excess` reads η without wrapping it: the same bits as for η
/// wrapped, inside and outside every patch's domain.
#[test]
fn excess_is_the_same_before_and_after_wrapping() {
    for (s, scale, etas) in cases() {
        let d = s.domain();
        for e in &etas {
            for k in [-3.0, -1.0, 0.0, 1.0, 7.0] {
                for off in [0.0, 0.3 * scale, -2.0 * scale] {
                    let x = Coords::new(e.x + k * 2.0 * std::f64::consts::PI + off, e.y + off);
                    assert_eq!(
                        d.excess(&x).to_bits(),
                        d.excess(&d.wrap(&x)).to_bits(),
                        "{} at {x:?}",
                        s.name()
                    );
                }
            }
        }
    }
}
