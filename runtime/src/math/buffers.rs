//! Buffers kept from one step to the next: vectors and matrices resized only when
//! their shape changes, so that a step loop allocates nothing once they are sized.

use nalgebra::{DMatrix, DVector};

/// Makes `v` a vector of `n` entries, reallocating only when its length differs
/// (its entries are then overwritten by the caller).
pub(crate) fn sized(v: &mut DVector<f64>, n: usize) {
    if v.len() != n {
        *v = DVector::zeros(n);
    }
}

/// Makes `m` an `r × c` matrix, reallocating only when its shape differs (its
/// entries are then overwritten by the caller).
#[inline]
pub(crate) fn shaped(m: &mut DMatrix<f64>, r: usize, c: usize) {
    if m.shape() != (r, c) {
        *m = DMatrix::zeros(r, c);
    }
}

/// Makes `m` an `r × c` matrix of zeros, reallocating only when its shape differs.
pub(crate) fn zeroed(m: &mut DMatrix<f64>, r: usize, c: usize) {
    if m.shape() == (r, c) {
        m.as_mut_slice().fill(0.0);
    } else {
        *m = DMatrix::zeros(r, c);
    }
}
