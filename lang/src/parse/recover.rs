//! Syntax error recovery: every syntax error of a script, not only the first.
//!
//! pest stops at the first failure, so the script is cut into items first and
//! each item is parsed on its own (an item starts at a line whose first word
//! begins an item or a statement, at brace and bracket depth 0). A line that
//! begins an item (`object`, `grasp`, `task`, …) while a `{` is still open ends
//! that block: the brace is reported as "unclosed `{`" and the item is parsed
//! as if it were closed. Inside an item, after each error the statement (or
//! field, or contact line, with its continuation lines) at fault is blanked to
//! spaces (offsets do not move) and the item is parsed again; a statement that
//! opens a block is blanked with its block. When the error sits at the first
//! word of a statement, the statement before it is blanked first (it is
//! usually the one left incomplete: `let x =` before `let y = 2`). Errors
//! that blanking would only repeat are not reported twice. At last the script
//! with every faulty part blanked is parsed and built once, so that the errors
//! the builder finds (numbers too large, …) in the rest are reported too.

use super::fast::{FastParser, Rule};
use super::grammar::{self, DexlParser};
use super::{ignorable_mask, Builder, Diagnostic, Span, IGNORABLE};
use pest::Parser as _;

/// Errors reported per item at most (each one reparses the item).
const MAX_PER_ITEM: usize = 50;

/// Words that begin an item and nothing else: at the start of a line they end
/// any block still open.
pub(super) const ITEM_WORDS: &[&str] = &[
    "use", "set", "object", "fixture", "hand", "grasp", "forces", "task",
];
/// Words that begin a statement (top level or in a task or repeat block).
pub(super) const STMT_WORDS: &[&str] = &[
    "let",
    "FREE_MOVE",
    "GUARDED_MOVE",
    "COMPLIANT_MOVE",
    "repeat",
    "report",
    "expect",
    "load",
    "with",
];
/// Words that continue the statement of the line before (move clauses,
/// joint options, contact options, pose parts, conditions).
const CONT_WORDS: &[&str] = &[
    "in",
    "at",
    "until",
    "force",
    "profile",
    "stiffness",
    "damping",
    "or",
    "and",
    "rot",
    "rpy",
    "normal",
    "point",
    "mu",
    "mu_torsion",
    "limits",
    "home",
    "torque",
    "effort",
    "axis",
    "with",
    "timeout",
    "linear",
    "angular",
    "ratio",
    "moment",
    "rolls",
    "slips",
    "fixed",
];

/// Words after which a line cannot end: the next line continues it.
const OPEN_WORDS: &[&str] = &[
    "until",
    "or",
    "and",
    "in",
    "at",
    "with",
    "of",
    "within",
    "force",
    "load",
    "moment",
    "stiffness",
    "damping",
    "linear",
    "angular",
    "ratio",
    "internal",
    "translate",
    "to",
    "rot",
    "rpy",
    "axis",
    "normal",
    "timeout",
    "over",
    "optimal",
    "profile",
    "limits",
    "tip",
    "link",
    "joint",
    "repeat",
    "let",
    "use",
    "set",
    "hand",
    "object",
    "fixture",
    "task",
    "report",
    "expect",
    "normal_force",
    "finger",
];

/// One line of the script: where its first significant byte is and its first word.
struct Line<'t> {
    start: usize,
    /// First byte that is not whitespace or comment (None: a blank line).
    first: Option<usize>,
    word: &'t str,
    /// The line before (the last one with something on it) cannot end there.
    after_open: bool,
}

/// Whether `rest` (from a line's first word `with`) begins a `with backend`
/// block rather than continuing a report (`with barkat`).
pub(super) fn with_backend(rest: &str) -> bool {
    rest.strip_prefix("with").is_some_and(|r| {
        r.trim_start()
            .strip_prefix("backend")
            .is_some_and(|b| !b.starts_with(|c: char| c.is_alphanumeric() || c == '_'))
    })
}

impl Line<'_> {
    /// Whether the line begins a statement, field, contact or block end (not a
    /// continuation of the line before).
    fn starts_unit(&self, text: &str) -> bool {
        let Some(f) = self.first else { return false };
        if self.after_open {
            return false;
        }
        let b = text.as_bytes()[f];
        if b == b'}' {
            return true;
        }
        if !(b.is_ascii_alphabetic() || b == b'_') {
            return false;
        }
        if self.word == "load" {
            // `load force …` continues a force clause; `load peg force …` is a statement.
            let rest = text[f + 4..].trim_start();
            return !(rest.starts_with("force") || rest.starts_with("moment"));
        }
        if self.word == "with" {
            // `with backend …` is a block; `with barkat` continues a report.
            return with_backend(&text[f..]);
        }
        !CONT_WORDS.contains(&self.word)
    }
}

fn lines<'t>(text: &'t str, mask: &[bool]) -> Vec<Line<'t>> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut open = false;
    for l in text.split_inclusive('\n') {
        let end = start + l.len();
        let first = (start..end).find(|&i| !mask[i]);
        let word = first.map_or("", |f| {
            let w = &text[f..end];
            let n = w
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(w.len());
            &w[..n]
        });
        out.push(Line {
            start,
            first,
            word,
            after_open: open && first.is_some(),
        });
        if let Some(last) = (start..end).rev().find(|&i| !mask[i]) {
            let b = text.as_bytes()[last];
            open = if b.is_ascii_alphanumeric() || b == b'_' {
                let head = &text[start..=last];
                // After the last character that is not part of a word (it may
                // be several bytes long: `§3`).
                let k = head
                    .char_indices()
                    .rev()
                    .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
                    .map_or(0, |(k, c)| k + c.len_utf8());
                OPEN_WORDS.contains(&&head[k..])
            } else {
                b"=,+-*/(:<>[".contains(&b)
            };
        }
        start = end;
    }
    out
}

/// An item to parse on its own: bytes `start..end` of the script, closed by
/// `closers` braces it left open.
struct Chunk {
    start: usize,
    end: usize,
    closers: usize,
}

fn unclosed(file: u32, at: usize, ended_by: Option<(usize, &str)>) -> Diagnostic {
    let d = Diagnostic::new(
        "dexl::syntax",
        "unclosed `{`",
        Span {
            file,
            start: at,
            end: at + 1,
        },
    )
    .label("unclosed `{` opened here");
    match ended_by {
        Some((p, w)) => d
            .note(
                Span {
                    file,
                    start: p,
                    end: p + w.len(),
                },
                format!("`{w}` begins a new item here"),
            )
            .help("add `}` to close the block before this item"),
        None => d.help("add `}` to close the block before the end of the file"),
    }
}

/// Cuts the script into items and reports the braces left open.
fn chunks(text: &str, file: u32, lines: &[Line<'_>], errors: &mut Vec<Diagnostic>) -> Vec<Chunk> {
    let mask = IGNORABLE.with(|m| m.borrow().clone());
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    // Open braces: position and whether the block holds statements (task, repeat).
    let mut stack: Vec<(usize, bool)> = Vec::new();
    let mut parens = 0usize;
    let mut start: Option<usize> = None;
    let mut unit_word = "";
    for (li, line) in lines.iter().enumerate() {
        let Some(f) = line.first else { continue };
        let w = line.word;
        let item = ITEM_WORDS.contains(&w);
        let stmt = STMT_WORDS.contains(&w) && line.starts_unit(text);
        let open_ended = (item && !stack.is_empty())
            || (stmt && stack.last().is_some_and(|(_, holds_stmts)| !holds_stmts));
        let mut closers = 0;
        if open_ended {
            for (b, _) in &stack {
                errors.push(unclosed(file, *b, Some((f, w))));
            }
            closers = stack.len();
            stack.clear();
        }
        if item || stmt {
            parens = 0;
        }
        let begins = stack.is_empty()
            && parens == 0
            && (item || stmt || (line.starts_unit(text) && bytes[f] != b'}'));
        if begins {
            if let Some(s) = start {
                out.push(Chunk {
                    start: s,
                    end: line.start,
                    closers,
                });
            }
            start = Some(line.start);
        }
        if line.starts_unit(text) {
            unit_word = w;
        }
        let end = lines.get(li + 1).map_or(text.len(), |l| l.start);
        for i in f..end {
            if mask[i] {
                continue;
            }
            match bytes[i] {
                b'{' => stack.push((i, matches!(unit_word, "task" | "repeat" | "with"))),
                b'}' => {
                    stack.pop();
                }
                b'(' | b'[' => parens += 1,
                b')' | b']' => parens = parens.saturating_sub(1),
                _ => {}
            }
        }
    }
    for (b, _) in &stack {
        errors.push(unclosed(file, *b, None));
    }
    if let Some(s) = start {
        out.push(Chunk {
            start: s,
            end: text.len(),
            closers: stack.len(),
        });
    }
    out
}

/// Every syntax error of `text` (which does not parse), in source order.
pub(super) fn collect(text: &str, file: u32) -> Vec<Diagnostic> {
    let (mask, _) = ignorable_mask(text);
    IGNORABLE.with(|m| *m.borrow_mut() = mask.clone());
    let lines = lines(text, &mask);
    let mut errors = Vec::new();
    let chunks = chunks(text, file, &lines, &mut errors);
    let mut work = text.as_bytes().to_vec();
    for c in &chunks {
        recover_chunk(text, file, &lines, &mask, &mut work, c, &mut errors);
    }
    // An item left open is not built (its end is a guess).
    for c in chunks.iter().filter(|c| c.closers > 0) {
        blank(&mut work, &mask, c.start, c.end);
    }
    if errors.is_empty() {
        // Nothing found item by item: the grammar's own error for the whole text.
        errors.push(super::whole_file_error(text, file));
    } else if let Ok(rest) = String::from_utf8(work) {
        // The rest, built once: the builder's own errors (too large numbers, …).
        let (m2, blanked) = ignorable_mask(&rest);
        if let Ok(pairs) = FastParser::parse(Rule::file, &blanked) {
            IGNORABLE.with(|m| *m.borrow_mut() = m2);
            let mut b = Builder {
                file,
                text: &rest,
                errors: Vec::new(),
            };
            for pair in pairs.filter(|p| p.as_rule() == Rule::file) {
                for p in pair.into_inner().filter(|p| p.as_rule() != Rule::EOI) {
                    b.item(p);
                }
            }
            errors.append(&mut b.errors);
        }
    }
    IGNORABLE.with(|m| m.borrow_mut().clear());
    errors.sort_by_key(|d| d.span.map_or(0, |s| s.start));
    errors
}

/// Blanks `work[from..to]` (newlines stay; comments and whitespace are blank
/// to the grammar already).
fn blank(work: &mut [u8], mask: &[bool], from: usize, to: usize) {
    for i in from..to.min(work.len()) {
        if work[i] != b'\n' && !mask[i] {
            work[i] = b' ';
        }
    }
}

/// The unit (a statement, field or contact with its continuation lines) that
/// line `li` belongs to: its line range `[first, last]`.
fn unit_of(lines: &[Line<'_>], text: &str, li: usize, lo: usize) -> (usize, usize) {
    let mut a = li;
    while a > lo && !lines[a].starts_unit(text) {
        a -= 1;
    }
    let mut b = li;
    while b + 1 < lines.len() && (lines[b + 1].first.is_none() || !lines[b + 1].starts_unit(text)) {
        b += 1;
    }
    (a, b)
}

/// Blanks the unit of lines `[a, b]` (ending at byte `limit` at most): its
/// `}` that close earlier blocks stay; a block it opens is blanked to its `}`.
/// Returns the byte after the blanked part.
fn blank_unit(
    work: &mut [u8],
    mask: &[bool],
    lines: &[Line<'_>],
    (a, b): (usize, usize),
    limit: usize,
) -> usize {
    let from = lines[a].start;
    let to = lines.get(b + 1).map_or(work.len(), |l| l.start).min(limit);
    let mut depth = 0usize;
    let mut i = from;
    while i < limit.min(work.len()) && (i < to || depth > 0) {
        if !mask[i] {
            match work[i] {
                b'{' => depth += 1,
                b'}' if depth == 0 => {
                    i += 1;
                    continue;
                }
                b'}' => depth -= 1,
                _ => {}
            }
            if work[i] != b'\n' {
                work[i] = b' ';
            }
        }
        i += 1;
    }
    // The rest of the last line too (a block closed mid-line).
    while i > to && i < limit.min(work.len()) && work[i] != b'\n' {
        if !mask[i] && work[i] != b'}' {
            work[i] = b' ';
        }
        i += 1;
    }
    i
}

/// One way to get past an error: the bytes it blanked and the position the
/// next error must reach for it to count.
struct Attempt {
    saved: Vec<u8>,
    threshold: usize,
    rest: Vec<(usize, usize)>,
    err_at: usize,
}

#[allow(clippy::too_many_arguments)]
fn recover_chunk(
    text: &str,
    file: u32,
    lines: &[Line<'_>],
    mask: &[bool],
    work: &mut [u8],
    c: &Chunk,
    errors: &mut Vec<Diagnostic>,
) {
    let line_of = |p: usize| lines.partition_point(|l| l.start <= p).saturating_sub(1);
    let lo = line_of(c.start);
    let mut pending: Option<Attempt> = None;
    let mut reported = 0;
    loop {
        let body = String::from_utf8_lossy(&work[c.start..c.end]).into_owned();
        let chunk = format!("{body}{}", "}".repeat(c.closers));
        let (_, blanked) = ignorable_mask(&chunk);
        if FastParser::parse(Rule::file, &blanked).is_ok() {
            return;
        }
        let e = match DexlParser::parse(grammar::Rule::file, &chunk) {
            Ok(_) => return, // the two grammars disagree; the whole-file parse words it
            Err(e) => e,
        };
        let rel = match e.location {
            pest::error::InputLocation::Pos(p) => p,
            pest::error::InputLocation::Span((s, _)) => s,
        };
        let p = c.start + rel.min(body.len());
        if let Some(att) = &mut pending {
            if p < att.threshold {
                // No progress: undo and try the next way past the error.
                work[c.start..c.end].copy_from_slice(&att.saved);
                let Some((a, b)) = att.rest.pop() else { return };
                let err_at = att.err_at;
                att.threshold = blank_unit(work, mask, lines, (a, b), c.end).max(err_at + 1);
                continue;
            }
        }
        if reported == MAX_PER_ITEM {
            let d = Diagnostic::new(
                "dexl::syntax",
                format!("more syntax errors in this item are not reported ({MAX_PER_ITEM} are)"),
                Span {
                    file,
                    start: p,
                    end: p,
                },
            )
            .label("not parsed past here")
            .help("fix the errors above and check again");
            errors.push(d);
            return;
        }
        let text_now = String::from_utf8_lossy(work).into_owned();
        errors.push(super::syntax_error(
            &chunk,
            file,
            e,
            (&text_now, c.start, body.len()),
        ));
        reported += 1;
        // Ways past: the unit of the error; first the unit before it when the
        // error is at a unit's first word (or at the end of the item).
        let li = line_of(p);
        let at_unit_start = p >= c.end
            || lines
                .get(li)
                .is_some_and(|l| l.first == Some(p) && l.starts_unit(text));
        let mut ways: Vec<(usize, usize)> = Vec::new();
        if p < c.end {
            ways.push(unit_of(lines, text, li, lo));
        }
        if at_unit_start {
            // The unit of the last line with something on it before p.
            let top = li.min(lines.len() - 1);
            if let Some(k) = (lo..=top)
                .rev()
                .find(|&k| lines[k].first.is_some_and(|f| f < p))
            {
                let u = unit_of(lines, text, k, lo);
                ways.push((u.0, u.1.min(k)));
            }
        }
        let Some((a, b)) = ways.pop() else { return };
        let saved = work[c.start..c.end].to_vec();
        let end = blank_unit(work, mask, lines, (a, b), c.end);
        pending = Some(Attempt {
            saved,
            threshold: end.max(p + 1),
            rest: ways,
            err_at: p,
        });
    }
}
