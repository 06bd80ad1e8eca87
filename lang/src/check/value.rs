//! Expression evaluation with dimensions (docs/design.md §3: "arithmetic on quantities
//! keeps units"): literals are converted to SI, dimensions propagate through
//! `+ - * /`, and typed accessors (`num`, `vec3`, `pose`) report unit and type
//! mismatches at the expression's span with a "write `10 N`" help line.

use super::Checker;
use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::{Placement, WrenchSi};
use crate::units::{compound_unit, Dimension};
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::HashMap;

/// A checked value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    /// Failed to check (already reported): accepted silently downstream.
    Unknown,
    /// A scalar quantity.
    Num(f64, Dimension),
    /// A vector, all components of one dimension.
    Vector(Vec<f64>, Dimension),
    /// A pose (boxed: most bound values are scalars and vectors).
    Pose(Box<Placement>),
    /// A bare word that is not a bound name (an enum word like `hooke_jeeves`).
    Word(String),
}

impl Value {
    fn kind(&self) -> &'static str {
        match self {
            Value::Unknown => "unknown",
            Value::Num(..) => "a scalar",
            Value::Vector(..) => "a vector",
            Value::Pose(_) => "a pose",
            Value::Word(_) => "a word",
        }
    }
}

/// The largest length (m) a size, coordinate or distance may have: 1 km.
pub const MAX_LENGTH_M: f64 = 1e3;

impl Checker {
    fn unit_of(&mut self, u: &UnitExpr) -> Option<(f64, Dimension)> {
        let unit = compound_unit(u.factors.iter().map(|(op, s, p)| (*op, self.text(*s), *p)))
            .map_err(str::to_string);
        match unit {
            Ok(c) => Some((c.scale, c.dim)),
            Err(sym) => {
                let d = Diagnostic::new(
                    "dexl::unit::unknown",
                    format!("unknown unit `{sym}`"),
                    self.sp(u.span),
                );
                self.err(d);
                None
            }
        }
    }

    /// Evaluates an expression.
    pub fn eval(&mut self, e: &Expr) -> Value {
        match &e.kind {
            ExprKind::Quantity { value, unit, .. } => {
                if !value.is_finite() {
                    return Value::Unknown;
                }
                match unit {
                    None => Value::Num(*value, Dimension::DIMENSIONLESS),
                    Some(u) => match self.unit_of(u) {
                        Some((s, d)) => self.finite(Value::Num(value * s, d), e.span),
                        None => Value::Unknown,
                    },
                }
            }
            ExprKind::Word(w) => {
                for scope in self.scopes.iter().rev() {
                    if let Some(v) = scope.get(w) {
                        return v.clone();
                    }
                }
                Value::Word(w.clone())
            }
            ExprKind::Neg(inner) => match self.eval(inner) {
                Value::Num(v, d) => Value::Num(-v, d),
                Value::Vector(v, d) => Value::Vector(v.iter().map(|x| -x).collect(), d),
                Value::Unknown => Value::Unknown,
                Value::Word(w) => {
                    self.unknown_word(&w, inner.span);
                    Value::Unknown
                }
                other => {
                    self.type_err(inner.span, "a number or vector", &other);
                    Value::Unknown
                }
            },
            ExprKind::Chain(first, rest) => {
                let mut acc = self.eval(first);
                let mut acc_span = first.span;
                for (op, rhs) in rest {
                    let r = self.eval(rhs);
                    acc = self.binary(*op, acc, acc_span, r, rhs.span);
                    acc_span = Sp {
                        start: acc_span.start,
                        end: rhs.span.end,
                    };
                }
                self.finite(acc, e.span)
            }
            ExprKind::Tuple(elems, unit) => {
                let scale = match unit {
                    Some(u) => match self.unit_of(u) {
                        Some(x) => Some(x),
                        None => return Value::Unknown,
                    },
                    None => None,
                };
                let mut vals = Vec::with_capacity(elems.len());
                let mut dim: Option<Dimension> = None;
                let mut bad = false;
                for el in elems {
                    match self.eval(el) {
                        Value::Num(v, d) => {
                            if let (Some((s, ud)), false) = (scale, d.is_dimensionless()) {
                                let d2 = Diagnostic::new(
                                    "dexl::unit::double",
                                    format!(
                                        "this component already has a unit ({}), and the vector's unit `{}` would apply again",
                                        d.describe(),
                                        unit.as_ref().map(|u| self.text(u.span).to_string()).unwrap_or_default()
                                    ),
                                    self.sp(el.span),
                                )
                                .label("already a quantity")
                                .help("write the unit either on every component or once after the brackets");
                                let _ = (s, ud);
                                self.err(d2);
                                bad = true;
                                continue;
                            }
                            let (v, d) = match scale {
                                Some((s, ud)) => (v * s, ud),
                                None => (v, d),
                            };
                            match dim {
                                None => dim = Some(d),
                                Some(prev) if prev != d => {
                                    let d2 = Diagnostic::new(
                                        "dexl::unit::arithmetic",
                                        format!(
                                            "the components of a vector must have one dimension: found {} and {}",
                                            prev.describe(),
                                            d.describe()
                                        ),
                                        self.sp(el.span),
                                    )
                                    .label(format!("this is {}", article(&d.describe())));
                                    self.err(d2);
                                    bad = true;
                                }
                                _ => {}
                            }
                            vals.push(v);
                        }
                        Value::Unknown => bad = true,
                        Value::Word(w) => {
                            self.unknown_word(&w, el.span);
                            bad = true;
                        }
                        other => {
                            self.type_err(el.span, "a number", &other);
                            bad = true;
                        }
                    }
                }
                if bad {
                    return Value::Unknown;
                }
                let dim = dim.unwrap_or(Dimension::DIMENSIONLESS);
                if vals.len() == 1 {
                    self.finite(Value::Num(vals[0], dim), e.span)
                } else {
                    self.finite(Value::Vector(vals, dim), e.span)
                }
            }
            ExprKind::Pose(pos, orients) => {
                let p = self.vec3(pos, Dimension::LENGTH, "a pose's position");
                let mut q = UnitQuaternion::identity();
                let mut ok = p.is_some();
                for o in orients {
                    match o {
                        Orient::Axis(ax, ang, _) => {
                            let axis = match ax {
                                'x' => Vector3::x_axis(),
                                'y' => Vector3::y_axis(),
                                _ => Vector3::z_axis(),
                            };
                            match self.num(ang, Dimension::ANGLE, "a rotation angle") {
                                Some(a) => q *= UnitQuaternion::from_axis_angle(&axis, a),
                                None => ok = false,
                            }
                        }
                        Orient::Vector(axis, ang, _) => {
                            let a = self.num(ang, Dimension::ANGLE, "a rotation angle");
                            match (self.direction(axis, "a rotation axis"), a) {
                                (Some(ax), Some(a)) => {
                                    let ax = nalgebra::Unit::new_normalize(Vector3::from(ax));
                                    q *= UnitQuaternion::from_axis_angle(&ax, a);
                                }
                                _ => ok = false,
                            }
                        }
                        Orient::Rpy(v, _) => {
                            match self.vec3(v, Dimension::ANGLE, "roll, pitch and yaw") {
                                Some([r, p, y]) => q *= UnitQuaternion::from_euler_angles(r, p, y),
                                None => ok = false,
                            }
                        }
                    }
                }
                match (ok, p) {
                    (true, Some(p)) => Value::Pose(Box::new(Placement {
                        position_m: p,
                        rotation_wxyz: [q.w, q.i, q.j, q.k],
                    })),
                    _ => Value::Unknown,
                }
            }
        }
    }

    fn binary(&mut self, op: BinOp, a: Value, asp: Sp, b: Value, bsp: Sp) -> Value {
        use Value::*;
        let a = self.no_word(a, asp);
        let b = self.no_word(b, bsp);
        match (op, a, b) {
            (_, Unknown, _) | (_, _, Unknown) => Unknown,
            (BinOp::Add | BinOp::Sub, Num(x, dx), Num(y, dy)) => {
                if dx != dy {
                    self.arith_err(op, dx, asp, dy, bsp);
                    return Unknown;
                }
                Num(if op == BinOp::Add { x + y } else { x - y }, dx)
            }
            (BinOp::Add | BinOp::Sub, Vector(x, dx), Vector(y, dy)) => {
                if dx != dy {
                    self.arith_err(op, dx, asp, dy, bsp);
                    return Unknown;
                }
                if x.len() != y.len() {
                    let d = Diagnostic::new(
                        "dexl::type::arity",
                        format!("cannot add a {}-vector and a {}-vector", x.len(), y.len()),
                        self.sp(bsp),
                    )
                    .label(format!("{} components", y.len()));
                    self.err(d);
                    return Unknown;
                }
                let s = if op == BinOp::Add { 1.0 } else { -1.0 };
                Vector(x.iter().zip(&y).map(|(a, b)| a + s * b).collect(), dx)
            }
            (BinOp::Mul, Num(x, dx), Num(y, dy)) => Num(x * y, dx * dy),
            (BinOp::Div, Num(x, dx), Num(y, dy)) => {
                if y == 0.0 {
                    self.div_zero(bsp);
                    return Unknown;
                }
                Num(x / y, dx / dy)
            }
            (BinOp::Mul, Num(x, dx), Vector(v, dv)) | (BinOp::Mul, Vector(v, dv), Num(x, dx)) => {
                Vector(v.iter().map(|c| c * x).collect(), dv * dx)
            }
            (BinOp::Div, Vector(v, dv), Num(y, dy)) => {
                if y == 0.0 {
                    self.div_zero(bsp);
                    return Unknown;
                }
                Vector(v.iter().map(|c| c / y).collect(), dv / dy)
            }
            (op, a, b) => {
                let opw = match op {
                    BinOp::Add => "add",
                    BinOp::Sub => "subtract",
                    BinOp::Mul => "multiply",
                    BinOp::Div => "divide",
                };
                let d = Diagnostic::new(
                    "dexl::type::mismatch",
                    format!("cannot {opw} {} and {}", a.kind(), b.kind()),
                    self.sp(Sp {
                        start: asp.start,
                        end: bsp.end,
                    }),
                )
                .label("unsupported operation");
                self.err(d);
                Unknown
            }
        }
    }

    fn div_zero(&mut self, sp: Sp) {
        let d = Diagnostic::new("dexl::range::zero", "division by zero", self.sp(sp))
            .label("this is zero");
        self.err(d);
    }

    fn arith_err(&mut self, op: BinOp, da: Dimension, asp: Sp, db: Dimension, bsp: Sp) {
        let w = if op == BinOp::Add { "add" } else { "subtract" };
        let d = Diagnostic::new(
            "dexl::unit::arithmetic",
            format!("cannot {w} a {} and a {}", da.describe(), db.describe()),
            self.sp(bsp),
        )
        .label(format!("this is {}", article(&db.describe())))
        .note(self.sp(asp), format!("this is {}", article(&da.describe())))
        .maybe_help(if db.is_dimensionless() {
            da.suggested_unit()
                .map(|u| format!("give the number a unit, e.g. `{} {u}`", self.text(bsp)))
        } else {
            None
        });
        self.err(d);
    }

    fn no_word(&mut self, v: Value, sp: Sp) -> Value {
        if let Value::Word(w) = &v {
            self.unknown_word(w, sp);
            return Value::Unknown;
        }
        v
    }

    /// Reports a word that is not a bound name.
    pub fn unknown_word(&mut self, w: &str, sp: Sp) {
        let mut cands: Vec<String> = Vec::new();
        for s in &self.scopes {
            cands.extend(s.keys().cloned());
        }
        let help = did_you_mean(w, cands.iter().map(|s| s.as_str()));
        let d = Diagnostic::new(
            "dexl::name::unknown",
            format!("unknown name `{w}`"),
            self.sp(sp),
        )
        .label("not a variable or parameter")
        .maybe_help(help.or_else(|| Some(format!("bind it first with `let {w} = …`"))));
        self.err(d);
    }

    fn type_err(&mut self, sp: Sp, expected: &str, found: &Value) {
        let d = Diagnostic::new(
            "dexl::type::mismatch",
            format!("expected {expected}, found {}", found.kind()),
            self.sp(sp),
        )
        .label(format!("this is {}", found.kind()));
        self.err(d);
    }

    /// The unit as written in an expression, for messages ("found length (mm)").
    fn written_unit(&self, e: &Expr) -> Option<String> {
        match &e.kind {
            ExprKind::Quantity { unit: Some(u), .. } | ExprKind::Tuple(_, Some(u)) => {
                Some(self.text(u.span).to_string())
            }
            ExprKind::Neg(i) => self.written_unit(i),
            _ => None,
        }
    }

    /// The unit written on a number (`1500 mN`) with its SI scale; `None` for
    /// a bare number, a name or an expression.
    pub fn unit_as_written(&self, e: &Expr) -> Option<crate::program::WrittenUnit> {
        let u = match &e.kind {
            ExprKind::Quantity { unit: Some(u), .. } => u,
            ExprKind::Neg(i) => return self.unit_as_written(i),
            _ => return None,
        };
        let c = compound_unit(u.factors.iter().map(|(op, s, p)| (*op, self.text(*s), *p))).ok()?;
        Some(crate::program::WrittenUnit {
            symbol: self.text(u.span).to_string(),
            scale: c.scale,
        })
    }

    fn is_bare_number(e: &Expr) -> bool {
        match &e.kind {
            ExprKind::Quantity { unit: None, .. } => true,
            ExprKind::Neg(i) => Self::is_bare_number(i),
            ExprKind::Tuple(v, None) => v.iter().all(Self::is_bare_number),
            _ => false,
        }
    }

    /// Reports a dimension mismatch of `e` (found `found`, expected `want`).
    pub fn dim_err(&mut self, e: &Expr, want: Dimension, found: Dimension, what: &str) {
        let span = self.sp(e.span);
        if found.is_dimensionless() && Self::is_bare_number(e) {
            let unit = want.suggested_unit().unwrap_or("…");
            let d = Diagnostic::new(
                "dexl::unit::missing",
                format!("{what} needs a unit: expected {}", want.describe()),
                span,
            )
            .label("a bare number")
            .help(format!("write `{} {unit}`", self.text(e.span)));
            self.err(d);
            return;
        }
        let found_s = match self.written_unit(e) {
            Some(u) => format!("{} ({u})", found.describe()),
            None => found.describe(),
        };
        let help = if want.is_dimensionless() {
            Some(format!("{what} is a pure number: drop the unit"))
        } else {
            want.suggested_unit().map(|u| {
                format!(
                    "{what} is {}: write it in a unit such as `{u}`",
                    article(&want.describe())
                )
            })
        };
        let d = Diagnostic::new(
            "dexl::unit::mismatch",
            format!("expected {}, found {found_s}", want.describe()),
            span,
        )
        .label(format!("this is {}", article(&found.describe())))
        .maybe_help(help);
        self.err(d);
    }

    /// A scalar of dimension `dim`, in SI.
    pub fn num(&mut self, e: &Expr, dim: Dimension, what: &str) -> Option<f64> {
        match self.eval(e) {
            Value::Num(v, d) if d == dim => self.physical(&[v], dim, e.span, what).then_some(v),
            Value::Num(_, d) => {
                self.dim_err(e, dim, d, what);
                None
            }
            Value::Unknown => None,
            Value::Word(w) => {
                self.unknown_word(&w, e.span);
                None
            }
            other => {
                let d = Diagnostic::new(
                    "dexl::type::mismatch",
                    format!(
                        "{what} must be a single {}, found {}",
                        dim.describe(),
                        other.kind()
                    ),
                    self.sp(e.span),
                )
                .label(format!("this is {}", other.kind()));
                self.err(d);
                None
            }
        }
    }

    /// A vector of `n` components of dimension `dim`, in SI.
    pub fn vecn(&mut self, e: &Expr, n: usize, dim: Dimension, what: &str) -> Option<Vec<f64>> {
        match self.eval(e) {
            Value::Vector(v, d) => {
                if v.len() != n {
                    let diag = Diagnostic::new(
                        "dexl::type::arity",
                        format!("{what} needs {n} components, found {}", v.len()),
                        self.sp(e.span),
                    )
                    .label(format!("{} components", v.len()));
                    self.err(diag);
                    return None;
                }
                if d != dim {
                    self.dim_err(e, dim, d, what);
                    return None;
                }
                self.physical(&v, dim, e.span, what).then_some(v)
            }
            Value::Unknown => None,
            Value::Word(w) => {
                self.unknown_word(&w, e.span);
                None
            }
            other => {
                let d = Diagnostic::new(
                    "dexl::type::mismatch",
                    format!(
                        "{what} must be a vector of {n} {}s, found {}",
                        dim.describe(),
                        other.kind()
                    ),
                    self.sp(e.span),
                )
                .label(format!("this is {}", other.kind()))
                .maybe_help(dim.suggested_unit().map(|u| {
                    if n == 3 {
                        format!("write `(x, y, z) {u}`")
                    } else {
                        format!("write `({} components) {u}`", n)
                    }
                }));
                self.err(d);
                None
            }
        }
    }

    /// A 3-vector of dimension `dim`, in SI.
    pub fn vec3(&mut self, e: &Expr, dim: Dimension, what: &str) -> Option<[f64; 3]> {
        self.vecn(e, 3, dim, what).map(|v| [v[0], v[1], v[2]])
    }

    /// A dimensionless non-zero 3-vector, normalised.
    pub fn direction(&mut self, e: &Expr, what: &str) -> Option<[f64; 3]> {
        let v = self.vec3(e, Dimension::DIMENSIONLESS, what)?;
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n.is_nan() || n <= 1e-12 || !n.is_finite() {
            let d = Diagnostic::new(
                "dexl::range::zero",
                format!("{what} has zero length"),
                self.sp(e.span),
            )
            .label("a direction needs a non-zero vector");
            self.err(d);
            return None;
        }
        Some([v[0] / n, v[1] / n, v[2] / n])
    }

    /// A pose; a plain length vector is a pure translation.
    pub fn pose(&mut self, e: &Expr, what: &str) -> Option<Placement> {
        match self.eval(e) {
            Value::Pose(p) => self
                .physical(&p.position_m, Dimension::LENGTH, e.span, what)
                .then_some(*p),
            Value::Vector(v, d) if d == Dimension::LENGTH && v.len() == 3 => self
                .physical(&v, d, e.span, what)
                .then(|| Placement::translation([v[0], v[1], v[2]])),
            Value::Unknown => None,
            Value::Word(w) => {
                self.unknown_word(&w, e.span);
                None
            }
            other => {
                let d = Diagnostic::new(
                    "dexl::type::mismatch",
                    format!("expected a pose for {what}, found {}", other.kind()),
                    self.sp(e.span),
                )
                .label(format!("this is {}", other.kind()))
                .help("write a pose as `at (x, y, z) mm rot z 90 deg`");
                self.err(d);
                None
            }
        }
    }

    /// A bare word from `choices`.
    pub fn word(&mut self, e: &Expr, choices: &[&str], what: &str) -> Option<String> {
        let w = match &e.kind {
            ExprKind::Word(w) => w.clone(),
            _ => {
                let d = Diagnostic::new(
                    "dexl::arg::value",
                    format!("{what} must be one of {}", choices.join(", ")),
                    self.sp(e.span),
                )
                .label("not one of the choices");
                self.err(d);
                return None;
            }
        };
        if choices.contains(&w.as_str()) {
            return Some(w);
        }
        let d = Diagnostic::new(
            "dexl::arg::value",
            format!("`{w}` is not a valid {what}"),
            self.sp(e.span),
        )
        .label("not one of the choices")
        .help(
            did_you_mean(&w, choices.iter().copied())
                .unwrap_or_else(|| format!("choose one of {}", choices.join(", "))),
        );
        self.err(d);
        None
    }

    /// Checks `v > 0`.
    pub fn positive(&mut self, v: f64, sp: Sp, what: &str) -> bool {
        if v > 0.0 {
            return true;
        }
        let d = Diagnostic::new(
            "dexl::range::positive",
            format!("{what} must be positive, found `{}`", self.text(sp)),
            self.sp(sp),
        )
        .label("must be > 0");
        self.err(d);
        false
    }

    /// Checks that lengths (sizes, coordinates, distances) lie in the range dexl
    /// simulates, |x| ≤ [`MAX_LENGTH_M`]: geometry far outside it makes the
    /// collision queries fail (parry's EPA panicked near 1e160 mm).
    pub fn physical(&mut self, v: &[f64], dim: Dimension, sp: Sp, what: &str) -> bool {
        if dim != Dimension::LENGTH || v.iter().all(|x| x.abs() <= MAX_LENGTH_M) {
            return true;
        }
        let d = Diagnostic::new(
            "dexl::range::physical",
            format!(
                "{what} is outside the physical range of dexl, found `{}`",
                self.text(sp)
            ),
            self.sp(sp),
        )
        .label("out of range")
        .help("lengths and coordinates lie within ±1 km (±1e6 mm)");
        self.err(d);
        false
    }

    /// Checks `v ≥ 0`.
    pub fn non_negative(&mut self, v: f64, sp: Sp, what: &str) -> bool {
        if v >= 0.0 {
            return true;
        }
        let d = Diagnostic::new(
            "dexl::range::negative",
            format!("{what} must not be negative, found `{}`", self.text(sp)),
            self.sp(sp),
        )
        .label("must be ≥ 0");
        self.err(d);
        false
    }

    /// An interval `[lo, hi] unit` of dimension `dim`, lo ≤ hi.
    pub fn interval(&mut self, iv: &Interval, dim: Dimension, what: &str) -> Option<[f64; 2]> {
        let scale = match &iv.unit {
            Some(u) => Some(self.unit_of(u)?),
            None => None,
        };
        let get = |c: &mut Checker, e: &Expr| -> Option<f64> {
            match scale {
                Some((s, d)) => {
                    let v = match c.eval(e) {
                        Value::Num(v, vd) if vd.is_dimensionless() => v,
                        Value::Num(_, vd) => {
                            let unit_text = iv
                                .unit
                                .as_ref()
                                .map(|u| c.text(u.span).to_string())
                                .unwrap_or_default();
                            let diag = Diagnostic::new(
                                "dexl::unit::double",
                                format!("this bound already has a unit ({}), and the interval's unit `{unit_text}` would apply again", vd.describe()),
                                c.sp(e.span),
                            )
                            .label("already a quantity");
                            c.err(diag);
                            return None;
                        }
                        Value::Unknown => return None,
                        Value::Word(w) => {
                            c.unknown_word(&w, e.span);
                            return None;
                        }
                        other => {
                            c.type_err(e.span, "a number", &other);
                            return None;
                        }
                    };
                    if d != dim {
                        let diag = Diagnostic::new(
                            "dexl::unit::mismatch",
                            format!(
                                "expected {}, found {} ({})",
                                dim.describe(),
                                d.describe(),
                                iv.unit
                                    .as_ref()
                                    .map(|u| c.text(u.span).to_string())
                                    .unwrap_or_default()
                            ),
                            c.sp(iv.unit.as_ref().map(|u| u.span).unwrap_or(iv.span)),
                        )
                        .label(format!("this is {}", article(&d.describe())))
                        .maybe_help(dim.suggested_unit().map(|u| {
                            format!(
                                "{what} is {}: use a unit such as `{u}`",
                                article(&dim.describe())
                            )
                        }));
                        c.err(diag);
                        return None;
                    }
                    Some(v * s)
                }
                None => c.num(e, dim, what),
            }
        };
        let lo = get(self, &iv.lo);
        let hi = if scale.is_some()
            && lo.is_none()
            && self
                .diags
                .last()
                .is_some_and(|d| d.code == "dexl::unit::mismatch")
        {
            None
        } else {
            get(self, &iv.hi)
        };
        let (lo, hi) = (lo?, hi?);
        if lo > hi {
            let d = Diagnostic::new(
                "dexl::range::interval",
                format!(
                    "{what}: the lower end `{}` is above the upper end `{}`",
                    self.text(iv.lo.span),
                    self.text(iv.hi.span)
                ),
                self.sp(iv.span),
            )
            .label(format!(
                "empty interval ({} > {} in SI)",
                show(lo),
                show(hi)
            ))
            .help("write the smaller value first");
            self.err(d);
            return None;
        }
        Some([lo, hi])
    }

    /// A wrench `force (…) N moment (…) N*m`.
    pub fn wrench(&mut self, w: &WrenchDef) -> Option<WrenchSi> {
        let mut out = WrenchSi::default();
        let mut ok = true;
        if let Some(f) = &w.force {
            match self.vec3(f, Dimension::FORCE, "the load force") {
                Some(v) => out.force_n = v,
                None => ok = false,
            }
        }
        if let Some(m) = &w.moment {
            match self.vec3(m, Dimension::MOMENT, "the load moment") {
                Some(v) => out.moment_n_m = v,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// Binds call arguments to parameter names: positional in order, then named.
    /// Reports unknown and duplicate names; returns name → expression.
    pub fn bind_args<'a>(
        &mut self,
        args: &'a [Arg],
        params: &[&'static str],
        what: &str,
    ) -> HashMap<&'static str, &'a Expr> {
        let mut out: HashMap<&'static str, &'a Expr> = HashMap::new();
        let mut pos = 0;
        for a in args {
            let key = match &a.name {
                Some(n) => match params.iter().find(|p| **p == n.text) {
                    Some(p) => *p,
                    None => {
                        let d = Diagnostic::new(
                            "dexl::arg::unknown",
                            format!("{what} has no argument `{}`", n.text),
                            self.sp(n.span),
                        )
                        .label("unknown argument")
                        .help(
                            did_you_mean(&n.text, params.iter().copied())
                                .unwrap_or_else(|| format!("arguments are {}", params.join(", "))),
                        );
                        self.err(d);
                        continue;
                    }
                },
                None => match params.get(pos) {
                    Some(p) => {
                        pos += 1;
                        *p
                    }
                    None => {
                        let d = Diagnostic::new(
                            "dexl::type::arity",
                            format!("{what} takes at most {} arguments", params.len()),
                            self.sp(a.span),
                        )
                        .label("extra argument")
                        .help(format!("arguments are {}", params.join(", ")));
                        self.err(d);
                        continue;
                    }
                },
            };
            if out.insert(key, &a.value).is_some() {
                let d = Diagnostic::new(
                    "dexl::arg::duplicate",
                    format!("argument `{key}` of {what} is given twice"),
                    self.sp(a.span),
                )
                .label("second value");
                self.err(d);
            }
        }
        out
    }

    /// Reports a missing required argument.
    pub fn missing(&mut self, what: &str, arg: &str, example: &str, sp: Sp) {
        let d = Diagnostic::new(
            "dexl::arg::missing",
            format!("{what} needs `{arg}`"),
            self.sp(sp),
        )
        .label(format!("`{arg}` is missing"))
        .help(format!("add `{arg} = {example}`"));
        self.err(d);
    }
}

impl Checker {
    /// A value that overflowed f64 becomes a diagnostic (never a silent Unknown).
    fn finite(&mut self, v: Value, sp: Sp) -> Value {
        let bad = match &v {
            Value::Num(x, _) => !x.is_finite(),
            Value::Vector(x, _) => x.iter().any(|c| !c.is_finite()),
            _ => false,
        };
        if !bad {
            return v;
        }
        let d = Diagnostic::new(
            "dexl::range::overflow",
            "this value is too large for a 64-bit float",
            self.sp(sp),
        )
        .label("overflows to infinity")
        .help("use smaller numbers or a larger unit");
        self.err(d);
        Value::Unknown
    }
}

/// A number for messages: short, no trailing noise.
pub(crate) fn show(v: f64) -> String {
    let s = format!("{v}");
    if s.len() <= 10 {
        return s;
    }
    if v.abs() >= 1e-4 && v.abs() < 1e6 {
        let t = format!("{v:.6}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// `word` with its indefinite article: `a length`, `an angle`.
pub(crate) fn article(word: &str) -> String {
    let vowel = word.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {word}", if vowel { "an" } else { "a" })
}
