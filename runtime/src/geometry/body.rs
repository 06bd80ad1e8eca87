//! Bodies in the world: a solid with the frame the script's pose refers to, and
//! the queries stop conditions read between posed bodies: distance, contact,
//! insertion depth (the peg-in-hole of the Karlsruhe paper §7 in closed form), and the
//! uniform-density inertia of a solid about its centre of mass.

use super::{to_parry, GeometryError, Shape, Solid};
use crate::math::Pose;
use nalgebra::{Matrix3, Vector3};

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

/// The exact distance of a cylinder standing in the hole of a plate, axis parallel
/// to the hole's and its footprint inside the hole (the peg-in-hole of the Karlsruhe paper §7):
/// in the plane through the hole's axis and the peg's axis, on the side the peg is
/// offset to, the distance between the peg's outline (its side line from the end
/// face's rim) and the hole's profile (the wall, the 45° chamfer, the top face's
/// rim). That is the radial clearance while the peg is level with the wall, else
/// the distance from its end face's rim to the hole's rim or chamfer. `None` in
/// every other configuration, which the colliders answer. Exact for the true
/// circular hole, where the collider's 64-gon is smaller by up to r (1 − cos(π/64)).
pub fn peg_in_hole_distance(object: &Body, pose: &Pose, fixture: &FixtureBody) -> Option<f64> {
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
        chamfer: ch,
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
    // The peg's outermost radius on its offset side.
    let rho = rp + c.x.hypot(c.y);
    if rho >= rh {
        return None;
    }
    let (lo, hi) = (c.z - hp, c.z + hp);
    // The peg's side: the segment ρ = rho, z ∈ [lo, hi]; the hole's profile: the
    // wall (rh, [−t, t − ch]), the chamfer to (rh + ch, t), and the bottom rim (rh, −t).
    let side = |z: f64| z.clamp(lo, hi);
    let d_point = |r: f64, z: f64| (r - rho).hypot(z - side(z));
    let wall_top = t - ch;
    let mut d = if hi >= -t && lo <= wall_top {
        rh - rho
    } else {
        d_point(rh, wall_top).min(d_point(rh, -t))
    };
    if ch > 0.0 {
        // The chamfer segment A B lies right of the peg's side: their distance is
        // that of the nearer of B and the side's two ends (A is the wall's top).
        let (a, b) = (
            Vector3::new(rh, wall_top, 0.0),
            Vector3::new(rh + ch, t, 0.0),
        );
        let to_chamfer = |z: f64| {
            let p = Vector3::new(rho, z, 0.0);
            let u = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * u - p).norm()
        };
        d = d
            .min(d_point(b.x, b.y))
            .min(to_chamfer(lo))
            .min(to_chamfer(hi));
    }
    Some(d)
}

/// Smallest distance between two posed bodies (m), 0 when they touch or overlap.
pub fn distance(a: &Body, pose_a: &Pose, b: &Body, pose_b: &Pose) -> Result<f64, GeometryError> {
    super::distance(
        &a.shape,
        &a.solid_pose(pose_a),
        &b.shape,
        &b.solid_pose(pose_b),
    )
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

/// Inertia of a solid of uniform density and mass `m` (kg) about its centre of
/// mass, in the solid's axes (kg·m²): the closed forms of each solid. A half-space
/// has none; it gets a small isotropic one (m · 1e-4 m²) so a planar object stays
/// well posed.
pub fn uniform_inertia(solid: &Solid, m: f64) -> Matrix3<f64> {
    let d = match *solid {
        Solid::Sphere { radius: r } | Solid::Fingertip { radius: r } => {
            Vector3::repeat(0.4 * m * r * r)
        }
        Solid::Cylinder {
            radius: r,
            half_height,
        } => {
            let h = 2.0 * half_height;
            let a = m * (3.0 * r * r + h * h) / 12.0;
            Vector3::new(a, a, 0.5 * m * r * r)
        }
        Solid::Ellipsoid { a, b, c } => {
            Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (m / 5.0)
        }
        Solid::Cuboid { half } => {
            let [x, y, z] = [2.0 * half.x, 2.0 * half.y, 2.0 * half.z];
            Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y) * (m / 12.0)
        }
        Solid::PlateWithHole {
            half_x,
            half_y,
            half_thickness,
            ..
        } => {
            let [x, y, z] = [2.0 * half_x, 2.0 * half_y, 2.0 * half_thickness];
            Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y) * (m / 12.0)
        }
        Solid::Cone {
            radius: r,
            height: h,
        } => {
            let a = m * (3.0 * r * r / 20.0 + 3.0 * h * h / 80.0);
            Vector3::new(a, a, 0.3 * m * r * r)
        }
        Solid::Torus {
            major: rr,
            minor: r,
        } => {
            let a = m * (5.0 * r * r / 8.0 + rr * rr / 2.0);
            Vector3::new(a, a, m * (3.0 * r * r / 4.0 + rr * rr))
        }
        Solid::HalfSpace => Vector3::repeat(m * 1e-4),
    };
    Matrix3::from_diagonal(&d)
}
