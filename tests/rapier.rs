//! Runs on the rapier backend (docs/running.md, "The physical model"): the peg held
//! by friction alone for 2 s (`tests/scripts/run/rapier_hold.dex`) drifts < 1 mm
//! and turns < 1°, every measured finger force stays within 10 % of its planned
//! one, and a run is deterministic to the byte.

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
