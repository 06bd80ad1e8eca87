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
    about = "Task-level programming of multi-fingered hands"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
    /// rapier3d-f64 physics: the object dynamic, force-controlled fingertips.
    Rapier,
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
    match cli.command {
        Command::Check { files, json } => check(&files, json),
        Command::Fmt { file, check } => fmt(&file, check),
        Command::Run {
            file,
            backend,
            json,
            trace,
        } => run::run(&run::RunConfig {
            file: &file,
            backend: backend.map(|b| match b {
                BackendArg::Kinematic => dexl_lang::program::Backend::Kinematic,
                BackendArg::Rapier => dexl_lang::program::Backend::Rapier,
                BackendArg::Styx => dexl_lang::program::Backend::Styx,
            }),
            json,
            trace: trace.as_deref(),
        }),
    }
}

fn check(files: &[PathBuf], json: bool) -> ExitCode {
    let mut status = 0u8;
    let mut programs = Vec::new();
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
                if let Some(d) = run::feasibility(&p, &name, &text) {
                    eprint!("{d}");
                    eprintln!("{name}: physically infeasible");
                    status = status.max(1);
                } else if json {
                    programs.push(p);
                } else {
                    eprintln!("{name}: ok");
                }
            }
            Err(d) => {
                eprint!("{}", d.render());
                eprintln!("{name}: {} error(s)", d.len());
                status = status.max(1);
            }
        }
    }
    if json {
        let out = if programs.len() == 1 {
            serde_json::to_string_pretty(&programs[0])
        } else {
            serde_json::to_string_pretty(&programs)
        };
        match out {
            Ok(s) => {
                let _ =
                    std::io::Write::write_all(&mut std::io::stdout().lock(), (s + "\n").as_bytes());
            }
            Err(e) => {
                eprintln!("dexl: cannot serialise the program: {e}");
                return ExitCode::from(2);
            }
        }
    }
    ExitCode::from(status)
}

fn fmt(file: &PathBuf, check: bool) -> ExitCode {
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
    match dexl_lang::format_source(&text) {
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
            eprint!("{}", d.render());
            ExitCode::from(1)
        }
    }
}
