//! The paper's search for the internal force (the Karlsruhe paper §6.3): Hooke–Jeeves pattern
//! search maximising the non-smooth margin d(λ) = min_k d_k(λ) of
//! [`crate::grasp::max_margin`], started at λ = 0 (`method = hooke_jeeves`).
//!
//! Exploratory moves of ±s along each coordinate axis, a pattern move
//! `x + (x − base)` after every success, and step halving on failure until
//! `s < s_min`. Because d is the minimum of affine functions, its ridges are
//! generally not aligned with the axes, and the search can stall on one:
//! [`HookeJeevesReport`] compares the end point with the exact LP optimum and says
//! when and by how much it stopped short.
//!
//! A pattern search depends on its axes, so it runs in the paper's own
//! coordinates, not in whatever orthonormal basis [`crate::grasp::GripMatrix::null`] holds: the
//! Karlsruhe paper §4 defines λ as the internal grip forces "acting crosswise between the
//! contact points", so coordinate k is the magnitude (N at each end) of the
//! squeeze of contact pair k ([`crate::grasp::squeeze_basis`], pairs in
//! lexicographic order; equal and opposite forces along the line joining them,
//! positive pushing towards each other). For three PF contacts these three
//! squeezes are exactly a basis of ker G; for four PF contacts not in one plane
//! the six squeezes are; for five or more all m(m − 1)/2 squeezes are searched,
//! more axes than ker G has dimensions, which a pattern search tolerates (every
//! squeeze is one more direction it tries). Pairs with a P contact (whose
//! squeeze is not an equilibrium force) are left out, and what the squeezes do
//! not span (SF torsion, contacts in a line or four or more in a plane,
//! frictionless grasps) is searched along unit forces: the projections
//! `(I − G⁺G) e_j` onto ker G of the force components e_1, e_2, … in contact
//! order, each kept for the part the directions before it do not span
//! (Gram–Schmidt, dropped below [`COMPLEMENT_TOL`]).
//!
//! The margin is evaluated in these coordinates without N: the LP's row distance
//! `d_k = (h_k f − g_k) / ‖(H N)_k‖` at f = f₀ + D μ is `(h_k D μ + c_k) / (h_k P h_kᵀ)^½` with
//! D the directions, f₀ = G⁺(−w), c_k = h_k f₀ − g_k and `P = I − G⁺G = N Nᵀ` the projector
//! onto ker G, which G⁺ gives whatever N is stored. So the search, its end point
//! and the force reported, f = G⁺(−w) + D μ, are the same for every orthonormal N,
//! bit for bit; the solution's λ = Nᵀ(f − G⁺(−w)) is that force in the stored N.
//! A squeeze leaves the rows of the contacts it does not touch exactly as they
//! were (their coefficients are exact zeros), so on a grasp symmetric under a
//! permutation of its fingers, whose margins at λ = 0 are equal, whether a single
//! squeeze improves the minimum hangs on rounding-level differences between them.
//! Symbols: λ, μ, d(λ), N, D, P, H, g.

use crate::contact::ContactModel;
use crate::grasp::gfo::{GfoError, GfoMethod, GfoProblem, GfoSolution, SolveStatus};
use crate::grasp::grip::squeeze_basis;
use crate::grasp::max_margin::MaxMarginSolver;
use nalgebra::{DMatrix, DVector};

/// A direction joins the search (a squeeze, or a unit force for what the squeezes
/// do not span) only if this fraction of its length lies outside the directions
/// before it.
const COMPLEMENT_TOL: f64 = 1e-3;

/// The search directions D (n × k, force space) of the module doc: the squeezes
/// that are equilibrium forces (G e = 0 to rounding), then unit forces for the
/// rest of ker G, taken from the columns of the projector `P = I − G⁺ G` (which
/// does not depend on the basis N); k ≥ L columns spanning ker G (none when L = 0).
fn search_directions(p: &GfoProblem<'_>, proj: &DMatrix<f64>) -> DMatrix<f64> {
    let g = &p.grip.g;
    let n = g.ncols();
    let l = p.grip.internal_dim();
    let mut cols: Vec<DVector<f64>> = Vec::new();
    // An orthonormal basis of the span of the columns so far.
    let mut span: Vec<DVector<f64>> = Vec::new();
    if l == 0 {
        return DMatrix::zeros(n, 0);
    }
    let gn = g.norm();
    let dofs: usize = p.contacts.iter().map(|c| c.model.dof()).sum();
    if p.contacts.len() >= 2 && dofs == n {
        let (pairs, e) = squeeze_basis(p.contacts);
        for (k, &(a, b)) in pairs.iter().enumerate() {
            if p.contacts[a].model == ContactModel::P || p.contacts[b].model == ContactModel::P {
                continue;
            }
            let ek = e.column(k).into_owned();
            let en = ek.norm();
            // Not zero (coincident points) and in ker G.
            if en.is_nan() || en <= 0.0 || (g * &ek).norm() > 1e-9 * gn * en {
                continue;
            }
            add_to_span(&ek, &mut span);
            cols.push(ek);
        }
    }
    for j in 0..n {
        if span.len() >= l {
            break;
        }
        let t = proj.column(j).into_owned();
        if add_to_span(&t, &mut span) {
            let norm = t.norm();
            cols.push(t / norm);
        }
    }
    let mut d = DMatrix::zeros(n, cols.len());
    for (j, c) in cols.iter().enumerate() {
        d.set_column(j, c);
    }
    d
}

/// Adds `t` to the orthonormal basis `span` if more than [`COMPLEMENT_TOL`] of
/// its length lies outside it (Gram–Schmidt, twice).
fn add_to_span(t: &DVector<f64>, span: &mut Vec<DVector<f64>>) -> bool {
    let norm0 = t.norm();
    let mut r = t.clone();
    for _ in 0..2 {
        for q in span.iter() {
            let s = q.dot(&r);
            r.axpy(-s, q, 1.0);
        }
    }
    let norm = r.norm();
    if norm > COMPLEMENT_TOL * norm0 && norm > 0.0 {
        span.push(r / norm);
        true
    } else {
        false
    }
}

/// The margin d of the module [`crate::grasp::max_margin`] as a function of the
/// search coordinates μ: row k is `(a_k · μ + c_k) / ‖H_k‖_P` with `a_k = H_k D`,
/// c_k the LP's constant part (H f₀ − g) and ‖H_k‖_P = (H_k P H_kᵀ)^½ the LP's row
/// norm ‖(H N)_k‖ written without N. Rows the LP found independent of λ are left
/// out, as it leaves them.
struct Margin {
    /// `a_k / ‖H_k‖_P`, row-major (rows × k).
    a: Vec<f64>,
    /// `c_k / ‖H_k‖_P`.
    c: Vec<f64>,
    k: usize,
}

impl Margin {
    fn new(
        p: &GfoProblem<'_>,
        mm: &MaxMarginSolver,
        d: &DMatrix<f64>,
        proj: &DMatrix<f64>,
    ) -> Self {
        let k = d.ncols();
        let (mut a, mut c) = (Vec::new(), Vec::new());
        for (row, r) in mm.rows.iter().enumerate() {
            if mm.norms[row] == 0.0 {
                continue;
            }
            let off = p.grip.offsets[r.contact];
            let dof = p.contacts[r.contact].model.dof();
            let h = &r.h[..dof];
            let mut norm2 = 0.0;
            for (s, hs) in h.iter().enumerate() {
                for (t, ht) in h.iter().enumerate() {
                    norm2 += hs * proj[(off + s, off + t)] * ht;
                }
            }
            let norm = norm2.max(0.0).sqrt();
            if norm.is_nan() || norm <= 0.0 {
                continue;
            }
            for j in 0..k {
                let v: f64 = h
                    .iter()
                    .enumerate()
                    .map(|(s, hs)| hs * d[(off + s, j)])
                    .sum();
                a.push(v / norm);
            }
            c.push(mm.c[row] / norm);
        }
        Self { a, c, k }
    }

    fn at(&self, mu: &[f64]) -> f64 {
        let mut d = f64::INFINITY;
        for (ak, ck) in self.a.chunks_exact(self.k.max(1)).zip(&self.c) {
            let v: f64 = ak.iter().zip(mu).map(|(x, y)| x * y).sum();
            d = d.min(v + ck);
        }
        if self.k == 0 {
            // No coordinates: the constant parts alone.
            d = self.c.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        }
        d
    }
}

/// Settings of the pattern search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HookeJeevesSettings {
    /// Initial step (N of squeeze, μ); `None` = a quarter of the force scale of the problem.
    pub step: Option<f64>,
    /// The search stops when the step falls below `step · shrink_to`.
    pub shrink_to: f64,
    /// Limit on evaluations of d(λ).
    pub max_evaluations: usize,
}

impl Default for HookeJeevesSettings {
    fn default() -> Self {
        Self {
            step: None,
            shrink_to: 1e-7,
            max_evaluations: 20_000,
        }
    }
}

/// A Hooke–Jeeves result compared with the LP optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct HookeJeevesReport {
    /// The force at the end point (`objective` = its margin d, N).
    pub solution: GfoSolution,
    /// d* of the Chebyshev LP (the exact optimum).
    pub lp_margin: f64,
    /// d* − d(λ_HJ) ≥ 0.
    pub gap: f64,
    /// True if the gap exceeds 1e-6 · (1 + |d*|).
    pub stopped_short: bool,
    /// Evaluations of d(λ) used.
    pub evaluations: usize,
}

/// Runs Hooke–Jeeves from λ = 0 with `facets`-sided pyramids and compares it with
/// the LP optimum. A non-positive end margin is returned as a solution too (the
/// report says it stopped short); only bad input or an infeasible LP is an error.
pub fn hooke_jeeves(
    p: &GfoProblem<'_>,
    facets: usize,
    settings: &HookeJeevesSettings,
) -> Result<HookeJeevesReport, GfoError> {
    let mut mm = MaxMarginSolver::new(facets);
    let lp_margin = mm.solve_lambda(p, None)?;
    let scale = 1.0
        + mm.f0.iter().fold(0.0_f64, |s, v| s.max(v.abs()))
        + p.limits
            .iter()
            .map(|l| {
                if l.f_max.is_finite() {
                    l.f_max
                } else {
                    l.f_min
                }
            })
            .fold(0.0, f64::max);
    let s0 = settings.step.unwrap_or(0.25 * scale);
    let s_min = s0 * settings.shrink_to;
    let n = p.grip.ncols();
    let proj = DMatrix::identity(n, n) - &p.grip.pinv * &p.grip.g;
    let dirs = search_directions(p, &proj);
    let k = dirs.ncols();
    let margin = Margin::new(p, &mm, &dirs, &proj);
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        margin.at(x)
    };
    let mut base = vec![0.0; k];
    let mut fb = eval(&base, &mut evals);
    let mut x = vec![0.0; k];
    let mut trial = vec![0.0; k];
    let mut s = s0;
    // Exploratory moves around `x` (value fx), in place; returns the new value.
    let explore = |x: &mut [f64],
                   mut fx: f64,
                   s: f64,
                   evals: &mut usize,
                   eval: &mut dyn FnMut(&[f64], &mut usize) -> f64| {
        for i in 0..x.len() {
            let xi = x[i];
            x[i] = xi + s;
            let up = eval(x, evals);
            if up > fx {
                fx = up;
                continue;
            }
            x[i] = xi - s;
            let down = eval(x, evals);
            if down > fx {
                fx = down;
                continue;
            }
            x[i] = xi;
        }
        fx
    };
    while s >= s_min && evals < settings.max_evaluations {
        x.copy_from_slice(&base);
        let fx = explore(&mut x, fb, s, &mut evals, &mut eval);
        if fx > fb {
            // Pattern moves while they keep improving.
            let mut fcur = fx;
            loop {
                for i in 0..k {
                    trial[i] = 2.0 * x[i] - base[i];
                }
                base.copy_from_slice(&x);
                fb = fcur;
                let ft0 = eval(&trial, &mut evals);
                let ft = explore(&mut trial, ft0, s, &mut evals, &mut eval);
                if ft > fb && evals < settings.max_evaluations {
                    x.copy_from_slice(&trial);
                    fcur = ft;
                } else {
                    break;
                }
            }
        } else {
            s *= 0.5;
        }
    }
    let f = DVector::from_column_slice(&mm.f0) + &dirs * DVector::from_column_slice(&base);
    let gap = (lp_margin - fb).max(0.0);
    let stopped_short = gap > 1e-6 * (1.0 + lp_margin.abs());
    let status = if stopped_short {
        SolveStatus::StoppedShort
    } else {
        SolveStatus::Optimal
    };
    Ok(HookeJeevesReport {
        solution: GfoSolution::from_force(p, f, fb, GfoMethod::HookeJeeves, status),
        lp_margin,
        gap,
        stopped_short,
        evaluations: evals,
    })
}
