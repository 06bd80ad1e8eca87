//! A dense primal–dual interior point for the project's small conic programs
//! (docs/math/grasp_forces.md "min_normal, primal–dual"): minimise cᵀx subject to
//! Gx + s = h, s ∈ K = ℝ₊^m × SOC(n₁) × … × SOC(n_k), in a few unknowns x. It
//! serves `min_normal`'s primal–dual path (x = λ, the Karlsruhe paper §4.3) and the
//! stability searches of the Karlsruhe paper §5 (x = (λ, ψ) and the security bounds
//! s_i ≥ |f_hi|).
//!
//! Homogeneous self-dual embedding, Nesterov–Todd scaling, Mehrotra
//! predictor–corrector. Each Newton system reduces to one n × n Cholesky factor
//! of Gᵀ W⁻² G, with one step of iterative refinement on the full KKT system. The
//! scaling of a second-order cone is kept as its point v (J-unit) and factor β:
//! W = β (2 v vᵀ − J), W⁻¹ = (2 Jv (Jv)ᵀ − J)/β, so every product with W, W⁻¹, W²
//! or W⁻² costs two dot products, whatever the cone's dimension. Needs no interior
//! starting point. Infeasibility is reported only with a Farkas direction z ∈ K,
//! hᵀz < 0, whose ‖Gᵀz‖ is small enough against a known bound on ‖x‖ to prove it;
//! without such a bound the solve ends as [`Numerical`] and the caller decides.
//! Buffers are sized on the first solve of a shape; afterwards a solve does not
//! allocate.
// Index loops mirror the block algebra of the derivation (rows of G, cone blocks).
#![allow(clippy::needless_range_loop)]

use crate::math::dense::{chol, chol_solve};

/// Primal and dual residual tolerance (relative to max(1, ‖h‖), max(1, ‖c‖)).
const FEAS_TOL: f64 = 1e-8;
/// Duality gap tolerance, relative to 1 + |obj0 + cᵀx|.
const GAP_TOL: f64 = 1e-8;
/// The reduced tolerance of [`Verdict::Almost`] (residuals and gap, relative as
/// above).
const ALMOST_TOL: f64 = 1e-6;
/// Iterations without a better iterate after which a solve within
/// [`ALMOST_TOL`] stops as [`Verdict::Almost`].
const STALL: usize = 3;
/// Iterations at most.
const MAX_ITER: usize = 60;
/// Fraction of the step to the boundary taken.
const STEP: f64 = 0.99;
/// Steps of iterative refinement of each Newton solve on the full KKT system.
const REFINE: usize = 1;

/// `kernel::<3>(…)` for a 3-dimensional cone, `kernel::<0>(…)` (any dimension)
/// otherwise.
macro_rules! by_dim {
    ($n:expr, $f:ident($($a:expr),* $(,)?)) => {
        if $n == 3 {
            $f::<3>($($a),*)
        } else {
            $f::<0>($($a),*)
        }
    };
}

/// The NT scaling of a workspace, borrowing only its scaling fields (so that the
/// other buffers stay writable).
macro_rules! nt {
    ($k:expr) => {
        Nt {
            m: $k.nlin,
            soc: &$k.soc,
            wl: &$k.wl,
            wv: &$k.wv,
            beta: &$k.beta,
        }
    };
}

/// What a solve proved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Primal and dual residuals and the gap within tolerance; x in [`DenseConic::solution`].
    Optimal,
    /// The iteration stopped making progress (or broke down) after an iterate
    /// whose residuals and gap were within [`ALMOST_TOL`]; that iterate is in
    /// [`DenseConic::solution`]. Programs with a nearly point-like feasible set end so:
    /// the homogeneous τ shrinks and x/τ loses the last digits.
    Almost,
    /// A Farkas direction that, with the bound on ‖x‖, excludes every x.
    Infeasible,
}

/// No verdict: no convergence in [`MAX_ITER`] steps, a singular Newton system, an
/// iterate that left the cone, or a Farkas direction without a bound to prove it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Numerical;

/// One conic program and the method's workspace.
#[derive(Debug, Clone, Default)]
pub(crate) struct DenseConic {
    /// G (M × n, row-major): the linear rows first, then each cone's rows.
    g: Vec<f64>,
    h: Vec<f64>,
    c: Vec<f64>,
    /// Constant added to cᵀx where the gap's tolerance is taken relative to the
    /// objective (Σ f_n = obj0 + cᵀλ for `min_normal`).
    obj0: f64,
    /// A bound on ‖x‖ over the feasible set (∞ when none is known).
    x_bound: f64,
    nlin: usize,
    /// (first row, dimension) of each second-order cone.
    soc: Vec<(usize, usize)>,
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    /// NT scaling: w_r of the linear rows; v (per cone row) and β (per cone).
    wl: Vec<f64>,
    wv: Vec<f64>,
    beta: Vec<f64>,
    lam: Vec<f64>,
    hm: Vec<f64>,
    /// W⁻¹ G_b of one cone (dimension × n).
    u: Vec<f64>,
    rx: Vec<f64>,
    rz: Vec<f64>,
    x1: Vec<f64>,
    x2: Vec<f64>,
    z1: Vec<f64>,
    z2: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    t3: Vec<f64>,
    tl: Vec<f64>,
    rbx: Vec<f64>,
    rbz: Vec<f64>,
    ex: Vec<f64>,
    ez: Vec<f64>,
    /// x/τ of the last optimum, or of the best iterate so far.
    sol: Vec<f64>,
    /// Iterations of the last solve.
    pub(crate) iterations: usize,
}

impl DenseConic {
    /// Starts a new program in `n` unknowns: no rows, c = 0, obj0 = 0, no bound.
    pub(crate) fn begin(&mut self, n: usize) {
        self.g.clear();
        self.h.clear();
        self.soc.clear();
        self.nlin = 0;
        self.c.clear();
        self.c.resize(n, 0.0);
        self.obj0 = 0.0;
        self.x_bound = f64::INFINITY;
    }

    /// The objective's coefficients c (length n), to be filled in.
    pub(crate) fn objective_mut(&mut self) -> &mut [f64] {
        &mut self.c
    }

    /// The constant of the objective, used only for the gap's relative tolerance.
    pub(crate) fn set_objective_offset(&mut self, obj0: f64) {
        self.obj0 = obj0;
    }

    /// A bound on ‖x‖ over the feasible set, with which a Farkas direction proves
    /// infeasibility.
    pub(crate) fn set_x_bound(&mut self, bound: f64) {
        self.x_bound = bound;
    }

    /// Appends the row g·x + s_r = h (n coefficients). Rows pushed before the first
    /// [`Self::end_cone`] are linear (s_r ≥ 0) once [`Self::end_linear`] is called.
    pub(crate) fn push_row(&mut self, g: impl IntoIterator<Item = f64>, h: f64) {
        let before = self.g.len();
        self.g.extend(g);
        debug_assert_eq!(self.g.len() - before, self.c.len(), "row length ≠ n");
        self.h.push(h);
    }

    /// Appends the linear row g·x + s_r = h scaled to ‖g‖ = 1 (the same half-space
    /// s_r ≥ 0; a row of zeros as it is).
    pub(crate) fn push_unit_row(&mut self, g: impl IntoIterator<Item = f64>, h: f64) {
        let before = self.g.len();
        self.push_row(g, h);
        let row = &mut self.g[before..];
        let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            let sc = 1.0 / norm;
            row.iter_mut().for_each(|v| *v *= sc);
            if let Some(h) = self.h.last_mut() {
                *h *= sc;
            }
        }
    }

    /// The rows pushed so far are the linear rows.
    pub(crate) fn end_linear(&mut self) {
        debug_assert!(self.soc.is_empty(), "linear rows come first");
        self.nlin = self.h.len();
    }

    /// The rows pushed since the last cone (or the linear rows) form one
    /// second-order cone s₀ ≥ ‖(s₁, …)‖.
    pub(crate) fn end_cone(&mut self) {
        let first = self.soc.last().map_or(self.nlin, |&(b, n)| b + n);
        let dim = self.h.len() - first;
        debug_assert!(dim >= 1, "an empty cone");
        self.soc.push((first, dim));
    }

    /// The right-hand side h.
    pub(crate) fn h(&self) -> &[f64] {
        &self.h
    }

    /// x of the last optimum.
    pub(crate) fn solution(&self) -> &[f64] {
        &self.sol
    }

    /// Solves the program. The common sizes (n ≤ 7: `min_normal` for up to four
    /// PF or three SF contacts, the stability searches for three contacts) get a
    /// copy of the iteration compiled for their n, every loop over x unrolled.
    pub(crate) fn solve(&mut self) -> Result<Verdict, Numerical> {
        self.size();
        match self.c.len() {
            0 => Err(Numerical),
            1 => self.iterate_in(1),
            2 => self.iterate_in(2),
            3 => self.iterate_in(3),
            4 => self.iterate_in(4),
            5 => self.iterate_in(5),
            6 => self.iterate_in(6),
            7 => self.iterate_in(7),
            l => self.iterate_dyn(l),
        }
    }

    fn size(&mut self) {
        let l = self.c.len();
        let mm = self.h.len();
        for v in [
            &mut self.x,
            &mut self.rx,
            &mut self.x1,
            &mut self.x2,
            &mut self.tl,
            &mut self.sol,
            &mut self.rbx,
            &mut self.ex,
        ] {
            v.resize(l, 0.0);
        }
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.wl,
            &mut self.wv,
            &mut self.lam,
            &mut self.rz,
            &mut self.z1,
            &mut self.z2,
            &mut self.ds,
            &mut self.dz,
            &mut self.t1,
            &mut self.t2,
            &mut self.t3,
            &mut self.rbz,
            &mut self.ez,
        ] {
            v.resize(mm, 0.0);
        }
        self.beta.resize(self.soc.len(), 0.0);
        let widest = self.soc.iter().map(|&(_, n)| n).max().unwrap_or(0);
        self.u.resize(widest * l, 0.0);
        self.hm.resize(l * l, 0.0);
    }

    #[inline(never)]
    fn iterate_dyn(&mut self, l: usize) -> Result<Verdict, Numerical> {
        self.iterate_in(l)
    }

    /// The homogeneous self-dual iteration for n = `l` (inlined, so that a
    /// constant `l` specialises it); leaves x/τ in `sol`.
    #[inline(always)]
    fn iterate_in(&mut self, l: usize) -> Result<Verdict, Numerical> {
        let mm = self.h.len();
        let m = self.nlin;
        let nu = (m + self.soc.len()) as f64;
        let hnorm = norm(&self.h).max(1.0);
        let cnorm = norm(&self.c).max(1.0);

        // Start: x, s from min ‖s‖ s.t. Gx + s = h, z from min ‖z‖ s.t. Gᵀz = −c,
        // both moved into the cone's interior.
        self.hm.fill(0.0);
        for r in 0..mm {
            let gr = &self.g[r * l..(r + 1) * l];
            for i in 0..l {
                for j in 0..=i {
                    self.hm[i * l + j] += gr[i] * gr[j];
                }
            }
        }
        if !chol(&mut self.hm, l) {
            return Err(Numerical);
        }
        gt_mul(&self.g, &self.h, l, &mut self.x);
        chol_solve(&self.hm, l, &mut self.x);
        g_mul(&self.g, &self.x, l, &mut self.s);
        for r in 0..mm {
            self.s[r] = self.h[r] - self.s[r];
        }
        self.tl.copy_from_slice(&self.c);
        chol_solve(&self.hm, l, &mut self.tl);
        g_mul(&self.g, &self.tl, l, &mut self.z);
        for v in self.z.iter_mut() {
            *v = -*v;
        }
        push_inside(&mut self.s, m, &self.soc);
        push_inside(&mut self.z, m, &self.soc);
        let (mut tau, mut kappa) = (1.0f64, 1.0f64);
        // The best iterate so far by its worst relative residual or gap, kept in
        // `sol`, and the iterations since it.
        let (mut best, mut since) = (f64::INFINITY, 0usize);
        // A breakdown after an iterate within the reduced tolerance ends as
        // `Almost` with that iterate.
        let fail = |best: f64| {
            if best <= ALMOST_TOL {
                Ok(Verdict::Almost)
            } else {
                Err(Numerical)
            }
        };

        for it in 0..MAX_ITER {
            self.iterations = it + 1;
            // Residuals.
            gt_mul(&self.g, &self.z, l, &mut self.rx);
            for i in 0..l {
                self.rx[i] += self.c[i] * tau;
            }
            g_mul(&self.g, &self.x, l, &mut self.rz);
            for r in 0..mm {
                self.rz[r] += self.s[r] - self.h[r] * tau;
            }
            let cx = dot(&self.c, &self.x);
            let hz = dot(&self.h, &self.z);
            let rt = kappa + cx + hz;
            let gap = dot(&self.s, &self.z);
            let pres = norm(&self.rz) / tau / hnorm;
            let dres = norm(&self.rx) / tau / cnorm;
            let pcost = cx / tau;
            let dcost = -hz / tau;
            let scale = 1.0 + (self.obj0 + pcost).abs();
            let gtol = GAP_TOL * scale;
            let (gap_t, gap_pd) = (gap / (tau * tau), (pcost - dcost).abs());
            let merit = pres.max(dres).max(gap_t.max(gap_pd) / scale);
            if merit < best {
                (best, since) = (merit, 0);
                for i in 0..l {
                    self.sol[i] = self.x[i] / tau;
                }
            } else {
                since += 1;
            }
            if pres <= FEAS_TOL && dres <= FEAS_TOL && gap_t <= gtol && gap_pd <= gtol {
                for i in 0..l {
                    self.sol[i] = self.x[i] / tau;
                }
                return Ok(Verdict::Optimal);
            }
            if best <= ALMOST_TOL && since >= STALL {
                return Ok(Verdict::Almost);
            }
            if hz < 0.0 {
                // ‖Gᵀz‖ = ‖r_x − cτ‖.
                let mut s2 = 0.0;
                for i in 0..l {
                    let v = self.rx[i] - self.c[i] * tau;
                    s2 += v * v;
                }
                // ẑ = z / (−hᵀz) ∈ K with hᵀẑ = −1 and ‖Gᵀẑ‖ = ε: any feasible x has
                // −1 = hᵀẑ = xᵀGᵀẑ + sᵀẑ ≥ −ε ‖x‖, so ‖x‖ ≥ 1/ε; with every
                // ‖x‖ ≤ B, ε B < 1 proves infeasibility.
                let eps = s2.sqrt() / (-hz);
                if in_cone(&self.z, m, &self.soc) {
                    if eps * self.x_bound < 0.5 {
                        return Ok(Verdict::Infeasible);
                    }
                    if !self.x_bound.is_finite() && eps <= FEAS_TOL * cnorm {
                        // No bound to prove it with: the caller decides.
                        return fail(best);
                    }
                }
            }
            let mu = (gap + tau * kappa) / (nu + 1.0);

            // Nesterov–Todd scaling: W z = W⁻¹ s = λ.
            if !self.scaling() {
                return fail(best);
            }
            self.normal_matrix(l);
            if !chol(&mut self.hm, l) {
                return fail(best);
            }
            // (x2, z2) = solve(−c, h): the Δτ direction, shared by both steps.
            for i in 0..l {
                self.x2[i] = -self.c[i];
            }
            self.z2.copy_from_slice(&self.h);
            self.kkt_solve(true, l);
            let denom = dot(&self.c, &self.x2) + dot(&self.h, &self.z2) - kappa / tau;

            // Affine (predictor) step: d_s = −λ∘λ, so W(λ\d_s) = −s.
            for i in 0..l {
                self.x1[i] = -self.rx[i];
            }
            for r in 0..mm {
                self.z1[r] = -self.rz[r] + self.s[r];
            }
            self.kkt_solve(false, l);
            let dk_aff = -kappa * tau;
            let dtau_a =
                (-rt - dk_aff / tau - dot(&self.c, &self.x1) - dot(&self.h, &self.z1)) / denom;
            for r in 0..mm {
                self.dz[r] = self.z1[r] + dtau_a * self.z2[r];
            }
            // Δs = −s − W²Δz; keep WΔz in t1 and W⁻¹Δs = −λ − WΔz in t2.
            nt!(self).w(&self.dz, &mut self.t1);
            for r in 0..mm {
                self.t2[r] = -self.lam[r] - self.t1[r];
            }
            nt!(self).w(&self.t2, &mut self.ds);
            let dkappa_a = (dk_aff - kappa * dtau_a) / tau;
            let alpha_a = self.max_step(dtau_a, dkappa_a, tau, kappa).min(1.0);
            let sigma = (1.0 - alpha_a).powi(3).clamp(1e-8, 1.0);

            // Combined step: d_s = −λ∘λ − (W⁻¹Δs_a)∘(WΔz_a) + σμe, into t3.
            self.corrector_ds(sigma * mu);
            // t2 = λ \ d_s.
            self.lambda_div();
            // rhs_z = −(1−σ) r_z − W t2.
            nt!(self).w(&self.t2, &mut self.t1);
            let om = 1.0 - sigma;
            for i in 0..l {
                self.x1[i] = -om * self.rx[i];
            }
            for r in 0..mm {
                self.z1[r] = -om * self.rz[r] - self.t1[r];
            }
            self.kkt_solve(false, l);
            let dk = -kappa * tau - dkappa_a * dtau_a + sigma * mu;
            let dtau =
                (-om * rt - dk / tau - dot(&self.c, &self.x1) - dot(&self.h, &self.z1)) / denom;
            for i in 0..l {
                self.x1[i] += dtau * self.x2[i];
            }
            for r in 0..mm {
                self.dz[r] = self.z1[r] + dtau * self.z2[r];
            }
            // Δs = W(λ\d_s − WΔz).
            nt!(self).w(&self.dz, &mut self.t1);
            for r in 0..mm {
                self.t2[r] -= self.t1[r];
            }
            nt!(self).w(&self.t2, &mut self.ds);
            let dkappa = (dk - kappa * dtau) / tau;
            let alpha = (STEP * self.max_step(dtau, dkappa, tau, kappa)).min(1.0);
            if alpha.is_nan() || alpha <= 0.0 {
                return fail(best);
            }
            for i in 0..l {
                self.x[i] += alpha * self.x1[i];
            }
            for r in 0..mm {
                self.s[r] += alpha * self.ds[r];
                self.z[r] += alpha * self.dz[r];
            }
            tau += alpha * dtau;
            kappa += alpha * dkappa;
            if !(tau > 0.0 && kappa > 0.0) {
                return fail(best);
            }
        }
        fail(best)
    }

    /// The NT scaling of (s, z) and λ = W z. False if an iterate left the
    /// interior.
    fn scaling(&mut self) -> bool {
        for r in 0..self.nlin {
            let (s, z) = (self.s[r], self.z[r]);
            if !(s > 0.0 && z > 0.0) {
                return false;
            }
            self.wl[r] = (s / z).sqrt();
            self.lam[r] = (s * z).sqrt();
        }
        for (q, &(b, n)) in self.soc.iter().enumerate() {
            let (s, z) = (&self.s[b..b + n], &self.z[b..b + n]);
            let (v, lam) = (&mut self.wv[b..b + n], &mut self.lam[b..b + n]);
            let beta = by_dim!(n, scaling_cone(s, z, v, lam));
            match beta {
                Some(beta) => self.beta[q] = beta,
                None => return false,
            }
        }
        true
    }

    /// H = Gᵀ W⁻² G (lower triangle) into `hm`.
    #[inline(always)]
    fn normal_matrix(&mut self, l: usize) {
        let m = self.nlin;
        self.hm.fill(0.0);
        for r in 0..m {
            let gr = &self.g[r * l..(r + 1) * l];
            let wi2 = 1.0 / (self.wl[r] * self.wl[r]);
            for i in 0..l {
                let gi = gr[i] * wi2;
                for j in 0..=i {
                    self.hm[i * l + j] += gi * gr[j];
                }
            }
        }
        for (q, &(b, n)) in self.soc.iter().enumerate() {
            let (v, gb) = (&self.wv[b..b + n], &self.g[b * l..(b + n) * l]);
            by_dim!(
                n,
                normal_cone(v, self.beta[q], gb, l, &mut self.u, &mut self.hm)
            );
        }
    }

    /// t3 = −λ∘λ − t2∘t1 + σμ e (t2 = W⁻¹Δs_a, t1 = WΔz_a from the predictor).
    fn corrector_ds(&mut self, smu: f64) {
        for r in 0..self.nlin {
            self.t3[r] = -self.lam[r] * self.lam[r] - self.t2[r] * self.t1[r] + smu;
        }
        for &(b, n) in &self.soc {
            let (la, a, c) = (&self.lam[b..b + n], &self.t2[b..b + n], &self.t1[b..b + n]);
            by_dim!(n, corrector_cone(la, a, c, smu, &mut self.t3[b..b + n]));
        }
    }

    /// t2 = λ \ t3 (the inverse of the Jordan product by λ).
    fn lambda_div(&mut self) {
        for r in 0..self.nlin {
            self.t2[r] = self.t3[r] / self.lam[r];
        }
        for &(b, n) in &self.soc {
            let (u, d) = (&self.lam[b..b + n], &self.t3[b..b + n]);
            by_dim!(n, div_cone(u, d, &mut self.t2[b..b + n]));
        }
    }

    /// Solves [0 Gᵀ; G −W²] [dx; dz] = [bx; bz] in place: (x2, z2) if `second`,
    /// else (x1, z1), with `REFINE` steps of iterative refinement on the full
    /// system (the reduced one loses accuracy as W⁻² grows near the boundary:
    /// without refinement 610 verdicts of the GFO problem set's 2,000 are lost;
    /// one step keeps every verdict). H's Cholesky factor is in `hm`.
    #[inline(always)]
    fn kkt_solve(&mut self, second: bool, l: usize) {
        let nt = nt!(self);
        let (bx, bz) = if second {
            (&mut self.x2, &mut self.z2)
        } else {
            (&mut self.x1, &mut self.z1)
        };
        let k = Kkt {
            g: &self.g,
            l,
            nt,
            hm: &self.hm,
        };
        self.rbx.copy_from_slice(bx);
        self.rbz.copy_from_slice(bz);
        k.reduced(bx, bz, &mut self.t3, &mut self.tl);
        for _ in 0..REFINE {
            // e = rhs − K (dx, dz).
            gt_mul(&self.g, bz, l, &mut self.ex);
            for i in 0..l {
                self.ex[i] = self.rbx[i] - self.ex[i];
            }
            g_mul(&self.g, bx, l, &mut self.ez);
            k.nt.w2(bz, &mut self.t3);
            for r in 0..self.ez.len() {
                self.ez[r] = self.rbz[r] - self.ez[r] + self.t3[r];
            }
            k.reduced(&mut self.ex, &mut self.ez, &mut self.t3, &mut self.tl);
            for i in 0..l {
                bx[i] += self.ex[i];
            }
            for r in 0..bz.len() {
                bz[r] += self.ez[r];
            }
        }
    }

    /// Largest α keeping s + αΔs, z + αΔz in K and τ, κ ≥ 0 (Δs in `ds`, Δz in `dz`).
    fn max_step(&self, dtau: f64, dkappa: f64, tau: f64, kappa: f64) -> f64 {
        let mut a = f64::INFINITY;
        for r in 0..self.nlin {
            if self.ds[r] < 0.0 {
                a = a.min(-self.s[r] / self.ds[r]);
            }
            if self.dz[r] < 0.0 {
                a = a.min(-self.z[r] / self.dz[r]);
            }
        }
        for &(b, n) in &self.soc {
            a = a.min(by_dim!(n, soc_step(&self.s[b..b + n], &self.ds[b..b + n])));
            a = a.min(by_dim!(n, soc_step(&self.z[b..b + n], &self.dz[b..b + n])));
        }
        if dtau < 0.0 {
            a = a.min(-tau / dtau);
        }
        if dkappa < 0.0 {
            a = a.min(-kappa / dkappa);
        }
        a
    }
}

/// The NT scaling of one iteration, applied to vectors of K's dimension.
struct Nt<'a> {
    m: usize,
    soc: &'a [(usize, usize)],
    wl: &'a [f64],
    wv: &'a [f64],
    beta: &'a [f64],
}

impl Nt<'_> {
    /// out = W x.
    #[inline(always)]
    fn w(&self, x: &[f64], out: &mut [f64]) {
        for r in 0..self.m {
            out[r] = self.wl[r] * x[r];
        }
        for (q, &(b, n)) in self.soc.iter().enumerate() {
            let (v, xb) = (&self.wv[b..b + n], &x[b..b + n]);
            by_dim!(n, w_cone(v, self.beta[q], xb, &mut out[b..b + n]));
        }
    }

    /// out = W² x (`inv` false) or W⁻² x (`inv` true). With a = v·x, b = Jv·x:
    /// W² x = β² (2 v (2a‖v‖² − b) − 2a Jv + x),
    /// W⁻² x = (2 Jv (2b‖v‖² − a) − 2b v + x)/β².
    #[inline(always)]
    fn square(&self, x: &[f64], out: &mut [f64], inv: bool) {
        for r in 0..self.m {
            let w2 = self.wl[r] * self.wl[r];
            out[r] = if inv { x[r] / w2 } else { x[r] * w2 };
        }
        for (q, &(b, n)) in self.soc.iter().enumerate() {
            let (v, xb, ob) = (&self.wv[b..b + n], &x[b..b + n], &mut out[b..b + n]);
            by_dim!(n, square_cone(v, self.beta[q], xb, ob, inv));
        }
    }

    #[inline(always)]
    fn w2(&self, x: &[f64], out: &mut [f64]) {
        self.square(x, out, false);
    }
}

// One cone's blocks. Each kernel takes the block's slices; `N` is its dimension
// where the compiler should know it (the friction cones' 3, so that the loops
// unroll), or 0 for the slices' own length.

/// The block's dimension: N, or the slice's length for N = 0.
#[inline(always)]
fn dim<const N: usize>(x: &[f64]) -> usize {
    if N > 0 {
        N
    } else {
        x.len()
    }
}

/// NT scaling of one cone (see [`DenseConic::scaling`]): v into `v`, λ = W z into
/// `lam`; β, or `None` if s or z is not strictly inside.
#[inline(always)]
fn scaling_cone<const N: usize>(
    s: &[f64],
    z: &[f64],
    v: &mut [f64],
    lam: &mut [f64],
) -> Option<f64> {
    let n = dim::<N>(s);
    let (s, z, v) = (&s[..n], &z[..n], &mut v[..n]);
    let (ds, dz) = (jdet(s), jdet(z));
    if !(s[0] > 0.0 && z[0] > 0.0 && ds > 0.0 && dz > 0.0) {
        return None;
    }
    let (ns, nz) = (ds.sqrt(), dz.sqrt());
    // s̄ = s/√det s, z̄ = z/√det z; γ² = (1 + s̄·z̄)/2; the scaling point
    // w̄ = (s̄ + J z̄)/2γ (Q_w̄ z̄ = s̄); W̄ = Q_v with v = w̄^½ =
    // (w̄ + e)/√(2 (w̄₀ + 1)); W = β W̄, β = (det s / det z)^¼.
    let gamma = ((1.0 + dot(s, z) / (ns * nz)) * 0.5).sqrt();
    let w0 = (s[0] / ns + z[0] / nz) / (2.0 * gamma);
    let d = (2.0 * (w0 + 1.0)).sqrt();
    v[0] = (w0 + 1.0) / d;
    for i in 1..n {
        v[i] = (s[i] / ns - z[i] / nz) / (2.0 * gamma) / d;
    }
    let beta = (ns / nz).sqrt();
    w_cone::<N>(v, beta, z, lam);
    Some(beta)
}

/// out = W x on one cone: β (2 v (v·x) − J x).
#[inline(always)]
fn w_cone<const N: usize>(v: &[f64], beta: f64, x: &[f64], out: &mut [f64]) {
    let n = dim::<N>(v);
    let (v, x, out) = (&v[..n], &x[..n], &mut out[..n]);
    let a = dot(v, x);
    out[0] = beta * (2.0 * v[0] * a - x[0]);
    for i in 1..n {
        out[i] = beta * (2.0 * v[i] * a + x[i]);
    }
}

/// out = W² x (`inv` false) or W⁻² x (`inv` true) on one cone (see [`Nt::square`]).
#[inline(always)]
fn square_cone<const N: usize>(v: &[f64], beta: f64, x: &[f64], out: &mut [f64], inv: bool) {
    let n = dim::<N>(v);
    let (v, x, out) = (&v[..n], &x[..n], &mut out[..n]);
    let vv = dot(v, v);
    let a = dot(v, x);
    let jb = 2.0 * v[0] * x[0] - a;
    let beta2 = beta * beta;
    if inv {
        let (p, r) = (2.0 * (2.0 * jb * vv - a), 2.0 * jb);
        out[0] = (p * v[0] - r * v[0] + x[0]) / beta2;
        for i in 1..n {
            out[i] = (-p * v[i] - r * v[i] + x[i]) / beta2;
        }
    } else {
        let (p, r) = (2.0 * (2.0 * a * vv - jb), 2.0 * a);
        out[0] = beta2 * (p * v[0] - r * v[0] + x[0]);
        for i in 1..n {
            out[i] = beta2 * (p * v[i] + r * v[i] + x[i]);
        }
    }
}

/// H += (W⁻¹ G_b)ᵀ (W⁻¹ G_b) for one cone's rows G_b (n × l); U = W⁻¹ G_b in `u`,
/// its column j (2 Jv (Jv·g_j) − J g_j)/β.
#[inline(always)]
fn normal_cone<const N: usize>(
    v: &[f64],
    beta: f64,
    gb: &[f64],
    l: usize,
    u: &mut [f64],
    hm: &mut [f64],
) {
    let n = dim::<N>(v);
    let (v, gb, u) = (&v[..n], &gb[..n * l], &mut u[..n * l]);
    let ib = 1.0 / beta;
    for j in 0..l {
        let mut t = v[0] * gb[j];
        for k in 1..n {
            t -= v[k] * gb[k * l + j];
        }
        u[j] = (2.0 * v[0] * t - gb[j]) * ib;
        for k in 1..n {
            u[k * l + j] = (gb[k * l + j] - 2.0 * v[k] * t) * ib;
        }
    }
    for k in 0..n {
        let uk = &u[k * l..(k + 1) * l];
        for i in 0..l {
            for j in 0..=i {
                hm[i * l + j] += uk[i] * uk[j];
            }
        }
    }
}

/// out = −λ∘λ − a∘c + σμ e on one cone, with u∘x = (u·x, u₀ x̄ + x₀ ū).
#[inline(always)]
fn corrector_cone<const N: usize>(la: &[f64], a: &[f64], c: &[f64], smu: f64, out: &mut [f64]) {
    let n = dim::<N>(la);
    let (la, a, c, out) = (&la[..n], &a[..n], &c[..n], &mut out[..n]);
    out[0] = -dot(la, la) - dot(a, c) + smu;
    for i in 1..n {
        out[i] = -2.0 * la[0] * la[i] - (a[0] * c[i] + c[0] * a[i]);
    }
}

/// out = u \ d on one cone (the inverse of the Jordan product by u).
#[inline(always)]
fn div_cone<const N: usize>(u: &[f64], d: &[f64], out: &mut [f64]) {
    let n = dim::<N>(u);
    let (u, d, out) = (&u[..n], &d[..n], &mut out[..n]);
    let x0 = (2.0 * u[0] * d[0] - dot(u, d)) / jdet(u);
    out[0] = x0;
    for i in 1..n {
        out[i] = (d[i] - x0 * u[i]) / u[0];
    }
}

/// The scaled KKT operator of one iteration.
struct Kkt<'a> {
    g: &'a [f64],
    l: usize,
    nt: Nt<'a>,
    hm: &'a [f64],
}

impl Kkt<'_> {
    /// (bx, bz) ← the solution of [0 Gᵀ; G −W²] [dx; dz] = [bx; bz]:
    /// dx = H⁻¹(bx + GᵀW⁻²bz), dz = W⁻²(G dx − bz).
    #[inline(always)]
    fn reduced(&self, bx: &mut [f64], bz: &mut [f64], t3: &mut [f64], tl: &mut [f64]) {
        let l = self.l;
        self.nt.square(bz, t3, true);
        gt_mul(self.g, t3, l, tl);
        for i in 0..l {
            bx[i] += tl[i];
        }
        chol_solve(self.hm, l, bx);
        g_mul(self.g, bx, l, t3);
        for r in 0..bz.len() {
            t3[r] -= bz[r];
        }
        self.nt.square(t3, bz, true);
    }
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline(always)]
fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// u₀² − ‖ū‖².
#[inline(always)]
fn jdet(u: &[f64]) -> f64 {
    u[0] * u[0] - u[1..].iter().map(|v| v * v).sum::<f64>()
}

/// out = G x (G row-major M × n).
#[inline(always)]
fn g_mul(g: &[f64], x: &[f64], l: usize, out: &mut [f64]) {
    for (o, gr) in out.iter_mut().zip(g.chunks_exact(l)) {
        *o = dot(gr, x);
    }
}

/// out = Gᵀ y.
#[inline(always)]
fn gt_mul(g: &[f64], y: &[f64], l: usize, out: &mut [f64]) {
    out[..l].fill(0.0);
    for (gr, &yr) in g.chunks_exact(l).zip(y) {
        for (o, &gv) in out.iter_mut().zip(gr) {
            *o += gv * yr;
        }
    }
}

/// Whether u lies in K (first m entries ≥ 0, then the cones).
fn in_cone(u: &[f64], m: usize, soc: &[(usize, usize)]) -> bool {
    u[..m].iter().all(|v| *v >= 0.0)
        && soc.iter().all(|&(b, n)| {
            let c = &u[b..b + n];
            c[0] >= 0.0 && jdet(c) >= 0.0
        })
}

/// Moves u into the interior of K: u + (1 + t) e where t = −(smallest
/// eigenvalue), when that is not already clearly positive.
fn push_inside(u: &mut [f64], m: usize, soc: &[(usize, usize)]) {
    let mut t = f64::NEG_INFINITY;
    for v in &u[..m] {
        t = t.max(-v);
    }
    for &(b, n) in soc {
        let c = &u[b..b + n];
        t = t.max(norm(&c[1..]) - c[0]);
    }
    let scale = norm(u).max(1.0);
    if t >= -1e-8 * scale {
        let shift = 1.0 + t;
        for v in &mut u[..m] {
            *v += shift;
        }
        for &(b, _) in soc {
            u[b] += shift;
        }
    }
}

/// Largest α with x + α d in SOC(n), x strictly inside (∞ if no bound).
#[inline(always)]
fn soc_step<const N: usize>(x: &[f64], d: &[f64]) -> f64 {
    let n = dim::<N>(x);
    let (x, d) = (&x[..n], &d[..n]);
    // det(x + αd) = A α² + 2B α + C, C > 0; the first positive root with
    // x₀ + α d₀ ≥ 0 is where the ray leaves the cone.
    let a = jdet(d);
    let b = 2.0 * x[0] * d[0] - dot(x, d);
    let c = jdet(x);
    let mut best = f64::INFINITY;
    let mut consider = |r: f64| {
        if r > 0.0 && x[0] + r * d[0] >= 0.0 && r < best {
            best = r;
        }
    };
    if a.abs() <= 1e-300 {
        if b < 0.0 {
            consider(-c / (2.0 * b));
        }
    } else {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            // Stable roots of A α² + 2B α + C.
            let qv = -(b + b.signum() * sq);
            if qv != 0.0 {
                consider(qv / a);
                consider(c / qv);
            }
        }
    }
    if x[0] + best.min(1e300) * d[0] < 0.0 {
        // Guard: x₀ must stay positive (only reachable through rounding).
        if d[0] < 0.0 {
            best = best.min(-x[0] / d[0]);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A workspace with one cone of dimension `n` holding s and z.
    fn one_cone(s: &[f64], z: &[f64]) -> DenseConic {
        let n = s.len();
        let mut p = DenseConic::default();
        p.begin(1);
        p.end_linear();
        for _ in 0..n {
            p.push_row([0.0], 0.0);
        }
        p.end_cone();
        p.size();
        p.s.copy_from_slice(s);
        p.z.copy_from_slice(z);
        p
    }

    fn apply(f: impl Fn(&[f64], &mut [f64]), x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        f(x, &mut out);
        out
    }

    #[test]
    fn nt_scaling_maps_z_and_s_to_the_same_point() {
        for (s, z) in [
            (vec![2.0, 0.3, -0.5], vec![1.5, -0.7, 0.2]),
            (vec![3.0, 0.3, -0.5, 1.2], vec![1.5, -0.7, 0.2, 0.4]),
        ] {
            let mut p = one_cone(&s, &z);
            assert!(p.scaling());
            let nt = nt!(p);
            let wz = apply(|x, o| nt.w(x, o), &z);
            // W⁻¹ s = W (W⁻² s).
            let wi2s = apply(|x, o| nt.square(x, o, true), &s);
            let wis = apply(|x, o| nt.w(x, o), &wi2s);
            for i in 0..s.len() {
                assert!(
                    (wz[i] - wis[i]).abs() < 1e-12,
                    "W z ≠ W⁻¹ s: {wz:?} {wis:?}"
                );
                assert!((wz[i] - p.lam[i]).abs() < 1e-12);
            }
            // W² = W·W and W⁻² W² = I on a test vector.
            let x: Vec<f64> = (0..s.len()).map(|i| 0.3 + 0.7 * i as f64).collect();
            let ww = apply(|v, o| nt.w(v, o), &apply(|v, o| nt.w(v, o), &x));
            let w2 = apply(|v, o| nt.w2(v, o), &x);
            let back = apply(|v, o| nt.square(v, o, true), &w2);
            for i in 0..x.len() {
                assert!((ww[i] - w2[i]).abs() < 1e-12, "W² ≠ W·W");
                assert!((back[i] - x[i]).abs() < 1e-12, "W⁻² W² ≠ I");
            }
        }
    }

    #[test]
    fn soc_step_stops_at_the_boundary() {
        let x = [1.0, 0.0, 0.0];
        let d = [0.0, 1.0, 0.0];
        assert!((soc_step::<0>(&x, &d) - 1.0).abs() < 1e-12);
        let d = [1.0, 0.5, 0.0];
        assert!(soc_step::<0>(&x, &d).is_infinite());
        let d = [-1.0, 0.0, 0.0];
        assert!((soc_step::<0>(&x, &d) - 1.0).abs() < 1e-12);
        let (x, d) = ([2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
        assert!((soc_step::<0>(&x, &d) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_jordan_division_inverts_the_product() {
        for (u, d) in [
            (vec![2.0, 0.5, -0.3], vec![0.7, -0.2, 1.1]),
            (vec![2.0, 0.5, -0.3, 0.4], vec![0.7, -0.2, 1.1, -0.6]),
        ] {
            let mut p = one_cone(&u, &u);
            p.lam.copy_from_slice(&u);
            p.t3.copy_from_slice(&d);
            p.lambda_div();
            let x = &p.t2;
            // u∘x = (u·x, u₀ x̄ + x₀ ū).
            let mut prod = vec![dot(&u, x)];
            prod.extend((1..u.len()).map(|i| u[0] * x[i] + x[0] * u[i]));
            for i in 0..u.len() {
                assert!((prod[i] - d[i]).abs() < 1e-12);
            }
        }
    }

    /// max x₀ + x₁ s.t. ‖(x₀, x₁, x₂)‖ ≤ 1 (an SOC(4)) and x₂ ≥ 0.5: the optimum
    /// is x₀ = x₁ = √(3/8), x₂ = 1/2 (the largest sum on the circle left by x₂).
    #[test]
    fn a_four_dimensional_cone_with_a_linear_row() {
        let mut p = DenseConic::default();
        p.begin(3);
        p.objective_mut().copy_from_slice(&[-1.0, -1.0, 0.0]);
        p.push_row([0.0, 0.0, -1.0], -0.5);
        p.end_linear();
        p.push_row([0.0, 0.0, 0.0], 1.0);
        for i in 0..3 {
            p.push_row((0..3).map(|j| if i == j { -1.0 } else { 0.0 }), 0.0);
        }
        p.end_cone();
        assert_eq!(p.solve(), Ok(Verdict::Optimal));
        let want = [(3.0f64 / 8.0).sqrt(), (3.0f64 / 8.0).sqrt(), 0.5];
        for (x, w) in p.solution().iter().zip(want) {
            assert!((x - w).abs() < 1e-7, "{:?}", p.solution());
        }
    }

    /// x ≥ 1 and x ≤ 0 with |x| ≤ 2 known: a proved infeasibility; without the
    /// bound, no verdict.
    #[test]
    fn infeasibility_needs_a_bound() {
        let build = |p: &mut DenseConic| {
            p.begin(1);
            p.objective_mut()[0] = 1.0;
            p.push_row([-1.0], -1.0);
            p.push_row([1.0], 0.0);
            p.end_linear();
        };
        let mut p = DenseConic::default();
        build(&mut p);
        p.set_x_bound(2.0);
        assert_eq!(p.solve(), Ok(Verdict::Infeasible));
        build(&mut p);
        assert_eq!(p.solve(), Err(Numerical));
    }
}
