//! The terminal: whether to colour (`--color`, `NO_COLOR`, a TTY), the renderer
//! for diagnostics that follows that choice, and the progress bar of long runs
//! (a trace sink that shows simulated time, moves and steps per second).

use clap::ValueEnum;
use dexl_runtime::interp::trace::{TraceRecord, TraceSink};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::io::{self, IsTerminal};
use std::time::{Duration, Instant};

/// `--color`: when to colour diagnostics and summaries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum ColorChoice {
    /// Colour when the output is a terminal and `NO_COLOR` is not set.
    #[default]
    Auto,
    /// Always colour.
    Always,
    /// Never colour.
    Never,
}

impl ColorChoice {
    /// Whether to colour output written to a stream that `is_tty` says is (or is
    /// not) a terminal. `NO_COLOR` (any non-empty value) turns `auto` off.
    pub fn enabled(self, is_tty: bool) -> bool {
        match self {
            ColorChoice::Always => true,
            ColorChoice::Never => false,
            ColorChoice::Auto => {
                is_tty && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
            }
        }
    }

    /// Whether to colour what goes to stderr.
    pub fn stderr(self) -> bool {
        self.enabled(io::stderr().is_terminal())
    }

    /// Whether to colour what goes to stdout.
    pub fn stdout(self) -> bool {
        self.enabled(io::stdout().is_terminal())
    }
}

/// The diagnostic renderer: the fixed golden theme (unicode, no colour, width 80),
/// coloured when `color`.
pub fn handler(color: bool) -> GraphicalReportHandler {
    if color {
        GraphicalReportHandler::new_themed(GraphicalTheme::unicode()).with_width(80)
    } else {
        dexl_lang::diag::fixed_handler()
    }
}

/// How long a run goes before its progress bar appears.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A trace sink that passes every record on and shows the run's progress on
/// stderr once it has lasted [`SHOW_AFTER`]: simulated time, the move, steps per
/// second. Hidden (a plain pass-through) when `enabled` is false.
pub struct Progress<'a> {
    inner: &'a mut dyn TraceSink,
    bar: Option<ProgressBar>,
    start: Instant,
    steps: u64,
    shown: bool,
}

impl<'a> Progress<'a> {
    /// Wraps `inner`; the bar shows only when `enabled` (a TTY, no `--json`, no
    /// `--quiet`).
    pub fn new(inner: &'a mut dyn TraceSink, enabled: bool) -> Self {
        let bar = enabled.then(|| {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
            b.set_style(
                ProgressStyle::with_template("{spinner} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            b
        });
        Self {
            inner,
            bar,
            start: Instant::now(),
            steps: 0,
            shown: false,
        }
    }

    /// Whether a bar would be drawn for this process: stderr is a terminal and
    /// neither `--json` nor `--quiet` asked for plain output.
    pub fn wanted(json: bool, quiet: bool) -> bool {
        !json && !quiet && io::stderr().is_terminal()
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl TraceSink for Progress<'_> {
    fn record(&mut self, r: &TraceRecord) -> io::Result<()> {
        self.steps += 1;
        if let Some(b) = &self.bar {
            // Every 64th step: the bar costs nothing measurable per step.
            if self.steps % 64 == 0 {
                let elapsed = self.start.elapsed();
                if !self.shown && elapsed >= SHOW_AFTER {
                    b.set_draw_target(ProgressDrawTarget::stderr());
                    b.enable_steady_tick(Duration::from_millis(120));
                    self.shown = true;
                }
                if self.shown {
                    let rate = self.steps as f64 / elapsed.as_secs_f64().max(1e-9);
                    b.set_message(format!(
                        "t = {:.3} s · move {} · {} moves done · {:.0} steps/s",
                        r.t,
                        r.step_move + 1,
                        r.step_move,
                        rate
                    ));
                }
            }
        }
        self.inner.record(r)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_and_always_ignore_the_terminal() {
        assert!(!ColorChoice::Never.enabled(true));
        assert!(ColorChoice::Always.enabled(false));
        assert!(!ColorChoice::Auto.enabled(false));
    }
}
