//! The task force area of the Karlsruhe paper §5: a box of external wrenches (per-component
//! intervals of fx fy fz mx my mz), its task polytope EA = CH(ES) spanned by the 2^k
//! corner wrenches ES (k non-degenerate components; the paper's 2³ = 8 for the
//! peg-in-hole area, 2⁶ = 64 at most), and the grasp-force area HA = CH(HS): the
//! three-dimensional convex hull (parry3d) of the grasp forces found for the corners,
//! with its centre of gravity σ(HA) (the paper's "mean value" of the grasp forces).

use crate::math::Wrench;
use dexl_lang::run_error::RunCode;
use nalgebra::{Vector3, Vector6};
use std::fmt;

/// One component of a wrench `[f; m]`: the checked program's word for it.
pub use dexl_lang::vocab::WrenchComponent;

/// Errors in building a task force area.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TaskAreaError {
    /// An interval with `lo > hi` or a non-finite bound.
    InvalidInterval {
        /// The component.
        component: WrenchComponent,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// Fewer than four affinely independent points: no 3-D hull.
    DegenerateHull {
        /// Number of points given.
        points: usize,
        /// Their affine rank (< 3).
        rank: usize,
    },
    /// parry3d could not build the hull.
    Hull {
        /// parry's message.
        message: String,
    },
}

impl TaskAreaError {
    /// The diagnostic code.
    pub fn code(&self) -> RunCode {
        match self {
            Self::InvalidInterval { .. } => RunCode::GraspInvalidArea,
            Self::DegenerateHull { .. } | Self::Hull { .. } => RunCode::GraspHull,
        }
    }
}

impl fmt::Display for TaskAreaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidInterval { component, lo, hi } => {
                write!(
                    f,
                    "force area: {component} in [{lo}, {hi}] is not an interval"
                )
            }
            Self::DegenerateHull { points, rank } => write!(
                f,
                "grasp force area: {points} points of affine rank {rank} span no volume"
            ),
            Self::Hull { message } => write!(f, "grasp force area: convex hull failed: {message}"),
        }
    }
}

impl std::error::Error for TaskAreaError {}

/// A task force area: an interval `[lo, hi]` for each wrench component (SI: N, N·m),
/// the external wrench on the object about its origin. Components not given are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceArea {
    lo: Vector6<f64>,
    hi: Vector6<f64>,
}

impl Default for ForceArea {
    fn default() -> Self {
        Self::zero()
    }
}

impl ForceArea {
    /// The area holding only the zero wrench.
    pub fn zero() -> Self {
        Self {
            lo: Vector6::zeros(),
            hi: Vector6::zeros(),
        }
    }

    /// Sets `component ∈ [lo, hi]`.
    pub fn with(
        mut self,
        component: WrenchComponent,
        lo: f64,
        hi: f64,
    ) -> Result<Self, TaskAreaError> {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(TaskAreaError::InvalidInterval { component, lo, hi });
        }
        self.lo[component.index()] = lo;
        self.hi[component.index()] = hi;
        Ok(self)
    }

    /// The interval of `component`.
    pub fn interval(&self, component: WrenchComponent) -> (f64, f64) {
        (self.lo[component.index()], self.hi[component.index()])
    }

    /// The components whose interval has positive width, in `[f; m]` order.
    pub fn free_components(&self) -> Vec<WrenchComponent> {
        WrenchComponent::ALL
            .iter()
            .copied()
            .filter(|c| self.hi[c.index()] > self.lo[c.index()])
            .collect()
    }

    /// Whether `w` lies in the area (the closed box).
    pub fn contains(&self, w: &Wrench) -> bool {
        let v = w.to_vector();
        (0..6).all(|i| v[i] >= self.lo[i] && v[i] <= self.hi[i])
    }

    /// The wrench at box coordinates `t ∈ [0, 1]⁶` (0 → lo, 1 → hi).
    pub fn at(&self, t: &[f64; 6]) -> Wrench {
        let v = Vector6::from_fn(|i, _| self.lo[i] + t[i] * (self.hi[i] - self.lo[i]));
        Wrench::from_vector(&v)
    }
}

/// The task polytope EA: the corner wrenches of a [`ForceArea`]. Corner `k` takes the
/// upper bound of free component `j` when bit j of k is set, the lower bound otherwise;
/// degenerate components keep their single value.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPolytope {
    /// The corner wrenches ES (2^k of them).
    pub corners: Vec<Wrench>,
    /// The free (non-degenerate) components, bit order of the corner index.
    pub free: Vec<WrenchComponent>,
}

impl TaskPolytope {
    /// The 2^k corners of `area`.
    pub fn from_area(area: &ForceArea) -> Self {
        let free = area.free_components();
        let corners = (0..1usize << free.len())
            .map(|k| {
                let mut v = area.lo;
                for (j, c) in free.iter().enumerate() {
                    if k >> j & 1 == 1 {
                        v[c.index()] = area.hi[c.index()];
                    }
                }
                Wrench::from_vector(&v)
            })
            .collect();
        Self { corners, free }
    }

    /// The polytope with a constant wrench (e.g. the object's weight) added to every
    /// corner.
    pub fn with_load(&self, load: &Wrench) -> Self {
        Self {
            corners: self.corners.iter().map(|c| *c + *load).collect(),
            free: self.free.clone(),
        }
    }

    /// Number of corners.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// Whether there are no corners (never for a built polytope).
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// A label like `fx=hi fz=lo my=lo` for corner `k`.
    pub fn corner_label(&self, k: usize) -> String {
        self.free
            .iter()
            .enumerate()
            .map(|(j, c)| format!("{c}={}", if k >> j & 1 == 1 { "hi" } else { "lo" }))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The grasp-force area HA = CH(HS) in the three-dimensional λ-space of a
/// three-PF-contact grasp (the Karlsruhe paper §5), built with parry3d's quickhull.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspForceArea {
    /// Hull vertices (a subset of the input points).
    pub vertices: Vec<Vector3<f64>>,
    /// Outward triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Volume of the hull.
    pub volume: f64,
    /// Centre of gravity σ(HA) of the solid hull.
    pub centroid: Vector3<f64>,
    /// Arithmetic mean of the input points (the "mean value of the range set HS").
    pub mean: Vector3<f64>,
}

impl GraspForceArea {
    /// The convex hull of `points`; they must span a volume.
    pub fn hull(points: &[Vector3<f64>]) -> Result<Self, TaskAreaError> {
        let rank = affine_rank(points);
        if rank < 3 {
            return Err(TaskAreaError::DegenerateHull {
                points: points.len(),
                rank,
            });
        }
        // nalgebra → glam by hand (parry3d 0.31 math types).
        let pts: Vec<parry3d_f64::math::Vector> = points
            .iter()
            .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
            .collect();
        let (vs, tris) = parry3d_f64::transformation::try_convex_hull(&pts).map_err(|e| {
            TaskAreaError::Hull {
                message: format!("{e:?}"),
            }
        })?;
        let vertices: Vec<Vector3<f64>> = vs.iter().map(|v| Vector3::new(v.x, v.y, v.z)).collect();
        let mean = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
        // Tetrahedra from an interior reference point (the mean) to every face.
        let (mut vol, mut moment) = (0.0, Vector3::zeros());
        for t in &tris {
            let a = vertices[t[0] as usize] - mean;
            let b = vertices[t[1] as usize] - mean;
            let c = vertices[t[2] as usize] - mean;
            let v = a.dot(&b.cross(&c)) / 6.0;
            vol += v;
            moment += (a + b + c) / 4.0 * v;
        }
        if vol.abs() == 0.0 || !vol.is_finite() {
            return Err(TaskAreaError::DegenerateHull {
                points: points.len(),
                rank: 2,
            });
        }
        Ok(Self {
            centroid: mean + moment / vol,
            volume: vol.abs(),
            vertices,
            triangles: tris,
            mean,
        })
    }

    /// Whether `p` lies in the hull (within `tol` of every face plane).
    pub fn contains(&self, p: &Vector3<f64>, tol: f64) -> bool {
        self.triangles.iter().all(|t| {
            let a = self.vertices[t[0] as usize];
            let n = (self.vertices[t[1] as usize] - a).cross(&(self.vertices[t[2] as usize] - a));
            let nn = n.norm();
            nn == 0.0 || n.dot(&(p - a)) / nn <= tol
        })
    }
}

/// Affine rank of a point set (0 for one point, 3 for a volume).
fn affine_rank(points: &[Vector3<f64>]) -> usize {
    if points.len() < 2 {
        return 0;
    }
    let o = points[0];
    let scale = points
        .iter()
        .map(|p| (p - o).norm())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let m = nalgebra::DMatrix::from_fn(3, points.len() - 1, |r, c| (points[c + 1] - o)[r] / scale);
    m.rank(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Karlsruhe paper §7 peg-in-hole area: fx ∈ [0, 550] mN, fz ∈ [0, 320] mN,
    /// my ∈ [−33000, 0] mN·mm → 2³ = 8 corners (SI).
    fn peg_area() -> ForceArea {
        ForceArea::zero()
            .with(WrenchComponent::Fx, 0.0, 0.55)
            .unwrap()
            .with(WrenchComponent::Fz, 0.0, 0.32)
            .unwrap()
            .with(WrenchComponent::My, -0.033, 0.0)
            .unwrap()
    }

    #[test]
    fn peg_area_has_eight_distinct_corners() {
        let p = TaskPolytope::from_area(&peg_area());
        assert_eq!(p.len(), 8);
        assert_eq!(
            p.free,
            vec![
                WrenchComponent::Fx,
                WrenchComponent::Fz,
                WrenchComponent::My
            ]
        );
        for (k, c) in p.corners.iter().enumerate() {
            assert!(peg_area().contains(c));
            assert_eq!(c.force.y, 0.0);
            assert_eq!(c.moment.x, 0.0);
            assert_eq!(c.moment.z, 0.0);
            let fx = if k & 1 == 1 { 0.55 } else { 0.0 };
            let fz = if k & 2 == 2 { 0.32 } else { 0.0 };
            let my = if k & 4 == 4 { 0.0 } else { -0.033 };
            assert_eq!((c.force.x, c.force.z, c.moment.y), (fx, fz, my));
            for d in &p.corners[..k] {
                assert!((c.to_vector() - d.to_vector()).norm() > 0.0);
            }
        }
        assert_eq!(p.corner_label(5), "fx=hi fz=lo my=hi");
    }

    #[test]
    fn full_box_has_sixty_four_corners_and_bad_interval_is_an_error() {
        let mut a = ForceArea::zero();
        for c in WrenchComponent::ALL {
            a = a.with(c, -1.0, 1.0).unwrap();
        }
        assert_eq!(TaskPolytope::from_area(&a).len(), 64);
        assert_eq!(TaskPolytope::from_area(&ForceArea::zero()).len(), 1);
        let e = ForceArea::zero()
            .with(WrenchComponent::Mz, 1.0, 0.0)
            .unwrap_err();
        assert_eq!(e.code(), RunCode::GraspInvalidArea);
        assert!(e.to_string().contains("mz"));
    }

    #[test]
    fn load_shifts_every_corner() {
        let p = TaskPolytope::from_area(&peg_area());
        let g = Wrench::new(Vector3::new(0.0, 0.0, -0.4), Vector3::zeros());
        let q = p.with_load(&g);
        for (a, b) in p.corners.iter().zip(&q.corners) {
            assert!((b.force.z - a.force.z + 0.4).abs() < 1e-15);
        }
    }

    /// Unit cube corners: volume 1, centroid (0.5, 0.5, 0.5); a skewed set (the cube
    /// plus extra interior points) keeps the centroid of the solid, not the mean.
    #[test]
    fn hull_of_cube_and_its_centroid() {
        let mut pts: Vec<Vector3<f64>> = (0..8)
            .map(|k| Vector3::new((k & 1) as f64, (k >> 1 & 1) as f64, (k >> 2 & 1) as f64))
            .collect();
        let h = GraspForceArea::hull(&pts).unwrap();
        assert!((h.volume - 1.0).abs() < 1e-12);
        assert!((h.centroid - Vector3::repeat(0.5)).norm() < 1e-12);
        pts.push(Vector3::new(0.1, 0.1, 0.1));
        pts.push(Vector3::new(0.2, 0.1, 0.1));
        let h = GraspForceArea::hull(&pts).unwrap();
        assert_eq!(h.vertices.len(), 8);
        assert!((h.centroid - Vector3::repeat(0.5)).norm() < 1e-12);
        assert!((h.mean - Vector3::repeat(0.5)).norm() > 0.01);
        assert!(h.contains(&Vector3::repeat(0.5), 1e-12));
        assert!(!h.contains(&Vector3::new(1.5, 0.5, 0.5), 1e-12));
        // Tetrahedron: centroid = mean of the 4 vertices, volume 1/6.
        let t = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
        let h = GraspForceArea::hull(&t).unwrap();
        assert!((h.volume - 1.0 / 6.0).abs() < 1e-12);
        assert!((h.centroid - Vector3::repeat(0.25)).norm() < 1e-12);
    }

    #[test]
    fn flat_point_set_is_reported() {
        let pts = [
            Vector3::zeros(),
            Vector3::x(),
            Vector3::y(),
            Vector3::new(1.0, 1.0, 0.0),
        ];
        let e = GraspForceArea::hull(&pts).unwrap_err();
        assert!(matches!(e, TaskAreaError::DegenerateHull { rank: 2, .. }));
    }
}
