//! `dexl run --replay`, `dexl replay TRACE --script FILE` and the REPL's `:replay`:
//! a run as one self-contained HTML page that shows it in 3-D in a browser. The
//! scene is computed here, at export time: the bodies' shapes and poses from the
//! checked program, every finger's link frames by forward kinematics of the script's
//! hand at the trace's joint values, the contact points, the forces and their cone
//! margins; it is embedded as JSON beside three.js (vendored under `vendor/three/`,
//! embedded with `include_str!`), so the page needs no network. `page.html` and
//! `page.js` draw it; `page.js` also runs the page's self-test (`#selftest`).

mod scene;

pub use scene::{MoveInfo, Scene};

use dexl_lang::run_error::{RunCode, RunError};
use dexl_runtime::interp::trace::{TraceRecord, TraceSink};
use serde_json::Value;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// three.js' core (r185), which the module below imports.
const THREE_CORE: &str = include_str!("../../vendor/three/three.core.min.js");
/// three.js' module build (r185): the WebGL renderer and the rest.
const THREE_MODULE: &str = include_str!("../../vendor/three/three.module.min.js");
/// The page around the scene.
const PAGE: &str = include_str!("page.html");
/// The viewer: builds the three.js scene from the JSON, the slider, play and speed.
const SCRIPT: &str = include_str!("page.js");

/// At most this many frames go into a page (a longer run is thinned evenly, every
/// move's last step kept), so a page stays a few megabytes for any run.
pub const MAX_FRAMES: usize = 1500;

/// One finger of one trace record, as much as the replay needs.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerRec {
    /// Finger (or contact) name.
    pub name: String,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Contact point on the object (m).
    pub point: [f64; 3],
    /// Outward object normal at the contact.
    pub normal: [f64; 3],
    /// Force of the finger on the object (N).
    pub force: [f64; 3],
    /// Friction coefficient.
    pub mu: f64,
    /// μ f_n − |f_t| (N).
    pub margin: f64,
    /// `rolling`, `slipping` or `fixed`.
    pub mode: String,
}

/// One trace record, as much as the replay needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Rec {
    /// Time (s).
    pub t: f64,
    /// Move index in execution order.
    pub step_move: usize,
    /// Position of the moved object (m).
    pub position: [f64; 3],
    /// Its orientation (w, x, y, z).
    pub quaternion: [f64; 4],
    /// The fingers.
    pub fingers: Vec<FingerRec>,
}

impl Rec {
    /// The replay's part of a record the run streams.
    pub fn of(r: &TraceRecord) -> Rec {
        Rec {
            t: r.t,
            step_move: r.step_move,
            position: r.position,
            quaternion: r.quaternion,
            fingers: r
                .fingers
                .iter()
                .map(|f| FingerRec {
                    name: f.name.clone(),
                    q: f.q.clone(),
                    point: f.object_point,
                    normal: f.normal,
                    force: f.force,
                    mu: f.mu,
                    margin: f.margin,
                    mode: f.mode.to_string(),
                })
                .collect(),
        }
    }

    /// A record read back from a JSON-lines trace (`docs/trace.md`); the error
    /// names the first key that is missing or not a finite number.
    pub fn parse(v: &Value) -> Result<Rec, String> {
        fn num(v: &Value, key: &str) -> Result<f64, String> {
            v[key]
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{key}` is missing or not a finite number"))
        }
        fn arr<const N: usize>(v: &Value, key: &str) -> Result<[f64; N], String> {
            let bad = || format!("`{key}` is missing or not {N} finite numbers");
            let a = v[key].as_array().filter(|a| a.len() == N).ok_or_else(bad)?;
            let mut out = [0.0; N];
            for (o, x) in out.iter_mut().zip(a) {
                *o = x.as_f64().filter(|x| x.is_finite()).ok_or_else(bad)?;
            }
            Ok(out)
        }
        if !v.is_object() {
            return Err("the line is not a JSON object".into());
        }
        let fingers = v["fingers"]
            .as_array()
            .ok_or("`fingers` is missing or not a list")?
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let name = f["name"]
                    .as_str()
                    .ok_or_else(|| format!("finger {}: `name` is missing", i + 1))?;
                let at = |e: String| format!("finger `{name}`: {e}");
                let q = f["q"]
                    .as_array()
                    .ok_or_else(|| at("`q` is missing or not a list".into()))?
                    .iter()
                    .map(|x| x.as_f64().filter(|x| x.is_finite()))
                    .collect::<Option<Vec<f64>>>()
                    .ok_or_else(|| at("`q` holds a value that is not a finite number".into()))?;
                Ok(FingerRec {
                    name: name.to_string(),
                    q,
                    point: arr(f, "object_point").map_err(at)?,
                    normal: arr(f, "normal").map_err(at)?,
                    force: arr(f, "force").map_err(at)?,
                    mu: num(f, "mu").map_err(at)?,
                    margin: num(f, "margin").map_err(at)?,
                    mode: f["mode"]
                        .as_str()
                        .ok_or_else(|| at("`mode` is missing".into()))?
                        .to_string(),
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let step_move = v["step_move"]
            .as_u64()
            .ok_or("`step_move` is missing or not a move index")?;
        Ok(Rec {
            t: num(v, "t")?,
            step_move: usize::try_from(step_move).map_err(|_| "`step_move` is too large")?,
            position: arr(v, "position")?,
            quaternion: arr(v, "quaternion")?,
            fingers,
        })
    }
}

/// The frames of a replay: every record while there are fewer than
/// [`MAX_FRAMES`], then every 2nd, 4th … (the stride doubles as the run goes on),
/// always with the last record of every move. Memory stays bounded for any run.
#[derive(Debug)]
pub struct Frames {
    /// Kept records, with whether they are a move's last (never thinned away).
    kept: Vec<(Rec, bool)>,
    /// The latest record when it was not kept: kept if it ends its move.
    pending: Option<Rec>,
    stride: usize,
    seen: usize,
}

impl Default for Frames {
    fn default() -> Frames {
        Frames {
            kept: Vec::new(),
            pending: None,
            stride: 1,
            seen: 0,
        }
    }
}

impl Frames {
    /// No frames yet.
    pub fn new() -> Frames {
        Frames::default()
    }

    /// Adds the next record.
    pub fn push(&mut self, r: Rec) {
        if let Some(prev) = self.pending.take() {
            if prev.step_move != r.step_move {
                self.kept.push((prev, true));
            }
        }
        if self.seen % self.stride == 0 {
            self.kept.push((r, false));
        } else {
            self.pending = Some(r);
        }
        self.seen += 1;
        let thinnable = self.kept.iter().filter(|(_, last)| !last).count();
        if self.kept.len() >= MAX_FRAMES && thinnable > MAX_FRAMES / 2 {
            let mut i = 0;
            self.kept.retain(|(_, last)| {
                let keep = *last || i % 2 == 0;
                if !*last {
                    i += 1;
                }
                keep
            });
            self.stride *= 2;
        }
    }

    /// Records seen so far.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// The kept records in time order, the last record of the run among them.
    pub fn into_records(mut self) -> Vec<Rec> {
        if let Some(p) = self.pending.take() {
            self.kept.push((p, true));
        }
        self.kept.into_iter().map(|(r, _)| r).collect()
    }
}

/// A trace sink that keeps the replay's frames of a run.
#[derive(Debug, Default)]
pub struct ReplaySink(pub Frames);

impl TraceSink for ReplaySink {
    fn record(&mut self, r: &TraceRecord) -> std::io::Result<()> {
        self.0.push(Rec::of(r));
        Ok(())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A trace sink that passes every record to a sink and, when there is one, to a
/// replay's frames.
pub struct Also<'a>(pub &'a mut dyn TraceSink, pub Option<&'a mut ReplaySink>);

impl TraceSink for Also<'_> {
    fn record(&mut self, r: &TraceRecord) -> std::io::Result<()> {
        if let Some(s) = &mut self.1 {
            s.record(r)?;
        }
        self.0.record(r)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.0.finish()
    }
}

/// A replay error: its code and message (rendered as a diagnostic by the caller).
pub fn error(code: RunCode, message: impl Into<String>, help: impl Into<String>) -> RunError {
    RunError::new(code, message, help)
}

/// Reads the frames of a JSON-lines trace; a line that is not a record is a
/// `dexl::replay::trace` error naming the file, the line and what is wrong.
pub fn read_trace(path: &Path) -> Result<Frames, RunError> {
    let file = std::fs::File::open(path).map_err(|e| {
        error(
            RunCode::ReplayTrace,
            format!("cannot read the trace {}: {e}", path.display()),
            "give the JSON-lines trace `dexl run --trace FILE.jsonl` wrote",
        )
    })?;
    let mut frames = Frames::new();
    let bad = |line: usize, what: String| {
        error(
            RunCode::ReplayTrace,
            format!("{}:{line}: not a trace record: {what}", path.display()),
            "a replay reads the JSON-lines trace of `dexl run --trace FILE.jsonl` (docs/trace.md)",
        )
    };
    let mut last_t = f64::NEG_INFINITY;
    for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| bad(i + 1, e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(&line).map_err(|e| bad(i + 1, e.to_string()))?;
        let r = Rec::parse(&v).map_err(|e| bad(i + 1, e))?;
        if r.t < last_t {
            return Err(bad(
                i + 1,
                format!("its time {} s is before the previous record's", r.t),
            ));
        }
        last_t = r.t;
        frames.push(r);
    }
    if frames.seen() == 0 {
        return Err(error(
            RunCode::ReplayTrace,
            format!("the trace {} holds no record", path.display()),
            "trace a run with at least one move: `dexl run FILE --trace run.jsonl`",
        ));
    }
    Ok(frames)
}

/// The moves of `dexl run --json`'s report (`moves`), for `dexl replay --report`.
pub fn read_report_moves(path: &Path) -> Result<Vec<MoveInfo>, RunError> {
    let bad = |what: String| {
        error(
            RunCode::ReplayTrace,
            format!("cannot read the report {}: {what}", path.display()),
            "give the JSON report `dexl run FILE --json` printed",
        )
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    v["moves"]
        .as_array()
        .ok_or_else(|| bad("it has no `moves` list".into()))?
        .iter()
        .map(|m| MoveInfo::parse(m).map_err(&bad))
        .collect()
}

/// Writes `scene` as a page to `out`.
pub fn write_page(scene: &Scene, out: &Path) -> Result<(), RunError> {
    std::fs::write(out, page(scene.json())).map_err(|e| {
        error(
            RunCode::ReplayWrite,
            format!("cannot write {}: {e}", out.display()),
            "check the folder and the name of the page",
        )
    })
}

/// The page for the scene `scene` (JSON): the template with the scene, three.js and
/// the viewer in place of its markers.
pub fn page(scene: &Value) -> String {
    // `<` as `\u003c`: no text of the scene (a stop reason `fz < 3 N`, a name)
    // can end its `<script>` element.
    let json = scene.to_string().replace('<', "\\u003c");
    let mut out = String::with_capacity(PAGE.len() + json.len() + THREE_CORE.len() * 2);
    let mut rest = PAGE;
    for (marker, text) in [
        ("@@SCENE@@", json.as_str()),
        ("@@THREE_CORE@@", THREE_CORE),
        ("@@THREE_MODULE@@", THREE_MODULE),
        ("@@SCRIPT@@", SCRIPT),
    ] {
        // The markers are in the template, in this order (a test checks it).
        let (head, tail) = rest.split_once(marker).unwrap_or((rest, ""));
        out.push_str(head);
        out.push_str(text);
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// The settings of one `dexl replay`.
pub struct ReplayArgs<'a> {
    /// The JSON-lines trace.
    pub trace: &'a Path,
    /// `--script`: the script that wrote it (default: the trace's name with `.dex`).
    pub script: Option<&'a Path>,
    /// `--report`: the run's JSON report, for the moves' kinds and stop reasons.
    pub report: Option<&'a Path>,
    /// `-o`: the page to write.
    pub output: &'a Path,
    /// Whether diagnostics are coloured.
    pub color: bool,
}

/// `dexl replay TRACE --script FILE -o PAGE`: exit 0 with the page written, 1 when
/// the script does not check, 2 when a file cannot be read or written or is not
/// what it should be (every refusal a coded diagnostic).
pub fn command(a: &ReplayArgs<'_>) -> ExitCode {
    match replay_trace(a) {
        Ok(frames) => {
            crate::out::errln!("{}: {frames} frames", a.output.display());
            ExitCode::SUCCESS
        }
        Err((e, status)) => {
            crate::out::err!("{}", dexl_lang::run_error::render(&[], &e));
            ExitCode::from(status)
        }
    }
}

fn replay_trace(a: &ReplayArgs<'_>) -> Result<usize, (RunError, u8)> {
    let script: PathBuf = match a.script {
        Some(s) => s.to_path_buf(),
        None => a.trace.with_extension("dex"),
    };
    let bytes = std::fs::read(&script).map_err(|e| {
        let given = if a.script.is_some() {
            ""
        } else {
            " (no --script given: the trace's name with .dex)"
        };
        (
            error(
                RunCode::ReplayScript,
                format!("cannot read the script {}{given}: {e}", script.display()),
                "give the script that wrote the trace: `dexl replay TRACE --script FILE.dex`",
            ),
            2,
        )
    })?;
    let name = script.display().to_string();
    let program = dexl_lang::check_bytes(&name, &bytes).map_err(|d| {
        crate::out::err!("{}", d.render_with(&crate::term::handler(a.color)));
        (
            error(
                RunCode::ReplayScript,
                format!(
                    "the script {name} does not check ({})",
                    dexl_lang::diag::count(d.len(), "error", "errors")
                ),
                "replay a trace with the script that wrote it, as it was then",
            ),
            1,
        )
    })?;
    let frames = read_trace(a.trace).map_err(|e| (e, 2))?;
    let moves = match a.report {
        Some(r) => read_report_moves(r).map_err(|e| (e, 2))?,
        None => Vec::new(),
    };
    let source = format!(
        "dexl replay {} --script {name}{}",
        a.trace.display(),
        a.report
            .map(|r| format!(" --report {}", r.display()))
            .unwrap_or_default()
    );
    let scene = Scene::build(&name, &source, &program, moves, &frames.into_records())
        .map_err(|e| (e, 2))?;
    write_page(&scene, a.output).map_err(|e| (e, 2))?;
    Ok(scene.frames())
}

#[cfg(test)]
mod tests;
