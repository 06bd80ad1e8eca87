//! The primal–dual interior-point path of `min_normal` (docs/math/grasp_forces.md
//! "min_normal, primal–dual"): minimise Σ f_n over `f = G⁺(−w) + N λ` (the
//! Karlsruhe paper §4.3) subject to the exact Coulomb cones `|f_t| ≤ μ f_n`
//! (second-order cones), SF torsion, normal bounds and joint torque limits (linear
//! rows), as the conic program `min cᵀλ s.t. Gλ + s = h, s ∈ K` in the L = dim ker G
//! unknowns λ. Homogeneous self-dual embedding, Nesterov–Todd scaling, Mehrotra
//! predictor–corrector; each Newton system reduces to one L × L Cholesky factor.
//! Needs no interior starting point, and proves infeasibility by a Farkas
//! certificate (z ∈ K, Gᵀz = 0, hᵀz < 0) checked on the iterate.
//!
//! Applicability ([`PrimalDualMinNormal::applies`]): every contact P, PF or SF
//! with μ > 0 and 1 ≤ dim ker G. Contacts whose force is fixed (sliding contacts
//! on their cone boundary) are not covered: such problems go elsewhere. The
//! answer is `Optimal` only after equilibrium, every cone, bound and torque row
//! and the duality gap have been measured on the returned force; buffers are sized
//! on the first solve, afterwards a solve does not allocate.
// Index loops mirror the block algebra of the derivation (rows of G, 3 × 3 blocks).
#![allow(clippy::needless_range_loop)]

use crate::contact::ContactModel;
use crate::grasp::gfo::{
    build_rows, lambda_bound, lambda_rows, null_row_major, particular_checked,
};
use crate::grasp::gfo::{GfoError, GfoProblem, Row};
use crate::math::dense::{chol, chol_solve};

/// Primal and dual residual tolerance (relative to max(1, ‖h‖), max(1, ‖c‖)).
const FEAS_TOL: f64 = 1e-8;
/// Duality gap tolerance, relative to 1 + |Σ f_n|.
const GAP_TOL: f64 = 1e-8;
/// Slack with which the returned force must meet every cone and row, relative
/// to 1 + the largest |h_k|, and equilibrium, relative to 1 + |w|.
const VERIFY_TOL: f64 = 5e-8;
/// Iterations at most.
const MAX_ITER: usize = 60;
/// Fraction of the step to the boundary taken.
const STEP: f64 = 0.99;
/// Steps of iterative refinement of each Newton solve on the full KKT system.
const REFINE: usize = 1;

/// Why the primal–dual path gave no verified answer.
#[derive(Debug, Clone, PartialEq)]
pub enum PrimalDualFailure {
    /// The problem is outside what this solver covers (see `applies`).
    NotApplicable,
    /// The problem itself is wrong (wrench out of the range of G, …).
    Problem(GfoError),
    /// No convergence, a singular Newton system, or an end point that fails
    /// the checks.
    Numerical,
}

/// What the primal–dual path proved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PrimalDualOutcome {
    /// Converged; equilibrium, cones, rows and gap measured within tolerance.
    /// Carries Σ f_n.
    Optimal(f64),
    /// A Farkas certificate of infeasibility was found and checked.
    Infeasible,
}

/// Workspace of the primal–dual method (sized on the first solve).
#[derive(Debug, Clone, Default)]
pub struct PrimalDualMinNormal {
    rows: Vec<Row>,
    f0: Vec<f64>,
    null_rm: Vec<f64>,
    la: Vec<f64>,
    lc: Vec<f64>,
    /// G (M × L row-major) and h of Gλ + s = h: first the linear rows, then
    /// three rows per cone.
    g: Vec<f64>,
    h: Vec<f64>,
    c: Vec<f64>,
    obj0: f64,
    /// A bound on ‖λ‖ over the feasible set (∞ without normal bounds).
    lambda_bound: f64,
    nlin: usize,
    /// (offset of the contact block) per cone.
    cone_off: Vec<usize>,
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    /// Scaling: w_k for the linear rows (then 0 for cone rows); W and W⁻¹ per cone.
    wl: Vec<f64>,
    wc: Vec<[[f64; 3]; 3]>,
    wci: Vec<[[f64; 3]; 3]>,
    lam: Vec<f64>,
    hm: Vec<f64>,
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
    rbx: Vec<f64>,
    rbz: Vec<f64>,
    ex: Vec<f64>,
    ez: Vec<f64>,
    t3: Vec<f64>,
    tl: Vec<f64>,
    f: Vec<f64>,
    lambda: Vec<f64>,
    /// Σ f_n of the last optimum.
    pub objective: f64,
    /// Iterations of the last solve.
    pub iterations: usize,
}

impl PrimalDualMinNormal {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether this solver covers `p`: contacts P, PF or SF with μ > 0 (PF, SF)
    /// and at least one internal-force dimension.
    pub fn applies(p: &GfoProblem<'_>) -> bool {
        p.grip.internal_dim() >= 1
            && p.contacts
                .iter()
                .all(|c| c.model == ContactModel::P || (c.mu > 0.0 && c.mu.is_finite()))
    }

    /// λ of the last optimum.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// f = f₀ + N λ of the last optimum (contact-frame components).
    pub fn force(&self) -> &[f64] {
        &self.f
    }

    /// Minimises Σ f_n, or proves that nothing is admissible.
    pub fn solve(&mut self, p: &GfoProblem<'_>) -> Result<PrimalDualOutcome, PrimalDualFailure> {
        if !Self::applies(p) {
            return Err(PrimalDualFailure::NotApplicable);
        }
        particular_checked(p, &mut self.f0).map_err(PrimalDualFailure::Problem)?;
        self.setup(p);
        let out = self.iterate()?;
        if let PrimalDualOutcome::Optimal(_) = out {
            self.finish(p)?;
            return Ok(PrimalDualOutcome::Optimal(self.objective));
        }
        Ok(out)
    }

    /// Builds G, h, c in λ-space and sizes the buffers.
    fn setup(&mut self, p: &GfoProblem<'_>) {
        let l = p.grip.internal_dim();
        let n = p.grip.ncols();
        null_row_major(p, &mut self.null_rm);
        build_rows(p, 8, false, &mut self.rows);
        let m = self.rows.len();
        lambda_rows(
            p,
            &self.rows,
            &self.f0,
            &self.null_rm,
            &mut self.la,
            &mut self.lc,
        );
        self.cone_off.clear();
        for (i, ct) in p.contacts.iter().enumerate() {
            if ct.model != ContactModel::P {
                self.cone_off.push(p.grip.offsets[i]);
            }
        }
        let k = self.cone_off.len();
        let mm = m + 3 * k;
        self.nlin = m;
        self.g.clear();
        self.h.clear();
        // Linear rows a·λ + c ≥ 0, scaled to ‖a‖ = 1: G = −a, h = c.
        for r in 0..m {
            let a = &self.la[r * l..(r + 1) * l];
            let norm = a.iter().map(|v| v * v).sum::<f64>().sqrt();
            let sc = if norm > 0.0 { 1.0 / norm } else { 1.0 };
            self.g.extend(a.iter().map(|v| -v * sc));
            self.h.push(self.lc[r] * sc);
        }
        // Cones (μ f_n, f_x, f_y) ∈ SOC(3).
        for (q, &off) in self.cone_off.iter().enumerate() {
            let ci = p.grip.offsets.iter().position(|&o| o == off).unwrap_or(0);
            let mu = p.contacts[ci].mu;
            for (comp, scale) in [(2usize, mu), (0, 1.0), (1, 1.0)] {
                let nrow = &self.null_rm[(off + comp) * l..(off + comp + 1) * l];
                self.g.extend(nrow.iter().map(|v| -v * scale));
                self.h.push(scale * self.f0[off + comp]);
            }
            let _ = q;
        }
        self.lambda_bound = lambda_bound(p, &self.f0);
        self.c.clear();
        self.c.resize(l, 0.0);
        self.obj0 = 0.0;
        for (i, ct) in p.contacts.iter().enumerate() {
            let ni = p.grip.offsets[i] + ct.model.normal_index();
            self.obj0 += self.f0[ni];
            for q in 0..l {
                self.c[q] += self.null_rm[ni * l + q];
            }
        }
        for v in [
            &mut self.x,
            &mut self.rx,
            &mut self.x1,
            &mut self.x2,
            &mut self.tl,
            &mut self.lambda,
            &mut self.rbx,
            &mut self.ex,
        ] {
            v.resize(l, 0.0);
        }
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.wl,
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
        self.wc.resize(k, [[0.0; 3]; 3]);
        self.wci.resize(k, [[0.0; 3]; 3]);
        self.hm.resize(l * l, 0.0);
        self.f.resize(n, 0.0);
    }

    /// The homogeneous self-dual iteration; leaves λ = x/τ in `lambda`. The
    /// common sizes (L ≤ 6: up to four PF or three SF contacts) get a copy of
    /// [`Self::iterate_in`] compiled for their L, every loop over λ unrolled.
    fn iterate(&mut self) -> Result<PrimalDualOutcome, PrimalDualFailure> {
        match self.c.len() {
            1 => self.iterate_in(1),
            2 => self.iterate_in(2),
            3 => self.iterate_in(3),
            4 => self.iterate_in(4),
            5 => self.iterate_in(5),
            6 => self.iterate_in(6),
            l => self.iterate_dyn(l),
        }
    }

    #[inline(never)]
    fn iterate_dyn(&mut self, l: usize) -> Result<PrimalDualOutcome, PrimalDualFailure> {
        self.iterate_in(l)
    }

    /// [`Self::iterate`] for L = `l` (inlined, so that a constant `l` specialises it).
    #[inline(always)]
    fn iterate_in(&mut self, l: usize) -> Result<PrimalDualOutcome, PrimalDualFailure> {
        let mm = self.h.len();
        let m = self.nlin;
        let nu = (m + self.cone_off.len()) as f64;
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
            return Err(PrimalDualFailure::Numerical);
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
        push_inside(&mut self.s, m);
        push_inside(&mut self.z, m);
        let (mut tau, mut kappa) = (1.0f64, 1.0f64);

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
            let total = self.obj0 + pcost;
            let gtol = GAP_TOL * (1.0 + total.abs());
            if pres <= FEAS_TOL
                && dres <= FEAS_TOL
                && gap / (tau * tau) <= gtol
                && (pcost - dcost).abs() <= gtol
            {
                for i in 0..l {
                    self.lambda[i] = self.x[i] / tau;
                }
                return Ok(PrimalDualOutcome::Optimal(total));
            }
            if hz < 0.0 {
                // ‖Gᵀz‖ = ‖r_x − cτ‖.
                let mut s2 = 0.0;
                for i in 0..l {
                    let v = self.rx[i] - self.c[i] * tau;
                    s2 += v * v;
                }
                // ẑ = z / (−hᵀz) ∈ K with hᵀẑ = −1 and ‖Gᵀẑ‖ = ε: any feasible λ has
                // −1 = hᵀẑ = λᵀGᵀẑ + sᵀẑ ≥ −ε ‖λ‖, so ‖λ‖ ≥ 1/ε; with every
                // ‖λ‖ ≤ B (finite normal bounds) ε B < 1 proves infeasibility.
                let eps = s2.sqrt() / (-hz);
                if in_cone(&self.z, m) {
                    if eps * self.lambda_bound < 0.5 {
                        return Ok(PrimalDualOutcome::Infeasible);
                    }
                    if !self.lambda_bound.is_finite() && eps <= FEAS_TOL * cnorm {
                        // Unbounded forces: leave the verdict to the general solver.
                        return Err(PrimalDualFailure::Numerical);
                    }
                }
            }
            let mu = (gap + tau * kappa) / (nu + 1.0);

            // Nesterov–Todd scaling: W z = W⁻¹ s = λ.
            if !self.scaling() {
                return Err(PrimalDualFailure::Numerical);
            }
            // H = Gᵀ W⁻² G.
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
            for (q, wi) in self.wci.iter().enumerate() {
                let b = m + 3 * q;
                let g0 = &self.g[b * l..(b + 3) * l];
                // (W⁻¹ G_b) row by row into t-space, accumulated as outer products.
                for i in 0..l {
                    let u = [
                        wi[0][0] * g0[i] + wi[0][1] * g0[l + i] + wi[0][2] * g0[2 * l + i],
                        wi[1][0] * g0[i] + wi[1][1] * g0[l + i] + wi[1][2] * g0[2 * l + i],
                        wi[2][0] * g0[i] + wi[2][1] * g0[l + i] + wi[2][2] * g0[2 * l + i],
                    ];
                    for j in 0..=i {
                        let v = [
                            wi[0][0] * g0[j] + wi[0][1] * g0[l + j] + wi[0][2] * g0[2 * l + j],
                            wi[1][0] * g0[j] + wi[1][1] * g0[l + j] + wi[1][2] * g0[2 * l + j],
                            wi[2][0] * g0[j] + wi[2][1] * g0[l + j] + wi[2][2] * g0[2 * l + j],
                        ];
                        self.hm[i * l + j] += u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
                    }
                }
            }
            if !chol(&mut self.hm, l) {
                return Err(PrimalDualFailure::Numerical);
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
            self.apply_w(false); // t1 = W dz
            for r in 0..mm {
                self.t2[r] = -self.lam[r] - self.t1[r];
            }
            self.apply_w_to_t2_into_ds(); // ds = W t2
            let dkappa_a = (dk_aff - kappa * dtau_a) / tau;
            let alpha_a = self.max_step(m, dtau_a, dkappa_a, tau, kappa).min(1.0);
            let sigma = (1.0 - alpha_a).powi(3).clamp(1e-8, 1.0);

            // Combined step: d_s = −λ∘λ − (W⁻¹Δs_a)∘(WΔz_a) + σμe, into t3.
            self.corrector_ds(m, sigma * mu);
            // t2 = λ \ d_s.
            self.lambda_div(m);
            // rhs_z = −(1−σ) r_z − W t2.
            self.apply_w_t2_into_t1();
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
            self.apply_w(false); // t1 = W dz
            for r in 0..mm {
                self.t2[r] -= self.t1[r];
            }
            self.apply_w_to_t2_into_ds();
            let dkappa = (dk - kappa * dtau) / tau;
            let alpha = (STEP * self.max_step(m, dtau, dkappa, tau, kappa)).min(1.0);
            if alpha.is_nan() || alpha <= 0.0 {
                return Err(PrimalDualFailure::Numerical);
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
                return Err(PrimalDualFailure::Numerical);
            }
        }
        Err(PrimalDualFailure::Numerical)
    }

    /// Computes the NT scaling of (s, z) and λ = W z. False if an iterate left
    /// the interior.
    fn scaling(&mut self) -> bool {
        let m = self.nlin;
        for r in 0..m {
            let (s, z) = (self.s[r], self.z[r]);
            if !(s > 0.0 && z > 0.0) {
                return false;
            }
            self.wl[r] = (s / z).sqrt();
            self.lam[r] = (s * z).sqrt();
        }
        for q in 0..self.cone_off.len() {
            let b = m + 3 * q;
            let s = [self.s[b], self.s[b + 1], self.s[b + 2]];
            let z = [self.z[b], self.z[b + 1], self.z[b + 2]];
            let (ds, dz) = (jdet(&s), jdet(&z));
            if !(s[0] > 0.0 && z[0] > 0.0 && ds > 0.0 && dz > 0.0) {
                return false;
            }
            let (ns, nz) = (ds.sqrt(), dz.sqrt());
            let sb = [s[0] / ns, s[1] / ns, s[2] / ns];
            let zb = [z[0] / nz, z[1] / nz, z[2] / nz];
            let gamma = ((1.0 + sb[0] * zb[0] + sb[1] * zb[1] + sb[2] * zb[2]) * 0.5).sqrt();
            // w̄ = (s̄ + J z̄) / 2γ, the scaling point (Q_w̄ z̄ = s̄); W̄ = Q_v with
            // v = w̄^½ = (w̄ + e) / √(2 (w̄₀ + 1)).
            let wb = [
                (sb[0] + zb[0]) / (2.0 * gamma),
                (sb[1] - zb[1]) / (2.0 * gamma),
                (sb[2] - zb[2]) / (2.0 * gamma),
            ];
            let d = (2.0 * (wb[0] + 1.0)).sqrt();
            let v = [(wb[0] + 1.0) / d, wb[1] / d, wb[2] / d];
            let beta = (ns / nz).sqrt();
            let jv = [v[0], -v[1], -v[2]];
            let mut w = [[0.0; 3]; 3];
            let mut wi = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    let jij = if i != j {
                        0.0
                    } else if i == 0 {
                        1.0
                    } else {
                        -1.0
                    };
                    w[i][j] = beta * (2.0 * v[i] * v[j] - jij);
                    wi[i][j] = (2.0 * jv[i] * jv[j] - jij) / beta;
                }
            }
            for i in 0..3 {
                self.lam[b + i] = w[i][0] * z[0] + w[i][1] * z[1] + w[i][2] * z[2];
            }
            self.wc[q] = w;
            self.wci[q] = wi;
        }
        true
    }

    /// t1 = W dz.
    fn apply_w(&mut self, _inv: bool) {
        let m = self.nlin;
        for r in 0..m {
            self.t1[r] = self.wl[r] * self.dz[r];
        }
        for (q, w) in self.wc.iter().enumerate() {
            let b = m + 3 * q;
            let v = [self.dz[b], self.dz[b + 1], self.dz[b + 2]];
            for i in 0..3 {
                self.t1[b + i] = w[i][0] * v[0] + w[i][1] * v[1] + w[i][2] * v[2];
            }
        }
    }

    /// ds = W t2.
    fn apply_w_to_t2_into_ds(&mut self) {
        let m = self.nlin;
        for r in 0..m {
            self.ds[r] = self.wl[r] * self.t2[r];
        }
        for (q, w) in self.wc.iter().enumerate() {
            let b = m + 3 * q;
            let v = [self.t2[b], self.t2[b + 1], self.t2[b + 2]];
            for i in 0..3 {
                self.ds[b + i] = w[i][0] * v[0] + w[i][1] * v[1] + w[i][2] * v[2];
            }
        }
    }

    /// t1 = W t2.
    fn apply_w_t2_into_t1(&mut self) {
        let m = self.nlin;
        for r in 0..m {
            self.t1[r] = self.wl[r] * self.t2[r];
        }
        for (q, w) in self.wc.iter().enumerate() {
            let b = m + 3 * q;
            let v = [self.t2[b], self.t2[b + 1], self.t2[b + 2]];
            for i in 0..3 {
                self.t1[b + i] = w[i][0] * v[0] + w[i][1] * v[1] + w[i][2] * v[2];
            }
        }
    }

    /// t3 = −λ∘λ − t2∘t1 + σμ e (t2 = W⁻¹Δs_a, t1 = WΔz_a from the predictor).
    fn corrector_ds(&mut self, m: usize, smu: f64) {
        for r in 0..m {
            self.t3[r] = -self.lam[r] * self.lam[r] - self.t2[r] * self.t1[r] + smu;
        }
        for q in 0..self.cone_off.len() {
            let b = m + 3 * q;
            let (l0, l1, l2) = (self.lam[b], self.lam[b + 1], self.lam[b + 2]);
            let (a0, a1, a2) = (self.t2[b], self.t2[b + 1], self.t2[b + 2]);
            let (c0, c1, c2) = (self.t1[b], self.t1[b + 1], self.t1[b + 2]);
            self.t3[b] = -(l0 * l0 + l1 * l1 + l2 * l2) - (a0 * c0 + a1 * c1 + a2 * c2) + smu;
            self.t3[b + 1] = -2.0 * l0 * l1 - (a0 * c1 + c0 * a1);
            self.t3[b + 2] = -2.0 * l0 * l2 - (a0 * c2 + c0 * a2);
        }
    }

    /// t2 = λ \ t3 (the inverse of the Jordan product by λ).
    fn lambda_div(&mut self, m: usize) {
        for r in 0..m {
            self.t2[r] = self.t3[r] / self.lam[r];
        }
        for q in 0..self.cone_off.len() {
            let b = m + 3 * q;
            let u = [self.lam[b], self.lam[b + 1], self.lam[b + 2]];
            let d = [self.t3[b], self.t3[b + 1], self.t3[b + 2]];
            let x0 = (u[0] * d[0] - u[1] * d[1] - u[2] * d[2]) / jdet(&u);
            self.t2[b] = x0;
            self.t2[b + 1] = (d[1] - x0 * u[1]) / u[0];
            self.t2[b + 2] = (d[2] - x0 * u[2]) / u[0];
        }
    }

    /// Solves [0 Gᵀ; G −W²] [dx; dz] = [bx; bz] in place: (x2, z2) if `second`,
    /// else (x1, z1), with `REFINE` steps of iterative refinement on the full
    /// system (the reduced one loses accuracy as W⁻² grows near the boundary:
    /// without refinement 610 verdicts of the problem set's 2,000 are lost; one
    /// step keeps every verdict and iteration count of two). H's Cholesky
    /// factor is in `hm`.
    #[inline(always)]
    fn kkt_solve(&mut self, second: bool, l: usize) {
        let m = self.nlin;
        let (bx, bz) = if second {
            (&mut self.x2, &mut self.z2)
        } else {
            (&mut self.x1, &mut self.z1)
        };
        let k = Kkt {
            g: &self.g,
            l,
            m,
            wl: &self.wl,
            wc: &self.wc,
            wci: &self.wci,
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
            k.w2(bz, &mut self.t3);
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
    fn max_step(&self, m: usize, dtau: f64, dkappa: f64, tau: f64, kappa: f64) -> f64 {
        let mut a = f64::INFINITY;
        for r in 0..m {
            if self.ds[r] < 0.0 {
                a = a.min(-self.s[r] / self.ds[r]);
            }
            if self.dz[r] < 0.0 {
                a = a.min(-self.z[r] / self.dz[r]);
            }
        }
        for q in 0..self.cone_off.len() {
            let b = m + 3 * q;
            a = a.min(soc_step(&self.s[b..b + 3], &self.ds[b..b + 3]));
            a = a.min(soc_step(&self.z[b..b + 3], &self.dz[b..b + 3]));
        }
        if dtau < 0.0 {
            a = a.min(-tau / dtau);
        }
        if dkappa < 0.0 {
            a = a.min(-kappa / dkappa);
        }
        a
    }

    /// f = f₀ + N λ and the checks on it: equilibrium, every cone and row.
    fn finish(&mut self, p: &GfoProblem<'_>) -> Result<(), PrimalDualFailure> {
        let l = self.c.len();
        let n = self.f.len();
        for i in 0..n {
            let nrow = &self.null_rm[i * l..(i + 1) * l];
            self.f[i] = self.f0[i] + dot(nrow, &self.lambda);
        }
        let w = p.wrench.to_vector();
        let mut r2 = 0.0;
        for (i, wi) in w.iter().enumerate() {
            let ri: f64 = wi + (0..n).map(|j| p.grip.g[(i, j)] * self.f[j]).sum::<f64>();
            r2 += ri * ri;
        }
        if r2.sqrt() > VERIFY_TOL * (1.0 + p.wrench.norm()) {
            return Err(PrimalDualFailure::Numerical);
        }
        let scale = 1.0 + self.h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = VERIFY_TOL * scale;
        // Rows in force space: h·f_i ≥ g (scale of the row's coefficients).
        for r in &self.rows {
            let off = p.grip.offsets[r.contact];
            let dof = p.contacts[r.contact].model.dof();
            let v: f64 = (0..dof).map(|j| r.h[j] * self.f[off + j]).sum::<f64>() - r.g;
            let hn = r.h[..dof].iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if v.is_nan() || v < -tol * hn.max(1e-300) {
                return Err(PrimalDualFailure::Numerical);
            }
        }
        for (i, ct) in p.contacts.iter().enumerate() {
            if ct.model == ContactModel::P {
                continue;
            }
            let off = p.grip.offsets[i];
            let margin = ct.mu * self.f[off + 2] - self.f[off].hypot(self.f[off + 1]);
            if margin.is_nan() || margin < -tol {
                return Err(PrimalDualFailure::Numerical);
            }
        }
        self.objective = p.normal_sum(&self.f);
        Ok(())
    }
}

/// The scaled KKT operator of one iteration.
struct Kkt<'a> {
    g: &'a [f64],
    l: usize,
    m: usize,
    wl: &'a [f64],
    wc: &'a [[[f64; 3]; 3]],
    wci: &'a [[[f64; 3]; 3]],
    hm: &'a [f64],
}

impl Kkt<'_> {
    /// out = W⁻² v (`inv`) or W² v.
    #[inline(always)]
    fn scale2(&self, v: &[f64], out: &mut [f64], inv: bool) {
        let m = self.m;
        for r in 0..m {
            let w2 = self.wl[r] * self.wl[r];
            out[r] = if inv { v[r] / w2 } else { v[r] * w2 };
        }
        let ws = if inv { self.wci } else { self.wc };
        for (q, w) in ws.iter().enumerate() {
            let b = m + 3 * q;
            let x = [v[b], v[b + 1], v[b + 2]];
            let mut u = [0.0; 3];
            for i in 0..3 {
                u[i] = w[i][0] * x[0] + w[i][1] * x[1] + w[i][2] * x[2];
            }
            for i in 0..3 {
                out[b + i] = w[i][0] * u[0] + w[i][1] * u[1] + w[i][2] * u[2];
            }
        }
    }

    #[inline(always)]
    fn w2(&self, v: &[f64], out: &mut [f64]) {
        self.scale2(v, out, false);
    }

    /// (bx, bz) ← the solution of [0 Gᵀ; G −W²] [dx; dz] = [bx; bz]:
    /// dx = H⁻¹(bx + GᵀW⁻²bz), dz = W⁻²(G dx − bz).
    #[inline(always)]
    fn reduced(&self, bx: &mut [f64], bz: &mut [f64], t3: &mut [f64], tl: &mut [f64]) {
        let l = self.l;
        self.scale2(bz, t3, true);
        gt_mul(self.g, t3, l, tl);
        for i in 0..l {
            bx[i] += tl[i];
        }
        chol_solve(self.hm, l, bx);
        g_mul(self.g, bx, l, t3);
        for r in 0..bz.len() {
            t3[r] -= bz[r];
        }
        self.scale2(t3, bz, true);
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

/// u₀² − ‖u₁‖².
fn jdet(u: &[f64; 3]) -> f64 {
    u[0] * u[0] - u[1] * u[1] - u[2] * u[2]
}

/// out = G x (G row-major M × L).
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

/// Whether u lies in K (first m entries ≥ 0, then 3-cones).
fn in_cone(u: &[f64], m: usize) -> bool {
    u[..m].iter().all(|v| *v >= 0.0)
        && u[m..]
            .chunks_exact(3)
            .all(|b| b[0] >= 0.0 && b[0] * b[0] >= b[1] * b[1] + b[2] * b[2])
}

/// Moves u into the interior of K: u + (1 + t) e where t = −(smallest
/// eigenvalue), when that is not already clearly positive.
fn push_inside(u: &mut [f64], m: usize) {
    let mut t = f64::NEG_INFINITY;
    for v in &u[..m] {
        t = t.max(-v);
    }
    for b in u[m..].chunks_exact(3) {
        t = t.max(b[1].hypot(b[2]) - b[0]);
    }
    let scale = norm(u).max(1.0);
    if t >= -1e-8 * scale {
        let shift = 1.0 + t;
        for v in &mut u[..m] {
            *v += shift;
        }
        for b in u[m..].chunks_exact_mut(3) {
            b[0] += shift;
        }
    }
}

/// Largest α with x + α d in SOC(3), x strictly inside (∞ if no bound).
fn soc_step(x: &[f64], d: &[f64]) -> f64 {
    // det(x + αd) = A α² + 2B α + C, C > 0; the first positive root with
    // x₀ + α d₀ ≥ 0 is where the ray leaves the cone.
    let a = d[0] * d[0] - d[1] * d[1] - d[2] * d[2];
    let b = x[0] * d[0] - x[1] * d[1] - x[2] * d[2];
    let c = x[0] * x[0] - x[1] * x[1] - x[2] * x[2];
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

    #[test]
    fn nt_scaling_maps_z_and_s_to_the_same_point() {
        let mut pd = PrimalDualMinNormal::new();
        pd.nlin = 0;
        pd.cone_off = vec![0];
        pd.s = vec![2.0, 0.3, -0.5];
        pd.z = vec![1.5, -0.7, 0.2];
        pd.wl = vec![0.0; 3];
        pd.lam = vec![0.0; 3];
        pd.wc = vec![[[0.0; 3]; 3]];
        pd.wci = vec![[[0.0; 3]; 3]];
        assert!(pd.scaling());
        let (w, wi) = (pd.wc[0], pd.wci[0]);
        for i in 0..3 {
            let wz: f64 = (0..3).map(|j| w[i][j] * pd.z[j]).sum();
            let wis: f64 = (0..3).map(|j| wi[i][j] * pd.s[j]).sum();
            assert!((wz - wis).abs() < 1e-12, "W z ≠ W⁻¹ s: {wz} {wis}");
            assert!((wz - pd.lam[i]).abs() < 1e-12);
            for k in 0..3 {
                let p: f64 = (0..3).map(|j| w[i][j] * wi[j][k]).sum();
                let e = if i == k { 1.0 } else { 0.0 };
                assert!((p - e).abs() < 1e-12, "W W⁻¹ ≠ I");
            }
        }
    }

    #[test]
    fn soc_step_stops_at_the_boundary() {
        let x = [1.0, 0.0, 0.0];
        let d = [0.0, 1.0, 0.0];
        assert!((soc_step(&x, &d) - 1.0).abs() < 1e-12);
        let d = [1.0, 0.5, 0.0];
        assert!(soc_step(&x, &d).is_infinite());
        let d = [-1.0, 0.0, 0.0];
        assert!((soc_step(&x, &d) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_jordan_division_inverts_the_product() {
        let mut pd = PrimalDualMinNormal::new();
        pd.cone_off = vec![0];
        pd.lam = vec![2.0, 0.5, -0.3];
        pd.t3 = vec![0.7, -0.2, 1.1];
        pd.t2 = vec![0.0; 3];
        pd.lambda_div(0);
        let (u, x) = (&pd.lam, &pd.t2);
        let prod = [
            u[0] * x[0] + u[1] * x[1] + u[2] * x[2],
            u[0] * x[1] + x[0] * u[1],
            u[0] * x[2] + x[0] * u[2],
        ];
        for i in 0..3 {
            assert!((prod[i] - pd.t3[i]).abs() < 1e-12);
        }
    }
}
