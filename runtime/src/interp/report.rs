//! What a run tells its user: the per-move summary, `report grasp` (rank of G, force
//! closure and prehensility, Murray 1989 §2; Montana's stability and manipulability for
//! two-finger grasps), `report forces` by any method (Barkat & Lallemand 1994, the Karlsruhe paper
//! §5–6), expectations, and the text and JSON forms of all of it. JSON keys are SI
//! with the unit in the name.

use super::error::RunError;
use super::forces::{spec_name, ForcePlan};
use crate::contact::Contact;
use crate::geometry::Surface;
use crate::grasp::barkat::{self, BarkatProblem};
use crate::grasp::montana::{self, MontanaContact, MontanaGrasp};
use crate::grasp::{
    force_closure, hooke_jeeves, ContactLimits, GfoProblem, GripMatrix, HookeJeevesSettings,
    MaxMarginSolver, MinNormalMethod, MinNormalSolver,
};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{
    self, ExpectCheck, ForceSpec, MarginMethod, Measured, MoveKind, Program, ReportKind, Span,
};
use nalgebra::{Matrix2, Point3, Vector3};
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
        contact: String,
    },
    /// `timeout T`: the move lasted T.
    Timeout {
        /// T (s).
        duration_s: f64,
    },
    /// Any other atom, as written with its threshold: `contact(peg, table)`,
    /// `fz > 300 mN`.
    Atom(String),
}

impl StopReason {
    /// The contacts whose slip stopped the move.
    pub fn slipped(&self) -> Vec<&str> {
        match self {
            StopReason::Held(atoms) => atoms
                .iter()
                .filter_map(|a| match a {
                    Held::Slip { contact } => Some(contact.as_str()),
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
    /// Span of the move in the script.
    #[serde(skip)]
    pub span: Span,
}

impl MoveSummary {
    /// An empty summary of move `m` starting at `t`.
    pub fn new(index: usize, m: &program::Move, t: f64, planned: f64) -> Self {
        Self {
            index,
            kind: match m.kind {
                MoveKind::Free => "FREE_MOVE",
                MoveKind::Guarded => "GUARDED_MOVE",
                MoveKind::Compliant => "COMPLIANT_MOVE",
            },
            object: m.object.clone(),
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

/// Everything a run did.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Moves, reports and expectations in the order they ran (deferred `final`
    /// expectations are not listed: they come last).
    pub order: Vec<Entry>,
    /// Backend name.
    pub backend: String,
    /// The moves, in order.
    pub moves: Vec<MoveSummary>,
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

    /// The run as one JSON document.
    pub fn to_json(&self) -> Value {
        json!({
            "status": if self.ok() { "ok" } else { "failed" },
            "backend": self.backend,
            "t_end_s": self.t_end_s,
            "steps": self.steps,
            "moves": self.moves,
            "reports": self.reports,
            "expects": self.expects,
            "final_poses": self.final_poses,
            "error": self.error.as_ref().map(|e| json!({
                "code": e.code,
                "message": e.message,
                "help": e.help,
                "t_s": e.t,
                "span": e.span.map(|s| json!({"file": s.file, "start": s.start, "end": s.end})),
            })),
        })
    }

    /// The human summary: one line per move, the reports, the final poses.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let expect_line = |s: &mut String, e: &ExpectOutcome| {
            let _ = writeln!(
                s,
                "expect {}: {}",
                e.check,
                if e.passed { "ok" } else { "FAILED" }
            );
        };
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
                }
                Entry::Report(i) => s.push_str(&render_report(&self.reports[i])),
                Entry::Expect(i) => expect_line(&mut s, &self.expects[i]),
            }
        }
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
        // `expect final …`, evaluated after the last statement.
        let listed = self
            .order
            .iter()
            .filter(|e| matches!(e, Entry::Expect(_)))
            .count();
        for e in self.expects.iter().skip(listed) {
            expect_line(&mut s, e);
        }
        let _ = writeln!(
            s,
            "{} after {:.3} s ({}, {} backend)",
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
            if let Some(st) = r.get("stability") {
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
    if let Measured::JointValue { finger, joint } = q {
        let prismatic = program
            .hands
            .iter()
            .filter_map(|h| h.finger(finger))
            .flat_map(|f| f.joints.iter())
            .any(|j| &j.name == joint && j.kind == program::JointKind::Prismatic);
        if prismatic {
            return format!("{:.3} mm", v * 1e3);
        }
    }
    si(v, q)
}

/// How a measured quantity reads in a message.
pub fn measured_name(q: &Measured) -> String {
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
        Measured::FingerForce { finger, part } => format!(
            "{finger}.{}",
            match part {
                FingerForcePart::Normal => "normal",
                FingerForcePart::Tangential => "tangential",
                FingerForcePart::Magnitude => "force",
            }
        ),
        Measured::JointValue { finger, joint } => format!("joint({finger}.{joint})"),
        Measured::Distance { a, b } => format!("distance({a}, {b})"),
        Measured::Depth { a, b } => format!("depth({a}, {b})"),
        Measured::Position { body, axis } => format!(
            "pose({body}).{}",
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

fn limits_of(program: &Program, contacts: &[Contact], grasp: Option<usize>) -> Vec<ContactLimits> {
    let b = grasp
        .map(|g| program.grasps[g].normal_force_n)
        .unwrap_or_default();
    contacts
        .iter()
        .enumerate()
        .map(|(i, _)| {
            let own = grasp
                .and_then(|g| program.grasps[g].contacts.get(i))
                .and_then(|c| c.normal_force_n)
                .unwrap_or(b);
            ContactLimits {
                f_min: own.min,
                f_max: own.max,
                torque: None,
            }
        })
        .collect()
}

fn forces_json(method: &str, sol: &crate::grasp::GfoSolution) -> Value {
    json!({
        "kind": "forces",
        "method": method,
        "status": "optimal",
        "objective_N": sol.objective,
        "contacts": sol.contacts.iter().map(|c| json!({
            "name": c.name,
            "normal_N": c.force.normal,
            "tangential_N": c.force.tangential_norm,
            "force_N": [c.force.vector.x, c.force.vector.y, c.force.vector.z],
            "margin_N": c.force.cone_margin,
        })).collect::<Vec<_>>(),
    })
}

/// The forces the last step of a move applied, as a `forces` report.
pub fn applied_forces_json(contacts: &[Contact], s: &super::forces::ForceSolution) -> Value {
    let mut v = solution_json("applied", contacts, s);
    v["objective_N"] = json!(s.normal.iter().sum::<f64>());
    v
}

/// An interpreter force solution as a `forces` report of `method`.
fn solution_json(method: &str, contacts: &[Contact], s: &super::forces::ForceSolution) -> Value {
    json!({
        "kind": "forces",
        "method": method,
        "status": if s.margin.iter().all(|m| *m >= -1e-9) { "optimal" } else { "infeasible" },
        "contacts": contacts.iter().enumerate().map(|(i, c)| json!({
            "name": c.name,
            "normal_N": s.normal[i],
            "tangential_N": s.tangential[i],
            "force_N": [s.forces[i].x, s.forces[i].y, s.forces[i].z],
            "margin_N": s.margin[i],
        })).collect::<Vec<_>>(),
        "squeeze_N": s.squeeze,
    })
}

fn infeasible_json(method: &str, why: String) -> Value {
    json!({"kind": "forces", "method": method, "status": "infeasible", "reason": why, "contacts": []})
}

/// Rolling resistance κ_f of the fingertips in Montana's model (m·s): without it the
/// rigid-body modes are undamped and never better than borderline.
const ROLLING_RESISTANCE: f64 = 0.002;

/// Montana's analysis of a two-contact grasp: curvature of the object at
/// each contact from its surface patch, fingertip curvature from the hand (flat
/// pads for analysis grasps), the normal forces of the min-normal solution (a unit
/// squeeze when the load needs none).
fn montana_json(
    program: &Program,
    grasp: usize,
    contacts: &[Contact],
    w: &Wrench,
) -> Option<Value> {
    if contacts.len() != 2 {
        return None;
    }
    let g = &program.grasps[grasp];
    let obj = program.object(&g.object)?;
    let (solid, offset) = super::world::solid_of(&obj.shape);
    let shape = crate::geometry::Shape::new(solid).ok()?;
    let tip_radius = |name: &str| -> f64 {
        g.hand
            .as_ref()
            .and_then(|h| program.hand(h))
            .and_then(|h| {
                let c = g.contacts.iter().find(|c| c.name == name)?;
                h.finger(c.finger.as_deref()?)
            })
            .map_or(0.0, |f| match f.tip {
                program::Tip::Hemisphere { radius_m, .. } => radius_m,
                program::Tip::Point { .. } => 0.0,
            })
    };
    let grip = GripMatrix::new(contacts);
    let limits = limits_of(program, contacts, Some(grasp));
    let fns: Vec<f64> = MinNormalSolver::new(MinNormalMethod::Auto)
        .solve(&GfoProblem {
            contacts,
            grip: &grip,
            limits: &limits,
            wrench: *w,
        })
        .map(|s| s.contacts.iter().map(|c| c.force.normal).collect())
        .unwrap_or_default();
    let mut mc = Vec::with_capacity(2);
    for (i, c) in contacts.iter().enumerate() {
        let p = offset
            .inverse_transform_point(&Point3::from(c.point()))
            .coords;
        let (pi, eta, _) = shape.closest_patch(&p, 1e-9)?;
        let geo = shape.patches()[pi].surface.geometry(&eta).ok()?;
        // Contact frame (x, −y, −n) from the Gauss frame (x, y, n): z inward.
        let x = offset.rotation * geo.x();
        let y = -(offset.rotation * geo.y());
        let z = -(offset.rotation * geo.normal());
        let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
        let frame = Pose::from_parts(
            nalgebra::Translation3::from(c.point()),
            nalgebra::UnitQuaternion::from_rotation_matrix(&r),
        );
        let flip = Matrix2::new(1.0, 0.0, 0.0, -1.0);
        let k_o = flip * geo.curvature * flip;
        let rt = tip_radius(&c.name);
        let k_f = if rt > 0.0 {
            Matrix2::identity() / rt
        } else {
            Matrix2::zeros()
        };
        let f_n = fns.get(i).copied().filter(|f| *f > 1e-9).unwrap_or(1.0);
        mc.push(MontanaContact::normal(
            frame,
            k_o,
            k_f,
            f_n,
            ROLLING_RESISTANCE,
        ));
    }
    let grasp = MontanaGrasp {
        contacts: [mc[0].clone(), mc[1].clone()],
        center_of_mass: Point3::from(Vector3::from(obj.center_of_mass_m)),
        inertia: super::world::inertia_of(obj),
    };
    let rep = montana::analyze(&grasp).ok()?;
    Some(json!({
        "class": format!("{:?}", rep.stability).to_lowercase(),
        "measure": rep.measure,
        "reduced": format!("{:?}", rep.reduced).to_lowercase(),
        "reduced_measure": rep.reduced_measure,
        "manipulability": rep.manipulability,
    }))
}

/// Runs a `report` statement.
pub fn report(
    program: &Program,
    r: &program::Report,
    contacts: &[Contact],
    w: &Wrench,
    poses: &[Pose],
    joints: Vec<FingerJoints>,
) -> Result<Value, RunError> {
    let need_grasp = || {
        RunError::new(
            "dexl::run::no_grasp",
            "this report needs a grasp",
            "write a `grasp` before it",
        )
    };
    match &r.kind {
        ReportKind::Grasp => {
            let gi = r.grasp.ok_or_else(need_grasp)?;
            let grip = GripMatrix::new(contacts);
            let closure = force_closure(contacts).map_err(|e| {
                RunError::new("dexl::grasp::closure", e.to_string(), "check the contacts")
            })?;
            let mut v = json!({
                "kind": "grasp",
                "object": program.grasps[gi].object,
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
            if let Some(m) = montana_json(program, gi, contacts, w) {
                v["manipulability"] = m["manipulability"].clone();
                v["stability"] = m;
            }
            Ok(v)
        }
        ReportKind::Forces { method } => {
            let gi = r.grasp.ok_or_else(need_grasp)?;
            let spec = method.clone().unwrap_or(ForceSpec::MinNormal);
            Ok(forces_report(program, gi, &spec, contacts, w, r.span))
        }
        ReportKind::Pose { body } => {
            let p = program
                .objects
                .iter()
                .position(|o| &o.name == body)
                .map(|i| poses[i])
                .or_else(|| program.fixture(body).map(|f| f.pose.to_pose()))
                .ok_or_else(|| {
                    RunError::new(
                        "dexl::name::unknown",
                        format!("`{body}` is not defined"),
                        "check the name",
                    )
                })?;
            let b = BodyPose::new(body, &p);
            Ok(
                json!({"kind": "pose", "body": body, "position_m": b.position_m, "quaternion_wxyz": b.quaternion_wxyz}),
            )
        }
        ReportKind::Joints => Ok(json!({
            "kind": "joints",
            "fingers": joints,
        })),
    }
}

/// `report forces with METHOD`: infeasibility is a report, not a failure.
fn forces_report(
    program: &Program,
    gi: usize,
    spec: &ForceSpec,
    contacts: &[Contact],
    w: &Wrench,
    span: Span,
) -> Value {
    let name = spec_name(spec);
    let grip = GripMatrix::new(contacts);
    let limits = limits_of(program, contacts, Some(gi));
    let problem = GfoProblem {
        contacts,
        grip: &grip,
        limits: &limits,
        wrench: *w,
    };
    match spec {
        ForceSpec::MinNormal => match MinNormalSolver::new(MinNormalMethod::Auto).solve(&problem) {
            Ok(s) => forces_json(name, &s),
            Err(e) => infeasible_json(name, e.to_string()),
        },
        ForceSpec::MaxMargin { method, facets } => {
            let mut solver = MaxMarginSolver::new(*facets as usize);
            match method {
                MarginMethod::Lp => match solver.solve(&problem) {
                    Ok(s) => forces_json(name, &s),
                    Err(e) => infeasible_json(name, e.to_string()),
                },
                MarginMethod::HookeJeeves => {
                    match hooke_jeeves(&problem, *facets as usize, &HookeJeevesSettings::default())
                    {
                        Ok(r) => {
                            let mut v = forces_json("hooke_jeeves", &r.solution);
                            v["lp_gap_N"] = json!(r.gap);
                            v
                        }
                        Err(e) => infeasible_json(name, e.to_string()),
                    }
                }
            }
        }
        ForceSpec::Barkat { s_max, .. } => barkat_report(program, gi, contacts, *s_max),
        other => {
            let b = program.grasps[gi].normal_force_n;
            let r = ForcePlan::new(other, contacts, w, &b, &program.force_areas, span)
                .and_then(|mut p| p.solve(contacts, w, &b, &limits, span));
            match r {
                Ok(s) => solution_json(name, contacts, &s),
                Err(e) => infeasible_json(name, e.message),
            }
        }
    }
}

/// Barkat & Lallemand's hyperstatic grasp (Barkat & Lallemand 1994) with the paper's gripper
/// (finger 1 prismatic, fingers 2–3 revolute, compliance of Fig. 11).
fn barkat_report(program: &Program, gi: usize, contacts: &[Contact], s_max: Option<f64>) -> Value {
    let g = &program.grasps[gi];
    let Some(obj) = program.object(&g.object) else {
        return infeasible_json("barkat", format!("no object `{}`", g.object));
    };
    let Some((bc, model)) = super::forces::barkat_gripper(contacts, s_max) else {
        return infeasible_json(
            "barkat",
            "Barkat's model is for three PF fingertip contacts (Barkat & Lallemand 1994)"
                .to_string(),
        );
    };
    let grav = Vector3::from(program.settings.gravity_m_s2) * obj.mass_kg;
    let joints: Vec<Value> = model
        .fingers
        .iter()
        .flat_map(|f| {
            f.joints.iter().map(move |j| {
                json!({"finger": f.name, "prismatic": j.kind == barkat::JointKind::Prismatic})
            })
        })
        .collect();
    let problem = BarkatProblem::new(bc, Vector3::from(obj.center_of_mass_m), grav, model);
    match barkat::solve(&problem) {
        Ok(s) => json!({
            "kind": "forces",
            "method": "barkat",
            "status": "optimal",
            "objective_rad2": s.objective,
            "contacts": s.fingers.iter().zip(contacts).map(|(f, c)| json!({
                "name": c.name,
                "normal_N": f.force.normal,
                "tangential_N": f.force.tangential_norm,
                "force_N": [f.force.vector.x, f.force.vector.y, f.force.vector.z],
                "margin_N": f.force.cone_margin,
                "cone_angle_rad": f.force.cone_angle(),
            })).collect::<Vec<_>>(),
            "barkat": {
                "securing": s.securing(),
                "delta_q": s.delta_q(),
                "joints": joints,
                "displacement_m": [s.displacement.translation.x, s.displacement.translation.y, s.displacement.translation.z],
                "rotation_rad": [s.displacement.rotation.x, s.displacement.rotation.y, s.displacement.rotation.z],
            },
        }),
        Err(e) => infeasible_json("barkat", e.to_string()),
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
            "dexl::run::no_grasp",
            "this expectation needs a grasp",
            "write a `grasp` before it",
        ));
    }
    let closure = || {
        force_closure(contacts)
            .map_err(|e| RunError::new("dexl::grasp::closure", e.to_string(), "check the contacts"))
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
