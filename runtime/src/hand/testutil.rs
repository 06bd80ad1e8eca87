//! Test helpers for the hand algorithms: a seeded generator (SplitMix64) and
//! random configurations inside the joint limits.

use nalgebra::DVector;

use super::model::FingerModel;

/// SplitMix64: a small, seeded, reproducible generator for test inputs.
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// A configuration drawn uniformly inside the joint limits, shrunk by 2 % of
/// each range from both ends (so finite differences stay inside).
pub fn random_q(finger: &FingerModel, rng: &mut Rng) -> DVector<f64> {
    DVector::from_iterator(
        finger.dof(),
        finger.joints.iter().map(|j| {
            let m = 0.02 * (j.limits.hi - j.limits.lo);
            rng.range(j.limits.lo + m, j.limits.hi - m)
        }),
    )
}
