//! `report tracking` (docs/language.md): one row per Styx move run so far — its
//! law, gains, loop rates and radius estimate beside the tracking errors of Murray
//! 1989 §4 (position and orientation, rms and max; the internal-force error; the
//! time at the torque limit) — as JSON and as a text table.

use crate::backend::styx::StyxTracking;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// The report's JSON: `{"kind": "tracking", "moves": [{"move": 1, …}, …]}`.
pub fn json(rows: &[(usize, StyxTracking)]) -> Value {
    json!({
        "kind": "tracking",
        "moves": rows
            .iter()
            .map(|(i, t)| {
                let mut v = serde_json::to_value(t).unwrap_or(Value::Null);
                v["move"] = json!(i + 1);
                v
            })
            .collect::<Vec<_>>(),
    })
}

/// The report as a text table, errors in mm, degrees and N.
pub fn render(r: &Value) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "tracking (Styx, every control tick): position rms/max mm, orientation rms/max deg, internal force rms/max N, saturated s"
    );
    let _ = writeln!(
        s,
        "  move  controller       gains       update  control  radius est.   pos rms  pos max   ori rms  ori max   int rms  int max   sat s"
    );
    let rows = r["moves"].as_array().map_or(&[][..], |a| &a[..]);
    if rows.is_empty() {
        let _ = writeln!(s, "  (no Styx move has run)");
    }
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    for v in rows {
        let _ = writeln!(
            s,
            "  {:>4}  {:<15}  {:<10}  {:>3.0} Hz  {:>4.0} Hz  {:>7.2} mm  {:>8.3} {:>8.3}  {:>8.3} {:>8.3}  {:>8.4} {:>8.4}  {:>6.3}",
            v["move"].as_u64().unwrap_or(0),
            v["controller"].as_str().unwrap_or("?"),
            v["gains"].as_str().unwrap_or("?"),
            f(v, "update_hz"),
            f(v, "control_hz"),
            f(v, "radius_estimate_m") * 1e3,
            f(v, "rms_position_m") * 1e3,
            f(v, "max_position_m") * 1e3,
            f(v, "rms_orientation_rad").to_degrees(),
            f(v, "max_orientation_rad").to_degrees(),
            f(v, "rms_internal_n"),
            f(v, "max_internal_n"),
            f(v, "saturated_s"),
        );
        if let Some(why) = v["failed"].as_str() {
            let _ = writeln!(s, "        failed (errors above up to then): {why}");
        }
    }
    s
}
