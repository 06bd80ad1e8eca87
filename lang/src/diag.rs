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
        "surface coordinates outside the shape, or a contact point on no face, edge or vertex",
    ),
    (
        "dexl::range::inertia",
        "an inertia tensor no rigid body has (not positive definite, or breaking the triangle inequality)",
    ),
    (
        "dexl::range::overflow",
        "arithmetic that overflows a 64-bit float",
    ),
    (
        "dexl::range::physical",
        "a length or coordinate outside the physical range (±1 km)",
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
        "dexl::force::barkat_hand",
        "Barkat's model asked of a grasp held by another hand than the paper's gripper",
    ),
    (
        "dexl::grasp::slide",
        "a sliding velocity on a contact that cannot slide (no hand finger with a hemisphere tip)",
    ),
    (
        "dexl::grasp::tip",
        "a fingertip given on a contact that a hand's finger makes",
    ),
    (
        "dexl::hand::compliance",
        "a finger's lumped compliance, which no model uses",
    ),
    (
        "dexl::hand::empty",
        "a hand without fingers or a finger without joints",
    ),
    (
        "dexl::with::nested",
        "a `with backend` block inside another (blocks are trials one after the other)",
    ),
    (
        "dexl::sweep::backend",
        "a sweep on a backend that does not measure the fixtures' wrench (not rapier)",
    ),
    (
        "dexl::sweep::axis",
        "a sweep axis that is not x, y, z, rx, ry or rz",
    ),
    (
        "dexl::sweep::width",
        "a swept tolerance of zero width, or a rotation wider than 180°",
    ),
    (
        "dexl::sweep::samples",
        "a number of samples that is not whole, out of range, or fewer than the box's corners",
    ),
    ("dexl::sweep::margin", "a sweep margin outside [0, 10]"),
    (
        "dexl::sweep::force",
        "a sweep whose runs would plan over the area they derive",
    ),
    ("dexl::sweep::no_axis", "a sweep without any axis"),
    (
        "dexl::sweep::no_grasp",
        "a sweep declared before any grasp without `offset BODY`",
    ),
    (
        "dexl::sweep::with",
        "a swept task with a `with backend` block",
    ),
    ("dexl::task::recursion", "a task that calls itself"),
    (
        "dexl::task::depth",
        "task calls nested deeper than the limit",
    ),
];

/// The run error codes, defined with [`crate::run_error::RunCode`].
pub use crate::run_error::RUN_CODES;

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

    /// Renders the first [`MAX_RENDERED`] diagnostics with a caller's handler (e.g. a
    /// coloured one for a terminal), then says how many more there are. A source
    /// line longer than [`MAX_LINE`] is shown as a window around the span.
    pub fn render_with(&self, handler: &GraphicalReportHandler) -> String {
        let mut out = String::new();
        for d in self.items.iter().take(MAX_RENDERED) {
            let windowed = windowed(d);
            let d = windowed.as_ref().unwrap_or(d);
            let mut s = String::new();
            if handler.render_report(&mut s, d).is_err() {
                s = format!("{}: {}\n", d.code, d.message);
            }
            out.push_str(&s);
            if !out.ends_with('\n') {
                out.push('\n');
            }
        }
        if self.items.len() > MAX_RENDERED {
            let more = self.items.len() - MAX_RENDERED;
            out.push_str(&format!(
                "… and {more} more error{} not shown\n",
                if more == 1 { "" } else { "s" }
            ));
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

/// The most diagnostics rendered in full; the rest are counted.
pub const MAX_RENDERED: usize = 50;

/// The longest source line (bytes) rendered whole; a longer one is shown as a
/// window of about this size around the span.
pub const MAX_LINE: usize = 160;

/// The line of `text` around byte `at`: (start, end) without the newline.
fn line_at(text: &str, at: usize) -> (usize, usize) {
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    (start, end)
}

fn floor_char(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `d` against a cut-down source when its span's line or a line next to it is
/// longer than [`MAX_LINE`]: the span's line as a window around the span (with
/// `…` where it is cut), at its own line number; the label says the true column.
/// Rendering a whole long line once per diagnostic was quadratic, and miette
/// panics past column 65,535.
fn windowed(d: &Diagnostic) -> Option<Diagnostic> {
    let span = d.span?;
    let src = d.source.as_ref()?;
    let text: &str = src.inner();
    let (ls, le) = line_at(text, span.start);
    let prev = (ls > 0).then(|| line_at(text, ls - 1));
    let next = (le < text.len()).then(|| line_at(text, le + 1));
    let long = |l: Option<(usize, usize)>| l.is_some_and(|(a, b)| b - a > MAX_LINE);
    if !(long(Some((ls, le))) || long(prev) || long(next)) {
        return None;
    }
    let end = span.end.min(le).max(span.start);
    let half = MAX_LINE / 2;
    let ws = floor_char(text, span.start.saturating_sub(half).max(ls));
    let we = floor_char(text, (end.max(span.start + 1) + half).min(le)).max(end);
    let line_no = text[..ls].bytes().filter(|b| *b == b'\n').count();
    let mut cut = "\n".repeat(line_no);
    let lead = if ws > ls { "…" } else { "" };
    cut.push_str(lead);
    let base = cut.len();
    cut.push_str(&text[ws..we]);
    if we < le {
        cut.push('…');
    }
    let map = |i: usize| base + i - ws;
    let column = text[ls..span.start].chars().count() + 1;
    let mut w = d.clone();
    w.span = Some(Span {
        file: span.file,
        start: map(span.start),
        end: map(end),
    });
    if ws > ls || we < le {
        w.label = format!(
            "{}{}column {column} of a {}-byte line",
            w.label,
            if w.label.is_empty() { "" } else { ", " },
            le - ls
        );
    }
    w.notes = d
        .notes
        .iter()
        .filter(|(s, _)| s.file == span.file && s.start >= ws && s.end <= we)
        .map(|(s, l)| {
            let s2 = Span {
                file: s.file,
                start: map(s.start),
                end: map(s.end),
            };
            (s2, l.clone())
        })
        .collect();
    w.source = Some(NamedSource::new(src.name(), Arc::from(cut)));
    Some(w)
}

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
