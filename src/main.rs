//! The `dexl` command line: wires the language front end and the runtime together.
//!
//! `dexl check FILE…` parses and checks, then runs every move on the exact
//! kinematic world to prove it physically feasible (exit 0 valid, 1 invalid or
//! infeasible, 2 usage or I/O error), `--json` prints the checked program;
//! `dexl run FILE` executes it; `dexl fmt FILE [--check]` formats
//! in place or reports whether formatting would change the file.

mod run;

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
    /// Colour in diagnostics: `auto` colours a terminal unless NO_COLOR is set.
    #[arg(
        long,
        value_enum,
        global = true,
        default_value = "auto",
        value_name = "WHEN"
    )]
    color: ColorArg,
}

/// The exit codes, as `--help` states them.
const EXIT_CODES: &str = "Exit codes:
  0  the script is valid (check), formatted (fmt), or ran and met every expectation (run)
  1  the script is invalid or infeasible, not formatted (fmt --check), or the run failed
  2  usage error, or a file that cannot be read or written";

/// When diagnostics are coloured (`--color`).
#[derive(Clone, Copy, ValueEnum)]
enum ColorArg {
    /// On a terminal, unless the environment sets NO_COLOR.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// The renderer of diagnostics on stderr: the golden tests' fixed theme, coloured
/// when `color` says so (`auto`: stderr is a terminal and NO_COLOR is unset or empty).
fn diagnostic_handler(color: ColorArg) -> miette::GraphicalReportHandler {
    use std::io::IsTerminal;
    let on = match color {
        ColorArg::Always => true,
        ColorArg::Never => false,
        ColorArg::Auto => {
            std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
                && std::io::stderr().is_terminal()
        }
    };
    if on {
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode())
            .with_width(80)
            .with_links(false)
    } else {
        dexl_lang::diag::fixed_handler()
    }
}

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

/// The backends of `--backend`.
#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    /// Exact kinematics with a stiffness model of the fixtures.
    Kinematic,
    /// The planar two-finger Styx hand under Murray's computed-torque control.
    Styx,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let handler = diagnostic_handler(cli.color);
    match cli.command {
        Command::Check { files, json } => check(&files, json, &handler),
        Command::Fmt { file, check } => fmt(&file, check, &handler),
        Command::Run {
            file,
            backend,
            json,
            trace,
        } => run::run(&run::RunConfig {
            file: &file,
            backend: backend.map(|b| match b {
                BackendArg::Kinematic => dexl_lang::program::Backend::Kinematic,
                BackendArg::Styx => dexl_lang::program::Backend::Styx,
            }),
            json,
            trace: trace.as_deref(),
            handler: &handler,
        }),
    }
}

fn check(files: &[PathBuf], json: bool, handler: &miette::GraphicalReportHandler) -> ExitCode {
    let mut status = 0u8;
    // With `--json`: per file the checked program, or its diagnostics.
    let mut outputs = Vec::new();
    for f in files {
        let bytes = match std::fs::read(f) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("dexl: cannot read {}: {e}", f.display());
                status = 2;
                continue;
            }
        };
        let name = f.display().to_string();
        match dexl_lang::check_bytes(&name, &bytes) {
            Ok(p) => {
                let text = String::from_utf8_lossy(&bytes);
                if let Some(e) = run::infeasibility(&p) {
                    let sources = dexl_lang::run_error::sources(&p, &name, &text);
                    let d = dexl_lang::run_error::diagnostics(&sources, &e);
                    eprint!("{}", d.render_with(handler));
                    eprintln!("{name}: physically infeasible");
                    status = status.max(1);
                    if json {
                        let mut v = d.to_json();
                        v["status"] = "infeasible".into();
                        outputs.push(v);
                    }
                } else if json {
                    match serde_json::to_value(&p) {
                        Ok(v) => outputs.push(v),
                        Err(e) => {
                            eprintln!("dexl: cannot serialise the program: {e}");
                            return ExitCode::from(2);
                        }
                    }
                } else {
                    eprintln!("{name}: ok");
                }
            }
            Err(d) => {
                eprint!("{}", d.render_with(handler));
                eprintln!(
                    "{name}: {}",
                    dexl_lang::diag::count(d.len(), "error", "errors")
                );
                status = status.max(1);
                if json {
                    outputs.push(d.to_json());
                }
            }
        }
    }
    if json {
        match outputs.len() {
            0 => {}
            1 => run::print_json(&outputs[0]),
            _ => run::print_json(&serde_json::Value::Array(outputs)),
        }
    }
    ExitCode::from(status)
}

fn fmt(file: &PathBuf, check: bool, handler: &miette::GraphicalReportHandler) -> ExitCode {
    let bytes = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("dexl: cannot read {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let Ok(text) = String::from_utf8(bytes) else {
        eprintln!("dexl: {} is not valid UTF-8", file.display());
        return ExitCode::from(2);
    };
    let name = file.display().to_string();
    match dexl_lang::format_source_named(&name, &text) {
        Ok(out) => {
            if check {
                if out == text {
                    ExitCode::SUCCESS
                } else {
                    eprintln!("{}: not formatted", file.display());
                    ExitCode::from(1)
                }
            } else if out != text {
                match std::fs::write(file, out) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => {
                        eprintln!("dexl: cannot write {}: {e}", file.display());
                        ExitCode::from(2)
                    }
                }
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(d) => {
            eprint!("{}", d.render_with(handler));
            eprintln!(
                "{name}: {}",
                dexl_lang::diag::count(d.len(), "error", "errors")
            );
            ExitCode::from(1)
        }
    }
}
