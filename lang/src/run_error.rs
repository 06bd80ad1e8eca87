//! Run errors as diagnostics: renders a [`RunError`] of the interpreter at the
//! statement that failed, against the script and the stdlib files the program used
//! (`Program::files`), with the fixed theme of [`Diagnostics::render`]. Shared by
//! `dexl run` and the golden run tests.

use crate::{Diagnostic, Diagnostics, Program};
use dexl_runtime::interp::RunError;
use std::sync::Arc;

/// The sources a program's spans refer to: the script (`name`, `text`), then the
/// stdlib files it used.
pub fn sources(program: &Program, name: &str, text: &str) -> Vec<(String, Arc<str>)> {
    program
        .files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let body: Arc<str> = if i == 0 {
                Arc::from(text)
            } else {
                let rel = f.trim_start_matches("<stdlib>/").trim_end_matches(".dex");
                let (dir, file) = rel.split_once('/').unwrap_or(("", rel));
                Arc::from(crate::stdlib::file(dir, file).unwrap_or(""))
            };
            (if i == 0 { name.to_string() } else { f.clone() }, body)
        })
        .collect()
}

/// A run error as a rendered diagnostic (unicode, no colour, width 80): its code,
/// message (with the simulated time), a `here` label on its span and its help line.
pub fn render_run_error(program: &Program, name: &str, text: &str, e: &RunError) -> String {
    let msg = e.to_string();
    let d = match e.span {
        Some(span) => Diagnostic::new(e.code, msg, span)
            .label("here")
            .help(e.help.clone()),
        None => Diagnostic::global(e.code, msg).help(e.help.clone()),
    };
    Diagnostics::new(&sources(program, name, text), vec![d]).render()
}
