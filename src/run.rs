//! `dexl run FILE`: checks the script, runs it on a backend, prints the summary (or
//! `--json`), streams `--trace`, and renders a failed move as a diagnostic at the
//! statement that failed.

use dexl_lang::program::Backend;
use dexl_lang::run_error::render_run_error;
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
    /// `--plot FILE`: the run's forces, margins and pose as an SVG picture.
    pub plot: Option<&'a Path>,
    /// `--quiet`: no summary and no progress bar, only errors and the exit code.
    pub quiet: bool,
    /// Whether diagnostics on stderr are coloured (`--color`, `NO_COLOR`).
    pub color: bool,
}

/// `dexl check`'s physical pass: runs every move of a checked program on the exact
/// kinematic world (reports and expectations skipped) and returns the rendered
/// diagnostic of the first infeasibility — an unreachable contact, a force outside
/// its cone, a torque or normal-force limit — or `None` when the task is feasible.
pub fn feasibility(program: &Program, name: &str, text: &str) -> Option<String> {
    let mut interp = Interpreter::new(
        program.clone(),
        RunOptions {
            backend: Some(Backend::Kinematic),
            feasibility_only: true,
        },
    );
    let report = interp.run(&mut NullSink);
    report
        .error
        .map(|e| render_run_error(program, name, text, &e))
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
        eprint!("{}", d.render_with(&crate::term::handler(cfg.color)));
        eprintln!("{name}: {} error(s)", d.len());
        return ExitCode::from(1);
    }
    // `--plot` without a JSON-lines `--trace` plots a trace written beside it.
    let plot_trace = cfg.plot.map(|svg| match cfg.trace {
        Some(t) if TraceFormat::from_path(t) == Some(TraceFormat::JsonLines) => t.to_path_buf(),
        _ => svg.with_extension("trace.jsonl"),
    });
    let mut extra: Option<Box<dyn TraceSink>> = None;
    if let (Some(p), true) = (&plot_trace, plot_trace.as_deref() != cfg.trace) {
        match StreamSink::create(p, TraceFormat::JsonLines) {
            Ok(s) => extra = Some(Box::new(s)),
            Err(e) => {
                eprintln!("dexl: cannot create {}: {e}", p.display());
                return ExitCode::from(2);
            }
        }
    }
    let sink: Box<dyn TraceSink> = match cfg.trace {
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
    let mut sink = crate::plot::Tee(sink, extra);
    let mut progress = crate::term::Progress::new(
        &mut sink,
        crate::term::Progress::wanted(cfg.json, cfg.quiet),
    );
    let report = session.execute(&mut progress).report;
    progress.finish();
    let mut status = if report.ok() { 0 } else { 1 };
    if let Err(e) = sink.flush() {
        eprintln!("dexl: cannot write the trace: {e}");
        status = 2;
    }
    if let (Some(svg), Some(trace)) = (cfg.plot, &plot_trace) {
        let marks: Vec<_> = report.moves.iter().map(crate::plot::MoveMark::of).collect();
        let what = [
            crate::plot::What::Forces,
            crate::plot::What::Margins,
            crate::plot::What::Pose,
        ];
        if let Err(e) = crate::plot::plot_file(trace, &marks, &what, svg) {
            eprintln!("dexl: {e}");
            status = 2;
        }
        if Some(trace.as_path()) != cfg.trace {
            let _ = std::fs::remove_file(trace);
        }
    }
    let out = if cfg.json {
        match serde_json::to_string_pretty(&report.to_json()) {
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
    if !cfg.quiet {
        let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), out.as_bytes());
    }
    if let Some(e) = &report.error {
        eprint!("{}", session.render_run_error(e));
    }
    ExitCode::from(status)
}
