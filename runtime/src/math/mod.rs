//! Rigid-body mathematics: SE(3) poses, twists, wrenches and their adjoints,
//! screw motions (the Karlsruhe paper §3.1) and velocity profiles. SI units, `f64`, nalgebra.

pub(crate) mod buffers;
pub(crate) mod dense;
mod profile;
mod screw;
mod se3;

pub use profile::Profile;
pub use screw::ScrewMotion;
pub use se3::{hat, wrench_matrix, Pose, Twist, Wrench};

/// `x.rem_euclid(p)` bit for bit, without the remainder's library call where
/// |x| < 2p (the wrapped angles and periodic chart coordinates of the contact
/// kinematics): there the remainder is x or x ∓ p, and x ∓ p is exact for
/// p ≤ |x| < 2p (Sterbenz), with the sign of x when it is zero, as `%` gives it.
pub(crate) fn rem_euclid(x: f64, p: f64) -> f64 {
    let a = x.abs();
    let r = if a < p {
        x
    } else if a < 2.0 * p {
        let r = x - p.copysign(x);
        if r == 0.0 {
            0.0f64.copysign(x)
        } else {
            r
        }
    } else {
        x % p
    };
    if r < 0.0 {
        r + p.abs()
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    /// [`super::rem_euclid`] is `f64::rem_euclid` bit for bit, on and around the
    /// edges of its shortcut and beyond it.
    #[test]
    fn rem_euclid_is_the_std_one_bit_for_bit() {
        let tau = 2.0 * std::f64::consts::PI;
        let mut xs = vec![0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        for p in [tau, std::f64::consts::PI, 1.0, 3.0e-300] {
            for k in -5..=5 {
                let base = k as f64 * p;
                xs.push(base);
                let mut lo = base;
                let mut hi = base;
                for _ in 0..4 {
                    lo = lo.next_down();
                    hi = hi.next_up();
                    xs.push(lo);
                    xs.push(hi);
                }
            }
            for i in 0..2000 {
                xs.push((i as f64 - 1000.0) * 0.01 * p + 1e-3 * i as f64);
            }
        }
        for p in [
            tau,
            std::f64::consts::PI,
            1.0,
            3.0e-300,
            -tau,
            0.0,
            f64::INFINITY,
            f64::NAN,
        ] {
            for &x in &xs {
                let (a, b) = (super::rem_euclid(x, p), x.rem_euclid(p));
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{x} mod {p}: {a} vs {b}"
                );
            }
        }
    }
}
