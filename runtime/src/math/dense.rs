//! Small dense linear algebra in caller-kept storage: the Cholesky factor and
//! solve of a few-unknown SPD system (the primal–dual method's Newton systems, the
//! IK's damped Gauss–Newton steps), without matrix temporaries.

/// In-place Cholesky factor (lower triangle) of the L × L SPD matrix whose
/// lower triangle is in `h` (row-major). False if not positive definite.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook algorithm
pub(crate) fn chol(h: &mut [f64], l: usize) -> bool {
    for j in 0..l {
        let mut d = h[j * l + j];
        for k in 0..j {
            d -= h[j * l + k] * h[j * l + k];
        }
        if d.is_nan() || d <= 0.0 {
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
    true
}

/// x ← H⁻¹ x from the factor of [`chol`].
#[inline(always)]
pub(crate) fn chol_solve(h: &[f64], l: usize, x: &mut [f64]) {
    for i in 0..l {
        let mut s = x[i];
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
}
