//! Runs on the rapier backend (docs/running.md, "The physical model"): the peg held
//! by friction alone for 2 s (`tests/scripts/run/rapier_hold.dex`) drifts < 1 mm
//! and turns < 1°, every measured finger force stays within 10 % of its planned
//! one, its measured forces balance m·a on every record, and a run is
//! deterministic to the byte; `examples/peg_in_hole.dex` on
//! rapier stops its guarded move on the measured contact or force and ends with
//! the peg's axis within 0.5 mm of the hole's and its depth within 1 mm of the
//! script's target.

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
    let physics = r.moves[0].physics.as_ref().expect("plan versus physics");
    // The plan lifts the peg by 1 mm in 2 s; the physics stays within 1 mm and 1°.
    assert!(physics.max_position_dev_m < 1e-3, "{physics:?}");
    assert!(
        physics.max_rotation_dev_rad < 1f64.to_radians(),
        "{physics:?}"
    );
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
        let (h1, h2) = (b.t - a.t, c.t - b.t);
        let x = |rec: &TraceRecord| Vector3::from(rec.position);
        let acc = ((x(c) - x(b)) / h2 - (x(b) - x(a)) / h1) / h2;
        let sum = c
            .fingers
            .iter()
            .fold(Vector3::from(c.external_force), |s, f| {
                s + Vector3::from(f.force)
            });
        let residual = (sum - acc * MASS_KG).norm();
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
fn forces_on_their_cones_slip_in_physics() {
    let (r, _) = run("tests/scripts/run/rapier_min_normal_slips.dex");
    let e = r.error.expect("min_normal leaves no reserve to the cones");
    assert_eq!(e.code.as_str(), "dexl::run::physics_slip");
}

#[test]
fn the_peg_goes_into_the_hole_on_rapier() {
    let path = format!("{}/examples/peg_in_hole.dex", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let program = dexl_lang::check_source(&path, &text).expect("the script checks");
    let mut sink = Keep::default();
    let mut interp = Interpreter::new(program, RunOptions::default());
    interp.set_backend(Some(dexl_lang::program::Backend::Rapier));
    let r = interp.run(&mut sink);
    assert!(r.ok(), "{:?}", r.error);
    assert_eq!(r.backend, "rapier");
    // The guarded move stops on the measured contact or force, never on its timeout.
    match &r.moves[1].stop {
        StopReason::Held(atoms) => {
            for a in atoms {
                assert!(
                    matches!(a, Held::Atom(w) if w.starts_with("contact(") || w.starts_with("fz")),
                    "the guarded move stopped on {a:?}"
                );
            }
        }
        other => panic!("the guarded move stopped by {other:?}"),
    }
    // The hole's axis is the world z axis through (0, 0); the script's target puts
    // the peg's centre at z = -185 mm (its end on the table, 20 mm deep).
    let last = sink.records.last().expect("a trace");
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
