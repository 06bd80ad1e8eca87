//! `dexl repl [FILE]`: an interactive session on the live world. Every input is a
//! fragment checked in the context of the ones before it and executed on the world
//! as they left it (`interp::Session`), or a `:` command. On a terminal it edits
//! lines with rustyline (history, completion, input that continues while a brace is
//! open, Ctrl-C cancels the line or a running move); from a pipe it reads plainly,
//! with no prompt and no colour, so sessions are testable as transcripts.

use crate::complete::{open_braces, DexlHelper, COMMANDS};
use crate::term;
use dexl_lang::program::Backend;
use dexl_lang::run_error::RunCode;
use dexl_lang::run_error::RunError;
use dexl_runtime::interp::trace::{NullSink, StreamSink, TraceFormat, TraceSink};
use dexl_runtime::interp::{Interpreter, Output, RunOptions, Session};
use rustyline::error::ReadlineError;
use rustyline::history::DefaultHistory;
use rustyline::{Config, Editor};
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The resolved settings of one `dexl repl`.
pub struct ReplConfig<'a> {
    /// A script to load first.
    pub file: Option<&'a Path>,
    /// `--backend`.
    pub backend: Option<Backend>,
    /// `--color`.
    pub color: term::ColorChoice,
}

/// The REPL's state beyond the session: the trace, the inputs counted so far.
struct Repl {
    session: Session,
    sink: Box<dyn TraceSink>,
    trace_path: Option<PathBuf>,
    /// The moves traced so far, for `:plot` and `:replay`.
    moves: Vec<dexl_runtime::interp::report::MoveSummary>,
    inputs: usize,
    color: bool,
    interrupt: Arc<AtomicBool>,
}

/// What a command asks the loop to do next.
enum Next {
    Go,
    Quit,
}

/// Runs the REPL until `:quit`, Ctrl-D or the end of the input.
pub fn repl(cfg: &ReplConfig<'_>) -> ExitCode {
    let tty = std::io::stdin().is_terminal();
    let interrupt = Arc::new(AtomicBool::new(false));
    let mut session = Session::new(RunOptions {
        backend: cfg.backend,
        ..RunOptions::default()
    });
    session.set_interrupt(Arc::clone(&interrupt));
    if tty {
        // Ctrl-C while a move runs raises the flag: the move stops between two
        // steps (at the prompt the line editor reads Ctrl-C as a key).
        let _ = signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&interrupt));
    }
    let mut r = Repl {
        session,
        sink: Box::new(NullSink),
        trace_path: None,
        moves: Vec::new(),
        inputs: 0,
        color: tty && cfg.color.stdout(),
        interrupt,
    };
    if let Some(f) = cfg.file {
        r.load(f);
    }
    if tty {
        r.interactive();
    } else {
        r.piped();
    }
    let _ = r.sink.flush();
    ExitCode::SUCCESS
}

impl Repl {
    fn interactive(&mut self) {
        println!(
            "dexl {} — `:help` lists the commands, Ctrl-D leaves",
            env!("CARGO_PKG_VERSION")
        );
        let config = Config::builder().auto_add_history(false).build();
        let Ok(mut ed) = Editor::<DexlHelper, DefaultHistory>::with_config(config) else {
            // No line editor on this terminal: read it as a pipe.
            return self.piped();
        };
        ed.set_helper(Some(DexlHelper {
            names: self.names(),
        }));
        let history = history_path();
        if let Some(h) = &history {
            let _ = ed.load_history(h);
        }
        loop {
            match ed.readline("dexl> ") {
                Ok(line) => {
                    if line.trim().is_empty() {
                        continue;
                    }
                    let _ = ed.add_history_entry(line.as_str());
                    if let Next::Quit = self.input(&line) {
                        break;
                    }
                    if let Some(h) = ed.helper_mut() {
                        h.names = self.names();
                    }
                }
                Err(ReadlineError::Interrupted) => continue,
                Err(_) => break,
            }
        }
        if let Some(h) = &history {
            if let Some(dir) = h.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            let _ = ed.save_history(h);
        }
    }

    /// Reads inputs from a pipe: an input goes on while a brace is open and over
    /// the indented lines after it (a move's `force`, `until` … clauses), so a
    /// script's text reads as it is written.
    fn piped(&mut self) {
        let stdin = std::io::stdin();
        let mut pending = String::new();
        for line in stdin.lock().lines() {
            let Ok(line) = line else { break };
            let continues = line.starts_with([' ', '\t']) && !line.trim().is_empty();
            if !pending.trim().is_empty()
                && !open_braces(&pending)
                && !continues
                && !pending.trim_start().starts_with(':')
            {
                let input = std::mem::take(&mut pending);
                if let Next::Quit = self.input(&input) {
                    return;
                }
            } else if pending.trim_start().starts_with(':') {
                // A command is one line.
                let input = std::mem::take(&mut pending);
                if let Next::Quit = self.input(&input) {
                    return;
                }
            }
            if pending.trim().is_empty() {
                pending.clear();
            }
            pending.push_str(&line);
            pending.push('\n');
        }
        if !pending.trim().is_empty() {
            self.input(&pending);
        }
    }

    /// One complete input: a command or a fragment.
    fn input(&mut self, text: &str) -> Next {
        let trimmed = text.trim();
        let next = if let Some(cmd) = trimmed.strip_prefix(':') {
            self.command(cmd)
        } else {
            self.fragment(text, None);
            Next::Go
        };
        let _ = std::io::stdout().flush();
        next
    }

    /// Checks and executes `text` (for at most `steps` steps when given).
    fn fragment(&mut self, text: &str, steps: Option<usize>) {
        self.inputs += 1;
        let name = format!("<input:{}>", self.inputs);
        let source = if text.ends_with('\n') {
            text.to_string()
        } else {
            format!("{text}\n")
        };
        if let Err(d) = self.session.check(&name, &source) {
            print!("{}", d.render_with(&term::handler(self.color)));
            return;
        }
        self.execute(steps);
    }

    /// Executes what is pending (and the paused move) and prints what it did.
    fn execute(&mut self, steps: Option<usize>) {
        self.interrupt.store(false, Ordering::Relaxed);
        let out = match steps {
            Some(n) => self.session.step(n, self.sink.as_mut()),
            None => self.session.execute(self.sink.as_mut()),
        };
        self.show(&out);
        if let Some(p) = self.session.paused() {
            if steps.is_none() {
                // Only an interrupt pauses a run without a step budget: cancel.
                self.session.cancel();
                println!(
                    "move {} interrupted at t = {:.3} s after {} of {} steps: the world stays as it was then",
                    p.index + 1,
                    p.t,
                    p.steps,
                    p.planned
                );
            } else {
                println!(
                    "move {} paused at t = {:.3} s after {} of {} steps (`:step N` or `:run` goes on)",
                    p.index + 1,
                    p.t,
                    p.steps,
                    p.planned
                );
            }
        }
    }

    fn show(&mut self, out: &Output) {
        print!("{}", out.report.entries_text());
        if self.trace_path.is_some() {
            self.moves.extend(out.report.moves.iter().cloned());
        }
        if let Some(e) = &out.report.error {
            print!("{}", self.session.render_run_error(e));
        }
    }

    fn load(&mut self, path: &Path) {
        match std::fs::read_to_string(path) {
            Ok(text) => {
                let name = path.display().to_string();
                match self.session.check(&name, &text) {
                    Ok(_) => self.execute(None),
                    Err(d) => print!("{}", d.render_with(&term::handler(self.color))),
                }
            }
            Err(e) => self.error(
                &format!("cannot read {}: {e}", path.display()),
                "check the path",
            ),
        }
    }

    /// A report run on the world as it is, not kept for `:undo`.
    fn query(&mut self, statement: &str) {
        self.inputs += 1;
        let name = format!("<input:{}>", self.inputs);
        match self
            .session
            .eval_transient(&name, &format!("{statement}\n"), self.sink.as_mut())
        {
            Ok(out) => self.show(&out),
            Err(d) => print!("{}", d.render_with(&term::handler(self.color))),
        }
    }

    fn command(&mut self, cmd: &str) -> Next {
        let (word, arg) = match cmd.split_once(char::is_whitespace) {
            Some((w, a)) => (w, a.trim()),
            None => (cmd, ""),
        };
        match word {
            "q" | "quit" | "exit" => return Next::Quit,
            "help" | "h" => {
                for (c, what) in COMMANDS {
                    println!("{c:<22} {what}");
                }
            }
            "load" if !arg.is_empty() => self.load(Path::new(arg)),
            "check" => self.check(),
            "grasp" => self.query("report grasp"),
            "forces" if arg.is_empty() => self.query("report forces"),
            "forces" => self.query(&format!("report forces with {arg}")),
            "pose" if !arg.is_empty() => self.query(&format!("report pose({arg})")),
            "pose" => self.poses(),
            "joints" => self.query("report joints"),
            "step" => {
                let (n, rest) = match arg.split_once(char::is_whitespace) {
                    Some((n, rest)) => (n, rest.trim()),
                    None => (arg, ""),
                };
                let (n, rest) = match n.parse::<usize>() {
                    Ok(n) if n > 0 => (n, rest),
                    _ if n.is_empty() => (1, ""),
                    _ => (1, arg),
                };
                if !rest.is_empty() {
                    self.fragment(rest, Some(n));
                } else if self.session.paused().is_some() {
                    self.execute(Some(n));
                } else {
                    self.error(
                        "no move is paused",
                        "`:step N MOVE` starts a move and stops it after N steps",
                    );
                }
            }
            "run" => self.execute(None),
            "undo" => match self.session.undo() {
                Some(name) => {
                    self.moves.clear();
                    println!("took back {name}")
                }
                None => self.error("nothing to undo", "`:undo` takes back the last statement"),
            },
            "trace" => self.trace(arg),
            "plot" => self.plot(arg),
            "replay" if !arg.is_empty() => self.replay(Path::new(arg)),
            "backend" => match arg {
                "kinematic" => self.session.set_backend(Some(Backend::Kinematic)),
                "styx" => self.session.set_backend(Some(Backend::Styx)),
                "rapier" => self.session.set_backend(Some(Backend::Rapier)),
                "" => println!("backend: {}", backend_name(self.session.backend())),
                other => self.error(
                    &format!("unknown backend `{other}`"),
                    "the backends are kinematic, styx and rapier",
                ),
            },
            "reset" => {
                self.session.reset();
                self.moves.clear();
                println!("the session is empty");
            }
            _ => self.error(
                &format!("unknown command or missing argument: `:{cmd}`"),
                "`:help` lists the commands",
            ),
        }
        Next::Go
    }

    /// `:check`: every move so far, run from the start on the exact kinematic world.
    fn check(&mut self) {
        let Some(program) = self.session.program() else {
            println!("ok: nothing to check yet");
            return;
        };
        let mut interp = Interpreter::new(
            program.clone(),
            RunOptions {
                backend: Some(Backend::Kinematic),
                feasibility_only: true,
                ..RunOptions::default()
            },
        );
        let rep = interp.run(&mut NullSink);
        match &rep.error {
            None => println!(
                "ok: {} statement(s) check; {} move(s) physically feasible",
                program.statements.len(),
                rep.moves_run
            ),
            Some(e) => print!("{}", self.session.render_run_error(e)),
        }
    }

    fn poses(&mut self) {
        let Some(world) = self.session.world() else {
            println!("no object defined yet");
            return;
        };
        for (o, p) in world.program().objects.iter().zip(world.poses()) {
            // `+ 0.0` shows −0 as 0.
            let t = p.translation.vector * 1e3;
            let (r, pi, y) = p.rotation.euler_angles();
            let (r, pi, y) = (r + 0.0, pi + 0.0, y + 0.0);
            println!(
                "{}: at ({:.3}, {:.3}, {:.3}) mm, rpy ({:.3}, {:.3}, {:.3}) deg",
                o.name,
                t.x + 0.0,
                t.y + 0.0,
                t.z + 0.0,
                r.to_degrees(),
                pi.to_degrees(),
                y.to_degrees()
            );
        }
    }

    fn trace(&mut self, arg: &str) {
        if let Err(e) = self.sink.flush() {
            self.error(
                &format!("cannot write the trace: {e}"),
                "check the trace file",
            );
        }
        if arg.is_empty() {
            match &self.trace_path {
                Some(p) => println!("tracing to {}", p.display()),
                None => println!("not tracing (`:trace FILE` starts)"),
            }
            return;
        }
        if arg == "off" {
            self.sink = Box::new(NullSink);
            self.trace_path = None;
            self.moves.clear();
            return;
        }
        let path = PathBuf::from(arg);
        let Some(format) = TraceFormat::from_path(&path) else {
            return self.error(
                &format!("cannot tell the trace format of {arg}"),
                "name it .jsonl or .csv",
            );
        };
        match StreamSink::create(&path, format) {
            Ok(s) => {
                self.sink = Box::new(s);
                self.moves.clear();
                println!("tracing to {arg}");
                self.trace_path = Some(path);
            }
            Err(e) => self.error(&format!("cannot create {arg}: {e}"), "check the folder"),
        }
    }

    fn plot(&mut self, arg: &str) {
        let mut words = arg.split_whitespace();
        let what = words.next().unwrap_or("forces");
        let out = match (words.next(), words.next()) {
            (Some("-o"), Some(f)) => PathBuf::from(f),
            (None, _) => PathBuf::from(format!("{what}.svg")),
            _ => return self.error("cannot read the arguments", "`:plot WHAT [-o FILE]`"),
        };
        let Some(trace) = self.trace_path.clone() else {
            return self.error(
                "there is no trace to plot",
                "`:trace run.jsonl` first, then the moves to plot",
            );
        };
        if let Err(e) = self.sink.flush() {
            return self.error(
                &format!("cannot write the trace: {e}"),
                "check the trace file",
            );
        }
        let Ok(what) = crate::plot::What::parse(what) else {
            return self.error(
                &format!("cannot plot `{what}`"),
                "plot forces, margins, pose, joints or slip",
            );
        };
        let marks: Vec<_> = self.moves.iter().map(crate::plot::MoveMark::of).collect();
        match crate::plot::plot_file(&trace, &marks, &[what], &out) {
            Ok(n) => println!("wrote {} ({n} steps)", out.display()),
            Err(e) => self.error(&e, "trace some moves first; `:trace` says where"),
        }
    }

    /// `:replay FILE`: the moves traced so far as a 3-D replay page.
    fn replay(&mut self, page: &Path) {
        let Some(trace) = self.trace_path.clone() else {
            return self.error(
                "there is no trace to replay",
                "`:trace run.jsonl` first, then the moves to replay",
            );
        };
        if TraceFormat::from_path(&trace) != Some(TraceFormat::JsonLines) {
            return self.error(
                &format!(
                    "`:replay` reads a JSON-lines trace, not {}",
                    trace.display()
                ),
                "`:trace run.jsonl` traces as JSON lines",
            );
        }
        if let Err(e) = self.sink.flush() {
            return self.error(
                &format!("cannot write the trace: {e}"),
                "check the trace file",
            );
        }
        let Some(program) = self.session.program() else {
            return self.error("nothing to replay yet", "define an object and move it");
        };
        let moves = self.moves.iter().map(crate::replay::MoveInfo::of).collect();
        let source = format!("dexl repl, traced to {}", trace.display());
        let written = crate::replay::read_trace(&trace).and_then(|frames| {
            let scene = crate::replay::Scene::build(
                "dexl repl",
                &source,
                program,
                moves,
                &frames.into_records(),
            )?;
            crate::replay::write_page(&scene, page)?;
            Ok(scene.frames())
        });
        match written {
            Ok(n) => println!("wrote {} ({n} frames)", page.display()),
            Err(e) => print!("{}", dexl_lang::run_error::render(&[], &e)),
        }
    }

    fn error(&self, message: &str, help: &str) {
        print!(
            "{}",
            dexl_lang::run_error::render(&[], &RunError::new(RunCode::ReplCommand, message, help))
        );
    }

    /// Names the session has defined, for completion.
    fn names(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(p) = self.session.program() {
            v.extend(p.objects.iter().map(|o| o.name.clone()));
            v.extend(p.fixtures.iter().map(|f| f.name.clone()));
            v.extend(p.hands.iter().map(|h| h.name.clone()));
            for g in &p.grasps {
                v.extend(g.contacts.iter().map(|c| c.name.clone()));
            }
        }
        v.extend(self.session.defined_words());
        v
    }
}

fn backend_name(b: Backend) -> &'static str {
    match b {
        Backend::Kinematic => "kinematic",
        Backend::Styx => "styx",
        Backend::Rapier => "rapier",
    }
}

/// `$XDG_DATA_HOME/dexl/history` (the platform's data directory).
fn history_path() -> Option<PathBuf> {
    dirs::data_dir().map(|d| d.join("dexl").join("history"))
}
