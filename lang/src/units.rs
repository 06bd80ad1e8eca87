//! SI quantities: physical dimensions and unit conversion shared by the checker and the runtime.
//!
//! docs/design.md §3: every quantity of a script carries a unit; the checker converts it to
//! SI (m, kg, s, rad) and tracks its [`Dimension`] as integer exponents of length,
//! mass, time and angle (force = kg·m/s², moment = kg·m²/s², angular stiffness =
//! kg·m²/(s²·rad), …). The angle is kept as its own base dimension so that a torque
//! (N·m) and an angular stiffness (N·m/rad) are told apart.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Integer exponents of the four base dimensions: length (m), mass (kg), time (s), angle (rad).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Dimension {
    /// Exponent of length (m).
    pub length: i8,
    /// Exponent of mass (kg).
    pub mass: i8,
    /// Exponent of time (s).
    pub time: i8,
    /// Exponent of angle (rad).
    pub angle: i8,
}

impl Dimension {
    /// Builds a dimension from its exponents (length, mass, time, angle).
    pub const fn new(length: i8, mass: i8, time: i8, angle: i8) -> Self {
        Dimension {
            length,
            mass,
            time,
            angle,
        }
    }
    /// A pure number.
    pub const DIMENSIONLESS: Dimension = Dimension::new(0, 0, 0, 0);
    /// Length, m.
    pub const LENGTH: Dimension = Dimension::new(1, 0, 0, 0);
    /// Mass, kg.
    pub const MASS: Dimension = Dimension::new(0, 1, 0, 0);
    /// Time, s.
    pub const TIME: Dimension = Dimension::new(0, 0, 1, 0);
    /// Plane angle, rad.
    pub const ANGLE: Dimension = Dimension::new(0, 0, 0, 1);
    /// Frequency, Hz = 1/s.
    pub const FREQUENCY: Dimension = Dimension::new(0, 0, -1, 0);
    /// Force, N = kg·m/s².
    pub const FORCE: Dimension = Dimension::new(1, 1, -2, 0);
    /// Moment or torque, N·m = kg·m²/s².
    pub const MOMENT: Dimension = Dimension::new(2, 1, -2, 0);
    /// Linear stiffness, N/m = kg/s².
    pub const LINEAR_STIFFNESS: Dimension = Dimension::new(0, 1, -2, 0);
    /// Angular stiffness, N·m/rad.
    pub const ANGULAR_STIFFNESS: Dimension = Dimension::new(2, 1, -2, -1);
    /// Linear damping, N·s/m = kg/s.
    pub const LINEAR_DAMPING: Dimension = Dimension::new(0, 1, -1, 0);
    /// Angular damping, N·m·s/rad.
    pub const ANGULAR_DAMPING: Dimension = Dimension::new(2, 1, -1, -1);
    /// Linear velocity, m/s.
    pub const VELOCITY: Dimension = Dimension::new(1, 0, -1, 0);
    /// Angular velocity, rad/s.
    pub const ANGULAR_VELOCITY: Dimension = Dimension::new(0, 0, -1, 1);
    /// Linear acceleration, m/s².
    pub const ACCELERATION: Dimension = Dimension::new(1, 0, -2, 0);
    /// Moment of inertia, kg·m².
    pub const INERTIA: Dimension = Dimension::new(2, 1, 0, 0);
    /// Length per angle (screw pitch per radian), m/rad.
    pub const LENGTH_PER_ANGLE: Dimension = Dimension::new(1, 0, 0, -1);
    /// Pressure or elastic modulus, Pa = N/m².
    pub const PRESSURE: Dimension = Dimension::new(-1, 1, -2, 0);
    /// Compliance, m/N.
    pub const COMPLIANCE: Dimension = Dimension::new(0, -1, 2, 0);
    /// Rolling resistance κ_f (Montana §3, eq. 7), m·s.
    pub const ROLLING_RESISTANCE: Dimension = Dimension::new(1, 0, 1, 0);
    /// Curvature, 1/m.
    pub const CURVATURE: Dimension = Dimension::new(-1, 0, 0, 0);

    /// Integer power.
    pub fn powi(self, n: i8) -> Dimension {
        Dimension::new(
            self.length.saturating_mul(n),
            self.mass.saturating_mul(n),
            self.time.saturating_mul(n),
            self.angle.saturating_mul(n),
        )
    }

    /// True for a pure number.
    pub fn is_dimensionless(self) -> bool {
        self == Dimension::DIMENSIONLESS
    }

    /// The everyday name of this dimension when it has one ("force", "length", …).
    pub fn name(self) -> Option<&'static str> {
        NAMED
            .iter()
            .find(|(d, _, _)| *d == self)
            .map(|(_, n, _)| *n)
    }

    /// A unit a user would write for this dimension (used in "write `10 N`" help lines).
    pub fn suggested_unit(self) -> Option<&'static str> {
        NAMED
            .iter()
            .find(|(d, _, _)| *d == self)
            .map(|(_, _, u)| *u)
    }

    /// Human description: the name when known, else the SI formula.
    pub fn describe(self) -> String {
        match self.name() {
            Some(n) => n.to_string(),
            None => format!("{self}"),
        }
    }
}

const NAMED: &[(Dimension, &str, &str)] = &[
    (Dimension::DIMENSIONLESS, "dimensionless", ""),
    (Dimension::LENGTH, "length", "mm"),
    (Dimension::MASS, "mass", "g"),
    (Dimension::TIME, "time", "s"),
    (Dimension::ANGLE, "angle", "deg"),
    (Dimension::FREQUENCY, "frequency", "Hz"),
    (Dimension::FORCE, "force", "N"),
    (Dimension::MOMENT, "moment", "N*mm"),
    (Dimension::LINEAR_STIFFNESS, "linear stiffness", "N/mm"),
    (
        Dimension::ANGULAR_STIFFNESS,
        "angular stiffness",
        "N*mm/rad",
    ),
    (Dimension::LINEAR_DAMPING, "linear damping", "N*s/m"),
    (Dimension::ANGULAR_DAMPING, "angular damping", "N*m*s/rad"),
    (Dimension::VELOCITY, "velocity", "mm/s"),
    (Dimension::ANGULAR_VELOCITY, "angular velocity", "deg/s"),
    (Dimension::ACCELERATION, "acceleration", "m/s^2"),
    (Dimension::INERTIA, "moment of inertia", "kg*m^2"),
    (Dimension::LENGTH_PER_ANGLE, "length per angle", "mm/rad"),
    (Dimension::PRESSURE, "pressure", "N/mm^2"),
    (Dimension::COMPLIANCE, "compliance", "mm/N"),
    (Dimension::ROLLING_RESISTANCE, "rolling resistance", "mm*s"),
    (Dimension::CURVATURE, "curvature", "mm^-1"),
];

impl std::ops::Mul for Dimension {
    type Output = Dimension;
    /// Product of two dimensions (exponents add; saturating on absurd exponents).
    fn mul(self, o: Dimension) -> Dimension {
        Dimension::new(
            self.length.saturating_add(o.length),
            self.mass.saturating_add(o.mass),
            self.time.saturating_add(o.time),
            self.angle.saturating_add(o.angle),
        )
    }
}

impl std::ops::Div for Dimension {
    type Output = Dimension;
    /// Quotient of two dimensions (exponents subtract).
    fn div(self, o: Dimension) -> Dimension {
        Dimension::new(
            self.length.saturating_sub(o.length),
            self.mass.saturating_sub(o.mass),
            self.time.saturating_sub(o.time),
            self.angle.saturating_sub(o.angle),
        )
    }
}

impl fmt::Display for Dimension {
    /// SI formula such as `kg·m/s²`, `m²·kg/(s²·rad)` or `1`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn sup(n: i8) -> String {
            const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
            let s: String = n
                .unsigned_abs()
                .to_string()
                .chars()
                .map(|c| D[c.to_digit(10).unwrap_or(0) as usize])
                .collect();
            if n.unsigned_abs() == 1 {
                String::new()
            } else {
                s
            }
        }
        let parts = [
            ("kg", self.mass),
            ("m", self.length),
            ("s", self.time),
            ("rad", self.angle),
        ];
        let num: Vec<String> = parts
            .iter()
            .filter(|(_, e)| *e > 0)
            .map(|(u, e)| format!("{u}{}", sup(*e)))
            .collect();
        let den: Vec<String> = parts
            .iter()
            .filter(|(_, e)| *e < 0)
            .map(|(u, e)| format!("{u}{}", sup(*e)))
            .collect();
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("·")
        };
        match den.len() {
            0 => write!(f, "{n}"),
            1 => write!(f, "{n}/{}", den[0]),
            _ => write!(f, "{n}/({})", den.join("·")),
        }
    }
}

/// A value in SI units with its dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantity {
    /// The value in SI base units (m, kg, s, rad and their products).
    pub value_si: f64,
    /// The physical dimension.
    pub dim: Dimension,
}

impl Quantity {
    /// A quantity from an SI value and its dimension.
    pub fn new(value_si: f64, dim: Dimension) -> Self {
        Quantity { value_si, dim }
    }
    /// A pure number.
    pub fn number(value: f64) -> Self {
        Quantity::new(value, Dimension::DIMENSIONLESS)
    }
}

/// One unit symbol: its SI scale factor and dimension (`mm` = 0.001 m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// The symbol as written in scripts.
    pub symbol: &'static str,
    /// Multiply a value in this unit by `scale` to get SI.
    pub scale: f64,
    /// Dimension of the unit.
    pub dim: Dimension,
}

/// The base unit symbols of docs/design.md §3 (combine them with `*`, `/` and `^`).
pub const UNITS: &[Unit] = &[
    Unit {
        symbol: "m",
        scale: 1.0,
        dim: Dimension::LENGTH,
    },
    Unit {
        symbol: "cm",
        scale: 1e-2,
        dim: Dimension::LENGTH,
    },
    Unit {
        symbol: "mm",
        scale: 1e-3,
        dim: Dimension::LENGTH,
    },
    Unit {
        symbol: "um",
        scale: 1e-6,
        dim: Dimension::LENGTH,
    },
    Unit {
        symbol: "kg",
        scale: 1.0,
        dim: Dimension::MASS,
    },
    Unit {
        symbol: "g",
        scale: 1e-3,
        dim: Dimension::MASS,
    },
    Unit {
        symbol: "s",
        scale: 1.0,
        dim: Dimension::TIME,
    },
    Unit {
        symbol: "ms",
        scale: 1e-3,
        dim: Dimension::TIME,
    },
    Unit {
        symbol: "Hz",
        scale: 1.0,
        dim: Dimension::FREQUENCY,
    },
    Unit {
        symbol: "N",
        scale: 1.0,
        dim: Dimension::FORCE,
    },
    Unit {
        symbol: "mN",
        scale: 1e-3,
        dim: Dimension::FORCE,
    },
    Unit {
        symbol: "Pa",
        scale: 1.0,
        dim: Dimension::PRESSURE,
    },
    Unit {
        symbol: "GPa",
        scale: 1e9,
        dim: Dimension::PRESSURE,
    },
    Unit {
        symbol: "rad",
        scale: 1.0,
        dim: Dimension::ANGLE,
    },
    Unit {
        symbol: "deg",
        scale: std::f64::consts::PI / 180.0,
        dim: Dimension::ANGLE,
    },
];

/// Looks a base unit symbol up (case-sensitive: `mN` is not `MN`).
pub fn lookup_unit(symbol: &str) -> Option<Unit> {
    UNITS.iter().copied().find(|u| u.symbol == symbol)
}

/// A unit expression resolved to scale and dimension: `N*mm/rad` → (1e-3, N·m/rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompoundUnit {
    /// SI scale factor.
    pub scale: f64,
    /// Dimension.
    pub dim: Dimension,
}

/// Operator joining two unit factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitOp {
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// Combines unit factors left to right: `N*m/rad` = `(N*m)/rad`. Each factor is a
/// symbol with an integer power. Returns the first unknown symbol on failure.
pub fn compound_unit<'a>(
    factors: impl IntoIterator<Item = (UnitOp, &'a str, i8)>,
) -> Result<CompoundUnit, &'a str> {
    let mut out = CompoundUnit {
        scale: 1.0,
        dim: Dimension::DIMENSIONLESS,
    };
    for (op, sym, pow) in factors {
        let u = lookup_unit(sym).ok_or(sym)?;
        let scale = u.scale.powi(pow as i32);
        let dim = u.dim.powi(pow);
        match op {
            UnitOp::Mul => {
                out.scale *= scale;
                out.dim = out.dim * dim;
            }
            UnitOp::Div => {
                out.scale /= scale;
                out.dim = out.dim / dim;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    type Factors<'a> = &'a [(UnitOp, &'a str, i8)];

    fn cu(s: Factors<'static>) -> CompoundUnit {
        compound_unit(s.iter().copied()).expect("known units")
    }

    #[test]
    fn design_units_convert_to_si() {
        use UnitOp::*;
        // docs/design.md §3 unit list: value of one unit in SI, tolerance 1e-15 relative.
        let cases: &[(Factors<'static>, f64, Dimension)] = &[
            (&[(Mul, "mm", 1)], 1e-3, Dimension::LENGTH),
            (&[(Mul, "um", 1)], 1e-6, Dimension::LENGTH),
            (&[(Mul, "g", 1)], 1e-3, Dimension::MASS),
            (&[(Mul, "ms", 1)], 1e-3, Dimension::TIME),
            (&[(Mul, "mN", 1)], 1e-3, Dimension::FORCE),
            (&[(Mul, "N", 1), (Mul, "mm", 1)], 1e-3, Dimension::MOMENT),
            (&[(Mul, "mN", 1), (Mul, "mm", 1)], 1e-6, Dimension::MOMENT),
            (
                &[(Mul, "N", 1), (Div, "mm", 1)],
                1e3,
                Dimension::LINEAR_STIFFNESS,
            ),
            (
                &[(Mul, "N", 1), (Mul, "mm", 1), (Div, "rad", 1)],
                1e-3,
                Dimension::ANGULAR_STIFFNESS,
            ),
            (&[(Mul, "mm", 1), (Div, "s", 1)], 1e-3, Dimension::VELOCITY),
            (
                &[(Mul, "deg", 1), (Div, "s", 1)],
                std::f64::consts::PI / 180.0,
                Dimension::ANGULAR_VELOCITY,
            ),
            (
                &[(Mul, "m", 1), (Div, "s", 2)],
                1.0,
                Dimension::ACCELERATION,
            ),
        ];
        for (factors, scale, dim) in cases {
            let u = cu(factors);
            assert!(
                (u.scale - scale).abs() <= 1e-15 * scale.abs(),
                "{factors:?}"
            );
            assert_eq!(u.dim, *dim, "{factors:?}");
        }
    }

    #[test]
    fn force_is_mass_length_per_time_squared() {
        assert_eq!(
            Dimension::MASS * Dimension::LENGTH / Dimension::TIME.powi(2),
            Dimension::FORCE
        );
        assert_eq!(Dimension::FORCE.to_string(), "kg·m/s²");
        assert_eq!(Dimension::ANGULAR_STIFFNESS.to_string(), "kg·m²/(s²·rad)");
        assert_eq!(Dimension::FORCE.name(), Some("force"));
    }

    #[test]
    fn unknown_unit_is_reported() {
        assert_eq!(compound_unit([(UnitOp::Mul, "inch", 1)]), Err("inch"));
    }
}
