//! Diagnostics: every error a user sees, with a stable code, a labelled span and a
//! help line (docs/design.md §1, §3), rendered by miette with a fixed theme for golden tests.
//!
//! The codes are listed in [`CODES`]; golden error scripts under `tests/scripts/err`
//! cover each of them.

use crate::program::Span;
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceCode};
use std::fmt;
use std::sync::Arc;

/// Every diagnostic code with a one-line meaning (the reference in `docs/language.md`).
pub const CODES: &[(&str, &str)] = &[
    ("dexl::syntax", "the text does not follow the grammar"),
    (
        "dexl::syntax::nesting",
        "brackets nested deeper than the limit",
    ),
    (
        "dexl::syntax::number",
        "a number literal that is not a finite f64",
    ),
    ("dexl::syntax::encoding", "the file is not valid UTF-8"),
    ("dexl::unit::unknown", "a unit symbol dexl does not know"),
    ("dexl::unit::mismatch", "a quantity of the wrong dimension"),
    (
        "dexl::unit::missing",
        "a bare number where a quantity with a unit is needed",
    ),
    (
        "dexl::unit::arithmetic",
        "adding or comparing quantities of different dimensions",
    ),
    (
        "dexl::unit::double",
        "a unit written after a value that already has one",
    ),
    ("dexl::name::unknown", "a name that is not defined"),
    ("dexl::name::duplicate", "a name defined twice"),
    (
        "dexl::name::kind",
        "a name of the wrong kind (a fixture where an object is needed, …)",
    ),
    (
        "dexl::use::unknown",
        "a `use` of a stdlib module or backend that does not exist",
    ),
    (
        "dexl::type::mismatch",
        "a scalar where a vector or pose is needed, or the reverse",
    ),
    (
        "dexl::type::arity",
        "a vector or list with the wrong number of components",
    ),
    (
        "dexl::arg::unknown",
        "a named argument or field the construct does not take",
    ),
    (
        "dexl::arg::missing",
        "a required argument or field is not given",
    ),
    (
        "dexl::arg::duplicate",
        "an argument, field or clause given twice",
    ),
    (
        "dexl::arg::value",
        "a word argument with a value the construct does not take",
    ),
    (
        "dexl::range::negative",
        "a value that must not be negative is negative (μ ≥ 0, …)",
    ),
    (
        "dexl::range::positive",
        "a value that must be positive is not (mass, timestep, radius, …)",
    ),
    (
        "dexl::range::interval",
        "an interval whose lower end is above its upper end",
    ),
    (
        "dexl::range::zero",
        "a direction (axis, normal) of zero length",
    ),
    (
        "dexl::range::count",
        "a count that is not a non-negative whole number",
    ),
    (
        "dexl::range::surface",
        "surface coordinates outside the shape",
    ),
    (
        "dexl::range::overflow",
        "arithmetic that overflows a 64-bit float",
    ),
    (
        "dexl::range::limit",
        "the expanded program exceeds the statement limit",
    ),
    ("dexl::move::until", "a GUARDED_MOVE without `until`"),
    (
        "dexl::move::stiffness",
        "a COMPLIANT_MOVE without `stiffness`",
    ),
    ("dexl::move::clause", "a clause the move type does not take"),
    (
        "dexl::move::timing",
        "a move without (or with two) `in T` / `at speed`",
    ),
    (
        "dexl::move::no_grasp",
        "a move, report or expectation before any grasp",
    ),
    (
        "dexl::grasp::finger",
        "a contact or sensor names a finger the hand does not have",
    ),
    ("dexl::grasp::empty", "a grasp without contacts"),
    (
        "dexl::hand::empty",
        "a hand without fingers or a finger without joints",
    ),
    ("dexl::task::recursion", "a task that calls itself"),
];

/// Every run error code with a one-line meaning (the reference in `docs/running.md`):
/// what the runtime reports when a checked script cannot be executed. Together with
/// [`CODES`] the registry of every code a user can see; [`is_known`] looks one up.
/// A run may also report a checker code (`dexl::name::unknown`) where it meets the
/// same fault.
pub const RUN_CODES: &[(&str, &str)] = &[
    (
        "dexl::run::unreachable",
        "a finger cannot reach its contact",
    ),
    (
        "dexl::run::guard_not_met",
        "a guarded move ended without its condition and without `or timeout`",
    ),
    ("dexl::run::expect", "an `expect` did not hold"),
    ("dexl::run::motion", "a motion that cannot be planned"),
    ("dexl::run::too_long", "a move of more than 10⁷ steps"),
    (
        "dexl::run::backend",
        "the backend cannot run this script, or diverged",
    ),
    (
        "dexl::run::no_grasp",
        "a report, condition or expectation needs a grasp",
    ),
    (
        "dexl::run::not_supported",
        "an analysis the grasp's contacts do not support",
    ),
    ("dexl::run::hand", "a hand the runtime cannot build"),
    ("dexl::run::geometry", "a shape the runtime cannot build"),
    ("dexl::run::trace", "the trace file cannot be written"),
    (
        "dexl::contact::rolling",
        "a rolling contact left its surface patch or met a singular chart",
    ),
    (
        "dexl::contact::fingertip",
        "a contact left its fingertip chart",
    ),
    (
        "dexl::grasp::cone",
        "a contact force outside its friction cone",
    ),
    (
        "dexl::grasp::normal_bound",
        "a normal force outside the grasp's bounds",
    ),
    ("dexl::grasp::torque_limit", "a joint torque over its limit"),
    (
        "dexl::grasp::equilibrium",
        "the contacts cannot balance the load",
    ),
    (
        "dexl::grasp::infeasible",
        "no forces satisfy cones, bounds and torque limits",
    ),
    (
        "dexl::grasp::internal",
        "internal forces of the wrong count, or on frictionless contacts",
    ),
    (
        "dexl::grasp::unbounded",
        "stability or security without a largest normal force",
    ),
    ("dexl::grasp::area", "a force area the grasp cannot use"),
    (
        "dexl::grasp::invalid_area",
        "a force area with an empty interval",
    ),
    (
        "dexl::grasp::hull",
        "a task polytope whose hull cannot be built",
    ),
    (
        "dexl::grasp::invalid",
        "an invalid cone or search parameter",
    ),
    (
        "dexl::grasp::dimension",
        "matrices of mismatched dimensions",
    ),
    (
        "dexl::grasp::unsupported_model",
        "a contact model the analysis does not support",
    ),
    ("dexl::grasp::solver", "the convex solver failed"),
    ("dexl::grasp::closure", "the force-closure test failed"),
    (
        "dexl::grasp::no_equilibrium",
        "Barkat's hyperstatic grasp has no equilibrium",
    ),
    (
        "dexl::grasp::barkat::mechanism",
        "Barkat's grasp is a mechanism (fingers and object move without strain)",
    ),
    (
        "dexl::grasp::barkat::input",
        "invalid input to Barkat's model",
    ),
    (
        "dexl::grasp::montana::non_finite",
        "Montana's model met a non-finite value",
    ),
    (
        "dexl::grasp::montana::asymmetric_curvature",
        "a curvature form that is not symmetric",
    ),
    (
        "dexl::grasp::montana::relative_curvature",
        "a relative curvature that is singular",
    ),
    (
        "dexl::grasp::montana::not_pushing",
        "a finger that does not push on the object",
    ),
    (
        "dexl::grasp::montana::rolling_resistance",
        "an invalid rolling resistance",
    ),
    (
        "dexl::grasp::montana::inertia",
        "an invalid mass or inertia",
    ),
    (
        "dexl::grasp::montana::coincident_contacts",
        "two contacts at one point",
    ),
    (
        "dexl::grasp::montana::eigen",
        "the eigenvalues of the system matrix could not be computed",
    ),
];

/// Whether `code` is in the registry ([`CODES`] or [`RUN_CODES`]).
pub fn is_known(code: &str) -> bool {
    CODES.iter().chain(RUN_CODES).any(|(c, _)| *c == code)
}

/// One diagnostic.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Stable code (see [`CODES`]).
    pub code: &'static str,
    /// The message, one sentence.
    pub message: String,
    /// Primary span.
    pub span: Option<Span>,
    /// Label at the primary span.
    pub label: String,
    /// Help line.
    pub help: Option<String>,
    /// Secondary labels (same file as the primary span).
    pub notes: Vec<(Span, String)>,
    source: Option<NamedSource<Arc<str>>>,
}

impl Diagnostic {
    /// A diagnostic with a code, message and primary span.
    pub fn new(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            code,
            message: message.into(),
            span: Some(span),
            label: String::new(),
            help: None,
            notes: Vec::new(),
            source: None,
        }
    }

    /// A diagnostic that has no place in the source (I/O, encoding).
    pub fn global(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            message: message.into(),
            span: None,
            label: String::new(),
            help: None,
            notes: Vec::new(),
            source: None,
        }
    }

    /// Sets the label of the primary span.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Sets the help line.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Sets the help line when there is one.
    pub fn maybe_help(mut self, help: Option<String>) -> Self {
        if help.is_some() {
            self.help = help;
        }
        self
    }

    /// Adds a secondary label.
    pub fn note(mut self, span: Span, label: impl Into<String>) -> Self {
        self.notes.push((span, label.into()));
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

impl miette::Diagnostic for Diagnostic {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h.as_str()) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.span?;
        self.source.as_ref()?;
        let label = if self.label.is_empty() {
            None
        } else {
            Some(self.label.clone())
        };
        let mut v = vec![LabeledSpan::new_primary_with_span(
            label,
            (span.start, span.end - span.start),
        )];
        for (s, l) in &self.notes {
            if s.file == span.file {
                v.push(LabeledSpan::new_with_span(
                    Some(l.clone()),
                    (s.start, s.end - s.start),
                ));
            }
        }
        Some(Box::new(v.into_iter()))
    }
}

/// All diagnostics of one check, with the sources they point into.
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    /// File names (`Span::file` indexes this).
    pub files: Vec<String>,
    items: Vec<Diagnostic>,
}

impl Diagnostics {
    /// Attaches sources to the diagnostics; sorts them by file and position and
    /// drops exact duplicates (a task body checked at two call sites).
    pub fn new(sources: &[(String, Arc<str>)], mut items: Vec<Diagnostic>) -> Self {
        items.sort_by_key(|d| {
            d.span
                .map(|s| (s.file, s.start, s.end))
                .unwrap_or((0, 0, 0))
        });
        let mut seen = std::collections::HashSet::new();
        items.retain(|d| seen.insert((d.code, d.message.clone(), d.span)));
        for d in &mut items {
            if let Some(s) = d.span {
                if let Some((name, text)) = sources.get(s.file as usize) {
                    // Clamp the span into the text so rendering never fails.
                    let len = text.len();
                    let start = s.start.min(len);
                    let end = s.end.clamp(start, len);
                    d.span = Some(Span {
                        file: s.file,
                        start,
                        end,
                    });
                    d.source = Some(NamedSource::new(name, text.clone()));
                }
            }
        }
        Diagnostics {
            files: sources.iter().map(|(n, _)| n.clone()).collect(),
            items,
        }
    }

    /// The diagnostics, sorted by position.
    pub fn items(&self) -> &[Diagnostic] {
        &self.items
    }

    /// Number of diagnostics.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The codes in order (for tests).
    pub fn codes(&self) -> Vec<&'static str> {
        self.items.iter().map(|d| d.code).collect()
    }

    /// Renders every diagnostic with the fixed theme: unicode, no colour, width 80.
    pub fn render(&self) -> String {
        self.render_with(&fixed_handler())
    }

    /// Renders every diagnostic with a caller's handler (e.g. a coloured one for a terminal).
    pub fn render_with(&self, handler: &GraphicalReportHandler) -> String {
        let mut out = String::new();
        for d in &self.items {
            let mut s = String::new();
            if handler.render_report(&mut s, d).is_err() {
                s = format!("{}: {}\n", d.code, d.message);
            }
            out.push_str(&s);
            if !out.ends_with('\n') {
                out.push('\n');
            }
        }
        out
    }
}

/// The 1-based line and column (counted in characters) of byte `offset` of `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    let before = &text[..o];
    let line = before.bytes().filter(|b| *b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// A span as JSON: file name, byte offsets, and 1-based line and column of both
/// ends (`text` is the file's text; None when it is not known).
pub fn span_json(span: Span, file: &str, text: Option<&str>) -> serde_json::Value {
    let mut v = serde_json::json!({
        "file": file,
        "file_id": span.file,
        "start": span.start,
        "end": span.end,
    });
    if let Some(t) = text {
        let (l, c) = line_col(t, span.start);
        let (el, ec) = line_col(t, span.end);
        v["line"] = l.into();
        v["column"] = c.into();
        v["end_line"] = el.into();
        v["end_column"] = ec.into();
    }
    v
}

impl Diagnostic {
    /// The diagnostic as JSON: code, message, label, help, span and notes, each
    /// span with byte offsets and line:column.
    pub fn to_json(&self) -> serde_json::Value {
        let file = self.source.as_ref().map_or("", |s| s.name());
        let text = self.source.as_ref().map(|s| &**s.inner());
        serde_json::json!({
            "code": self.code,
            "message": self.message,
            "label": self.label,
            "help": self.help,
            "span": self.span.map(|s| span_json(s, file, text)),
            "notes": self.notes.iter().map(|(s, l)| serde_json::json!({
                "label": l,
                "span": span_json(*s, file, text),
            })).collect::<Vec<_>>(),
        })
    }
}

impl Diagnostics {
    /// Every diagnostic as JSON: `{"status": "error", "errors": N, "diagnostics": […]}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "status": "error",
            "errors": self.items.len(),
            "diagnostics": self.items.iter().map(Diagnostic::to_json).collect::<Vec<_>>(),
        })
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for Diagnostics {}

/// The fixed rendering of golden tests: unicode, no colour, width 80, no links.
pub fn fixed_handler() -> GraphicalReportHandler {
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(80)
        .with_links(false)
}

/// `n` and the noun in its number: `1 error`, `2 errors`, `0 steps`.
pub fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Edit distance for "did you mean" suggestions.
pub fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The closest candidate within a small edit distance, as a help line.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    if name.len() > 64 {
        return None;
    }
    let limit = (name.chars().count() / 3).max(1) + usize::from(name.len() > 4);
    candidates
        .into_iter()
        .filter(|c| c.len() <= 64)
        .map(|c| (levenshtein(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, c)| (*d, c.to_string()))
        .map(|(_, c)| format!("did you mean `{c}`?"))
}
