//! A session (docs/design.md §5): a checked program prefix and the live world, fed one
//! fragment at a time. `eval` checks a fragment (one statement, a block, or a whole
//! file) in the context of everything accepted before it, executes its statements
//! on the world as the earlier ones left it, and keeps the state. `dexl run` is a
//! session fed the whole file; the REPL feeds it line by line.

use super::report::RunReport;
use super::run::{Interpreter, Paused, RunOptions};
use super::trace::{NullSink, TraceSink};
use super::RunError;
use crate::backend::Sensors;
use dexl_lang::program::Program;
use dexl_lang::{Diagnostics, Fragments};
use std::sync::atomic::AtomicBool;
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
    /// Every accepted fragment (name, source, the backend it was run under), so
    /// that [`Session::undo`] can replay all but the last.
    history: Vec<(String, Arc<str>, Option<dexl_lang::program::Backend>)>,
    interrupt: Option<Arc<AtomicBool>>,
}

impl Session {
    /// An empty session: no definitions, every body at its initial pose.
    pub fn new(options: RunOptions) -> Self {
        Self {
            options,
            fragments: Fragments::new(),
            interp: None,
            history: Vec::new(),
            interrupt: None,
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

    /// [`Session::eval`] of a fragment that `undo` does not count: a report asked
    /// for by a REPL command, say. It is kept in the program (it ran), but the
    /// replay of [`Session::undo`] leaves it out.
    pub fn eval_transient(
        &mut self,
        name: &str,
        source: &str,
        sink: &mut dyn TraceSink,
    ) -> Result<Output, Diagnostics> {
        self.check(name, source)?;
        self.history.pop();
        Ok(self.execute(sink))
    }

    /// The words the accepted fragments define after `object`, `fixture`, `hand`,
    /// `task`, `forces` and `let` (tasks and lets leave no trace in the program).
    pub fn defined_words(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (_, source, _) in &self.history {
            let mut words = source
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .filter(|w| !w.is_empty());
            while let Some(w) = words.next() {
                if matches!(w, "object" | "fixture" | "hand" | "task" | "forces" | "let") {
                    if let Some(n) = words.next() {
                        out.push(n.to_string());
                    }
                }
            }
        }
        out
    }

    /// The first half of [`Session::eval`]: checks `source` and accepts it, its
    /// statements pending until [`Session::execute`].
    pub fn check(&mut self, name: &str, source: &str) -> Result<&Program, Diagnostics> {
        let program = Arc::new(self.fragments.check(name, source)?);
        let text = self
            .fragments
            .last_text()
            .unwrap_or_else(|| Arc::from(source));
        self.history
            .push((name.to_string(), text, self.options.backend));
        let interp = match self.interp.take() {
            Some(mut i) => {
                i.extend(program);
                i
            }
            None => {
                let mut i = Interpreter::new(program, self.options.clone());
                i.set_interrupt(self.interrupt.clone());
                i
            }
        };
        Ok(self.interp.insert(interp).program())
    }

    /// Fills in the bounds of force area `id` of the checked program from its
    /// sweep's result (N, N·m), before [`Session::execute`] runs the moves over it.
    pub fn derive_area(
        &mut self,
        id: dexl_lang::program::ForceAreaId,
        force_n: [[f64; 2]; 3],
        moment_n_m: [[f64; 2]; 3],
    ) {
        if let Some(i) = &mut self.interp {
            i.derive_area(id, force_n, moment_n_m);
        }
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

    /// Executes the pending statements for at most `steps` simulation steps: a
    /// move still under way then is paused between two steps ([`Session::paused`]),
    /// and the next `step` or `execute` goes on from there.
    pub fn step(&mut self, steps: usize, sink: &mut dyn TraceSink) -> Output {
        match &mut self.interp {
            Some(interp) => Output {
                report: interp.run_pending_for(steps, sink),
            },
            None => Output::default(),
        }
    }

    /// The move paused between two steps, if any.
    pub fn paused(&self) -> Option<Paused> {
        self.interp.as_ref().and_then(Interpreter::paused)
    }

    /// Abandons the paused move and the rest of its fragment; the world stays as
    /// of the move's last completed step.
    pub fn cancel(&mut self) -> Option<Paused> {
        self.interp.as_mut().and_then(Interpreter::cancel)
    }

    /// A flag that stops a running move between two steps when raised (Ctrl-C in
    /// the REPL); the move is then paused.
    pub fn set_interrupt(&mut self, flag: Arc<AtomicBool>) {
        if let Some(i) = &mut self.interp {
            i.set_interrupt(Some(Arc::clone(&flag)));
        }
        self.interrupt = Some(flag);
    }

    /// The backend for the moves still to begin (`None`: as the script says).
    pub fn set_backend(&mut self, backend: Option<dexl_lang::program::Backend>) {
        self.options.backend = backend;
        if let Some(i) = &mut self.interp {
            i.set_backend(backend);
        }
    }

    /// The backend a move would begin on now.
    pub fn backend(&self) -> dexl_lang::program::Backend {
        match &self.interp {
            Some(i) => i.backend(),
            None => self
                .options
                .backend
                .unwrap_or(dexl_lang::program::Backend::Kinematic),
        }
    }

    /// Goes back to the state before the last accepted fragment by replaying the
    /// ones before it on a fresh world (their output discarded). Returns the name
    /// of the fragment taken back, `None` when there was none.
    pub fn undo(&mut self) -> Option<String> {
        let mut history = std::mem::take(&mut self.history);
        let last = history.pop();
        let backend = self.options.backend;
        let mut fresh = Session::new(self.options.clone());
        if let Some(flag) = self.interrupt.take() {
            fresh.set_interrupt(flag);
        }
        for (name, source, b) in &history {
            fresh.set_backend(*b);
            // It checked before in this context, so it checks again (a fragment
            // that did not would simply not be replayed).
            let _ = fresh.eval(name, source, &mut NullSink);
        }
        fresh.set_backend(backend);
        *self = fresh;
        last.map(|(name, _, _)| name)
    }

    /// Forgets every fragment and the world.
    pub fn reset(&mut self) {
        let interrupt = self.interrupt.take();
        *self = Session::new(self.options.clone());
        if let Some(flag) = interrupt {
            self.set_interrupt(flag);
        }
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
