//! Syntax errors in words: what the reference grammar `dexl.pest` expected,
//! the token found, and a help line (a misspelt or glued keyword, a keyword used
//! as a name, an unknown unit).

use super::grammar::{self, DexlParser};
use super::{did_you_mean, lookup_unit, Diagnostic, Span, UNITS};
use pest::Parser as _;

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

/// The diagnostic of pest's error `e` on `chunk`, an item of the script that
/// starts at byte `base` of `full` (the script with the faulty parts before it
/// blanked) and has `body_len` bytes there (the chunk may add closing braces).
pub(super) fn syntax_error(
    chunk: &str,
    file: u32,
    e: pest::error::Error<grammar::Rule>,
    (full, base, body_len): (&str, usize, usize),
) -> Diagnostic {
    let rel = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let rel = rel.min(body_len);
    let pos = base + rel;
    let text = full;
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
    if let Err(e2) = DexlParser::parse(grammar::Rule::file, chunk) {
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
        if start < base || start + w.len() > base + body_len {
            continue; // a word of another item
        }
        if let Some(h) = glued_keyword(&chunk[..body_len], start - base, w) {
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
