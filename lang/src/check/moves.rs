//! Checking of moves (the Karlsruhe paper §2: FREE_MOVE, GUARDED_MOVE, COMPLIANT_MOVE with
//! their motion, force, sensor and stiffness specs), reports and expectations.

use super::{Checker, Kind};
use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::*;
use crate::units::Dimension;
use std::f64::consts::TAU;

/// Sensor specs: `until` conditions and the quantities they measure.
mod sensors;

fn cmp(op: CmpOp) -> CompareOp {
    match op {
        CmpOp::Lt => CompareOp::Lt,
        CmpOp::Le => CompareOp::Le,
        CmpOp::Gt => CompareOp::Gt,
        CmpOp::Ge => CompareOp::Ge,
    }
}

impl Checker {
    fn clause_dup(&mut self, what: &str, sp: Sp, prev: Sp) {
        let d = Diagnostic::new(
            "dexl::arg::duplicate",
            format!("this move has two {what} clauses"),
            self.sp(sp),
        )
        .label(format!("second {what}"))
        .note(self.sp(prev), format!("first {what}"));
        self.err(d);
    }

    pub fn move_stmt(&mut self, m: &MoveDef) -> Option<Move> {
        let kind = match m.kind.text.as_str() {
            "FREE_MOVE" => MoveKind::Free,
            "GUARDED_MOVE" => MoveKind::Guarded,
            _ => MoveKind::Compliant,
        };
        let grasp = self.active_grasp(m.kind.span, &m.kind.text);
        let mut ok = true;
        let (motion, angular) = match self.motion(&m.motion) {
            Some(x) => x,
            None => {
                ok = false;
                (
                    Motion::Translate {
                        displacement_m: [0.0; 3],
                    },
                    false,
                )
            }
        };
        let mut timing: Option<(Timing, Sp)> = None;
        let mut profile: Option<(ProfileKind, Sp)> = None;
        let mut force: Option<(ForceSpec, Sp)> = None;
        let mut load = None;
        let mut until: Option<(Condition, Sp)> = None;
        let mut stiffness: Option<([[f64; 6]; 6], bool, Sp)> = None;
        let mut damping: Option<(Damping, Sp)> = None;
        let mut seen_until = None;
        let mut seen_stiff = None;
        let mut seen_force = None;
        for c in &m.clauses {
            match c {
                Clause::In(e, sp) | Clause::At(e, sp) => {
                    if let Some((_, prev)) = timing {
                        let d = Diagnostic::new(
                            "dexl::move::timing",
                            "this move is timed twice",
                            self.sp(*sp),
                        )
                        .label("second timing")
                        .note(self.sp(prev), "first timing")
                        .help("give either `in T` or `at speed`");
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    let t = if matches!(c, Clause::In(..)) {
                        self.num(e, Dimension::TIME, "the move duration")
                            .filter(|v| self.positive(*v, e.span, "the move duration"))
                            .map(|duration_s| Timing::Duration { duration_s })
                    } else {
                        self.speed(e, angular, &motion)
                    };
                    match t {
                        Some(t) => timing = Some((t, *sp)),
                        None => {
                            ok = false;
                            timing = Some((Timing::Duration { duration_s: 1.0 }, *sp));
                        }
                    }
                }
                Clause::Profile(n, sp) => {
                    if let Some((_, prev)) = profile {
                        self.clause_dup("profile", *sp, prev);
                        ok = false;
                        continue;
                    }
                    let e = Expr {
                        kind: ExprKind::Word(n.text.clone()),
                        span: n.span,
                    };
                    match self.word(&e, &["quintic", "trapezoid", "linear"], "profile") {
                        Some(w) => {
                            let p = match w.as_str() {
                                "trapezoid" => ProfileKind::Trapezoid,
                                "linear" => ProfileKind::Linear,
                                _ => ProfileKind::Quintic,
                            };
                            profile = Some((p, *sp));
                        }
                        None => ok = false,
                    }
                }
                Clause::Force(f, w, sp) => {
                    if let Some(prev) = seen_force {
                        self.clause_dup("force", *sp, prev);
                        ok = false;
                        continue;
                    }
                    seen_force = Some(*sp);
                    match self.force_spec(f, *sp) {
                        Some(fs) => force = Some((fs, *sp)),
                        None => ok = false,
                    }
                    if let Some(w) = w {
                        match self.wrench(w) {
                            Some(w) => load = Some(w),
                            None => ok = false,
                        }
                    }
                }
                Clause::Until(cd, sp) => {
                    if let Some(prev) = seen_until {
                        self.clause_dup("until", *sp, prev);
                        ok = false;
                        continue;
                    }
                    seen_until = Some(*sp);
                    match self.condition(cd) {
                        Some(c) => until = Some((c, *sp)),
                        None => ok = false,
                    }
                }
                Clause::Stiffness(s, sp) => {
                    if let Some(prev) = seen_stiff {
                        self.clause_dup("stiffness", *sp, prev);
                        ok = false;
                        continue;
                    }
                    seen_stiff = Some(*sp);
                    match self.stiffness(s, *sp) {
                        Some((mtx, diag)) => stiffness = Some((mtx, diag, *sp)),
                        None => ok = false,
                    }
                }
                Clause::Damping(dd, sp) => {
                    if let Some((_, prev)) = damping {
                        self.clause_dup("damping", *sp, prev);
                        ok = false;
                        continue;
                    }
                    match self.damping(dd) {
                        Some(d) => damping = Some((d, *sp)),
                        None => ok = false,
                    }
                }
            }
        }
        // Move rules of the Karlsruhe paper §2.
        match kind {
            MoveKind::Guarded if seen_until.is_none() => {
                let d = Diagnostic::new(
                    "dexl::move::until",
                    "a GUARDED_MOVE needs a stop condition",
                    self.sp(m.kind.span),
                )
                .label("no `until`")
                .help("add `until contact(a, b) or timeout 5 s`, or use FREE_MOVE");
                self.err(d);
                ok = false;
            }
            MoveKind::Compliant if seen_stiff.is_none() => {
                let d = Diagnostic::new(
                    "dexl::move::stiffness",
                    "a COMPLIANT_MOVE needs an object stiffness",
                    self.sp(m.kind.span),
                )
                .label("no `stiffness`")
                .help("add `stiffness linear (0.2, 0.2, 2) N/mm angular (50, 50, 50) N*mm/rad`");
                self.err(d);
                ok = false;
            }
            _ => {}
        }
        if kind == MoveKind::Free {
            if let Some(sp) = seen_until {
                let d = Diagnostic::new(
                    "dexl::move::clause",
                    "a FREE_MOVE takes no stop condition",
                    self.sp(sp),
                )
                .label("`until` on a FREE_MOVE")
                .help("use GUARDED_MOVE to stop on a sensor condition");
                self.err(d);
                ok = false;
            }
        }
        if kind != MoveKind::Compliant {
            if let Some(sp) = seen_stiff.or(damping.map(|d| d.1)) {
                let d = Diagnostic::new(
                    "dexl::move::clause",
                    format!("a {} takes no stiffness or damping", m.kind.text),
                    self.sp(sp),
                )
                .label("only COMPLIANT_MOVE is stiffness-controlled")
                .help("use COMPLIANT_MOVE, or drop this clause");
                self.err(d);
                ok = false;
            }
        } else if let (Some((_, sp)), None) = (damping, seen_stiff) {
            let d = Diagnostic::new(
                "dexl::move::clause",
                "damping without stiffness",
                self.sp(sp),
            )
            .label("no `stiffness` to damp");
            self.err(d);
            ok = false;
        }
        let timing = match (timing, &motion) {
            (Some((t, _)), _) => t,
            (None, Motion::Circle { frequency_hz, .. }) if *frequency_hz > 0.0 => {
                Timing::Duration {
                    duration_s: 1.0 / frequency_hz,
                }
            }
            (None, _) => {
                let d = Diagnostic::new(
                    "dexl::move::timing",
                    "this move has no duration or speed",
                    self.sp(m.kind.span),
                )
                .label("missing `in T` or `at speed`")
                .help("add `in 2 s` or `at 10 mm/s`");
                self.err(d);
                ok = false;
                Timing::Duration { duration_s: 1.0 }
            }
        };
        let grasp = grasp?;
        if !ok || self.dry {
            return None;
        }
        let spec = force.as_ref().map_or(&ForceSpec::MinNormal, |f| &f.0);
        let what = format!("a move with `{}` forces", spec.word());
        if !self.slides_allowed(grasp, Some(spec), &what, m.kind.span) {
            return None;
        }
        let object = self.prog[grasp].object;
        Some(Move {
            kind,
            grasp,
            object,
            motion,
            timing,
            profile: profile.map(|p| p.0).unwrap_or(ProfileKind::Quintic),
            force: force.map(|f| f.0),
            load,
            until: until.map(|u| u.0),
            stiffness: stiffness.map(|(matrix, diagonal, _)| {
                Box::new(Stiffness {
                    matrix,
                    diagonal,
                    damping: damping.map(|d| d.0),
                })
            }),
            call_stack: self.call_stack.clone(),
            span: self.sp(m.span),
        })
    }

    fn speed(&mut self, e: &Expr, angular: bool, motion: &Motion) -> Option<Timing> {
        let v = self.eval(e);
        let t = match v {
            super::Value::Num(s, d) if d == Dimension::VELOCITY => {
                Timing::LinearSpeed { speed_m_s: s }
            }
            super::Value::Num(s, d) if d == Dimension::ANGULAR_VELOCITY => {
                Timing::AngularSpeed { speed_rad_s: s }
            }
            super::Value::Unknown => return None,
            _ => {
                let want = if angular {
                    Dimension::ANGULAR_VELOCITY
                } else {
                    Dimension::VELOCITY
                };
                let found = match v {
                    super::Value::Num(_, d) => d,
                    _ => Dimension::DIMENSIONLESS,
                };
                self.dim_err(e, want, found, "the move speed");
                return None;
            }
        };
        let (s, is_ang) = match t {
            Timing::LinearSpeed { speed_m_s } => (speed_m_s, false),
            Timing::AngularSpeed { speed_rad_s } => (speed_rad_s, true),
            Timing::Duration { .. } => (1.0, false),
        };
        if !self.positive(s, e.span, "the move speed") {
            return None;
        }
        let pure_rotation = matches!(motion, Motion::Rotate { .. });
        let pure_translation = matches!(motion, Motion::Translate { .. });
        if (is_ang && pure_translation) || (!is_ang && pure_rotation) {
            let d = Diagnostic::new(
                "dexl::move::timing",
                if is_ang {
                    "a translation cannot be timed by an angular speed"
                } else {
                    "a rotation cannot be timed by a linear speed"
                },
                self.sp(e.span),
            )
            .label("wrong kind of speed")
            .help(if is_ang {
                "write a linear speed such as `10 mm/s`, or `in T`"
            } else {
                "write an angular speed such as `30 deg/s`, or `in T`"
            });
            self.err(d);
            return None;
        }
        Some(t)
    }

    /// Motion spec → (motion, is it timed by an angle).
    fn motion(&mut self, m: &MotionDef) -> Option<(Motion, bool)> {
        match m {
            MotionDef::Translate(e) => {
                let v = self.vec3(e, Dimension::LENGTH, "the translation")?;
                Some((Motion::Translate { displacement_m: v }, false))
            }
            MotionDef::To(e) => Some((
                Motion::To {
                    pose: self.pose(e, "the target")?,
                },
                false,
            )),
            MotionDef::Path(es) => {
                let mut poses = Vec::new();
                let mut ok = true;
                for e in es {
                    match self.pose(e, "a path pose") {
                        Some(p) => poses.push(p),
                        None => ok = false,
                    }
                }
                ok.then_some((Motion::Path { poses }, false))
            }
            MotionDef::Rotate(args, sp) => {
                let a = self.bind_args(args, &["axis", "angle", "about"], "rotate");
                let axis = match a.get("axis") {
                    Some(e) => self.direction(e, "the rotation axis"),
                    None => {
                        self.missing("rotate", "axis", "(0, 0, 1)", *sp);
                        None
                    }
                };
                let angle = match a.get("angle") {
                    Some(e) => self.num(e, Dimension::ANGLE, "the rotation angle"),
                    None => {
                        self.missing("rotate", "angle", "90 deg", *sp);
                        None
                    }
                };
                let about = match a.get("about") {
                    Some(e) => Some(Some(self.vec3(
                        e,
                        Dimension::LENGTH,
                        "the rotation centre",
                    )?)),
                    None => Some(None),
                };
                Some((
                    Motion::Rotate {
                        axis: axis?,
                        angle_rad: angle?,
                        about_m: about?,
                    },
                    true,
                ))
            }
            MotionDef::Screw(args, sp) => {
                let a = self.bind_args(
                    args,
                    &["axis", "point", "pitch", "distance", "angle"],
                    "screw",
                );
                let axis = match a.get("axis") {
                    Some(e) => self.direction(e, "the screw axis"),
                    None => {
                        self.missing("screw", "axis", "(0, 0, 1)", *sp);
                        None
                    }
                };
                let point = match a.get("point") {
                    Some(e) => self
                        .vec3(e, Dimension::LENGTH, "the screw axis point")
                        .map(Some),
                    None => Some(None),
                };
                let angle = match a.get("angle") {
                    Some(e) => self.num(e, Dimension::ANGLE, "the screw angle"),
                    None => {
                        self.missing("screw", "angle", "90 deg", *sp);
                        None
                    }
                };
                let distance = match (a.get("pitch"), a.get("distance")) {
                    (Some(_), Some(d)) => {
                        let diag = Diagnostic::new(
                            "dexl::arg::duplicate",
                            "a screw takes `pitch` or `distance`, not both",
                            self.sp(d.span),
                        )
                        .label("second way to give the translation");
                        self.err(diag);
                        None
                    }
                    (Some(p), None) => {
                        let pitch = self.num(p, Dimension::LENGTH, "the screw pitch (per turn)");
                        match (pitch, angle) {
                            (Some(pitch), Some(ang)) => Some(pitch * ang / TAU),
                            _ => None,
                        }
                    }
                    (None, Some(d)) => self.num(d, Dimension::LENGTH, "the screw distance"),
                    (None, None) => {
                        self.missing("screw", "pitch", "1 mm", *sp);
                        None
                    }
                };
                Some((
                    Motion::Screw {
                        axis: axis?,
                        point_m: point?,
                        angle_rad: angle?,
                        distance_m: distance?,
                    },
                    true,
                ))
            }
            MotionDef::Circle(args, sp) => {
                let a = self.bind_args(
                    args,
                    &["center", "radius", "diameter", "plane", "freq"],
                    "circle",
                );
                let center = match a.get("center") {
                    Some(e) => self.vec3(e, Dimension::LENGTH, "the circle centre"),
                    None => {
                        self.missing("circle", "center", "(0, 0, 0) mm", *sp);
                        None
                    }
                };
                let radius = match (a.get("radius"), a.get("diameter")) {
                    (Some(_), Some(d)) => {
                        let diag = Diagnostic::new(
                            "dexl::arg::duplicate",
                            "a circle takes `radius` or `diameter`, not both",
                            self.sp(d.span),
                        )
                        .label("second size");
                        self.err(diag);
                        None
                    }
                    (Some(r), None) => self
                        .num(r, Dimension::LENGTH, "the circle radius")
                        .filter(|v| self.positive(*v, r.span, "the circle radius")),
                    (None, Some(d)) => self
                        .num(d, Dimension::LENGTH, "the circle diameter")
                        .filter(|v| self.positive(*v, d.span, "the circle diameter"))
                        .map(|v| v / 2.0),
                    (None, None) => {
                        self.missing("circle", "radius", "25 mm", *sp);
                        None
                    }
                };
                let normal = match a.get("plane") {
                    Some(e) => match &e.kind {
                        ExprKind::Word(w) if ["xy", "yz", "zx", "xz"].contains(&w.as_str()) => {
                            Some(match w.as_str() {
                                "xy" => [0.0, 0.0, 1.0],
                                "yz" => [1.0, 0.0, 0.0],
                                _ => [0.0, 1.0, 0.0],
                            })
                        }
                        _ => self.direction(e, "the circle's plane normal"),
                    },
                    None => Some([0.0, 0.0, 1.0]),
                };
                let freq = match a.get("freq") {
                    Some(e) => self
                        .num(e, Dimension::FREQUENCY, "the circle frequency")
                        .filter(|v| self.positive(*v, e.span, "the circle frequency")),
                    None => {
                        self.missing("circle", "freq", "0.5 Hz", *sp);
                        None
                    }
                };
                Some((
                    Motion::Circle {
                        center_m: center?,
                        radius_m: radius?,
                        normal: normal?,
                        frequency_hz: freq?,
                    },
                    false,
                ))
            }
        }
    }

    fn dimless_arg(&mut self, e: Option<&&Expr>, what: &str) -> Option<Option<f64>> {
        self.quantity_arg(e, Dimension::DIMENSIONLESS, what)
    }

    /// An optional non-negative argument of dimension `dim`, in SI.
    fn quantity_arg(
        &mut self,
        e: Option<&&Expr>,
        dim: Dimension,
        what: &str,
    ) -> Option<Option<f64>> {
        match e {
            Some(e) => {
                let v = self.num(e, dim, what)?;
                self.non_negative(v, e.span, what).then_some(Some(v))
            }
            None => Some(None),
        }
    }

    /// Barkat's `s_max`: one bound (N bounds the prismatic joint, N·m the revolute
    /// ones), or `(S1, S2, S3)` with S1 a force (C1 slides) and S2, S3 moments (C2,
    /// C3 turn), Barkat & Lallemand 1994 §4.
    fn securing_bounds(&mut self, e: &Expr) -> Option<Vec<Effort>> {
        let one = |me: &mut Self, e: &Expr, want: Option<Dimension>, what: &str| match me.eval(e) {
            super::Value::Num(v, d)
                if want.map_or(d == Dimension::FORCE || d == Dimension::MOMENT, |w| w == d) =>
            {
                if !me.positive(v, e.span, what) {
                    return None;
                }
                Some(if d == Dimension::FORCE {
                    Effort::Force(v)
                } else {
                    Effort::Moment(v)
                })
            }
            super::Value::Unknown => None,
            super::Value::Num(_, d) | super::Value::Vector(_, d) => {
                me.dim_err(e, want.unwrap_or(Dimension::FORCE), d, what);
                None
            }
            _ => {
                me.dim_err(
                    e,
                    want.unwrap_or(Dimension::FORCE),
                    Dimension::DIMENSIONLESS,
                    what,
                );
                None
            }
        };
        match &e.kind {
            ExprKind::Tuple(items, None) if items.len() > 1 => {
                if items.len() != 3 {
                    let d = Diagnostic::new(
                        "dexl::type::arity",
                        format!(
                            "Barkat's gripper has three joints, so `s_max` takes one bound or three; {} given",
                            items.len()
                        ),
                        self.sp(e.span),
                    )
                    .label("not one or three bounds")
                    .help("write `s_max = (8 N, 0.29 N*m, 0.29 N*m)`: C1 slides (N), C2 and C3 turn (N·m)");
                    self.err(d);
                    return None;
                }
                let wants = [
                    (Dimension::FORCE, "S_max of C1 (a prismatic joint, N)"),
                    (Dimension::MOMENT, "S_max of C2 (a revolute joint, N·m)"),
                    (Dimension::MOMENT, "S_max of C3 (a revolute joint, N·m)"),
                ];
                let mut out = Vec::with_capacity(3);
                let mut ok = true;
                for (item, (want, what)) in items.iter().zip(wants) {
                    match one(self, item, Some(want), what) {
                        Some(v) => out.push(v),
                        None => ok = false,
                    }
                }
                ok.then_some(out)
            }
            _ => one(self, e, None, "S_max").map(|v| vec![v]),
        }
    }

    pub fn force_spec(&mut self, f: &ForceSpecDef, sp: Sp) -> Option<ForceSpec> {
        match f {
            ForceSpecDef::MinNormal => Some(ForceSpec::MinNormal),
            ForceSpecDef::Internal(e) => match self.eval(e) {
                super::Value::Vector(v, d) if d == Dimension::FORCE => {
                    Some(ForceSpec::Internal { lambda_n: v })
                }
                super::Value::Num(v, d) if d == Dimension::FORCE => {
                    Some(ForceSpec::Internal { lambda_n: vec![v] })
                }
                super::Value::Unknown => None,
                super::Value::Vector(_, d) | super::Value::Num(_, d) => {
                    self.dim_err(e, Dimension::FORCE, d, "the internal force λ");
                    None
                }
                _ => {
                    let d = Diagnostic::new(
                        "dexl::type::mismatch",
                        "the internal force λ must be a vector of forces",
                        self.sp(e.span),
                    )
                    .help("write `internal (5.4, 6.3, 5.2) N`");
                    self.err(d);
                    None
                }
            },
            ForceSpecDef::MaxMargin(args) => {
                let a = self.bind_args(args, &["method", "facets"], "max_margin");
                let method = match a.get("method") {
                    Some(e) => match self
                        .word(e, &["lp", "hooke_jeeves"], "max_margin method")?
                        .as_str()
                    {
                        "hooke_jeeves" => MarginMethod::HookeJeeves,
                        _ => MarginMethod::Lp,
                    },
                    None => MarginMethod::Lp,
                };
                let facets = match a.get("facets") {
                    Some(e) => {
                        let v =
                            self.num(e, Dimension::DIMENSIONLESS, "the number of pyramid facets")?;
                        if v.fract() != 0.0 || !(3.0..=64.0).contains(&v) {
                            let d = Diagnostic::new(
                                "dexl::range::count",
                                format!("a friction pyramid needs 3 to 64 facets, found {v}"),
                                self.sp(e.span),
                            )
                            .label("not a facet count");
                            self.err(d);
                            return None;
                        }
                        v as u32
                    }
                    None => 4,
                };
                Some(ForceSpec::MaxMargin { method, facets })
            }
            ForceSpecDef::Stable(args, asp) => {
                let a = self.bind_args(args, &["min_security"], "stable");
                match a.get("min_security") {
                    Some(_) => Some(ForceSpec::Stable {
                        min_security: self
                            .dimless_arg(a.get("min_security"), "the minimum security")??,
                    }),
                    None => {
                        self.missing("stable", "min_security", "0.3", *asp);
                        None
                    }
                }
            }
            ForceSpecDef::Secure(args, asp) => {
                let a = self.bind_args(args, &["min_stability"], "secure");
                match a.get("min_stability") {
                    Some(_) => Some(ForceSpec::Secure {
                        min_stability: self
                            .dimless_arg(a.get("min_stability"), "the minimum stability")??,
                    }),
                    None => {
                        self.missing("secure", "min_stability", "0.3", *asp);
                        None
                    }
                }
            }
            ForceSpecDef::Optimal(area, args) => {
                let known = self
                    .resolve(area, &[Kind::Forces], "a force area")
                    .and_then(|_| self.prog.force_area_id(&area.text));
                let a = self.bind_args(args, &["max_stability", "accuracy"], "optimal over");
                // Stability Ψ is a distance to the cone faces in force units (the Karlsruhe paper
                // §5: the paper's 1100 and 0.01 are mN).
                let max_stability = self.quantity_arg(
                    a.get("max_stability"),
                    Dimension::FORCE,
                    "the maximum stability",
                )?;
                let accuracy =
                    self.quantity_arg(a.get("accuracy"), Dimension::FORCE, "the accuracy")?;
                if let (Some(acc), Some(e)) = (accuracy, a.get("accuracy")) {
                    if !self.positive(acc, e.span, "the accuracy") {
                        return None;
                    }
                }
                known.map(|area| ForceSpec::OptimalOver {
                    area,
                    max_stability,
                    accuracy,
                })
            }
            ForceSpecDef::Barkat(args) => {
                let a = self.bind_args(args, &["s_max", "iterations", "start"], "barkat");
                self.barkat_hand(sp)?;
                let start = match a.get("start") {
                    Some(e) => {
                        let v = self.vecn(
                            e,
                            9,
                            Dimension::FORCE,
                            "the start of Barkat's optimisation (the three grasping forces)",
                        )?;
                        Some(Box::new([
                            v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8],
                        ]))
                    }
                    None => None,
                };
                let s_max = match a.get("s_max") {
                    Some(e) => self.securing_bounds(e)?,
                    None => Vec::new(),
                };
                let iterations = match a.get("iterations") {
                    Some(e) => {
                        let v = self.num(e, Dimension::DIMENSIONLESS, "the iteration limit")?;
                        if v.fract() != 0.0 || !(1.0..=1e7).contains(&v) {
                            let d = Diagnostic::new(
                                "dexl::range::count",
                                format!("the iteration limit must be a whole number from 1 to 10000000, found {v}"),
                                self.sp(e.span),
                            )
                            .label("not a count");
                            self.err(d);
                            return None;
                        }
                        Some(v as u32)
                    }
                    None => None,
                };
                Some(ForceSpec::Barkat {
                    s_max: s_max.into_boxed_slice(),
                    iterations,
                    start,
                })
            }
        }
    }

    /// Whether the sliding contacts (`slips(velocity = …)`) of `grasp` can be
    /// honoured where `what` uses them with forces `spec` (`None`: Montana's
    /// stability analysis, which is for contacts at rest): only the kinematic world
    /// integrates a slide, and only `min_normal` puts a sliding contact's force on
    /// its cone's boundary (kinetic friction); the run refuses the rest with the
    /// same code (`dexl::run::sliding`), so the checker does.
    fn slides_allowed(
        &mut self,
        grasp: GraspId,
        spec: Option<&ForceSpec>,
        what: &str,
        sp: Sp,
    ) -> bool {
        let Some(c) = self.prog[grasp].contacts.iter().find(|c| c.slide.is_some()) else {
            return true;
        };
        let name = c.name.clone();
        let backend = self.with_backend.unwrap_or(self.prog.settings.backend);
        let (msg, help) = if backend != Backend::Kinematic {
            (
                format!(
                    "contact `{name}` slides, and the {} backend cannot prescribe a slide",
                    backend.name()
                ),
                "run sliding contacts on the kinematic world (the default backend)",
            )
        } else if spec.is_none() {
            (
                format!("contact `{name}` slides, and Montana's stability analysis (`report grasp`) is for contacts that do not slide"),
                "report the grasp before a sliding grasp, or without `slips(velocity = …)`",
            )
        } else if !matches!(spec, Some(ForceSpec::MinNormal)) {
            (
                format!("contact `{name}` slides, and {what} cannot hold its force on the friction cone's boundary (kinetic friction)"),
                "use `force min_normal` (the default) with sliding contacts",
            )
        } else {
            return true;
        };
        let d = Diagnostic::new(
            crate::run_error::RunCode::Sliding.as_str(),
            msg,
            self.sp(sp),
        )
        .label("a sliding contact here")
        .help(help);
        self.err(d);
        false
    }

    /// Barkat's model is the paper's gripper (Barkat & Lallemand 1994 §4): a grasp
    /// with another hand is refused rather than analysed with a hand it ignores.
    fn barkat_hand(&mut self, sp: Sp) -> Option<()> {
        let hand = self.grasp.and_then(|g| self.prog[g].hand);
        let Some(h) = hand else {
            return Some(());
        };
        let name = self.prog[h].name.clone();
        if name == "barkat" {
            return Some(());
        }
        let d = Diagnostic::new(
            "dexl::force::barkat_hand",
            format!(
                "Barkat's model is the paper's three-finger gripper; this grasp is held by hand `{name}`"
            ),
            self.sp(sp),
        )
        .label("barkat with another hand")
        .help("grasp with `use hand barkat` (or without a hand), or choose `min_normal` / `max_margin` for this hand");
        self.err(d);
        None
    }

    #[allow(clippy::too_many_arguments)]
    fn lin_ang(
        &mut self,
        linear: &Option<Expr>,
        angular: &Option<Expr>,
        dl: Dimension,
        da: Dimension,
        what: &str,
        sp: Sp,
        strict: bool,
    ) -> Option<([f64; 3], [f64; 3])> {
        let l = match linear {
            Some(e) => self.vec3(e, dl, &format!("the linear {what}")),
            None => {
                self.missing(
                    &format!("the {what}"),
                    "linear",
                    dl.suggested_unit()
                        .map(|u| format!("(1, 1, 1) {u}"))
                        .as_deref()
                        .unwrap_or("(1, 1, 1)"),
                    sp,
                );
                None
            }
        };
        let a = match angular {
            Some(e) => self.vec3(e, da, &format!("the angular {what}")),
            None => {
                self.missing(
                    &format!("the {what}"),
                    "angular",
                    da.suggested_unit()
                        .map(|u| format!("(1, 1, 1) {u}"))
                        .as_deref()
                        .unwrap_or("(1, 1, 1)"),
                    sp,
                );
                None
            }
        };
        let (l, a) = (l?, a?);
        let check = |c: &mut Checker, v: [f64; 3], e: &Option<Expr>, w: &str| -> bool {
            let span = e.as_ref().map(|e| e.span).unwrap_or(sp);
            v.iter().all(|x| {
                if strict {
                    c.positive(*x, span, w)
                } else {
                    c.non_negative(*x, span, w)
                }
            })
        };
        let ok = check(self, l, linear, &format!("every linear {what}"))
            && check(self, a, angular, &format!("every angular {what}"));
        ok.then_some((l, a))
    }

    fn stiffness(&mut self, s: &StiffDef, sp: Sp) -> Option<([[f64; 6]; 6], bool)> {
        match s {
            StiffDef::Diag { linear, angular } => {
                let (l, a) = self.lin_ang(
                    linear,
                    angular,
                    Dimension::LINEAR_STIFFNESS,
                    Dimension::ANGULAR_STIFFNESS,
                    "stiffness",
                    sp,
                    true,
                )?;
                let mut m = [[0.0; 6]; 6];
                for i in 0..3 {
                    m[i][i] = l[i];
                    m[i + 3][i + 3] = a[i];
                }
                Some((m, true))
            }
            StiffDef::Full(es, fsp) => {
                if es.len() != 36 {
                    let d = Diagnostic::new(
                        "dexl::type::arity",
                        format!("a full stiffness matrix needs 36 numbers (6 × 6, row by row), found {}", es.len()),
                        self.sp(*fsp),
                    )
                    .label(format!("{} numbers", es.len()));
                    self.err(d);
                    return None;
                }
                let mut m = [[0.0; 6]; 6];
                let mut ok = true;
                for (k, e) in es.iter().enumerate() {
                    match self.num(
                        e,
                        Dimension::DIMENSIONLESS,
                        "a full stiffness entry (SI: N/m, N/rad, N, N·m/rad)",
                    ) {
                        Some(v) => m[k / 6][k % 6] = v,
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                for i in 0..6 {
                    if m[i][i].is_nan() || m[i][i] <= 0.0 {
                        let d = Diagnostic::new(
                            "dexl::range::positive",
                            format!(
                                "diagonal entry {} of the stiffness matrix must be positive",
                                i + 1
                            ),
                            self.sp(es[i * 7].span),
                        )
                        .label("must be > 0");
                        self.err(d);
                        return None;
                    }
                }
                Some((m, false))
            }
        }
    }

    fn damping(&mut self, d: &DampDef) -> Option<Damping> {
        match d {
            DampDef::Ratio(e) => {
                let z = self.num(e, Dimension::DIMENSIONLESS, "the damping ratio")?;
                self.non_negative(z, e.span, "the damping ratio")
                    .then_some(Damping::Ratio { zeta: z })
            }
            DampDef::Diag { linear, angular } => {
                let sp = linear
                    .as_ref()
                    .or(angular.as_ref())
                    .map(|e| e.span)
                    .unwrap_or_default();
                let (l, a) = self.lin_ang(
                    linear,
                    angular,
                    Dimension::LINEAR_DAMPING,
                    Dimension::ANGULAR_DAMPING,
                    "damping",
                    sp,
                    false,
                )?;
                Some(Damping::Diagonal {
                    linear_n_s_m: l,
                    angular_n_m_s_rad: a,
                })
            }
        }
    }

    pub fn report(&mut self, r: &ReportDef) -> Option<Report> {
        let kind = match &r.kind {
            ReportKindDef::Grasp => ReportKind::Grasp,
            ReportKindDef::Joints => ReportKind::Joints,
            ReportKindDef::Tracking => ReportKind::Tracking,
            ReportKindDef::Pose(b) => ReportKind::Pose {
                body: self.body_ref(b, "an object or fixture")?,
            },
            ReportKindDef::Forces(spec) => ReportKind::Forces {
                method: match spec {
                    Some(s) => Some(self.force_spec(s, r.span)?),
                    None => None,
                },
            },
        };
        let needs_grasp = !matches!(kind, ReportKind::Pose { .. } | ReportKind::Tracking);
        let grasp = if needs_grasp {
            Some(self.active_grasp(r.span, "this report")?)
        } else {
            self.grasp
        };
        if matches!(kind, ReportKind::Joints) {
            let has_hand = grasp.is_some_and(|g| self.prog[g].hand.is_some());
            if !has_hand && !self.dry {
                let d = Diagnostic::new(
                    "dexl::grasp::finger",
                    "`report joints` needs a grasp with a hand",
                    self.sp(r.span),
                )
                .label("this grasp has no hand");
                self.err(d);
                return None;
            }
        }
        if self.dry {
            return None;
        }
        if let Some(g) = grasp {
            let refused = match &kind {
                ReportKind::Grasp => !self.slides_allowed(g, None, "", r.span),
                ReportKind::Forces { method } => {
                    let spec = method.as_ref().unwrap_or(&ForceSpec::MinNormal);
                    let what = format!("`report forces with {}`", spec.word());
                    !self.slides_allowed(g, Some(spec), &what, r.span)
                }
                _ => false,
            };
            if refused {
                return None;
            }
        }
        Some(Report {
            kind,
            grasp,
            call_stack: self.call_stack.clone(),
            span: self.sp(r.span),
        })
    }

    pub fn expect(&mut self, e: &ExpectDef) -> Option<Expect> {
        let check = match &e.kind {
            ExpectKindDef::Word(w) => {
                self.active_grasp(w.span, "this expectation")?;
                match w.text.as_str() {
                    "force_closure" => ExpectCheck::ForceClosure,
                    "feasible" => ExpectCheck::Feasible,
                    _ => ExpectCheck::Prehensile,
                }
            }
            ExpectKindDef::Within(m, tol, target) => {
                let (quantity, dim) = self.measured(m)?;
                let t = self.num(tol, dim, "the tolerance");
                let g = self.num(target, dim, "the target");
                let (t, g) = (t?, g?);
                if !self.non_negative(t, tol.span, "the tolerance") {
                    return None;
                }
                ExpectCheck::Within {
                    quantity,
                    target_si: g,
                    tolerance_si: t,
                    unit: self.unit_as_written(target),
                    tolerance_unit: self.unit_as_written(tol),
                }
            }
            ExpectKindDef::Compare(m, op, v) => {
                let (quantity, dim) = self.measured(m)?;
                let unit = self.unit_as_written(v);
                let v = self.num(v, dim, "the expected value")?;
                ExpectCheck::Compare {
                    quantity,
                    op: cmp(*op),
                    value_si: v,
                    unit,
                }
            }
        };
        if self.dry {
            return None;
        }
        Some(Expect {
            check,
            at_end: e.at_end,
            call_stack: self.call_stack.clone(),
            span: self.sp(e.span),
        })
    }
}
