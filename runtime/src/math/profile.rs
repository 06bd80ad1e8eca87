//! Velocity profiles: the fraction σ(τ) of a motion completed at normalised time
//! τ = t / T, with exact derivatives, for `profile = quintic | trapezoid | linear`.

/// How a motion's progress σ ∈ [0, 1] depends on normalised time τ ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    /// Constant speed: σ = τ (velocity jumps at both ends).
    Linear,
    /// Constant acceleration for the first and last quarter of the time,
    /// constant speed in between (peak speed 4/3 of the mean).
    Trapezoid,
    /// Minimum-jerk quintic 10τ³ − 15τ⁴ + 6τ⁵: zero velocity and acceleration at both ends.
    #[default]
    Quintic,
}

/// Blend fraction of the trapezoid: the share of the time spent accelerating.
const BLEND: f64 = 0.25;

impl Profile {
    /// σ(τ), clamped to [0, 1] outside the motion.
    pub fn position(self, tau: f64) -> f64 {
        let t = tau.clamp(0.0, 1.0);
        match self {
            Profile::Linear => t,
            Profile::Quintic => t * t * t * (10.0 + t * (-15.0 + 6.0 * t)),
            Profile::Trapezoid => {
                let vmax = 1.0 / (1.0 - BLEND);
                let a = vmax / BLEND;
                if t < BLEND {
                    0.5 * a * t * t
                } else if t <= 1.0 - BLEND {
                    0.5 * a * BLEND * BLEND + vmax * (t - BLEND)
                } else {
                    let r = 1.0 - t;
                    1.0 - 0.5 * a * r * r
                }
            }
        }
    }

    /// dσ/dτ (zero outside the motion).
    pub fn velocity(self, tau: f64) -> f64 {
        if !(0.0..=1.0).contains(&tau) {
            return 0.0;
        }
        let t = tau;
        match self {
            Profile::Linear => 1.0,
            Profile::Quintic => 30.0 * t * t * (1.0 - t) * (1.0 - t),
            Profile::Trapezoid => {
                let vmax = 1.0 / (1.0 - BLEND);
                let a = vmax / BLEND;
                if t < BLEND {
                    a * t
                } else if t <= 1.0 - BLEND {
                    vmax
                } else {
                    a * (1.0 - t)
                }
            }
        }
    }

    /// The largest dσ/dτ over the motion: the peak speed is this times distance / T.
    pub fn peak_velocity(self) -> f64 {
        match self {
            Profile::Linear => 1.0,
            Profile::Quintic => 1.875,
            Profile::Trapezoid => 1.0 / (1.0 - BLEND),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Profile; 3] = [Profile::Linear, Profile::Trapezoid, Profile::Quintic];

    #[test]
    fn profiles_start_at_zero_and_end_at_one() {
        for p in ALL {
            assert_eq!(p.position(0.0), 0.0);
            assert!((p.position(1.0) - 1.0).abs() < 1e-15, "{p:?}");
            assert_eq!(p.position(-1.0), 0.0);
            assert_eq!(p.position(2.0), 1.0);
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        for p in ALL {
            for i in 1..200 {
                let t = i as f64 / 200.0 + 1e-3;
                if t >= 1.0 {
                    continue;
                }
                let h = 1e-6;
                let fd = (p.position(t + h) - p.position(t - h)) / (2.0 * h);
                assert!((fd - p.velocity(t)).abs() < 1e-6, "{p:?} at {t}");
            }
        }
    }

    #[test]
    fn peak_velocity_bounds_the_profile() {
        for p in ALL {
            let peak = (0..=1000)
                .map(|i| p.velocity(i as f64 / 1000.0))
                .fold(0.0, f64::max);
            assert!((peak - p.peak_velocity()).abs() < 1e-9, "{p:?}: {peak}");
        }
    }
}
