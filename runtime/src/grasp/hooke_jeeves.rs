//! The paper's search for the internal force (the Karlsruhe paper §6.3): Hooke–Jeeves pattern
//! search maximising the non-smooth margin d(λ) = min_k d_k(λ) of
//! [`crate::grasp::max_margin`], started at λ = 0 (`method = hooke_jeeves`).
//!
//! Exploratory moves of ±s along each λ axis, a pattern move `x + (x − base)` after
//! every success, and step halving on failure until `s < s_min`. Because d is the
//! minimum of affine functions, its ridges are generally not aligned with the axes,
//! and the search can stall on one: [`HookeJeevesReport`] compares the end point with
//! the exact LP optimum and says when and by how much it stopped short.
//! Symbols: λ, d(λ), N, H, g.

use crate::grasp::gfo::{GfoError, GfoMethod, GfoProblem, GfoSolution, SolveStatus};
use crate::grasp::max_margin::MaxMarginSolver;
use nalgebra::DVector;

/// Settings of the pattern search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HookeJeevesSettings {
    /// Initial step (N of λ); `None` = a quarter of the force scale of the problem.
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
    let l = p.grip.internal_dim();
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
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        mm.margin_at(l, x)
    };
    let mut base = vec![0.0; l];
    let mut fb = eval(&base, &mut evals);
    let mut x = vec![0.0; l];
    let mut trial = vec![0.0; l];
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
                for i in 0..l {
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
    let lambda = DVector::from_column_slice(&base);
    let f = DVector::from_column_slice(&mm.f0) + &p.grip.null * &lambda;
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
