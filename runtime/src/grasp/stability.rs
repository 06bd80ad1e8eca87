//! Stability Ψ and security Ω of grasp forces, and the two single-wrench searches of
//! the Karlsruhe paper §5: "stability search with minimum security" and "security search with
//! minimum stability" (see `docs/math/stability_security.md`).
//!
//! Symbols kept from the paper: G (grip matrix), N (null matrix), λ (internal-force
//! coordinates), `f = f_p + f_h = G⁺(−w) + N λ` (manipulation part f_p, grasp part
//! f_h), Ψ (stability: the smallest distance of any contact force to the side or the
//! bottom face of its friction cone, the cone truncated at the maximum normal force
//! f_max), Ω = Ω_max − Σ|f_hi| (security; Ω_max = Σ √((μ_i f_imax)² + f_imax²)).
//!
//! Only PF contacts have a friction cone in the paper's sense; the cone may be the
//! exact circular cone or an inscribed n-sided friction pyramid (the Karlsruhe paper §6.1).
//! The searches are conic programs in λ-space, solved behind the private [`solve`]
//! function by the project's dense interior point, with clarabel where that gives
//! no verdict.

use super::GripMatrix;
use crate::contact::{Contact, ContactModel};
use crate::grasp::conic::{self, Profile, Status};
use crate::grasp::dense_conic::{DenseConic, Numerical, Verdict};
use crate::math::Wrench;
use dexl_lang::run_error::RunCode;
use nalgebra::{DVector, Vector3};
use std::fmt;

/// Shape of the friction cone whose faces Ψ measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConeShape {
    /// The exact Coulomb cone `|f_t| ≤ μ f_n`.
    Circular,
    /// The inscribed friction pyramid with `facets` side faces whose edges lie on the
    /// cone (the Karlsruhe paper §6.1, Fig. 7): each face satisfies `d_j·f_t ≤ μ cos(π/n) f_n`
    /// with `d_j = (cos 2πj/n, sin 2πj/n)`; four facets give the paper's `μ/√2`.
    Pyramid {
        /// Number of side faces (≥ 3).
        facets: usize,
    },
}

/// One contact's friction cone truncated at the maximum normal force (its
/// "bottom face", the outer circle of the Karlsruhe paper Fig. 8). Forces are contact-frame
/// components `(f_x, f_y, f_n)`, z along the inward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruncatedCone {
    /// Coulomb coefficient μ.
    pub mu: f64,
    /// Maximum normal force f_max (N): the bottom face `f_n = f_max`.
    pub f_max: f64,
    /// Circular cone or inscribed pyramid.
    pub shape: ConeShape,
}

impl TruncatedCone {
    /// A cone with coefficient `mu ≥ 0` and bottom face at `f_max > 0`.
    pub fn new(mu: f64, f_max: f64, shape: ConeShape) -> Result<Self, StabilityError> {
        let bad = |what, value| StabilityError::InvalidParameter { what, value };
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(bad("friction coefficient mu", mu));
        }
        if !(f_max.is_finite() && f_max > 0.0) {
            return Err(bad("maximum normal force f_max (N)", f_max));
        }
        if let ConeShape::Pyramid { facets } = shape {
            if facets < 3 {
                return Err(bad("pyramid facets", facets as f64));
            }
        }
        Ok(Self { mu, f_max, shape })
    }

    /// The coefficient of the side faces: μ for the cone, μ cos(π/n) for the pyramid.
    pub fn mu_face(&self) -> f64 {
        match self.shape {
            ConeShape::Circular => self.mu,
            ConeShape::Pyramid { facets } => ContactModel::pyramid_mu(self.mu, facets),
        }
    }

    /// Signed distance of `f` to the side face(s): `(μ f_n − |f_t|)/√(1+μ²)` for the
    /// circular cone, the smallest `(μ' f_n − d_j·f_t)/√(1+μ'²)` for the pyramid.
    /// Positive inside; for a force inside the cone it is the Euclidean distance to
    /// the (infinite) side surface.
    pub fn side_distance(&self, f: &Vector3<f64>) -> f64 {
        match self.shape {
            ConeShape::Circular => {
                ContactModel::PF.friction_margin(f.as_slice(), self.mu) / self.mu.hypot(1.0)
            }
            ConeShape::Pyramid { facets } => {
                let c = self.mu_face().hypot(1.0);
                ContactModel::PF
                    .friction_pyramid_rows(self.mu, facets)
                    .map(|r| {
                        let h = r.dense();
                        (h[2] * f.z - (-h[0] * f.x + -h[1] * f.y)) / c
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Signed distance of `f` to the bottom face: `f_max − f_n`.
    pub fn bottom_distance(&self, f: &Vector3<f64>) -> f64 {
        self.f_max - f.z
    }

    /// Ψ(f_i) = min(side distance, bottom distance) (the Karlsruhe paper §5). For a force in the
    /// truncated cone this is its distance to the cone's boundary (the radius of the
    /// largest ball about f_i inside the cone); outside it is negative, and −Ψ is how
    /// far the worst face is violated.
    pub fn stability(&self, f: &Vector3<f64>) -> f64 {
        self.side_distance(f).min(self.bottom_distance(f))
    }

    /// The largest Ψ any single force can have: the inscribed-ball radius
    /// `f_max sin α / (1 + sin α)`, tan α = μ' (centre on the axis at
    /// `f_n = f_max / (1 + sin α)`).
    pub fn max_stability(&self) -> f64 {
        let mp = self.mu_face();
        let s = mp / mp.hypot(1.0);
        self.f_max * s / (1.0 + s)
    }

    /// The maximal length of a force in the truncated cone, `√((μ f_max)² + f_max²)`
    /// (a force on the bottom rim; the pyramid's edges lie on the cone, so the same).
    pub fn max_length(&self) -> f64 {
        self.f_max * self.mu.hypot(1.0)
    }
}

/// The truncated cones of all contacts of a grasp, in contact order (PF only).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspCones {
    names: Vec<String>,
    /// The cone of each contact.
    pub cones: Vec<TruncatedCone>,
}

impl GraspCones {
    /// Cones for `contacts` (all PF) with per-contact maximum normal forces `f_max` (N).
    pub fn new(
        contacts: &[Contact],
        f_max: &[f64],
        shape: ConeShape,
    ) -> Result<Self, StabilityError> {
        if f_max.len() != contacts.len() {
            return Err(StabilityError::DimensionMismatch {
                what: "f_max per contact",
                expected: contacts.len(),
                got: f_max.len(),
            });
        }
        if contacts.is_empty() {
            return Err(StabilityError::DimensionMismatch {
                what: "contacts",
                expected: 1,
                got: 0,
            });
        }
        let mut cones = Vec::with_capacity(contacts.len());
        for (c, &fm) in contacts.iter().zip(f_max) {
            if c.model != ContactModel::PF {
                return Err(StabilityError::UnsupportedModel {
                    contact: c.name.clone(),
                    model: c.model,
                });
            }
            let cone = TruncatedCone::new(c.mu, fm, shape).map_err(|e| match e {
                StabilityError::InvalidParameter { what, value } => StabilityError::InvalidCone {
                    contact: c.name.clone(),
                    what,
                    value,
                },
                other => other,
            })?;
            cones.push(cone);
        }
        Ok(Self {
            names: contacts.iter().map(|c| c.name.clone()).collect(),
            cones,
        })
    }

    /// Cones with the same maximum normal force `f_max` at every contact.
    pub fn uniform(
        contacts: &[Contact],
        f_max: f64,
        shape: ConeShape,
    ) -> Result<Self, StabilityError> {
        Self::new(contacts, &vec![f_max; contacts.len()], shape)
    }

    /// Number of contacts m.
    pub fn len(&self) -> usize {
        self.cones.len()
    }

    /// Whether there are no contacts (never true for a constructed set).
    pub fn is_empty(&self) -> bool {
        self.cones.is_empty()
    }

    /// Name of contact `i`.
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }

    /// Ω_max = Σ √((μ_i f_imax)² + f_imax²), the sum of the maximal force lengths.
    pub fn omega_max(&self) -> f64 {
        self.cones.iter().map(TruncatedCone::max_length).sum()
    }

    /// The largest f_max (N): the force scale of the grasp.
    pub(super) fn force_scale(&self) -> f64 {
        self.cones.iter().map(|c| c.f_max).fold(0.0, f64::max)
    }

    /// `got` must be 3 components per contact.
    fn check_dim(&self, what: &'static str, got: usize) -> Result<(), StabilityError> {
        if got != 3 * self.len() {
            return Err(StabilityError::DimensionMismatch {
                what,
                expected: 3 * self.len(),
                got,
            });
        }
        Ok(())
    }

    fn check_len(&self, f: &DVector<f64>) -> Result<(), StabilityError> {
        self.check_dim("contact force vector", f.len())
    }

    /// Ψ(f) = min_i Ψ(f_i) for a stacked contact force vector (3 components per contact).
    pub fn stability(&self, f: &DVector<f64>) -> Result<Stability, StabilityError> {
        self.check_len(f)?;
        Ok(self.stability_unchecked(f))
    }

    pub(super) fn stability_unchecked(&self, f: &DVector<f64>) -> Stability {
        let per_contact: Vec<f64> = self
            .cones
            .iter()
            .enumerate()
            .map(|(i, c)| c.stability(&block(f, i)))
            .collect();
        let (weakest, psi) =
            per_contact
                .iter()
                .cloned()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |a, (i, p)| if p < a.1 { (i, p) } else { a },
                );
        Stability {
            psi,
            weakest,
            per_contact,
        }
    }

    /// Ω(f_h) = Ω_max − Σ_i |f_hi| for a stacked grasp (internal) force vector f_h.
    pub fn security(&self, f_h: &DVector<f64>) -> Result<f64, StabilityError> {
        self.check_len(f_h)?;
        Ok(self.security_unchecked(f_h))
    }

    pub(super) fn security_unchecked(&self, f_h: &DVector<f64>) -> f64 {
        self.omega_max() - (0..self.len()).map(|i| block(f_h, i).norm()).sum::<f64>()
    }

    fn check_grip(&self, grip: &GripMatrix) -> Result<(), StabilityError> {
        self.check_dim("grip matrix columns (3 per PF contact)", grip.ncols())
    }
}

/// Contact force `i` (contact-frame components) of a stacked vector.
pub(super) fn block(f: &DVector<f64>, i: usize) -> Vector3<f64> {
    Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2])
}

/// Ψ of a contact force vector, with the per-contact values.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// Ψ(f) = min_i Ψ(f_i) (N).
    pub psi: f64,
    /// The contact with the smallest Ψ_i.
    pub weakest: usize,
    /// Ψ(f_i) for every contact (N).
    pub per_contact: Vec<f64>,
}

/// Result of a single-wrench search.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspForce {
    /// Internal-force coordinates λ in the basis N of [`GripMatrix::null`].
    pub lambda: DVector<f64>,
    /// Contact forces `f = G⁺(−w) + N λ` (contact-frame components, N).
    pub f: DVector<f64>,
    /// The grasp part `f_h = N λ`.
    pub f_h: DVector<f64>,
    /// Stability Ψ(f) (N).
    pub psi: f64,
    /// Security Ω(f_h) (N).
    pub omega: f64,
    /// The contact with the smallest Ψ_i.
    pub weakest: usize,
}

/// What went wrong in a stability / security / interval search.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StabilityError {
    /// Ψ is defined for PF contacts only.
    UnsupportedModel {
        /// Contact name.
        contact: String,
        /// Its model.
        model: ContactModel,
    },
    /// A contact's cone parameter is out of range.
    InvalidCone {
        /// Contact name.
        contact: String,
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A search parameter is out of range.
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Sizes of vectors or matrices do not match the contacts.
    DimensionMismatch {
        /// What was measured.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        got: usize,
    },
    /// No internal force puts every contact force inside its cone: at the best λ,
    /// contact `contact` is outside by `deficit` (N, = −max Ψ).
    OutsideCone {
        /// The weakest contact at the most stable λ.
        contact: String,
        /// How far its force lies outside (N).
        deficit: f64,
    },
    /// The required minimum stability exceeds the best reachable Ψ.
    StabilityUnreachable {
        /// The weakest contact at the most stable λ.
        contact: String,
        /// Required Ψ_0 (N).
        required: f64,
        /// The largest reachable Ψ (N).
        best: f64,
    },
    /// The required minimum security exceeds what any grasp force reaches.
    SecurityUnreachable {
        /// Required Ω_0 (N).
        required: f64,
        /// The largest reachable Ω (N).
        best: f64,
    },
    /// One corner wrench of the task polytope cannot be compensated with Ψ ≥ Ψ_min
    /// even on its own.
    CornerNotCompensable {
        /// Index of the corner in the task polytope.
        corner: usize,
        /// The corner wrench.
        wrench: Wrench,
        /// The weakest contact at that corner's most stable λ.
        contact: String,
        /// Required Ψ_min (N).
        required: f64,
        /// That corner's largest Ψ (N).
        best: f64,
    },
    /// Every corner can be compensated alone, but no single λ serves them all with
    /// Ψ ≥ Ψ_min; at the best common λ this corner and contact are the weakest.
    NoCommonInternalForce {
        /// Index of the corner in the task polytope.
        corner: usize,
        /// The corner wrench.
        wrench: Wrench,
        /// The weakest contact at that corner.
        contact: String,
        /// Required Ψ_min (N).
        required: f64,
        /// The largest Ψ one λ reaches over all corners (N).
        best: f64,
    },
    /// The conic solver failed.
    Solver {
        /// Which problem.
        what: &'static str,
        /// The solver's status.
        status: String,
    },
}

impl StabilityError {
    /// The diagnostic code (`dexl::grasp::…`).
    pub fn code(&self) -> RunCode {
        match self {
            Self::UnsupportedModel { .. } => RunCode::GraspUnsupportedModel,
            Self::InvalidCone { .. } | Self::InvalidParameter { .. } => RunCode::GraspInvalid,
            Self::DimensionMismatch { .. } => RunCode::GraspDimension,
            Self::OutsideCone { .. }
            | Self::StabilityUnreachable { .. }
            | Self::SecurityUnreachable { .. }
            | Self::CornerNotCompensable { .. }
            | Self::NoCommonInternalForce { .. } => RunCode::GraspInfeasible,
            Self::Solver { .. } => RunCode::GraspSolver,
        }
    }
}

impl fmt::Display for StabilityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnsupportedModel { contact, model } => write!(
                f,
                "contact {contact}: stability is defined for PF contacts, found {model:?}"
            ),
            Self::InvalidCone {
                contact,
                what,
                value,
            } => write!(f, "contact {contact}: invalid {what} = {value}"),
            Self::InvalidParameter { what, value } => write!(f, "invalid {what} = {value}"),
            Self::DimensionMismatch {
                what,
                expected,
                got,
            } => write!(f, "{what}: expected {expected}, got {got}"),
            Self::OutsideCone { contact, deficit } => write!(
                f,
                "no internal force keeps contact {contact} inside its friction cone: \
                 outside by {deficit:.6} N"
            ),
            Self::StabilityUnreachable {
                contact,
                required,
                best,
            } => write!(
                f,
                "minimum stability {required:.6} N unreachable: best {best:.6} N, \
                 limited by contact {contact}"
            ),
            Self::SecurityUnreachable { required, best } => write!(
                f,
                "minimum security {required:.6} N unreachable: best {best:.6} N"
            ),
            Self::CornerNotCompensable {
                corner,
                wrench,
                contact,
                required,
                best,
            } => write!(
                f,
                "corner wrench {corner} (force {:?} N, moment {:?} N·m) cannot be compensated: \
                 best stability {best:.6} N < {required:.6} N, limited by contact {contact}",
                wrench.force.as_slice(),
                wrench.moment.as_slice()
            ),
            Self::NoCommonInternalForce {
                corner,
                wrench,
                contact,
                required,
                best,
            } => write!(
                f,
                "no single internal force compensates the whole area: best stability \
                 {best:.6} N < {required:.6} N at corner {corner} (force {:?} N, moment {:?} N·m), \
                 contact {contact}",
                wrench.force.as_slice(),
                wrench.moment.as_slice()
            ),
            Self::Solver { what, status } => write!(f, "{what}: conic solver stopped: {status}"),
        }
    }
}

impl std::error::Error for StabilityError {}

// ---------------------------------------------------------------------------------
// The conic programs in λ-space.
// ---------------------------------------------------------------------------------

/// One affine row `s = b − a·x` of a conic constraint.
#[derive(Debug, Clone)]
pub(super) struct Row {
    a: Vec<f64>,
    b: f64,
}

/// `minimise cᵀx` subject to `b − a·x ≥ 0` for every linear row and
/// `s_0 ≥ ‖(s_1, …)‖` for every second-order block. Dense rows: the programs have
/// at most a few tens of variables.
#[derive(Debug, Clone)]
pub(super) struct Program {
    nvar: usize,
    c: Vec<f64>,
    lin: Vec<Row>,
    soc: Vec<Vec<Row>>,
    /// A bound on ‖x‖ that some feasible x meets if any x is feasible (∞ when
    /// none is known): with it the dense interior point proves infeasibility.
    x_bound: f64,
}

/// What the conic solver reports.
#[derive(Debug, Clone)]
pub(super) enum Outcome {
    Optimal(Vec<f64>),
    Infeasible,
    Failed(String),
}

/// Variable layout `x = (λ, ψ, s_1 … s_m)`; the s_i bound |f_hi| when security enters.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    ndim: usize,
    m: usize,
    security: bool,
}

impl Layout {
    pub(super) fn new(ndim: usize, m: usize, security: bool) -> Self {
        Self { ndim, m, security }
    }
    fn psi(&self) -> usize {
        self.ndim
    }
    fn s(&self, i: usize) -> usize {
        self.ndim + 1 + i
    }
    fn nvar(&self) -> usize {
        self.ndim + 1 + if self.security { self.m } else { 0 }
    }
    pub(super) fn lambda(&self, x: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(&x[..self.ndim])
    }
}

impl Program {
    pub(super) fn new(layout: Layout) -> Self {
        Self {
            nvar: layout.nvar(),
            c: vec![0.0; layout.nvar()],
            lin: Vec::new(),
            soc: Vec::new(),
            x_bound: f64::INFINITY,
        }
    }

    /// Bounds x for a program with `ψ ≥ ψ₀ ≥ 0` (see [`psi_bound`]), with the
    /// manipulation parts `fps` of its corners.
    pub(super) fn bound_for_nonnegative_psi(&mut self, cones: &GraspCones, fps: &[DVector<f64>]) {
        self.x_bound = psi_bound(cones, fps);
    }

    fn row(&self) -> Vec<f64> {
        vec![0.0; self.nvar]
    }

    /// Objective: maximise ψ.
    pub(super) fn maximise_psi(&mut self, l: Layout) {
        self.c[l.psi()] = -1.0;
    }

    /// Objective: minimise Σ s_i ≥ Σ |f_hi| (maximise Ω).
    pub(super) fn minimise_grasp_length(&mut self, l: Layout) {
        for i in 0..l.m {
            self.c[l.s(i)] = 1.0;
        }
    }

    /// `ψ ≥ psi0`.
    pub(super) fn psi_at_least(&mut self, l: Layout, psi0: f64) {
        let mut a = self.row();
        a[l.psi()] = -1.0;
        self.lin.push(Row { a, b: -psi0 });
    }

    /// `Ψ(f_i) ≥ ψ` for every contact, with `f = fp + N λ`.
    pub(super) fn cone_rows(
        &mut self,
        l: Layout,
        cones: &GraspCones,
        null: &nalgebra::DMatrix<f64>,
        fp: &DVector<f64>,
    ) {
        for (i, cone) in cones.cones.iter().enumerate() {
            let (rx, ry, rn) = (3 * i, 3 * i + 1, 3 * i + 2);
            let nrow = |r: usize| (0..l.ndim).map(move |k| null[(r, k)]);
            // Bottom face: f_n + ψ ≤ f_max.
            let mut a = self.row();
            for (k, v) in nrow(rn).enumerate() {
                a[k] = v;
            }
            a[l.psi()] = 1.0;
            self.lin.push(Row {
                a,
                b: cone.f_max - fp[rn],
            });
            let c = cone.mu_face().hypot(1.0);
            match cone.shape {
                ConeShape::Circular => {
                    // ‖f_t‖ ≤ μ f_n − √(1+μ²) ψ: the PF cone rows, ψ on the first.
                    if let Some(rows) = ContactModel::PF.friction_cone_rows(cone.mu) {
                        let mut block: Vec<Row> = rows
                            .iter()
                            .map(|r| {
                                let (a, b) = conic::lambda_row(null, rx, fp, r, self.nvar);
                                Row { a, b }
                            })
                            .collect();
                        block[0].a[l.psi()] = c;
                        self.soc.push(block);
                    }
                }
                ConeShape::Pyramid { facets } => {
                    for r in ContactModel::PF.friction_pyramid_rows(cone.mu, facets) {
                        let [hx, hy, mp, _] = r.dense();
                        let (co, s) = (-hx, -hy);
                        // μ' f_n − d·f_t − √(1+μ'²) ψ ≥ 0.
                        let mut a = self.row();
                        for k in 0..l.ndim {
                            a[k] = -(mp * null[(rn, k)] - co * null[(rx, k)] - s * null[(ry, k)]);
                        }
                        a[l.psi()] = c;
                        self.lin.push(Row {
                            a,
                            b: mp * fp[rn] - co * fp[rx] - s * fp[ry],
                        });
                    }
                }
            }
        }
    }

    /// `s_i ≥ |(N λ)_i|` for every contact and, if given, `Σ s_i ≤ total`.
    pub(super) fn security_rows(
        &mut self,
        l: Layout,
        null: &nalgebra::DMatrix<f64>,
        total: Option<f64>,
    ) {
        for i in 0..l.m {
            let mut a0 = self.row();
            a0[l.s(i)] = -1.0;
            let mut block = vec![Row { a: a0, b: 0.0 }];
            for r in 3 * i..3 * i + 3 {
                let mut a = self.row();
                for k in 0..l.ndim {
                    a[k] = -null[(r, k)];
                }
                block.push(Row { a, b: 0.0 });
            }
            self.soc.push(block);
        }
        if let Some(t) = total {
            let mut a = self.row();
            for i in 0..l.m {
                a[l.s(i)] = 1.0;
            }
            self.lin.push(Row { a, b: t });
        }
    }
}

/// Solves a [`Program`]: by the dense interior point of
/// [`crate::grasp::dense_conic`] first; where that ends without a verdict
/// (it proves infeasibility only with the program's bound on x), by clarabel.
pub(super) fn solve(p: &Program) -> Outcome {
    let mut k = dense_program(p);
    // `Almost` stands with `Optimal`, as clarabel's "almost solved" does below:
    // every caller re-evaluates Ψ and Ω on the λ it gets, and the searches'
    // bounds carry the padding `PAD_REL`.
    match k.solve() {
        Ok(Verdict::Optimal | Verdict::Almost) => Outcome::Optimal(k.solution().to_vec()),
        Ok(Verdict::Infeasible) => Outcome::Infeasible,
        Err(Numerical) => solve_clarabel(p),
    }
}

/// A bound on ‖x‖, x = (λ, ψ, s), that some feasible x meets whenever a program
/// with `ψ ≥ ψ₀ ≥ 0` has one. Every corner's contact forces f = f_p + Nλ then lie
/// in their truncated cones (Ψ_i ≥ ψ ≥ 0), so ‖f‖ ≤ F = √Σ_i f_max,i² (1 + μ_i²);
/// N is orthonormal, so ‖λ‖ = ‖Nλ‖ ≤ F + ‖f_p‖ for any corner; ψ is at most the
/// largest single-cone Ψ; and s_i = |f_hi| (smaller s keeps every row) gives
/// ‖s‖ = ‖Nλ‖. Hence ‖x‖² ≤ 2 (F + min ‖f_p‖)² + Ψ_max².
fn psi_bound(cones: &GraspCones, fps: &[DVector<f64>]) -> f64 {
    let f = cones
        .cones
        .iter()
        .map(|c| c.max_length().powi(2))
        .sum::<f64>()
        .sqrt();
    let fp = fps.iter().map(|v| v.norm()).fold(f64::INFINITY, f64::min);
    let psi = cones
        .cones
        .iter()
        .map(TruncatedCone::max_stability)
        .fold(0.0, f64::max);
    let l = f + if fp.is_finite() { fp } else { 0.0 };
    (2.0 * l * l + psi * psi).sqrt()
}

/// A [`Program`] in the dense interior point's form.
fn dense_program(p: &Program) -> DenseConic {
    let mut k = DenseConic::default();
    k.begin(p.nvar);
    k.set_x_bound(p.x_bound);
    k.objective_mut().copy_from_slice(&p.c);
    // Linear rows b − a·x ≥ 0 scaled to ‖a‖ = 1 (the same half-space); a cone's
    // rows keep their common scale.
    for row in &p.lin {
        k.push_unit_row(row.a.iter().copied(), row.b);
    }
    k.end_linear();
    for blk in &p.soc {
        for row in blk {
            k.push_row(row.a.iter().copied(), row.b);
        }
        k.end_cone();
    }
    k
}

/// Solves a [`Program`] with clarabel (through [`crate::grasp::conic`]).
fn solve_clarabel(p: &Program) -> Outcome {
    let rows = p.lin.iter().chain(p.soc.iter().flatten());
    let mut trip = Vec::new();
    let mut b = Vec::new();
    for (r, row) in rows.enumerate() {
        for (j, &v) in row.a.iter().enumerate() {
            if v != 0.0 {
                trip.push((r, j, v));
            }
        }
        b.push(row.b);
    }
    let a = conic::from_triplets(b.len(), p.nvar, &trip);
    let mut cones = Vec::with_capacity(1 + p.soc.len());
    if !p.lin.is_empty() {
        cones.push(conic::nonneg(p.lin.len()));
    }
    for blk in &p.soc {
        cones.push(conic::soc(blk.len()));
    }
    // λ-space programs are small and well scaled (every row in N with O(1)
    // coefficients μ, N_ij, √(1+μ²)): equilibration and iterative refinement cost
    // ~20 % and ~30 % and change nothing at the 1e-8 tolerances.
    match conic::Program::linear(&p.c, &a, &b, &cones).solve(Profile::Lean) {
        Err(e) => Outcome::Failed(e),
        Ok(sol) => match sol.status {
            Status::Solved => Outcome::Optimal(sol.x),
            Status::Infeasible => Outcome::Infeasible,
            s => Outcome::Failed(s.describe()),
        },
    }
}

/// Relative padding added to the bounds a search must meet, so the interior-point
/// solution (feasible to ~1e-8 relative) meets them exactly when re-evaluated.
pub(super) const PAD_REL: f64 = 1e-7;

fn grasp_force(
    grip: &GripMatrix,
    cones: &GraspCones,
    w: &Wrench,
    lambda: DVector<f64>,
) -> GraspForce {
    let f_h = &grip.null * &lambda;
    let f = grip.particular(w) + &f_h;
    let st = cones.stability_unchecked(&f);
    GraspForce {
        omega: cones.security_unchecked(&f_h),
        lambda,
        f,
        f_h,
        psi: st.psi,
        weakest: st.weakest,
    }
}

fn check_finite(what: &'static str, value: f64) -> Result<(), StabilityError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(StabilityError::InvalidParameter { what, value })
    }
}

/// The most stable λ with Ω ≥ `min_security` (if any), Ψ unconstrained. The
/// relaxation without the security bound is solved first: when its optimum already
/// has Ω ≥ Ω_min it is optimal for the bounded problem too.
pub(super) fn most_stable(
    grip: &GripMatrix,
    cones: &GraspCones,
    w: &Wrench,
    min_security: Option<f64>,
) -> Result<GraspForce, StabilityError> {
    let fp = grip.particular(w);
    let solve_with = |bound: Option<f64>| -> Result<GraspForce, StabilityError> {
        let pad = PAD_REL * cones.force_scale();
        let l = Layout::new(grip.internal_dim(), cones.len(), bound.is_some());
        let mut p = Program::new(l);
        p.maximise_psi(l);
        p.cone_rows(l, cones, &grip.null, &fp);
        if let Some(om) = bound {
            p.security_rows(l, &grip.null, Some(cones.omega_max() - om - pad));
        }
        match solve(&p) {
            Outcome::Optimal(x) => {
                let g = grasp_force(grip, cones, w, l.lambda(&x));
                match bound {
                    // λ = 0 meets any bound up to Ω_max, so a point that misses it
                    // beyond the padding is the solver's, not the problem's.
                    Some(required) if g.omega < required => Err(StabilityError::Solver {
                        what: "stability search",
                        status: format!(
                            "security {} N below the required {required} N",
                            required - g.omega
                        ),
                    }),
                    _ => Ok(g),
                }
            }
            // Only the security bound can make it infeasible (λ = 0, ψ → −∞ is
            // feasible without it).
            Outcome::Infeasible => Err(match bound {
                Some(required) => StabilityError::SecurityUnreachable {
                    required,
                    best: cones.omega_max(),
                },
                None => StabilityError::Solver {
                    what: "stability search",
                    status: "reported infeasible without a security bound".into(),
                },
            }),
            Outcome::Failed(status) => Err(StabilityError::Solver {
                what: "stability search",
                status,
            }),
        }
    };
    let relaxed = solve_with(None)?;
    match min_security {
        Some(om) if relaxed.omega < om => solve_with(Some(om)),
        _ => Ok(relaxed),
    }
}

/// The Karlsruhe paper §5, "stability search with minimum security": the λ maximising Ψ(f_p + Nλ)
/// subject to Ω(Nλ) ≥ `min_security` (N), for the external wrench `w` (on the object,
/// about its origin). Fails with [`StabilityError::OutsideCone`] when even the most
/// stable force leaves a cone (Ψ < 0), naming the contact and the deficit.
pub fn stability_search(
    grip: &GripMatrix,
    cones: &GraspCones,
    w: &Wrench,
    min_security: f64,
) -> Result<GraspForce, StabilityError> {
    cones.check_grip(grip)?;
    check_finite("minimum security (N)", min_security)?;
    let omax = cones.omega_max();
    if min_security > omax {
        return Err(StabilityError::SecurityUnreachable {
            required: min_security,
            best: omax,
        });
    }
    let g = most_stable(grip, cones, w, Some(min_security))?;
    if g.psi < 0.0 {
        return Err(StabilityError::OutsideCone {
            contact: cones.name(g.weakest).to_string(),
            deficit: -g.psi,
        });
    }
    Ok(g)
}

/// The Karlsruhe paper §5, "security search with minimum stability": the λ maximising Ω(Nλ)
/// (shortest grasp forces) subject to Ψ(f_p + Nλ) ≥ `min_stability` (N, ≥ 0).
/// Fails with [`StabilityError::StabilityUnreachable`] (or `OutsideCone`) naming the
/// contact that limits the most stable force.
pub fn security_search(
    grip: &GripMatrix,
    cones: &GraspCones,
    w: &Wrench,
    min_stability: f64,
) -> Result<GraspForce, StabilityError> {
    cones.check_grip(grip)?;
    check_finite("minimum stability (N)", min_stability)?;
    if min_stability < 0.0 {
        return Err(StabilityError::InvalidParameter {
            what: "minimum stability (N, must be >= 0)",
            value: min_stability,
        });
    }
    let pad = PAD_REL * cones.force_scale();
    let l = Layout::new(grip.internal_dim(), cones.len(), true);
    let mut p = Program::new(l);
    p.minimise_grasp_length(l);
    p.psi_at_least(l, min_stability + pad);
    let fp = grip.particular(w);
    p.cone_rows(l, cones, &grip.null, &fp);
    p.security_rows(l, &grip.null, None);
    p.bound_for_nonnegative_psi(cones, std::slice::from_ref(&fp));
    let unreachable = || -> StabilityError {
        match most_stable(grip, cones, w, None) {
            Ok(best) if best.psi < 0.0 => StabilityError::OutsideCone {
                contact: cones.name(best.weakest).to_string(),
                deficit: -best.psi,
            },
            Ok(best) => StabilityError::StabilityUnreachable {
                contact: cones.name(best.weakest).to_string(),
                required: min_stability,
                best: best.psi,
            },
            Err(e) => e,
        }
    };
    match solve(&p) {
        Outcome::Optimal(x) => {
            let g = grasp_force(grip, cones, w, l.lambda(&x));
            if g.psi < min_stability {
                // The solver's point misses the bound beyond its padding: the bound
                // is at the edge of what is reachable.
                return Err(unreachable());
            }
            Ok(g)
        }
        Outcome::Infeasible => Err(unreachable()),
        Outcome::Failed(status) => Err(StabilityError::Solver {
            what: "security search",
            status,
        }),
    }
}

/// A pairwise squeezing force: equal and opposite forces of `force` newtons along the
/// line between contacts `a` and `b`, each pushing towards the other.
#[derive(Debug, Clone, PartialEq)]
pub struct PairSqueeze {
    /// First contact index.
    pub a: usize,
    /// Second contact index.
    pub b: usize,
    /// Magnitude (N); positive squeezes.
    pub force: f64,
}

/// Writes the grasp force `f_h = N λ` as pairwise squeezing forces between the
/// contacts (pairs (1,2), (2,3), …, (1,m) in lexicographic order): the "internal
/// forces acting crosswise between the contact points" of the Karlsruhe paper §4.3. For three
/// non-collinear PF contacts these pairs span ker G exactly; otherwise this is the
/// least-squares fit. This is the basis in which the Karlsruhe paper §7 reports λ.
pub fn pair_squeezes(
    grip: &GripMatrix,
    contacts: &[Contact],
    lambda: &DVector<f64>,
) -> Result<Vec<PairSqueeze>, StabilityError> {
    if grip.ncols() != 3 * contacts.len() || contacts.iter().any(|c| c.model != ContactModel::PF) {
        return Err(StabilityError::DimensionMismatch {
            what: "PF contacts (3 columns each) of the grip matrix",
            expected: grip.ncols(),
            got: 3 * contacts.len(),
        });
    }
    if lambda.len() != grip.internal_dim() {
        return Err(StabilityError::DimensionMismatch {
            what: "internal force λ",
            expected: grip.internal_dim(),
            got: lambda.len(),
        });
    }
    let (pairs, e) = super::grip::squeeze_basis(contacts);
    let f_h = &grip.null * lambda;
    let svd = e.svd(true, true);
    let x = svd.solve(&f_h, 1e-12).map_err(|s| StabilityError::Solver {
        what: "pair squeeze least squares",
        status: s.to_string(),
    })?;
    Ok(pairs
        .iter()
        .zip(x.iter())
        .map(|(&(a, b), &force)| PairSqueeze { a, b, force })
        .collect())
}

#[cfg(test)]
#[path = "stability_tests.rs"]
mod tests;
