//! The analytic surface patches of dexl's solids (Montana §3, the Karlsruhe paper §3.3): sphere,
//! fingertip hemisphere, cylinder side, flat patches (plane, box faces, caps, plate
//! faces), ellipsoid, cone side and torus, each a chart c(η) with closed-form first
//! and second derivatives; `SurfaceKind` holds any of them.
//!
//! Every chart is oriented so that n = c_u × c_v / |c_u × c_v| is the outward normal
//! of the solid. Charts, domains and singular points:
//!
//! | patch | c(u, v) | domain | singular |
//! | --- | --- | --- | --- |
//! | sphere R | R(cos u cos v, sin u cos v, sin v) | u ∈ [−π, π) periodic, v ∈ (−π/2, π/2) | poles v = ±π/2 |
//! | hemisphere R (tip +z) | R(sin u cos v, sin v, cos u cos v) | u, v ∈ (−π/2, π/2) | (0, ±R, 0) on the rim |
//! | cylinder side R, h | (R cos u, R sin u, ±v) | u periodic, v ∈ [−h, h] | none (axis points have no projection) |
//! | flat | (u, v, 0), n = +z | rectangle, disc, plate-with-hole, or plane | none |
//! | ellipsoid a, b, c | (a cos u cos v, b sin u cos v, c sin v) | as sphere | poles v = ±π/2 |
//! | cone side α, L (apex 0, axis −z) | u (sin α cos v, sin α sin v, −cos α) | u ∈ (0, L], v periodic | apex u = 0 |
//! | torus R, r | ((R + r cos v) cos u, (R + r cos v) sin u, r sin v) | u, v periodic | none (R > r) |
//!
//! The ellipsoid chart is not orthogonal away from its principal sections; its
//! metric M is then upper triangular (see `surface.rs`).

use nalgebra::{Vector2, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

use super::surface::{
    closest_by_newton, ChartDerivatives, ChartDomain, Coords, GeometryError, LocalGeometry, Region,
    Surface,
};
use nalgebra::{Matrix2, Matrix3, RowVector2};

/// A singular-chart error where |c_u| = R cos v vanishes.
fn pole(surface: &'static str, e: &Coords, area: f64) -> GeometryError {
    GeometryError::Singular {
        surface,
        eta: [e.x, e.y],
        area,
    }
}

/// Closed-form geometry of a latitude–longitude sphere chart: M = diag(R cos v, R),
/// K = I/R, T = (tan v / R, 0).
fn round_geometry(
    name: &'static str,
    r: f64,
    e: &Coords,
    point: Vector3<f64>,
    [x, y]: [Vector3<f64>; 2],
    (sv, cv): (f64, f64),
) -> Result<LocalGeometry, GeometryError> {
    let lu = r * cv;
    if lu.is_nan() || lu <= 1e-12 * r {
        return Err(pole(name, e, lu * r));
    }
    Ok(LocalGeometry {
        point,
        frame: Matrix3::from_columns(&[x, y, point / r]),
        metric: Matrix2::new(lu, 0.0, 0.0, r),
        curvature: Matrix2::identity() / r,
        torsion: RowVector2::new(sv / lu, 0.0),
    })
}

fn v3(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn positive(
    shape: &'static str,
    parameter: &'static str,
    value: f64,
) -> Result<f64, GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GeometryError::BadParameter {
            shape,
            parameter,
            value,
        })
    }
}

fn no_projection(surface: &'static str) -> GeometryError {
    GeometryError::NoClosestPoint {
        surface,
        residual: f64::INFINITY,
    }
}

const TINY: f64 = 1e-300;

/// Sphere of radius R about the origin, latitude–longitude chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Radius R (m).
    pub radius: f64,
}

impl Sphere {
    /// A sphere of radius `radius` > 0.
    pub fn new(radius: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            radius: positive("sphere", "radius", radius)?,
        })
    }
}

impl Surface for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        self.radius * v3(cu * cv, su * cv, sv)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let r = self.radius;
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        ChartDerivatives {
            c: r * v3(cu * cv, su * cv, sv),
            cu: r * v3(-su * cv, cu * cv, 0.0),
            cv: r * v3(-cu * sv, -su * sv, cv),
            cuu: r * v3(-cu * cv, -su * cv, 0.0),
            cuv: r * v3(su * sv, -cu * sv, 0.0),
            cvv: r * v3(-cu * cv, -su * cv, -sv),
        }
    }
    fn geometry(&self, e: &Coords) -> Result<LocalGeometry, GeometryError> {
        let r = self.radius;
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        round_geometry(
            self.name(),
            r,
            e,
            r * v3(cu * cv, su * cv, sv),
            [v3(-su, cu, 0.0), v3(-cu * sv, -su * sv, cv)],
            (sv, cv),
        )
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (-PI, PI),
                v: (-FRAC_PI_2, FRAC_PI_2),
            },
            u_period: Some(2.0 * PI),
            v_period: None,
            singular: "poles v = ±π/2",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        if p.norm() < TINY {
            return Err(no_projection(self.name()));
        }
        Ok(self
            .domain()
            .wrap(&Vector2::new(p.y.atan2(p.x), p.z.atan2(p.x.hypot(p.y)))))
    }
}

/// The fingertip hemisphere: radius R about the origin, tip at (0, 0, R), the
/// surface z ≥ 0. Its chart puts the poles on the rim, so the whole tip is regular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hemisphere {
    /// Radius R (m).
    pub radius: f64,
}

impl Hemisphere {
    /// A fingertip hemisphere of radius `radius` > 0.
    pub fn new(radius: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            radius: positive("fingertip", "radius", radius)?,
        })
    }
}

impl Surface for Hemisphere {
    fn name(&self) -> &'static str {
        "fingertip hemisphere"
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        self.radius * v3(su * cv, sv, cu * cv)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let r = self.radius;
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        ChartDerivatives {
            c: r * v3(su * cv, sv, cu * cv),
            cu: r * v3(cu * cv, 0.0, -su * cv),
            cv: r * v3(-su * sv, cv, -cu * sv),
            cuu: r * v3(-su * cv, 0.0, -cu * cv),
            cuv: r * v3(-cu * sv, 0.0, su * sv),
            cvv: r * v3(-su * cv, -sv, -cu * cv),
        }
    }
    fn geometry(&self, e: &Coords) -> Result<LocalGeometry, GeometryError> {
        let r = self.radius;
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        round_geometry(
            self.name(),
            r,
            e,
            r * v3(su * cv, sv, cu * cv),
            [v3(cu, 0.0, -su), v3(-su * sv, cv, -cu * sv)],
            (sv, cv),
        )
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (-FRAC_PI_2, FRAC_PI_2),
                v: (-FRAC_PI_2, FRAC_PI_2),
            },
            u_period: None,
            v_period: None,
            singular: "rim points (0, ±R, 0), v = ±π/2",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        if p.norm() < TINY {
            return Err(no_projection(self.name()));
        }
        Ok(Vector2::new(p.x.atan2(p.z), p.y.atan2(p.x.hypot(p.z))))
    }
}

/// Side of a cylinder of radius R about the z-axis, z ∈ [−h, h]. With `inward`
/// the normal points to the axis (the wall of a hole).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderSide {
    /// Radius R (m).
    pub radius: f64,
    /// Half-height h (m).
    pub half_height: f64,
    /// Normal towards the axis (hole wall) instead of away from it.
    pub inward: bool,
}

impl CylinderSide {
    /// A cylinder side of radius R > 0 and half-height h > 0.
    pub fn new(radius: f64, half_height: f64, inward: bool) -> Result<Self, GeometryError> {
        Ok(Self {
            radius: positive("cylinder", "radius", radius)?,
            half_height: positive("cylinder", "half_height", half_height)?,
            inward,
        })
    }
    fn s(&self) -> f64 {
        if self.inward {
            -1.0
        } else {
            1.0
        }
    }
}

impl Surface for CylinderSide {
    fn name(&self) -> &'static str {
        if self.inward {
            "hole wall"
        } else {
            "cylinder side"
        }
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (su, cu) = e.x.sin_cos();
        v3(self.radius * cu, self.radius * su, self.s() * e.y)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let r = self.radius;
        let (su, cu) = e.x.sin_cos();
        ChartDerivatives {
            c: v3(r * cu, r * su, self.s() * e.y),
            cu: r * v3(-su, cu, 0.0),
            cv: v3(0.0, 0.0, self.s()),
            cuu: -r * v3(cu, su, 0.0),
            cuv: Vector3::zeros(),
            cvv: Vector3::zeros(),
        }
    }
    /// Closed form: M = diag(R, 1), K = diag(±1/R, 0), T = 0.
    fn geometry(&self, e: &Coords) -> Result<LocalGeometry, GeometryError> {
        let r = self.radius;
        let sg = self.s();
        let (su, cu) = e.x.sin_cos();
        Ok(LocalGeometry {
            point: v3(r * cu, r * su, sg * e.y),
            frame: Matrix3::from_columns(&[
                v3(-su, cu, 0.0),
                v3(0.0, 0.0, sg),
                v3(sg * cu, sg * su, 0.0),
            ]),
            metric: Matrix2::new(r, 0.0, 0.0, 1.0),
            curvature: Matrix2::new(sg / r, 0.0, 0.0, 0.0),
            torsion: RowVector2::zeros(),
        })
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (-PI, PI),
                v: (-self.half_height, self.half_height),
            },
            u_period: Some(2.0 * PI),
            v_period: None,
            singular: "none (points on the axis have no unique projection)",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        if p.x.hypot(p.y) < TINY {
            return Err(no_projection(self.name()));
        }
        Ok(Vector2::new(p.y.atan2(p.x), self.s() * p.z))
    }
}

/// A flat patch c(u, v) = (u, v, 0) with normal +z: a plane, a box face, a cap or a
/// plate face around a hole, depending on its region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flat {
    /// Where (u, v) may lie.
    pub region: Region,
}

impl Flat {
    /// The unbounded plane z = 0.
    pub fn plane() -> Self {
        Self {
            region: Region::Unbounded,
        }
    }
    /// A rectangle |u| ≤ hu, |v| ≤ hv (a box face).
    pub fn rectangle(hu: f64, hv: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            region: Region::Rect {
                u: (-positive("rectangle", "hu", hu)?, hu),
                v: (-positive("rectangle", "hv", hv)?, hv),
            },
        })
    }
    /// A disc of radius R (a cylinder or cone cap).
    pub fn disc(radius: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            region: Region::Disc {
                radius: positive("disc", "radius", radius)?,
            },
        })
    }
}

impl Surface for Flat {
    fn name(&self) -> &'static str {
        match self.region {
            Region::Unbounded => "plane",
            Region::Rect { .. } => "rectangle",
            Region::Disc { .. } => "disc",
            Region::RectWithHole { .. } => "plate face",
        }
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        v3(e.x, e.y, 0.0)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        ChartDerivatives {
            c: v3(e.x, e.y, 0.0),
            cu: Vector3::x(),
            cv: Vector3::y(),
            cuu: Vector3::zeros(),
            cuv: Vector3::zeros(),
            cvv: Vector3::zeros(),
        }
    }
    /// Closed form: identity frame, M = I, K = 0, T = 0.
    fn geometry(&self, e: &Coords) -> Result<LocalGeometry, GeometryError> {
        Ok(LocalGeometry {
            point: v3(e.x, e.y, 0.0),
            frame: Matrix3::identity(),
            metric: Matrix2::identity(),
            curvature: Matrix2::zeros(),
            torsion: RowVector2::zeros(),
        })
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: self.region,
            u_period: None,
            v_period: None,
            singular: "none",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        Ok(Vector2::new(p.x, p.y))
    }
}

/// Ellipsoid x²/a² + y²/b² + z²/c² = 1, latitude–longitude chart (not orthogonal
/// away from the principal sections; M is then upper triangular).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-axis a along x (m).
    pub a: f64,
    /// Semi-axis b along y (m).
    pub b: f64,
    /// Semi-axis c along z (m).
    pub c: f64,
}

impl Ellipsoid {
    /// An ellipsoid with semi-axes a, b, c > 0.
    pub fn new(a: f64, b: f64, c: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            a: positive("ellipsoid", "a", a)?,
            b: positive("ellipsoid", "b", b)?,
            c: positive("ellipsoid", "c", c)?,
        })
    }
}

impl Surface for Ellipsoid {
    fn name(&self) -> &'static str {
        "ellipsoid"
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        v3(self.a * cu * cv, self.b * su * cv, self.c * sv)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let (a, b, c) = (self.a, self.b, self.c);
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        ChartDerivatives {
            c: v3(a * cu * cv, b * su * cv, c * sv),
            cu: v3(-a * su * cv, b * cu * cv, 0.0),
            cv: v3(-a * cu * sv, -b * su * sv, c * cv),
            cuu: v3(-a * cu * cv, -b * su * cv, 0.0),
            cuv: v3(a * su * sv, -b * cu * sv, 0.0),
            cvv: v3(-a * cu * cv, -b * su * cv, -c * sv),
        }
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (-PI, PI),
                v: (-FRAC_PI_2, FRAC_PI_2),
            },
            u_period: Some(2.0 * PI),
            v_period: None,
            singular: "poles v = ±π/2",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        let (x, y, z) = (p.x / self.a, p.y / self.b, p.z / self.c);
        if x.hypot(y).hypot(z) < TINY {
            return Err(no_projection(self.name()));
        }
        let start = Vector2::new(y.atan2(x), z.atan2(x.hypot(y)));
        closest_by_newton(self, p, start)
    }
}

/// Side of a cone with its apex at the origin, axis −z, half-angle α, generators of
/// length L; u is the distance from the apex along a generator, v the azimuth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeSide {
    /// Half-angle α ∈ (0, π/2) (rad).
    pub half_angle: f64,
    /// Generator length L (m).
    pub length: f64,
}

impl ConeSide {
    /// A cone side with half-angle α ∈ (0, π/2) and generator length L > 0.
    pub fn new(half_angle: f64, length: f64) -> Result<Self, GeometryError> {
        if !(half_angle > 0.0 && half_angle < FRAC_PI_2) {
            return Err(GeometryError::BadParameter {
                shape: "cone",
                parameter: "half_angle",
                value: half_angle,
            });
        }
        Ok(Self {
            half_angle,
            length: positive("cone", "length", length)?,
        })
    }
}

impl Surface for ConeSide {
    fn name(&self) -> &'static str {
        "cone side"
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (sa, ca) = self.half_angle.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        e.x * v3(sa * cv, sa * sv, -ca)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let (sa, ca) = self.half_angle.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        let s = e.x;
        ChartDerivatives {
            c: s * v3(sa * cv, sa * sv, -ca),
            cu: v3(sa * cv, sa * sv, -ca),
            cv: s * v3(-sa * sv, sa * cv, 0.0),
            cuu: Vector3::zeros(),
            cuv: v3(-sa * sv, sa * cv, 0.0),
            cvv: -s * sa * v3(cv, sv, 0.0),
        }
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (0.0, self.length),
                v: (-PI, PI),
            },
            u_period: None,
            v_period: Some(2.0 * PI),
            singular: "apex u = 0",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        let rho = p.x.hypot(p.y);
        if rho < TINY {
            return Err(no_projection(self.name()));
        }
        let (sa, ca) = self.half_angle.sin_cos();
        Ok(self
            .domain()
            .wrap(&Vector2::new(rho * sa - p.z * ca, p.y.atan2(p.x))))
    }
}

/// Torus about the z-axis: centre-circle radius R, tube radius r < R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// Centre-circle radius R (m).
    pub major: f64,
    /// Tube radius r (m), r < R.
    pub minor: f64,
}

impl Torus {
    /// A torus with 0 < r < R.
    pub fn new(major: f64, minor: f64) -> Result<Self, GeometryError> {
        let major = positive("torus", "major", major)?;
        let minor = positive("torus", "minor", minor)?;
        if minor >= major {
            return Err(GeometryError::BadParameter {
                shape: "torus",
                parameter: "minor (must be < major)",
                value: minor,
            });
        }
        Ok(Self { major, minor })
    }
}

impl Surface for Torus {
    fn name(&self) -> &'static str {
        "torus"
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        let w = self.major + self.minor * cv;
        v3(w * cu, w * su, self.minor * sv)
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        let r = self.minor;
        let (su, cu) = e.x.sin_cos();
        let (sv, cv) = e.y.sin_cos();
        let w = self.major + r * cv;
        ChartDerivatives {
            c: v3(w * cu, w * su, r * sv),
            cu: v3(-w * su, w * cu, 0.0),
            cv: r * v3(-sv * cu, -sv * su, cv),
            cuu: v3(-w * cu, -w * su, 0.0),
            cuv: r * v3(sv * su, -sv * cu, 0.0),
            cvv: r * v3(-cv * cu, -cv * su, -sv),
        }
    }
    fn domain(&self) -> ChartDomain {
        ChartDomain {
            region: Region::Rect {
                u: (-PI, PI),
                v: (-PI, PI),
            },
            u_period: Some(2.0 * PI),
            v_period: Some(2.0 * PI),
            singular: "none",
        }
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        let rho = p.x.hypot(p.y);
        if rho < TINY || (rho - self.major).hypot(p.z) < TINY {
            return Err(no_projection(self.name()));
        }
        Ok(Vector2::new(p.y.atan2(p.x), p.z.atan2(rho - self.major)))
    }
}

/// Any of dexl's surface patches (enum dispatch, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SurfaceKind {
    /// A sphere.
    Sphere(Sphere),
    /// A fingertip hemisphere.
    Hemisphere(Hemisphere),
    /// A cylinder side or hole wall.
    CylinderSide(CylinderSide),
    /// A flat patch.
    Flat(Flat),
    /// An ellipsoid.
    Ellipsoid(Ellipsoid),
    /// A cone side.
    ConeSide(ConeSide),
    /// A torus.
    Torus(Torus),
}

macro_rules! dispatch {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            SurfaceKind::Sphere($s) => $e,
            SurfaceKind::Hemisphere($s) => $e,
            SurfaceKind::CylinderSide($s) => $e,
            SurfaceKind::Flat($s) => $e,
            SurfaceKind::Ellipsoid($s) => $e,
            SurfaceKind::ConeSide($s) => $e,
            SurfaceKind::Torus($s) => $e,
        }
    };
}

impl Surface for SurfaceKind {
    fn name(&self) -> &'static str {
        dispatch!(self, s => s.name())
    }
    fn point(&self, e: &Coords) -> Vector3<f64> {
        dispatch!(self, s => s.point(e))
    }
    fn derivatives(&self, e: &Coords) -> ChartDerivatives {
        dispatch!(self, s => s.derivatives(e))
    }
    fn domain(&self) -> ChartDomain {
        dispatch!(self, s => s.domain())
    }
    fn geometry(&self, e: &Coords) -> Result<LocalGeometry, GeometryError> {
        dispatch!(self, s => s.geometry(e))
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        dispatch!(self, s => s.coordinates(p))
    }
}
