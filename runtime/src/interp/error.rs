//! Run errors: every failure of a run is a value with a stable code
//! (`dexl::run::…`, `dexl::grasp::…`, `dexl::contact::…`), a message that names the
//! finger and says by how much, a help line, and the span of the statement at fault.

use crate::program::Span;
use std::fmt;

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
