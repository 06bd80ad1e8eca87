//! Vertices and edges of the solids: the points where no smooth surface patch
//! describes a contact, and the curvature is infinite (Montana §5: "k = ∞" at the
//! peak of a cone, Examples 9 and 13; the edges and vertices of a cube, Example 10).
//! A contact there is first-class: its curvature form K has infinite principal
//! curvatures across the feature (all directions at a vertex, the direction across
//! an edge), and the curvature of the edge curve along it.
//!
//! Coordinates are the solid's (`Solid`'s frame: the cone's base at z = −H/2).

use super::Solid;
use nalgebra::Vector3;

/// A non-smooth point of a solid's boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feature {
    /// A vertex (a cone's apex, a box's corner): K⁻¹ = 0 in every direction.
    Vertex,
    /// A point of an edge, with its unit tangent and the normal curvature of the
    /// edge curve along it for a contact of outward normal `n`: a circle of radius
    /// ρ (the cone's and the cylinder's rims) contributes (n · e_ρ)/ρ, e_ρ its
    /// outward radial direction at the point; a straight edge 0.
    Edge {
        /// Unit tangent of the edge (solid frame).
        tangent: Vector3<f64>,
        /// A circular edge's radius (m) and centre (solid frame); `None` if straight.
        circle: Option<(f64, Vector3<f64>)>,
    },
}

impl Feature {
    /// The principal curvature along the edge for a contact of outward unit
    /// normal `n` at point `p` (1/m, positive convex); 0 for vertices (unused).
    pub fn along(&self, p: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
        match self {
            Feature::Edge {
                circle: Some((rho, centre)),
                tangent,
            } => {
                let radial = p - centre;
                let radial = radial - tangent * tangent.dot(&radial);
                match radial.try_normalize(1e-300) {
                    Some(e) => n.dot(&e) / rho,
                    None => 0.0,
                }
            }
            _ => 0.0,
        }
    }
}

/// The vertex or edge of `solid` within `tol` (m) of `p`, vertices first.
pub fn feature_at(solid: &Solid, p: &Vector3<f64>, tol: f64) -> Option<Feature> {
    let near = |q: Vector3<f64>| (p - q).norm() <= tol;
    match *solid {
        Solid::Cone { radius, height } => {
            let h2 = height / 2.0;
            if near(Vector3::new(0.0, 0.0, h2)) {
                return Some(Feature::Vertex);
            }
            rim(p, radius, -h2, tol)
        }
        Solid::Cylinder {
            radius,
            half_height,
        } => rim(p, radius, half_height, tol).or_else(|| rim(p, radius, -half_height, tol)),
        Solid::Cuboid { half } => box_feature(p, &half, tol),
        Solid::PlateWithHole {
            half_x,
            half_y,
            half_thickness,
            hole_radius,
            chamfer,
        } => box_feature(p, &Vector3::new(half_x, half_y, half_thickness), tol)
            // A chamfer cuts the top rim into two edges: at r + c on the top face
            // and at r, c below it.
            .or_else(|| rim(p, hole_radius + chamfer, half_thickness, tol))
            .or_else(|| {
                (chamfer > 0.0)
                    .then(|| rim(p, hole_radius, half_thickness - chamfer, tol))
                    .flatten()
            })
            .or_else(|| rim(p, hole_radius, -half_thickness, tol)),
        Solid::Sphere { .. }
        | Solid::Fingertip { .. }
        | Solid::Ellipsoid { .. }
        | Solid::Torus { .. }
        | Solid::HalfSpace => None,
    }
}

/// A point of the circle of radius `r` about z in the plane z = `z`.
fn rim(p: &Vector3<f64>, r: f64, z: f64, tol: f64) -> Option<Feature> {
    let rho = p.x.hypot(p.y);
    if (p.z - z).abs() > tol || (rho - r).abs() > tol || rho < 1e-300 {
        return None;
    }
    Some(Feature::Edge {
        tangent: Vector3::new(-p.y / rho, p.x / rho, 0.0),
        circle: Some((r, Vector3::new(0.0, 0.0, z))),
    })
}

/// Corners and edges of the box |x_i| ≤ half_i.
fn box_feature(p: &Vector3<f64>, half: &Vector3<f64>, tol: f64) -> Option<Feature> {
    // Which coordinates sit on a face (±half), and whether the point is inside.
    let mut on = [false; 3];
    for i in 0..3 {
        if p[i].abs() > half[i] + tol {
            return None;
        }
        on[i] = (p[i].abs() - half[i]).abs() <= tol;
    }
    match on.iter().filter(|b| **b).count() {
        3 => Some(Feature::Vertex),
        2 => {
            let free = on.iter().position(|b| !b)?;
            let mut tangent = Vector3::zeros();
            tangent[free] = 1.0;
            Some(Feature::Edge {
                tangent,
                circle: None,
            })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertices_and_edges_are_recognised() {
        let cone = Solid::Cone {
            radius: 0.02,
            height: 0.04,
        };
        assert_eq!(
            feature_at(&cone, &Vector3::new(0.0, 0.0, 0.02), 1e-9),
            Some(Feature::Vertex)
        );
        // The base centre and a side point are smooth: no feature.
        assert_eq!(
            feature_at(&cone, &Vector3::new(0.0, 0.0, -0.02), 1e-9),
            None
        );
        assert_eq!(feature_at(&cone, &Vector3::new(0.01, 0.0, 0.0), 1e-9), None);
        // The base rim, with the curvature of the circle along it: a contact
        // pushing radially (n = e_ρ) sees 1/ρ, one pushing along the axis 0.
        let e = feature_at(&cone, &Vector3::new(0.02, 0.0, -0.02), 1e-9).expect("rim");
        let p = Vector3::new(0.02, 0.0, -0.02);
        assert!((e.along(&p, &Vector3::x()) - 50.0).abs() < 1e-9);
        assert!(e.along(&p, &-Vector3::z()).abs() < 1e-12);
        let cube = Solid::Cuboid {
            half: Vector3::repeat(0.01),
        };
        assert_eq!(
            feature_at(&cube, &Vector3::repeat(0.01), 1e-9),
            Some(Feature::Vertex)
        );
        assert_eq!(
            feature_at(&cube, &Vector3::new(0.01, 0.01, 0.003), 1e-9),
            Some(Feature::Edge {
                tangent: Vector3::z(),
                circle: None
            })
        );
        assert_eq!(feature_at(&cube, &Vector3::new(0.01, 0.0, 0.0), 1e-9), None);
        assert_eq!(feature_at(&cube, &Vector3::repeat(0.02), 1e-9), None);
    }
}
