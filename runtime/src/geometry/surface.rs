//! The `Surface` trait: a coordinate chart c(u, v) of a smooth surface patch with
//! its Gauss frame (x, y, n), metric M, curvature form K and torsion form T
//! (Montana's contact geometry, Montana §3 Definition 2, and Montana 1988 [13]).
//!
//! Symbols kept from the paper: η = (u, v) the chart coordinates, c(η) the chart,
//! x = c_u/|c_u|, y = n × x, n the outward unit normal, M the metric, K the
//! curvature form, T the torsion form.
//!
//! Montana defines M, K, T for *orthogonal* charts (c_u ⊥ c_v):
//! M = diag(|c_u|, |c_v|), K = [x y]ᵀ [n_u/|c_u|, n_v/|c_v|], T = yᵀ [x_u/|c_u|, x_v/|c_v|].
//! This module uses the equivalent, chart-independent form
//! `[c_u c_v] = [x y] M`, `K = [x y]ᵀ [n_u n_v] M⁻¹`, `T = yᵀ [x_u x_v] M⁻¹`,
//! with y = n × x (Gram–Schmidt). For orthogonal charts M is diagonal and these are
//! exactly Montana's definitions; for the non-orthogonal standard chart of the
//! ellipsoid M is upper triangular and the contact equations keep their form
//! (see `docs/math/contact_kinematics.md`).

use nalgebra::{Matrix2, Matrix3, RowVector2, Vector2, Vector3};
use std::fmt;

use crate::math::{rem_euclid, Pose};

/// Chart coordinates η = (u, v) on a surface patch.
pub type Coords = Vector2<f64>;

/// The chart point and its first and second partial derivatives at η.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartDerivatives {
    /// c(η).
    pub c: Vector3<f64>,
    /// ∂c/∂u.
    pub cu: Vector3<f64>,
    /// ∂c/∂v.
    pub cv: Vector3<f64>,
    /// ∂²c/∂u².
    pub cuu: Vector3<f64>,
    /// ∂²c/∂u∂v.
    pub cuv: Vector3<f64>,
    /// ∂²c/∂v².
    pub cvv: Vector3<f64>,
}

impl ChartDerivatives {
    /// The same derivatives seen from another frame (`a_from_b` maps this patch's
    /// coordinates to the new ones).
    pub fn transform(&self, a_from_b: &Pose) -> Self {
        let r = a_from_b.rotation;
        Self {
            c: (a_from_b * nalgebra::Point3::from(self.c)).coords,
            cu: r * self.cu,
            cv: r * self.cv,
            cuu: r * self.cuu,
            cuv: r * self.cuv,
            cvv: r * self.cvv,
        }
    }
}

/// Montana's local geometry of a surface at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalGeometry {
    /// c(η), the surface point.
    pub point: Vector3<f64>,
    /// The Gauss frame as columns [x y n]: x = c_u/|c_u|, y = n × x, n outward.
    pub frame: Matrix3<f64>,
    /// Metric M with `[c_u c_v] = [x y] M` (diag(|c_u|, |c_v|) for orthogonal charts).
    pub metric: Matrix2<f64>,
    /// Curvature form K = [x y]ᵀ [n_u n_v] M⁻¹ (symmetric; I/R on a sphere).
    pub curvature: Matrix2<f64>,
    /// Torsion form T = yᵀ [x_u x_v] M⁻¹.
    pub torsion: RowVector2<f64>,
}

impl LocalGeometry {
    /// Tangent axis x.
    pub fn x(&self) -> Vector3<f64> {
        self.frame.column(0).into_owned()
    }
    /// Tangent axis y.
    pub fn y(&self) -> Vector3<f64> {
        self.frame.column(1).into_owned()
    }
    /// Outward unit normal n.
    pub fn normal(&self) -> Vector3<f64> {
        self.frame.column(2).into_owned()
    }
}

/// Errors of the surface charts.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GeometryError {
    /// The chart is singular at η (a pole or apex): |c_u × c_v| is `area` (m²).
    Singular {
        /// Surface name.
        surface: &'static str,
        /// Coordinates (u, v).
        eta: [f64; 2],
        /// |c_u × c_v| at η.
        area: f64,
    },
    /// η lies outside the chart's domain by `by` (in chart units).
    OutOfDomain {
        /// Surface name.
        surface: &'static str,
        /// Coordinates (u, v).
        eta: [f64; 2],
        /// How far outside.
        by: f64,
    },
    /// A shape parameter is not a positive finite length, or violates a relation.
    BadParameter {
        /// Shape name.
        shape: &'static str,
        /// Which parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// The inverse chart did not converge (point far from the surface or at a singularity).
    NoClosestPoint {
        /// Surface name.
        surface: &'static str,
        /// Remaining stationarity residual.
        residual: f64,
    },
    /// A distance query between these collider kinds is not supported by parry.
    UnsupportedQuery {
        /// First solid.
        a: &'static str,
        /// Second solid.
        b: &'static str,
    },
    /// The collision library failed (panicked) on a query between these solids,
    /// e.g. for sizes or distances far outside a physical range.
    QueryFailed {
        /// First solid.
        a: &'static str,
        /// Second solid.
        b: &'static str,
    },
}

impl fmt::Display for GeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Singular { surface, eta, area } => write!(
                f,
                "{surface} chart is singular at η = ({:.6}, {:.6}): |c_u × c_v| = {area:.3e}",
                eta[0], eta[1]
            ),
            Self::OutOfDomain { surface, eta, by } => write!(
                f,
                "η = ({:.6}, {:.6}) is outside the {surface} chart by {by:.3e}",
                eta[0], eta[1]
            ),
            Self::BadParameter {
                shape,
                parameter,
                value,
            } => write!(f, "{shape}: parameter {parameter} = {value} is not valid"),
            Self::NoClosestPoint { surface, residual } => write!(
                f,
                "closest point on {surface} did not converge (residual {residual:.3e})"
            ),
            Self::UnsupportedQuery { a, b } => {
                write!(f, "distance query {a} vs {b} is not supported")
            }
            Self::QueryFailed { a, b } => {
                write!(f, "the collision query {a} vs {b} failed")
            }
        }
    }
}

impl std::error::Error for GeometryError {}

/// The region of the (u, v) plane a chart is defined on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// u ∈ [u0, u1], v ∈ [v0, v1] (open at singular edges, see `ChartDomain::singular`).
    Rect {
        /// u range.
        u: (f64, f64),
        /// v range.
        v: (f64, f64),
    },
    /// u² + v² ≤ radius² (a cap in Cartesian coordinates).
    Disc {
        /// Radius (m).
        radius: f64,
    },
    /// |u| ≤ hu, |v| ≤ hv and u² + v² ≥ hole² (plate face around a hole).
    RectWithHole {
        /// Half-extent in u (m).
        hu: f64,
        /// Half-extent in v (m).
        hv: f64,
        /// Hole radius (m).
        hole: f64,
    },
    /// The whole plane.
    Unbounded,
}

/// The domain of a chart: its region, periodic coordinates, and where it is singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartDomain {
    /// Where (u, v) may lie.
    pub region: Region,
    /// Period of u (2π for azimuths), if periodic; u is then wrapped into the region.
    pub u_period: Option<f64>,
    /// Period of v, if periodic.
    pub v_period: Option<f64>,
    /// Where the chart degenerates (poles, apex), for messages and docs.
    pub singular: &'static str,
}

impl ChartDomain {
    /// Wraps periodic coordinates into the region (u ∈ [u0, u0 + period)).
    pub fn wrap(&self, eta: &Coords) -> Coords {
        let mut e = *eta;
        if let Region::Rect { u, v } = self.region {
            if let Some(p) = self.u_period {
                e.x = u.0 + rem_euclid(e.x - u.0, p);
            }
            if let Some(p) = self.v_period {
                e.y = v.0 + rem_euclid(e.y - v.0, p);
            }
        }
        e
    }

    /// How far η lies outside the region (0 inside), after wrapping: a periodic
    /// coordinate is never outside, and wrapping changes no other, so η is read
    /// as it is.
    pub fn excess(&self, eta: &Coords) -> f64 {
        let e = eta;
        let out = |x: f64, (a, b): (f64, f64)| (a - x).max(x - b).max(0.0);
        match self.region {
            Region::Rect { u, v } => {
                let du = if self.u_period.is_some() {
                    0.0
                } else {
                    out(e.x, u)
                };
                let dv = if self.v_period.is_some() {
                    0.0
                } else {
                    out(e.y, v)
                };
                du.max(dv)
            }
            Region::Disc { radius } => (e.norm() - radius).max(0.0),
            Region::RectWithHole { hu, hv, hole } => out(e.x, (-hu, hu))
                .max(out(e.y, (-hv, hv)))
                .max(hole - e.norm()),
            Region::Unbounded => 0.0,
        }
    }
}

/// A smooth surface patch given by a coordinate chart c(η), η = (u, v), in the
/// coordinates of the body it belongs to.
///
/// Implementors supply the chart and its derivatives in closed form, the domain and
/// the inverse chart; the Gauss frame, M, K and T follow by [`Surface::geometry`].
pub trait Surface: fmt::Debug + Send + Sync {
    /// A short name for messages ("sphere", "cylinder side", …).
    fn name(&self) -> &'static str;

    /// The chart c(η).
    fn point(&self, eta: &Coords) -> Vector3<f64>;

    /// c and its first and second partial derivatives at η, in closed form.
    fn derivatives(&self, eta: &Coords) -> ChartDerivatives;

    /// Where the chart is defined and where it is singular.
    fn domain(&self) -> ChartDomain;

    /// The inverse chart: coordinates of the surface point closest to `p` (for
    /// points on the surface, the exact preimage). Periodic coordinates are wrapped.
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError>;

    /// Montana's local geometry (point, Gauss frame, M, K, T) at η; fails at
    /// singular points of the chart. Does not check the domain region (contacts may
    /// be evaluated slightly past a patch edge); see [`Surface::check`].
    fn geometry(&self, eta: &Coords) -> Result<LocalGeometry, GeometryError> {
        local_geometry(self.name(), &self.derivatives(eta), eta)
    }

    /// Fails if η is outside the domain region by more than `tol`.
    fn check(&self, eta: &Coords, tol: f64) -> Result<(), GeometryError> {
        let by = self.domain().excess(eta);
        if by > tol {
            Err(GeometryError::OutOfDomain {
                surface: self.name(),
                eta: [eta.x, eta.y],
                by,
            })
        } else {
            Ok(())
        }
    }
}

/// Relative size below which |c_u × c_v| counts as singular.
const SINGULAR_AREA: f64 = 1e-12;

/// The Gauss frame, M, K and T from the chart derivatives (see the module doc).
pub fn local_geometry(
    name: &'static str,
    d: &ChartDerivatives,
    eta: &Coords,
) -> Result<LocalGeometry, GeometryError> {
    let lu = d.cu.norm();
    let big_n = d.cu.cross(&d.cv);
    let area = big_n.norm();
    let scale = (d.cu.norm_squared() + d.cv.norm_squared()).max(f64::MIN_POSITIVE);
    if area.is_nan() || area <= SINGULAR_AREA * scale || lu.is_nan() || lu <= 0.0 {
        return Err(GeometryError::Singular {
            surface: name,
            eta: [eta.x, eta.y],
            area,
        });
    }
    let x = d.cu / lu;
    let n = big_n / area;
    let y = n.cross(&x);
    // [c_u c_v] = [x y] M, M upper triangular.
    let metric = Matrix2::new(lu, x.dot(&d.cv), 0.0, y.dot(&d.cv));
    // M⁻¹ of the upper-triangular metric (m11, m22 > 0 since area > 0).
    let (m11, m12, m22) = (metric[(0, 0)], metric[(0, 1)], metric[(1, 1)]);
    let minv = Matrix2::new(1.0 / m11, -m12 / (m11 * m22), 0.0, 1.0 / m22);
    // n_u, n_v from N = c_u × c_v.
    let nu_raw = d.cuu.cross(&d.cv) + d.cu.cross(&d.cuv);
    let nv_raw = d.cuv.cross(&d.cv) + d.cu.cross(&d.cvv);
    let nu = (nu_raw - n * n.dot(&nu_raw)) / area;
    let nv = (nv_raw - n * n.dot(&nv_raw)) / area;
    // x_u, x_v from x = c_u / |c_u|.
    let xu = (d.cuu - x * x.dot(&d.cuu)) / lu;
    let xv = (d.cuv - x * x.dot(&d.cuv)) / lu;
    let dn = Matrix2::new(x.dot(&nu), x.dot(&nv), y.dot(&nu), y.dot(&nv));
    let mut curvature = dn * minv;
    // K is symmetric in exact arithmetic; remove rounding asymmetry.
    let off = 0.5 * (curvature[(0, 1)] + curvature[(1, 0)]);
    curvature[(0, 1)] = off;
    curvature[(1, 0)] = off;
    let torsion = RowVector2::new(y.dot(&xu), y.dot(&xv)) * minv;
    Ok(LocalGeometry {
        point: d.c,
        frame: Matrix3::from_columns(&[x, y, n]),
        metric,
        curvature,
        torsion,
    })
}

/// Generic inverse chart: Newton's method on the stationarity conditions
/// (c(η) − p)·c_u = (c(η) − p)·c_v = 0 from `start`, with the exact Hessian.
pub fn closest_by_newton<S: Surface + ?Sized>(
    s: &S,
    p: &Vector3<f64>,
    start: Coords,
) -> Result<Coords, GeometryError> {
    let dom = s.domain();
    let mut eta = start;
    let mut residual = f64::INFINITY;
    for _ in 0..50 {
        let d = s.derivatives(&eta);
        let r = d.c - p;
        let g = Vector2::new(r.dot(&d.cu), r.dot(&d.cv));
        let h = Matrix2::new(
            d.cu.dot(&d.cu) + r.dot(&d.cuu),
            d.cu.dot(&d.cv) + r.dot(&d.cuv),
            d.cu.dot(&d.cv) + r.dot(&d.cuv),
            d.cv.dot(&d.cv) + r.dot(&d.cvv),
        );
        let scale = d.cu.norm() * d.cv.norm();
        residual = g.norm() / scale.max(f64::MIN_POSITIVE);
        if residual < 1e-15 {
            return Ok(dom.wrap(&eta));
        }
        // Gauss–Newton fallback where the Hessian is not positive definite.
        let hm = if h.determinant() > 0.0 && h[(0, 0)] > 0.0 {
            h
        } else {
            Matrix2::new(
                d.cu.dot(&d.cu),
                d.cu.dot(&d.cv),
                d.cu.dot(&d.cv),
                d.cv.dot(&d.cv),
            )
        };
        let Some(step) = hm.try_inverse().map(|hi| hi * g) else {
            break;
        };
        eta -= step;
        if step.norm() < 1e-15 * (1.0 + eta.norm()) {
            return Ok(dom.wrap(&eta));
        }
    }
    if residual < 1e-10 {
        Ok(dom.wrap(&eta))
    } else {
        Err(GeometryError::NoClosestPoint {
            surface: s.name(),
            residual,
        })
    }
}

/// A surface placed in a body frame: `pose` maps the surface's own coordinates to
/// the body's (`body_from_surface`). The pose's rotation is converted to a matrix
/// once, when the surface is placed ([`Placed::new`]), not at every evaluation;
/// the identity pose leaves the surface in the body's coordinates, its geometry as
/// the surface gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed<S> {
    pose: Pose,
    /// `pose`'s rotation as a matrix; `None` for the identity pose.
    rotation: Option<Matrix3<f64>>,
    /// The surface in its own coordinates.
    pub surface: S,
}

impl<S> Placed<S> {
    /// `surface` placed at `body_from_surface`.
    pub fn new(body_from_surface: Pose, surface: S) -> Self {
        let rotation = (body_from_surface != Pose::identity())
            .then(|| body_from_surface.rotation.to_rotation_matrix().into_inner());
        Self {
            pose: body_from_surface,
            rotation,
            surface,
        }
    }

    /// `body_from_surface`.
    pub fn pose(&self) -> &Pose {
        &self.pose
    }
}

impl<S: Surface> Surface for Placed<S> {
    fn name(&self) -> &'static str {
        self.surface.name()
    }
    fn point(&self, eta: &Coords) -> Vector3<f64> {
        let p = self.surface.point(eta);
        match self.rotation {
            Some(_) => (self.pose * nalgebra::Point3::from(p)).coords,
            None => p,
        }
    }
    fn derivatives(&self, eta: &Coords) -> ChartDerivatives {
        let d = self.surface.derivatives(eta);
        match self.rotation {
            Some(_) => d.transform(&self.pose),
            None => d,
        }
    }
    fn domain(&self) -> ChartDomain {
        self.surface.domain()
    }
    fn geometry(&self, eta: &Coords) -> Result<LocalGeometry, GeometryError> {
        let Some(r) = &self.rotation else {
            return self.surface.geometry(eta);
        };
        let g = self.surface.geometry(eta)?;
        Ok(LocalGeometry {
            point: (self.pose * nalgebra::Point3::from(g.point)).coords,
            frame: r * g.frame,
            ..g
        })
    }
    fn coordinates(&self, p: &Vector3<f64>) -> Result<Coords, GeometryError> {
        match self.rotation {
            Some(_) => {
                let local = self
                    .pose
                    .inverse_transform_point(&nalgebra::Point3::from(*p));
                self.surface.coordinates(&local.coords)
            }
            None => self.surface.coordinates(p),
        }
    }
}
