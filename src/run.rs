//! `dexl run FILE`: checks the script, runs it on a backend, prints the summary (or
//! `--json`), streams `--trace`, and renders a failed move as a diagnostic at the
//! statement that failed.

use dexl_lang::program::Backend;
use dexl_lang::Program;
use dexl_runtime::interp::trace::{NullSink, StreamSink, TraceFormat, TraceSink};
use dexl_runtime::interp::{Interpreter, RunOptions, Session};
use std::path::Path;
use std::process::ExitCode;

/// The resolved settings of one `dexl run`.
pub struct RunConfig<'a> {
    /// Script path.
    pub file: &'a Path,
    /// `--backend`.
    pub backend: Option<Backend>,
    /// `--json`.
    pub json: bool,
    /// `--trace FILE`.
    pub trace: Option<&'a Path>,
    /// The renderer of diagnostics (`--color`).
    pub handler: &'a miette::GraphicalReportHandler,
}

/// `dexl check`'s physical pass: runs every move of a checked program on the exact
/// kinematic world (reports and expectations skipped) and returns the first
/// infeasibility — an unreachable contact, a force outside its cone, a torque or
/// normal-force limit — or `None` when the task is feasible.
pub fn infeasibility(program: &Program) -> Option<dexl_lang::run_error::RunError> {
    let mut interp = Interpreter::new(
        program.clone(),
        RunOptions {
            backend: Some(Backend::Kinematic),
            feasibility_only: true,
        },
    );
    interp.run(&mut NullSink).error
}

/// Prints `v` as pretty JSON on stdout (a closed pipe is not an error).
pub fn print_json(v: &serde_json::Value) {
    if let Ok(s) = serde_json::to_string_pretty(v) {
        let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), (s + "\n").as_bytes());
    }
}

/// Runs `cfg.file`; exit 0 when every move and expectation succeeded, 1 when the
/// script is invalid or the run failed, 2 on usage or I/O errors.
pub fn run(cfg: &RunConfig<'_>) -> ExitCode {
    let bytes = match std::fs::read(cfg.file) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("dexl: cannot read {}: {e}", cfg.file.display());
            return ExitCode::from(2);
        }
    };
    let name = cfg.file.display().to_string();
    // `dexl run` is a session fed the whole file.
    let mut session = Session::new(RunOptions {
        backend: cfg.backend,
        feasibility_only: false,
    });
    let checked = match std::str::from_utf8(&bytes) {
        Ok(text) => session.check(&name, text).map(|_| ()),
        Err(_) => dexl_lang::check_bytes(&name, &bytes).map(|_| ()),
    };
    if let Err(d) = checked {
        eprint!("{}", d.render_with(cfg.handler));
        eprintln!(
            "{name}: {}",
            dexl_lang::diag::count(d.len(), "error", "errors")
        );
        if cfg.json {
            print_json(&d.to_json());
        }
        return ExitCode::from(1);
    }
    let mut sink: Box<dyn TraceSink> = match cfg.trace {
        None => Box::new(NullSink),
        Some(path) => {
            let Some(format) = TraceFormat::from_path(path) else {
                eprintln!(
                    "dexl: cannot tell the trace format of {}: name it .jsonl or .csv",
                    path.display()
                );
                return ExitCode::from(2);
            };
            match StreamSink::create(path, format) {
                Ok(s) => Box::new(s),
                Err(e) => {
                    eprintln!("dexl: cannot create {}: {e}", path.display());
                    return ExitCode::from(2);
                }
            }
        }
    };
    let report = session.execute(sink.as_mut()).report;
    let mut status = if report.ok() { 0 } else { 1 };
    if let Err(e) = sink.finish() {
        eprintln!("dexl: cannot write the trace: {e}");
        status = 2;
    }
    let out = if cfg.json {
        let mut v = report.to_json();
        if let Some(e) = &report.error {
            // The error's span with line:column, as in `check --json`.
            let d = session.run_error_diagnostics(e).to_json();
            v["error"]["span"] = d["diagnostics"][0]["span"].clone();
        }
        match serde_json::to_string_pretty(&v) {
            Ok(s) => s + "\n",
            Err(e) => {
                eprintln!("dexl: cannot serialise the report: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        report.to_text()
    };
    // A closed pipe (`dexl run … | head`) is not an error of the run.
    let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), out.as_bytes());
    if let Some(e) = &report.error {
        eprint!(
            "{}",
            session.run_error_diagnostics(e).render_with(cfg.handler)
        );
    }
    ExitCode::from(status)
}
