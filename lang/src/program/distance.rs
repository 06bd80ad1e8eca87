//! The distance from a point to the surface of each analytic shape, in the
//! script's frame of the shape: the checker's test that a contact written as
//! `point P normal N` lies on a surface patch, an edge or a vertex of its object.

use super::Shape;

impl Shape {
    /// The distance (m) from `p` (m, the script's frame of the shape) to the
    /// boundary of the solid: zero on every face, edge and vertex, positive inside
    /// and outside alike. Exact for every shape (the ellipsoid's by Eberly's
    /// bisection on the Lagrange multiplier).
    pub fn surface_distance_m(&self, p: [f64; 3]) -> f64 {
        let [x, y, z] = p;
        let rho = x.hypot(y);
        match *self {
            Shape::Sphere { radius_m } => ((x * x + y * y + z * z).sqrt() - radius_m).abs(),
            Shape::Plane => z.abs(),
            Shape::Torus {
                major_radius_m,
                minor_radius_m,
            } => ((rho - major_radius_m).hypot(z) - minor_radius_m).abs(),
            Shape::Cylinder { radius_m, height_m } => {
                let (r, h) = (radius_m, height_m / 2.0);
                profile(
                    (rho, z),
                    &[(0.0, h), (r, h), (r, h), (r, -h), (r, -h), (0.0, -h)],
                )
            }
            Shape::Cone { radius_m, height_m } => profile(
                (rho, z),
                &[
                    (0.0, 0.0),
                    (radius_m, 0.0),
                    (radius_m, 0.0),
                    (0.0, height_m),
                ],
            ),
            Shape::Box { size_m } => box_distance(p, size_m.map(|s| s / 2.0)),
            Shape::Ellipsoid { semi_axes_m } => ellipsoid_distance(p, semi_axes_m),
            Shape::PlateWithHole {
                size_m,
                hole_radius_m,
                chamfer_m,
            } => plate_distance(p, size_m.map(|s| s / 2.0), hole_radius_m, chamfer_m),
        }
    }
}

/// Distance in the (ρ, z) half-plane from `q` to the segments `segs` (pairs of
/// end points) of a solid of revolution's profile: the axis is not part of it.
fn profile(q: (f64, f64), segs: &[(f64, f64)]) -> f64 {
    segs.chunks(2)
        .map(|s| segment(q, s[0], s[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Distance in the plane from `q` to the segment `a`–`b`.
fn segment(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q.0 - a.0 - t * dx).hypot(q.1 - a.1 - t * dy)
}

/// Distance to the boundary of the box |x_i| ≤ half_i.
fn box_distance(p: [f64; 3], half: [f64; 3]) -> f64 {
    let d: Vec<f64> = (0..3).map(|i| p[i].abs() - half[i]).collect();
    let outside = d.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
    if outside > 0.0 {
        outside
    } else {
        -d.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Distance from `p` to the axis-aligned rectangle |x| ≤ hx, |y| ≤ hy, z = `z`,
/// less the disc of radius `hole` about the z axis.
fn face_with_hole(p: [f64; 3], hx: f64, hy: f64, z: f64, hole: f64) -> f64 {
    let (qx, qy) = (p[0].clamp(-hx, hx), p[1].clamp(-hy, hy));
    let inplane = if (qx, qy) == (p[0], p[1]) {
        // Over the face: 0 unless over the hole, then to the hole's rim.
        (hole - p[0].hypot(p[1])).max(0.0)
    } else {
        (p[0] - qx).hypot(p[1] - qy)
    };
    inplane.hypot(p[2] - z)
}

/// Distance to the boundary of a plate (box of half sizes `h`) with a hole of
/// radius `r` along z and a 45° chamfer `c` at its top rim: its six faces (top
/// and bottom less the hole), the hole's wall and the chamfer.
fn plate_distance(p: [f64; 3], h: [f64; 3], r: f64, c: f64) -> f64 {
    let rect = |u: f64, v: f64, hu: f64, hv: f64, w: f64| {
        (u - u.clamp(-hu, hu)).hypot(v - v.clamp(-hv, hv)).hypot(w)
    };
    let [hx, hy, ht] = h;
    let sides = [
        rect(p[1], p[2], hy, ht, p[0] - hx),
        rect(p[1], p[2], hy, ht, p[0] + hx),
        rect(p[0], p[2], hx, ht, p[1] - hy),
        rect(p[0], p[2], hx, ht, p[1] + hy),
    ];
    let rho = p[0].hypot(p[1]);
    let bore = profile(
        (rho, p[2]),
        &[(r, -ht), (r, ht - c), (r, ht - c), (r + c, ht)],
    );
    sides
        .into_iter()
        .chain([
            face_with_hole(p, hx, hy, ht, r + c),
            face_with_hole(p, hx, hy, -ht, r),
            bore,
        ])
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the ellipsoid Σ x_i²/a_i² = 1 (Eberly, "Distance from a
/// point to an ellipse, an ellipsoid, or a hyperellipsoid", 2013): the closest
/// point is x_i = a_i² y_i / (t + a_i²) with t the root of
/// F(t) = Σ (a_i y_i / (t + a_i²))² − 1 in (−a_min², ∞), found by bisection; when
/// F has no root there (the point inside, on the smallest axis's principal plane)
/// t = −a_min² and the closest point leaves that plane.
fn ellipsoid_distance(p: [f64; 3], a: [f64; 3]) -> f64 {
    let y = p.map(f64::abs);
    let amin = a.iter().copied().fold(f64::INFINITY, f64::min);
    let tiny = 1e-12 * amin;
    let on_min = |i: usize| (a[i] - amin).abs() <= tiny;
    let f = |t: f64| {
        (0..3)
            .map(|i| (a[i] * y[i] / (t + a[i] * a[i])).powi(2))
            .sum::<f64>()
            - 1.0
    };
    let lo0 = -amin * amin;
    let singular = (0..3).all(|i| !on_min(i) || y[i] == 0.0);
    let f_lo = if singular {
        (0..3)
            .filter(|&i| !on_min(i))
            .map(|i| (a[i] * y[i] / (a[i] * a[i] - amin * amin)).powi(2))
            .sum::<f64>()
            - 1.0
    } else {
        f64::INFINITY
    };
    let x: [f64; 3] = if f_lo > 0.0 {
        let (mut lo, mut hi) = (
            lo0,
            (0..3).map(|i| (a[i] * y[i]).powi(2)).sum::<f64>().sqrt(),
        );
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = 0.5 * (lo + hi);
        [0, 1, 2].map(|i| a[i] * a[i] * y[i] / (t + a[i] * a[i]))
    } else {
        let mut x = [0.0; 3];
        let mut rest = 1.0;
        for i in (0..3).filter(|&i| !on_min(i)) {
            x[i] = a[i] * a[i] * y[i] / (a[i] * a[i] - amin * amin);
            rest -= (x[i] / a[i]).powi(2);
        }
        if let Some(i) = (0..3).find(|&i| on_min(i)) {
            x[i] = amin * rest.max(0.0).sqrt();
        }
        x
    };
    (0..3).map(|i| (x[i] - y[i]).powi(2)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    #[test]
    fn points_on_faces_edges_and_vertices_are_at_zero() {
        let cone = Shape::Cone {
            radius_m: 0.03,
            height_m: 0.04,
        };
        for p in [
            [0.0, 0.0, 0.04],
            [0.03, 0.0, 0.0],
            [0.0, 0.01, 0.0],
            [0.015, 0.0, 0.02],
        ] {
            assert!(cone.surface_distance_m(p) < TOL, "{p:?}");
        }
        let cyl = Shape::Cylinder {
            radius_m: 0.02,
            height_m: 0.1,
        };
        for p in [[0.02, 0.0, 0.01], [0.0, 0.0, 0.05], [0.0, -0.02, -0.05]] {
            assert!(cyl.surface_distance_m(p) < TOL, "{p:?}");
        }
        let cube = Shape::Box {
            size_m: [0.04, 0.06, 0.08],
        };
        for p in [[0.02, 0.03, 0.04], [0.02, 0.0, 0.0], [0.0, -0.03, 0.01]] {
            assert!(cube.surface_distance_m(p) < TOL, "{p:?}");
        }
        let ell = Shape::Ellipsoid {
            semi_axes_m: [0.05, 0.03, 0.02],
        };
        let (u, v) = (0.7_f64, -0.4_f64);
        let q = [
            0.05 * v.cos() * u.cos(),
            0.03 * v.cos() * u.sin(),
            0.02 * v.sin(),
        ];
        assert!(ell.surface_distance_m(q) < 1e-12, "{q:?}");
        let plate = Shape::PlateWithHole {
            size_m: [0.1, 0.1, 0.02],
            hole_radius_m: 0.01,
            chamfer_m: 0.002,
        };
        for p in [
            [0.01, 0.0, 0.0],
            [0.0, 0.011, 0.009],
            [0.03, 0.0, 0.01],
            [0.0, 0.02, -0.01],
        ] {
            assert!(plate.surface_distance_m(p) < 1e-12, "{p:?}");
        }
    }

    /// Closed forms: along a normal, the distance is the offset.
    #[test]
    fn distances_off_the_surface_are_the_closed_forms() {
        let cone = Shape::Cone {
            radius_m: 0.03,
            height_m: 0.04,
        };
        // 3 mm above the peak; 2 mm below the base's centre.
        assert!((cone.surface_distance_m([0.0, 0.0, 0.043]) - 0.003).abs() < TOL);
        assert!((cone.surface_distance_m([0.0, 0.0, -0.002]) - 0.002).abs() < TOL);
        // The slant's outward normal (4, 3)/5 in (ρ, z), from its midpoint.
        let m = [0.015 + 0.004, 0.0, 0.02 + 0.003];
        assert!((cone.surface_distance_m(m) - 0.005).abs() < TOL);
        let cube = Shape::Box {
            size_m: [0.04, 0.06, 0.08],
        };
        assert!((cube.surface_distance_m([0.0, 0.0, 0.0]) - 0.02).abs() < TOL);
        assert!((cube.surface_distance_m([0.023, 0.034, 0.0]) - 0.005).abs() < TOL);
        let sphere = Shape::Sphere { radius_m: 0.03 };
        assert!((sphere.surface_distance_m([0.0, 0.02, 0.0]) - 0.01).abs() < TOL);
        let torus = Shape::Torus {
            major_radius_m: 0.05,
            minor_radius_m: 0.01,
        };
        assert!((torus.surface_distance_m([0.05, 0.0, 0.0]) - 0.01).abs() < TOL);
        let ell = Shape::Ellipsoid {
            semi_axes_m: [0.05, 0.03, 0.02],
        };
        // On the axes, and the centre (the nearest point is on the smallest axis).
        assert!((ell.surface_distance_m([0.07, 0.0, 0.0]) - 0.02).abs() < 1e-12);
        assert!((ell.surface_distance_m([0.0, 0.0, 0.0]) - 0.02).abs() < 1e-12);
        assert!((ell.surface_distance_m([0.0, 0.0, 0.025]) - 0.005).abs() < 1e-12);
        // A point along the normal at a surface point.
        let (u, v) = (0.7_f64, -0.4_f64);
        let q = [
            0.05 * v.cos() * u.cos(),
            0.03 * v.cos() * u.sin(),
            0.02 * v.sin(),
        ];
        let g = [
            q[0] / 0.05f64.powi(2),
            q[1] / 0.03f64.powi(2),
            q[2] / 0.02f64.powi(2),
        ];
        let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let off = [0, 1, 2].map(|i| q[i] + 0.001 * g[i] / gn);
        assert!((ell.surface_distance_m(off) - 0.001).abs() < 1e-12);
        let plate = Shape::PlateWithHole {
            size_m: [0.1, 0.1, 0.02],
            hole_radius_m: 0.01,
            chamfer_m: 0.0,
        };
        // On the hole's axis at mid-thickness: the wall is r away.
        assert!((plate.surface_distance_m([0.0, 0.0, 0.0]) - 0.01).abs() < TOL);
        // Inside the plate, 1 mm under the top face.
        assert!((plate.surface_distance_m([0.03, 0.0, 0.009]) - 0.001).abs() < TOL);
    }
}
