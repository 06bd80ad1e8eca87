//! dexl-lang: the dexl language front end: grammar, AST, parser, checker, diagnostics, formatter.
//!
//! DESIGN §1: `.dex` source → [`parse`] (pest, `dexl.pest`) → [`ast::Script`] with
//! spans → [`check_source`] (names, dimensions, ranges, move rules of seed 003 §2)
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

pub use crate::program::Program;
pub use diag::{Diagnostic, Diagnostics};

use std::sync::Arc;

/// Parses and checks a script. `name` is the file name shown in diagnostics.
pub fn check_source(name: &str, text: &str) -> Result<Program, Diagnostics> {
    let sources: Vec<(String, Arc<str>)> = vec![(name.to_string(), Arc::from(text))];
    let script = match parse::parse(text, 0) {
        Ok(s) => s,
        Err(e) => return Err(Diagnostics::new(&sources, e)),
    };
    let (program, diags, sources) = check::check_script(sources, &script);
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
    let sources: Vec<(String, Arc<str>)> = vec![("<input>".to_string(), Arc::from(text))];
    match parse::parse(text, 0) {
        Ok(_) => Ok(fmt::format(text)),
        Err(e) => Err(Diagnostics::new(&sources, e)),
    }
}

/// Renders diagnostics with the fixed theme (unicode, no colour, width 80).
pub fn render(d: &Diagnostics) -> String {
    d.render()
}
