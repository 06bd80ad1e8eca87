//! The `dexl` command line: wires the language front end and the runtime together.
//!
//! `dexl check FILE…` parses and checks, then runs every move on the exact
//! kinematic world to prove it physically feasible (exit 0 valid, 1 invalid or
//! infeasible, 2 usage or I/O error), `--json` prints the checked program;
//! `dexl run FILE` executes it; `dexl fmt FILE [--check]` formats
//! in place or reports whether formatting would change the file; `dexl repl
//! [FILE]` is an interactive session; `dexl plot TRACE` draws a trace; `dexl replay
//! TRACE` writes it as a 3-D replay page; `dexl sweep FILE` derives the script's
//! `forces … from sweep` areas from physics runs (`--shard K/N`, `dexl sweep merge`).

mod complete;
mod out;
mod plot;
mod repl;
mod replay;
mod run;
mod sweep;
mod sweep_plot;
mod term;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dexl",
    version,
    about = "Task-level programming of multi-fingered hands",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// When to colour diagnostics: auto (a terminal, no NO_COLOR), always, never.
    #[arg(long, global = true, value_enum, default_value_t, value_name = "WHEN")]
    color: term::ColorChoice,
}

/// The exit codes, as `--help` states them.
const EXIT_CODES: &str = "Exit codes:
  0  the script is valid (check), formatted (fmt), ran and met every expectation (run),
     or its areas were derived (sweep; failed runs are listed, not an error)
  1  the script is invalid or infeasible, not formatted (fmt --check), the run failed,
     or a sweep could not derive an area or merge its parts
  2  usage error, or a file that cannot be read or written
  130  a run stopped by Ctrl-C (after the step under way, the trace complete)";

#[derive(Subcommand)]
enum Command {
    /// Parse and check scripts; print diagnostics.
    Check {
        /// Scripts to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print the checked program as JSON (SI units).
        #[arg(long)]
        json: bool,
    },
    /// Check a script, then run it and print what every move did.
    Run {
        /// Script to run.
        file: PathBuf,
        /// World to run on (overrides `use backend`).
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
        /// Print the run as one JSON document.
        #[arg(long)]
        json: bool,
        /// Stream every step to FILE (.jsonl or .csv).
        #[arg(long, value_name = "FILE")]
        trace: Option<PathBuf>,
        /// Draw the run's forces, margins and pose to FILE (SVG).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Write the run as a 3-D replay page to FILE (HTML, self-contained).
        #[arg(long, value_name = "FILE")]
        replay: Option<PathBuf>,
        /// Print nothing but errors (no summary, no progress bar).
        #[arg(long, short)]
        quiet: bool,
        /// Run the script's sweeps again even when their areas are cached.
        #[arg(long)]
        resweep: bool,
        /// Threads for the sweeps' runs (default: one per core).
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
    },
    /// Derive the script's `forces NAME from sweep …` areas from physics runs.
    #[command(args_conflicts_with_subcommands = true)]
    Sweep {
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// Script whose sweeps to run.
        #[arg(required = true)]
        file: Option<PathBuf>,
        /// Print the areas as one JSON document.
        #[arg(long)]
        json: bool,
        /// Draw each run's wrench extremes against its offsets to FILE (SVG).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Run only shard K of N of the samples and write the part to a file.
        #[arg(long, value_name = "K/N", value_parser = sweep::parse_shard)]
        shard: Option<dexl_runtime::sweep::Shard>,
        /// Where a shard's part goes (default: SCRIPT.sweep-K-of-N.json here).
        #[arg(long, short, value_name = "FILE")]
        output: Option<PathBuf>,
        /// Run the sweeps again even when their areas are cached.
        #[arg(long)]
        resweep: bool,
        /// Threads for the runs (default: one per core).
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
    },
    /// An interactive session: statements, definitions and `:` commands.
    Repl {
        /// Script to load first.
        file: Option<PathBuf>,
        /// World to run on (overrides `use backend`).
        #[arg(long, value_enum)]
        backend: Option<BackendArg>,
    },
    /// Draw a JSON-lines trace as an SVG picture, one panel per quantity.
    Plot {
        /// Trace to draw (.jsonl, as written by `dexl run --trace`).
        trace: PathBuf,
        /// Picture to write.
        #[arg(short, long, value_name = "FILE", default_value = "trace.svg")]
        output: PathBuf,
        /// Quantities to draw, comma-separated (default: forces,margins,pose).
        #[arg(long, value_enum, value_delimiter = ',')]
        what: Vec<plot::What>,
    },
    /// Write a JSON-lines trace as a 3-D replay page (HTML, three.js embedded).
    Replay {
        /// Trace to replay (.jsonl, as written by `dexl run --trace`).
        trace: PathBuf,
        /// The script that wrote the trace (default: the trace's name with .dex).
        #[arg(long, short, value_name = "FILE")]
        script: Option<PathBuf>,
        /// Page to write.
        #[arg(short, long, value_name = "FILE", default_value = "replay.html")]
        output: PathBuf,
        /// The run's report (`dexl run --json`), for the moves' kinds and stop reasons.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
    },
    /// Format a script in place.
    Fmt {
        /// Script to format.
        file: PathBuf,
        /// Do not write: exit 1 when the file is not formatted.
        #[arg(long)]
        check: bool,
    },
}

/// `dexl sweep merge`.
#[derive(Subcommand)]
enum SweepCommand {
    /// Combine the parts of `dexl sweep FILE --shard K/N` into the script's areas.
    Merge {
        /// The parts, one per shard.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Print the areas as one JSON document.
        #[arg(long)]
        json: bool,
        /// Draw each run's wrench extremes against its offsets to FILE (SVG).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
}

/// The backends of `--backend`.
#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    /// Exact kinematics with a stiffness model of the fixtures.
    Kinematic,
    /// rapier3d-f64 physics: the object dynamic, force-controlled fingertips.
    Rapier,
    /// The planar two-finger Styx hand under Murray's computed-torque control.
    Styx,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; a failed
            // write is exit 2 like every other.
            let text = e.render().to_string();
            if e.use_stderr() {
                out::stderr(&text);
                return ExitCode::from(2);
            }
            out::stdout(&text);
            return ExitCode::SUCCESS;
        }
    };
    match cli.command {
        Command::Check { files, json } => check(&files, json, cli.color.stderr()),
        Command::Fmt { file, check } => fmt(&file, check, &term::handler(cli.color.stderr())),
        Command::Run {
            file,
            backend,
            json,
            trace,
            plot,
            replay,
            quiet,
            resweep,
            threads,
        } => run::run(&run::RunConfig {
            file: &file,
            backend: backend.map(BackendArg::choice),
            json,
            trace: trace.as_deref(),
            plot: plot.as_deref(),
            replay: replay.as_deref(),
            quiet,
            resweep,
            threads,
            color: cli.color.stderr(),
        }),
        Command::Sweep {
            merge: Some(SweepCommand::Merge { parts, json, plot }),
            ..
        } => sweep::merge(&parts, json, plot.as_deref(), cli.color.stderr()),
        Command::Sweep {
            file,
            json,
            plot,
            shard,
            output,
            resweep,
            threads,
            ..
        } => {
            let Some(file) = file else {
                out::errln!("dexl: sweep needs a script (or `merge PARTS…`)");
                return ExitCode::from(2);
            };
            // Ctrl-C stops every run after its step (a second one ends dexl at once).
            let stop = dexl_runtime::interp::StopFlag::default();
            let _ = signal_hook::flag::register_conditional_shutdown(
                signal_hook::consts::SIGINT,
                130,
                std::sync::Arc::clone(&stop.0),
            );
            let _ = signal_hook::flag::register(
                signal_hook::consts::SIGINT,
                std::sync::Arc::clone(&stop.0),
            );
            sweep::command(
                &sweep::SweepConfig {
                    file: &file,
                    json,
                    plot: plot.as_deref(),
                    shard,
                    output: output.as_deref(),
                    resweep,
                    threads,
                    color: cli.color.stderr(),
                },
                stop,
            )
        }
        Command::Repl { file, backend } => repl::repl(&repl::ReplConfig {
            file: file.as_deref(),
            backend: backend.map(BackendArg::choice),
            color: cli.color,
        }),
        Command::Replay {
            trace,
            script,
            output,
            report,
        } => replay::command(&replay::ReplayArgs {
            trace: &trace,
            script: script.as_deref(),
            report: report.as_deref(),
            output: &output,
            color: cli.color.stderr(),
        }),
        Command::Plot {
            trace,
            output,
            what,
        } => {
            let what = if what.is_empty() {
                vec![plot::What::Forces, plot::What::Margins, plot::What::Pose]
            } else {
                what
            };
            match plot::plot_file(&trace, &[], &what, &output) {
                Ok(n) => {
                    eprintln!("{}: {n} steps", output.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("dexl: {e}");
                    ExitCode::from(2)
                }
            }
        }
    }
}

impl BackendArg {
    fn choice(self) -> dexl_lang::program::Backend {
        match self {
            BackendArg::Kinematic => dexl_lang::program::Backend::Kinematic,
            BackendArg::Rapier => dexl_lang::program::Backend::Rapier,
            BackendArg::Styx => dexl_lang::program::Backend::Styx,
        }
    }
}

/// What `check --json` prints for one file: the checked program (serialised as it
/// is written, not built into a tree of values first), or the diagnostics.
enum CheckJson {
    Program(std::sync::Arc<dexl_lang::program::Program>),
    Diagnostics(serde_json::Value),
}

impl serde::Serialize for CheckJson {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            CheckJson::Program(p) => p.serialize(s),
            CheckJson::Diagnostics(v) => v.serialize(s),
        }
    }
}

fn check(files: &[PathBuf], json: bool, color: bool) -> ExitCode {
    let handler = &term::handler(color);
    let mut status = 0u8;
    // With `--json`: per file the checked program, or its diagnostics.
    let mut outputs = Vec::new();
    for f in files {
        let bytes = match std::fs::read(f) {
            Ok(b) => b,
            Err(e) => {
                out::errln!("dexl: cannot read {}: {e}", f.display());
                status = 2;
                continue;
            }
        };
        let name = f.display().to_string();
        match dexl_lang::check_bytes(&name, &bytes) {
            Ok(p) => {
                let p = std::sync::Arc::new(p);
                let text = String::from_utf8_lossy(&bytes);
                // Areas derived by a cached sweep are checked as `run` would use them.
                if let Some(e) = run::infeasibility(&sweep::with_cached(&p, &bytes)) {
                    let sources = dexl_lang::run_error::sources(&p, &name, &text);
                    let d = dexl_lang::run_error::diagnostics(&sources, &e);
                    out::err!("{}", d.render_with(handler));
                    out::errln!("{name}: physically infeasible");
                    status = status.max(1);
                    if json {
                        let mut v = d.to_json();
                        v["status"] = "infeasible".into();
                        outputs.push(CheckJson::Diagnostics(v));
                    }
                } else if json {
                    outputs.push(CheckJson::Program(p));
                } else {
                    out::errln!("{name}: ok");
                }
            }
            Err(d) => {
                out::err!("{}", d.render_with(handler));
                out::errln!(
                    "{name}: {}",
                    dexl_lang::diag::count(d.len(), "error", "errors")
                );
                status = status.max(1);
                if json {
                    outputs.push(CheckJson::Diagnostics(d.to_json()));
                }
            }
        }
    }
    if json {
        match outputs.len() {
            0 => {}
            1 => out::json(&outputs[0]),
            _ => out::json(&outputs),
        }
    }
    ExitCode::from(status)
}

fn fmt(file: &PathBuf, check: bool, handler: &miette::GraphicalReportHandler) -> ExitCode {
    let bytes = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) => {
            out::errln!("dexl: cannot read {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let Ok(text) = String::from_utf8(bytes) else {
        out::errln!("dexl: {} is not valid UTF-8", file.display());
        return ExitCode::from(2);
    };
    let name = file.display().to_string();
    match dexl_lang::format_source_named(&name, &text) {
        Ok(out) => {
            if check {
                if out == text {
                    ExitCode::SUCCESS
                } else {
                    out::errln!("{}: not formatted", file.display());
                    ExitCode::from(1)
                }
            } else if out != text {
                match std::fs::write(file, out) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => {
                        out::errln!("dexl: cannot write {}: {e}", file.display());
                        ExitCode::from(2)
                    }
                }
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(d) => {
            out::err!("{}", d.render_with(handler));
            out::errln!(
                "{name}: {}",
                dexl_lang::diag::count(d.len(), "error", "errors")
            );
            ExitCode::from(1)
        }
    }
}
