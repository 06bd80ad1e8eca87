//! The choice of the internal (grasp) force f_N ∈ N(G) (Murray 1989 §3.6).
//!
//! For two fingers N(G) is spanned by the squeeze along the line through the
//! contacts, `f_N = s [e; −e]` (e = unit vector from the left to the right
//! fingertip; eq. A.2 is this vector for e = (cos φ, sin φ)). Two choices of the
//! magnitude s: the paper's constant f_N ("the simplest f_N"), and the "more
//! robust" one that looks at the finger forces and takes the smallest s ≥ s_min
//! that puts every `f_c,i + s n_i` (n_i = ±e, the inward normals) inside a design
//! friction cone μ_d < μ: `s ≥ |f_c,i · t_i| / μ_d − f_c,i · n_i`. The finger
//! forces are those the motion needs, eq. 2.30 `f_c = G⁺ M_o Ẍ_d`, not §3.6's
//! `J_h⁻ᵀ τ`: on Styx most of τ accelerates the fingers themselves, and reading
//! it as contact force made joint control unstable (docs/math/styx.md).

use nalgebra::Vector4;

use super::StyxError;

/// How the internal force magnitude s (N) is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InternalForce {
    /// A constant squeeze s (N).
    Constant {
        /// s (N), > 0.
        force: f64,
    },
    /// The smallest s ≥ `min` keeping the tracking forces inside the cone μ_d.
    Adaptive {
        /// Lower bound s_min (N), > 0.
        min: f64,
        /// Design friction coefficient μ_d (below the true μ for a margin).
        mu: f64,
    },
}

impl Default for InternalForce {
    /// The experiment's constant 0.3 N squeeze (assumed; the scan gives no value —
    /// 1 N buckles the joint-controlled grasp at a 25 Hz update, docs/math/styx.md).
    fn default() -> Self {
        InternalForce::Constant { force: 0.3 }
    }
}

impl InternalForce {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), StyxError> {
        let bad = |what, value: f64| Err(StyxError::BadParameter { what, value });
        match *self {
            InternalForce::Constant { force } if !(force.is_finite() && force > 0.0) => {
                bad("internal force", force)
            }
            InternalForce::Adaptive { min, .. } if !(min.is_finite() && min > 0.0) => {
                bad("minimum internal force", min)
            }
            InternalForce::Adaptive { mu, .. } if !(mu.is_finite() && mu > 0.0) => {
                bad("design friction coefficient", mu)
            }
            _ => Ok(()),
        }
    }

    /// The magnitude s (N) given the tracking finger forces on the object
    /// `f_c = (f_1x, f_1y, f_2x, f_2y)` (left first) and the squeeze line e.
    pub fn magnitude(&self, fc: &Vector4<f64>, line: [f64; 2]) -> f64 {
        match *self {
            InternalForce::Constant { force } => force,
            InternalForce::Adaptive { min, mu } => {
                let mut s = min;
                for (i, sign) in [(0usize, 1.0), (1, -1.0)] {
                    let n = [sign * line[0], sign * line[1]];
                    let t = [-n[1], n[0]];
                    let f = [fc[2 * i], fc[2 * i + 1]];
                    let fn_ = f[0] * n[0] + f[1] * n[1];
                    let ft = f[0] * t[0] + f[1] * t[1];
                    s = s.max(ft.abs() / mu - fn_);
                }
                s
            }
        }
    }
}

/// The internal force vector `f_N = s [e; −e]` (left first; squeezing for s > 0).
pub fn squeeze(s: f64, line: [f64; 2]) -> Vector4<f64> {
    Vector4::new(s * line[0], s * line[1], -s * line[0], -s * line[1])
}
