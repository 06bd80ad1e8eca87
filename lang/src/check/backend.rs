//! Checking of backend options: `use backend styx(controller = …, gains = …,
//! update_rate = …, control_rate = …, radius_estimate = …, internal = …,
//! design_mu = …, min_squeeze = …)` into [`StyxSettings`] (Murray 1989 §3–4), and
//! `use backend rapier(fingers = tips | chains)` into [`RapierSettings`].

use super::Checker;
use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::*;
use crate::units::Dimension;

/// The options `use backend styx(…)` takes.
pub(super) const STYX_OPTIONS: &[&str] = &[
    "controller",
    "gains",
    "update_rate",
    "control_rate",
    "radius_estimate",
    "internal",
    "design_mu",
    "min_squeeze",
];

/// The options `use backend rapier(…)` takes.
pub(super) const RAPIER_OPTIONS: &[&str] = &["fingers"];

/// The largest loop rate accepted (Hz): a 10 kHz loop is beyond any hardware of
/// the paper and would make a 10 s run a hundred thousand control ticks.
const MAX_RATE_HZ: f64 = 10_000.0;

impl Checker {
    /// The backend a script names (`use backend NAME`, `with backend NAME`), if
    /// it is one this build can run; else reported.
    pub(super) fn backend_named(&mut self, name: &Name) -> Option<Backend> {
        let Some(b) = Backend::from_name(&name.text) else {
            let names: Vec<&str> = Backend::ALL.iter().map(|(_, n, _)| *n).collect();
            let d = Diagnostic::new(
                "dexl::use::unknown",
                format!("unknown backend `{}`", name.text),
                self.sp(name.span),
            )
            .label("not a backend")
            .help(
                did_you_mean(&name.text, names.iter().copied()).unwrap_or_else(|| {
                    let (last, rest) = names.split_last().unwrap_or((&"", &[]));
                    format!("backends are {} and {last}", rest.join(", "))
                }),
            );
            self.err(d);
            return None;
        };
        if !b.available() {
            // What the run would refuse, with the run's code.
            let (msg, help) = b.unavailable_message();
            let d = Diagnostic::new("dexl::run::backend", msg, self.sp(name.span))
                .label("not in this build")
                .help(help);
            self.err(d);
            return None;
        }
        Some(b)
    }

    /// `with backend NAME(opts) { body }`: the body's statements between a
    /// `Statement::With` and a `Statement::EndWith`. Blocks do not nest.
    pub(super) fn with_block(
        &mut self,
        backend: &Name,
        opts: &[Arg],
        opts_span: Option<Sp>,
        body: &[Stmt],
        span: Sp,
    ) -> Vec<Statement> {
        if let Some(outer) = self.with_open {
            let d = Diagnostic::new(
                "dexl::with::nested",
                "a `with backend` block inside another one",
                self.sp(span),
            )
            .label("a block inside a block")
            .note(self.sp(outer), "the outer block")
            .help(
                "put the blocks one after the other: each is a trial from the world as it begins",
            );
            self.err(d);
            return Vec::new();
        }
        let chosen = self
            .backend_named(backend)
            .and_then(|b| Some((b, self.backend_options(b, backend, opts, opts_span)?)));
        self.with_open = Some(span);
        self.with_backend = chosen.as_ref().map(|(b, _)| *b);
        let mut inner = Vec::new();
        for st in body {
            inner.extend(self.stmt(st));
        }
        self.with_open = None;
        self.with_backend = None;
        let Some((backend, (styx, rapier))) = chosen else {
            return Vec::new();
        };
        let sp = self.sp(span);
        let mut out = Vec::with_capacity(inner.len() + 2);
        out.push(Statement::With {
            backend,
            styx: Box::new(styx),
            rapier,
            span: sp,
        });
        out.extend(inner);
        out.push(Statement::EndWith { span: sp });
        out
    }

    /// The options of `use backend NAME(…)`: the Styx settings for `styx`, the
    /// rapier settings for `rapier`; the kinematic backend takes none. `None` when
    /// an option is wrong (reported).
    pub(super) fn backend_options(
        &mut self,
        backend: Backend,
        name: &Name,
        opts: &[Arg],
        opts_span: Option<Sp>,
    ) -> Option<(StyxSettings, RapierSettings)> {
        if backend == Backend::Rapier {
            let errors = self.diags.len();
            let bound = self.bind_args(opts, RAPIER_OPTIONS, "the rapier backend");
            let mut r = RapierSettings::default();
            if let Some(e) = bound.get("fingers") {
                let names: Vec<&str> = RapierFingers::ALL.iter().map(|(_, n)| *n).collect();
                if let Some(w) = self.word(e, &names, "rapier finger model") {
                    if let Some((f, _)) = RapierFingers::ALL.iter().find(|(_, n)| *n == w) {
                        r.fingers = *f;
                    }
                }
            }
            return (self.diags.len() == errors).then_some((StyxSettings::default(), r));
        }
        if backend != Backend::Styx {
            if let Some(osp) = opts_span {
                let d = Diagnostic::new(
                    "dexl::arg::unknown",
                    format!("the {} backend takes no options", name.text),
                    self.sp(osp),
                )
                .label("no options here")
                .help(format!(
                    "write `use backend {}`; `styx` takes options ({}), `rapier` takes `fingers`",
                    name.text,
                    STYX_OPTIONS.join(", ")
                ));
                self.err(d);
                return None;
            }
            return Some((StyxSettings::default(), RapierSettings::default()));
        }
        let what = "the styx backend";
        let bound = self.bind_args(opts, STYX_OPTIONS, what);
        let errors = self.diags.len();
        let mut s = StyxSettings::default();
        if let Some(e) = bound.get("controller") {
            let names: Vec<&str> = StyxController::ALL.iter().map(|(_, n)| *n).collect();
            if let Some(w) = self.word(e, &names, "Styx controller") {
                if let Some((c, _)) = StyxController::ALL.iter().find(|(_, n)| *n == w) {
                    s.controller = *c;
                }
            }
        }
        if let Some(e) = bound.get("gains") {
            match self
                .word(e, &["fixed", "equivalent"], "gain choice")
                .as_deref()
            {
                Some("fixed") => s.gains = StyxGains::Fixed,
                Some("equivalent") => s.gains = StyxGains::Equivalent,
                _ => {}
            }
        }
        for (key, slot) in [("update_rate", 0usize), ("control_rate", 1)] {
            let Some(e) = bound.get(key) else { continue };
            let Some(v) = self.num(e, Dimension::FREQUENCY, key) else {
                continue;
            };
            if !self.positive(v, e.span, key) {
                continue;
            }
            if v > MAX_RATE_HZ {
                let d = Diagnostic::new(
                    "dexl::range::physical",
                    format!(
                        "{key} must be at most {MAX_RATE_HZ} Hz, found `{}`",
                        self.text(e.span)
                    ),
                    self.sp(e.span),
                )
                .label("too fast")
                .help("Murray's Styx ran its control loop at 120 Hz and its update loop at 25 Hz");
                self.err(d);
                continue;
            }
            if slot == 0 {
                s.update_hz = v;
            } else {
                s.control_hz = v;
            }
        }
        if let (Some(u), Some(c)) = (bound.get("update_rate"), bound.get("control_rate")) {
            if self.diags.len() == errors && s.update_hz > s.control_hz {
                let d = Diagnostic::new(
                    "dexl::arg::value",
                    format!(
                        "the update loop ({} Hz) cannot run faster than the control loop ({} Hz)",
                        s.update_hz, s.control_hz
                    ),
                    self.sp(u.span),
                )
                .label("faster than the control loop")
                .help(format!(
                    "the update loop refreshes the model terms at control ticks: lower update_rate to at most `{}`",
                    self.text(c.span)
                ));
                self.err(d);
            }
        } else if self.diags.len() == errors && s.update_hz > s.control_hz {
            let key = if bound.contains_key("update_rate") {
                "update_rate"
            } else {
                "control_rate"
            };
            let e = bound.get(key).expect("one of the two rates is given");
            let d = Diagnostic::new(
                "dexl::arg::value",
                format!(
                    "the update loop ({} Hz) cannot run faster than the control loop ({} Hz)",
                    s.update_hz, s.control_hz
                ),
                self.sp(e.span),
            )
            .label("the other loop keeps its default")
            .help("give both rates: `update_rate = 25 Hz, control_rate = 120 Hz` are the paper's");
            self.err(d);
        }
        if let Some(e) = bound.get("radius_estimate") {
            if let Some(v) = self.num(e, Dimension::LENGTH, "radius_estimate") {
                if self.positive(v, e.span, "radius_estimate") {
                    s.radius_estimate_m = Some(v);
                }
            }
        }
        let mut minimum = false;
        if let Some(e) = bound.get("internal") {
            minimum = self
                .word(e, &["constant", "minimum"], "internal-force choice")
                .as_deref()
                == Some("minimum");
        }
        let (mut design_mu, mut min_n) = (0.4, 0.1);
        for key in ["design_mu", "min_squeeze"] {
            let Some(e) = bound.get(key) else { continue };
            if !minimum {
                let d = Diagnostic::new(
                    "dexl::arg::unknown",
                    format!("`{key}` only applies to `internal = minimum`"),
                    self.sp(e.span),
                )
                .label("not used by a constant squeeze")
                .help("add `internal = minimum`, or give the constant squeeze on the move: `force internal (0.3) N`");
                self.err(d);
                continue;
            }
            let (dim, slot) = if key == "design_mu" {
                (Dimension::DIMENSIONLESS, &mut design_mu)
            } else {
                (Dimension::FORCE, &mut min_n)
            };
            if let Some(v) = self.num(e, dim, key) {
                if self.positive(v, e.span, key) {
                    *slot = v;
                }
            }
        }
        if minimum {
            s.internal = StyxInternal::Minimum { design_mu, min_n };
        }
        (self.diags.len() == errors).then_some((s, RapierSettings::default()))
    }
}
