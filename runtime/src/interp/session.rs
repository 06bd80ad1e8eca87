//! A session (docs/design.md §5): a checked program prefix and the live world, fed one
//! fragment at a time. `eval` checks a fragment (one statement, a block, or a whole
//! file) in the context of everything accepted before it, executes its statements
//! on the world as the earlier ones left it, and keeps the state. `dexl run` is a
//! session fed the whole file; the REPL feeds it line by line.

use super::report::RunReport;
use super::run::{Interpreter, RunOptions};
use super::trace::TraceSink;
use super::RunError;
use crate::backend::Sensors;
use dexl_lang::program::Program;
use dexl_lang::{Diagnostics, Fragments};
use std::sync::Arc;

/// What one fragment did.
#[derive(Debug, Clone, Default)]
pub struct Output {
    /// Its moves, reports and expectations, and the error that stopped it, if any.
    pub report: RunReport,
}

impl Output {
    /// Whether everything in the fragment succeeded.
    pub fn ok(&self) -> bool {
        self.report.ok()
    }
}

/// A checked program prefix and the world it left.
pub struct Session {
    options: RunOptions,
    fragments: Fragments,
    interp: Option<Interpreter>,
}

impl Session {
    /// An empty session: no definitions, every body at its initial pose.
    pub fn new(options: RunOptions) -> Self {
        Self {
            options,
            fragments: Fragments::new(),
            interp: None,
        }
    }

    /// Checks `source` (named `name` in diagnostics) after everything before it and
    /// executes its statements, streaming their steps to `sink`. A fragment that
    /// does not check changes nothing; one that fails while running keeps the state
    /// as of its last completed step, its error in the output.
    pub fn eval(
        &mut self,
        name: &str,
        source: &str,
        sink: &mut dyn TraceSink,
    ) -> Result<Output, Diagnostics> {
        self.check(name, source)?;
        Ok(self.execute(sink))
    }

    /// The first half of [`Session::eval`]: checks `source` and accepts it, its
    /// statements pending until [`Session::execute`].
    pub fn check(&mut self, name: &str, source: &str) -> Result<&Program, Diagnostics> {
        let program = Arc::new(self.fragments.check(name, source)?);
        let interp = match self.interp.take() {
            Some(mut i) => {
                i.extend(program);
                i
            }
            None => Interpreter::new(program, self.options.clone()),
        };
        Ok(self.interp.insert(interp).program())
    }

    /// The second half of [`Session::eval`]: executes the pending statements.
    pub fn execute(&mut self, sink: &mut dyn TraceSink) -> Output {
        match &mut self.interp {
            Some(interp) => Output {
                report: interp.run_pending(sink),
            },
            None => Output::default(),
        }
    }

    /// Forgets every fragment and the world.
    pub fn reset(&mut self) {
        *self = Session::new(self.options.clone());
    }

    /// The program of every fragment accepted so far.
    pub fn program(&self) -> Option<&Program> {
        self.interp.as_ref().map(Interpreter::program)
    }

    /// The live world (none before the first fragment).
    pub fn world(&self) -> Option<&Interpreter> {
        self.interp.as_ref()
    }

    /// What the world senses now.
    pub fn sensors(&self) -> Option<Sensors> {
        self.interp.as_ref().map(Interpreter::sensors)
    }

    /// A run error rendered against the fragments and stdlib files it points into.
    pub fn render_run_error(&self, e: &RunError) -> String {
        self.run_error_diagnostics(e).render()
    }

    /// A run error as a diagnostic against the fragments and stdlib files it
    /// points into (for its JSON form, with line:column spans).
    pub fn run_error_diagnostics(&self, e: &RunError) -> dexl_lang::Diagnostics {
        let sources = match self.program() {
            Some(p) => self.fragments.sources(p),
            None => Vec::new(),
        };
        dexl_lang::run_error::diagnostics(&sources, e)
    }
}
