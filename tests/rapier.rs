//! Runs on the rapier backend (docs/running.md, "The physical model"): the peg held
//! by friction alone for 2 s (`tests/scripts/run/rapier_hold.dex`) drifts < 1 mm
//! and turns < 1°, every measured finger force stays within 10 % of its planned
//! one, its measured forces balance m·a on every record, and a run is
//! deterministic to the byte; `examples/peg_in_hole.dex` on
//! rapier stops its guarded move on the measured contact or force and ends with
//! the peg's axis within 0.5 mm of the hole's and its depth within 1 mm of the
//! script's target, its measured forces balancing m·a on every record; the peg of
//! `examples/peg_in_hole_offset.dex`, 1.5 mm off the axis over a chamfered hole,
//! ends inside the same tolerances.

use dexl_runtime::interp::report::{Held, StopReason};
use dexl_runtime::interp::trace::{TraceRecord, TraceSink};
use dexl_runtime::interp::{Interpreter, RunOptions, RunReport};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::io;

/// Keeps the trace as JSON lines and as records.
#[derive(Default)]
struct Keep {
    bytes: Vec<u8>,
    records: Vec<TraceRecord>,
}

impl TraceSink for Keep {
    fn record(&mut self, r: &TraceRecord) -> io::Result<()> {
        serde_json::to_writer(&mut self.bytes, r)?;
        self.bytes.push(b'\n');
        self.records.push(r.clone());
        Ok(())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn run(file: &str) -> (RunReport, Keep) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let program = dexl_lang::check_source(&path, &text).expect("the script checks");
    let mut sink = Keep::default();
    let report = Interpreter::new(program, RunOptions::default()).run(&mut sink);
    (report, sink)
}

#[test]
fn a_held_peg_stays_on_its_plan_and_its_forces_on_theirs() {
    let (r, trace) = run("tests/scripts/run/rapier_hold.dex");
    assert!(r.ok(), "{:?}", r.error);
    assert_eq!(r.backend, "rapier");
    // The plan lifts the peg by 1 mm in 2 s; the physics stays within 1 mm and 1°.
    off_plan_within(&r, 0, 1e-3, 1.0, None);
    let start = UnitQuaternion::identity();
    let mut worst: f64 = 0.0;
    for rec in &trace.records {
        let [w, x, y, z] = rec.quaternion;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        assert!(q.angle_to(&start) < 1f64.to_radians(), "t = {}", rec.t);
        for f in &rec.fingers {
            let (m, p) = (Vector3::from(f.force), Vector3::from(f.planned_force));
            worst = worst.max((m - p).norm() / p.norm());
        }
    }
    assert!(
        worst < 0.10,
        "a measured force is {:.1} % off its plan",
        worst * 100.0
    );
    // Newton on every record: the measured finger forces and the external force
    // (gravity and the fixtures' measured wrench) balance m·a of the measured
    // positions (second differences over the records' own steps). Skipped: the
    // records whose difference reaches back to the t = 0 record, which is the
    // plan's state before the settle. Tolerance 1 mN, 0.25 % of the peg's weight
    // (the largest residual is 0.1 mN).
    const MASS_KG: f64 = 0.040; // `mass = 40 g` in rapier_hold.dex
    let r = &trace.records;
    assert!(r.len() > 100);
    for k in 3..r.len() {
        let (a, b, c) = (&r[k - 2], &r[k - 1], &r[k]);
        let residual = newton_residual(a, b, c, MASS_KG);
        assert!(
            residual < 1e-3,
            "t = {}: the forces miss m·a by {:.3} mN",
            c.t,
            residual * 1e3
        );
    }
    // Determinism: the same script, the same trace, byte for byte.
    let (_, again) = run("tests/scripts/run/rapier_hold.dex");
    assert!(!trace.bytes.is_empty());
    assert!(trace.bytes == again.bytes, "two runs gave different traces");
}

#[test]
fn a_compliant_twist_in_free_space_follows_its_plan() {
    // Before the fingertips' forces followed the measured contact normals, the
    // squeeze pushed the tips on around the peg and the twist ran away: 5° off
    // the plan 0.345 s into it (`dexl::run::off_plan`).
    let (r, _) = run("tests/scripts/run/rapier_compliant_twist.dex");
    assert!(r.ok(), "{:?}", r.error);
    // Measured: 0.39°, 0.06 mm. The interpreter keeps the contacts where the
    // balls hold the peg (the tip model's balls do not roll): the measured forces
    // stay near the planned ones. Measured: 0.19 N (2.25 N while the plan rolled
    // the contacts over the peg and its forces were planned at points the balls
    // never reached).
    off_plan_within(&r, 0, 0.2e-3, 1.0, Some(0.5));
}

#[test]
fn forces_on_their_cones_slip_in_physics() {
    let (r, _) = run("tests/scripts/run/rapier_min_normal_slips.dex");
    let e = r.error.expect("min_normal leaves no reserve to the cones");
    assert_eq!(e.code.as_str(), "dexl::run::physics_slip");
}

/// Runs `file` on rapier (whatever backend it names).
fn run_on_rapier(file: &str) -> (RunReport, Keep) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let program = dexl_lang::check_source(&path, &text).expect("the script checks");
    let mut sink = Keep::default();
    let mut interp = Interpreter::new(program, RunOptions::default());
    interp.set_backend(Some(dexl_lang::program::Backend::Rapier));
    let r = interp.run(&mut sink);
    (r, sink)
}

/// Runs `file` with its `use backend …` line (`uses`) replaced by the multibody
/// chains.
fn run_on_chains(file: &str, uses: &str) -> (RunReport, Keep) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(uses, "use backend rapier(fingers = chains)");
    let program = dexl_lang::check_source(&path, &text).expect("the script checks");
    let mut sink = Keep::default();
    let r = Interpreter::new(program, RunOptions::default()).run(&mut sink);
    (r, sink)
}

/// Plan versus physics of move `mv` within `m` of the planned position, `deg`
/// degrees of its orientation and, when given, `force_n` newtons of each finger's
/// planned force.
fn off_plan_within(r: &RunReport, mv: usize, m: f64, deg: f64, force_n: Option<f64>) {
    let physics = r.moves[mv].physics.as_ref().expect("plan versus physics");
    assert!(physics.max_position_dev_m < m, "{physics:?}");
    assert!(
        physics.max_rotation_dev_rad < deg.to_radians(),
        "{physics:?}"
    );
    if let Some(limit) = force_n {
        for (finger, dev) in &physics.max_force_dev_n {
            assert!(*dev < limit, "{finger}: {dev} N off the planned force");
        }
    }
}

/// The move stopped on its condition, on atoms that start with one of `allowed`.
fn stopped_on(stop: &StopReason, allowed: &[&str]) {
    match stop {
        StopReason::Held(atoms) => {
            for a in atoms {
                assert!(
                    matches!(a, Held::Atom(w) if allowed.iter().any(|p| w.starts_with(p))),
                    "the move stopped on {a:?}"
                );
            }
        }
        other => panic!("the move stopped by {other:?}"),
    }
}

/// The hole's axis is the world z axis through (0, 0); the scripts' target puts
/// the peg's centre at z = -185 mm (its end on the table, 20 mm deep): both ends
/// of the peg's axis within 0.5 mm of the hole's, the depth within 1 mm.
fn in_the_hole(last: &TraceRecord) {
    let [w, x, y, z] = last.quaternion;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    let centre = Vector3::from(last.position);
    let axis = q * Vector3::z();
    for end in [-0.030, 0.030] {
        let p = centre + axis * end;
        let off = (p.x * p.x + p.y * p.y).sqrt();
        assert!(
            off < 0.5e-3,
            "the peg's axis is {:.3} mm off the hole's",
            off * 1e3
        );
    }
    assert!(
        (centre.z + 0.185).abs() < 1e-3,
        "the peg is {:.3} mm from its target depth",
        (centre.z + 0.185).abs() * 1e3
    );
}

#[test]
fn the_peg_goes_into_the_hole_on_rapier() {
    let (r, sink) = run_on_rapier("examples/peg_in_hole.dex");
    assert!(r.ok(), "{:?}", r.error);
    assert_eq!(r.backend, "rapier");
    // The guarded move stops on the measured contact or force, never on its timeout.
    stopped_on(&r.moves[1].stop, &["contact(", "fz"]);
    in_the_hole(sink.records.last().expect("a trace"));
    // Newton on every record of the insertion, as on the hold: the measured finger
    // forces, gravity and the fixtures' measured wrench against m·a of the
    // measured positions. Tolerance 20 mN (5 % of the peg's weight) while no
    // fixture touches: the largest residual there, 15 mN, is in the first steps of
    // the guarded move, when the force plan jumps by up to 2.2 N per finger and
    // the solver's substeps make the second difference of the positions differ
    // from the step's mean acceleration. Where a fixture pushes, the tolerance
    // grows by the largest measured fixture force over the three records of the
    // second difference: the fixtures' friction is the last substep's impulse times
    // the substeps, exact for a steady contact but not for an impact. The peg lands
    // on the table at t = 3.269 s (1.09 N measured) and rattles on it in the
    // compliant move: the residual is 0.44 N at 3.271 s, two records after the
    // landing, and 0.11 N at 3.279 s against a 0.11 N touch.
    const MASS_KG: f64 = 0.040; // `mass = 40 g` in peg_in_hole.dex
    let rec = &sink.records;
    assert!(rec.len() > 3000);
    let mut quiet: f64 = 0.0;
    for k in 3..rec.len() {
        let (a, b, c) = (&rec[k - 2], &rec[k - 1], &rec[k]);
        if b.t <= a.t || c.t <= b.t {
            continue; // a guarded move that stopped at its start: no motion
        }
        let residual = newton_residual(a, b, c, MASS_KG);
        // The fixtures' force over the three records the second difference spans.
        let env = [a, b, c]
            .iter()
            .map(|r| Vector3::from(r.env_force).norm())
            .fold(0.0, f64::max);
        if env == 0.0 {
            quiet = quiet.max(residual);
        }
        assert!(
            residual < 0.020 + env,
            "t = {}: the forces miss m·a by {:.3} mN (fixtures {:.3} N)",
            c.t,
            residual * 1e3,
            env
        );
    }
    assert!(quiet > 0.0, "no record without a fixture's force");
}

/// The fingers as multibody chains insert the peg too: the guarded move stops on
/// the measured contact or force, and the peg ends in the hole within the
/// tolerances of the tip model's run. Before a new force plan's step was blended in
/// (the squeeze steps from 6.7 to 8.4 N between the approach and the guarded
/// move), the guarded move stopped on `slip(f2)` in its first step; before the
/// joints' PD was the multibody's implicit motor with its 10 ms damping, the peg
/// rocked ±0.4° on its fingertips and met the hole's rim.
#[test]
fn chain_fingers_insert_the_peg() {
    let (r, sink) = run_on_chains("examples/peg_in_hole.dex", "use backend kinematic");
    assert!(r.ok(), "{:?}", r.error);
    stopped_on(&r.moves[1].stop, &["contact(", "fz"]);
    in_the_hole(sink.records.last().expect("a trace"));
    off_plan_within(&r, 1, 0.2e-3, 0.5, None);
    for rec in &sink.records {
        for f in rec.fingers.iter().filter(|f| !f.tau.is_empty()) {
            assert!(f.tau.iter().all(|t| t.abs() <= 1.0 + 1e-12), "{:?}", f.tau);
        }
    }
}

/// On chains the free-space twist follows its plan too: a chain hand yields by the
/// measured environment's wrench (none here), filtered. With the tip model's law
/// (the pose yields from where the object is, assuming the tips turn with it) the
/// peg ran 5° off its plan in 38 ms. Measured: 0.06 mm, 0.60°, forces within
/// 0.46 N of the plan.
#[test]
fn chain_fingers_follow_a_compliant_twist() {
    let (r, _) = run_on_chains(
        "tests/scripts/run/rapier_compliant_twist.dex",
        "use backend rapier",
    );
    assert!(r.ok(), "{:?}", r.error);
    off_plan_within(&r, 0, 0.2e-3, 1.0, Some(0.7));
}

/// |Σ f_finger + f_external − m a| at record `c` (N), a the second difference of
/// the measured positions of records `a`, `b`, `c` over their own steps.
fn newton_residual(a: &TraceRecord, b: &TraceRecord, c: &TraceRecord, mass_kg: f64) -> f64 {
    let (h1, h2) = (b.t - a.t, c.t - b.t);
    let x = |r: &TraceRecord| Vector3::from(r.position);
    let acc = ((x(c) - x(b)) / h2 - (x(b) - x(a)) / h1) / h2;
    let sum = c
        .fingers
        .iter()
        .fold(Vector3::from(c.external_force), |s, f| {
            s + Vector3::from(f.force)
        });
    (sum - acc * mass_kg).norm()
}

#[test]
fn the_chamfer_guides_an_offset_peg_into_the_hole() {
    let (r, sink) = run_on_rapier("examples/peg_in_hole_offset.dex");
    assert!(r.ok(), "{:?}", r.error);
    // It starts 1.5 mm off the axis; the guarded move stops on the chamfer, the
    // compliant move (which plans no sideways motion) on the table.
    let first = sink.records.first().expect("a trace");
    assert!(
        (first.position[0] + 1.5e-3).abs() < 1e-6,
        "{:?}",
        first.position
    );
    stopped_on(&r.moves[1].stop, &["contact(peg, block)"]);
    stopped_on(&r.moves[2].stop, &["contact(peg, table)"]);
    in_the_hole(sink.records.last().expect("a trace"));
}

/// `use backend rapier(fingers = …)` is checked: `chains` and `tips` are the models,
/// anything else is refused with a code.
#[test]
fn the_finger_model_is_a_checked_setting() {
    let text = std::fs::read_to_string(format!(
        "{}/tests/scripts/run/rapier_hold.dex",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (opt, want) in [
        (
            "fingers = chains",
            Some(dexl_lang::program::RapierFingers::Chains),
        ),
        (
            "fingers = tips",
            Some(dexl_lang::program::RapierFingers::Tips),
        ),
        ("fingers = bones", None),
        ("stiffness = 3", None),
    ] {
        let src = text.replace("use backend rapier", &format!("use backend rapier({opt})"));
        match (dexl_lang::check_source("hold.dex", &src), want) {
            (Ok(p), Some(w)) => assert_eq!(p.settings.rapier.fingers, w),
            (Err(d), None) => assert!(
                d.codes()
                    .iter()
                    .all(|c| *c == "dexl::arg::value" || *c == "dexl::arg::unknown"),
                "{:?}",
                d.codes()
            ),
            (r, w) => panic!("{opt}: {:?} for {w:?}", r.map(|p| p.settings.rapier)),
        }
    }
}

/// The peg of `rapier_hold.dex` with the fingers as multibody chains: the chains
/// hold it through the 2 s move (measured: 0.13 mm and 0.25° off its plan, every
/// finger's force within 0.45 N of the planned 7 N), and the run measures the joints
/// (positions, velocities and applied torques in the trace, every torque within
/// the Karlsruhe hand's 1 N·m). Before the joints were commanded with the commanded
/// object's velocity and the rolled tip centre, the peg turned 8° off its plan
/// 6 ms after the settle (`dexl::run::off_plan`).
#[test]
fn chain_fingers_hold_the_peg_and_measure_their_joints() {
    let (r, sink) = run_on_chains("tests/scripts/run/rapier_hold.dex", "use backend rapier");
    assert!(r.ok(), "{:?}", r.error);
    off_plan_within(&r, 0, 0.5e-3, 1.0, Some(0.7));
    let measured: Vec<_> = sink
        .records
        .iter()
        .flat_map(|rec| rec.fingers.iter())
        .filter(|f| !f.tau.is_empty())
        .collect();
    assert!(!measured.is_empty(), "no measured joints in the trace");
    for f in measured {
        assert_eq!((f.q.len(), f.qdot.len(), f.tau.len()), (3, 3, 3));
        assert!(f.tau.iter().all(|t| t.abs() <= 1.0 + 1e-12), "{:?}", f.tau);
    }
}
