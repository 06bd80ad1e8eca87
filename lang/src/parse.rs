//! Parser: source text → [`ast::Script`] with spans, via the pest grammar `dexl.pest`.
//!
//! Syntax errors become `dexl::syntax` diagnostics that say in words what was
//! expected. Before pest runs, the bracket nesting is bounded
//! ([`MAX_NESTING`]) so that deeply nested input gives a diagnostic instead of a
//! stack overflow; the grammar has no other unbounded recursion.
//!
//! Two grammars, one language (docs/design.md §7: parse + check of 10 000 lines ≤ 50 ms):
//! the AST is built from `dexl_fast.pest`, run on the text with whitespace and
//! comments blanked to spaces (`ignorable_mask`); when it fails, the script is
//! parsed again with the reference grammar `dexl.pest`, whose rules and tokens
//! word the error. The `fast_grammar_*` tests check that the two agree.

use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::Span;
use crate::units::{lookup_unit, UnitOp, UNITS};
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
    let mut stream = Stream::new(text, file).map_err(|d| vec![*d])?;
    let mut items = Vec::with_capacity(stream.cuts.len() + 1);
    while let Some(batch) = stream.next_batch() {
        match batch {
            Some(mut b) => items.append(&mut b),
            // A cut inside an item, or a syntax error: one batch for the whole text.
            None => return parse_whole(text, file),
        }
    }
    stream.finish(items)
}

/// The tree of `text` when it is at most one batch of the parser long; `None`
/// for a longer text, which the checker parses batch by batch as it checks it
/// (`check::Input::Text`), so that its whole tree is never held.
pub(crate) fn parse_short(text: &str, file: u32) -> Result<Option<Script>, Vec<Diagnostic>> {
    if text.len() > BATCH_BYTES {
        return Ok(None);
    }
    parse(text, file).map(Some)
}

/// [`parse`] in one batch: the script's items, or every syntax error, item by
/// item (see `recover`).
pub(crate) fn parse_whole(text: &str, file: u32) -> Result<Script, Vec<Diagnostic>> {
    let mut stream = Stream::new(text, file).map_err(|d| vec![*d])?;
    stream.batch = usize::MAX;
    match stream.next_batch().flatten() {
        None => Err(recover::collect(text, file)),
        Some(items) => stream.finish(items),
    }
}

/// Bytes of source parsed by one call of the fast grammar at least (the last
/// batch may be shorter): pest keeps two tokens per pair of the text it parses,
/// about sixty bytes per byte of source, so the text is parsed in batches of
/// whole items and each batch is built into the AST before the next is parsed.
pub(crate) const BATCH_BYTES: usize = 1 << 16;

/// A script's items, built batch by batch, so that a caller (the checker, for
/// a long script) can consume each batch and drop its tree before the next is
/// parsed. A batch ends before an item that starts a line at bracket depth 0
/// once it holds [`BATCH_BYTES`] (see [`item_starts`]). A batch that parses is
/// a sequence of whole items (`file = item*`), so the batches' items are those
/// of a single parse of the whole text; `batched_parse_agrees` checks it on
/// every script of the suite with a cut before every item. A batch that does
/// not parse (a cut inside an item: `use` / `hand` / `karlsruhe` on three
/// lines, a move's `load force` clause on a line of its own; or a syntax
/// error) ends the stream: the caller parses the whole text in one.
pub(crate) struct Stream<'t> {
    text: &'t str,
    /// `text` with whitespace and comments blanked (see [`ignorable_mask`]).
    blanked: String,
    /// The ignorable mask of `text`; installed in [`IGNORABLE`] only while a
    /// batch is built (the checker parses stdlib files between batches).
    mask: Vec<bool>,
    file: u32,
    /// Where a batch may end, and whether a `task` begins there.
    cuts: Vec<(usize, bool)>,
    /// The next cut to consider.
    next_cut: usize,
    /// Where the next batch begins; `None` once the text is consumed.
    from: Option<usize>,
    /// Bytes a batch holds at least.
    batch: usize,
    /// The builder's errors so far (a tree with errors is still built).
    errors: Vec<Diagnostic>,
}

impl<'t> Stream<'t> {
    /// The stream of `text`'s items, or the nesting error (checked before pest runs).
    pub(crate) fn new(text: &'t str, file: u32) -> Result<Self, Box<Diagnostic>> {
        if let Some(d) = check_nesting(text, file) {
            return Err(Box::new(d));
        }
        // The fast grammar reads the text with whitespace and comments blanked;
        // the builder reads span text from `text` itself.
        let (mask, blanked) = ignorable_mask(text);
        let cuts = item_starts(text, &blanked).collect();
        Ok(Self {
            text,
            blanked,
            mask,
            file,
            cuts,
            next_cut: 0,
            from: Some(0),
            batch: BATCH_BYTES,
            errors: Vec::new(),
        })
    }

    /// The items of `text[from..to]`, or `None` if that slice does not parse.
    fn build(&mut self, from: usize, to: usize) -> Option<Vec<Item>> {
        let pairs = FastParser::parse(Rule::file, &self.blanked[from..to]).ok()?;
        BASE.with(|b| b.set(from));
        IGNORABLE.with(|m| std::mem::swap(&mut *m.borrow_mut(), &mut self.mask));
        let mut b = Builder {
            file: self.file,
            text: &self.text[from..to],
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
        self.errors.append(&mut b.errors);
        IGNORABLE.with(|m| std::mem::swap(&mut *m.borrow_mut(), &mut self.mask));
        BASE.with(|b| b.set(0));
        Some(items)
    }

    /// Every `task` item, each parsed alone (a task may be called before it is
    /// defined, so a checker registers them before the first batch); `None` if
    /// one does not parse alone (the caller then parses the whole text).
    pub(crate) fn tasks(&mut self) -> Option<Vec<Item>> {
        let mut out = Vec::new();
        for k in 0..self.cuts.len() {
            let (at, task) = self.cuts[k];
            if !task {
                continue;
            }
            let to = self.cuts.get(k + 1).map_or(self.text.len(), |c| c.0);
            let mut items = self.build(at, to)?;
            match (items.pop(), items.is_empty()) {
                (Some(t @ Item::Task(_)), true) => out.push(t),
                _ => return None,
            }
        }
        Some(out)
    }

    /// The next batch: `None` at the end, `Some(None)` if it does not parse.
    pub(crate) fn next_batch(&mut self) -> Option<Option<Vec<Item>>> {
        let from = self.from?;
        while self
            .cuts
            .get(self.next_cut)
            .is_some_and(|&(c, _)| c <= from || c - from < self.batch)
        {
            self.next_cut += 1;
        }
        let to = self
            .cuts
            .get(self.next_cut)
            .map_or(self.text.len(), |c| c.0);
        self.from = (to < self.text.len()).then_some(to);
        let items = self.build(from, to);
        if items.is_none() {
            self.from = None;
        }
        Some(items)
    }

    /// Whether the builder has reported errors so far.
    pub(crate) fn has_errors(&self) -> bool {
        !self.errors.is_empty()
    }

    /// The builder's errors (empty for a script without them).
    pub(crate) fn into_errors(self) -> Vec<Diagnostic> {
        self.errors
    }

    /// The script of `items` (every batch's), or the builder's errors.
    fn finish(self, items: Vec<Item>) -> Result<Script, Vec<Diagnostic>> {
        match self.into_errors() {
            e if e.is_empty() => Ok(Script { items }),
            e => Err(e),
        }
    }
}

/// Offsets where a line's first word begins an item or a statement
/// (`recover::ITEM_WORDS`, `recover::STMT_WORDS`) at bracket depth 0, each with
/// whether the word is `task`: the places a batch may end. A wrong guess (a
/// keyword at the start of a line inside an item) only makes a batch fail to
/// parse (see [`Stream`]).
fn item_starts<'a>(text: &'a str, blanked: &'a str) -> impl Iterator<Item = (usize, bool)> + 'a {
    let t = text.as_bytes();
    let b = blanked.as_bytes();
    let mut depth = 0i64;
    let mut i = 0;
    let mut line_start = true;
    std::iter::from_fn(move || {
        while i < b.len() {
            let at = i;
            let c = b[i];
            i += 1;
            if t[at] == b'\n' {
                line_start = true;
                continue;
            }
            if c == b' ' {
                continue;
            }
            let first = std::mem::take(&mut line_start);
            match c {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => depth -= 1,
                _ if first && depth == 0 && c.is_ascii_alphabetic() => {
                    let end = b[at..]
                        .iter()
                        .position(|x| !(x.is_ascii_alphanumeric() || *x == b'_'))
                        .map_or(b.len(), |k| at + k);
                    let word = &blanked[at..end];
                    i = end;
                    let starts = recover::ITEM_WORDS.contains(&word)
                        || (recover::STMT_WORDS.contains(&word)
                            && (word != "with" || recover::with_backend(&blanked[at..])));
                    if starts {
                        return Some((at, word == "task"));
                    }
                }
                _ => {}
            }
        }
        None
    })
}

/// The syntax error of the whole text, worded by the reference grammar (same
/// language as the fast one, see `fast`).
fn whole_file_error(text: &str, file: u32) -> Diagnostic {
    match DexlParser::parse(grammar::Rule::file, text) {
        Err(e) => syntax_error(text, file, e, (text, 0, text.len())),
        Ok(_) => Diagnostic::new(
            "dexl::syntax",
            "the parser's two grammars disagree on this script (a bug)",
            Span {
                file,
                start: 0,
                end: 0,
            },
        ),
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

// The parts of the parser: syntax errors in words, the AST builder for items and
// statements, and for expressions and units.
mod build;
mod build_expr;
mod recover;
mod syntax_error;
use syntax_error::syntax_error;

struct Builder<'t> {
    file: u32,
    /// The source text of the batch being built (the pairs' input is its
    /// blanked copy; their positions are relative to it, at [`BASE`] in the script).
    text: &'t str,
    errors: Vec<Diagnostic>,
}

thread_local! {
    /// Per byte of the text being built: whitespace or inside a `//` comment.
    static IGNORABLE: std::cell::RefCell<Vec<bool>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Offset in the script of the batch being built (see [`build_batched`]).
    static BASE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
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
    let base = BASE.with(|b| b.get());
    let start = base + s.start();
    let mut end = base + s.end();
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
    let base = BASE.with(|b| b.get());
    IGNORABLE.with(|m| {
        let m = m.borrow();
        for (i, b) in bytes.iter().enumerate() {
            if m.get(base + from + i).copied().unwrap_or(false) {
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

#[cfg(test)]
mod tests;
