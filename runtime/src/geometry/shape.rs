//! Solids as groups of analytic surface patches (for contact kinematics, Montana §3)
//! plus a parry3d-f64 collider of the same solid (for distance and penetration
//! queries between solids, e.g. peg vs plate, the Karlsruhe paper §7).
//!
//! Design: a solid is *piecewise*: each smooth face is its own patch with its own
//! chart (a cylinder is its side plus two disc caps; a box is six rectangles; a plate
//! with a hole is two holed faces, the hole wall and four sides). Edges between
//! patches are where one chart's domain ends; a contact crossing an edge is moved to
//! the neighbouring patch by the caller (see [`Shape::closest_patch`]).
//!
//! Colliders (parry3d-f64 0.31 uses glam types; poses are converted by hand):
//! sphere → ball; fingertip → ball of the same radius (the back half of the
//! hemisphere lies inside the finger link); cylinder, cone, cuboid → parry's
//! primitives rotated from parry's y-axis to dexl's z-axis; plane → half-space;
//! ellipsoid → convex hull of 32 × 17 surface points (inscribed: distances err by at
//! most the chord sag, ≈ 0.5 % of the largest semi-axis); torus → triangle mesh of
//! 64 × 32 surface points (chords deviate by at most (R + r)(1 − cos(π/64)) ≈
//! 1.2·10⁻³ (R + r) around the axis and r(1 − cos(π/32)) ≈ 4.8·10⁻³ r around the
//! tube; on the inner, saddle-shaped side the mesh bulges slightly out of the
//! torus); plate with a hole →
//! compound of 64 convex prisms between a regular 64-gon inscribed in the hole and
//! the outer rectangle (the hole is made smaller by at most R(1 − cos(π/64)) ≈
//! 1.2·10⁻³ R — 7.5 µm for the 6.2 mm hole of peg-in-hole, under 4 % of its 0.2 mm
//! clearance — so reported peg–hole clearances are conservative); a chamfer cuts
//! each prism's inner top edge at 45°.

use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose as PPose, Rot3 as PRot, Vector as PVec};
use parry3d_f64::query::epa::EPA as Epa;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::Contact;
use parry3d_f64::shape::{HalfSpace, Shape as PShape, SharedShape, SupportMap};
use std::f64::consts::PI;

use super::surface::{Coords, GeometryError, Placed, Region, Surface};
use super::surfaces::{
    ConeSide, CylinderSide, Ellipsoid, Flat, Hemisphere, Sphere, SurfaceKind, Torus,
};
use crate::math::Pose;

/// Number of prisms around the hole of a plate. With a peg in the hole every prism's
/// inner edge lies within the peg's bounding box, so a physics world queries them
/// all each step: 128 prisms made the rapier peg-in-hole 0.23 s, 64 make it 0.14 s,
/// for a wall that departs from the circle by 1.2·10⁻³ R instead of 3·10⁻⁴ R.
pub const HOLE_SEGMENTS: usize = 64;

/// The solids dexl knows, with their dimensions (m). Each is centred at its origin
/// with its axis along z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// Ball of radius R.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Fingertip: hemisphere of radius R, tip at (0, 0, R).
    Fingertip {
        /// Radius (m).
        radius: f64,
    },
    /// Cylinder of radius R, z ∈ [−h, h].
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half-height h (m).
        half_height: f64,
    },
    /// Box with half-extents.
    Cuboid {
        /// Half-extents (m).
        half: Vector3<f64>,
    },
    /// The half-space z ≤ 0 (a table).
    HalfSpace,
    /// Ellipsoid with semi-axes a, b, c.
    Ellipsoid {
        /// Semi-axis along x (m).
        a: f64,
        /// Semi-axis along y (m).
        b: f64,
        /// Semi-axis along z (m).
        c: f64,
    },
    /// Cone: base disc of radius R at z = −H/2, apex at z = +H/2.
    Cone {
        /// Base radius (m).
        radius: f64,
        /// Height H (m).
        height: f64,
    },
    /// Torus about z: centre circle radius R, tube radius r.
    Torus {
        /// Centre-circle radius (m).
        major: f64,
        /// Tube radius (m).
        minor: f64,
    },
    /// Plate |x| ≤ hx, |y| ≤ hy, |z| ≤ t with a through hole of radius R about z.
    PlateWithHole {
        /// Half-width in x (m).
        half_x: f64,
        /// Half-width in y (m).
        half_y: f64,
        /// Half-thickness t (m).
        half_thickness: f64,
        /// Hole radius (m).
        hole_radius: f64,
        /// Width (= depth) of a 45° chamfer at the rim of the hole in the top face
        /// z = t (m); 0 for a sharp rim.
        chamfer: f64,
    },
}

impl Solid {
    /// A short name for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Fingertip { .. } => "fingertip",
            Self::Cylinder { .. } => "cylinder",
            Self::Cuboid { .. } => "box",
            Self::HalfSpace => "plane",
            Self::Ellipsoid { .. } => "ellipsoid",
            Self::Cone { .. } => "cone",
            Self::Torus { .. } => "torus",
            Self::PlateWithHole { .. } => "plate_with_hole",
        }
    }
}

/// One smooth face of a solid, placed in the solid's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    /// Face name ("side", "top", "+x", …).
    pub name: &'static str,
    /// The chart in solid coordinates.
    pub surface: Placed<SurfaceKind>,
}

/// A solid: its patches for contact kinematics and its collider for distances.
#[derive(Clone)]
pub struct Shape {
    solid: Solid,
    patches: Vec<Patch>,
    collider: SharedShape,
    /// `solid_from_collider` (parry's primitives have their axis along y).
    collider_offset: Pose,
}

impl std::fmt::Debug for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shape")
            .field("solid", &self.solid)
            .field("patches", &self.patches)
            .finish_non_exhaustive()
    }
}

fn pos(shape: &'static str, parameter: &'static str, v: f64) -> Result<f64, GeometryError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(GeometryError::BadParameter {
            shape,
            parameter,
            value: v,
        })
    }
}

fn at(t: Vector3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(t), UnitQuaternion::identity())
}

/// Pose with rotation columns (x_axis, y_axis, x_axis × y_axis) and origin `t`.
fn axes(t: Vector3<f64>, x: Vector3<f64>, y: Vector3<f64>) -> Pose {
    let r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, x.cross(&y)]));
    Pose::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The flip that turns a +z face into a −z face: rotation by π about x.
fn flipped(t: Vector3<f64>) -> Pose {
    axes(t, Vector3::x(), -Vector3::y())
}

fn patch(name: &'static str, pose: Pose, surface: SurfaceKind) -> Patch {
    Patch {
        name,
        surface: Placed::new(pose, surface),
    }
}

/// nalgebra pose → parry (glam) pose.
pub fn to_parry(p: &Pose) -> PPose {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    PPose::from_parts(
        PVec::new(t.x, t.y, t.z),
        PRot::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

fn pv(v: Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

/// Rotation taking parry's y-axis primitives to dexl's z-axis (+90° about x).
fn y_to_z() -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI / 2.0),
    )
}

fn hull(shape: &'static str, pts: &[PVec]) -> Result<SharedShape, GeometryError> {
    SharedShape::convex_hull(pts).ok_or(GeometryError::BadParameter {
        shape,
        parameter: "convex hull",
        value: pts.len() as f64,
    })
}

fn box_faces(h: Vector3<f64>) -> Result<Vec<Patch>, GeometryError> {
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    let f = |a: f64, b: f64| Flat::rectangle(a, b).map(SurfaceKind::Flat);
    Ok(vec![
        patch("+x", axes(x * h.x, y, z), f(h.y, h.z)?),
        patch("-x", axes(-x * h.x, z, y), f(h.z, h.y)?),
        patch("+y", axes(y * h.y, z, x), f(h.z, h.x)?),
        patch("-y", axes(-y * h.y, x, z), f(h.x, h.z)?),
        patch("+z", axes(z * h.z, x, y), f(h.x, h.y)?),
        patch("-z", axes(-z * h.z, y, x), f(h.y, h.x)?),
    ])
}

impl Shape {
    /// Builds the patches and collider of a solid; fails on non-positive dimensions.
    pub fn new(solid: Solid) -> Result<Self, GeometryError> {
        let id = Pose::identity();
        let (patches, collider, offset) = match solid {
            Solid::Sphere { radius } => (
                vec![patch(
                    "surface",
                    id,
                    SurfaceKind::Sphere(Sphere::new(radius)?),
                )],
                SharedShape::ball(radius),
                id,
            ),
            Solid::Fingertip { radius } => (
                vec![patch(
                    "tip",
                    id,
                    SurfaceKind::Hemisphere(Hemisphere::new(radius)?),
                )],
                SharedShape::ball(radius),
                id,
            ),
            Solid::Cylinder {
                radius,
                half_height,
            } => {
                let side = CylinderSide::new(radius, half_height, false)?;
                let cap = SurfaceKind::Flat(Flat::disc(radius)?);
                (
                    vec![
                        patch("side", id, SurfaceKind::CylinderSide(side)),
                        patch("top", at(Vector3::z() * half_height), cap),
                        patch("bottom", flipped(-Vector3::z() * half_height), cap),
                    ],
                    SharedShape::cylinder(half_height, radius),
                    y_to_z(),
                )
            }
            Solid::Cuboid { half } => {
                pos("box", "half.x", half.x)?;
                pos("box", "half.y", half.y)?;
                pos("box", "half.z", half.z)?;
                (
                    box_faces(half)?,
                    SharedShape::cuboid(half.x, half.y, half.z),
                    id,
                )
            }
            Solid::HalfSpace => (
                vec![patch("top", id, SurfaceKind::Flat(Flat::plane()))],
                SharedShape::halfspace(PVec::new(0.0, 0.0, 1.0)),
                id,
            ),
            Solid::Ellipsoid { a, b, c } => {
                let e = Ellipsoid::new(a, b, c)?;
                let mut pts = Vec::with_capacity(32 * 17);
                for i in 0..32 {
                    for j in 0..17 {
                        let u = -PI + 2.0 * PI * i as f64 / 32.0;
                        let v = -PI / 2.0 + PI * j as f64 / 16.0;
                        pts.push(pv(e.point(&Coords::new(u, v))));
                    }
                }
                (
                    vec![patch("surface", id, SurfaceKind::Ellipsoid(e))],
                    hull("ellipsoid", &pts)?,
                    id,
                )
            }
            Solid::Cone { radius, height } => {
                pos("cone", "radius", radius)?;
                pos("cone", "height", height)?;
                let side = ConeSide::new(radius.atan2(height), radius.hypot(height))?;
                (
                    vec![
                        patch(
                            "side",
                            at(Vector3::z() * (height / 2.0)),
                            SurfaceKind::ConeSide(side),
                        ),
                        patch(
                            "base",
                            flipped(-Vector3::z() * (height / 2.0)),
                            SurfaceKind::Flat(Flat::disc(radius)?),
                        ),
                    ],
                    SharedShape::cone(height / 2.0, radius),
                    y_to_z(),
                )
            }
            Solid::Torus { major, minor } => {
                let t = Torus::new(major, minor)?;
                let (nu, nv) = (64usize, 32usize);
                let mut vtx = Vec::with_capacity(nu * nv);
                let mut idx = Vec::with_capacity(2 * nu * nv);
                for i in 0..nu {
                    for j in 0..nv {
                        let u = 2.0 * PI * i as f64 / nu as f64;
                        let v = 2.0 * PI * j as f64 / nv as f64;
                        vtx.push(pv(t.point(&Coords::new(u, v))));
                        let k = |a: usize, b: usize| ((a % nu) * nv + (b % nv)) as u32;
                        idx.push([k(i, j), k(i + 1, j), k(i + 1, j + 1)]);
                        idx.push([k(i, j), k(i + 1, j + 1), k(i, j + 1)]);
                    }
                }
                let mesh =
                    SharedShape::trimesh(vtx, idx).map_err(|_| GeometryError::BadParameter {
                        shape: "torus",
                        parameter: "mesh",
                        value: (nu * nv) as f64,
                    })?;
                (vec![patch("surface", id, SurfaceKind::Torus(t))], mesh, id)
            }
            Solid::PlateWithHole {
                half_x,
                half_y,
                half_thickness,
                hole_radius,
                chamfer,
            } => {
                let s = "plate_with_hole";
                pos(s, "half_x", half_x)?;
                pos(s, "half_y", half_y)?;
                pos(s, "half_thickness", half_thickness)?;
                pos(s, "hole_radius", hole_radius)?;
                if !(chamfer >= 0.0 && chamfer < 2.0 * half_thickness) {
                    return Err(GeometryError::BadParameter {
                        shape: s,
                        parameter: "chamfer (must be in [0, thickness))",
                        value: chamfer,
                    });
                }
                if hole_radius + chamfer >= half_x.min(half_y) {
                    return Err(GeometryError::BadParameter {
                        shape: s,
                        parameter: "hole_radius (must be < half widths)",
                        value: hole_radius,
                    });
                }
                let face = |hole| {
                    SurfaceKind::Flat(Flat {
                        region: Region::RectWithHole {
                            hu: half_x,
                            hv: half_y,
                            hole,
                        },
                    })
                };
                let z = Vector3::z() * half_thickness;
                // The chamfer (a cone, no patch of its own) shortens the wall at the top.
                let mut patches = vec![
                    patch("top", at(z), face(hole_radius + chamfer)),
                    patch("bottom", flipped(-z), face(hole_radius)),
                    patch(
                        "hole",
                        at(-Vector3::z() * (chamfer / 2.0)),
                        SurfaceKind::CylinderSide(CylinderSide::new(
                            hole_radius,
                            half_thickness - chamfer / 2.0,
                            true,
                        )?),
                    ),
                ];
                patches.extend(
                    box_faces(Vector3::new(half_x, half_y, half_thickness))?
                        .into_iter()
                        .take(4),
                );
                (
                    patches,
                    plate_collider(half_x, half_y, half_thickness, hole_radius, chamfer)?,
                    id,
                )
            }
        };
        Ok(Self {
            solid,
            patches,
            collider,
            collider_offset: offset,
        })
    }

    /// The solid this shape describes.
    pub fn solid(&self) -> &Solid {
        &self.solid
    }

    /// Its smooth faces.
    pub fn patches(&self) -> &[Patch] {
        &self.patches
    }

    /// Its parry collider and `solid_from_collider`.
    pub fn collider(&self) -> (&SharedShape, &Pose) {
        (&self.collider, &self.collider_offset)
    }

    /// The patch whose closest point to `p` (solid coordinates) is nearest, among
    /// the patches whose inverse chart lands inside their domain (tolerance `tol`
    /// in chart units): (patch index, coordinates, distance).
    pub fn closest_patch(&self, p: &Vector3<f64>, tol: f64) -> Option<(usize, Coords, f64)> {
        let mut best: Option<(usize, Coords, f64)> = None;
        for (i, pa) in self.patches.iter().enumerate() {
            let Ok(eta) = pa.surface.coordinates(p) else {
                continue;
            };
            if pa.surface.check(&eta, tol).is_err() {
                continue;
            }
            let d = (pa.surface.point(&eta) - p).norm();
            if best.is_none_or(|b| d < b.2) {
                best = Some((i, eta, d));
            }
        }
        best
    }
}

/// Plate collider: prisms between the inscribed hole polygon and the outer rectangle.
fn plate_collider(
    hx: f64,
    hy: f64,
    t: f64,
    r: f64,
    chamfer: f64,
) -> Result<SharedShape, GeometryError> {
    // Point where the ray at angle θ leaves the rectangle.
    let outer = |th: f64| {
        let (s, c) = th.sin_cos();
        let k = (hx / c.abs().max(1e-300)).min(hy / s.abs().max(1e-300));
        (k * c, k * s)
    };
    let corners = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)];
    let mut parts = Vec::with_capacity(HOLE_SEGMENTS);
    for k in 0..HOLE_SEGMENTS {
        let a0 = 2.0 * PI * k as f64 / HOLE_SEGMENTS as f64;
        let a1 = 2.0 * PI * (k + 1) as f64 / HOLE_SEGMENTS as f64;
        let mut ring = vec![
            (r * a0.cos(), r * a0.sin()),
            (r * a1.cos(), r * a1.sin()),
            outer(a0),
            outer(a1),
        ];
        for &(cx, cy) in &corners {
            let ac = cy.atan2(cx).rem_euclid(2.0 * PI);
            if ac > a0 && ac < a1 {
                ring.push((cx, cy));
            }
        }
        let mut pts: Vec<PVec> = ring
            .iter()
            .flat_map(|&(x, y)| [PVec::new(x, y, -t), PVec::new(x, y, t)])
            .collect();
        if chamfer > 0.0 {
            // The inner edge at the top: down the chamfer to the wall.
            let rc = r + chamfer;
            pts[1].z = t - chamfer;
            pts[3].z = t - chamfer;
            pts.extend([
                PVec::new(rc * a0.cos(), rc * a0.sin(), t),
                PVec::new(rc * a1.cos(), rc * a1.sin(), t),
            ]);
        }
        parts.push((PPose::IDENTITY, hull("plate_with_hole", &pts)?));
    }
    Ok(SharedShape::compound(parts))
}

fn world_collider_pose(s: &Shape, pose: &Pose) -> PPose {
    to_parry(&(pose * s.collider_offset))
}

/// Distance between two solids at their poses (m); 0 when they touch or overlap.
///
/// Two boxes are measured by GJK like every other pair of convex solids:
/// parry3d-f64 0.31's own box–box distance (separating axes, then two
/// projections) takes an edge–edge axis that ties a face axis for the closest
/// features, and then measures from the edges' closest points: a box turned
/// about the normal of the box below it reads millimetres too far.
pub fn distance(a: &Shape, pose_a: &Pose, b: &Shape, pose_b: &Pose) -> Result<f64, GeometryError> {
    guarded(a, b, || distance_unguarded(a, pose_a, b, pose_b))
}

/// Runs a collision query, turning a panic inside parry (its EPA panicked for
/// solids of absurd size) into [`GeometryError::QueryFailed`]: a failed geometry
/// query is a coded error of the run, never a crash.
fn guarded<T>(
    a: &Shape,
    b: &Shape,
    query: impl FnOnce() -> Result<T, GeometryError>,
) -> Result<T, GeometryError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(query)).unwrap_or(Err(
        GeometryError::QueryFailed {
            a: a.solid.name(),
            b: b.solid.name(),
        },
    ))
}

fn distance_unguarded(
    a: &Shape,
    pose_a: &Pose,
    b: &Shape,
    pose_b: &Pose,
) -> Result<f64, GeometryError> {
    let (pa, pb) = (
        world_collider_pose(a, pose_a),
        world_collider_pose(b, pose_b),
    );
    if let (Some(ca), Some(cb)) = (a.collider.as_cuboid(), b.collider.as_cuboid()) {
        let d =
            parry3d_f64::query::details::distance_support_map_support_map(&pa.inv_mul(&pb), ca, cb);
        return Ok(d.max(0.0));
    }
    parry3d_f64::query::distance(&pa, a.collider.as_ref(), &pb, b.collider.as_ref())
        .map(|d| d.distance)
        .map_err(|_| GeometryError::UnsupportedQuery {
            a: a.solid.name(),
            b: b.solid.name(),
        })
}

/// The contact of two solids at their poses, world coordinates, or `None` when
/// they are further apart than `prediction` (m): parry's contact with `a` as its
/// first shape (`normal1` points out of `a` towards `b`, `dist` < 0 while they
/// overlap).
///
/// A pair with one half-space is answered here in closed form, in either order:
/// the signed height of the other collider's lowest point along the plane's
/// normal is the distance. parry3d-f64 0.31 gets that pair wrong: its
/// support-map/half-space contact passes the relative pose on without inverting
/// it (its distance query does invert it), and a compound or mesh reaches that
/// function part by part whichever order it is given in.
pub fn contact(
    a: &Shape,
    pose_a: &Pose,
    b: &Shape,
    pose_b: &Pose,
    prediction: f64,
) -> Result<Option<Contact>, GeometryError> {
    guarded(a, b, || contact_unguarded(a, pose_a, b, pose_b, prediction))
}

fn contact_unguarded(
    a: &Shape,
    pose_a: &Pose,
    b: &Shape,
    pose_b: &Pose,
    prediction: f64,
) -> Result<Option<Contact>, GeometryError> {
    let (pa, pb) = (
        world_collider_pose(a, pose_a),
        world_collider_pose(b, pose_b),
    );
    let unsupported = || GeometryError::UnsupportedQuery {
        a: a.solid.name(),
        b: b.solid.name(),
    };
    match (a.collider.as_halfspace(), b.collider.as_halfspace()) {
        (None, Some(h)) => halfspace_contact(&pb, h, &pa, a.collider.as_ref(), prediction)
            .map(|c| c.map(Contact::flipped))
            .ok_or_else(unsupported),
        (Some(h), None) => {
            halfspace_contact(&pa, h, &pb, b.collider.as_ref(), prediction).ok_or_else(unsupported)
        }
        _ => match support_maps(a.collider.as_ref(), b.collider.as_ref()) {
            Some((sa, sb)) => Ok(support_maps_contact(&pa, sa, &pb, sb, prediction)),
            None => parry3d_f64::query::contact(
                &pa,
                a.collider.as_ref(),
                &pb,
                b.collider.as_ref(),
                prediction,
            )
            .map_err(|_| unsupported()),
        },
    }
}

/// The two colliders as support maps, where parry's dispatcher would take them
/// as such (it gives balls their own contact functions first).
fn support_maps<'a>(
    a: &'a dyn PShape,
    b: &'a dyn PShape,
) -> Option<(&'a dyn SupportMap, &'a dyn SupportMap)> {
    if a.as_ball().is_some() || b.as_ball().is_some() {
        return None;
    }
    Some((a.as_support_map()?, b.as_support_map()?))
}

thread_local! {
    /// The expanding-polytope workspace of [`support_maps_contact`], kept so that
    /// a penetrating contact (a peg pressed into the table) allocates nothing:
    /// parry's own contact query builds a new one each call.
    static EPA_WORKSPACE: std::cell::RefCell<Epa> = std::cell::RefCell::new(grown_epa());
}

/// Makes this thread's contact-query workspace now (its polytope buffers grown),
/// so that the first penetrating contact of a run does not: a world calls it when
/// it is built.
pub fn prepare_contact_queries() {
    EPA_WORKSPACE.with(|_| ());
}

/// A polytope workspace whose buffers have grown on one deep query, two balls
/// overlapping by half their radius: a curved pair, which takes the polytope to
/// many more faces than the flat-sided colliders of a task do, so that these
/// never grow it again.
fn grown_epa() -> Epa {
    let mut epa = Epa::new();
    let ball = parry3d_f64::shape::Ball::new(1.0);
    let pos12 = PPose::from_parts(PVec::new(1.5, 0.2, 0.1), PRot::IDENTITY);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pos12, &ball, &ball, PVec::X));
    if gjk::closest_points(&pos12, &ball, &ball, 0.0, true, &mut simplex) == GJKResult::Intersection
    {
        let _ = epa.closest_points(&pos12, &ball, &ball, &simplex);
    }
    epa
}

/// The contact of two support-mapped colliders, world coordinates, as parry's
/// contact query computes it (GJK from the direction between the poses; the
/// expanding polytope when they overlap), with a kept polytope workspace.
fn support_maps_contact(
    pa: &PPose,
    a: &dyn SupportMap,
    pb: &PPose,
    b: &dyn SupportMap,
    prediction: f64,
) -> Option<Contact> {
    let pos12 = pa.inv_mul(pb);
    let dir = pos12.translation.try_normalize().unwrap_or(PVec::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pos12, a, b, dir));
    let closest = match gjk::closest_points(&pos12, a, b, prediction, true, &mut simplex) {
        GJKResult::Intersection => {
            EPA_WORKSPACE.with_borrow_mut(|epa| epa.closest_points(&pos12, a, b, &simplex))
        }
        GJKResult::ClosestPoints(p1, p2, n) => Some((p1, p2, n)),
        GJKResult::NoIntersection(_) | GJKResult::Proximity(_) => None,
    };
    let (p1, p2_1, n1) = closest?;
    let dist = (p2_1 - p1).dot(n1);
    let p2 = pos12.inverse_transform_point(p2_1);
    let n2 = pos12.rotation.inverse() * -n1;
    let mut c = Contact::new(p1, p2, n1, n2, dist);
    c.transform_by_mut(pa, pb);
    Some(c)
}

/// The contact of a half-space at `ph` (first shape) with the collider `other` at
/// `po`, world coordinates: the distance is the signed height above the plane of
/// `other`'s point furthest along the inward normal. `None` for a collider
/// without such a point (another half-space).
fn halfspace_contact(
    ph: &PPose,
    h: &HalfSpace,
    po: &PPose,
    other: &dyn PShape,
    prediction: f64,
) -> Option<Option<Contact>> {
    let n = ph.rotation * h.normal;
    let deepest = extreme_point(other, po, -n)?;
    let dist = n.dot(deepest - ph.translation);
    Some((dist <= prediction).then(|| Contact::new(deepest - n * dist, deepest, n, -n, dist)))
}

/// The point of a collider at `pose` furthest along the unit vector `dir`, world
/// coordinates: its support point, the furthest of a compound's parts' or of a
/// mesh's vertices; `None` for a collider that has none (a half-space).
fn extreme_point(shape: &dyn PShape, pose: &PPose, dir: PVec) -> Option<PVec> {
    let furthest =
        |pts: &mut dyn Iterator<Item = PVec>| pts.max_by(|p, q| p.dot(dir).total_cmp(&q.dot(dir)));
    if let Some(s) = shape.as_support_map() {
        Some(s.support_point_toward(pose, dir))
    } else if let Some(c) = shape.as_compound() {
        furthest(
            &mut c
                .shapes()
                .iter()
                .filter_map(|(p, part)| extreme_point(part.as_ref(), &(*pose * *p), dir)),
        )
    } else if let Some(m) = shape.as_trimesh() {
        furthest(&mut m.vertices().iter().map(|v| *pose * *v))
    } else {
        None
    }
}

/// Penetration depth of two solids (m): how far they overlap, 0 when separate.
pub fn penetration_depth(
    a: &Shape,
    pose_a: &Pose,
    b: &Shape,
    pose_b: &Pose,
) -> Result<f64, GeometryError> {
    let c = contact(a, pose_a, b, pose_b, 0.0)?;
    Ok(c.map_or(0.0, |c| (-c.dist).max(0.0)))
}
