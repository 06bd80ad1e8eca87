//! What a run tells its user: the per-move summary, `report grasp` (rank of G, force
//! closure and prehensility, Murray 1989 §2; Montana's stability and manipulability for
//! two-finger grasps), `report forces` by any method (Barkat & Lallemand 1994, the Karlsruhe paper
//! §5–6), expectations, and the text and JSON forms of all of it. JSON keys are SI
//! with the unit in the name.

use super::analysis::GraspState;
use super::error::RunError;
use crate::contact::Contact;
use crate::grasp::{
    force_closure, ContactLimits, GfoProblem, GripMatrix, MinNormalMethod, MinNormalSolver,
};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{
    self, ExpectCheck, ForceSpec, Measured, MoveKind, Program, ReportKind, Span,
};
use dexl_lang::run_error::RunCode;
use serde::Serialize;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// The joint values of one finger, for `report joints`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FingerJoints {
    /// Hand name.
    pub hand: String,
    /// Finger name.
    pub name: String,
    /// Joint values (rad or m).
    pub q: Vec<f64>,
    /// Which joints are prismatic (their values in m).
    pub prismatic: Vec<bool>,
}

/// A body's pose at the end of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BodyPose {
    /// Body name.
    pub name: String,
    /// Position (m).
    pub position_m: [f64; 3],
    /// Orientation (w, x, y, z).
    pub quaternion_wxyz: [f64; 4],
}

impl BodyPose {
    /// The pose of `name`.
    pub fn new(name: &str, p: &Pose) -> Self {
        let q = p.rotation.quaternion();
        Self {
            name: name.to_string(),
            position_m: p.translation.vector.into(),
            quaternion_wxyz: [q.w, q.i, q.j, q.k],
        }
    }
}

/// Why a move stopped. Renders (and serialises) as the text the summary shows.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The motion ran to its end.
    Completed,
    /// The condition held; the atoms that made it hold, in the condition's order.
    Held(Vec<Held>),
    /// A guarded move's motion ended before its condition held, and `or timeout`
    /// accepted that.
    MotionEnded {
        /// The accepted timeout (s).
        timeout_s: f64,
    },
}

/// An atom of a stop condition that held.
#[derive(Debug, Clone, PartialEq)]
pub enum Held {
    /// `slip(…)`: this contact slipped.
    Slip {
        /// The contact's name.
        contact: std::sync::Arc<str>,
    },
    /// `timeout T`: the move lasted T.
    Timeout {
        /// T (s).
        duration_s: f64,
    },
    /// Any other atom, as written with its threshold: `contact(peg, table)`,
    /// `fz > 300 mN`.
    Atom(std::sync::Arc<str>),
}

impl StopReason {
    /// The contacts whose slip stopped the move.
    pub fn slipped(&self) -> Vec<&str> {
        match self {
            StopReason::Held(atoms) => atoms
                .iter()
                .filter_map(|a| match a {
                    Held::Slip { contact } => Some(&**contact),
                    _ => None,
                })
                .collect(),
            _ => Vec::new(),
        }
    }
}

impl std::fmt::Display for Held {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Held::Slip { contact } => write!(f, "slip({contact})"),
            Held::Timeout { duration_s } => write!(f, "timeout {duration_s:.3} s"),
            Held::Atom(s) => f.write_str(s),
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Completed => f.write_str("completed"),
            StopReason::Held(atoms) => {
                for (i, a) in atoms.iter().enumerate() {
                    if i > 0 {
                        f.write_str(" and ")?;
                    }
                    write!(f, "{a}")?;
                }
                Ok(())
            }
            StopReason::MotionEnded { timeout_s } => write!(
                f,
                "timeout {timeout_s:.3} s: the motion ended without the condition"
            ),
        }
    }
}

impl Serialize for StopReason {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// One move as it ran.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MoveSummary {
    /// Index in execution order.
    pub index: usize,
    /// `FREE_MOVE`, `GUARDED_MOVE` or `COMPLIANT_MOVE`.
    pub kind: &'static str,
    /// The moved object.
    pub object: String,
    /// Task calls that led here, outermost first.
    pub tasks: Vec<String>,
    /// Start time (s).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// Planned duration of the motion (s).
    pub planned_s: f64,
    /// Why it stopped: `completed`, the condition that held, `timeout …`, `slip(f2)`.
    pub stop: StopReason,
    /// Object position at the end (m).
    pub final_position_m: [f64; 3],
    /// Smallest friction-cone margin over the move (N) and its contact.
    pub worst_margin_n: Option<f64>,
    /// The contact with the smallest margin.
    pub worst_margin_contact: Option<String>,
    /// Largest environment force on the object (N).
    pub max_env_force_n: f64,
    /// Simulation steps.
    pub steps: usize,
    /// Plan versus physics, on a dynamic backend.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physics: Option<Box<super::physics::PhysicsSummary>>,
    /// Tracking errors on Styx (Murray 1989 §4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub styx: Option<Box<crate::backend::styx::StyxTracking>>,
    /// Span of the move in the script.
    #[serde(skip)]
    pub span: Span,
}

impl MoveSummary {
    /// An empty summary of move `m` of `program` starting at `t`.
    pub fn new(program: &Program, index: usize, m: &program::Move, t: f64, planned: f64) -> Self {
        Self {
            index,
            kind: match m.kind {
                MoveKind::Free => "FREE_MOVE",
                MoveKind::Guarded => "GUARDED_MOVE",
                MoveKind::Compliant => "COMPLIANT_MOVE",
            },
            object: program[m.object].name.clone(),
            tasks: m.call_stack.iter().map(|c| c.task.clone()).collect(),
            start_s: t,
            end_s: t,
            planned_s: planned,
            stop: StopReason::Completed,
            final_position_m: [0.0; 3],
            worst_margin_n: None,
            worst_margin_contact: None,
            max_env_force_n: 0.0,
            steps: 0,
            physics: None,
            styx: None,
            span: m.span,
        }
    }
}

/// An `expect` that was evaluated.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ExpectOutcome {
    /// Whether it held.
    pub passed: bool,
    /// What was checked, in words.
    pub check: String,
    /// The measured value (SI), for quantity checks.
    pub measured: Option<f64>,
    /// Span.
    #[serde(skip)]
    pub span: Span,
}

/// One line of the run's story, in execution order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// `moves[i]`.
    Move(usize),
    /// `reports[i]`.
    Report(usize),
    /// `expects[i]`.
    Expect(usize),
}

/// [`RunReport::json`]: the run's JSON document, its keys in alphabetical order.
#[derive(Debug, Serialize)]
pub struct RunJson<'a> {
    /// Backend name.
    pub backend: &'a str,
    /// The error that stopped the run: code, message, help, `t_s`, span.
    pub error: Option<Value>,
    /// Evaluated expectations.
    pub expects: &'a [ExpectOutcome],
    /// [`RunReport::failed_trials`].
    pub failed_trials: usize,
    /// Object poses at the end.
    pub final_poses: &'a [BodyPose],
    /// The moves, in order.
    pub moves: &'a [MoveSummary],
    /// `report` statements' results, in order.
    pub reports: &'a [Value],
    /// `ok` when every move and expectation succeeded, else `failed`.
    pub status: &'static str,
    /// Steps simulated.
    pub steps: usize,
    /// The areas derived by sweeps before the run, when there were any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweeps: Option<Vec<Value>>,
    /// Simulated time at the end (s).
    pub t_end_s: f64,
}

/// Everything a run did.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Moves, reports and expectations in the order they ran (deferred `final`
    /// expectations are not listed: they come last).
    pub order: Vec<Entry>,
    /// Backend name.
    pub backend: String,
    /// The moves, in order (none kept by a `feasibility_only` run, which only
    /// counts them in [`RunReport::moves_run`]).
    pub moves: Vec<MoveSummary>,
    /// Moves completed.
    pub moves_run: usize,
    /// `report` statements' results, in order.
    pub reports: Vec<Value>,
    /// Evaluated expectations.
    pub expects: Vec<ExpectOutcome>,
    /// Object poses at the end.
    pub final_poses: Vec<BodyPose>,
    /// Simulated time at the end (s).
    pub t_end_s: f64,
    /// Steps simulated.
    pub steps: usize,
    /// The error that stopped the run, if any.
    pub error: Option<RunError>,
}

impl RunReport {
    /// Whether every move and expectation succeeded.
    pub fn ok(&self) -> bool {
        self.error.is_none() && self.expects.iter().all(|e| e.passed)
    }

    /// Trials (`with backend` blocks) that a physical failure ended: the run goes
    /// on after them, and its final line says how many there were.
    pub fn failed_trials(&self) -> usize {
        self.reports
            .iter()
            .filter(|r| r["kind"] == "trial_failed")
            .count()
    }

    /// The run as one JSON document, to be serialised as it is written (the
    /// moves of a long script are not built into a tree of values first).
    pub fn json(&self) -> RunJson<'_> {
        RunJson {
            backend: &self.backend,
            error: self.error.as_ref().map(|e| {
                json!({
                    "code": e.code,
                    "message": e.message,
                    "help": e.help,
                    "t_s": e.t,
                    "span": e.span.map(|s| json!({"file": s.file, "start": s.start, "end": s.end})),
                })
            }),
            expects: &self.expects,
            failed_trials: self.failed_trials(),
            final_poses: &self.final_poses,
            moves: &self.moves,
            reports: &self.reports,
            status: if self.ok() { "ok" } else { "failed" },
            steps: self.steps,
            sweeps: None,
            t_end_s: self.t_end_s,
        }
    }

    /// What a session prints after a fragment: one line per move, the reports and
    /// the expectations, in the order they ran (no poses, no closing line).
    pub fn entries_text(&self) -> String {
        let mut s = String::new();
        self.entry_lines(&mut s);
        self.final_expect_lines(&mut s);
        s
    }

    /// The `expect final …` lines, evaluated after the last statement: the
    /// expectations that have no place in [`RunReport::order`].
    fn final_expect_lines(&self, s: &mut String) {
        let listed = self
            .order
            .iter()
            .filter(|e| matches!(e, Entry::Expect(_)))
            .count();
        for e in self.expects.iter().skip(listed) {
            expect_line(s, e);
        }
    }

    fn entry_lines(&self, s: &mut String) {
        for entry in &self.order {
            match *entry {
                Entry::Move(i) => {
                    let m = &self.moves[i];
                    let margin = match (&m.worst_margin_n, &m.worst_margin_contact) {
                        (Some(v), Some(c)) => format!(", worst margin {} N ({c})", fixed(*v, 3)),
                        _ => String::new(),
                    };
                    let _ = writeln!(
                        s,
                        "move {:>2} {:<14} {:>7.3} s → {:>7.3} s  {}{}",
                        m.index + 1,
                        m.kind,
                        m.start_s,
                        m.end_s,
                        m.stop,
                        margin
                    );
                    if let Some(p) = &m.physics {
                        s.push_str(&render_physics(p));
                    }
                    if let Some(t) = &m.styx {
                        s.push_str(&render_styx(t));
                    }
                }
                Entry::Report(i) => s.push_str(&render_report(&self.reports[i])),
                Entry::Expect(i) => expect_line(s, &self.expects[i]),
            }
        }
    }

    /// The human summary: one line per move, the reports, the final poses.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        self.entry_lines(&mut s);
        for p in &self.final_poses {
            let [x, y, z] = p.position_m;
            let _ = writeln!(
                s,
                "final pose of {}: ({}, {}, {}) mm",
                p.name,
                fixed(x * 1e3, 3),
                fixed(y * 1e3, 3),
                fixed(z * 1e3, 3)
            );
        }
        self.final_expect_lines(&mut s);
        let trials = match self.failed_trials() {
            0 => String::new(),
            n => format!(
                "; {} ended by a physical failure",
                dexl_lang::diag::count(n, "trial", "trials")
            ),
        };
        let _ = writeln!(
            s,
            "{} after {:.3} s ({}, {} backend{trials})",
            if self.ok() { "ok" } else { "failed" },
            self.t_end_s,
            dexl_lang::diag::count(self.steps, "step", "steps"),
            self.backend
        );
        s
    }
}

/// `v` with `digits` decimals; a value that rounds to zero prints without a
/// sign (`0.000`, not `-0.000`).
pub fn fixed(v: f64, digits: usize) -> String {
    let t = format!("{v:.digits$}");
    match t.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => t,
    }
}

/// [`fixed`] without trailing zeros: `15`, `0.15`, `0.001` (as a script writes them).
pub fn trimmed(v: f64, digits: usize) -> String {
    let t = fixed(v, digits);
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

fn render_report(r: &Value) -> String {
    let mut s = String::new();
    match r["kind"].as_str() {
        Some("tracking") => s.push_str(&super::tracking::render(r)),
        Some("trial_failed") => {
            let _ = writeln!(
                s,
                "move {:>2} failed in its `with backend` block at {:.3} s: {}: {}",
                r["move"],
                r["t_s"].as_f64().unwrap_or(f64::NAN),
                r["code"].as_str().unwrap_or("?"),
                r["message"].as_str().unwrap_or("?")
            );
        }
        Some("grasp") => {
            let _ =
                writeln!(
                s,
                "grasp of {}: rank G = {}, {} internal forces, force closure {}, prehensile {}{}",
                r["object"].as_str().unwrap_or("?"),
                r["rank"],
                r["internal_dim"],
                if r["force_closure"].as_bool() == Some(true) { "yes" } else { "no" },
                if r["prehensile"].as_bool() == Some(true) { "yes" } else { "no" },
                r["closure_margin"]
                    .as_f64()
                    .map(|m| format!(" (margin {m:.4})"))
                    .unwrap_or_default(),
            );
            if let Some(st) = r.get("stability").filter(|st| st["analysed"] == false) {
                let _ = writeln!(
                    s,
                    "  Montana: not analysed: {}",
                    st["reason"].as_str().unwrap_or("?")
                );
            } else if let Some(st) = r.get("stability") {
                let _ = writeln!(
                    s,
                    "  Montana: {} (max Re λ = {:.4e}), rigid-body modes {}, manipulability {:.4} 1/m",
                    st["class"].as_str().unwrap_or("?"),
                    st["measure"].as_f64().unwrap_or(f64::NAN),
                    st["reduced"].as_str().unwrap_or("?"),
                    r["manipulability"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        Some("forces") => {
            let objective = match (r["objective_N"].as_f64(), r["objective_rad2"].as_f64()) {
                (Some(o), _) => format!(", objective {o:.4} N"),
                (None, Some(o)) => format!(", objective {o:.4e} rad²"),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "forces by {}: {}{}",
                r["method"].as_str().unwrap_or("?"),
                r["status"].as_str().unwrap_or("?"),
                objective
            );
            if let Some(why) = r["reason"].as_str() {
                let _ = writeln!(s, "  {why}");
            }
            if let Some(x) = r.get("violation") {
                let who = x["contact"].as_str().unwrap_or("");
                let _ = writeln!(
                    s,
                    "  violates {}{} by {:.4e}",
                    if who.is_empty() {
                        String::new()
                    } else {
                        format!("`{who}`'s ")
                    },
                    x["constraint"].as_str().unwrap_or("?"),
                    x["amount"].as_f64().unwrap_or(f64::NAN)
                );
            }
            let contacts: Vec<&Value> = r["contacts"].as_array().into_iter().flatten().collect();
            // One table: the name column as wide as the longest name.
            let w = contacts
                .iter()
                .map(|c| c["name"].as_str().unwrap_or("?").chars().count())
                .max()
                .unwrap_or(0)
                .max(4);
            let num = |v: &Value| fixed(v.as_f64().unwrap_or(f64::NAN), 4);
            for c in contacts {
                let _ = writeln!(
                    s,
                    "  {:<w$} normal {:>8} N  tangential {:>8} N  margin {:>8} N",
                    c["name"].as_str().unwrap_or("?"),
                    num(&c["normal_N"]),
                    num(&c["tangential_N"]),
                    num(&c["margin_N"]),
                );
            }
            if let Some(sq) = r["squeeze_N"].as_array() {
                let v: Vec<String> = sq
                    .iter()
                    .map(|x| fixed(x.as_f64().unwrap_or(f64::NAN), 4))
                    .collect();
                let _ = writeln!(
                    s,
                    "  internal (pairwise squeeze) forces: ({}) N",
                    v.join(", ")
                );
            }
            if let Some(b) = r.get("barkat") {
                // Per joint: prismatic S in N, δq in mm; revolute S in N·m, δq in deg.
                let joints: Vec<(&str, bool)> = b["joints"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|j| {
                        (
                            j["finger"].as_str().unwrap_or("?"),
                            j["prismatic"].as_bool() == Some(true),
                        )
                    })
                    .collect();
                let row = |key: &str, unit: fn(bool) -> (&'static str, f64)| -> String {
                    b[key]
                        .as_array()
                        .into_iter()
                        .flatten()
                        .enumerate()
                        .map(|(i, v)| {
                            let (name, prismatic) = joints.get(i).copied().unwrap_or(("?", false));
                            let (u, k) = unit(prismatic);
                            format!(
                                "{name} {} {u}",
                                fixed(v.as_f64().unwrap_or(f64::NAN) * k, 4)
                            )
                        })
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let _ = writeln!(
                    s,
                    "  securing efforts S: {}",
                    row("securing", |p| if p { ("N", 1.0) } else { ("N·m", 1.0) })
                );
                let _ = writeln!(
                    s,
                    "  joint variations δq: {}",
                    row("delta_q", |p| if p {
                        ("mm", 1e3)
                    } else {
                        ("deg", 180.0 / std::f64::consts::PI)
                    })
                );
            }
        }
        Some("pose") => {
            let p = &r["position_m"];
            let mm = |v: &Value| fixed(v.as_f64().unwrap_or(f64::NAN) * 1e3, 3);
            let _ = writeln!(
                s,
                "pose of {}: ({}, {}, {}) mm",
                r["body"].as_str().unwrap_or("?"),
                mm(&p[0]),
                mm(&p[1]),
                mm(&p[2])
            );
        }
        Some("joints") => {
            for f in r["fingers"].as_array().into_iter().flatten() {
                let prismatic = |i: usize| f["prismatic"][i].as_bool().unwrap_or(false);
                let values = f["q"].as_array().cloned().unwrap_or_default();
                let any_prismatic = (0..values.len()).any(prismatic);
                let q: Vec<String> = values
                    .iter()
                    .enumerate()
                    .map(|(i, x)| {
                        let x = x.as_f64().unwrap_or(f64::NAN);
                        match (any_prismatic, prismatic(i)) {
                            (false, _) => fixed(x.to_degrees(), 2),
                            (true, false) => format!("{} deg", fixed(x.to_degrees(), 2)),
                            (true, true) => format!("{} mm", fixed(x * 1e3, 3)),
                        }
                    })
                    .collect();
                let _ = writeln!(
                    s,
                    "joints of {}: ({}){}",
                    f["name"].as_str().unwrap_or("?"),
                    q.join(", "),
                    if any_prismatic { "" } else { " deg" }
                );
            }
        }
        _ => {}
    }
    s
}

/// [`si`] for a quantity of `program`: a prismatic joint's value reads in mm.
pub fn si_in(program: &Program, v: f64, q: &Measured) -> String {
    if let Measured::JointValue { joint } = q {
        if program[*joint].kind == program::JointKind::Prismatic {
            return format!("{:.3} mm", v * 1e3);
        }
    }
    si(v, q)
}

/// A value of `q` in the unit the script wrote it in, or else as [`si_in`] shows it.
pub fn shown_in(
    program: &Program,
    v: f64,
    q: &Measured,
    unit: Option<&program::WrittenUnit>,
) -> String {
    match unit {
        Some(u) => u.show(v),
        None => si_in(program, v, q),
    }
}

/// How a measured quantity reads in a message.
pub fn measured_name(program: &Program, q: &Measured) -> String {
    use program::{Axis, FingerForcePart, WrenchComponent as C};
    match q {
        Measured::ObjectWrench { component } => match component {
            C::Fx => "fx",
            C::Fy => "fy",
            C::Fz => "fz",
            C::Mx => "mx",
            C::My => "my",
            C::Mz => "mz",
        }
        .to_string(),
        Measured::FingerForce { contact, part } => format!(
            "{}.{}",
            program[*contact].name,
            match part {
                FingerForcePart::Normal => "normal",
                FingerForcePart::Tangential => "tangential",
                FingerForcePart::Magnitude => "force",
            }
        ),
        Measured::JointValue { joint } => format!("joint({})", program.joint_name(*joint)),
        Measured::Distance { a, b } => {
            format!("distance({}, {})", program.name_of(*a), program.name_of(*b))
        }
        Measured::Depth { a, b } => {
            format!("depth({}, {})", program.name_of(*a), program.name_of(*b))
        }
        Measured::Position { body, axis } => format!(
            "pose({}).{}",
            program.name_of(*body),
            match axis {
                Axis::X => "x",
                Axis::Y => "y",
                Axis::Z => "z",
            }
        ),
    }
}

/// An SI value of the quantity `q` in the unit a user reads best.
pub fn si(v: f64, q: &Measured) -> String {
    use program::WrenchComponent as C;
    match q {
        Measured::ObjectWrench {
            component: C::Fx | C::Fy | C::Fz,
        }
        | Measured::FingerForce { .. } => {
            format!("{} N", trimmed(v, 4))
        }
        Measured::ObjectWrench { .. } => format!("{} N·mm", trimmed(v * 1e3, 3)),
        Measured::JointValue { .. } => format!("{:.3} deg", v.to_degrees()),
        Measured::Distance { .. } | Measured::Depth { .. } | Measured::Position { .. } => {
            format!("{:.3} mm", v * 1e3)
        }
    }
}

/// Runs a `report` statement.
pub fn report(
    program: &Program,
    r: &program::Report,
    grasp: Option<&GraspState<'_>>,
    poses: &[Pose],
    joints: Vec<FingerJoints>,
    tracked: &[(usize, crate::backend::styx::StyxTracking)],
) -> Result<Value, RunError> {
    let need_grasp = || {
        RunError::new(
            RunCode::NoGrasp,
            "this report needs a grasp",
            "write a `grasp` before it",
        )
    };
    match &r.kind {
        ReportKind::Grasp => {
            let state = grasp.ok_or_else(need_grasp)?;
            let (gi, contacts) = (state.grasp, state.contacts);
            super::forces::refuse_sliding(contacts, None, r.span)?;
            // Only the rank and dim ker G are reported: the basis does not matter.
            let grip = GripMatrix::new_qr(contacts);
            let closure = force_closure(contacts).map_err(|e| {
                RunError::new(RunCode::GraspClosure, e.to_string(), "check the contacts")
            })?;
            let mut v = json!({
                "kind": "grasp",
                "object": program[program.grasps[gi].object].name,
                // An array as in every report (here without forces).
                "contacts": contacts.iter().map(|c| json!({
                    "name": c.name,
                    "model": format!("{:?}", c.model),
                    "mu": c.mu,
                })).collect::<Vec<_>>(),
                "rank": grip.rank,
                "internal_dim": grip.internal_dim(),
                "force_closure": closure.force_closure,
                "closure_margin": closure.margin,
                "prehensile": closure.prehensile,
            });
            if let Some(m) = state.montana() {
                if m["analysed"] == true {
                    v["manipulability"] = m["manipulability"].clone();
                }
                v["stability"] = m;
            }
            Ok(v)
        }
        ReportKind::Forces { method } => {
            let state = grasp.ok_or_else(need_grasp)?;
            let spec = method.clone().unwrap_or(ForceSpec::MinNormal);
            super::forces::refuse_sliding(state.contacts, Some(&spec), r.span)?;
            Ok(state.forces(&spec))
        }
        ReportKind::Pose { body } => {
            let p = match *body {
                program::BodyRef::Object(o) => poses[o.index()],
                program::BodyRef::Fixture(f) => program[f].pose.to_pose(),
                program::BodyRef::Contact(_) => {
                    return Err(RunError::new(
                        RunCode::NameKind,
                        "a fingertip has no pose of its own to report",
                        "report the grasped object's pose",
                    ))
                }
            };
            let body = program.name_of(*body);
            let b = BodyPose::new(body, &p);
            Ok(
                json!({"kind": "pose", "body": body, "position_m": b.position_m, "quaternion_wxyz": b.quaternion_wxyz}),
            )
        }
        ReportKind::Joints => Ok(json!({
            "kind": "joints",
            "fingers": joints,
        })),
        ReportKind::Tracking => Ok(super::tracking::json(tracked)),
    }
}

/// `expect force_closure | prehensile | feasible` on the active grasp.
pub fn grasp_property(
    contacts: &[Contact],
    limits: &[ContactLimits],
    check: &ExpectCheck,
    w: &Wrench,
) -> Result<(bool, String), RunError> {
    if contacts.is_empty() {
        return Err(RunError::new(
            RunCode::NoGrasp,
            "this expectation needs a grasp",
            "write a `grasp` before it",
        ));
    }
    let closure = || {
        force_closure(contacts)
            .map_err(|e| RunError::new(RunCode::GraspClosure, e.to_string(), "check the contacts"))
    };
    Ok(match check {
        ExpectCheck::ForceClosure => (closure()?.force_closure, "force closure".to_string()),
        ExpectCheck::Prehensile => (closure()?.prehensile, "prehensile".to_string()),
        _ => {
            let grip = GripMatrix::new(contacts);
            let ok = MinNormalSolver::new(MinNormalMethod::Auto)
                .solve(&GfoProblem {
                    contacts,
                    grip: &grip,
                    limits,
                    wrench: *w,
                })
                .is_ok();
            (ok, "feasible".to_string())
        }
    })
}

fn expect_line(s: &mut String, e: &ExpectOutcome) {
    let _ = writeln!(
        s,
        "expect {}: {}",
        e.check,
        if e.passed { "ok" } else { "FAILED" }
    );
}

/// The plan-versus-physics lines of a move on a dynamic backend.
fn render_physics(p: &super::physics::PhysicsSummary) -> String {
    let mut s = String::new();
    if let (Some(t), Some(d)) = (p.settle_s, p.settle_drift_m) {
        let _ = writeln!(
            s,
            "         settled in {:.0} ms, object drift {:.3} mm",
            t * 1e3,
            d * 1e3
        );
    }
    let forces: Vec<String> = p
        .max_force_dev_n
        .iter()
        .map(|(n, f)| format!("{n} {f:.3} N"))
        .collect();
    let _ = writeln!(
        s,
        "         physics off plan: pose {:.3} mm, {:.3}°; force {}",
        p.max_position_dev_m * 1e3,
        p.max_rotation_dev_rad.to_degrees(),
        forces.join(", ")
    );
    s
}

/// The tracking lines of a move on Styx.
fn render_styx(t: &crate::backend::styx::StyxTracking) -> String {
    format!(
        "         styx {}: position rms {:.3} mm, max {:.3} mm; orientation rms {:.3}°, max {:.3}°; internal force rms {:.3} N, max {:.3} N; saturated {:.3} s\n",
        t.controller,
        t.rms_position_m * 1e3,
        t.max_position_m * 1e3,
        t.rms_orientation_rad.to_degrees(),
        t.max_orientation_rad.to_degrees(),
        t.rms_internal_n,
        t.max_internal_n,
        t.saturated_s
    )
}
#[cfg(test)]
mod size {
    /// A run keeps one summary per move (docs/running.md, "Memory"): the
    /// backend-specific parts are boxed.
    #[test]
    fn a_move_summary_stays_small() {
        let n = std::mem::size_of::<super::MoveSummary>();
        assert!(n <= 240, "MoveSummary {n}");
    }
}
