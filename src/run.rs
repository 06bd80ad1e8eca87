//! `dexl run FILE`: checks the script, runs it on a backend, prints the summary (or
//! `--json`), streams `--trace`, and renders a failed move as a diagnostic at the
//! statement that failed.

use crate::out;
use dexl_lang::program::Backend;
use dexl_lang::run_error::RunCode;
use dexl_lang::Program;
use dexl_runtime::interp::trace::{NullSink, StreamSink, TraceFormat, TraceSink};
use dexl_runtime::interp::{Interpreter, RunOptions, Session, StopFlag};
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

/// Exit status of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
const INTERRUPTED: u8 = 130;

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
    /// `--replay FILE`: the run as a 3-D replay page.
    pub replay: Option<&'a Path>,
    /// `--quiet`: no summary and no progress bar, only errors and the exit code.
    pub quiet: bool,
    /// `--resweep`: run the script's sweeps even when their areas are cached.
    pub resweep: bool,
    /// `--threads`: threads for the sweeps' runs (0: one per core).
    pub threads: usize,
    /// Whether diagnostics on stderr are coloured (`--color`, `NO_COLOR`).
    pub color: bool,
}

/// `dexl check`'s physical pass: runs every move of a checked program on the exact
/// kinematic world (reports and expectations skipped) and returns the first
/// infeasibility — an unreachable contact, a force outside its cone, a torque or
/// normal-force limit — or `None` when the task is feasible.
pub fn infeasibility(program: &Arc<Program>) -> Option<dexl_lang::run_error::RunError> {
    // Areas still waiting for their sweep: moves over them are checked with the
    // minimal normal forces (`dexl check` runs no sweep).
    let (program, pending) = dexl_runtime::sweep::without_pending(program);
    for a in &pending {
        out::errln!(
            "dexl: note: force area `{a}` is derived by a sweep; `check` runs none, so the moves over it were checked with min_normal forces"
        );
    }
    let mut interp = Interpreter::new(
        program,
        RunOptions {
            backend: Some(Backend::Kinematic),
            feasibility_only: true,
            ..RunOptions::default()
        },
    );
    interp.run(&mut NullSink).error
}

/// Runs `cfg.file`; exit 0 when every move and expectation succeeded, 1 when the
/// script is invalid or the run failed, 2 on usage or I/O errors, 130 when Ctrl-C
/// stopped it (after the step under way, the trace complete, the summary so far
/// printed).
pub fn run(cfg: &RunConfig<'_>) -> ExitCode {
    let bytes = match std::fs::read(cfg.file) {
        Ok(b) => b,
        Err(e) => {
            out::errln!("dexl: cannot read {}: {e}", cfg.file.display());
            return ExitCode::from(2);
        }
    };
    let name = cfg.file.display().to_string();
    // `dexl run` is a session fed the whole file.
    // Ctrl-C stops the run after the step under way (a second one ends it at once).
    let stop = StopFlag::default();
    let _ = signal_hook::flag::register_conditional_shutdown(
        signal_hook::consts::SIGINT,
        INTERRUPTED as i32,
        Arc::clone(&stop.0),
    );
    let _ = signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&stop.0));
    let mut session = Session::new(RunOptions {
        backend: cfg.backend,
        feasibility_only: false,
        stop: Some(stop.clone()),
        max_steps: None,
    });
    let checked = match std::str::from_utf8(&bytes) {
        Ok(text) => session.check(&name, text).map(|_| ()),
        Err(_) => dexl_lang::check_bytes(&name, &bytes).map(|_| ()),
    };
    if let Err(d) = checked {
        out::err!("{}", d.render_with(&crate::term::handler(cfg.color)));
        out::errln!(
            "{name}: {}",
            dexl_lang::diag::count(d.len(), "error", "errors")
        );
        if cfg.json {
            out::json(&d.to_json());
        }
        return ExitCode::from(1);
    }
    // The areas derived by sweeps: from the cache, or swept now.
    let mut sweep_lines = Vec::new();
    let mut sweep_json = Vec::new();
    let ids = session
        .program()
        .map(dexl_runtime::sweep::swept_areas)
        .unwrap_or_default();
    // (A script with sweeps is short: its program is copied to be swept.)
    let swept = (!ids.is_empty())
        .then(|| session.program().cloned())
        .flatten();
    if let (Some(program), Ok(text)) = (swept, std::str::from_utf8(&bytes)) {
        let key = dexl_runtime::sweep::cache_key(&program, text.as_bytes(), crate::sweep::VERSION);
        let runner = crate::sweep::Runner {
            threads: cfg.threads,
            stop: Some(stop.clone()),
            bar: crate::term::Progress::wanted(cfg.json, cfg.quiet),
            script: &name,
        };
        let derived =
            crate::sweep::derive(&program, &key, &runner, cfg.resweep).and_then(|(runs, src)| {
                ids.iter()
                    .zip(&runs.areas)
                    .map(|(id, a)| dexl_runtime::sweep::reduce(a).map(|d| (*id, d, src)))
                    .collect::<Result<Vec<_>, _>>()
            });
        match derived {
            Ok(areas) => {
                for (id, d, src) in areas {
                    let (f, m) = d.as_area();
                    session.derive_area(id, f, m);
                    sweep_lines.push(crate::sweep::source_line(&d, src));
                    sweep_json.push(crate::sweep::area_json(&d, src));
                }
            }
            Err(e) => {
                out::errln!("dexl: error[{}]: {}", e.code, e.message);
                out::errln!("  help: {}", e.help);
                return ExitCode::from(if e.code == RunCode::Interrupted {
                    INTERRUPTED
                } else {
                    1
                });
            }
        }
    }
    // The session keeps its own copy of the text.
    drop(bytes);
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
                out::errln!("dexl: cannot create {}: {e}", p.display());
                return ExitCode::from(2);
            }
        }
    }
    let sink: Box<dyn TraceSink> = match cfg.trace {
        None => Box::new(NullSink),
        Some(path) => {
            let Some(format) = TraceFormat::from_path(path) else {
                out::errln!(
                    "dexl: cannot tell the trace format of {}: name it .jsonl or .csv",
                    path.display()
                );
                return ExitCode::from(2);
            };
            match StreamSink::create(path, format) {
                Ok(s) => Box::new(s),
                Err(e) => {
                    out::errln!("dexl: cannot create {}: {e}", path.display());
                    return ExitCode::from(2);
                }
            }
        }
    };
    if let Some(w) = session.world() {
        if let Some(warning) = long_run_warning(w.planned_steps(), cfg.trace) {
            out::errln!("{warning}");
        }
    }
    let mut sink = crate::plot::Tee(sink, extra);
    let mut replay = cfg.replay.map(|_| crate::replay::ReplaySink::default());
    let mut both = crate::replay::Also(&mut sink, replay.as_mut());
    let mut progress = crate::term::Progress::new(
        &mut both,
        crate::term::Progress::wanted(cfg.json, cfg.quiet),
    );
    let report = session.execute(&mut progress).report;
    progress.finish();
    let mut status = match &report.error {
        None => 0,
        Some(e) if e.code == RunCode::Interrupted && stop.is_set() => INTERRUPTED,
        Some(_) => 1,
    };
    if let Err(e) = sink.finish() {
        out::errln!("dexl: cannot write the trace: {e}");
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
            out::errln!("dexl: {e}");
            status = 2;
        }
        if Some(trace.as_path()) != cfg.trace {
            let _ = std::fs::remove_file(trace);
        }
    }
    if let (Some(page), Some(frames)) = (cfg.replay, replay) {
        if let Err(e) = write_replay(&session, &report, &name, page, frames) {
            out::err!("{}", dexl_lang::run_error::render(&[], &e));
            status = 2;
        }
    }
    let text = if cfg.json {
        let mut doc = report.json();
        if !sweep_json.is_empty() {
            doc.sweeps = Some(sweep_json);
        }
        if let (Some(e), Some(v)) = (&report.error, &mut doc.error) {
            // The error's span with line:column, as in `check --json`.
            let d = session.run_error_diagnostics(e).to_json();
            v["span"] = d["diagnostics"][0]["span"].clone();
        }
        // A failed write ends the process with exit 2 (quietly for a closed pipe).
        out::json(&doc);
        String::new()
    } else if cfg.quiet {
        String::new()
    } else if sweep_lines.is_empty() {
        report.to_text()
    } else {
        // (The summary of a long script is large: it is not copied without need.)
        let mut t: String = sweep_lines.iter().map(|l| format!("{l}\n")).collect();
        t.push_str(&report.to_text());
        t
    };
    // A failed write ends the process with exit 2 (quietly for a closed pipe).
    if !text.is_empty() {
        out::stdout(&text);
    }
    if let Some(e) = &report.error {
        out::err!(
            "{}",
            session
                .run_error_diagnostics(e)
                .render_with(&crate::term::handler(cfg.color))
        );
    }
    ExitCode::from(status)
}

/// Writes the replay page of a run: the program's bodies and hand, the report's
/// moves, the frames kept from its trace.
fn write_replay(
    session: &Session,
    report: &dexl_runtime::interp::RunReport,
    name: &str,
    page: &Path,
    frames: crate::replay::ReplaySink,
) -> Result<(), dexl_lang::run_error::RunError> {
    let Some(program) = session.program() else {
        return Ok(());
    };
    let moves = report
        .moves
        .iter()
        .map(crate::replay::MoveInfo::of)
        .collect();
    let source = format!("dexl run {name} ({})", report.backend);
    let scene =
        crate::replay::Scene::build(name, &source, program, moves, &frames.0.into_records())?;
    crate::replay::write_page(&scene, page)
}

/// A trace over this size (bytes) is warned about before the run starts.
pub const TRACE_WARN_BYTES: f64 = 1e9;

/// A run of more steps than this is warned about even without a trace.
pub const STEPS_WARN: u64 = 1_000_000;

/// Bytes of one trace record per step, measured on the three-finger examples
/// (`docs/running.md`): JSONL and CSV.
const RECORD_BYTES_JSONL: f64 = 2_100.0;
const RECORD_BYTES_CSV: f64 = 1_500.0;

/// The warning printed before a run that plans `steps` steps, if it needs one:
/// when its trace would exceed [`TRACE_WARN_BYTES`], or it is longer than
/// [`STEPS_WARN`] steps.
fn long_run_warning(steps: u64, trace: Option<&Path>) -> Option<String> {
    let per = match trace.and_then(TraceFormat::from_path) {
        Some(TraceFormat::Csv) => RECORD_BYTES_CSV,
        Some(_) => RECORD_BYTES_JSONL,
        None => 0.0,
    };
    let bytes = steps as f64 * per;
    if bytes > TRACE_WARN_BYTES {
        Some(format!(
            "dexl: warning: this run plans up to {steps} steps; its trace will be about {:.1} GB \
             (Ctrl-C stops it with the trace complete so far)",
            bytes / 1e9
        ))
    } else if steps > STEPS_WARN {
        Some(format!(
            "dexl: warning: this run plans up to {steps} steps (Ctrl-C stops it and prints \
             the summary so far)"
        ))
    } else {
        None
    }
}
