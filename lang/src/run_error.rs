//! Run errors: every failure of a run is a value with a stable code
//! (`dexl::run::…`, `dexl::grasp::…`, `dexl::contact::…`, listed in
//! [`crate::diag::RUN_CODES`]), a message that names the finger and says by how
//! much, a help line, and the span of the statement at fault; rendered here as a
//! diagnostic at that statement, against the script and the stdlib files the
//! program used (`Program::files`), with the fixed theme of [`Diagnostics::render`].
//! The runtime produces them; `dexl run` and the golden run tests render them.

use crate::program::Span;
use crate::{Diagnostic, Diagnostics, Program};
use std::fmt;
use std::sync::Arc;

/// A failure while running a program.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError {
    /// Stable code, e.g. `dexl::grasp::cone`.
    pub code: &'static str,
    /// What went wrong, with the finger and the amount.
    pub message: String,
    /// How to fix it.
    pub help: String,
    /// The statement (or condition) at fault.
    pub span: Option<Span>,
    /// Simulated time at which it happened (s).
    pub t: Option<f64>,
}

impl RunError {
    /// A new error without a span.
    pub fn new(code: &'static str, message: impl Into<String>, help: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            help: help.into(),
            span: None,
            t: None,
        }
    }

    /// Attaches the span of the statement at fault (keeps an existing one).
    pub fn at(mut self, span: Span) -> Self {
        self.span.get_or_insert(span);
        self
    }

    /// Attaches the simulated time (keeps an existing one).
    pub fn when(mut self, t: f64) -> Self {
        self.t.get_or_insert(t);
        self
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.t {
            Some(t) => write!(f, "{} (at t = {:.3} s)", self.message, t),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for RunError {}

/// The text of a stdlib file named as in `Program::files` (`<stdlib>/hands/karlsruhe.dex`).
pub(crate) fn stdlib_text(file: &str) -> Arc<str> {
    let rel = file
        .trim_start_matches("<stdlib>/")
        .trim_end_matches(".dex");
    let (dir, name) = rel.split_once('/').unwrap_or(("", rel));
    Arc::from(crate::stdlib::file(dir, name).unwrap_or(""))
}

/// The sources a program's spans refer to: the script (`name`, `text`), then the
/// stdlib files it used.
pub fn sources(program: &Program, name: &str, text: &str) -> Vec<(String, Arc<str>)> {
    program
        .files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if i == 0 {
                (name.to_string(), Arc::from(text))
            } else {
                (f.clone(), stdlib_text(f))
            }
        })
        .collect()
}

/// A run error as a rendered diagnostic (unicode, no colour, width 80): its code,
/// message (with the simulated time), a `here` label on its span and its help line.
pub fn render_run_error(program: &Program, name: &str, text: &str, e: &RunError) -> String {
    render(&sources(program, name, text), e)
}

/// [`render_run_error`] against the given sources (e.g. [`crate::Fragments::sources`]).
pub fn render(sources: &[(String, Arc<str>)], e: &RunError) -> String {
    diagnostics(sources, e).render()
}

/// A run error as a diagnostic against the given sources (rendered by
/// [`render`], or as JSON with line:column spans by [`Diagnostics::to_json`]).
pub fn diagnostics(sources: &[(String, Arc<str>)], e: &RunError) -> Diagnostics {
    let msg = e.to_string();
    let d = match e.span {
        Some(span) => Diagnostic::new(e.code, msg, span)
            .label("here")
            .help(e.help.clone()),
        None => Diagnostic::global(e.code, msg).help(e.help.clone()),
    };
    Diagnostics::new(sources, vec![d])
}
