//! The λ-space fast path of `min_normal` (DESIGN §4 and §7): minimise Σ f_n over
//! `f = G⁺(−w) + N λ` (seed 003 §4.3) subject to the exact Coulomb cones
//! `|f_t| ≤ μ f_n`, SF torsion, normal bounds and joint torque limits, by a
//! log-barrier interior-point method with damped Newton steps on the L = dim ker G
//! unknowns λ (3 for three PF contacts, 6 for four).
//!
//! Barrier: `F_t(λ) = t Σ f_n − Σ_cones log(μ² f_n² − f_x² − f_y²) − Σ_rows log(h·f − g)`,
//! self-concordant with parameter ν = 2·#cones + #rows, so the damped step
//! `1/(1 + δ)` (δ the Newton decrement) stays inside the domain and no line search
//! with logarithms is needed; the duality gap of a centred point is ν/t. The start
//! is the Chebyshev centre of the 8-facet pyramid LP ([`MaxMarginSolver`]), strictly
//! inside every inscribed pyramid and hence strictly inside every cone. Buffers are
//! sized on the first solve; afterwards a solve does not allocate.

use crate::contact::ContactModel;
use crate::grasp::gfo::{build_rows, lambda_rows, GfoError, GfoProblem, Row};
use crate::grasp::max_margin::MaxMarginSolver;

/// Centring-parameter growth per outer iteration.
const T_GROWTH: f64 = 20.0;
/// Relative duality gap at which the barrier stops.
const GAP_REL: f64 = 1e-10;
/// Newton iterations per centring at most.
const MAX_NEWTON: usize = 60;

/// Why the fast path did not return an optimum.
#[derive(Debug, Clone, PartialEq)]
pub enum BarrierFailure {
    /// The problem itself is wrong (bad input, wrench out of range, …).
    Problem(GfoError),
    /// The fast path cannot start: the pyramid LP has no strictly interior point
    /// (the exact cones may still be feasible: use the general solver).
    NoInteriorStart,
    /// Newton's method lost strict feasibility or did not converge.
    Numerical,
}

/// Barrier-method workspace.
#[derive(Debug, Clone)]
pub struct BarrierMinNormal {
    warm: MaxMarginSolver,
    rows: Vec<Row>,
    a: Vec<f64>,
    c: Vec<f64>,
    /// (offset of the contact block, μ) of each cone.
    cones: Vec<(usize, f64)>,
    /// N row-major (n × L).
    null: Vec<f64>,
    obj: Vec<f64>,
    obj0: f64,
    lambda: Vec<f64>,
    trial: Vec<f64>,
    grad: Vec<f64>,
    hess: Vec<f64>,
    dir: Vec<f64>,
    gq: Vec<f64>,
    f: Vec<f64>,
    /// Σ f_n at the last solution.
    pub objective: f64,
    /// Newton steps of the last solve.
    pub newton_steps: usize,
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
            rows: Vec::new(),
            a: Vec::new(),
            c: Vec::new(),
            cones: Vec::new(),
            null: Vec::new(),
            obj: Vec::new(),
            obj0: 0.0,
            lambda: Vec::new(),
            trial: Vec::new(),
            grad: Vec::new(),
            hess: Vec::new(),
            dir: Vec::new(),
            gq: Vec::new(),
            f: Vec::new(),
            objective: f64::NAN,
            newton_steps: 0,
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
        // Warm start: the Chebyshev centre of the 8-facet pyramids (capped so it
        // exists when the margin is unbounded).
        let fmin_sum: f64 = p.limits.iter().map(|l| l.f_min).sum();
        let wscale = p.wrench.force.norm() + p.wrench.moment.norm() / 0.05;
        let cap = (wscale + fmin_sum).max(1e-3);
        match self.warm.solve_lambda(p, Some(cap)) {
            Ok(d) if d > 0.0 => {}
            Ok(_) => return Err(BarrierFailure::NoInteriorStart),
            Err(GfoError::Infeasible { .. }) => return Err(BarrierFailure::NoInteriorStart),
            Err(e) => return Err(BarrierFailure::Problem(e)),
        }
        let l = p.grip.internal_dim();
        let n = p.grip.ncols();
        // Problem data in λ-space.
        build_rows(p, 8, false, &mut self.rows);
        let m = self.rows.len();
        self.a.resize(m * l, 0.0);
        self.c.resize(m, 0.0);
        lambda_rows(p, &self.rows, &self.warm.f0, &mut self.a, &mut self.c);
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
            self.obj0 += self.warm.f0[ni];
            for q in 0..l {
                self.obj[q] += p.grip.null[(ni, q)];
            }
        }
        self.null.resize(n * l, 0.0);
        for i in 0..n {
            for q in 0..l {
                self.null[i * l + q] = p.grip.null[(i, q)];
            }
        }
        self.lambda.clear();
        self.lambda.extend_from_slice(self.warm.lambda());
        for v in [
            &mut self.trial,
            &mut self.grad,
            &mut self.dir,
            &mut self.gq,
        ] {
            v.resize(l, 0.0);
        }
        self.hess.resize(l * l, 0.0);
        self.f.resize(n, 0.0);
        self.newton_steps = 0;

        if l > 0 {
            let nu = (2 * self.cones.len() + m) as f64;
            let abs_tol = 1e-12 * (1.0 + cap);
            let mut obj = self.obj0 + dot(&self.obj, &self.lambda);
            let mut t = nu / obj.abs().max(abs_tol);
            loop {
                let last = nu / t <= GAP_REL * obj.abs() + abs_tol;
                self.centre(t, if last { 1e-18 } else { 1e-8 })?;
                obj = self.obj0 + dot(&self.obj, &self.lambda);
                if last {
                    break;
                }
                t *= T_GROWTH;
            }
        }
        self.eval_force(false);
        self.objective = self.obj0 + dot(&self.obj, &self.lambda);
        Ok(self.objective)
    }

    /// f = f₀ + N λ (or + N trial) into `self.f`.
    fn eval_force(&mut self, trial: bool) {
        let l = self.lambda.len();
        let x = if trial { &self.trial } else { &self.lambda };
        for (i, fi) in self.f.iter_mut().enumerate() {
            *fi = self.warm.f0[i] + dot(&self.null[i * l..(i + 1) * l], x);
        }
    }

    /// Strict feasibility of `self.f` (and the trial λ for the linear rows).
    fn feasible(&self, x: &[f64]) -> bool {
        let l = x.len();
        for &(off, mu) in &self.cones {
            let (fx, fy, fnn) = (self.f[off], self.f[off + 1], self.f[off + 2]);
            let u = mu * fnn;
            if u <= 0.0 || u * u - fx * fx - fy * fy <= 0.0 {
                return false;
            }
        }
        (0..self.rows.len()).all(|k| dot(&self.a[k * l..(k + 1) * l], x) + self.c[k] > 0.0)
    }

    /// Damped Newton centring of F_t from the current λ.
    fn centre(&mut self, t: f64, tol: f64) -> Result<(), BarrierFailure> {
        let l = self.lambda.len();
        for _ in 0..MAX_NEWTON {
            self.eval_force(false);
            // Gradient and Hessian.
            for q in 0..l {
                self.grad[q] = t * self.obj[q];
            }
            self.hess.fill(0.0);
            for &(off, mu) in &self.cones {
                let (fx, fy, fnn) = (self.f[off], self.f[off + 1], self.f[off + 2]);
                let u = mu * fnn;
                let qv = u * u - fx * fx - fy * fy;
                let nx = &self.null[off * l..(off + 1) * l];
                let ny = &self.null[(off + 1) * l..(off + 2) * l];
                let nn = &self.null[(off + 2) * l..(off + 3) * l];
                for r in 0..l {
                    self.gq[r] = 2.0 * (u * mu * nn[r] - fx * nx[r] - fy * ny[r]);
                }
                let (iq, iq2) = (1.0 / qv, 1.0 / (qv * qv));
                for r in 0..l {
                    self.grad[r] -= self.gq[r] * iq;
                    for s in 0..=r {
                        let hq = 2.0 * (mu * mu * nn[r] * nn[s] - nx[r] * nx[s] - ny[r] * ny[s]);
                        self.hess[r * l + s] += self.gq[r] * self.gq[s] * iq2 - hq * iq;
                    }
                }
            }
            for k in 0..self.rows.len() {
                let ak = &self.a[k * l..(k + 1) * l];
                let s = dot(ak, &self.lambda) + self.c[k];
                let (is, is2) = (1.0 / s, 1.0 / (s * s));
                for r in 0..l {
                    self.grad[r] -= ak[r] * is;
                    for q in 0..=r {
                        self.hess[r * l + q] += ak[r] * ak[q] * is2;
                    }
                }
            }
            // Newton direction by Cholesky of the lower triangle.
            if !cholesky_solve(&mut self.hess, &self.grad, &mut self.dir, l) {
                return Err(BarrierFailure::Numerical);
            }
            let dec2: f64 = -dot(&self.grad, &self.dir);
            self.newton_steps += 1;
            if !(dec2 >= 0.0) {
                return Err(BarrierFailure::Numerical);
            }
            let delta = dec2.sqrt();
            let mut alpha = if delta < 0.25 { 1.0 } else { 1.0 / (1.0 + delta) };
            let mut ok = false;
            for _ in 0..40 {
                for q in 0..l {
                    self.trial[q] = self.lambda[q] + alpha * self.dir[q];
                }
                self.eval_force(true);
                if self.feasible(&self.trial) {
                    ok = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !ok {
                return Err(BarrierFailure::Numerical);
            }
            std::mem::swap(&mut self.lambda, &mut self.trial);
            if dec2 * 0.5 <= tol {
                return Ok(());
            }
        }
        // The last centring may stall at rounding level: accept it.
        Ok(())
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves `H x = −g` for symmetric positive definite H given by its lower
/// triangle (row-major l × l, overwritten by its Cholesky factor).
fn cholesky_solve(h: &mut [f64], g: &[f64], x: &mut [f64], l: usize) -> bool {
    for j in 0..l {
        let mut d = h[j * l + j];
        for k in 0..j {
            d -= h[j * l + k] * h[j * l + k];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        h[j * l + j] = d;
        for i in j + 1..l {
            let mut s = h[i * l + j];
            for k in 0..j {
                s -= h[i * l + k] * h[j * l + k];
            }
            h[i * l + j] = s / d;
        }
    }
    for i in 0..l {
        let mut s = -g[i];
        for k in 0..i {
            s -= h[i * l + k] * x[k];
        }
        x[i] = s / h[i * l + i];
    }
    for i in (0..l).rev() {
        let mut s = x[i];
        for k in i + 1..l {
            s -= h[k * l + i] * x[k];
        }
        x[i] = s / h[i * l + i];
    }
    true
}
