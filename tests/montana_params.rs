//! Montana's parameters as a script writes them (Montana §2–5): a hand-less
//! contact's fingertip (`tip sphere(…)`, `tip curvatures(…)`, convex or concave),
//! the rolling resistance κ_f per contact (`rolling_resistance = … mm*s`) and the
//! full inertia tensor (`products_of_inertia`). Each is checked against the
//! paper's closed forms or a symmetry the paper's model has:
//!
//! - κ_f (Montana §5, after eq. 27): the eigenvalues that can be positive have
//!   the form λ(κ_f) = C(−κ_f + √(κ_f² + B)) with C, B independent of κ_f: fitted
//!   on two values of κ_f, the form predicts the measure at a third and at 0.
//! - Example 9 with hand-less ball tips: borderline iff R ≥ h, as with a hand.
//! - `curvatures(k1 = k2 = 1/R)` is `sphere(radius = R)`; concave tips (Montana
//!   §5: the sphere held by tips of radius > ρ) are borderline where convex ones
//!   are unstable.
//! - Turning the tips' principal directions and the inertia tensor together about
//!   the grasp axis of a sphere changes nothing; turning the tips alone (or
//!   dropping the products of inertia) does.

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{RunOptions, Session};
use serde_json::Value;

/// The stability JSON of `object` held on its z axis (or, `on_x`, its x axis: a
/// sphere's chart is singular at its poles) at `top` and `bottom` (mm) by two
/// hand-less contacts with options `o_top`, `o_bottom`, squeezed with 2 N.
fn stability_on(
    object: &str,
    on_x: bool,
    (top, bottom): (f64, f64),
    o_top: &str,
    o_bottom: &str,
) -> Value {
    let at = |v: f64, n: f64| {
        if on_x {
            format!("({v:.9}, 0, 0) mm normal ({n}, 0, 0)")
        } else {
            format!("(0, 0, {v:.9}) mm normal (0, 0, {n})")
        }
    };
    let src = format!(
        "set gravity = (0, 0, 0) m/s^2
{object}
grasp part {{
    top: PF at point {} mu = 0.5 {o_top}
    bottom: PF at point {} mu = 0.5 {o_bottom}
}}
FREE_MOVE translate (0, 0, 0) mm in 10 ms
    force internal (2) N
report grasp
",
        at(top, -1.0),
        at(bottom, 1.0)
    );
    let mut session = Session::new(RunOptions::default());
    let out = session
        .eval("montana.dex", &src, &mut NullSink)
        .unwrap_or_else(|d| panic!("{}\n{src}", d.render()));
    assert!(out.report.error.is_none(), "{:?}\n{src}", out.report.error);
    let st = out
        .report
        .reports
        .last()
        .map(|r| r["stability"].clone())
        .unwrap_or_else(|| panic!("no report\n{src}"));
    assert_eq!(st["analysed"], true, "{st:#}\n{src}");
    st
}

/// A grasp on the z axis.
fn stability(object: &str, top: f64, bottom: f64, o_top: &str, o_bottom: &str) -> Value {
    stability_on(object, false, (top, bottom), o_top, o_bottom)
}

/// A sphere of radius 30 mm held at (±30, 0, 0) mm.
fn on_sphere(inertia: &str, o_top: &str, o_bottom: &str) -> Value {
    stability_on(&sphere(inertia), true, (30.0, -30.0), o_top, o_bottom)
}

fn sphere(inertia: &str) -> String {
    format!("object part = sphere(radius = 30 mm) {{ mass = 100 g {inertia} }}")
}

fn measure(st: &Value) -> f64 {
    st["measure"].as_f64().unwrap_or(f64::NAN)
}

fn class(st: &Value) -> String {
    st["class"].as_str().unwrap_or("?").to_string()
}

/// Ball tips of radius 15 mm on a sphere of radius 30 mm are unstable; the
/// measure follows λ(κ) = C(−κ + √(κ² + B)) (Montana §5).
#[test]
fn rolling_resistance_follows_the_papers_closed_form() {
    let lam = |kappa_mm_s: f64| {
        let opt = format!("rolling_resistance = {kappa_mm_s} mm*s tip sphere(radius = 15 mm)");
        let st = on_sphere("", &opt, &opt);
        assert_eq!(class(&st), "unstable", "{st:#}");
        let used = st["rolling_resistance_m_s"][0].as_f64().unwrap_or(f64::NAN);
        assert!((used - kappa_mm_s * 1e-3).abs() < 1e-15, "κ_f used {used}");
        measure(&st)
    };
    let (k1, k2, k3) = (1e-3, 4e-3, 2e-3);
    let (l1, l2, l3) = (lam(1.0), lam(4.0), lam(2.0));
    // λ²u² + 2λκu = B with u = 1/C: two values give u and B.
    let u = 2.0 * (l2 * k2 - l1 * k1) / (l1 * l1 - l2 * l2);
    let b = l1 * l1 * u * u + 2.0 * l1 * k1 * u;
    assert!(u > 0.0 && b > 0.0, "C = {}, B = {b}", 1.0 / u);
    let predict = |k: f64| (-k + (k * k + b).sqrt()) / u;
    println!(
        "κ_f: C = {:.6e}, B = {b:.6e}; λ(2 mm·s) = {l3:.9e} (predicted {:.9e})",
        1.0 / u,
        predict(k3)
    );
    assert!(
        (l3 - predict(k3)).abs() < 1e-6 * l3,
        "{l3} vs {}",
        predict(k3)
    );
    let l0 = lam(0.0);
    assert!(
        (l0 - predict(0.0)).abs() < 1e-6 * l0,
        "{l0} vs {}",
        predict(0.0)
    );
    // The default is 2 mm·s.
    let st = on_sphere(
        "",
        "tip sphere(radius = 15 mm)",
        "tip sphere(radius = 15 mm)",
    );
    assert!((measure(&st) - l3).abs() < 1e-12 * l3);
}

/// Example 9 with hand-less ball tips: cone of height h = 40 mm, tips of radius
/// R at the peak and the base centre: borderline iff R ≥ h, within 1e-6 m.
#[test]
fn example9_with_hand_less_ball_tips() {
    let h = 40.0;
    let cone = format!("object part = cone(radius = 15 mm, height = {h} mm) {{ mass = 100 g }}");
    let unstable = |r_m: f64| {
        let tip = format!("tip sphere(radius = {:.9} mm)", r_m * 1e3);
        class(&stability(&cone, h, 0.0, &tip, &tip)) == "unstable"
    };
    let (mut lo, mut hi) = (0.02, 0.08);
    assert!(unstable(lo) && !unstable(hi));
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r_star = 0.5 * (lo + hi);
    println!("Example 9 (hand-less tips): borderline R = {r_star:.9} m (Montana: h = 0.04 m)");
    assert!((r_star - 0.04).abs() < 1e-6, "borderline R = {r_star} m");
}

/// Equal principal curvatures are a ball; concave tips hold a sphere where convex
/// ones of the same size do not.
#[test]
fn curvatures_equal_a_sphere_and_concave_tips_are_borderline() {
    let ball = on_sphere(
        "",
        "tip sphere(radius = 20 mm)",
        "tip sphere(radius = 20 mm)",
    );
    let curv = "tip curvatures(k1 = 0.05 mm^-1, k2 = 0.05 mm^-1, direction = (0, 1, 0))";
    let same = on_sphere("", curv, curv);
    assert_eq!(class(&ball), "unstable");
    assert_eq!(class(&same), class(&ball));
    assert!((measure(&same) - measure(&ball)).abs() < 1e-9 * measure(&ball));
    // Concave, radius 60 mm > ρ = 30 mm.
    let cup =
        "tip curvatures(k1 = -0.016666667 mm^-1, k2 = -0.016666667 mm^-1, direction = (0, 1, 0))";
    let held = on_sphere("", cup, cup);
    assert_eq!(class(&held), "borderline", "{held:#}");
}

/// A sphere held at (±ρ, 0, 0) is symmetric about x: turning the tips' principal
/// directions and the inertia tensor together by 30° about x leaves the measure;
/// the tensor's products are used (dropping them changes it), and turning the
/// tips alone changes it.
#[test]
fn products_of_inertia_turn_with_the_tips() {
    let (ix, iy, iz) = (3e-5_f64, 4e-5_f64, 1e-5_f64);
    let a = 30f64.to_radians();
    let (c, s) = (a.cos(), a.sin());
    // R diag(ix, iy, iz) Rᵀ about x.
    let (iyy, izz, iyz) = (
        c * c * iy + s * s * iz,
        s * s * iy + c * c * iz,
        c * s * (iy - iz),
    );
    let tips =
        |dir: &str| format!("tip curvatures(k1 = 0.08 mm^-1, k2 = 0.03 mm^-1, direction = {dir})");
    let run = |inertia: String, dir: &str| measure(&on_sphere(&inertia, &tips(dir), &tips(dir)));
    let base = run(
        format!("inertia = ({ix:e}, {iy:e}, {iz:e}) kg*m^2"),
        "(0, 1, 0)",
    );
    let dir30 = format!("(0, {c:.15}, {s:.15})");
    let turned = run(
        format!(
            "inertia = ({ix:e}, {iyy:e}, {izz:e}) kg*m^2 products_of_inertia = (0, 0, {iyz:e}) kg*m^2"
        ),
        &dir30,
    );
    let no_products = run(
        format!("inertia = ({ix:e}, {iyy:e}, {izz:e}) kg*m^2"),
        &dir30,
    );
    let tips_alone = run(format!("inertia = ({ix:e}, {iy:e}, {iz:e}) kg*m^2"), &dir30);
    println!("measure: {base:.9e}, turned {turned:.9e}, without products {no_products:.9e}, tips alone {tips_alone:.9e}");
    assert!(base > 0.0);
    assert!((turned - base).abs() < 1e-7 * base, "{turned} vs {base}");
    assert!((no_products - base).abs() > 1e-3 * base);
    assert!((tips_alone - base).abs() > 1e-3 * base);
}
