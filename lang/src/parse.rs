//! Parser: source text → [`ast::Script`] with spans, via the pest grammar `dexl.pest`.
//!
//! Syntax errors become `dexl::syntax` diagnostics that say in words what was
//! expected. Before pest runs, the bracket nesting is bounded
//! ([`MAX_NESTING`]) so that deeply nested input gives a diagnostic instead of a
//! stack overflow; the grammar has no other unbounded recursion.
//!
//! Two grammars, one language (DESIGN §7: parse + check of 10 000 lines ≤ 50 ms):
//! the AST is built from `dexl_fast.pest`, run on the text with whitespace and
//! comments blanked to spaces (`ignorable_mask`); when it fails, the script is
//! parsed again with the reference grammar `dexl.pest`, whose rules and tokens
//! word the error. The `fast_grammar_*` tests check that the two agree.

use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use dexl_runtime::program::Span;
use dexl_runtime::units::{lookup_unit, UnitOp, UNITS};
use pest::iterators::Pair;
use pest::Parser as _;

/// Deepest bracket nesting `(`, `[`, `{` accepted.
pub const MAX_NESTING: usize = 32;

mod grammar {
    //! The pest parser generated from `dexl.pest`: the reference grammar, used for
    //! syntax errors (their wording comes from its rules and tokens).
    #![allow(missing_docs)]
    #[derive(pest_derive::Parser)]
    #[grammar = "dexl.pest"]
    pub struct DexlParser;
}
mod fast {
    //! The pest parser generated from `dexl_fast.pest`: the same language and
    //! visible pairs as `dexl.pest`, fewer attempts; the AST is built from it.
    #![allow(missing_docs)]
    #[derive(pest_derive::Parser)]
    #[grammar = "dexl_fast.pest"]
    pub struct FastParser;
}
use fast::{FastParser, Rule};
use grammar::DexlParser;

/// Parses a script. `file` is the file id the diagnostics' spans carry.
pub fn parse(text: &str, file: u32) -> Result<Script, Vec<Diagnostic>> {
    if let Some(d) = check_nesting(text, file) {
        return Err(vec![d]);
    }
    // The fast grammar reads the text with whitespace and comments blanked
    // (see `ignorable_mask`); the builder reads span text from `text` itself.
    let (mask, blanked) = ignorable_mask(text);
    let pairs = match FastParser::parse(Rule::file, &blanked) {
        Ok(p) => p,
        Err(_) => {
            // The reference grammar words the error (same language, see `fast`).
            return Err(vec![match DexlParser::parse(grammar::Rule::file, text) {
                Err(e) => syntax_error(text, file, e),
                Ok(_) => Diagnostic::new(
                    "dexl::syntax",
                    "the parser's two grammars disagree on this script (a bug)",
                    Span {
                        file,
                        start: 0,
                        end: 0,
                    },
                ),
            }]);
        }
    };
    IGNORABLE.with(|m| *m.borrow_mut() = mask);
    let mut b = Builder {
        file,
        text,
        errors: Vec::new(),
    };
    let mut items = Vec::new();
    for pair in pairs {
        if pair.as_rule() == Rule::file {
            for p in pair.into_inner() {
                if p.as_rule() != Rule::EOI {
                    items.push(b.item(p));
                }
            }
        }
    }
    IGNORABLE.with(|m| m.borrow_mut().clear());
    if b.errors.is_empty() {
        Ok(Script { items })
    } else {
        Err(b.errors)
    }
}

fn check_nesting(text: &str, file: u32) -> Option<Diagnostic> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        // Letters, digits, `_` and spaces: the usual bytes, none of them a bracket.
        if c.is_ascii_alphanumeric() || c == b' ' || c == b'_' {
            i += 1;
            continue;
        }
        match c {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Diagnostic::new(
                            "dexl::syntax::nesting",
                            format!("brackets are nested more than {MAX_NESTING} deep"),
                            Span {
                                file,
                                start: i,
                                end: i + 1,
                            },
                        )
                        .label("this bracket is too deep")
                        .help("split the expression with `let` bindings"),
                    );
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// What a grammar rule means to a user (None: not worth mentioning).
fn rule_words(r: grammar::Rule) -> Option<&'static str> {
    use grammar::Rule;
    Some(match r {
        Rule::EOI => "end of file",
        Rule::ident | Rule::word_ref => "a name",
        Rule::field | Rule::arg_name => "a name",
        Rule::number | Rule::quantity => "a number",
        Rule::unit | Rule::unit_factor | Rule::unit_sym => "a unit",
        Rule::expr | Rule::tuple => "a value",
        Rule::pose_lit => "a pose (`at (x, y, z) mm`)",
        Rule::interval => "an interval `[lo, hi]`",
        Rule::args => "an argument list `(…)`",
        Rule::move_kind => "FREE_MOVE, GUARDED_MOVE or COMPLIANT_MOVE",
        Rule::contact_model => "a contact model (P, PF or SF)",
        Rule::wrench_comp | Rule::q_wrench => "a wrench component (fx fy fz mx my mz)",
        Rule::cmp_op => "a comparison (<, <=, >, >=)",
        Rule::cond | Rule::cond_and | Rule::c_compare => "a condition",
        Rule::use_kind => "`hand`, `backend` or `shapes`",
        Rule::joint_kind => "`revolute` or `prismatic`",
        Rule::e_word => "force_closure, feasible or prehensile",
        Rule::contact_mode => "rolls, slips or fixed",
        Rule::mu_name => "`mu`",
        Rule::axis_name => "an axis (x, y or z)",
        Rule::block | Rule::body_block => "a block `{ … }`",
        Rule::call_stmt => "a task call",
        Rule::move_stmt => "a move",
        _ => return None,
    })
}

fn syntax_error(text: &str, file: u32, e: pest::error::Error<grammar::Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(w) = rule_words(*r) {
                if !expected.iter().any(|x| x == w) {
                    expected.push(w.to_string());
                }
            }
        }
    }
    // Literal tokens (`=`, `{`, keywords) need pest's detailed attempts.
    pest::set_error_detail(true);
    if let Err(e2) = DexlParser::parse(grammar::Rule::file, text) {
        if let Some(att) = e2.parse_attempts() {
            for t in att.expected_tokens() {
                let token = t.to_string();
                if token
                    .trim_matches(|c: char| c.is_whitespace() || c == '\u{FEFF}')
                    .is_empty()
                    || token == "."
                    || token == "//"
                    || token == "BUILTIN_RULE"
                    || token == "E"
                    || token == "_"
                    || (token.len() == 4 && token.contains(".."))
                {
                    continue;
                }
                let covered = expected.iter().any(|e| {
                    e.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .any(|part| part == token)
                });
                if covered || (token == "(" && expected.iter().any(|e| e.contains("`(…)`"))) {
                    continue;
                }
                let w = format!("`{token}`");
                if !expected.contains(&w) {
                    expected.push(w);
                }
            }
        }
    }
    pest::set_error_detail(false);
    let found = found_at(text, pos);
    let span = Span {
        file,
        start: pos,
        end: (pos + found.1).min(text.len()),
    };
    // A word right after a number that is not a unit: an unknown unit.
    if let Some(d) = unknown_unit(text, file, pos, &found.0) {
        return d;
    }
    // … or the word just before the error (the parser got past it as a name).
    if let Some((wstart, word)) = word_before(text, pos) {
        if let Some(d) = unknown_unit(text, file, wstart, &format!("`{word}`")) {
            return d;
        }
    }
    expected.truncate(12);
    let message = if expected.is_empty() {
        format!("unexpected {}", found.0)
    } else {
        format!("expected {}, found {}", join_or(&expected), found.0)
    };
    let mut d =
        Diagnostic::new("dexl::syntax", message, span).label(format!("unexpected {}", found.0));
    // A misspelt keyword just before the error (`FREE_MOVES translate …`).
    if let Some((_, w)) = word_before(text, pos) {
        if !is_keyword(w) {
            if let Some(h) = did_you_mean(w, KEYWORDS.iter().copied()) {
                d = d.help(h);
            }
        }
    }
    if found.0.starts_with('`') && expected.iter().any(|x| x == "a name") {
        let w = found.0.trim_matches('`');
        if is_keyword(w) {
            d = d.help(format!("`{w}` is a keyword; choose another name"));
        }
    }
    // A keyword glued to the name after it (`letx = 1 mm`, `in2 s`).
    let word_at = text.get(pos..).map(|rest| {
        let n = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        (pos, &rest[..n])
    });
    for (start, w) in [word_before(text, pos), word_at].into_iter().flatten() {
        if let Some(h) = glued_keyword(text, start, w) {
            return d.help(h);
        }
    }
    d
}

/// Words of the grammar that end at a word boundary, besides [`KEYWORDS`]: a
/// name glued to one of them (`letx`, `in2`, `orfz`) is one word.
const BOUNDED_WORDS: &[&str] = &[
    "use",
    "set",
    "let",
    "in",
    "at",
    "to",
    "or",
    "and",
    "of",
    "with",
    "within",
    "over",
    "optimal",
    "internal",
    "max_margin",
    "min_normal",
    "barkat",
    "force",
    "moment",
    "linear",
    "angular",
    "ratio",
    "rot",
    "rpy",
    "axis",
    "tip",
    "normal_force",
    "final",
    "joints",
    "rolls",
    "slips",
    "fixed",
    "revolute",
    "prismatic",
    "backend",
    "shapes",
];

/// The help for a word `w` at `start` that is a keyword glued to a name
/// (`letx = 1 mm` for `let x = 1 mm`): the longest keyword it starts with after
/// which a space makes the script read on past the line. None otherwise
/// (`objective = 3` is not `object ive = 3`).
fn glued_keyword(text: &str, start: usize, w: &str) -> Option<String> {
    let line_end = text[start..].find('\n').map_or(text.len(), |k| start + k);
    let mut words: Vec<&str> = KEYWORDS
        .iter()
        .chain(BOUNDED_WORDS)
        .copied()
        .filter(|k| w.len() > k.len() && w.starts_with(k))
        .collect();
    words.sort_by_key(|k| std::cmp::Reverse(k.len()));
    words.into_iter().find_map(|k| {
        let cut = start + k.len();
        let spaced = format!("{} {}", &text[..cut], &text[cut..]);
        let reads_on = match DexlParser::parse(grammar::Rule::file, &spaced) {
            Ok(_) => true,
            Err(e) => {
                let p = match e.location {
                    pest::error::InputLocation::Pos(p) => p,
                    pest::error::InputLocation::Span((s, _)) => s,
                };
                p > line_end + 1
            }
        };
        reads_on.then(|| {
            let rest = &w[k.len()..];
            format!("a keyword ends at a word boundary: `{w}` is one word; write `{k} {rest}`")
        })
    })
}

fn join_or(v: &[String]) -> String {
    match v.len() {
        0 => String::new(),
        1 => v[0].clone(),
        _ => format!("{} or {}", v[..v.len() - 1].join(", "), v[v.len() - 1]),
    }
}

/// The token found at `pos`, in words, and its byte length.
fn found_at(text: &str, pos: usize) -> (String, usize) {
    let rest = text.get(pos..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return ("end of file".into(), 0);
    };
    if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
        let len = rest
            .char_indices()
            .find(|(_, ch)| !(ch.is_ascii_alphanumeric() || *ch == '_' || *ch == '.'))
            .map(|(i, _)| i)
            .unwrap_or(rest.len());
        let len = len.max(1);
        let word = &rest[..len];
        let shown: String = word.chars().take(40).collect();
        (format!("`{shown}`"), len)
    } else if c == '\n' {
        ("end of line".into(), 1)
    } else {
        (format!("`{c}`"), c.len_utf8())
    }
}

/// Keywords offered as "did you mean" for a misspelt word.
const KEYWORDS: &[&str] = &[
    "FREE_MOVE",
    "GUARDED_MOVE",
    "COMPLIANT_MOVE",
    "object",
    "fixture",
    "hand",
    "grasp",
    "forces",
    "task",
    "repeat",
    "report",
    "expect",
    "load",
    "translate",
    "rotate",
    "screw",
    "circle",
    "path",
    "until",
    "stiffness",
    "damping",
    "profile",
    "finger",
    "joint",
    "link",
    "surface",
    "point",
    "normal",
    "timeout",
];

fn word_before(text: &str, pos: usize) -> Option<(usize, &str)> {
    let before = text.get(..pos)?.trim_end();
    let start = before
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
        .last()
        .map(|(i, _)| i)?;
    Some((start, &before[start..]))
}

fn is_keyword(w: &str) -> bool {
    DexlParser::parse(grammar::Rule::keyword, w)
        .map(|p| p.as_str().len() == w.len())
        .unwrap_or(false)
}

fn unknown_unit(text: &str, file: u32, pos: usize, found: &str) -> Option<Diagnostic> {
    let word = found.strip_prefix('`')?.strip_suffix('`')?;
    if !word.chars().next()?.is_ascii_alphabetic() || lookup_unit(word).is_some() {
        return None;
    }
    // The previous non-space character must end a number or a unit operator.
    let before = text.get(..pos)?.trim_end_matches([' ', '\t']);
    let prev = before.chars().last()?;
    let after_number = prev.is_ascii_digit() || prev == ')' || prev == ']';
    let after_op = (prev == '*' || prev == '/')
        && before[..before.len() - 1]
            .trim_end()
            .chars()
            .last()
            .is_some_and(|c| c.is_ascii_alphabetic());
    let near = did_you_mean(word, UNITS.iter().map(|u| u.symbol));
    if !(after_op || (after_number && (near.is_some() || looks_like_unit(word)))) {
        return None;
    }
    let span = Span {
        file,
        start: pos,
        end: pos + word.len(),
    };
    let known: Vec<&str> = UNITS.iter().map(|u| u.symbol).collect();
    Some(
        Diagnostic::new(
            "dexl::unit::unknown",
            format!("unknown unit `{word}`"),
            span,
        )
        .label("not a unit")
        .help(near.unwrap_or_else(|| format!("units are {}", known.join(" ")))),
    )
}

fn looks_like_unit(w: &str) -> bool {
    const COMMON: &[&str] = &[
        "inch", "in", "ft", "lb", "lbs", "kN", "dN", "nm", "km", "min", "h", "us", "ns", "Nm",
        "Nmm", "degree", "degrees", "radian", "sec", "mg", "t", "mrad", "kHz", "MPa", "kPa",
    ];
    COMMON.contains(&w)
}

struct Builder<'t> {
    file: u32,
    /// The source text (the pairs' input is its blanked copy).
    text: &'t str,
    errors: Vec<Diagnostic>,
}

thread_local! {
    /// Per byte of the text being built: whitespace or inside a `//` comment.
    static IGNORABLE: std::cell::RefCell<Vec<bool>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The ignorable mask of `text` (per byte: ASCII whitespace or inside a `//`
/// comment), and `text` blanked for the fast grammar.
///
/// Blanking, the lexing step in front of `dexl_fast.pest`: every byte that
/// `dexl.pest` skips as WHITESPACE (space, `\n`, `\t`, `\r`, U+FEFF) or as a
/// COMMENT (the first `//` of a line to the end of the line) becomes a space, so
/// the fast grammar's whitespace is one character and it has no comments. Byte
/// offsets do not move. The two readings agree because no token contains those
/// bytes and a `//` is always a comment where the grammar meets it (no token has
/// a `/` but the operator, and whitespace is skipped before every operator); the
/// `fast_grammar_*` tests check it.
fn ignorable_mask(text: &str) -> (Vec<bool>, String) {
    let b = text.as_bytes();
    let mut m = vec![false; b.len()];
    let mut out = b.to_vec();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        // Most bytes: printable ASCII other than `/`, or UTF-8 other than U+FEFF.
        if c > b' ' && c != b'/' && c != 0xEF {
            i += 1;
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            let end = b[i..]
                .iter()
                .position(|x| *x == b'\n')
                .map_or(b.len(), |k| i + k);
            m[i..end].fill(true);
            out[i..end].fill(b' ');
            i = end;
            continue;
        }
        m[i] = c.is_ascii_whitespace();
        match c {
            b'\n' | b'\t' | b'\r' => out[i] = b' ',
            0xEF if b[i + 1..].starts_with(&[0xBB, 0xBF]) => {
                // U+FEFF: three bytes, three spaces (the mask stays false, as before).
                out[i..i + 3].copy_from_slice(b"   ");
                i += 3;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    // Only whole characters (ASCII ones, U+FEFF, comment bodies, which end at a
    // newline or the end of the text) were replaced, by ASCII spaces: the bytes
    // are still UTF-8.
    let blanked = String::from_utf8(out).expect("blanking keeps UTF-8");
    (m, blanked)
}

/// The span of a pair without the whitespace and comments pest's implicit
/// skipping may leave at its end.
fn sp(p: &Pair<Rule>) -> Sp {
    let s = p.as_span();
    let start = s.start();
    let mut end = s.end();
    IGNORABLE.with(|m| {
        let m = m.borrow();
        while end > start && m.get(end - 1).copied().unwrap_or(false) {
            end -= 1;
        }
    });
    Sp { start, end }
}

/// The operator characters (not whitespace, not comments) in `input[from..to]`,
/// summarised without allocating: the first one, and the `-` signs after it.
#[derive(Default)]
struct Gap {
    /// The first operator character.
    first: Option<u8>,
    /// `-` characters after the first operator character.
    minus_after_first: usize,
    /// Any `/`.
    slash: bool,
}

impl Gap {
    /// All `-` characters, the first one included.
    fn minus(&self) -> usize {
        self.minus_after_first + usize::from(self.first == Some(b'-'))
    }
}

fn ops_between(input: &str, from: usize, to: usize) -> Gap {
    let bytes = &input.as_bytes()[from..to];
    let mut g = Gap::default();
    if bytes.is_empty() {
        return g;
    }
    IGNORABLE.with(|m| {
        let m = m.borrow();
        for (i, b) in bytes.iter().enumerate() {
            if m.get(from + i).copied().unwrap_or(false) {
                continue;
            }
            if g.first.is_none() {
                g.first = Some(*b);
            } else if *b == b'-' {
                g.minus_after_first += 1;
            }
            g.slash |= *b == b'/';
        }
    });
    g
}

fn name(p: Pair<Rule>) -> Name {
    Name {
        text: p.as_str().to_string(),
        span: sp(&p),
    }
}

fn cmp_op(p: &Pair<Rule>) -> CmpOp {
    match p.as_str() {
        "<" => CmpOp::Lt,
        "<=" => CmpOp::Le,
        ">" => CmpOp::Gt,
        _ => CmpOp::Ge,
    }
}

impl Builder<'_> {
    fn span(&self, s: Sp) -> Span {
        Span {
            file: self.file,
            start: s.start,
            end: s.end,
        }
    }

    fn item(&mut self, p: Pair<Rule>) -> Item {
        let span = sp(&p);
        match p.as_rule() {
            Rule::use_item => {
                let mut it = p.into_inner();
                let kind = name(it.next().expect("grammar: use kind"));
                let n = name(it.next().expect("grammar: use name"));
                Item::Use {
                    kind,
                    name: n,
                    span,
                }
            }
            Rule::set_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: set name"));
                let value = self.expr(it.next().expect("grammar: set value"));
                Item::Set {
                    name: n,
                    value,
                    span,
                }
            }
            Rule::object_item | Rule::fixture_item => {
                let fixture = p.as_rule() == Rule::fixture_item;
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: body name"));
                let call = it.next().expect("grammar: shape call");
                let mut ci = call.into_inner();
                let shape = name(ci.next().expect("grammar: shape name"));
                let args_pair = ci.next().expect("grammar: shape args");
                let args_span = sp(&args_pair);
                let args = self.args(args_pair);
                let mut fields = Vec::new();
                if let Some(block) = it.next() {
                    for f in block.into_inner() {
                        fields.push(self.field(f));
                    }
                }
                Item::Body(BodyDef {
                    fixture,
                    name: n,
                    shape,
                    args,
                    args_span,
                    fields,
                    span,
                })
            }
            Rule::hand_item => Item::Hand(self.hand(p)),
            Rule::grasp_item => Item::Grasp(self.grasp(p)),
            Rule::forces_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: forces name"));
                let mut ranges = Vec::new();
                for r in it {
                    let mut ri = r.into_inner();
                    let c = name(ri.next().expect("grammar: component"));
                    let iv = self.interval(ri.next().expect("grammar: interval"));
                    ranges.push((c, iv));
                }
                Item::Forces(ForcesDef {
                    name: n,
                    ranges,
                    span,
                })
            }
            Rule::task_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: task name"));
                let mut params = Vec::new();
                for prm in it.next().expect("grammar: params").into_inner() {
                    let mut pi = prm.into_inner();
                    let pn = name(pi.next().expect("grammar: param name"));
                    let default = pi.next().map(|e| self.expr(e));
                    params.push((pn, default));
                }
                let body = self.block(it.next().expect("grammar: task body"));
                Item::Task(std::sync::Arc::new(TaskDef {
                    name: n,
                    params,
                    body,
                    span,
                }))
            }
            _ => Item::Stmt(self.stmt(p)),
        }
    }

    fn block(&mut self, p: Pair<Rule>) -> Vec<Stmt> {
        p.into_inner().map(|s| self.stmt(s)).collect()
    }

    fn stmt(&mut self, p: Pair<Rule>) -> Stmt {
        let span = sp(&p);
        match p.as_rule() {
            Rule::let_stmt => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: let name"));
                let value = self.expr(it.next().expect("grammar: let value"));
                Stmt::Let {
                    name: n,
                    value,
                    span,
                }
            }
            Rule::call_stmt => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: call name"));
                let args = self.args(it.next().expect("grammar: call args"));
                Stmt::Call {
                    name: n,
                    args,
                    span,
                }
            }
            Rule::repeat_stmt => {
                let mut it = p.into_inner();
                let count = self.expr(it.next().expect("grammar: repeat count"));
                let body = self.block(it.next().expect("grammar: repeat body"));
                Stmt::Repeat { count, body, span }
            }
            Rule::move_stmt => Stmt::Move(Box::new(self.move_stmt(p))),
            Rule::report_stmt => {
                let inner = p.into_inner().next().expect("grammar: report kind");
                let kind = match inner.as_rule() {
                    Rule::r_grasp => ReportKindDef::Grasp,
                    Rule::r_joints => ReportKindDef::Joints,
                    Rule::r_pose => {
                        ReportKindDef::Pose(name(inner.into_inner().next().expect("grammar")))
                    }
                    _ => {
                        ReportKindDef::Forces(inner.into_inner().next().map(|f| self.force_spec(f)))
                    }
                };
                Stmt::Report(ReportDef { kind, span })
            }
            Rule::expect_stmt => {
                let mut at_end = false;
                let mut kind = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::expect_final => at_end = true,
                        Rule::e_word => kind = Some(ExpectKindDef::Word(name(q))),
                        Rule::e_within => {
                            let mut it = q.into_inner();
                            let m = self.measured(it.next().expect("grammar"));
                            let tol = self.expr(it.next().expect("grammar"));
                            let target = self.expr(it.next().expect("grammar"));
                            kind = Some(ExpectKindDef::Within(m, tol, target));
                        }
                        _ => {
                            let mut it = q.into_inner();
                            let m = self.measured(it.next().expect("grammar"));
                            let op = cmp_op(&it.next().expect("grammar"));
                            let v = self.expr(it.next().expect("grammar"));
                            kind = Some(ExpectKindDef::Compare(m, op, v));
                        }
                    }
                }
                Stmt::Expect(ExpectDef {
                    at_end,
                    // The grammar always has one of the three forms.
                    kind: kind.expect("grammar: expect kind"),
                    span,
                })
            }
            _ => {
                // load_stmt
                let mut it = p.into_inner();
                let object = name(it.next().expect("grammar: load object"));
                let wrench = self.wrench(it.next().expect("grammar: load wrench"));
                Stmt::Load {
                    object,
                    wrench,
                    span,
                }
            }
        }
    }

    fn wrench(&mut self, p: Pair<Rule>) -> WrenchDef {
        let mut w = WrenchDef::default();
        for q in p.into_inner() {
            let e = self.expr(
                q.clone()
                    .into_inner()
                    .next()
                    .expect("grammar: wrench value"),
            );
            if q.as_rule() == Rule::wrench_force {
                w.force = Some(e);
            } else {
                w.moment = Some(e);
            }
        }
        w
    }

    fn field(&mut self, p: Pair<Rule>) -> Field {
        let span = sp(&p);
        let mut it = p.into_inner();
        let n = name(it.next().expect("grammar: field name"));
        let value = self.expr(it.next().expect("grammar: field value"));
        Field {
            name: n,
            value,
            span,
        }
    }

    fn hand(&mut self, p: Pair<Rule>) -> HandDef {
        let span = sp(&p);
        let mut it = p.into_inner();
        let n = name(it.next().expect("grammar: hand name"));
        let mut fields = Vec::new();
        let mut fingers = Vec::new();
        for q in it {
            if q.as_rule() == Rule::hand_field {
                fields.push(self.field(q));
                continue;
            }
            let fspan = sp(&q);
            let mut fi = q.into_inner();
            let fname = name(fi.next().expect("grammar: finger name"));
            let mut parts = Vec::new();
            for part in fi {
                let pspan = sp(&part);
                parts.push(match part.as_rule() {
                    Rule::finger_field => FingerPart::Field(self.field(part)),
                    Rule::link_def => FingerPart::Link {
                        value: self.expr(part.into_inner().next().expect("grammar: link")),
                        span: pspan,
                    },
                    Rule::tip_def => {
                        let t = part.into_inner().next().expect("grammar: tip");
                        let shape = if t.as_rule() == Rule::tip_shape {
                            let mut ti = t.into_inner();
                            let sn = name(ti.next().expect("grammar: tip shape"));
                            let a = self.args(ti.next().expect("grammar: tip args"));
                            Some((sn, a))
                        } else {
                            None
                        };
                        FingerPart::Tip { shape, span: pspan }
                    }
                    _ => {
                        let mut ji = part.into_inner();
                        let jn = name(ji.next().expect("grammar: joint name"));
                        let kind = name(ji.next().expect("grammar: joint kind"));
                        let mut j = JointDef {
                            name: jn,
                            kind,
                            axis: None,
                            limits: None,
                            effort: None,
                            home: None,
                            span: pspan,
                        };
                        for opt in ji {
                            match opt.as_rule() {
                                Rule::joint_axis => {
                                    j.axis = Some(self.expr(opt.into_inner().next().expect("g")))
                                }
                                Rule::joint_limits => {
                                    j.limits =
                                        Some(self.interval(opt.into_inner().next().expect("g")))
                                }
                                Rule::joint_effort => {
                                    j.effort = Some(self.expr(opt.into_inner().next().expect("g")))
                                }
                                _ => j.home = Some(self.expr(opt.into_inner().next().expect("g"))),
                            }
                        }
                        FingerPart::Joint(Box::new(j))
                    }
                });
            }
            fingers.push(FingerDef {
                name: fname,
                parts,
                span: fspan,
            });
        }
        HandDef {
            name: n,
            fields,
            fingers,
            span,
        }
    }

    fn grasp(&mut self, p: Pair<Rule>) -> GraspDef {
        let span = sp(&p);
        let mut it = p.into_inner().peekable();
        let object = name(it.next().expect("grammar: grasp object"));
        let hand = if it.peek().is_some_and(|q| q.as_rule() == Rule::ident) {
            it.next().map(name)
        } else {
            None
        };
        let mut contacts = Vec::new();
        let mut bounds = Vec::new();
        for q in it {
            if q.as_rule() == Rule::normal_bound {
                bounds.push(self.normal_bound(q));
                continue;
            }
            let cspan = sp(&q);
            let mut ci = q.into_inner();
            let cname = name(ci.next().expect("grammar: contact name"));
            let model = name(ci.next().expect("grammar: contact model"));
            let loc = ci.next().expect("grammar: location");
            let location = if loc.as_rule() == Rule::loc_surface {
                let a = loc.into_inner().next().expect("grammar: surface args");
                let s = sp(&a);
                LocationDef::Surface {
                    args: self.args(a),
                    span: s,
                }
            } else {
                let mut li = loc.into_inner();
                LocationDef::PointNormal {
                    point: self.expr(li.next().expect("grammar: point")),
                    normal: self.expr(li.next().expect("grammar: normal")),
                }
            };
            let mut mus = Vec::new();
            let mut modes = Vec::new();
            for opt in ci {
                if opt.as_rule() == Rule::contact_mu {
                    let mut oi = opt.into_inner();
                    let n = name(oi.next().expect("grammar: mu"));
                    let e = self.expr(oi.next().expect("grammar: mu value"));
                    mus.push((n, e));
                } else {
                    modes.push(name(opt));
                }
            }
            contacts.push(ContactDef {
                name: cname,
                model,
                location,
                mus,
                modes,
                span: cspan,
            });
        }
        GraspDef {
            object,
            hand,
            contacts,
            bounds,
            span,
        }
    }

    fn normal_bound(&mut self, p: Pair<Rule>) -> NormalBound {
        let q = p.into_inner().next().expect("grammar: bound");
        let span = sp(&q);
        if q.as_rule() == Rule::bound_in {
            NormalBound::In(self.interval(q.into_inner().next().expect("grammar: interval")))
        } else {
            let mut it = q.into_inner();
            let op = cmp_op(&it.next().expect("grammar: op"));
            let value = self.expr(it.next().expect("grammar: value"));
            NormalBound::Cmp { op, value, span }
        }
    }

    fn move_stmt(&mut self, p: Pair<Rule>) -> MoveDef {
        let span = sp(&p);
        let mut it = p.into_inner();
        let kind = name(it.next().expect("grammar: move kind"));
        let m = it.next().expect("grammar: motion");
        let mspan = sp(&m);
        let motion = match m.as_rule() {
            Rule::m_translate => MotionDef::Translate(self.expr(m.into_inner().next().expect("g"))),
            Rule::m_to => MotionDef::To(self.expr(m.into_inner().next().expect("g"))),
            Rule::m_rotate => {
                MotionDef::Rotate(self.args(m.into_inner().next().expect("g")), mspan)
            }
            Rule::m_screw => MotionDef::Screw(self.args(m.into_inner().next().expect("g")), mspan),
            Rule::m_circle => {
                MotionDef::Circle(self.args(m.into_inner().next().expect("g")), mspan)
            }
            _ => MotionDef::Path(m.into_inner().map(|e| self.expr(e)).collect()),
        };
        let mut clauses = Vec::new();
        for c in it {
            let cs = sp(&c);
            clauses.push(match c.as_rule() {
                Rule::timing_in => Clause::In(self.expr(c.into_inner().next().expect("g")), cs),
                Rule::timing_at => Clause::At(self.expr(c.into_inner().next().expect("g")), cs),
                Rule::profile_cl => Clause::Profile(name(c.into_inner().next().expect("g")), cs),
                Rule::force_cl => {
                    let mut ci = c.into_inner();
                    let f = self.force_spec(ci.next().expect("grammar: force spec"));
                    let load = ci
                        .next()
                        .map(|l| self.wrench(l.into_inner().next().expect("grammar: wrench")));
                    Clause::Force(f, load, cs)
                }
                Rule::until_cl => Clause::Until(self.cond(c.into_inner().next().expect("g")), cs),
                Rule::stiffness_cl => {
                    let s = c.into_inner().next().expect("grammar: stiffness");
                    let ss = sp(&s);
                    if s.as_rule() == Rule::stiff_full {
                        Clause::Stiffness(
                            StiffDef::Full(s.into_inner().map(|e| self.expr(e)).collect(), ss),
                            cs,
                        )
                    } else {
                        let (linear, angular) = self.lin_ang(s);
                        Clause::Stiffness(StiffDef::Diag { linear, angular }, cs)
                    }
                }
                _ => {
                    let s = c.into_inner().next().expect("grammar: damping");
                    if s.as_rule() == Rule::damp_ratio {
                        Clause::Damping(
                            DampDef::Ratio(self.expr(s.into_inner().next().expect("g"))),
                            cs,
                        )
                    } else {
                        let (linear, angular) = self.lin_ang(s);
                        Clause::Damping(DampDef::Diag { linear, angular }, cs)
                    }
                }
            });
        }
        MoveDef {
            kind,
            motion,
            clauses,
            span,
        }
    }

    fn lin_ang(&mut self, p: Pair<Rule>) -> (Option<Expr>, Option<Expr>) {
        let mut lin = None;
        let mut ang = None;
        for q in p.into_inner() {
            let e = self.expr(q.clone().into_inner().next().expect("grammar: value"));
            if q.as_rule() == Rule::stiff_linear {
                lin = Some(e);
            } else {
                ang = Some(e);
            }
        }
        (lin, ang)
    }

    fn force_spec(&mut self, p: Pair<Rule>) -> ForceSpecDef {
        let s = sp(&p);
        match p.as_rule() {
            Rule::fs_internal => {
                ForceSpecDef::Internal(self.expr(p.into_inner().next().expect("grammar")))
            }
            Rule::fs_min_normal => ForceSpecDef::MinNormal,
            Rule::fs_max_margin => ForceSpecDef::MaxMargin(self.opt_args(p)),
            Rule::fs_stable => ForceSpecDef::Stable(self.opt_args(p), s),
            Rule::fs_secure => ForceSpecDef::Secure(self.opt_args(p), s),
            Rule::fs_barkat => ForceSpecDef::Barkat(self.opt_args(p)),
            _ => {
                let mut it = p.into_inner();
                let area = name(it.next().expect("grammar: area"));
                let args = it.next().map(|a| self.args(a)).unwrap_or_default();
                ForceSpecDef::Optimal(area, args)
            }
        }
    }

    fn opt_args(&mut self, p: Pair<Rule>) -> Vec<Arg> {
        p.into_inner()
            .next()
            .map(|a| self.args(a))
            .unwrap_or_default()
    }

    fn cond(&mut self, p: Pair<Rule>) -> CondDef {
        let s = sp(&p);
        match p.as_rule() {
            Rule::cond | Rule::cond_and => {
                let or = p.as_rule() == Rule::cond;
                let children = p.into_inner();
                let mut probe = children.clone();
                if let (Some(q), None) = (probe.next(), probe.next()) {
                    // A single operand is the condition itself (no vector).
                    return self.cond(q);
                }
                let v: Vec<CondDef> = children.map(|q| self.cond(q)).collect();
                if or {
                    CondDef::Or(v, s)
                } else {
                    CondDef::And(v, s)
                }
            }
            Rule::cond_group => self.cond(p.into_inner().next().expect("grammar")),
            Rule::c_contact => {
                let mut it = p.into_inner();
                let a = name(it.next().expect("grammar"));
                let b = name(it.next().expect("grammar"));
                CondDef::Contact(a, b, s)
            }
            Rule::c_slip => CondDef::Slip(name(p.into_inner().next().expect("grammar")), s),
            Rule::c_timeout => CondDef::Timeout(self.expr(p.into_inner().next().expect("g")), s),
            _ => {
                let mut it = p.into_inner();
                let m = self.measured(it.next().expect("grammar"));
                let op = cmp_op(&it.next().expect("grammar"));
                let v = self.expr(it.next().expect("grammar"));
                CondDef::Compare(m, op, v, s)
            }
        }
    }

    fn measured(&mut self, p: Pair<Rule>) -> MeasuredDef {
        let s = sp(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner();
        match rule {
            Rule::q_wrench => MeasuredDef::Wrench(name(it.next().expect("grammar"))),
            _ => {
                let a = name(it.next().expect("grammar"));
                let b = name(it.next().expect("grammar"));
                match rule {
                    Rule::q_distance => MeasuredDef::Distance(a, b, s),
                    Rule::q_depth => MeasuredDef::Depth(a, b, s),
                    Rule::q_joint => MeasuredDef::Joint(a, b, s),
                    Rule::q_pose => MeasuredDef::Pose(a, b, s),
                    _ => MeasuredDef::Finger(a, b, s),
                }
            }
        }
    }

    fn args(&mut self, p: Pair<Rule>) -> Vec<Arg> {
        p.into_inner()
            .map(|a| {
                let span = sp(&a);
                let mut inner = a.into_inner();
                let first = inner.next().expect("grammar: arg value");
                // `arg = { (arg_name ~ "=")? ~ expr }`: a second pair means a name.
                let (n, e) = match inner.next() {
                    Some(value) => (Some(name(first)), value),
                    None => (None, first),
                };
                Arg {
                    name: n,
                    value: self.expr(e),
                    span,
                }
            })
            .collect()
    }

    fn interval(&mut self, p: Pair<Rule>) -> Interval {
        let span = sp(&p);
        let mut it = p.into_inner();
        let lo = self.expr(it.next().expect("grammar: lo"));
        let hi = self.expr(it.next().expect("grammar: hi"));
        let unit = it.next().map(|u| self.unit(u));
        Interval { lo, hi, unit, span }
    }

    fn unit(&mut self, p: Pair<Rule>) -> UnitExpr {
        let span = sp(&p);
        let mut factors = Vec::new();
        let input = self.text;
        let mut prev_end: Option<usize> = None;
        for q in p.into_inner() {
            let op = match prev_end {
                Some(e) if ops_between(input, e, q.as_span().start()).slash => UnitOp::Div,
                _ => UnitOp::Mul,
            };
            prev_end = Some(q.as_span().end());
            {
                {
                    let qs = sp(&q);
                    let mut it = q.into_inner();
                    let sym = it
                        .next()
                        .expect("grammar: unit symbol")
                        .as_str()
                        .to_string();
                    let pow = match it.next() {
                        Some(pw) => match pw.as_str().parse::<i8>() {
                            Ok(v) if (-9..=9).contains(&v) => v,
                            _ => {
                                self.errors.push(
                                    Diagnostic::new(
                                        "dexl::syntax::number",
                                        "unit power out of range",
                                        self.span(qs),
                                    )
                                    .label("powers go from -9 to 9"),
                                );
                                1
                            }
                        },
                        None => 1,
                    };
                    factors.push((op, sym, pow));
                }
            }
        }
        UnitExpr { factors, span }
    }

    fn expr(&mut self, p: Pair<Rule>) -> Expr {
        let span = sp(&p);
        match p.as_rule() {
            Rule::expr => {
                let input = self.text;
                let mut prev_end = p.as_span().start();
                let children = p.into_inner();
                let mut probe = children.clone();
                if let (Some(q), None) = (probe.next(), probe.next()) {
                    // One operand (the usual case): what the chain building below
                    // gives for a single term, without its vectors.
                    let negs = ops_between(input, prev_end, q.as_span().start()).minus();
                    let mut e = self.expr(q);
                    if negs % 2 == 1 {
                        let s = Sp {
                            start: e.span.start.saturating_sub(1),
                            end: e.span.end,
                        };
                        e = Expr {
                            kind: ExprKind::Neg(Box::new(e)),
                            span: s,
                        };
                    }
                    if matches!(e.kind, ExprKind::Neg(_)) || e.span.start > span.start {
                        e.span = span;
                    }
                    return e;
                }
                // terms: (additive op, [(multiplicative op, operand)])
                let mut terms: Vec<(BinOp, Vec<(BinOp, Expr)>)> = Vec::new();
                for (i, q) in children.enumerate() {
                    let start = q.as_span().start();
                    let gap = ops_between(input, prev_end, start);
                    prev_end = q.as_span().end();
                    let (op, negs) = if i == 0 {
                        (BinOp::Add, gap.minus())
                    } else {
                        let op = match gap.first {
                            Some(b'+') => BinOp::Add,
                            Some(b'-') => BinOp::Sub,
                            Some(b'*') => BinOp::Mul,
                            _ => BinOp::Div,
                        };
                        (op, gap.minus_after_first)
                    };
                    let mut e = self.expr(q);
                    if negs % 2 == 1 {
                        let s = Sp {
                            start: e.span.start.saturating_sub(1),
                            end: e.span.end,
                        };
                        e = Expr {
                            kind: ExprKind::Neg(Box::new(e)),
                            span: s,
                        };
                    }
                    match op {
                        BinOp::Mul | BinOp::Div if !terms.is_empty() => {
                            if let Some(t) = terms.last_mut() {
                                t.1.push((op, e));
                            }
                        }
                        _ => terms.push((op, vec![(BinOp::Mul, e)])),
                    }
                }
                let mut built: Vec<(BinOp, Expr)> = terms
                    .into_iter()
                    .map(|(op, mut factors)| {
                        let e = if factors.len() == 1 {
                            factors.pop().map(|f| f.1).expect("one factor")
                        } else {
                            let mut it = factors.into_iter();
                            let first = it.next().map(|f| f.1).expect("first factor");
                            let rest: Vec<(BinOp, Expr)> = it.collect();
                            let s = Sp {
                                start: first.span.start,
                                end: rest.last().map(|r| r.1.span.end).unwrap_or(first.span.end),
                            };
                            Expr {
                                kind: ExprKind::Chain(Box::new(first), rest),
                                span: s,
                            }
                        };
                        (op, e)
                    })
                    .collect();
                if built.len() == 1 {
                    let mut e = built.pop().map(|b| b.1).expect("one term");
                    if matches!(e.kind, ExprKind::Neg(_)) || e.span.start > span.start {
                        e.span = span;
                    }
                    e
                } else {
                    let mut it = built.into_iter();
                    let first = it.next().map(|b| b.1).expect("first term");
                    Expr {
                        kind: ExprKind::Chain(Box::new(first), it.collect()),
                        span,
                    }
                }
            }
            Rule::pose_ang => {
                let input = self.text;
                let start = p.as_span().start();
                let q = p.into_inner().next().expect("grammar: unary operand");
                let negs = ops_between(input, start, q.as_span().start()).minus();
                let e = self.expr(q);
                if negs % 2 == 1 {
                    Expr {
                        kind: ExprKind::Neg(Box::new(e)),
                        span,
                    }
                } else {
                    e
                }
            }
            Rule::quantity => {
                let mut it = p.into_inner();
                let n = it.next().expect("grammar: number");
                let text = n.as_str().to_string();
                let value = text.parse::<f64>().unwrap_or(f64::INFINITY);
                if !value.is_finite() {
                    self.errors.push(
                        Diagnostic::new(
                            "dexl::syntax::number",
                            "this number is too large",
                            self.span(sp(&n)),
                        )
                        .label("not a finite number")
                        .help("numbers must fit a 64-bit float (below 1.8e308)"),
                    );
                }
                let unit = it.next().map(|u| self.unit(u));
                Expr {
                    kind: ExprKind::Quantity { value, text, unit },
                    span,
                }
            }
            Rule::tuple => {
                let mut elems = Vec::new();
                let mut unit = None;
                for q in p.into_inner() {
                    if q.as_rule() == Rule::unit {
                        unit = Some(self.unit(q));
                    } else {
                        elems.push(self.expr(q));
                    }
                }
                if elems.len() == 1 && unit.is_none() {
                    let mut e = elems.pop().expect("one element");
                    e.span = span;
                    e
                } else {
                    Expr {
                        kind: ExprKind::Tuple(elems, unit),
                        span,
                    }
                }
            }
            Rule::word_ref => Expr {
                kind: ExprKind::Word(p.as_str().to_string()),
                span,
            },
            Rule::pose_lit => {
                let mut it = p.into_inner();
                let pos = self.expr(it.next().expect("grammar: position"));
                let mut orients = Vec::new();
                for o in it {
                    let q = o.into_inner().next().expect("grammar: orientation");
                    let os = sp(&q);
                    match q.as_rule() {
                        Rule::rot_axis => {
                            let mut qi = q.into_inner();
                            let ax = qi.next().expect("g").as_str().chars().next().unwrap_or('z');
                            let ang = self.expr(qi.next().expect("g"));
                            orients.push(Orient::Axis(ax, ang, os));
                        }
                        Rule::rot_vec => {
                            let mut qi = q.into_inner();
                            let ax = self.expr(qi.next().expect("g"));
                            let ang = self.expr(qi.next().expect("g"));
                            orients.push(Orient::Vector(ax, ang, os));
                        }
                        _ => {
                            let e = self.expr(q.into_inner().next().expect("g"));
                            orients.push(Orient::Rpy(e, os));
                        }
                    }
                }
                Expr {
                    kind: ExprKind::Pose(Box::new(pos), orients),
                    span,
                }
            }
            _ => {
                // Any other wrapper: descend into its only child.
                let inner = p.into_inner().next().expect("grammar: expression");
                self.expr(inner)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_sketch_parses() {
        let src = include_str!("../../examples/peg_in_hole.dex");
        let s = parse(src, 0).unwrap_or_else(|e| panic!("{:?}", e));
        assert!(s.items.len() > 5);
    }

    #[test]
    fn deep_nesting_is_a_diagnostic() {
        let src = format!("let x = {}1{}", "(".repeat(1000), ")".repeat(1000));
        let e = parse(&src, 0).expect_err("too deep");
        assert_eq!(e[0].code, "dexl::syntax::nesting");
    }

    #[test]
    fn missing_equals_says_what_was_expected() {
        let e = parse("set timestep 1 ms", 0).expect_err("syntax");
        assert_eq!(e[0].code, "dexl::syntax");
        assert!(e[0].message.contains("`=`"), "{}", e[0].message);
    }

    /// Every visible pair of a parse, as (rule name, start, end): the shape the
    /// builder reads. `None` when the text does not parse.
    fn shape<R: pest::RuleType>(
        r: Result<pest::iterators::Pairs<'_, R>, pest::error::Error<R>>,
    ) -> Option<Vec<(String, usize, usize)>> {
        r.ok().map(|pairs| {
            pairs
                .flatten()
                .map(|p| {
                    (
                        format!("{:?}", p.as_rule()),
                        p.as_span().start(),
                        p.as_span().end(),
                    )
                })
                .collect()
        })
    }

    /// The fast grammar and the reference grammar agree on `text`: both reject it,
    /// or both accept it with the same pairs.
    fn agree(text: &str) -> Result<(), String> {
        let blanked = ignorable_mask(text).1;
        let a = shape(FastParser::parse(Rule::file, &blanked));
        let b = shape(DexlParser::parse(grammar::Rule::file, text));
        if a == b {
            Ok(())
        } else {
            Err(format!(
                "grammars disagree on {text:?}: fast {:?}, reference {:?}",
                a.is_some(),
                b.is_some()
            ))
        }
    }

    /// All `.dex` files of the repository's examples, golden scripts and stdlib.
    fn corpus() -> Vec<String> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut out = Vec::new();
        let mut dirs = vec![
            root.join("examples"),
            root.join("tests/scripts"),
            root.join("stdlib"),
        ];
        while let Some(d) = dirs.pop() {
            let Ok(rd) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in rd.flatten() {
                let path = e.path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|x| x == "dex") {
                    if let Ok(t) = std::fs::read_to_string(&path) {
                        out.push(t);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn fast_grammar_agrees_on_the_corpus() {
        let c = corpus();
        assert!(c.len() > 20, "corpus has {} scripts", c.len());
        for t in &c {
            agree(t).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    /// One or more lines for every rule of the grammar, and the odd corners
    /// (keyword prefixes, signs, comments and U+FEFF between tokens).
    const SNIPPETS: &[&str] = &[
        "use hand karlsruhe\nuse backend rapier\nuse shapes sphere",
        "set timestep = 1 ms\nset gravity = (0, 0, -9.81) m/s^2",
        "let a = 1 m*s^-2\nlet b = - - 3 mm + 2 * x / y - -z\nlet c = .5e-3 kg + 1.e2 g + 2E+1 g",
        "let e = at (0, 0, 1) mm rot z 90 deg rpy (0, 0, 10) deg\nlet f = at p rot (0, 0, 1) -30 deg rot x -q",
        "let g = attach\nlet h = (1, 2, 3,) N\nlet i = ((1)) mm\nlet j = (1, 2) / (3, 4) cm^2 * um^-1",
        "object peg = cylinder(radius = 6 mm, height = 60 mm) { mass = 40 g pose = at (0, 0, 1) mm }",
        "fixture block = box(size = (1, 2, 3) mm)\nobject o = sphere(r = 1 GPa * Pa / Hz * rad)",
        "hand h { palm = 1 mm finger f1 { joint q1 revolute axis (0, 0, 1) limits [-90, 90] deg torque <= 1 N*m home = 0 deg link 40 mm tip point } }",
        "hand h { finger f2 { joint q prismatic effort <= 2 N force <= 1 N tip sphere(radius = 10 mm) width = 2 mm } }",
        "grasp peg with karlsruhe { f1: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5 mu_torsion = 0.1 rolls f2: P at point (0, 0, 1) mm normal (0, 0, -1) slips fixed normal_force in [0.1, 2] N normal_force <= 3 N f3: SF at surface() }",
        "forces insertion { fx in [-1, 1] N mz in [0, 2] N*m fy in [0, 1] }",
        "task t(a = 1 mm, b) { FREE_MOVE translate (0, 0, 1) * a in 1 s }\nt(a = 2 mm, b = 3)\nt(1, 2,)\nt()",
        "GUARDED_MOVE to at (0, 0, 0) mm at 10 mm/s profile = trapezoid force internal 2 N load force (0, 0, -1) N moment (0, 0, 0) N*m until contact(a, b) and (fz > 1 N or slip(any)) or timeout 5 s",
        "COMPLIANT_MOVE circle(center = (0, 0, 0) mm, angle = 90 deg) in 2 s stiffness full (1, 2, 3, 4, 5, 6,) damping ratio 0.7",
        "FREE_MOVE path [(0, 0, 0) mm, (1, 1, 1) mm,] in 1 s stiffness angular (1, 1, 1) N*mm/rad damping linear (1, 1, 1) N*s/m angular (1, 1, 1) N*mm*s/rad",
        "FREE_MOVE rotate(axis = (0, 0, 1), angle = 10 deg) at 30 deg/s force min_normal force stable(min_security = 0.3) load moment (0, 0, 1) N*m",
        "FREE_MOVE screw(axis = (0, 0, 1), distance = 1 mm, angle = 1 deg) in 1 s force max_margin force max_margin(method = x) force secure(s = 0.1) force barkat force barkat(k = 1) force optimal over area(w = 1) force optimal over area",
        "GUARDED_MOVE translate x in 1 s until distance(a, b) <= 1 mm or depth(a, b) >= 2 mm or joint(f1.q1) > 1 deg or pose(peg).z < 1 mm or f2.normal > 2 N or fx >= 1 N and mz < 0",
        "repeat 3 { report grasp let k = 1 load peg force (0, 0, -1) N repeat 2 { } }\nreport forces with stable(min_security = 0.3)\nreport forces\nreport pose(peg)\nreport joints",
        "expect final force_closure\nexpect feasible\nexpect prehensile\nexpect pose(peg).z within 50 mm of -200 mm\nexpect final fz <= 3 N",
        "settle(3)\nletx(3)\ntaskfoo(a)\nsetup(1)\nrepeated(2)\nreporter(x)\nFREE_MOVEX(1)\nexpected(1)",
        "let objective = internal_x + atlas * order - android\nlet inside = attach + atx * rotor - rpyx\nobject objectxyz = sphere(r = tox)\nFREE_MOVE translate intox in inx at atx until orx.f > 1 N or andx.f < 1 and timeoutx.normal > 2 N",
        "x // comment\n(1)\n\u{FEFF}let a = 1\r\nlet b=1//c\nlet c = 2 //\n* 3\nlet d = 1 m//x\n/s\nlet e = 1 m\t/\u{FEFF}s // end",
        "let a = 3 inch\nlet b = 1 mm^10\nlet c = 1e999\nlet d = 1 mm ^2\nlet e = 1 m^ 2\nlet f = at rot z 1 deg\nexpectpose(peg).z > 1 mm\nrepeatx (1) {}",
    ];

    /// Every word of the grammar that a name may follow, glued to that name at
    /// `|`: with a space there the line parses, without it neither grammar
    /// accepts it (`letx = 1` is not `let x = 1`).
    const GLUED: &[&str] = &[
        "use|hand karlsruhe",
        "use hand|karlsruhe",
        "set|x = 1",
        "let|x = 1",
        "object|o = sphere(r = 1)",
        "fixture|o = sphere(r = 1)",
        "hand|h { }",
        "hand h { finger|f { } }",
        "hand h { finger f { joint|q revolute } }",
        "hand h { finger f { joint q revolute|axis (0, 0, 1) } }",
        "hand h { finger f { joint q prismatic axis|x } }",
        "hand h { finger f { link|x } }",
        "hand h { finger f { tip|s(r = 1) } }",
        "hand h { finger f { tip point|x = 1 } }",
        "grasp|g { }",
        "grasp g with|h { }",
        "grasp g { c: PF at|surface() }",
        "grasp g { c: PF at point|x normal y }",
        "grasp g { c: PF at point x normal|y }",
        "grasp g { c: PF at surface() fixed|mu = 1 }",
        "grasp g { c: PF at surface() rolls|mu = 1 }",
        "grasp g { normal_force|in [0, 1] N }",
        "forces|a { }",
        "task|t() { }",
        "repeat|x { }",
        "FREE_MOVE translate|x in 1 s",
        "FREE_MOVE to|x in 1 s",
        "FREE_MOVE translate x in|y",
        "FREE_MOVE translate x at|y",
        "FREE_MOVE translate x in 1 s force|min_normal",
        "FREE_MOVE translate x in 1 s force internal|x",
        "FREE_MOVE translate x in 1 s force max_margin|x(1)",
        "FREE_MOVE translate x in 1 s force optimal|over a",
        "FREE_MOVE translate x in 1 s force optimal over|a",
        "FREE_MOVE translate x in 1 s force barkat|x(1)",
        "FREE_MOVE translate x in 1 s force min_normal load|force x",
        "load|p force (0, 0, 1) N",
        "load p force|x",
        "load p moment|x",
        "GUARDED_MOVE translate x in 1 s until|a.b > 1",
        "GUARDED_MOVE translate x in 1 s until a.b > 1 or|c.d > 1",
        "GUARDED_MOVE translate x in 1 s until a.b > 1 and|c.d > 1",
        "GUARDED_MOVE translate x in 1 s until timeout|x",
        "COMPLIANT_MOVE translate x in 1 s stiffness|linear x",
        "COMPLIANT_MOVE translate x in 1 s stiffness linear|x",
        "COMPLIANT_MOVE translate x in 1 s stiffness angular|x",
        "COMPLIANT_MOVE translate x in 1 s stiffness linear x damping|ratio x",
        "COMPLIANT_MOVE translate x in 1 s stiffness linear x damping ratio|x",
        "report|grasp",
        "report grasp|x(1)",
        "report forces|x(1)",
        "report forces with|min_normal",
        "report forces with min_normal|x(1)",
        "report joints|x(1)",
        "expect|feasible",
        "expect final|fz > 1 N",
        "expect fz within|x of y",
        "expect fz within x of|y",
        "let a = at|p rot z 1 deg",
        "let a = at p rot|z 1 deg",
        "let a = at p rpy|q",
    ];

    #[test]
    fn keywords_end_at_a_word_boundary() {
        for g in GLUED {
            let spaced = g.replace('|', " ");
            let glued = g.replace('|', "");
            assert!(
                DexlParser::parse(grammar::Rule::file, &spaced).is_ok(),
                "{spaced:?} parses"
            );
            assert!(
                DexlParser::parse(grammar::Rule::file, &glued).is_err(),
                "{glued:?} is a syntax error"
            );
            for t in [&spaced, &glued] {
                agree(t).unwrap_or_else(|e| panic!("{e}"));
                for ws in ["\t", "\n", " // c\n", "\u{FEFF}", "("] {
                    agree(&t.replace(' ', ws)).unwrap_or_else(|e| panic!("{e}"));
                }
            }
        }
    }

    #[test]
    fn a_glued_keyword_is_named_in_the_help() {
        let e = parse("letx = 1 mm", 0).expect_err("syntax");
        let help = e[0].help.as_deref().unwrap_or("");
        assert!(help.contains("write `let x`"), "{help}");
        // A name that only starts with a keyword is not split in the help.
        let e = parse("objective = 3", 0).expect_err("syntax");
        let help = e[0].help.as_deref().unwrap_or("");
        assert!(!help.contains("write `object ive`"), "{help}");
    }

    #[test]
    fn fast_grammar_agrees_on_snippets_and_their_variants() {
        for (k, s) in SNIPPETS.iter().enumerate() {
            // All but the last (syntax errors on purpose) are valid syntax.
            let parses = DexlParser::parse(grammar::Rule::file, s).is_ok();
            assert_eq!(parses, k + 1 < SNIPPETS.len(), "snippet {k}: {s:?}");
            agree(s).unwrap_or_else(|e| panic!("{e}"));
            for ws in ["\t", "\n", "  ", " // c\n", "\u{FEFF}", "\r\n", "", "//"] {
                agree(&s.replace(' ', ws)).unwrap_or_else(|e| panic!("{e}"));
            }
            // Every prefix, and the text with any one character left out.
            for (i, c) in s.char_indices() {
                agree(&s[..i]).unwrap_or_else(|e| panic!("{e}"));
                agree(&format!("{}{}", &s[..i], &s[i + c.len_utf8()..]))
                    .unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }

    /// Words and symbols of the grammar, near misses of keywords and units,
    /// whitespace, comments and signs.
    const PIECES: &[&str] = &[
        " ",
        "\n",
        "\t",
        "\r",
        "\u{FEFF}",
        "// c\n",
        "//",
        "/",
        "-",
        "+",
        "*",
        "^",
        "(",
        ")",
        "[",
        "]",
        "{",
        "}",
        ",",
        ".",
        "=",
        ":",
        "<",
        "<=",
        ">",
        ">=",
        "0",
        "1.5",
        ".5",
        "2e3",
        "1e",
        "mm",
        "m",
        "ms",
        "mN",
        "s",
        "N",
        "deg",
        "rad",
        "g",
        "kg",
        "cm",
        "um",
        "Hz",
        "GPa",
        "Pa",
        "inch",
        "x",
        "y",
        "z",
        "a",
        "an",
        "and",
        "at",
        "att",
        "in",
        "ins",
        "into",
        "or",
        "of",
        "over",
        "set",
        "settle",
        "let",
        "letx",
        "use",
        "task",
        "taskx",
        "repeat",
        "report",
        "expect",
        "final",
        "load",
        "object",
        "fixture",
        "hand",
        "finger",
        "joint",
        "link",
        "tip",
        "grasp",
        "with",
        "within",
        "forces",
        "force",
        "fx",
        "fz",
        "mz",
        "moment",
        "normal",
        "normal_force",
        "point",
        "surface",
        "P",
        "PF",
        "SF",
        "mu",
        "mu_torsion",
        "rolls",
        "slips",
        "fixed",
        "FREE_MOVE",
        "GUARDED_MOVE",
        "COMPLIANT_MOVE",
        "FREE_MOVEX",
        "translate",
        "rotate",
        "screw",
        "to",
        "circle",
        "path",
        "profile",
        "until",
        "contact",
        "slip",
        "timeout",
        "distance",
        "depth",
        "pose",
        "stiffness",
        "linear",
        "angular",
        "full",
        "damping",
        "ratio",
        "rot",
        "rpy",
        "internal",
        "min_normal",
        "max_margin",
        "stable",
        "secure",
        "optimal",
        "barkat",
        "revolute",
        "prismatic",
        "axis",
        "limits",
        "home",
        "torque",
        "effort",
        "joints",
        "feasible",
        "force_closure",
        "prehensile",
        "peg",
        "f2",
        "_q",
        "step1",
        "shapes",
        "backend",
        "objective",
        "internal_x",
        "atlas",
        "order",
        "android",
        "orx",
        "inx",
        "tox",
        "rotz",
        "rpyx",
        "untilx",
        "forcex",
        "withx",
        "pointy",
        "graspx",
    ];

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 400, .. proptest::prelude::ProptestConfig::default() })]

        #[test]
        fn fast_grammar_agrees_on_token_soup(idx in proptest::collection::vec(0..PIECES.len(), 0..60), sep in 0usize..3) {
            let glue = [" ", "", "\n"][sep];
            let s: Vec<&str> = idx.iter().map(|i| PIECES[*i]).collect();
            agree(&s.join(glue)).map_err(proptest::test_runner::TestCaseError::fail)?;
        }

        #[test]
        fn fast_grammar_agrees_on_mutated_scripts(which in 0usize..1000, cut in 0usize..100_000, len in 0usize..12, ins in proptest::option::of(0..PIECES.len())) {
            let c = corpus();
            let t = &c[which % c.len()];
            let cut = cut % (t.len() + 1);
            let cut = (0..=cut).rev().find(|i| t.is_char_boundary(*i)).unwrap_or(0);
            let end = (cut + len).min(t.len());
            let end = (end..=t.len()).find(|i| t.is_char_boundary(*i)).unwrap_or(t.len());
            let s = format!("{}{}{}", &t[..cut], ins.map(|i| PIECES[i]).unwrap_or(""), &t[end..]);
            agree(&s).map_err(proptest::test_runner::TestCaseError::fail)?;
        }
    }

    #[test]
    fn unknown_unit_after_number() {
        let e = parse("let x = 3 inch", 0).expect_err("unit");
        assert_eq!(e[0].code, "dexl::unit::unknown");
    }
}
