//! dexl-lang: the dexl language front end: grammar, AST, parser, checker, diagnostics, formatter.
//!
//! docs/design.md §1: `.dex` source → [`parse`] (pest, `dexl.pest`) → [`ast::Script`] with
//! spans → [`check_source`] (names, dimensions, ranges, move rules of the Karlsruhe paper §2)
//! → [`crate::program::Program`] in SI units. Errors are [`Diagnostics`]
//! with stable codes ([`diag::CODES`]), rendered by miette.
#![warn(missing_docs)]

pub mod ast;
mod check;
pub mod diag;
pub mod fmt;
pub mod parse;
pub mod program;
pub mod run_error;
pub mod stdlib;
pub mod units;
pub mod vocab;

pub use crate::program::Program;
pub use diag::{Diagnostic, Diagnostics};

use std::sync::Arc;

/// Parses and checks a script. `name` is the file name shown in diagnostics.
pub fn check_source(name: &str, text: &str) -> Result<Program, Diagnostics> {
    let sources: Vec<(String, Arc<str>)> = vec![(name.to_string(), Arc::from(text))];
    let tree = match parse::parse_short(text, 0) {
        Ok(t) => t,
        Err(e) => return Err(Diagnostics::new(&sources, e)),
    };
    let input = check::Input::from(tree.as_ref());
    let (program, diags, sources) = check::check_fragments(sources, &[input]);
    if diags.is_empty() {
        Ok(program)
    } else {
        Err(Diagnostics::new(&sources, diags))
    }
}

/// Like [`check_source`] for raw bytes: invalid UTF-8 is a `dexl::syntax::encoding` diagnostic.
pub fn check_bytes(name: &str, bytes: &[u8]) -> Result<Program, Diagnostics> {
    match std::str::from_utf8(bytes) {
        Ok(t) => check_source(name, t),
        Err(e) => Err(encoding_error(name, bytes, e)),
    }
}

fn encoding_error(name: &str, bytes: &[u8], e: std::str::Utf8Error) -> Diagnostics {
    let at = e.valid_up_to();
    let line = bytes[..at].iter().filter(|b| **b == b'\n').count() + 1;
    let d = Diagnostic::global(
        "dexl::syntax::encoding",
        format!("{name} is not valid UTF-8 (byte {at}, line {line})"),
    )
    .help("save the file as UTF-8");
    Diagnostics::new(&[], vec![d])
}

/// Formats a script (see [`fmt`]); fails with the syntax diagnostics when it does not parse.
pub fn format_source(text: &str) -> Result<String, Diagnostics> {
    format_source_named("<input>", text)
}

/// [`format_source`] of the file `name`: its diagnostics name the file.
pub fn format_source_named(name: &str, text: &str) -> Result<String, Diagnostics> {
    let sources: Vec<(String, Arc<str>)> = vec![(name.to_string(), Arc::from(text))];
    match parse::parse(text, 0) {
        Ok(_) => Ok(fmt::format(text)),
        Err(e) => Err(Diagnostics::new(&sources, e)),
    }
}

/// Renders diagnostics with the fixed theme (unicode, no colour, width 80).
pub fn render(d: &Diagnostics) -> String {
    d.render()
}

/// A script checked fragment by fragment, as a session reads it: every fragment
/// (a statement or a block typed at a prompt, or a whole file) is a source file of
/// its own, checked in the context of every fragment accepted before it, so its
/// diagnostics point into it. A fragment that does not check is not accepted.
#[derive(Debug, Clone, Default)]
pub struct Fragments {
    sources: Vec<(String, Arc<str>)>,
    /// Each fragment's tree; `None` for a long one, parsed again batch by batch
    /// whenever it is checked (see [`parse::parse_short`]).
    scripts: Vec<Option<ast::Script>>,
}

impl Fragments {
    /// No fragments yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Checks `text` (shown as `name` in diagnostics) after the accepted fragments.
    /// On success the fragment is accepted and the program of all of them returned;
    /// its statements follow theirs, its definitions theirs.
    pub fn check(&mut self, name: &str, text: &str) -> Result<Program, Diagnostics> {
        let file = self.scripts.len() as u32;
        let mut sources = self.sources.clone();
        sources.push((name.to_string(), Arc::from(text)));
        let tree = match parse::parse_short(text, file) {
            Ok(t) => t,
            Err(e) => return Err(Diagnostics::new(&sources, e)),
        };
        self.scripts.push(tree);
        let inputs: Vec<check::Input<'_>> = self
            .scripts
            .iter()
            .map(|t| check::Input::from(t.as_ref()))
            .collect();
        let (program, diags, all) = check::check_fragments(sources.clone(), &inputs);
        if diags.is_empty() {
            self.sources = sources;
            Ok(program)
        } else {
            self.scripts.pop();
            Err(Diagnostics::new(&all, diags))
        }
    }

    /// The text of the last accepted fragment (shared, not copied).
    pub fn last_text(&self) -> Option<Arc<str>> {
        self.sources.last().map(|(_, t)| Arc::clone(t))
    }

    /// The sources the spans of `program` (a program these fragments checked)
    /// refer to: the fragments, then the stdlib files it used.
    pub fn sources(&self, program: &Program) -> Vec<(String, Arc<str>)> {
        program
            .files
            .iter()
            .enumerate()
            .map(|(i, f)| match self.sources.get(i) {
                Some(s) => s.clone(),
                None => (f.clone(), run_error::stdlib_text(f)),
            })
            .collect()
    }
}
