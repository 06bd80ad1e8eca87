//! Max-margin grasp forces, the Karlsruhe paper §6.1–6.3: friction pyramids (inscribed, n
//! facets; n = 4 is the paper's μ/√2), SF torsion, normal bounds and joint torque
//! limits as `H f ≥ g`; with `f = G⁺(−w) + N λ` each row k becomes
//! `(H N)_k λ ≥ g_k − (H G⁺(−w))_k`, and its distance in λ-space is
//!
//! ```text
//!     d_k(λ) = ((H N)_k λ + (H G⁺(−w))_k − g_k) / ‖(H N)_k‖ .
//! ```
//!
//! The paper maximises d(λ) = min_k d_k(λ) by Hooke–Jeeves (see
//! [`crate::grasp::hooke_jeeves`]); here it is solved exactly as the Chebyshev-centre
//! LP `max d s.t. d ≤ d_k(λ) ∀k` by the dense simplex of [`crate::grasp::lp`], with
//! clarabel as the reference ([`max_margin_clarabel`]). d is in newtons of λ-space
//! (N is orthonormal, so |Δλ| = |Δf|): every admissible force within d of f(λ*)
//! satisfies every constraint. Symbols: G, N, λ, H, g, d.
//!
//! The pyramid is an inner approximation of the Coulomb cone (the Karlsruhe paper §6.1),
//! so an infeasible pyramid LP does not mean an infeasible grasp:
//! [`confirm_with_exact_cones`] asks the exact-cone solver of
//! [`crate::grasp::min_normal`] before "infeasible" is said, and refines the pyramid
//! when the cones admit a force.

use crate::grasp::conic::{self, Profile, Status};
use crate::grasp::gfo::{
    build_rows, lambda_rows, null_row_major, particular_checked, validate, GfoError, GfoMethod,
    GfoProblem, GfoSolution, Pyramids, Row, SolveStatus,
};
use crate::grasp::lp::{DenseLp, LpStatus};
use crate::grasp::min_normal::{MinNormalMethod, MinNormalSolver};
use nalgebra::DVector;

/// Rows whose λ-coefficients are smaller than this (relative) do not depend on λ.
const CONST_ROW_TOL: f64 = 1e-12;

/// The Chebyshev-centre LP of the Karlsruhe paper §6.3, with reusable buffers: after the
/// first solve of a given size, [`MaxMarginSolver::solve_lambda`] does not allocate.
#[derive(Debug, Clone)]
pub struct MaxMarginSolver {
    /// Number of friction-pyramid facets (≥ 3; 4 = the paper's μ/√2, 8 is tighter).
    pub facets: usize,
    /// Whether the pyramids are the circumscribed ones (faces `u_k·f_t ≤ μ f_n`,
    /// which contain the exact cone: [`crate::grasp::certificate`]) instead of
    /// the inscribed ones.
    circumscribed: bool,
    pub(crate) rows: Vec<Row>,
    pub(crate) a: Vec<f64>,
    pub(crate) c: Vec<f64>,
    lp_a: Vec<f64>,
    lp_b: Vec<f64>,
    lp_c: Vec<f64>,
    lp_row: Vec<usize>,
    /// The dual simplex's start ([`MaxMarginSolver::crash_basis`]) and the
    /// orthonormal span of its rows' λ-parts.
    start: Vec<usize>,
    span: Vec<f64>,
    /// The crash basis's keys: ĉ_j of each LP row not yet tried, +∞ once tried.
    key: Vec<f64>,
    /// Whether the LP's duals are those of an optimum with d < 0 on the rows
    /// as built (see [`MaxMarginSolver::infeasible_weights`]).
    infeasible_duals: bool,
    pub(crate) f0: Vec<f64>,
    pub(crate) norms: Vec<f64>,
    /// N row-major (n × L).
    pub(crate) null_rm: Vec<f64>,
    lambda: Vec<f64>,
    margin: f64,
    lp: DenseLp,
}

impl MaxMarginSolver {
    /// A solver with `facets`-sided pyramids.
    pub fn new(facets: usize) -> Self {
        Self {
            facets: facets.max(3),
            circumscribed: false,
            rows: Vec::new(),
            a: Vec::new(),
            c: Vec::new(),
            lp_a: Vec::new(),
            lp_b: Vec::new(),
            lp_c: Vec::new(),
            lp_row: Vec::new(),
            start: Vec::new(),
            span: Vec::new(),
            key: Vec::new(),
            infeasible_duals: false,
            f0: Vec::new(),
            norms: Vec::new(),
            null_rm: Vec::new(),
            lambda: Vec::new(),
            margin: f64::NAN,
            lp: DenseLp::new(0, 0),
        }
    }

    /// A solver over the circumscribed `facets`-sided pyramids: each face
    /// `u_k·f_t ≤ μ cos(π/n) f_n` of the inscribed one with the coefficient
    /// μ ‖u_k‖ instead (μ to rounding, so that the face holds on the exact
    /// cone however the directions u_k were rounded). Its LP has no interior
    /// point wherever the exact cones have none but a few on their boundary,
    /// and d* < 0 is then a Farkas certificate ([`crate::grasp::certificate`]).
    pub fn circumscribed(facets: usize) -> Self {
        Self {
            circumscribed: true,
            ..Self::new(facets)
        }
    }

    /// Maximises the margin and returns the force at the Chebyshev centre
    /// (`objective` = d, N).
    pub fn solve(&mut self, p: &GfoProblem<'_>) -> Result<GfoSolution, GfoError> {
        let d = self.solve_lambda(p, None)?;
        let lambda = DVector::from_column_slice(&self.lambda);
        let f = DVector::from_column_slice(&self.f0) + &p.grip.null * &lambda;
        Ok(GfoSolution::from_force(
            p,
            f,
            d,
            GfoMethod::MaxMarginLp,
            SolveStatus::Optimal,
        ))
    }

    /// Whether the pyramids are the circumscribed ones
    /// ([`MaxMarginSolver::circumscribed`]).
    pub(crate) fn is_circumscribed(&self) -> bool {
        self.circumscribed
    }

    /// λ* of the last solve.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// Simplex pivots of the last LP solve.
    pub fn lp_pivots(&self) -> usize {
        self.lp.pivots()
    }

    /// d(λ*) of the last solve (N).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Builds `H N λ + c ≥ 0` (rows, `a`, `c`, f₀) for `p` into the buffers.
    pub(crate) fn build(&mut self, p: &GfoProblem<'_>) -> Result<(), GfoError> {
        validate(p)?;
        particular_checked(p, &mut self.f0)?;
        null_row_major(p, &mut self.null_rm);
        self.fill_rows(p);
        Ok(())
    }

    /// [`MaxMarginSolver::build`] for a `p` already validated, with its f₀
    /// ([`particular_checked`]) and N row-major ([`null_row_major`]) as the
    /// caller (the barrier) has them.
    pub(crate) fn build_shared(&mut self, p: &GfoProblem<'_>, f0: &[f64], null_rm: &[f64]) {
        self.f0.clear();
        self.f0.extend_from_slice(f0);
        self.null_rm.clear();
        self.null_rm.extend_from_slice(null_rm);
        self.fill_rows(p);
    }

    /// The rows and their λ-space form from `self.f0` and `self.null_rm`.
    fn fill_rows(&mut self, p: &GfoProblem<'_>) {
        self.infeasible_duals = false;
        let pyramids = if self.circumscribed {
            Pyramids::Circumscribed(self.facets)
        } else {
            Pyramids::Inscribed(self.facets)
        };
        build_rows(p, pyramids, &mut self.rows);
        let l = p.grip.internal_dim();
        let m = self.rows.len();
        lambda_rows(
            p,
            &self.rows,
            &self.f0,
            &self.null_rm,
            &mut self.a,
            &mut self.c,
        );
        self.norms.clear();
        self.norms.resize(m, 0.0);
        if l == 0 {
            return;
        }
        // L a literal up to seven, as in `chebyshev_built`.
        match l {
            1 => row_norms(&self.rows, &self.a, &mut self.norms, 1),
            2 => row_norms(&self.rows, &self.a, &mut self.norms, 2),
            3 => row_norms(&self.rows, &self.a, &mut self.norms, 3),
            4 => row_norms(&self.rows, &self.a, &mut self.norms, 4),
            5 => row_norms(&self.rows, &self.a, &mut self.norms, 5),
            6 => row_norms(&self.rows, &self.a, &mut self.norms, 6),
            7 => row_norms(&self.rows, &self.a, &mut self.norms, 7),
            _ => row_norms(&self.rows, &self.a, &mut self.norms, l),
        }
    }

    /// Solves the Chebyshev LP; the optional `d_cap` bounds d from above (used by
    /// the barrier warm start when the margin is unbounded). Returns d*.
    pub fn solve_lambda(
        &mut self,
        p: &GfoProblem<'_>,
        d_cap: Option<f64>,
    ) -> Result<f64, GfoError> {
        match self.chebyshev(p, d_cap)? {
            Ok(d) => Ok(d),
            Err((k, violation)) => Err(infeasible(p, &self.rows[k], violation)),
        }
    }

    /// [`MaxMarginSolver::solve_lambda`] without building its error: an
    /// infeasible LP is `Ok(Err((row, violation)))`, the row violated most (so
    /// that a caller which only needs the verdict allocates nothing).
    pub(crate) fn chebyshev(
        &mut self,
        p: &GfoProblem<'_>,
        d_cap: Option<f64>,
    ) -> Result<Result<f64, (usize, f64)>, GfoError> {
        self.build(p)?;
        self.chebyshev_built(p, d_cap)
    }

    /// [`MaxMarginSolver::chebyshev`] on the rows of the last
    /// [`MaxMarginSolver::build`], which must have been for `p` (the barrier
    /// builds them for its start and solves this LP on them without building
    /// them again).
    pub(crate) fn chebyshev_built(
        &mut self,
        p: &GfoProblem<'_>,
        d_cap: Option<f64>,
    ) -> Result<Result<f64, (usize, f64)>, GfoError> {
        // With L a literal in each arm up to seven (the dual simplex's own
        // limit, L + 1 ≤ 8), so that the row loops over λ unroll; a run-time
        // value beyond.
        match p.grip.internal_dim() {
            1 => self.chebyshev_of(d_cap, 1),
            2 => self.chebyshev_of(d_cap, 2),
            3 => self.chebyshev_of(d_cap, 3),
            4 => self.chebyshev_of(d_cap, 4),
            5 => self.chebyshev_of(d_cap, 5),
            6 => self.chebyshev_of(d_cap, 6),
            7 => self.chebyshev_of(d_cap, 7),
            l => self.chebyshev_of(d_cap, l),
        }
    }

    /// [`MaxMarginSolver::chebyshev_built`] for L = `l`.
    #[inline(always)]
    fn chebyshev_of(
        &mut self,
        d_cap: Option<f64>,
        l: usize,
    ) -> Result<Result<f64, (usize, f64)>, GfoError> {
        let m = self.rows.len();
        let nv = l + 1;
        let cap_rows = m + 1;
        if self.lp.capacity().0 < cap_rows || self.lp.capacity().1 < nv {
            self.lp = DenseLp::new(cap_rows, nv);
        }
        self.infeasible_duals = false;
        let scale = self.force_scale();
        // The rows (−a_k/‖a_k‖, 1) ≤ c_k/‖a_k‖, written in place, one pass;
        // a row independent of λ (norm 0) is not an LP row.
        let Self {
            a,
            c,
            norms,
            lp_a,
            lp_b,
            lp_row,
            ..
        } = self;
        lp_a.resize(m * nv, 0.0);
        lp_b.resize(m, 0.0);
        lp_row.resize(m, 0);
        let mut rows = 0;
        let mut out = lp_a
            .chunks_exact_mut(nv)
            .zip(lp_b.iter_mut())
            .zip(lp_row.iter_mut());
        for (k, (&ck, &norm)) in c.iter().zip(norms.iter()).enumerate() {
            if norm == 0.0 {
                if violates_constant(ck, scale) {
                    return Ok(Err((k, -ck)));
                }
                continue;
            }
            let ((o, bo), ro) = out.next().expect("an LP row for each row");
            let inv = 1.0 / norm;
            for (oq, v) in o.iter_mut().zip(&a[k * l..(k + 1) * l]) {
                *oq = -v * inv;
            }
            o[l] = 1.0;
            *bo = ck * inv;
            *ro = k;
            rows += 1;
        }
        self.lp_a.truncate(rows * nv);
        self.lp_b.truncate(rows);
        self.lp_row.truncate(rows);
        if l == 0 {
            // No internal force: f = f₀ is the only equilibrium force; its margin
            // is its smallest distance to a face in force space.
            self.lambda.clear();
            let d = self
                .rows
                .iter()
                .zip(&self.c)
                .map(|(r, c)| c / r.h.iter().map(|v| v * v).sum::<f64>().sqrt())
                .fold(f64::INFINITY, f64::min);
            self.margin = d.min(d_cap.unwrap_or(f64::INFINITY));
            return Ok(Ok(self.margin));
        }
        if let Some(cap) = d_cap {
            self.lp_a.extend(std::iter::repeat_n(0.0, l));
            self.lp_a.push(1.0);
            self.lp_b.push(cap);
        }
        self.lp_c.clear();
        self.lp_c.resize(nv, 0.0);
        self.lp_c[l] = 1.0;
        // With the cap, the dual simplex starts from the cap row and L rows
        // that make the basis nonsingular (dual feasible: y = e_cap), taken
        // greedily from those violated most at λ = 0 (smallest ĉ_k); without
        // it, or where no such rows are found, the two-phase method.
        let status = if d_cap.is_some() && self.crash_basis(l) {
            self.lp
                .solve_from(&self.lp_a, &self.lp_b, &self.lp_c, &self.start)
        } else {
            self.lp.solve(&self.lp_a, &self.lp_b, &self.lp_c)
        }
        .map_err(|e| GfoError::Solver {
            status: e.to_string(),
        })?;
        match status {
            LpStatus::Optimal => {}
            LpStatus::Unbounded => return Err(GfoError::Unbounded),
            other => {
                return Err(GfoError::Solver {
                    status: format!("dense simplex: {other:?}"),
                })
            }
        }
        let x = self.lp.x();
        self.lambda.clear();
        self.lambda.extend_from_slice(&x[..l]);
        let d = x[l];
        self.margin = d;
        if d < -1e-12 * scale {
            self.infeasible_duals = true;
            // Name the active constraint violated most, in its own units.
            // (All rows if rounding left no active row with a positive multiplier.)
            let lambda = &self.lambda[..l];
            let (mut active, mut active_v, mut any, mut any_v) = (0, 0.0, 0, 0.0);
            for (&k, &yj) in self.lp_row.iter().zip(self.lp.duals()) {
                let viol = -(dot(&self.a[k * l..(k + 1) * l], lambda) + self.c[k]);
                // Selects, not branches (which of ~30 rows wins is data).
                let better = (yj > 0.0) & (viol > active_v);
                active = if better { k } else { active };
                active_v = if better { viol } else { active_v };
                let worse = viol > any_v;
                any = if worse { k } else { any };
                any_v = if worse { viol } else { any_v };
            }
            let worst = if active_v > 0.0 {
                (active, active_v)
            } else {
                (any, any_v)
            };
            return Ok(Err(worst));
        }
        Ok(Ok(d))
    }

    /// The dual simplex's start for the capped Chebyshev LP in `lp_a`/`lp_b`
    /// (its last row the cap): the cap and, in `start`, L rows whose
    /// λ-parts are independent, each the one with the smallest right-hand
    /// side ĉ_k among the rows whose λ-part keeps at least 0.1 of its length
    /// off the span of those taken (the λ-parts are unit vectors). False if
    /// there are no L such rows.
    #[inline(always)]
    fn crash_basis(&mut self, l: usize) -> bool {
        let rows = self.lp_b.len() - 1;
        // The rows in ascending order of ĉ_k (ties by index), taken greedily:
        // each the first smallest key of a scan (branch-free, where a sorted
        // insertion mispredicts), its key then set to +∞. Usually L + 1 scans.
        self.key.clear();
        self.key.extend_from_slice(&self.lp_b[..rows]);
        // Orthonormal basis of the λ-parts taken so far, row-major.
        self.start.clear();
        self.span.clear();
        for _ in 0..rows {
            let (mut j, mut best) = (usize::MAX, f64::INFINITY);
            for (i, &ki) in self.key.iter().enumerate() {
                let less = ki < best;
                best = if less { ki } else { best };
                j = if less { i } else { j };
            }
            if j == usize::MAX {
                break;
            }
            self.key[j] = f64::INFINITY;
            if self.independent(j, l) {
                self.take(j, l);
                if self.start.len() == l {
                    self.start.push(rows);
                    return true;
                }
            }
        }
        false
    }

    /// 1 + ‖f₀‖_∞: the scale of the rows' tolerances.
    fn force_scale(&self) -> f64 {
        1.0 + self.f0.iter().fold(0.0_f64, |s, v| s.max(v.abs()))
    }

    /// Whether LP row j's λ-part (a unit vector) keeps at least 0.1 of its
    /// length off the span of the rows [`MaxMarginSolver::crash_basis`] has
    /// taken.
    #[inline(always)]
    fn independent(&self, j: usize, l: usize) -> bool {
        let aj = &self.lp_a[j * (l + 1)..j * (l + 1) + l];
        let mut off2 = aj.iter().map(|v| v * v).sum::<f64>();
        for q in self.span.chunks_exact(l) {
            let d = dot(aj, q);
            off2 -= d * d;
        }
        off2 > 0.01
    }

    /// Takes LP row j into the crash basis: its λ-part off the span,
    /// normalised (Gram–Schmidt), joins the span.
    #[inline(always)]
    fn take(&mut self, j: usize, l: usize) {
        self.start.push(j);
        let base = self.span.len();
        self.span
            .extend_from_slice(&self.lp_a[j * (l + 1)..j * (l + 1) + l]);
        for k in 0..base / l {
            let d = (0..l)
                .map(|i| self.span[base + i] * self.span[k * l + i])
                .sum::<f64>();
            for i in 0..l {
                self.span[base + i] -= d * self.span[k * l + i];
            }
        }
        let norm = self.span[base..].iter().map(|v| v * v).sum::<f64>().sqrt();
        for v in &mut self.span[base..] {
            *v /= norm;
        }
    }

    /// The rows with positive weight, in `rows`, and their weights z_k > 0 on
    /// the built rows `a_k λ + c_k ≥ 0`, in `z`, from the multipliers y of the
    /// last Chebyshev LP, where it ended with d* < 0 on these rows:
    /// z_k = y_j / ‖a_k‖ for LP row j of row k, so that Σ z_k a_k = 0 and
    /// Σ z_k c_k = d* (Σ y_j = 1), to rounding (the cap row's multiplier is 0
    /// where d* < cap; a multiplier a rounding below 0 is taken as 0, and
    /// every row left out has weight 0). Where a row independent of λ was
    /// violated, that row alone with weight 1. False (both untouched)
    /// otherwise.
    pub(crate) fn infeasible_weights(&self, rows: &mut Vec<usize>, z: &mut Vec<f64>) -> bool {
        if self.infeasible_duals {
            // Only the LP's basic rows (at most L + 1) can have y_j > 0; the
            // cap row is not one of the rows. In ascending row order, as a
            // scan over all rows would give them.
            let duals = self.lp.duals();
            rows.clear();
            z.clear();
            for j in self.lp.basic_rows() {
                if j < self.lp_row.len() && duals[j] > 0.0 {
                    let k = self.lp_row[j];
                    let at = rows.partition_point(|&r| r < k);
                    rows.insert(at, k);
                    z.insert(at, duals[j] / self.norms[k]);
                }
            }
            return true;
        }
        let scale = self.force_scale();
        let m = self.rows.len();
        match (0..m).find(|&k| self.norms[k] == 0.0 && violates_constant(self.c[k], scale)) {
            Some(k) => {
                rows.clear();
                rows.push(k);
                z.clear();
                z.push(1.0);
                true
            }
            None => false,
        }
    }
}

/// ‖a_k‖ of each row's λ-part (a row-major, L = `l` ≥ 1 columns) into
/// `norms`, 0 for a row that does not depend on λ (below [`CONST_ROW_TOL`] of
/// ‖h_k‖): it holds or fails for every λ.
#[inline(always)]
fn row_norms(rows: &[Row], a: &[f64], norms: &mut [f64], l: usize) {
    for ((nk, r), ak) in norms.iter_mut().zip(rows).zip(a.chunks_exact(l)) {
        let hn2: f64 = r.h.iter().map(|v| v * v).sum();
        let norm2: f64 = ak.iter().map(|v| v * v).sum();
        let tol2 = CONST_ROW_TOL * CONST_ROW_TOL * hn2.max(1e-300);
        *nk = if norm2 <= tol2 { 0.0 } else { norm2.sqrt() };
    }
}

/// Whether a row that does not depend on λ (‖a_k‖ = 0), with constant c_k,
/// is violated beyond rounding (c_k < −1e-12 of `scale`,
/// [`MaxMarginSolver::force_scale`]): it fails for every λ, so no LP is
/// needed, and it is a certificate alone.
fn violates_constant(c: f64, scale: f64) -> bool {
    c < -1e-12 * scale
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn infeasible(p: &GfoProblem<'_>, r: &Row, violation: f64) -> GfoError {
    GfoError::Infeasible {
        contact: p.contacts[r.contact].name.clone(),
        constraint: r.kind,
        violation,
    }
}

/// Reference: the same Chebyshev LP solved by clarabel (interior point). Returns
/// `(d*, λ*)`.
pub fn max_margin_clarabel(
    p: &GfoProblem<'_>,
    facets: usize,
) -> Result<(f64, DVector<f64>), GfoError> {
    let mut s = MaxMarginSolver::new(facets);
    s.build(p)?;
    let l = p.grip.internal_dim();
    let mut rows = Vec::new();
    for k in 0..s.rows.len() {
        let ak = &s.a[k * l..(k + 1) * l];
        let norm = s.norms[k];
        if norm > 0.0 {
            rows.push((
                ak.iter().map(|v| -v / norm).collect::<Vec<_>>(),
                s.c[k] / norm,
            ));
        }
    }
    let m = rows.len();
    let nv = l + 1;
    // A x + s = b, s ≥ 0 with A row [−â_k, 1], b = ĉ_k; dense columns.
    let a = conic::dense(m, nv, |k, j| if j < l { rows[k].0[j] } else { 1.0 });
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let mut q = vec![0.0; nv];
    q[l] = -1.0;
    let sol = conic::Program::linear(&q, &a, &b, &[conic::nonneg(m)])
        .solve(Profile::NoPresolve)
        .map_err(|status| GfoError::Solver { status })?;
    match sol.status {
        Status::Solved => {}
        Status::Unbounded => return Err(GfoError::Unbounded),
        other => return Err(other.gfo_error()),
    }
    let x = &sol.x;
    Ok((x[l], DVector::from_column_slice(&x[..l])))
}

/// The finest pyramid [`confirm_with_exact_cones`] refines to.
pub const MAX_FACETS: usize = 256;

/// Runs `solve` with `facets`-sided pyramids. When it finds the pyramids
/// infeasible, the exact Coulomb cones are asked (least-normal-force SOCP): if they
/// admit no force either, the pyramid's error stands (confirmed); if they do, the
/// pyramid is refined (facets doubled, up to [`MAX_FACETS`]) until `solve`
/// succeeds, and the facets used are returned with its result. A grasp feasible
/// only on the cones' boundary, where no pyramid reaches, is
/// [`GfoError::PyramidInfeasible`].
pub fn confirm_with_exact_cones<T>(
    p: &GfoProblem<'_>,
    facets: usize,
    mut solve: impl FnMut(usize) -> Result<T, GfoError>,
) -> Result<(T, usize), GfoError> {
    let facets = facets.max(3);
    let first = match solve(facets) {
        Ok(t) => return Ok((t, facets)),
        Err(e @ GfoError::Infeasible { .. }) => e,
        Err(e) => return Err(e),
    };
    if MinNormalSolver::new(MinNormalMethod::Auto)
        .solve(p)
        .is_err()
    {
        return Err(first);
    }
    let mut n = facets;
    while n < MAX_FACETS {
        n = (2 * n).min(MAX_FACETS);
        match solve(n) {
            Ok(t) => return Ok((t, n)),
            Err(GfoError::Infeasible { .. }) => {}
            Err(e) => return Err(e),
        }
    }
    Err(GfoError::PyramidInfeasible {
        facets,
        tried: MAX_FACETS,
    })
}
