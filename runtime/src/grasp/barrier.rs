//! The λ-space fast path of `min_normal` (docs/design.md §4 and §7): minimise Σ f_n over
//! `f = G⁺(−w) + N λ` (the Karlsruhe paper §4.3) subject to the exact Coulomb cones
//! `|f_t| ≤ μ f_n`, SF torsion, normal bounds and joint torque limits, by a
//! log-barrier interior-point method with damped Newton steps on the L = dim ker G
//! unknowns λ (3 for three PF contacts, 6 for four).
//!
//! Barrier: `F_t(λ) = t Σ f_n − Σ_cones log(μ² f_n² − f_x² − f_y²) − Σ_rows log(h·f − g)`,
//! self-concordant with parameter ν = 2·#cones + #rows, so the damped step
//! `1/(1 + δ)` (δ the Newton decrement) stays inside the domain and no line search
//! with logarithms is needed; the duality gap of a centred point is ν/t.
//!
//! Start (strictly inside every cone and row; checked before the first Newton
//! step). First without an LP, along the squeeze: d = Nᵀ n̂ with n̂ the stacked
//! unit normals, so that N d is the internal force nearest to pressing every
//! contact along its normal and Σ f_n = Σ f₀,n + s ‖d‖² grows with s on the line
//! λ = s d. Where N d lies strictly inside every cone, μ f_n − ‖f_t‖ is concave
//! and increasing in s, so each cone holds exactly above the larger root of a
//! quadratic, and each row is a half-line in s; λ₀ is 5 % of the way into the
//! interval they leave, with the first gap estimated as Σ f_n(λ₀). Where N d
//! is not inside every cone or the interval is empty (the pairwise squeezes
//! are tried next, for three contacts), dense LPs ([`MaxMarginSolver`]),
//! each the Chebyshev LP of 8-facet pyramids with its margin d capped at 1 N.
//! First over the circumscribed pyramids (which contain the cones): where
//! d* < 0 and its multipliers check as a Farkas certificate
//! ([`crate::grasp::certificate`]) the problem is proved infeasible
//! ([`BarrierFailure::Infeasible`]), and the constraint violated most at its
//! Chebyshev point is the diagnosis (kept for [`BarrierMinNormal::diagnose`]);
//! where d* > 0 and its centre λ_c is strictly inside every cone and row, λ_c
//! starts the barrier. Otherwise the same LP over the inscribed pyramids (the
//! Karlsruhe paper §6.1): its centre (d > 0) lies strictly inside every
//! pyramid, hence cone, and row, and starts the barrier, the first gap
//! estimated as Σ f_n(λ_c). Where it has no interior point either, the problem
//! lies between the cones and the 8-facet pyramids, and the same two LPs are
//! solved over 16-facet pyramids, closer to the cones from both sides;
//! otherwise there is no interior start ([`BarrierFailure::NoInteriorStart`]:
//! the infeasible problems the certificates leave and those feasible only
//! outside the 16-facet pyramids go to the primal–dual path).
//!
//! t grows ×30 per stage with a predictor step along the central
//! path, taken together with the centring's last Newton step (one step
//! α d − t (1 − 1/30) H⁻¹ c on the same Hessian, halved as one). Once the relative gap is below [`POLISH_GAP`] the active-set polish
//! ([`Path::polish`]) takes the constraints the barrier's multipliers name as
//! active and solves their KKT conditions by Newton's method; its point is
//! accepted only as a checked KKT point of the whole problem (so optimal), and
//! otherwise the path goes on to ν/t ≤ 1e-8 Σ f_n. λ, the Hessian and its
//! Cholesky factor are fixed-size arrays of the const
//! dimension L ≤ 12 (up to six PF contacts). Buffers are sized on the first solve;
//! afterwards a solve does not allocate. See `docs/math/grasp_forces.md`.

use crate::contact::ContactModel;
use crate::grasp::certificate::Certificate;
use crate::grasp::gfo::{
    build_rows, lambda_rows, null_row_major, particular_checked, validate, ConstraintKind,
    GfoError, GfoProblem, Pyramids, Row,
};
use crate::grasp::grip::fill_squeeze_basis;
use crate::grasp::max_margin::MaxMarginSolver;
use nalgebra::DMatrix;

/// Centring-parameter growth per outer iteration.
const T_GROWTH: f64 = 30.0;
/// Relative duality gap at which the barrier stops.
const GAP_REL: f64 = 1e-8;
/// Newton-decrement² / 2 at which an intermediate centring stops.
const INNER_TOL: f64 = 1.0;
/// Newton-decrement² / 2 at which the final centring stops.
const FINAL_TOL: f64 = 1e-3;
/// Newton iterations per centring at most.
const MAX_NEWTON: usize = 60;
/// The cap on the margin d (N) of the Chebyshev LP that starts the barrier
/// where the squeeze cannot, and names the violated constraint where the
/// pyramids have no interior point (the diagnosis).
const DIAGNOSIS_CAP: f64 = 1.0;
/// Facets of the finer pyramids the LP start tries where the 8-facet ones
/// have no interior point and their circumscribed certificate proves nothing.
const FINE_FACETS: usize = 16;
/// Fraction of the way into the squeeze interval at which the barrier starts.
const SQUEEZE_THETA: f64 = 0.05;
/// Where the pairwise squeeze weights are taken in their feasible region (the
/// fractions of the way along the ratio w₁₂/w₁₃ and then along w₁₂, in log
/// scale), in the order tried: the middle first.
const PAIR_SQUEEZE_SPLITS: [(f64, f64); 5] = [
    (0.5, 0.5),
    (0.85, 0.5),
    (0.5, 0.85),
    (0.15, 0.5),
    (0.85, 0.15),
];

/// Relative duality gap ν/t at which the path stops to try the active-set
/// polish ([`Path::polish`]).
const POLISH_GAP: f64 = 1e-1;
/// A constraint is taken as active by the polish where its barrier multiplier
/// estimate contributes at least this fraction of ‖c‖ to the gradient.
const ACTIVE_RATIO: f64 = 0.2;
/// Newton iterations of the polish at most, per active set.
const POLISH_ITERS: usize = 8;
/// Active sets the polish tries at most (each change adds a violated
/// constraint or drops one with a negative multiplier).
const POLISH_TRIES: usize = 3;
/// Fraction of the way from the polished optimum back to the barrier's
/// interior point at which the answer is taken (strictly inside every cone),
/// at most.
const POLISH_PULL: f64 = 1e-6;
/// Σ f_n the pull back may add, relative to the optimum, at most.
const POLISH_EXCESS: f64 = 1e-11;

/// Why the fast path did not return an optimum.
#[derive(Debug, Clone, PartialEq)]
pub enum BarrierFailure {
    /// The problem itself is wrong (bad input, wrench out of range, …).
    Problem(GfoError),
    /// The fast path cannot start: the pyramid LPs (8 and 16 facets) have no
    /// strictly interior point (the exact cones may still be feasible: use the
    /// general solver).
    NoInteriorStart,
    /// Proved infeasible: the LP over the circumscribed pyramids (valid for the
    /// exact cones) is infeasible, by a Farkas certificate checked on its rows.
    Infeasible,
    /// Newton's method lost strict feasibility or did not converge.
    Numerical,
    /// More than 12 internal-force dimensions (the fixed-size capacity).
    Capacity,
}

/// Barrier-method workspace.
#[derive(Debug, Clone)]
pub struct BarrierMinNormal {
    /// The 8-facet pyramids' Chebyshev LPs: `warm` over the inscribed ones
    /// (its centre starts the barrier), `outer` over the circumscribed ones
    /// (its d* < 0 proves infeasibility, and its Chebyshev point is the
    /// diagnosis).
    warm: MaxMarginSolver,
    outer: MaxMarginSolver,
    /// The same over [`FINE_FACETS`]-facet pyramids, for the problems the
    /// 8-facet ones neither start nor prove infeasible.
    fine: MaxMarginSolver,
    fine_outer: MaxMarginSolver,
    /// Whether `warm` and `outer` hold the rows of the last solve's problem.
    warm_built: bool,
    outer_built: bool,
    /// The diagnosis as the last solve's start found it: (contact, the
    /// constraint violated most at the Chebyshev point of the pyramids that
    /// have no interior point, by how much).
    diagnosis: Option<(usize, ConstraintKind, f64)>,
    certificate: Certificate,
    f0: Vec<f64>,
    /// N row-major (n × L).
    null_rm: Vec<f64>,
    /// The pairwise squeeze basis E ([`fill_squeeze_basis`]) and Nᵀ of its
    /// three columns (3 × L), for [`BarrierMinNormal::pair_squeezes`].
    squeeze_e: DMatrix<f64>,
    pair_dirs: Vec<f64>,
    rows: Vec<Row>,
    a: Vec<f64>,
    c: Vec<f64>,
    /// (offset of the contact block, μ) of each cone.
    cones: Vec<(usize, f64)>,
    obj: Vec<f64>,
    obj0: f64,
    lambda: Vec<f64>,
    dir: Vec<f64>,
    f: Vec<f64>,
    df: Vec<f64>,
    slack: Vec<f64>,
    trial_slack: Vec<f64>,
    /// Per cone, the constant Hessian of its quadratic in λ (L × L).
    cone_hess: Vec<f64>,
    /// Σ f_n at the last solution.
    pub objective: f64,
    /// Newton steps of the last solve.
    pub newton_steps: usize,
    /// Dense LPs the last solve's start needed: 0 (the squeeze start), 1 (the
    /// pyramids' Chebyshev centre), 2 (the pyramids without an interior
    /// point, and the circumscribed pyramids' LP), 3 (then the
    /// [`FINE_FACETS`]-facet pyramids' centre) or 4 (they too without an
    /// interior point, and their circumscribed LP).
    pub start_lps: usize,
    /// Whether the last solve ended by the active-set polish (otherwise by
    /// following the path to the final gap).
    pub polished: bool,
}

impl Default for BarrierMinNormal {
    fn default() -> Self {
        Self::new()
    }
}

impl BarrierMinNormal {
    /// An empty workspace.
    pub fn new() -> Self {
        Self {
            warm: MaxMarginSolver::new(8),
            outer: MaxMarginSolver::circumscribed(8),
            fine: MaxMarginSolver::new(FINE_FACETS),
            fine_outer: MaxMarginSolver::circumscribed(FINE_FACETS),
            warm_built: false,
            outer_built: false,
            diagnosis: None,
            certificate: Certificate::default(),
            f0: Vec::new(),
            null_rm: Vec::new(),
            squeeze_e: DMatrix::zeros(0, 0),
            pair_dirs: Vec::new(),
            rows: Vec::new(),
            a: Vec::new(),
            c: Vec::new(),
            cones: Vec::new(),
            obj: Vec::new(),
            obj0: 0.0,
            lambda: Vec::new(),
            dir: Vec::new(),
            f: Vec::new(),
            df: Vec::new(),
            slack: Vec::new(),
            trial_slack: Vec::new(),
            cone_hess: Vec::new(),
            objective: f64::NAN,
            newton_steps: 0,
            start_lps: 0,
            polished: false,
        }
    }

    /// λ of the last solution.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// f = f₀ + N λ of the last solution (contact-frame components).
    pub fn force(&self) -> &[f64] {
        &self.f
    }

    /// Minimises Σ f_n; returns it.
    pub fn solve(&mut self, p: &GfoProblem<'_>) -> Result<f64, BarrierFailure> {
        self.warm_built = false;
        self.outer_built = false;
        self.diagnosis = None;
        validate(p).map_err(BarrierFailure::Problem)?;
        self.solve_validated(p)
    }

    /// [`BarrierMinNormal::solve`] for a `p` the caller has validated
    /// ([`validate`]).
    pub(crate) fn solve_validated(&mut self, p: &GfoProblem<'_>) -> Result<f64, BarrierFailure> {
        self.warm_built = false;
        self.outer_built = false;
        self.diagnosis = None;
        particular_checked(p, &mut self.f0).map_err(BarrierFailure::Problem)?;
        let fmin_sum: f64 = p.limits.iter().map(|l| l.f_min).sum();
        let wscale = p.wrench.force.norm() + p.wrench.moment.norm() / 0.05;
        let cap = (wscale + fmin_sum).max(1e-3);
        let l = p.grip.internal_dim();
        let n = p.grip.ncols();
        // Problem data in λ-space: the linear rows (torsion, normal bounds, joint
        // torques; f_n ≥ 0 only where no cone implies it), a_k · λ + c_k ≥ 0.
        build_rows(p, Pyramids::None, &mut self.rows);
        null_row_major(p, &mut self.null_rm);
        lambda_rows(
            p,
            &self.rows,
            &self.f0,
            &self.null_rm,
            &mut self.a,
            &mut self.c,
        );
        let m = self.rows.len();
        self.cones.clear();
        self.obj.clear();
        self.obj.resize(l, 0.0);
        self.obj0 = 0.0;
        for (i, ct) in p.contacts.iter().enumerate() {
            let off = p.grip.offsets[i];
            let ni = off + ct.model.normal_index();
            if ct.model != ContactModel::P {
                self.cones.push((off, ct.mu));
            }
            self.obj0 += self.f0[ni];
            for q in 0..l {
                self.obj[q] += p.grip.null[(ni, q)];
            }
        }
        self.dir.resize(l, 0.0);
        self.lambda.resize(l, 0.0);
        self.f.resize(n, 0.0);
        self.df.resize(n, 0.0);
        self.slack.resize(m, 0.0);
        self.trial_slack.resize(m, 0.0);
        self.cone_hess.resize(self.cones.len() * l * l, 0.0);
        self.start_lps = 0;
        self.polished = false;
        let start_gap = match self.squeeze_start(p, l, cap) {
            Some(gap) => Some(gap),
            None => self.lp_start(p, l)?,
        };
        self.newton_steps = 0;

        if l > 0 {
            let nu = (2 * self.cones.len() + m) as f64;
            let abs_tol = 1e-12 * (1.0 + cap);
            let obj = self.obj0 + dot(&self.obj, &self.lambda);
            let t0 = nu / start_gap.unwrap_or(obj.abs()).max(abs_tol);
            let mut path = Path {
                f0: &self.f0,
                null: &self.null_rm,
                a: &self.a,
                c: &self.c,
                cones: &self.cones,
                obj: &self.obj,
                obj0: self.obj0,
                f: &mut self.f,
                df: &mut self.df,
                slack: &mut self.slack,
                trial_slack: &mut self.trial_slack,
                cone_hess: &mut self.cone_hess,
                steps: 0,
                polished: false,
            };
            let lam = &mut self.lambda;
            let r = match l {
                1 => path.run::<1>(lam, t0, nu, abs_tol),
                2 => path.run::<2>(lam, t0, nu, abs_tol),
                3 => path.run::<3>(lam, t0, nu, abs_tol),
                4 => path.run::<4>(lam, t0, nu, abs_tol),
                5 => path.run::<5>(lam, t0, nu, abs_tol),
                6 => path.run::<6>(lam, t0, nu, abs_tol),
                7 => path.run::<7>(lam, t0, nu, abs_tol),
                8 => path.run::<8>(lam, t0, nu, abs_tol),
                9 => path.run::<9>(lam, t0, nu, abs_tol),
                10 => path.run::<10>(lam, t0, nu, abs_tol),
                11 => path.run::<11>(lam, t0, nu, abs_tol),
                12 => path.run::<12>(lam, t0, nu, abs_tol),
                _ => Err(BarrierFailure::Capacity),
            };
            self.newton_steps = path.steps;
            self.polished = path.polished;
            r?;
        }
        if l == 0 {
            // No internal force: the particular solution is the only one.
            self.f.copy_from_slice(&self.f0);
        }
        self.objective = self.obj0 + dot(&self.obj, &self.lambda);
        Ok(self.objective)
    }

    /// The start without an LP: along a squeeze λ = s d. First d = Nᵀ n̂ (n̂
    /// the stacked unit normals, so N d is the internal force closest to
    /// pressing every contact along its normal, and Σ f_n = obj₀ + s ‖d‖²
    /// grows with s); where that fails, for three contacts, up to five
    /// combinations of the pairwise squeezes that lie strictly inside every
    /// cone ([`BarrierMinNormal::pair_squeeze`]). When N d lies strictly
    /// inside every cone, each cone holds exactly for s above one root of a
    /// quadratic and each row is a half-line in s; λ₀ is taken a fraction of
    /// the way into the interval they leave, and checked. Returns the gap
    /// estimate for the first centring parameter, or `None` (no such
    /// interval: the LPs decide).
    fn squeeze_start(&mut self, p: &GfoProblem<'_>, l: usize, cap: f64) -> Option<f64> {
        self.dir.copy_from_slice(&self.obj);
        if let Some(gap) = self.squeeze_along(l, cap) {
            return Some(gap);
        }
        let intervals = self.pair_squeezes(p, l)?;
        for (fq, fw) in PAIR_SQUEEZE_SPLITS {
            if !self.pair_squeeze(intervals, l, fq, fw) {
                return None;
            }
            if let Some(gap) = self.squeeze_along(l, cap) {
                return Some(gap);
            }
        }
        None
    }

    /// The squeeze start along the direction d in `self.dir` (see
    /// [`BarrierMinNormal::squeeze_start`]), with L a constant in each arm up
    /// to six (so the loops over λ unroll), a run-time value beyond.
    fn squeeze_along(&mut self, l: usize, cap: f64) -> Option<f64> {
        match l {
            1 => self.squeeze_along_of(1, cap),
            2 => self.squeeze_along_of(2, cap),
            3 => self.squeeze_along_of(3, cap),
            4 => self.squeeze_along_of(4, cap),
            5 => self.squeeze_along_of(5, cap),
            6 => self.squeeze_along_of(6, cap),
            _ => self.squeeze_along_of(l, cap),
        }
    }

    /// [`BarrierMinNormal::squeeze_along`] for L = `l`.
    #[inline(always)]
    fn squeeze_along_of(&mut self, l: usize, cap: f64) -> Option<f64> {
        let (lo, hi) = self.squeeze_interval(l)?;
        let dir = &self.dir[..l];
        let dd = dot(dir, dir);
        let width = if hi.is_finite() {
            hi - lo
        } else {
            lo.abs() + cap / dd.sqrt()
        };
        let s = lo + SQUEEZE_THETA * width;
        if !(s > lo && s < hi) {
            return None;
        }
        for (x, d) in self.lambda[..l].iter_mut().zip(dir) {
            *x = s * d;
        }
        // Strictly inside every cone and row at λ₀ (checked, not assumed), f
        // there as f₀ + s N d (N d is in `df`).
        for ((fi, f0i), dfi) in self.f.iter_mut().zip(&self.f0).zip(&self.df) {
            *fi = f0i + s * dfi;
        }
        if !strictly_feasible(&self.f, &self.cones, &self.a, &self.c, &self.lambda[..l]) {
            return None;
        }
        let obj = self.obj0 + s * dot(&self.obj[..l], dir);
        Some(obj.abs())
    }

    /// For three contacts with friction: the internal forces strictly inside
    /// every cone made of the three pairwise squeezes. Squeeze (i, j) presses
    /// the two contacts together along the line through them (no net force,
    /// no moment); with weights w_ij > 0, contact i's force is
    /// w_ij u_ij + w_ik u_ik, inside its cone exactly for the ratio w_ij / w_ik
    /// in an open interval (the segment from u_ij to u_ik meets the convex cone
    /// in a segment). Keeps Nᵀ of each unit squeeze in `self.pair_dirs` (pairs
    /// 12, 13, 23) and returns the three intervals, of w₁₂/w₁₃, w₁₂/w₂₃ and
    /// w₁₃/w₂₃; `None` where there are not three contacts with friction or a
    /// contact's interval is empty.
    fn pair_squeezes(&mut self, p: &GfoProblem<'_>, l: usize) -> Option<[(f64, f64); 3]> {
        let [c1, c2, c3] = p.contacts else {
            return None;
        };
        if l == 0 || self.null_rm.len() != self.f0.len() * l {
            return None;
        }
        let cs = [c1, c2, c3];
        if cs.iter().any(|c| c.model == ContactModel::P) {
            return None;
        }
        // The squeeze basis E: column k the unit squeeze of pair k (12, 13,
        // 23), contact-frame components. u[i][j]: contact i's force of the
        // squeeze (i, j) (zero for coincident contacts, which no cone holds).
        fill_squeeze_basis(p.contacts, &mut self.squeeze_e);
        let e = &self.squeeze_e;
        let mut u = [[nalgebra::Vector3::zeros(); 3]; 3];
        for (k, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            for (a, b) in [(i, j), (j, i)] {
                let off = p.grip.offsets[a];
                u[a][b] = nalgebra::Vector3::new(e[(off, k)], e[(off + 1, k)], e[(off + 2, k)]);
            }
        }
        // The ratio w_ij / w_ik = (1 − t) / t for g(t) = u_ij + t (u_ik − u_ij)
        // inside contact i's cone.
        let ratio = |i: usize, j: usize, k: usize| -> Option<(f64, f64)> {
            let (t_lo, t_hi) = cone_segment(&u[i][j], &u[i][k], cs[i].mu)?;
            let r = |t: f64| {
                if t <= 0.0 {
                    f64::INFINITY
                } else {
                    (1.0 - t) / t
                }
            };
            Some((r(t_hi), r(t_lo)))
        };
        let intervals = [ratio(0, 1, 2)?, ratio(1, 0, 2)?, ratio(2, 0, 1)?];
        // Nᵀ of each column of E.
        self.pair_dirs.clear();
        self.pair_dirs.resize(3 * l, 0.0);
        for (k, dk) in self.pair_dirs.chunks_exact_mut(l).enumerate() {
            for (r, row) in self.null_rm.chunks_exact(l).enumerate() {
                let ek = e[(r, k)];
                if ek != 0.0 {
                    for (d, nk) in dk.iter_mut().zip(row) {
                        *d += ek * nk;
                    }
                }
            }
        }
        Some(intervals)
    }

    /// d = Σ w_ij Nᵀ v_ij in `self.dir` for weights in the region the three
    /// intervals of [`BarrierMinNormal::pair_squeezes`] leave: with w₂₃ = 1,
    /// w₁₂/w₂₃ ∈ r₂, w₁₃/w₂₃ ∈ r₃ and w₁₂/w₁₃ ∈ r₁ — a box and a band in
    /// (ln w₁₂, ln w₁₃) — the point a fraction `fq` of the way along q =
    /// w₁₂/w₁₃ and then `fw` along w₁₂, in log scale. False where the region
    /// is empty.
    fn pair_squeeze(&mut self, [r1, r2, r3]: [(f64, f64); 3], l: usize, fq: f64, fw: f64) -> bool {
        let Some(q) = geometric_point((r1.0.max(r2.0 / r3.1), r1.1.min(r2.1 / r3.0)), fq) else {
            return false;
        };
        let Some(w12) = geometric_point((r2.0.max(q * r3.0), r2.1.min(q * r3.1)), fw) else {
            return false;
        };
        let w = [w12, w12 / q, 1.0];
        self.dir.fill(0.0);
        for (wk, dk) in w.iter().zip(self.pair_dirs.chunks_exact(l)) {
            for (d, v) in self.dir.iter_mut().zip(dk) {
                *d += wk * v;
            }
        }
        self.dir.iter().all(|d| d.is_finite())
    }

    /// The open interval of s for which f₀ + s N d is strictly inside every cone
    /// and row ([`BarrierMinNormal::squeeze_start`]); `None` if N d is not strictly
    /// inside every cone or the interval is empty.
    #[inline(always)]
    fn squeeze_interval(&mut self, l: usize) -> Option<(f64, f64)> {
        if l == 0 {
            return None;
        }
        let dir = &self.dir[..l];
        for (dfi, row) in self.df.iter_mut().zip(self.null_rm.chunks_exact(l)) {
            *dfi = dot(row, dir);
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for &(off, mu) in &self.cones {
            let (vx, vy, vn) = (self.df[off], self.df[off + 1], mu * self.df[off + 2]);
            let (fx, fy, fnn) = (self.f0[off], self.f0[off + 1], mu * self.f0[off + 2]);
            // q(s) = a s² + 2 b s + c = (μ f_n)² − f_x² − f_y² along the line.
            let a = vn * vn - vx * vx - vy * vy;
            if !(vn > 0.0 && a > 1e-9 * vn * vn) {
                return None;
            }
            let b = fnn * vn - fx * vx - fy * vy;
            let c = fnn * fnn - fx * fx - fy * fy;
            // With N d inside the cone, μ f_n − ‖f_t‖ is concave and increasing
            // in s: the cone holds above the larger root of q.
            let disc = (b * b - a * c).max(0.0);
            let root = if b <= 0.0 {
                (-b + disc.sqrt()) / a
            } else {
                c / (-b - disc.sqrt())
            };
            lo = lo.max(root);
        }
        for (ak, &ck) in self.a.chunks_exact(l).zip(&self.c) {
            let ad = dot(ak, dir);
            if ad > 0.0 {
                lo = lo.max(-ck / ad);
            } else if ad < 0.0 {
                hi = hi.min(ck / -ad);
            } else if ck.is_nan() || ck <= 0.0 {
                return None;
            }
        }
        (lo.is_finite() && lo < hi).then_some((lo, hi))
    }

    /// The start by LPs where the squeeze start has none. First the
    /// Chebyshev LP of the circumscribed 8-facet pyramids with d ≤
    /// [`DIAGNOSIS_CAP`]: where d* < 0 and its certificate checks, the problem
    /// is proved infeasible, and the constraint violated most at its
    /// Chebyshev point is the diagnosis (kept for
    /// [`BarrierMinNormal::diagnose`]); where d* > 0 and its centre λ_c is
    /// strictly inside every cone and row, it starts the barrier. Otherwise
    /// the same LP over the inscribed pyramids: its centre (d > 0) is
    /// strictly inside every pyramid, hence cone, and row, and starts the
    /// barrier; where it has none either, the problem lies between the cones
    /// and the 8-facet pyramids (its Chebyshev point is then the diagnosis),
    /// and the same two LPs are solved with [`FINE_FACETS`]-facet pyramids,
    /// closer to the cones from outside and from inside (μ cos(π/16) =
    /// 0.981 μ against 0.924 μ); otherwise there is no interior start.
    /// Returns the gap estimate Σ f_n(λ₀).
    fn lp_start(&mut self, p: &GfoProblem<'_>, l: usize) -> Result<Option<f64>, BarrierFailure> {
        for fine in [false, true] {
            let outer = if fine {
                &mut self.fine_outer
            } else {
                self.outer_built = true;
                &mut self.outer
            };
            outer.build_shared(p, &self.f0, &self.null_rm);
            self.start_lps += 1;
            match outer.chebyshev_built(p, Some(DIAGNOSIS_CAP)) {
                Ok(Ok(d)) if d > 0.0 => {
                    if let Some(gap) = self.start_at(l, fine, false) {
                        return Ok(Some(gap));
                    }
                }
                Ok(Ok(_)) => {}
                Ok(Err((k, violation))) => {
                    if self.certificate.certify(p, outer) {
                        // With 16 facets the diagnosis stays the 8-facet
                        // inscribed pyramids' (found below on the first pass),
                        // as `diagnose` finds it afresh.
                        if !fine {
                            let r = &outer.rows[k];
                            self.diagnosis = Some((r.contact, r.kind, violation));
                        }
                        return Err(BarrierFailure::Infeasible);
                    }
                }
                Err(e) => return Err(BarrierFailure::Problem(e)),
            }
            let inner = if fine {
                &mut self.fine
            } else {
                self.warm_built = true;
                &mut self.warm
            };
            inner.build_shared(p, &self.f0, &self.null_rm);
            self.start_lps += 1;
            match inner.chebyshev_built(p, Some(DIAGNOSIS_CAP)) {
                Ok(Ok(d)) if d > 0.0 => {
                    return self
                        .start_at(l, fine, true)
                        .map(Some)
                        .ok_or(BarrierFailure::NoInteriorStart);
                }
                Ok(Ok(_)) => {}
                Ok(Err((k, violation))) if !fine => {
                    let r = &inner.rows[k];
                    self.diagnosis = Some((r.contact, r.kind, violation));
                }
                Ok(Err(_)) => {}
                Err(e) => return Err(BarrierFailure::Problem(e)),
            }
        }
        Err(BarrierFailure::NoInteriorStart)
    }

    /// λ₀ = the last Chebyshev centre of the circumscribed (`inscribed`
    /// false) or inscribed pyramids, 8- or 16-facet (`fine`), if it is
    /// strictly inside every cone and row: the gap estimate Σ f_n(λ₀).
    fn start_at(&mut self, l: usize, fine: bool, inscribed: bool) -> Option<f64> {
        let mm = match (fine, inscribed) {
            (false, false) => &self.outer,
            (false, true) => &self.warm,
            (true, false) => &self.fine_outer,
            (true, true) => &self.fine,
        };
        self.lambda.clear();
        self.lambda.extend_from_slice(mm.lambda());
        self.strictly_inside(l)
            .then(|| (self.obj0 + dot(&self.obj, &self.lambda)).abs())
    }

    /// The diagnosis of an infeasible `p` ([`GfoError::Infeasible`]: the finger
    /// and constraint most violated at the Chebyshev point, d capped at 1 N,
    /// of the circumscribed 8-facet pyramids where they have no interior
    /// point, else of the inscribed ones, and by how much), solved in the
    /// kept [`MaxMarginSolver`]s (no new solver; its name is the only
    /// allocation). With `last`, `p` is the problem of the last
    /// [`BarrierMinNormal::solve`], whose rows the solvers hold if its start
    /// reached the LPs; otherwise they are built. Pyramid LPs that are both
    /// feasible after all are a solver error.
    pub(crate) fn diagnose(&mut self, p: &GfoProblem<'_>, last: bool) -> GfoError {
        let named = |(i, kind, violation): (usize, ConstraintKind, f64)| GfoError::Infeasible {
            contact: p.contacts[i].name.clone(),
            constraint: kind,
            violation,
        };
        if let (true, Some(d)) = (last, self.diagnosis) {
            return named(d);
        }
        for (mm, was_built) in [
            (&mut self.outer, &mut self.outer_built),
            (&mut self.warm, &mut self.warm_built),
        ] {
            let built = if last && *was_built {
                Ok(())
            } else {
                mm.build(p)
            };
            *was_built = last && built.is_ok();
            match built.and_then(|()| mm.chebyshev_built(p, Some(DIAGNOSIS_CAP))) {
                Err(e) => return e,
                Ok(Err((k, violation))) => {
                    let r = &mm.rows[k];
                    return named((r.contact, r.kind, violation));
                }
                Ok(Ok(_)) => {}
            }
        }
        GfoError::Solver {
            status: "the exact cones are reported infeasible, but the pyramid LPs have an interior point".into(),
        }
    }

    /// Whether f₀ + N λ is strictly inside every cone and row (f left at it).
    fn strictly_inside(&mut self, l: usize) -> bool {
        for (i, fi) in self.f.iter_mut().enumerate() {
            *fi = self.f0[i] + dot(&self.null_rm[i * l..(i + 1) * l], &self.lambda);
        }
        strictly_feasible(&self.f, &self.cones, &self.a, &self.c, &self.lambda)
    }
}

/// The open sub-interval of t ∈ [0, 1] where g(t) = a + t (b − a) is strictly
/// inside the cone μ g_z > ‖(g_x, g_y)‖ (the segment meets the convex cone in a
/// segment): where q(t) = (μ g_z)² − g_x² − g_y² > 0 with g_z > 0. `None` if
/// empty.
fn cone_segment(
    a: &nalgebra::Vector3<f64>,
    b: &nalgebra::Vector3<f64>,
    mu: f64,
) -> Option<(f64, f64)> {
    let d = b - a;
    // q(t) = qa t² + 2 qb t + qc.
    let qa = mu * mu * d.z * d.z - d.x * d.x - d.y * d.y;
    let qb = mu * mu * a.z * d.z - a.x * d.x - a.y * d.y;
    let qc = mu * mu * a.z * a.z - a.x * a.x - a.y * a.y;
    let inside = |t: f64| {
        let g = a + t * d;
        g.z > 0.0 && mu * g.z > (g.x * g.x + g.y * g.y).sqrt()
    };
    // The roots of q split [0, 1] into at most three pieces; the cone's part
    // is the one whose midpoint is inside.
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut n = 1;
    let disc = qb * qb - qa * qc;
    if qa != 0.0 && disc > 0.0 {
        let sq = disc.sqrt();
        for t in [(-qb - sq) / qa, (-qb + sq) / qa] {
            if t > 0.0 && t < 1.0 {
                cuts[n] = t;
                n += 1;
            }
        }
    } else if qa == 0.0 && qb != 0.0 {
        let t = -qc / (2.0 * qb);
        if t > 0.0 && t < 1.0 {
            cuts[n] = t;
            n += 1;
        }
    }
    cuts[n] = 1.0;
    cuts[1..n].sort_by(f64::total_cmp);
    (0..n)
        .map(|k| (cuts[k], cuts[k + 1]))
        .find(|&(lo, hi)| hi > lo && inside(0.5 * (lo + hi)))
}

/// The point lo^(1−f) hi^f of an interval in (0, ∞] (f = ½: its geometric
/// middle), with lo or hi taken as hi e⁻⁶ or lo e⁶ where it is 0 or infinite;
/// `None` if the interval is empty or not positive.
fn geometric_point((lo, hi): (f64, f64), f: f64) -> Option<f64> {
    const SPAN: f64 = 6.0;
    if lo.is_nan() || hi.is_nan() || lo >= hi || hi <= 0.0 {
        return None;
    }
    let (a, b) = match (lo > 0.0, hi.is_finite()) {
        (true, true) => (lo.ln(), hi.ln()),
        (true, false) => (lo.ln(), lo.ln() + SPAN),
        (false, true) => (hi.ln() - SPAN, hi.ln()),
        (false, false) => (-0.5 * SPAN, 0.5 * SPAN),
    };
    let m = (a + f * (b - a)).exp();
    (m.is_finite() && m > 0.0).then_some(m)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Whether the contact forces `f` (= f₀ + N λ) are strictly inside every cone
/// (`μ f_n > 0`, `(μ f_n)² − f_x² − f_y² > 0`) and λ strictly inside every row
/// `a_k · λ + c_k > 0` (`a` row-major, λ.len() columns; without internal forces,
/// λ empty, a row holds by its constant alone).
#[inline(always)]
fn strictly_feasible(
    f: &[f64],
    cones: &[(usize, f64)],
    a: &[f64],
    c: &[f64],
    lambda: &[f64],
) -> bool {
    let l = lambda.len();
    cones.iter().all(|&(off, mu)| {
        let u = mu * f[off + 2];
        u > 0.0 && u * u - f[off] * f[off] - f[off + 1] * f[off + 1] > 0.0
    }) && c
        .iter()
        .enumerate()
        .all(|(k, ck)| dot(&a[k * l..(k + 1) * l], lambda) + ck > 0.0)
}

/// The data of one path-following run, borrowed from the workspace; the λ-sized
/// vectors and the Hessian are fixed-size arrays of the const dimension L.
struct Path<'a> {
    f0: &'a [f64],
    /// N row-major (n × L).
    null: &'a [f64],
    /// Rows a_k (m × L), slack a_k · λ + c_k.
    a: &'a [f64],
    c: &'a [f64],
    /// (offset, μ) per cone.
    cones: &'a [(usize, f64)],
    obj: &'a [f64],
    obj0: f64,
    f: &'a mut [f64],
    /// Scratch: N d (n).
    df: &'a mut [f64],
    slack: &'a mut [f64],
    trial_slack: &'a mut [f64],
    /// Per cone, ∇²q = 2 (μ² n_n n_nᵀ − n_x n_xᵀ − n_y n_yᵀ) for the rows n of N
    /// at its block (q = μ² f_n² − f_x² − f_y², quadratic in λ).
    cone_hess: &'a mut [f64],
    /// Newton steps so far (the polish's iterations included).
    steps: usize,
    /// Whether the run ended by the polish.
    polished: bool,
}

fn arr<const L: usize>(x: &[f64]) -> &[f64; L] {
    // Callers slice exactly L entries.
    x.try_into().expect("slice of length L")
}

/// The rows of N (row-major, L columns) at a cone's components f_x, f_y, f_n
/// (the contact block from `off`), taken with one bounds check.
fn cone_rows<const L: usize>(null: &[f64], off: usize) -> [&[f64; L]; 3] {
    let block = &null[off * L..(off + 3) * L];
    let (nx, rest) = block.split_at(L);
    let (ny, nn) = rest.split_at(L);
    [arr::<L>(nx), arr::<L>(ny), arr::<L>(nn)]
}

fn dotl<const L: usize>(a: &[f64; L], b: &[f64; L]) -> f64 {
    // From −0: x + (−0) = x for every x, so the first addition folds away
    // (0 + x would turn a −0 product into +0).
    let mut s = -0.0;
    for i in 0..L {
        s += a[i] * b[i];
    }
    s
}

impl Path<'_> {
    /// Short-step-free path following: centre, predict, grow t, until ν/t is
    /// below the gap tolerance; λ in and out.
    fn run<const L: usize>(
        &mut self,
        lambda: &mut [f64],
        t0: f64,
        nu: f64,
        abs_tol: f64,
    ) -> Result<(), BarrierFailure> {
        let mut lam: [f64; L] = *arr::<L>(lambda);
        let obj: [f64; L] = *arr::<L>(self.obj);
        for (&(off, mu), hq) in self
            .cones
            .iter()
            .zip(self.cone_hess.chunks_exact_mut(L * L))
        {
            let [nx, ny, nn] = cone_rows::<L>(self.null, off);
            let mu2 = mu * mu;
            for r in 0..L {
                for q in 0..=r {
                    hq[r * L + q] = 2.0 * (mu2 * nn[r] * nn[q] - nx[r] * nx[q] - ny[r] * ny[q]);
                }
            }
        }
        let mut hess = [[0.0; L]; L];
        let mut t = t0;
        let mut polish_tried = false;
        loop {
            let objv = self.obj0 + dotl(&obj, &lam);
            let last = nu / t <= GAP_REL * objv.abs() + abs_tol;
            let polish_now = !last && !polish_tried && nu / t <= POLISH_GAP * objv.abs() + abs_tol;
            // Where the predictor follows, the centring's last Newton step and
            // the predictor are taken as one step.
            let predict = (!last && !polish_now).then_some(t * (1.0 - 1.0 / T_GROWTH));
            let predicted = self.centre::<L>(
                &mut lam,
                &obj,
                &mut hess,
                t,
                if last { FINAL_TOL } else { INNER_TOL },
                predict,
            )?;
            if last {
                break;
            }
            if predicted {
                t *= T_GROWTH;
                continue;
            }
            if polish_now {
                polish_tried = true;
                if self.polish::<L>(&mut lam, &obj, t) {
                    self.polished = true;
                    break;
                }
                // f back at λ for the predictor (the polish evaluated it elsewhere).
                self.eval_force::<L>(&lam);
            }
            self.predict::<L>(&mut lam, &obj, &hess, t, T_GROWTH);
            t *= T_GROWTH;
        }
        lambda.copy_from_slice(&lam);
        // Leave f at the final λ (the polish has left it there).
        if !self.polished {
            self.eval_force::<L>(&lam);
        }
        Ok(())
    }

    fn eval_force<const L: usize>(&mut self, x: &[f64; L]) {
        for ((fi, f0i), row) in self
            .f
            .iter_mut()
            .zip(self.f0)
            .zip(self.null.chunks_exact(L))
        {
            *fi = f0i + dotl(arr::<L>(row), x);
        }
    }

    /// Moves λ by α d with the largest α = α₀, α₀/2, … (at most `tries`) that keeps
    /// every cone and row strictly feasible, updating f and the row slacks
    /// incrementally (f += α N d, s += α A d). Returns false if none does.
    fn line_step<const L: usize>(
        &mut self,
        lam: &mut [f64; L],
        d: &[f64; L],
        mut alpha: f64,
        tries: usize,
    ) -> bool {
        for (dfi, row) in self.df.iter_mut().zip(self.null.chunks_exact(L)) {
            *dfi = dotl(arr::<L>(row), d);
        }
        for (dsk, ak) in self.trial_slack.iter_mut().zip(self.a.chunks_exact(L)) {
            *dsk = dotl(arr::<L>(ak), d);
        }
        'tries: for _ in 0..tries {
            for &(off, mu) in self.cones {
                let (f, df) = (
                    arr::<3>(&self.f[off..off + 3]),
                    arr::<3>(&self.df[off..off + 3]),
                );
                let fx = f[0] + alpha * df[0];
                let fy = f[1] + alpha * df[1];
                let u = mu * (f[2] + alpha * df[2]);
                if u <= 0.0 || u * u - fx * fx - fy * fy <= 0.0 {
                    alpha *= 0.5;
                    continue 'tries;
                }
            }
            for (&sk, &dsk) in self.slack.iter().zip(self.trial_slack.iter()) {
                let st = sk + alpha * dsk;
                if st.is_nan() || st <= 0.0 {
                    alpha *= 0.5;
                    continue 'tries;
                }
            }
            for (fi, dfi) in self.f.iter_mut().zip(self.df.iter()) {
                *fi += alpha * dfi;
            }
            for (sk, dsk) in self.slack.iter_mut().zip(self.trial_slack.iter()) {
                *sk += alpha * dsk;
            }
            for q in 0..L {
                lam[q] += alpha * d[q];
            }
            return true;
        }
        false
    }

    /// Predictor along the central path from a centred λ(t) to t' = grow · t,
    /// assuming λ(t) ≈ λ* + a/t (the duality gap is ν/t):
    /// λ(t') ≈ λ(t) − t (1 − 1/grow) H⁻¹ c, where dλ/dt = −H⁻¹ c and H is the
    /// barrier Hessian (its Cholesky factor, left by the centring). Backtracks to
    /// stay strictly feasible; keeps λ(t) if it cannot.
    fn predict<const L: usize>(
        &mut self,
        lam: &mut [f64; L],
        obj: &[f64; L],
        chol: &[[f64; L]; L],
        t: f64,
        grow: f64,
    ) {
        let mut dir = chol_apply::<L>(chol, obj, L);
        for v in dir.iter_mut() {
            *v = -*v;
        }
        self.line_step::<L>(lam, &dir, t * (1.0 - 1.0 / grow), 12);
    }

    /// Damped Newton centring of F_t from λ; leaves the Cholesky factor of the
    /// last Hessian in `hess`. With `predict` = τ, the last Newton step α d is
    /// taken together with the predictor's −τ H⁻¹ c ([`Path::predict`], on that
    /// Hessian) as the one step α d − τ H⁻¹ c where some halving of it is
    /// strictly feasible; returns whether it was (else the step alone).
    fn centre<const L: usize>(
        &mut self,
        lam: &mut [f64; L],
        obj: &[f64; L],
        hess: &mut [[f64; L]; L],
        t: f64,
        tol: f64,
        predict: Option<f64>,
    ) -> Result<bool, BarrierFailure> {
        let mut prev = f64::INFINITY;
        // f and the row slacks at λ (afterwards kept from the accepted trial).
        self.eval_force::<L>(lam);
        for ((sk, ak), ck) in self
            .slack
            .iter_mut()
            .zip(self.a.chunks_exact(L))
            .zip(self.c)
        {
            *sk = dotl(arr::<L>(ak), lam) + ck;
        }
        for _ in 0..MAX_NEWTON {
            let mut grad = [0.0; L];
            for q in 0..L {
                grad[q] = t * obj[q];
            }
            let mut h = [[0.0; L]; L];
            for (&(off, mu), hq) in self.cones.iter().zip(self.cone_hess.chunks_exact(L * L)) {
                let [fx, fy, fnn] = *arr::<3>(&self.f[off..off + 3]);
                let u = mu * fnn;
                let qv = u * u - fx * fx - fy * fy;
                let [nx, ny, nn] = cone_rows::<L>(self.null, off);
                let mut gq = [0.0; L];
                for r in 0..L {
                    gq[r] = 2.0 * (u * mu * nn[r] - fx * nx[r] - fy * ny[r]);
                }
                let iq = 1.0 / qv;
                for r in 0..L {
                    let gr = gq[r] * iq;
                    let hr = arr::<L>(&hq[r * L..(r + 1) * L]);
                    grad[r] -= gr;
                    for s in 0..=r {
                        h[r][s] += (gr * gq[s] - hr[s]) * iq;
                    }
                }
            }
            for (ak, &s) in self.a.chunks_exact(L).zip(self.slack.iter()) {
                let ak = arr::<L>(ak);
                let is = 1.0 / s;
                let mut b = [0.0; L];
                for r in 0..L {
                    b[r] = ak[r] * is;
                }
                for r in 0..L {
                    grad[r] -= b[r];
                    for q in 0..=r {
                        h[r][q] += b[r] * b[q];
                    }
                }
            }
            *hess = h;
            // Newton direction by Cholesky of the lower triangle.
            if !chol_factor::<L>(hess, L) {
                return Err(BarrierFailure::Numerical);
            }
            let g_h = chol_apply::<L>(hess, &grad, L);
            let dec2 = dotl(&grad, &g_h);
            self.steps += 1;
            if dec2.is_nan() || dec2 < 0.0 {
                return Err(BarrierFailure::Numerical);
            }
            let delta = dec2.sqrt();
            let alpha = if delta < 0.25 {
                1.0
            } else {
                1.0 / (1.0 + delta)
            };
            let mut step = g_h;
            for v in step.iter_mut() {
                *v = -*v;
            }
            // Converged, or no longer quadratically convergent: the rounding
            // floor of the gradient near the boundary has been reached.
            let done = dec2 * 0.5 <= tol || (dec2 < 1e-6 && dec2 > 0.25 * prev);
            if let (true, Some(tau)) = (done, predict) {
                // This step and the predictor's (see `predict`, the same
                // Hessian) as one: α d − τ H⁻¹ c, halved as one.
                let pc = chol_apply::<L>(hess, obj, L);
                let mut both = [0.0; L];
                for q in 0..L {
                    both[q] = alpha * step[q] - tau * pc[q];
                }
                if self.line_step::<L>(lam, &both, 1.0, 12) {
                    return Ok(true);
                }
            }
            if !self.line_step::<L>(lam, &step, alpha, 40) {
                return Err(BarrierFailure::Numerical);
            }
            if done {
                return Ok(false);
            }
            prev = dec2;
        }
        // The last centring may stall at rounding level: accept it.
        Ok(false)
    }

    /// The active-set polish (docs/math/grasp_forces.md): from the point λ_b the
    /// path has centred at relative gap ν/t ≤ [`POLISH_GAP`], the constraints whose
    /// barrier multiplier estimates (1/(t q) for a cone's q = μ² f_n² − ‖f_t‖²,
    /// 1/(t s) for a row's slack s) give at least [`ACTIVE_RATIO`] of ‖c‖ to the
    /// gradient are taken as active, and Newton's method ([`Path::kkt_newton`])
    /// solves the KKT conditions of the active set, `c = Σ y_j ∇g_j(λ)`,
    /// `g_j(λ) = 0`, for λ and the multipliers y. The answer is accepted only if it
    /// is a KKT point of the whole problem: every y_j ≥ 0, every cone on its upper
    /// nappe (f_n > 0; there ∇q = 2 μ f_n ∇(μ f_n − ‖f_t‖), so these are the KKT
    /// conditions of the convex problem and prove λ optimal), every other cone
    /// and row satisfied. A multiplier below zero takes its constraint out of the
    /// set, a violated constraint joins it, up to [`POLISH_TRIES`] sets. λ is then
    /// moved back towards λ_b by θ ≤ [`POLISH_PULL`] with θ (c·λ_b − c·λ) ≤
    /// [`POLISH_EXCESS`] |c·λ| — strictly inside every cone (μ f_n − ‖f_t‖ is
    /// concave) and row, checked. Returns false (λ unchanged, f not) where any of
    /// this fails: the caller follows the path on.
    fn polish<const L: usize>(&mut self, lam: &mut [f64; L], obj: &[f64; L], t: f64) -> bool {
        let cn = dotl(obj, obj).sqrt();
        // Active constraints: (is a cone, index into cones or rows), ≤ L of them.
        let mut act = [(false, 0usize); L];
        // Their q or slack at λ_b where known (NaN for one added later).
        let mut at_b = [f64::NAN; L];
        let mut na = 0;
        self.eval_force::<L>(lam);
        for (j, &(off, mu)) in self.cones.iter().enumerate() {
            let (q, g) = self.cone_q::<L>(off, mu);
            if dotl(&g, &g).sqrt() >= ACTIVE_RATIO * cn * t * q {
                if na == L {
                    return false;
                }
                act[na] = (true, j);
                at_b[na] = q;
                na += 1;
            }
        }
        for (k, ak) in self.a.chunks_exact(L).enumerate() {
            let ak = arr::<L>(ak);
            let s = dotl(ak, lam) + self.c[k];
            if dotl(ak, ak).sqrt() >= ACTIVE_RATIO * cn * t * s {
                if na == L {
                    return false;
                }
                act[na] = (false, k);
                at_b[na] = s;
                na += 1;
            }
        }
        for _ in 0..POLISH_TRIES {
            if na == 0 {
                return false;
            }
            // The multipliers' estimates at λ_b (f is there): 1/(t q), 1/(t s).
            let mut y = [0.0; L];
            for ((yi, &(is_cone, j)), vb) in y.iter_mut().zip(&act[..na]).zip(&mut at_b) {
                if vb.is_nan() {
                    *vb = if is_cone {
                        let (off, mu) = self.cones[j];
                        self.cone_q::<L>(off, mu).0
                    } else {
                        dotl(arr::<L>(&self.a[j * L..(j + 1) * L]), lam) + self.c[j]
                    };
                }
                *yi = 1.0 / (t * *vb);
            }
            let mut x = *lam;
            let mut grads = [[0.0; L]; L];
            if !self.kkt_newton::<L>(&act[..na], &mut x, &mut y, &mut grads, obj, cn) {
                return false;
            }
            // A KKT point of the whole problem? (Stationarity and the active
            // constraints hold to rounding: kkt_newton converged, f is at x.)
            let negative = (0..na).find(|&i| y[i] * dotl(&grads[i], &grads[i]).sqrt() < -1e-9 * cn);
            if let Some(i) = negative {
                act.copy_within(i + 1..na, i);
                at_b.copy_within(i + 1..na, i);
                na -= 1;
                self.eval_force::<L>(lam);
                continue;
            }
            let mut violated = None;
            for (j, &(off, mu)) in self.cones.iter().enumerate() {
                let u = mu * self.f[off + 2];
                if u <= 0.0 {
                    return false;
                }
                let qv = u * u - self.f[off] * self.f[off] - self.f[off + 1] * self.f[off + 1];
                if qv <= 0.0 && !act[..na].contains(&(true, j)) {
                    violated = Some((true, j));
                    break;
                }
            }
            if violated.is_none() {
                violated = (0..self.c.len())
                    .find(|&k| {
                        dotl(arr::<L>(&self.a[k * L..(k + 1) * L]), &x) + self.c[k] <= 0.0
                            && !act[..na].contains(&(false, k))
                    })
                    .map(|k| (false, k));
            }
            if let Some(v) = violated {
                if na == L {
                    return false;
                }
                act[na] = v;
                at_b[na] = f64::NAN;
                na += 1;
                self.eval_force::<L>(lam);
                continue;
            }
            // The optimum cannot lie above the interior point λ_b.
            let (ox, ob) = (self.obj0 + dotl(obj, &x), self.obj0 + dotl(obj, lam));
            if ox > ob + 1e-12 * ob.abs() {
                return false;
            }
            let theta = if ob > ox {
                (POLISH_EXCESS * ox.abs().max(f64::MIN_POSITIVE) / (ob - ox)).min(POLISH_PULL)
            } else {
                POLISH_PULL
            };
            let mut out = [0.0; L];
            for q in 0..L {
                out[q] = x[q] + theta * (lam[q] - x[q]);
            }
            if !self.strictly_feasible::<L>(&out) {
                return false;
            }
            *lam = out;
            return true;
        }
        false
    }

    /// Whether f₀ + N x is strictly inside every cone and row (f left at x).
    fn strictly_feasible<const L: usize>(&mut self, x: &[f64; L]) -> bool {
        self.eval_force::<L>(x);
        strictly_feasible(self.f, self.cones, self.a, self.c, x)
    }

    /// Newton's method on the KKT conditions of the active set `act`:
    /// `c = Σ y_i ∇g_i(x)`, `g_i(x) = 0`, from (x, y) with f at x; true once
    /// both hold to rounding (f left at x, the active gradients in `grads`), false if the
    /// KKT matrix is singular or [`POLISH_ITERS`] steps do not get there.
    #[allow(clippy::needless_range_loop)] // index form mirrors the algebra
    fn kkt_newton<const L: usize>(
        &mut self,
        act: &[(bool, usize)],
        x: &mut [f64; L],
        y: &mut [f64; L],
        grads: &mut [[f64; L]; L],
        obj: &[f64; L],
        cn: f64,
    ) -> bool {
        let na = act.len();
        for _ in 0..=POLISH_ITERS {
            let mut gv = [0.0; L];
            let mut r1 = *obj;
            let mut small = true;
            for (i, &(is_cone, j)) in act.iter().enumerate() {
                let (v, g, scale) = if is_cone {
                    let (off, mu) = self.cones[j];
                    let (v, g) = self.cone_q::<L>(off, mu);
                    let u = mu * self.f[off + 2];
                    (v, g, 2.0 * u * u - v)
                } else {
                    let ak = arr::<L>(&self.a[j * L..(j + 1) * L]);
                    let s = dotl(ak, x) + self.c[j];
                    let scale = dotl(ak, ak).sqrt() * (1.0 + dotl(x, x).sqrt()) + self.c[j].abs();
                    (s, *ak, scale)
                };
                grads[i] = g;
                gv[i] = v;
                small &= v.abs() <= 1e-13 * scale;
                for q in 0..L {
                    r1[q] -= y[i] * g[q];
                }
            }
            if small && dotl(&r1, &r1).sqrt() <= 1e-12 * cn {
                return true;
            }
            self.steps += 1;
            // W = ∇²(Lagrangian) = −Σ y_i ∇²q_i (rows are linear).
            let mut w = [[0.0; L]; L];
            for (i, &(is_cone, j)) in act.iter().enumerate() {
                if is_cone {
                    let hq = &self.cone_hess[j * L * L..(j + 1) * L * L];
                    for r in 0..L {
                        for q in 0..=r {
                            w[r][q] -= y[i] * hq[r * L + q];
                        }
                    }
                }
            }
            for r in 0..L {
                for q in 0..r {
                    w[q][r] = w[r][q];
                }
            }
            let Some((dx, dy)) = kkt_step::<L>(grads, na, &w, &r1, &gv) else {
                return false;
            };
            for q in 0..L {
                x[q] += dx[q];
            }
            for i in 0..na {
                y[i] += dy[i];
            }
            self.eval_force::<L>(x);
        }
        false
    }

    /// A cone's q = μ² f_n² − f_x² − f_y² at the current f and its gradient in λ.
    fn cone_q<const L: usize>(&self, off: usize, mu: f64) -> (f64, [f64; L]) {
        let [fx, fy, fnn] = *arr::<3>(&self.f[off..off + 3]);
        let u = mu * fnn;
        let [nx, ny, nn] = cone_rows::<L>(self.null, off);
        let mut g = [0.0; L];
        for r in 0..L {
            g[r] = 2.0 * (u * mu * nn[r] - fx * nx[r] - fy * ny[r]);
        }
        (u * u - fx * fx - fy * fy, g)
    }
}

/// One Newton step of the active set's KKT system by the null-space method:
/// `W dx − Aᵀ dy = −r₁`, `A dx = −g` with A the `na` active gradients (rows of
/// `grads`). Aᵀ = Q R (Gram–Schmidt), Z an orthonormal basis of the rest;
/// `dx = Q p_y + Z p_z` with `Rᵀ p_y = −g` and `(Zᵀ W Z) p_z = −Zᵀ (r₁ + W Q p_y)`,
/// then `R dy = Qᵀ (W dx + r₁)`. `None` where the active gradients are
/// dependent or the reduced Hessian Zᵀ W Z is not positive definite (no strict
/// local minimum on the active set: not a point to polish to).
#[allow(clippy::needless_range_loop)] // index form mirrors the algebra
fn kkt_step<const L: usize>(
    grads: &[[f64; L]; L],
    na: usize,
    w: &[[f64; L]; L],
    r1: &[f64; L],
    g: &[f64; L],
) -> Option<([f64; L], [f64; L])> {
    // Q (rows q_i) and R from the active gradients.
    let mut q = [[0.0; L]; L];
    let mut r = [[0.0; L]; L];
    for j in 0..na {
        let mut v = grads[j];
        let gn = dotl(&v, &v).sqrt();
        for i in 0..j {
            let rij = dotl(&q[i], &v);
            r[i][j] = rij;
            for k in 0..L {
                v[k] -= rij * q[i][k];
            }
        }
        let vn = dotl(&v, &v).sqrt();
        if vn.is_nan() || vn <= 1e-10 * gn {
            return None;
        }
        r[j][j] = vn;
        for k in 0..L {
            q[j][k] = v[k] / vn;
        }
    }
    // Z: the unit vectors' largest residuals against Q (and the Z so far).
    let nz = L - na;
    for z in na..L {
        // The residual of e_e is e_e − Σ_i q_ie q_i, of squared length
        // 1 − Σ_i q_ie² (the q_i orthonormal): pick e by that, then form it.
        let (mut e, mut en) = (0, f64::NEG_INFINITY);
        for k in 0..L {
            let mut s = 1.0;
            for qi in &q[..z] {
                s -= qi[k] * qi[k];
            }
            if s > en {
                (e, en) = (k, s);
            }
        }
        let mut v = [0.0; L];
        v[e] = 1.0;
        for i in 0..z {
            let c = q[i][e];
            for k in 0..L {
                v[k] -= c * q[i][k];
            }
        }
        let vn = dotl(&v, &v);
        if vn.is_nan() || vn <= 1e-6 {
            return None;
        }
        let vn = vn.sqrt();
        for k in 0..L {
            q[z][k] = v[k] / vn;
        }
    }
    // p_y and the range-space part of dx.
    let mut py = [0.0; L];
    for i in 0..na {
        let mut s = -g[i];
        for k in 0..i {
            s -= r[k][i] * py[k];
        }
        py[i] = s / r[i][i];
    }
    let mut dx = [0.0; L];
    for i in 0..na {
        for k in 0..L {
            dx[k] += py[i] * q[i][k];
        }
    }
    if nz > 0 {
        // Reduced system (Zᵀ W Z) p_z = −Zᵀ (r₁ + W x_Y), by Cholesky.
        let wx = matvec::<L>(w, &dx);
        let mut t = [0.0; L];
        for k in 0..L {
            t[k] = r1[k] + wx[k];
        }
        let mut wz = [[0.0; L]; L];
        for a in 0..nz {
            wz[a] = matvec::<L>(w, &q[na + a]);
        }
        let mut h = [[0.0; L]; L];
        let mut rhs = [0.0; L];
        for a in 0..nz {
            rhs[a] = -dotl(&q[na + a], &t);
            for b in 0..=a {
                h[a][b] = dotl(&q[na + a], &wz[b]);
            }
        }
        if !chol_factor::<L>(&mut h, nz) {
            return None;
        }
        let pz = chol_apply::<L>(&h, &rhs, nz);
        for a in 0..nz {
            for k in 0..L {
                dx[k] += pz[a] * q[na + a][k];
            }
        }
    }
    // dy from R dy = Qᵀ (W dx + r₁).
    let wdx = matvec::<L>(w, &dx);
    let mut u = [0.0; L];
    for i in 0..na {
        let mut s = 0.0;
        for k in 0..L {
            s += q[i][k] * (wdx[k] + r1[k]);
        }
        u[i] = s;
    }
    let mut dy = [0.0; L];
    for i in (0..na).rev() {
        let mut s = u[i];
        for k in i + 1..na {
            s -= r[i][k] * dy[k];
        }
        dy[i] = s / r[i][i];
    }
    Some((dx, dy))
}

fn matvec<const L: usize>(m: &[[f64; L]; L], v: &[f64; L]) -> [f64; L] {
    let mut out = [0.0; L];
    for (o, row) in out.iter_mut().zip(m) {
        *o = dotl(row, v);
    }
    out
}

/// In-place Cholesky factor of the leading n × n block of the SPD matrix
/// given by its lower triangle.
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook algorithm
fn chol_factor<const L: usize>(h: &mut [[f64; L]; L], n: usize) -> bool {
    for j in 0..n {
        let mut d = h[j][j];
        for k in 0..j {
            d -= h[j][k] * h[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        h[j][j] = d;
        for i in j + 1..n {
            let mut s = h[i][j];
            for k in 0..j {
                s -= h[i][k] * h[j][k];
            }
            h[i][j] = s / d;
        }
    }
    true
}

/// H⁻¹ g on the leading n × n block, from the factor of [`chol_factor`]
/// (entries from n on are 0).
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook algorithm
fn chol_apply<const L: usize>(h: &[[f64; L]; L], g: &[f64; L], n: usize) -> [f64; L] {
    let mut x = [0.0; L];
    for i in 0..n {
        let mut s = g[i];
        for k in 0..i {
            s -= h[i][k] * x[k];
        }
        x[i] = s / h[i][i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= h[k][i] * x[k];
        }
        x[i] = s / h[i][i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::{cone_segment, geometric_point};
    use nalgebra::Vector3;

    /// `cone_segment` against the cone tested at 2001 points of random
    /// segments: every point strictly inside the returned interval is
    /// strictly inside the cone, and every point outside it is not (to 1e-9
    /// of the segment); an empty answer only where no point is inside.
    #[test]
    fn the_cone_segment_is_where_the_segment_is_inside_the_cone() {
        let mut seed = 0x5eed_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let inside = |g: Vector3<f64>, mu: f64| g.z > 0.0 && mu * g.z > g.xy().norm();
        let mut found = [0usize; 2];
        for _ in 0..2000 {
            let a = Vector3::new(next(), next(), next());
            let b = Vector3::new(next(), next(), next());
            let mu = 0.3 + 0.7 * next().abs();
            let seg = cone_segment(&a, &b, mu);
            found[usize::from(seg.is_some())] += 1;
            for k in 0..=2000 {
                let t = k as f64 / 2000.0;
                let g = a + t * (b - a);
                match seg {
                    Some((lo, hi)) if t > lo + 1e-9 && t < hi - 1e-9 => {
                        assert!(
                            inside(g, mu),
                            "t {t} in ({lo}, {hi}) is outside: {a:?} {b:?} {mu}"
                        )
                    }
                    Some((lo, hi)) if t < lo - 1e-9 || t > hi + 1e-9 => {
                        assert!(
                            !inside(g, mu),
                            "t {t} off ({lo}, {hi}) is inside: {a:?} {b:?} {mu}"
                        )
                    }
                    None => assert!(!inside(g, mu), "t {t} inside, none found: {a:?} {b:?} {mu}"),
                    _ => {}
                }
            }
        }
        // Both cases occur.
        assert!(found.iter().all(|&n| n > 100), "{found:?}");
    }

    #[test]
    fn geometric_points_lie_in_their_intervals() {
        assert_eq!(geometric_point((1.0, 4.0), 0.5), Some(2.0));
        for (iv, f) in [
            ((1e-3, 1e3), 0.15),
            ((0.0, 2.0), 0.85),
            ((3.0, f64::INFINITY), 0.5),
            ((0.0, f64::INFINITY), 0.2),
        ] {
            let m = geometric_point(iv, f).expect("a point");
            assert!(m > iv.0 && m < iv.1, "{m} not in {iv:?}");
        }
        assert_eq!(geometric_point((2.0, 1.0), 0.5), None);
        assert_eq!(geometric_point((f64::NAN, 1.0), 0.5), None);
    }
}
