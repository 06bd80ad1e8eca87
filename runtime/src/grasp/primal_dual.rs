//! The primal–dual interior-point path of `min_normal` (docs/math/grasp_forces.md
//! "min_normal, primal–dual"): minimise Σ f_n over `f = G⁺(−w) + N λ` (the
//! Karlsruhe paper §4.3) subject to the exact Coulomb cones `|f_t| ≤ μ f_n`
//! (second-order cones), SF torsion, normal bounds and joint torque limits (linear
//! rows), as the conic program `min cᵀλ s.t. Gλ + s = h, s ∈ K` in the L = dim ker G
//! unknowns λ, solved by the dense interior point of [`crate::grasp::dense_conic`]
//! (homogeneous self-dual embedding, Nesterov–Todd scaling, Mehrotra
//! predictor–corrector). Needs no interior starting point, and proves
//! infeasibility by a Farkas certificate (z ∈ K, Gᵀz ≈ 0, hᵀz < 0) checked on the
//! iterate against the bound on ‖λ‖ that the normal bounds give.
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
use crate::grasp::dense_conic::{DenseConic, Numerical, Verdict};
use crate::grasp::gfo::{
    build_rows, lambda_bound, lambda_rows, null_row_major, particular_checked, Pyramids,
};
use crate::grasp::gfo::{GfoError, GfoProblem, Row};

/// Slack with which the returned force must meet every cone and row, relative
/// to 1 + the largest |h_k|, and equilibrium, relative to 1 + |w|.
const VERIFY_TOL: f64 = 5e-8;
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
    /// The conic program in λ: first the linear rows, then three rows per cone.
    conic: DenseConic,
    f: Vec<f64>,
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
        self.conic.solution()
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
        let out = self.conic.solve();
        self.iterations = self.conic.iterations;
        match out {
            Ok(Verdict::Optimal) => {
                self.finish(p)?;
                Ok(PrimalDualOutcome::Optimal(self.objective))
            }
            Ok(Verdict::Infeasible) => Ok(PrimalDualOutcome::Infeasible),
            // An optimum only to the reduced tolerance is not claimed: the caller's
            // next method decides.
            Ok(Verdict::Almost) | Err(Numerical) => Err(PrimalDualFailure::Numerical),
        }
    }

    /// Builds G, h, c in λ-space.
    fn setup(&mut self, p: &GfoProblem<'_>) {
        let l = p.grip.internal_dim();
        let n = p.grip.ncols();
        null_row_major(p, &mut self.null_rm);
        build_rows(p, Pyramids::None, &mut self.rows);
        lambda_rows(
            p,
            &self.rows,
            &self.f0,
            &self.null_rm,
            &mut self.la,
            &mut self.lc,
        );
        let k = &mut self.conic;
        k.begin(l);
        // Linear rows a·λ + c ≥ 0, scaled to ‖a‖ = 1: G = −a, h = c.
        for (a, &c) in self.la.chunks_exact(l).zip(&self.lc) {
            k.push_unit_row(a.iter().map(|v| -v), c);
        }
        k.end_linear();
        // Cones (μ f_n, f_x, f_y) ∈ SOC(3).
        for (i, ct) in p.contacts.iter().enumerate() {
            if ct.model == ContactModel::P {
                continue;
            }
            let off = p.grip.offsets[i];
            for (comp, scale) in [(2usize, ct.mu), (0, 1.0), (1, 1.0)] {
                let nrow = &self.null_rm[(off + comp) * l..(off + comp + 1) * l];
                k.push_row(nrow.iter().map(|v| -v * scale), scale * self.f0[off + comp]);
            }
            k.end_cone();
        }
        k.set_x_bound(lambda_bound(p, &self.f0));
        let mut obj0 = 0.0;
        let c = k.objective_mut();
        for (i, ct) in p.contacts.iter().enumerate() {
            let ni = p.grip.offsets[i] + ct.model.normal_index();
            obj0 += self.f0[ni];
            for q in 0..l {
                c[q] += self.null_rm[ni * l + q];
            }
        }
        k.set_objective_offset(obj0);
        self.f.resize(n, 0.0);
    }

    /// f = f₀ + N λ and the checks on it: equilibrium, every cone and row.
    fn finish(&mut self, p: &GfoProblem<'_>) -> Result<(), PrimalDualFailure> {
        let l = self.conic.solution().len();
        let n = self.f.len();
        for i in 0..n {
            let nrow = &self.null_rm[i * l..(i + 1) * l];
            self.f[i] = self.f0[i] + dot(nrow, self.conic.solution());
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
        let scale = 1.0 + self.conic.h().iter().fold(0.0f64, |a, v| a.max(v.abs()));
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

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
