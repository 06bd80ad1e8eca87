//! Trace invariants: every example and every run script (`tests/scripts/run/*.dex`)
//! runs with an in-memory trace sink, and every record of every step must satisfy
//! the contact constraint and the grasp's physics (docs/design.md §1, docs/trace.md):
//!
//! | invariant | tolerance |
//! | --- | --- |
//! | fingertip point on the object point: \|tip_point − object_point\| | ≤ 1e-9 m |
//! | fingertip normal opposite the object normal: \|tip_normal + normal\| | ≤ 1e-9 |
//! | object normal of unit length | 1e-9 |
//! | every joint within its limits of the checked program | 1e-12 (rad or m) |
//! | force equilibrium Σ fᵢ + external_force = 0 | 1e-9 · (1 + \|external wrench\|) N |
//! | moment equilibrium Σ (object_pointᵢ − position) × fᵢ + mᵢ + external_moment = 0 (mᵢ the SF torsional moment) | 1e-9 · (1 + \|external wrench\|) N·m |
//! | friction cone μ f_n ≥ \|f_t\| − 1e-9, f_n = −f·n (f on the object, n outward); in the last record of a move stopped by `slip(c)`, c is outside it and the others are not checked | 1e-9 N |
//! | `margin` is μ f_n − \|f_t\| | 1e-9 N |
//! | a sliding contact (`slide` present): the slide a unit tangent, and its force kinetic friction on the cone's boundary along it, f_t = μ f_n · slide (the finger drags the object along its slide) | 1e-9, 1e-9 N |
//! | the joint values put the fingertip there: forward kinematics' tip centre at tip_point − r · tip_normal | 1e-9 m |
//! | the contact on the fingertip's hemisphere: tip_normal · pole ≥ 0 | 1e-9 |
//! | each move's records: as many as its steps, after its start, the last at its end | 1e-12 s |
//! | time non-decreasing, one record per step of the report (a failed run: the step that failed may have none) | exact |
//!
//! The equilibrium and cone invariants are the plan's (`planned_force`, which is
//! `force` on the kinematic backend); on rapier the measured `force` balances m·a
//! instead, tested on the backend's snapshots. On Styx `planned_force` is the
//! controller's (G⁺ M_o Ẍ_d + f_N, Murray 1989 eq. 2.30 and §3.6): it balances
//! m·Ẍ_d, not a static load, and the plant's `force` is held to its cone by the
//! backend itself (`dexl::run::physics_slip`), so neither static invariant applies
//! there; the kinematic invariants do.
//!
//! Soft-finger contacts also transmit a torsional moment about their normal: the
//! record's `moment` (`tests/scripts/run/soft_finger_torsion.dex` needs it).

use dexl_lang::program::Program;
use dexl_runtime::hand::{forward_kinematics, HandModel};
use dexl_runtime::interp::trace::{TraceRecord, TraceSink};
use dexl_runtime::interp::{world, Interpreter, RunOptions};
use libtest_mimic::{Arguments, Failed, Trial};
use nalgebra::{DVector, Vector3};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Keeps every record in memory.
#[derive(Default)]
struct MemorySink {
    records: Vec<TraceRecord>,
    flushes: usize,
}

impl TraceSink for MemorySink {
    fn record(&mut self, r: &TraceRecord) -> io::Result<()> {
        self.records.push(r.clone());
        Ok(())
    }
    fn flush(&mut self) -> io::Result<()> {
        self.flushes += 1;
        Ok(())
    }
}

const POINT_TOL_M: f64 = 1e-9;
const NORMAL_TOL: f64 = 1e-9;
const JOINT_TOL: f64 = 1e-12;
const EQUILIBRIUM_TOL: f64 = 1e-9;
const CONE_TOL_N: f64 = 1e-9;

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// The joint limits of the finger a record names: fingers of the program's hands
/// with this name and as many joints as the record has values.
fn limits_of(program: &Program, finger: &str, n: usize) -> Vec<Vec<[f64; 2]>> {
    program
        .hands
        .iter()
        .flat_map(|h| h.fingers.iter())
        .filter(|f| f.name == finger && f.joints.len() == n)
        .map(|f| f.joints.iter().map(|j| j.limits).collect())
        .collect()
}

/// The runtime models of the program's hands (for forward kinematics).
fn hand_models(program: &Program) -> Result<Vec<HandModel>, Failed> {
    program
        .hands
        .iter()
        .map(|h| world::hand_model(h).map_err(|e| Failed::from(e.to_string())))
        .collect()
}

/// Where forward kinematics puts the fingertip of finger `name` at `q`, compared
/// with the record: the centre one radius behind the tip point along the tip
/// normal, and the contact on the hemisphere's side of the tip (its pole along the
/// last link).
fn check_fk(hands: &[HandModel], f: &dexl_runtime::interp::trace::FingerRecord) -> Vec<String> {
    let mut bad = Vec::new();
    let q = DVector::from_column_slice(&f.q);
    for (hand, fm) in hands
        .iter()
        .flat_map(|h| h.fingers().iter().map(move |fm| (h.name.as_str(), fm)))
        .filter(|(_, fm)| fm.name == f.name && fm.dof() == f.q.len())
    {
        let kin = match forward_kinematics(fm, &q) {
            Ok(k) => k,
            Err(e) => {
                bad.push(format!("`{}`: forward kinematics fails: {e}", f.name));
                continue;
            }
        };
        let r = fm.tip.radius;
        let centre = v(f.tip_point) - v(f.tip_normal) * r;
        let d = (kin.tip.translation.vector - centre).norm();
        if d > POINT_TOL_M {
            bad.push(format!(
                "`{}`: the joints put the fingertip centre {d:.3e} m from the recorded contact's",
                f.name
            ));
        }
        // The hemisphere sits on the end of the last link: its pole points along
        // the link, from the last joint to the tip centre.
        let last_joint = kin.origins.last().copied().unwrap_or_default();
        let along = kin.tip.translation.vector - last_joint;
        let pole = if along.norm() > 1e-12 {
            along.normalize()
        } else {
            kin.tip.rotation * Vector3::x()
        };
        // Styx's fingertips are full discs (Murray 1989 App. A.3: round tips of radius
        // r_f), which the stdlib writes as hemispheres: any side of them may touch.
        if r > 0.0 && hand != "styx" && v(f.tip_normal).dot(&pole) < -NORMAL_TOL {
            bad.push(format!(
                "`{}`: the contact is behind the fingertip hemisphere (normal · pole = {:.3e})",
                f.name,
                v(f.tip_normal).dot(&pole)
            ));
        }
    }
    bad
}

/// Every violated invariant of one record, as a readable line. `slipping` names
/// the contacts this record stopped its move on (`until slip(…)`): their forces
/// are the ones that left the cone, so they must be outside it instead, and the
/// other contacts of that record may have left it too (the stop names the first).
fn check_record(
    program: &Program,
    hands: &[HandModel],
    r: &TraceRecord,
    slipping: &[String],
) -> Vec<String> {
    let mut bad = Vec::new();
    let at = format!("t = {:.6} s, move {}", r.t, r.step_move + 1);
    let statics = program.settings.backend != dexl_lang::program::Backend::Styx;
    let ext_f = v(r.external_force);
    let ext_m = v(r.external_moment);
    let scale = 1.0 + (ext_f.norm_squared() + ext_m.norm_squared()).sqrt();
    let position = v(r.position);
    let mut sum_f = ext_f;
    let mut sum_m = ext_m;
    for f in &r.fingers {
        let n = v(f.normal);
        // The plan's force: measured on a dynamic backend, `force` balances the
        // object's momentum instead (docs/trace.md).
        let force = v(f.planned_force);
        let d = (v(f.tip_point) - v(f.object_point)).norm();
        if d > POINT_TOL_M {
            bad.push(format!(
                "{at}: `{}` tip point {d:.3e} m from the object point",
                f.name
            ));
        }
        let dn = (v(f.tip_normal) + n).norm();
        if dn > NORMAL_TOL {
            bad.push(format!(
                "{at}: `{}` tip normal not opposite the object normal by {dn:.3e}",
                f.name
            ));
        }
        if (n.norm() - 1.0).abs() > NORMAL_TOL {
            bad.push(format!(
                "{at}: `{}` object normal has length {}",
                f.name,
                n.norm()
            ));
        }
        if !f.q.is_empty() {
            bad.extend(check_fk(hands, f).into_iter().map(|m| format!("{at}: {m}")));
            let cands = limits_of(program, &f.name, f.q.len());
            let within = |lim: &Vec<[f64; 2]>| {
                f.q.iter()
                    .zip(lim)
                    .all(|(q, [lo, hi])| *q >= lo - JOINT_TOL && *q <= hi + JOINT_TOL)
            };
            if cands.is_empty() {
                bad.push(format!(
                    "{at}: `{}` has {} joint values but no finger of the program matches",
                    f.name,
                    f.q.len()
                ));
            } else if !cands.iter().any(within) {
                bad.push(format!(
                    "{at}: `{}` joints {:?} outside their limits {:?}",
                    f.name, f.q, cands[0]
                ));
            }
        }
        if !statics {
            continue;
        }
        let f_n = -force.dot(&n);
        let f_t = (force + n * f_n).norm();
        if slipping.contains(&f.name) {
            if f.mu * f_n >= f_t {
                bad.push(format!(
                    "{at}: the move stopped on slip({}), but its force is inside the cone",
                    f.name
                ));
            }
        } else if slipping.is_empty() && f.mu * f_n < f_t - CONE_TOL_N {
            bad.push(format!(
                "{at}: `{}` force outside its cone: μ f_n = {:.6e} N < |f_t| = {:.6e} N",
                f.name,
                f.mu * f_n,
                f_t
            ));
        }
        let margin = f.mu * f_n - f_t;
        if (margin - f.margin).abs() > CONE_TOL_N * (1.0 + force.norm()) {
            bad.push(format!(
                "{at}: `{}` margin {:.9e} N, but μ f_n − |f_t| = {margin:.9e} N",
                f.name, f.margin
            ));
        }
        if let Some(s) = f.slide.map(v) {
            if (s.norm() - 1.0).abs() > NORMAL_TOL || s.dot(&n).abs() > NORMAL_TOL {
                bad.push(format!(
                    "{at}: `{}` slide {s:?} is not a unit tangent",
                    f.name
                ));
            }
            let ft = force + n * f_n;
            let off = (ft - s * (f.mu * f_n)).norm();
            if off > CONE_TOL_N * (1.0 + force.norm()) {
                bad.push(format!(
                    "{at}: `{}` slides, but its tangential force is {off:.3e} N from μ f_n along the slide",
                    f.name
                ));
            }
        }
        sum_f += force;
        sum_m += (v(f.object_point) - position).cross(&force) + v(f.moment);
    }
    if statics && !r.fingers.is_empty() {
        if sum_f.norm() > EQUILIBRIUM_TOL * scale {
            bad.push(format!(
                "{at}: forces unbalanced by {:.3e} N (external wrench {scale:.3e} − 1)",
                sum_f.norm()
            ));
        }
        if sum_m.norm() > EQUILIBRIUM_TOL * scale {
            bad.push(format!(
                "{at}: moments unbalanced by {:.3e} N·m (external wrench {scale:.3e} − 1)",
                sum_m.norm()
            ));
        }
    }
    bad
}

fn check_script(path: PathBuf) -> Result<(), Failed> {
    let name = path.display().to_string();
    let bytes = fs::read(&path).map_err(|e| e.to_string())?;
    let program = dexl_lang::check_bytes(&name, &bytes).map_err(|d| d.render())?;
    let hands = hand_models(&program)?;
    let mut sink = MemorySink::default();
    let report = Interpreter::new(program.clone(), RunOptions::default()).run(&mut sink);
    let mut bad = Vec::new();
    // A step whose forces fail their checks counts in the report (its pose was
    // computed) but writes no record: the run fails there.
    let failed_step = usize::from(report.error.is_some() && report.steps > 0);
    // The run's first record is its state at t = 0, before the first step (none
    // when the first move's forces fail their checks there, as when it slips at
    // once); it is held to every invariant below like the others.
    let start = usize::from(sink.records.first().is_some_and(|r| r.t == 0.0));
    let slips_at_once = report
        .moves
        .first()
        .is_some_and(|m| m.steps == 1 && m.stop.to_string().contains("slip("));
    if start == 0 && report.error.is_none() && !sink.records.is_empty() && !slips_at_once {
        bad.push("the trace has no t = 0 record".to_string());
    }
    // A trial of a `with backend` block that failed (the plant lost a contact)
    // ends the block, not the run; its failing step may have no record either.
    let failed_trials = report
        .reports
        .iter()
        .filter(|r| r["kind"] == "trial_failed")
        .count();
    let stepped = &sink.records[start..];
    let unrecorded = report.steps.checked_sub(stepped.len() + failed_step);
    if unrecorded.is_none_or(|n| n > failed_trials)
        && !(report.error.is_some() && stepped.len() == report.steps)
    {
        bad.push(format!(
            "{} records for {} steps",
            stepped.len(),
            report.steps
        ));
    }
    if report.steps > 0 && sink.flushes == 0 {
        bad.push("the trace was never flushed".to_string());
    }
    // Each completed move's records span its time and its steps.
    for (i, m) in report.moves.iter().enumerate() {
        let mine: Vec<&TraceRecord> = stepped.iter().filter(|r| r.step_move == m.index).collect();
        if mine.len() != m.steps {
            bad.push(format!(
                "move {}: {} records for {} steps",
                i + 1,
                mine.len(),
                m.steps
            ));
        }
        if let (Some(first), Some(last)) = (mine.first(), mine.last()) {
            if first.t <= m.start_s || (last.t - m.end_s).abs() > 1e-12 {
                bad.push(format!(
                    "move {}: records from t = {} to {}, but the move ran from {} to {} s",
                    i + 1,
                    first.t,
                    last.t,
                    m.start_s,
                    m.end_s
                ));
            }
        }
    }
    // The last record of a move that stopped on slip shows the slipping forces.
    let mut slip_at: Vec<(usize, Vec<String>)> = Vec::new();
    for (i, m) in report.moves.iter().enumerate() {
        let names: Vec<String> = m
            .stop
            .to_string()
            .split(" and ")
            .filter_map(|s| s.strip_prefix("slip(")?.strip_suffix(')'))
            .map(str::to_string)
            .collect();
        if !names.is_empty() {
            let last = sink.records.iter().rposition(|r| r.step_move == m.index);
            match last {
                Some(k) => slip_at.push((k, names)),
                None => bad.push(format!("move {} stopped on slip without a record", i + 1)),
            }
        }
    }
    let mut prev: Option<&TraceRecord> = None;
    for (k, r) in sink.records.iter().enumerate() {
        let slipping = slip_at
            .iter()
            .find(|(i, _)| *i == k)
            .map_or(&[][..], |(_, n)| &n[..]);
        if let Some(p) = prev {
            if r.t < p.t || r.step_move < p.step_move {
                bad.push(format!(
                    "record at t = {} (move {}) after t = {} (move {})",
                    r.t, r.step_move, p.t, p.step_move
                ));
            }
        }
        bad.extend(check_record(&program, &hands, r, slipping));
        prev = Some(r);
    }
    if bad.is_empty() {
        Ok(())
    } else {
        let n = bad.len();
        bad.truncate(20);
        Err(format!(
            "{name}: {n} violation(s) in {} records; the first:\n{}",
            sink.records.len(),
            bad.join("\n")
        )
        .into())
    }
}

fn dex_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "dex"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn main() {
    let args = Arguments::from_args();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut trials = Vec::new();
    for (dir, prefix) in [("examples", "examples"), ("tests/scripts/run", "run")] {
        for p in dex_files(&root.join(dir)) {
            let stem = p.file_stem().unwrap_or_default().to_string_lossy();
            let n = format!("{prefix}::{stem}");
            trials.push(Trial::test(n, move || check_script(p)));
        }
    }
    libtest_mimic::run(&args, trials).exit();
}
