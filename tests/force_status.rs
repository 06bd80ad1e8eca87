//! Property: whatever the grasp, a `report forces` answer that says `optimal`
//! satisfies every constraint of its problem (the Karlsruhe paper §6.1): equilibrium
//! with the whole external wrench (gravity and the `load`), every exact Coulomb cone,
//! the soft fingers' torsional limit and the normal-force bounds. Random grasps of a
//! sphere (2–4 PF/SF contacts, random μ, bounds and load) are fed to every force
//! method through a session, as `dexl run` runs them, and every answer is checked
//! here from the printed forces, independently of the status computation. (The
//! grasps are hand-less, so there are no joint torque limits to check; those are
//! covered by `tests/scripts/run/torque_limit.dex`.)

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{RunOptions, Session};
use proptest::prelude::*;
use serde_json::Value;
use std::fmt::Write as _;

/// One random contact: its direction on the sphere, model, μ, γ.
#[derive(Debug, Clone)]
struct C {
    lon: f64,
    lat: f64,
    sf: bool,
    mu: f64,
    gamma_mm: f64,
}

#[derive(Debug, Clone)]
struct Grasp {
    contacts: Vec<C>,
    lo: f64,
    hi: f64,
    load: [f64; 3],
    moment: [f64; 3],
}

const R_MM: f64 = 30.0;

/// `x` as the script prints it, to `1/scale`.
fn round(x: f64, scale: f64) -> f64 {
    (x * scale).round() / scale
}

fn contact() -> impl Strategy<Value = C> {
    (
        0.0..360.0f64,
        -70.0..70.0f64,
        any::<bool>(),
        0.1..1.2f64,
        0.1..3.0f64,
    )
        .prop_map(|(lon, lat, sf, mu, gamma_mm)| C {
            lon,
            lat,
            sf,
            mu: round(mu, 1e4),
            gamma_mm: round(gamma_mm, 1e4),
        })
}

fn grasp() -> impl Strategy<Value = Grasp> {
    (
        prop::collection::vec(contact(), 2..=4),
        0.0..2.0f64,
        1.0..30.0f64,
        prop::array::uniform3(-2.0..2.0f64),
        prop::array::uniform3(-0.03..0.03f64),
    )
        .prop_map(|(contacts, lo, span, load, moment)| Grasp {
            contacts,
            lo: round(lo, 1e4),
            hi: round(lo + span, 1e4),
            load: load.map(|x| round(x, 1e4)),
            moment: moment.map(|x| round(x, 1e5)),
        })
}

/// The script of `g`, and the inward unit normal of each contact as the
/// runtime reads it (the printed normal, normalised).
fn script(g: &Grasp) -> (String, Vec<[f64; 3]>) {
    let mut s =
        format!("object part = sphere(radius = {R_MM} mm) {{ mass = 100 g }}\ngrasp part {{\n");
    let mut normals = Vec::new();
    for (i, c) in g.contacts.iter().enumerate() {
        let (lo, la) = (c.lon.to_radians(), c.lat.to_radians());
        let u = [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()].map(|x| round(x, 1e6));
        let p = u.map(|x| x * R_MM);
        let un = (u.iter().map(|x| x * x).sum::<f64>()).sqrt();
        normals.push(u.map(|x| -x / un));
        let _ = write!(
            s,
            "    c{}: {} at point ({:.6}, {:.6}, {:.6}) mm normal ({:.6}, {:.6}, {:.6}) mu = {:.4}",
            i + 1,
            if c.sf { "SF" } else { "PF" },
            p[0],
            p[1],
            p[2],
            -u[0],
            -u[1],
            -u[2],
            c.mu
        );
        if c.sf {
            let _ = write!(s, " mu_torsion = {:.4} mm", c.gamma_mm);
        }
        s.push('\n');
    }
    let _ = writeln!(s, "    normal_force in [{:.4}, {:.4}] N\n}}", g.lo, g.hi);
    let _ = writeln!(
        s,
        "load part force ({:.4}, {:.4}, {:.4}) N moment ({:.5}, {:.5}, {:.5}) N*m",
        g.load[0], g.load[1], g.load[2], g.moment[0], g.moment[1], g.moment[2]
    );
    let n = g.contacts.len();
    let pairs = n * (n - 1) / 2;
    let squeeze: Vec<&str> = (0..pairs).map(|_| "2").collect();
    for m in [
        "min_normal".to_string(),
        "max_margin".to_string(),
        "max_margin(facets = 8)".to_string(),
        "max_margin(method = hooke_jeeves)".to_string(),
        "max_margin(method = hooke_jeeves, facets = 8)".to_string(),
        "stable(min_security = 0.3)".to_string(),
        "secure(min_stability = 0.3)".to_string(),
        format!("internal ({}) N", squeeze.join(", ")),
        "barkat(s_max = 10 N)".to_string(),
    ] {
        let _ = writeln!(s, "report forces with {m}");
    }
    (s, normals)
}

mod common;

fn v3(v: &Value) -> [f64; 3] {
    common::v3(v).expect("a vector of numbers")
}

/// Every constraint of the problem on one report, from its printed numbers.
fn check_optimal(g: &Grasp, normals: &[[f64; 3]], r: &Value) -> Result<(), String> {
    let method = r["method"].as_str().unwrap_or("?");
    let contacts = r["contacts"].as_array().ok_or("no contacts")?;
    if contacts.len() != g.contacts.len() {
        return Err(format!(
            "{method}: optimal with {} contacts",
            contacts.len()
        ));
    }
    let scale = contacts
        .iter()
        .map(|c| c["normal_N"].as_f64().unwrap_or(f64::NAN).abs())
        .fold(1e-3, f64::max);
    let tol = 1e-6 * scale;
    let w = &r["external_wrench"];
    let (f, m) = (v3(&w["force_N"]), v3(&w["moment_N_m"]));
    // The wrench the report balances is the script's: gravity (−0.981 N in z,
    // through the centre) plus the load.
    let expect_f = [g.load[0], g.load[1], g.load[2] - 0.1 * 9.81];
    for k in 0..3 {
        if (f[k] - expect_f[k]).abs() > 1e-9 || (m[k] - g.moment[k]).abs() > 1e-9 {
            return Err(format!("{method}: balances {f:?} {m:?}, not the load"));
        }
    }
    for ((c, spec), n_in) in contacts.iter().zip(&g.contacts).zip(normals) {
        let name = c["name"].as_str().unwrap_or("?");
        let (fc, mc) = (v3(&c["force_N"]), v3(&c["moment_N_m"]));
        // Normal and tangential parts from the force vector and the inward normal.
        let normal: f64 = (0..3).map(|k| fc[k] * n_in[k]).sum();
        let t2: f64 = (0..3).map(|k| (fc[k] - normal * n_in[k]).powi(2)).sum();
        let tangential = t2.sqrt();
        if normal < g.lo - tol || normal > g.hi + tol {
            return Err(format!(
                "{method}: `{name}` normal {normal} N outside [{}, {}] N",
                g.lo, g.hi
            ));
        }
        if tangential > spec.mu * normal + tol {
            return Err(format!(
                "{method}: `{name}` outside its cone: |f_t| = {tangential} > μ f_n = {}",
                spec.mu * normal
            ));
        }
        let m_n: f64 = (0..3).map(|k| mc[k] * n_in[k]).sum();
        let gamma = if spec.sf { spec.gamma_mm * 1e-3 } else { 0.0 };
        if m_n.abs() > gamma * normal + tol * 1e-3 {
            return Err(format!(
                "{method}: `{name}` torsion {m_n} N·m over γ f_n = {}",
                gamma * normal
            ));
        }
    }
    let (res, wn) = common::wrench_residual(r)?;
    if res > 1e-9 * (1.0 + wn) {
        return Err(format!("{method}: {res:.3e} of the wrench unbalanced"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn every_optimal_answer_satisfies_every_constraint(g in grasp()) {
        let (src, normals) = script(&g);
        let mut session = Session::new(RunOptions::default());
        let out = session.eval("random.dex", &src, &mut NullSink);
        let report = match out {
            Ok(o) => o.report,
            Err(d) => return Err(TestCaseError::fail(format!("does not check: {}\n{src}", d.render()))),
        };
        prop_assert!(report.error.is_none(), "{:?}\n{src}", report.error);
        let mut statuses = Vec::new();
        for r in &report.reports {
            let status = r["status"].as_str().unwrap_or("?").to_string();
            prop_assert!(
                ["optimal", "stopped", "infeasible"].contains(&status.as_str()),
                "status {status}"
            );
            if status == "optimal" {
                if let Err(e) = check_optimal(&g, &normals, r) {
                    return Err(TestCaseError::fail(format!("{e}\n{src}\n{r:#}")));
                }
            }
            statuses.push(status);
        }
        prop_assert_eq!(statuses.len(), 9);
    }
}
