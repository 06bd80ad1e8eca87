//! Montana's examples with vertex contacts, run as a user writes them (Montana §5,
//! Examples 8, 9 and 13): a hand of two vertical gantry fingers with ball tips
//! presses on the peak and the base centre of a cone (or on opposite face centres
//! of a cube), squeezed with 2 N, and `report grasp` classifies the grasp. The
//! borderlines the paper states are found by bisection on the script's parameters
//! and must lie within 1e-6 m of the paper's (the bisection stops at 1e-9 m).
//!
//! - Example 8: cube of side l, tips of radius R at opposite face centres:
//!   borderline iff 2R ≥ l.
//! - Example 9: cone of height h, tips of radius R at the peak (a vertex, k = ∞)
//!   and the base centre: borderline iff R ≥ h.
//! - Example 13: tips of radii r₁ < r₂: with r₁ on the base the grasp is borderline
//!   iff h ≤ r₁ (manipulability 1/r₁), with r₂ on the base iff h ≤ r₂ (1/r₂).

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{RunOptions, Session};
use serde_json::Value;

/// The `report grasp` of an object held between a top finger (tip radius
/// `r_top`, touching `top` with normal −z) and a bottom finger (`r_bottom`,
/// touching `bottom` with normal +z), all lengths in m.
fn report(object: &str, top: f64, bottom: f64, r_top: f64, r_bottom: f64) -> Value {
    let mm = |v: f64| v * 1e3;
    let src = format!(
        "set gravity = (0, 0, 0) m/s^2
hand gantry {{
    finger top {{
        base = at (0, 0, 400) mm rot y 90 deg
        joint reach prismatic axis (1, 0, 0) limits [0, 800] mm force <= 20 N home = 100 mm
        joint side prismatic axis (0, 1, 0) limits [-20, 20] mm force <= 20 N
        joint lift prismatic axis (0, 0, 1) limits [-20, 20] mm force <= 20 N
        tip hemisphere(radius = {:.9} mm)
    }}
    finger bottom {{
        base = at (0, 0, -400) mm rot y -90 deg
        joint reach prismatic axis (1, 0, 0) limits [0, 800] mm force <= 20 N home = 100 mm
        joint side prismatic axis (0, 1, 0) limits [-20, 20] mm force <= 20 N
        joint lift prismatic axis (0, 0, 1) limits [-20, 20] mm force <= 20 N
        tip hemisphere(radius = {:.9} mm)
    }}
}}
{object}
grasp part with gantry {{
    top: PF at point (0, 0, {:.9}) mm normal (0, 0, -1) mu = 0.5
    bottom: PF at point (0, 0, {:.9}) mm normal (0, 0, 1) mu = 0.5
}}
FREE_MOVE translate (0, 0, 0) mm in 10 ms
    force internal (2) N
report grasp
",
        mm(r_top),
        mm(r_bottom),
        mm(top),
        mm(bottom)
    );
    let mut session = Session::new(RunOptions::default());
    let out = session
        .eval("montana.dex", &src, &mut NullSink)
        .unwrap_or_else(|d| panic!("{}\n{src}", d.render()));
    assert!(out.report.error.is_none(), "{:?}\n{src}", out.report.error);
    out.report
        .reports
        .last()
        .cloned()
        .unwrap_or_else(|| panic!("no report\n{src}"))
}

fn cone(h: f64) -> String {
    format!(
        "object part = cone(radius = 15 mm, height = {:.9} mm) {{ mass = 100 g }}",
        h * 1e3
    )
}

/// Class (`borderline` / `unstable`) and manipulability of the cone grasp.
fn cone_grasp(h: f64, r_apex: f64, r_base: f64) -> (String, f64) {
    let r = report(&cone(h), h, 0.0, r_apex, r_base);
    let st = &r["stability"];
    assert_eq!(st["analysed"], true, "{r:#}");
    (
        st["class"].as_str().unwrap_or("?").to_string(),
        st["manipulability"].as_f64().unwrap_or(f64::NAN),
    )
}

/// The value in [lo, hi] where `unstable` changes, to 1e-9 m.
fn bisect(mut lo: f64, mut hi: f64, unstable: impl Fn(f64) -> bool) -> f64 {
    let at_lo = unstable(lo);
    assert_ne!(at_lo, unstable(hi), "no change of class in [{lo}, {hi}]");
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Example 9: h = 40 mm; the borderline R = h.
#[test]
fn example9_cone_peak_and_base_borderline_is_r_eq_h() {
    let h = 0.04;
    let r_star = bisect(0.02, 0.08, |r| cone_grasp(h, r, r).0 == "unstable");
    println!("Example 9: borderline R = {r_star:.9} m (Montana: h = {h} m)");
    assert!(
        (r_star - h).abs() < 1e-6,
        "borderline R = {r_star} m, Montana: R = h = {h} m"
    );
}

/// Example 13: r₁ = 20 mm, r₂ = 35 mm; bisection on the cone's height h.
#[test]
fn example13_the_pairing_decides() {
    let (r1, r2) = (0.02, 0.035);
    // r₁ on the base (r₂ on the peak): borderline iff h ≤ r₁.
    let h1 = bisect(0.01, 0.06, |h| cone_grasp(h, r2, r1).0 == "unstable");
    println!("Example 13: r₁ on the base, borderline h = {h1:.9} m (Montana: r₁ = {r1} m)");
    assert!(
        (h1 - r1).abs() < 1e-6,
        "borderline h = {h1} m, Montana: r₁ = {r1} m"
    );
    // r₂ on the base: borderline iff h ≤ r₂.
    let h2 = bisect(0.01, 0.06, |h| cone_grasp(h, r1, r2).0 == "unstable");
    println!("Example 13: r₂ on the base, borderline h = {h2:.9} m (Montana: r₂ = {r2} m)");
    assert!(
        (h2 - r2).abs() < 1e-6,
        "borderline h = {h2} m, Montana: r₂ = {r2} m"
    );
    // Between them the pairing decides; the manipulability is 1/r of the base tip.
    let h = 0.5 * (r1 + r2);
    let (small_base, m1) = cone_grasp(h, r2, r1);
    let (large_base, m2) = cone_grasp(h, r1, r2);
    assert_eq!(
        (small_base.as_str(), large_base.as_str()),
        ("unstable", "borderline")
    );
    assert!((m1 - 1.0 / r1).abs() < 1e-9 / r1, "manipulability {m1}");
    assert!((m2 - 1.0 / r2).abs() < 1e-9 / r2, "manipulability {m2}");
}

/// Example 8: cube of side l = 60 mm; the borderline R = l/2.
#[test]
fn example8_cube_borderline_is_2r_eq_l() {
    let l: f64 = 0.06;
    let cube = format!(
        "object part = box(size = ({0:.9}, {0:.9}, {0:.9}) mm) {{ mass = 100 g }}",
        l * 1e3
    );
    let class = |r: f64| {
        let rep = report(&cube, l / 2.0, -l / 2.0, r, r);
        rep["stability"]["class"]
            .as_str()
            .unwrap_or("?")
            .to_string()
    };
    let r_star = bisect(0.01, 0.06, |r| class(r) == "unstable");
    println!(
        "Example 8: borderline R = {r_star:.9} m (Montana: l/2 = {} m)",
        l / 2.0
    );
    assert!(
        (r_star - l / 2.0).abs() < 1e-6,
        "borderline R = {r_star} m, Montana: l/2 = {} m",
        l / 2.0
    );
}

/// A point on no patch, edge or vertex is refused by the checker
/// (`dexl::range::surface`, how far it is in the help line), so `check` refuses
/// it as `run` does, instead of a report that says "not analysed".
#[test]
fn a_point_off_every_patch_edge_and_vertex_is_a_checker_error() {
    let h = 0.04;
    // 3 mm above the peak: on nothing.
    let src = format!(
        "{}
grasp part {{
    top: PF at point (0, 0, {:.3}) mm normal (0, 0, -1) mu = 0.5
    bottom: PF at point (0, 0, 0) mm normal (0, 0, 1) mu = 0.5
}}
report grasp
",
        cone(h),
        (h + 0.003) * 1e3
    );
    let err = dexl_lang::check_source("off.dex", &src).expect_err("a point in the air checks");
    let text = err.render();
    assert!(text.contains("dexl::range::surface"), "{text}");
    assert!(text.contains("contact `top`"), "{text}");
    assert!(text.contains("3 mm from the object's surface"), "{text}");
    let mut session = Session::new(RunOptions::default());
    assert!(session.eval("off.dex", &src, &mut NullSink).is_err());
}
