//! `forces A from sweep TASK(…) on BACKEND { … }`: the sweep clause checked into a
//! [`Sweep`] — the task call expanded like any call, the backend a physical one,
//! the offset body resolved, each axis once with a non-empty interval in the
//! axis's unit, the number of samples at least the box's corners, the margin.

use super::{Checker, HashMap, Kind};
use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::*;
use crate::units::Dimension;

/// The settings a sweep block takes.
const SETTINGS: [&str; 3] = ["samples", "margin", "failed"];
/// Runs when `samples` is not given (at least the corners).
const DEFAULT_SAMPLES: usize = 64;

impl Checker {
    /// Checks the sweep of area `id`; `None` when it has errors (reported).
    pub(super) fn sweep_clause(&mut self, sw: &SweepDef, id: ForceAreaId) -> Option<Sweep> {
        let mut ok = true;
        // The backend: one whose runs measure the fixtures' wrench on the object.
        let backend = self.backend_named(&sw.backend);
        if let Some(b) = backend {
            if b != Backend::Rapier {
                let d = Diagnostic::new(
                    "dexl::sweep::backend",
                    format!(
                        "a sweep needs a physical backend; `{}` does not measure the fixtures' wrench on the object",
                        b.name()
                    ),
                    self.sp(sw.backend.span),
                )
                .label("not a physics backend for fixtures")
                .help("sweep `on rapier`: its runs measure the wrench the fixtures exert");
                self.err(d);
                ok = false;
            }
        } else {
            ok = false;
        }
        // The lines.
        let mut offset: Option<(BodyRef, Sp)> = None;
        let mut axes: Vec<SweepAxis> = Vec::new();
        let mut axis_seen: HashMap<String, Sp> = HashMap::default();
        let mut samples: Option<(usize, Sp)> = None;
        let mut margin = 0.0;
        let mut count_failed = false;
        let mut set_seen: HashMap<String, Sp> = HashMap::default();
        let mut force: Option<(Option<ForceSpec>, Sp)> = None;
        for line in &sw.lines {
            match line {
                SweepLine::Offset(n) => {
                    if let Some((_, prev)) = offset {
                        self.twice("offset", n.span, prev);
                        ok = false;
                        continue;
                    }
                    match self.resolve(n, &[Kind::Object, Kind::Fixture], "an object or fixture") {
                        Some(Kind::Object) => {
                            if let Some(o) = self.prog.object_id(&n.text) {
                                offset = Some((BodyRef::Object(o), n.span));
                            }
                        }
                        Some(_) => {
                            if let Some(f) = self.prog.fixture_id(&n.text) {
                                offset = Some((BodyRef::Fixture(f), n.span));
                            }
                        }
                        None => ok = false,
                    }
                }
                SweepLine::Axis(n, iv) => {
                    let Some(axis) = OffsetAxis::from_name(&n.text) else {
                        let names: Vec<&str> = OffsetAxis::ALL.iter().map(|(_, n)| *n).collect();
                        let d = Diagnostic::new(
                            "dexl::sweep::axis",
                            format!("unknown offset axis `{}`", n.text),
                            self.sp(n.span),
                        )
                        .label("not an axis")
                        .help(
                            did_you_mean(&n.text, names.iter().copied()).unwrap_or_else(|| {
                                "the axes are x, y, z (lengths) and rx, ry, rz (angles)".into()
                            }),
                        );
                        self.err(d);
                        ok = false;
                        continue;
                    };
                    if let Some(prev) = axis_seen.insert(n.text.clone(), n.span) {
                        self.twice(&n.text, n.span, prev);
                        ok = false;
                        continue;
                    }
                    let (dim, what) = if axis.is_rotation() {
                        (Dimension::ANGLE, format!("the tolerance of {}", n.text))
                    } else {
                        (Dimension::LENGTH, format!("the tolerance of {}", n.text))
                    };
                    let Some([lo, hi]) = self.interval(iv, dim, &what) else {
                        ok = false;
                        continue;
                    };
                    if !self.physical(&[lo, hi], dim, iv.span, &what) {
                        ok = false;
                        continue;
                    }
                    if lo >= hi {
                        let d = Diagnostic::new(
                            "dexl::sweep::width",
                            format!("the tolerance of `{}` has no width", n.text),
                            self.sp(iv.span),
                        )
                        .label("lower end equals upper end")
                        .help(format!(
                            "sweep `{}` over an interval [lo, hi] with lo < hi, or leave the axis out to keep it at 0",
                            n.text
                        ));
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    if axis.is_rotation() && (hi - lo) > std::f64::consts::PI {
                        let d = Diagnostic::new(
                            "dexl::sweep::width",
                            format!("the tolerance of `{}` is wider than 180°", n.text),
                            self.sp(iv.span),
                        )
                        .label("more than half a turn")
                        .help("a tolerance is a small deviation from the nominal pose");
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    axes.push(SweepAxis {
                        axis,
                        lo,
                        hi,
                        span: self.sp(iv.span),
                    });
                }
                SweepLine::Set(n, e, lsp) => {
                    if !SETTINGS.contains(&n.text.as_str()) {
                        let d = Diagnostic::new(
                            "dexl::arg::unknown",
                            format!("a sweep has no setting `{}`", n.text),
                            self.sp(n.span),
                        )
                        .label("unknown setting")
                        .help(
                            did_you_mean(&n.text, SETTINGS.iter().copied()).unwrap_or_else(|| {
                                "a sweep takes `samples = N`, `margin = FRACTION`, `failed = exclude|include`, `offset BODY`, axis lines `x in [lo, hi] mm` and `force SPEC`".into()
                            }),
                        );
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    if let Some(prev) = set_seen.insert(n.text.clone(), n.span) {
                        self.twice(&n.text, n.span, prev);
                        ok = false;
                        continue;
                    }
                    if n.text == "failed" {
                        match self.word(e, &["exclude", "include"], "choice for failed runs") {
                            Some(w) => count_failed = w == "include",
                            None => ok = false,
                        }
                        continue;
                    }
                    let Some(v) = self.num(e, Dimension::DIMENSIONLESS, &format!("`{}`", n.text))
                    else {
                        ok = false;
                        continue;
                    };
                    if n.text == "samples" {
                        if v.fract() != 0.0 || !(1.0..=MAX_SAMPLES as f64).contains(&v) {
                            let d = Diagnostic::new(
                                "dexl::sweep::samples",
                                format!(
                                    "`samples` must be a whole number from 1 to {MAX_SAMPLES}, found `{}`",
                                    self.text(e.span)
                                ),
                                self.sp(e.span),
                            )
                            .label("not a valid number of runs")
                            .help("each sample is one physics run of the task; 64 is the usual study");
                            self.err(d);
                            ok = false;
                            continue;
                        }
                        samples = Some((v as usize, *lsp));
                    } else {
                        if !(0.0..=10.0).contains(&v) {
                            let d = Diagnostic::new(
                                "dexl::sweep::margin",
                                format!(
                                    "the margin must be a fraction from 0 to 10 of each component's range, found `{}`",
                                    self.text(e.span)
                                ),
                                self.sp(e.span),
                            )
                            .label("out of range")
                            .help("`margin = 0.1` widens each bound by 10 % of the component's swept range");
                            self.err(d);
                            ok = false;
                            continue;
                        }
                        margin = v;
                    }
                }
                SweepLine::Force(spec, fsp) => {
                    if let Some((_, prev)) = force {
                        self.twice("force", *fsp, prev);
                        ok = false;
                        continue;
                    }
                    let uses_self = matches!(spec, ForceSpecDef::Optimal(a, _) if a.text == self.prog.force_areas[id.index()].name);
                    if uses_self {
                        let d = Diagnostic::new(
                            "dexl::sweep::force",
                            "the sweep's runs cannot plan over the area they derive",
                            self.sp(*fsp),
                        )
                        .label("the area being swept")
                        .help("choose a method that needs no area: `force min_normal`, `force stable(min_security = 0.3)`, …");
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    match self.force_spec(spec, *fsp) {
                        Some(s) => force = Some((Some(s), *fsp)),
                        None => ok = false,
                    }
                }
            }
        }
        if axes.is_empty() && ok {
            let d = Diagnostic::new(
                "dexl::sweep::no_axis",
                "the sweep offsets nothing: it has no axis",
                self.sp(sw.span),
            )
            .label("no `x in [lo, hi] mm` line")
            .help("give the tolerances, e.g. `x in [-5, 5] mm` or `ry in [-7, 7] deg`");
            self.err(d);
            ok = false;
        }
        let corners = 1usize << axes.len();
        let samples = match samples {
            Some((n, lsp)) if n < corners => {
                let d = Diagnostic::new(
                    "dexl::sweep::samples",
                    format!(
                        "{n} samples are fewer than the {corners} corners of the {}-axis tolerance box",
                        axes.len()
                    ),
                    self.sp(lsp),
                )
                .label("too few runs")
                .help(format!(
                    "give `samples = {corners}` or more: the corners are always run, the rest fill the interior"
                ));
                self.err(d);
                ok = false;
                n
            }
            Some((n, _)) => n,
            None => DEFAULT_SAMPLES.max(corners),
        };
        // The body offset: the one named, else the grasped object.
        let offset = match offset {
            Some((b, _)) => Some(b),
            None => self
                .grasp
                .map(|g| BodyRef::Object(self.prog.grasps[g.index()].object)),
        };
        // The task, expanded as a call after the grasp active here.
        let mut statements = Vec::new();
        if let Some(g) = self.grasp {
            statements.push(Statement::Grasp {
                grasp: g,
                span: self.prog.grasps[g.index()].span,
            });
        }
        let called = self.call(&sw.task, &sw.args, sw.call_span);
        if called.iter().any(|s| matches!(s, Statement::With { .. })) {
            let d = Diagnostic::new(
                "dexl::sweep::with",
                format!(
                    "task `{}` has a `with backend` block; a sweep runs it on its own backend",
                    sw.task.text
                ),
                self.sp(sw.call_span),
            )
            .label("swept here")
            .help("sweep a task without `with backend` blocks");
            self.err(d);
            ok = false;
        }
        statements.extend(called);
        let sweep_force = force.and_then(|(f, _)| f);
        for st in &mut statements {
            match st {
                Statement::Move(m) => {
                    if matches!(m.force, Some(ForceSpec::OptimalOver { area, .. }) if area == id) {
                        m.force = sweep_force.clone();
                    }
                }
                Statement::Report(r) => {
                    if let ReportKind::Forces { method } = &mut r.kind {
                        if matches!(method, Some(ForceSpec::OptimalOver { area, .. }) if *area == id)
                        {
                            *method = sweep_force.clone();
                        }
                    }
                }
                _ => {}
            }
        }
        let Some(offset) = offset else {
            if ok && self.grasp.is_none() && !self.grasp_failed {
                let d = Diagnostic::new(
                    "dexl::sweep::no_grasp",
                    "a sweep before any grasp offsets no object",
                    self.sp(sw.span),
                )
                .label("no grasp above this area")
                .help("declare the grasp before the area, or name the body: `offset NAME`");
                self.err(d);
            }
            return None;
        };
        if !ok {
            return None;
        }
        Some(Sweep {
            task: sw.task.text.clone(),
            backend: backend?,
            offset,
            axes,
            samples,
            margin,
            count_failed,
            statements,
            call_span: self.sp(sw.call_span),
            span: self.sp(sw.span),
            derived: false,
        })
    }

    fn twice(&mut self, what: &str, at: Sp, prev: Sp) {
        let d = Diagnostic::new(
            "dexl::arg::duplicate",
            format!("`{what}` is given twice in the sweep"),
            self.sp(at),
        )
        .label("second time")
        .note(self.sp(prev), "first time");
        self.err(d);
    }
}
