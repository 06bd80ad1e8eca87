//! Geometry: analytic surfaces with Gauss frames, curvature K, torsion T and metric M
//! (Montana §3, Montana's contact geometry), grouped into solids with parry3d-f64
//! colliders for distance queries (the Karlsruhe paper §7).
//!
//! - [`Surface`]: a chart c(η), η = (u, v), with point, Gauss frame (x, y, n),
//!   metric M, curvature form K, torsion form T ([`LocalGeometry`]), domain and poles
//!   ([`ChartDomain`]), and the inverse chart ([`Surface::coordinates`]).
//! - Patches: [`Sphere`], [`Hemisphere`] (fingertip), [`CylinderSide`], [`Flat`]
//!   (plane, box faces, caps, plate faces), [`Ellipsoid`], [`ConeSide`], [`Torus`];
//!   [`SurfaceKind`] holds any of them, [`Placed`] puts one in a body frame.
//! - [`features`]: the vertices and edges of the solids, where no patch applies.
//! - [`Shape`]: a [`Solid`]'s patches and collider; [`distance`], [`contact`] and
//!   [`penetration_depth`] between two posed shapes.

pub mod body;
pub mod features;
mod shape;
mod surface;
mod surfaces;

#[cfg(test)]
mod tests;

pub use shape::{
    contact, distance, penetration_depth, prepare_contact_queries, to_parry, Patch, Shape, Solid,
    HOLE_SEGMENTS,
};
pub use surface::{
    closest_by_newton, local_geometry, ChartDerivatives, ChartDomain, Coords, GeometryError,
    LocalGeometry, Placed, Region, Surface,
};
pub use surfaces::{
    ConeSide, CylinderSide, Ellipsoid, Flat, Hemisphere, Sphere, SurfaceKind, Torus,
};
