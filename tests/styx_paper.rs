//! Murray 1989 §4.3–4.4 from the script: `tests/scripts/run/styx_compare.dex`
//! (the §4 circle, 5 cm at 0.5 Hz, 4 s per trial, on the simulated Styx) runs the
//! five control laws with the fixed gains of §4.1 and joint control and computed
//! torque with a 10 % wrong radius estimate; the `report tracking` rows must show
//! the paper's conclusions (tolerances below, figures measured in
//! docs/math/styx.md):
//!
//! | conclusion (Murray 1989) | asserted | measured |
//! | --- | --- | --- |
//! | computed torque the best (§4.1.3) | CT completes; its rms position and orientation errors are the smallest of the laws that complete (the others lose the grasp) | 2.21 mm, 2.04° |
//! | joint: position comparable, orientation much larger (§4.1.3) | rms position ≤ 3× CT's; rms orientation ≥ 2× CT's | 2.2×, 3.2× |
//! | force transformation the worst by a wide margin (§4.1.2) | rms position ≥ 2× and rms orientation ≥ 3× those of joint and CT, or it loses the grasp | 3.6×, 5.6×; lost at 2.1 s |
//! | natural and stiffness with fixed gains barely usable (§4.1.4) | both lose the grasp | within 25 ms |
//! | a 10 % radius error moves joint control by millimetres, not CT (§4.1.1, §4.1.3) | joint's rms position changes by ≥ 1 mm; CT's by ≤ 0.01 mm | 2.04 mm; 0 |
//! | CT holds the commanded squeeze (§3.6) | rms \|measured − commanded\| ≤ 0.1 N and max ≤ 0.3 N of the 0.3 N squeeze | 0.068 N, 0.246 N |

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{Interpreter, RunOptions};
use serde_json::Value;

struct Row {
    controller: String,
    radius_estimate_m: f64,
    rms_position_m: f64,
    rms_orientation_rad: f64,
    rms_internal_n: f64,
    max_internal_n: f64,
    failed: Option<String>,
}

fn rows() -> Vec<Row> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scripts/run/styx_compare.dex"
    );
    let text = std::fs::read_to_string(path).expect("the script exists");
    let program = dexl_lang::check_source(path, &text).expect("the script checks");
    let report = Interpreter::new(program, RunOptions::default()).run(&mut NullSink);
    assert!(report.ok(), "{:?}", report.error);
    let table = report
        .reports
        .iter()
        .find(|r| r["kind"] == "tracking")
        .expect("the script ends with `report tracking`");
    let f = |v: &Value, k: &str| v[k].as_f64().expect("a number");
    table["moves"]
        .as_array()
        .expect("rows")
        .iter()
        .map(|v| Row {
            controller: v["controller"].as_str().expect("a law").to_string(),
            radius_estimate_m: f(v, "radius_estimate_m"),
            rms_position_m: f(v, "rms_position_m"),
            rms_orientation_rad: f(v, "rms_orientation_rad"),
            rms_internal_n: f(v, "rms_internal_n"),
            max_internal_n: f(v, "max_internal_n"),
            failed: v["failed"].as_str().map(str::to_string),
        })
        .collect()
}

#[test]
fn styx_compare_shows_the_conclusions_of_murray_1989_section_4() {
    let rows = rows();
    let names: Vec<&str> = rows.iter().map(|r| r.controller.as_str()).collect();
    assert_eq!(
        names,
        [
            "joint",
            "force_transform",
            "computed_torque",
            "natural",
            "stiffness",
            "joint",
            "computed_torque"
        ]
    );
    let (joint, ft, ct, natural, stiffness, joint_r, ct_r) = (
        &rows[0], &rows[1], &rows[2], &rows[3], &rows[4], &rows[5], &rows[6],
    );
    assert!((joint_r.radius_estimate_m - 0.0275).abs() < 1e-12);
    assert!((ct_r.radius_estimate_m - 0.0275).abs() < 1e-12);
    // Computed torque: completes, and is the best of the laws that complete.
    assert!(ct.failed.is_none(), "{:?}", ct.failed);
    for r in rows[..5].iter().filter(|r| r.failed.is_none()) {
        assert!(ct.rms_position_m <= r.rms_position_m, "{}", r.controller);
        assert!(
            ct.rms_orientation_rad <= r.rms_orientation_rad,
            "{}",
            r.controller
        );
    }
    // Joint control: position of the same order, orientation clearly larger.
    assert!(joint.failed.is_none(), "{:?}", joint.failed);
    assert!(joint.rms_position_m <= 3.0 * ct.rms_position_m);
    assert!(joint.rms_orientation_rad >= 2.0 * ct.rms_orientation_rad);
    // Force transformation: the worst by a wide margin (here it also loses the grasp).
    for r in [joint, ct] {
        assert!(
            ft.rms_position_m >= 2.0 * r.rms_position_m,
            "{}",
            r.controller
        );
        assert!(ft.rms_orientation_rad >= 3.0 * r.rms_orientation_rad);
    }
    // Natural and stiffness control with the fixed gains lose the grasp.
    for r in [natural, stiffness] {
        let why = r.failed.as_deref().unwrap_or("");
        assert!(
            why.starts_with("dexl::run::lost_contact")
                || why.starts_with("dexl::run::physics_slip"),
            "{}: {why}",
            r.controller
        );
    }
    // A 10 % radius error: millimetres for joint control, nothing for computed torque.
    assert!(joint_r.failed.is_none() && ct_r.failed.is_none());
    assert!((joint_r.rms_position_m - joint.rms_position_m).abs() >= 1e-3);
    assert!((ct_r.rms_position_m - ct.rms_position_m).abs() <= 1e-5);
    // The squeeze computed torque commands (0.3 N) is held.
    assert!(ct.rms_internal_n <= 0.1, "{}", ct.rms_internal_n);
    assert!(ct.max_internal_n <= 0.3, "{}", ct.max_internal_n);
}
