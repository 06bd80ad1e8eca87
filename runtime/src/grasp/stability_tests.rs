//! Tests of stability Ψ and security Ω (the Karlsruhe paper §5): single forces and pyramid
//! faces by hand, the stability search with minimum security and the security
//! search with minimum stability, the pyramid against the cone, bad input and the
//! pairwise squeezes.

use super::*;
use dexl_lang::run_error::RunCode;
use nalgebra::Vector3;

fn cone(mu: f64, f_max: f64) -> TruncatedCone {
    TruncatedCone::new(mu, f_max, ConeShape::Circular).unwrap()
}

/// Hand-computed Ψ_i: μ = 0.5, f_max = 10 N, √(1+μ²) = 1.118034.
#[test]
fn stability_of_single_forces_by_hand() {
    let c = cone(0.5, 10.0);
    let k = 1.25f64.sqrt();
    // On the axis, f_n = 4 N: side 0.5·4/1.118 = 1.788854, bottom 6 → Ψ = 1.788854.
    let on_axis = Vector3::new(0.0, 0.0, 4.0);
    assert!((c.side_distance(&on_axis) - 2.0 / k).abs() < 1e-12);
    assert!((c.stability(&on_axis) - 1.788_854_381_999_831_7).abs() < 1e-12);
    // On the axis near the bottom, f_n = 9 N: bottom distance 1 N < side 2.012.
    assert!((c.stability(&Vector3::new(0.0, 0.0, 9.0)) - 1.0).abs() < 1e-12);
    // On the side: |f_t| = μ f_n = (1.2, 1.6) for f_n = 4 → Ψ = 0.
    assert!(c.stability(&Vector3::new(1.2, 1.6, 4.0)).abs() < 1e-12);
    // Outside: f_t = (3, 0), f_n = 2 → (1 − 3)/1.118 = −1.788854.
    assert!((c.stability(&Vector3::new(3.0, 0.0, 2.0)) + 2.0 / k).abs() < 1e-12);
    // Beyond the bottom: f_n = 12 N → −2.
    assert!((c.stability(&Vector3::new(0.0, 0.0, 12.0)) + 2.0).abs() < 1e-12);
    // Inscribed ball: sin α = 0.5/1.118 = 0.447214, r = 10·0.447214/1.447214 = 3.090170.
    let s = 0.5 / k;
    assert!((c.max_stability() - 10.0 * s / (1.0 + s)).abs() < 1e-12);
    assert!((c.max_stability() - 3.090_169_943_749_474).abs() < 1e-12);
    // At the ball's centre both faces are at r.
    let centre = Vector3::new(0.0, 0.0, 10.0 / (1.0 + s));
    assert!((c.side_distance(&centre) - c.max_stability()).abs() < 1e-12);
    assert!((c.bottom_distance(&centre) - c.max_stability()).abs() < 1e-12);
}

/// The four-sided pyramid has μ' = μ/√2 (the Karlsruhe paper §6.1).
#[test]
fn pyramid_faces_by_hand() {
    let c = TruncatedCone::new(0.5, 10.0, ConeShape::Pyramid { facets: 4 }).unwrap();
    let mp = 0.5 / 2f64.sqrt();
    assert!((c.mu_face() - mp).abs() < 1e-15);
    let k = mp.hypot(1.0);
    // f_t = (1, 0.5), f_n = 4: worst face +x: (μ'·4 − 1)/k.
    let f = Vector3::new(1.0, 0.5, 4.0);
    assert!((c.side_distance(&f) - (mp * 4.0 - 1.0) / k).abs() < 1e-12);
    // The pyramid edge (μ'f_n, μ'f_n, f_n) lies on the circular cone: Ψ = 0.
    let edge = Vector3::new(mp * 4.0, mp * 4.0, 4.0);
    assert!(c.side_distance(&edge).abs() < 1e-12);
    assert!(cone(0.5, 10.0).side_distance(&edge).abs() < 1e-12);
    // The pyramid lies inside the cone: Ψ_pyramid ≤ Ψ_cone.
    assert!(c.stability(&f) <= cone(0.5, 10.0).stability(&f));
}

use crate::grasp::testutil::tripod;

/// Ω_max and Ω of a hand-made grasp force: three contacts, f_max = 10 N, μ = 0.5.
#[test]
fn security_by_hand() {
    let cs = GraspCones::uniform(&tripod(), 10.0, ConeShape::Circular).unwrap();
    let omax = 3.0 * 10.0 * 1.25f64.sqrt();
    assert!((cs.omega_max() - omax).abs() < 1e-12);
    let f_h = DVector::from_vec(vec![3.0, 4.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
    // Σ|f_hi| = 5 + 2 + 0.
    assert!((cs.security(&f_h).unwrap() - (omax - 7.0)).abs() < 1e-12);
    let st = cs.stability(&f_h).unwrap();
    // Contact 1 is outside ((0 − 5)/1.118), contacts 2, 3 on the apex or inside.
    assert_eq!(st.weakest, 0);
    assert!((st.psi + 5.0 / 1.25f64.sqrt()).abs() < 1e-12);
    assert!(matches!(
        cs.security(&DVector::zeros(4)),
        Err(StabilityError::DimensionMismatch { .. })
    ));
}

fn weight() -> Wrench {
    Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.0, 0.0, 0.004))
}

#[test]
fn stability_search_meets_minimum_security() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    let cs = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap();
    let w = weight();
    let free = stability_search(&gm, &cs, &w, 0.0).unwrap();
    // Pure stability: below the single-cone bound, and equilibrium.
    assert!(free.psi > 0.0 && free.psi <= cs.cones[0].max_stability() + 1e-9);
    let r = gm.residual(&free.f, &w);
    assert!(r.norm() <= 1e-9 * w.norm());
    // Demand more security than the free optimum has: Ω is met, Ψ drops.
    let om0 = free.omega + 5.0;
    let g = stability_search(&gm, &cs, &w, om0).unwrap();
    assert!(g.omega >= om0, "Ω = {} < {}", g.omega, om0);
    assert!(g.psi < free.psi);
    assert!(gm.residual(&g.f, &w).norm() <= 1e-9 * w.norm());
    // The stability reported is the stability of the forces.
    assert!((cs.stability(&g.f).unwrap().psi - g.psi).abs() < 1e-15);
    // Above Ω_max: a coded error.
    let e = stability_search(&gm, &cs, &w, cs.omega_max() + 1.0).unwrap_err();
    assert_eq!(e.code(), RunCode::GraspInfeasible);
    assert!(matches!(e, StabilityError::SecurityUnreachable { .. }));
}

#[test]
fn security_search_meets_minimum_stability() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    let cs = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap();
    let w = weight();
    let best = stability_search(&gm, &cs, &w, 0.0).unwrap();
    for psi0 in [0.0, 0.5, 1.0, 0.9 * best.psi] {
        let g = security_search(&gm, &cs, &w, psi0).unwrap();
        assert!(g.psi >= psi0, "Ψ = {} < {}", g.psi, psi0);
        assert!(gm.residual(&g.f, &w).norm() <= 1e-9 * w.norm());
        // More secure than the most stable force.
        assert!(g.omega >= best.omega - 1e-9);
    }
    // Asking for more than the best: names the limiting contact.
    let e = security_search(&gm, &cs, &w, best.psi + 0.1).unwrap_err();
    match e {
        StabilityError::StabilityUnreachable { best: b, .. } => {
            assert!((b - best.psi).abs() < 1e-6)
        }
        other => panic!("unexpected {other:?}"),
    }
}

/// The dense interior point and clarabel agree on every kind of program the
/// searches build (the stability search with and without a security bound, the
/// security search), on the circular cone and the 4-sided pyramid, for three
/// loads; the dense path answers each to its full tolerance by itself, and proves
/// a security search above the best stability infeasible by itself.
#[test]
fn the_dense_interior_point_agrees_with_clarabel() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    let loads = [
        weight(),
        Wrench::zero(),
        Wrench::new(
            Vector3::new(0.2, -0.1, -1.0),
            Vector3::new(0.001, 0.002, 0.004),
        ),
    ];
    let objective = |p: &Program, x: &[f64]| p.c.iter().zip(x).map(|(c, x)| c * x).sum::<f64>();
    for shape in [ConeShape::Circular, ConeShape::Pyramid { facets: 4 }] {
        let cs = GraspCones::uniform(&c, 10.0, shape).unwrap();
        for w in &loads {
            let free = stability_search(&gm, &cs, w, 0.0).unwrap();
            let fp = gm.particular(w);
            let (lf, ls) = (
                Layout::new(gm.internal_dim(), cs.len(), false),
                Layout::new(gm.internal_dim(), cs.len(), true),
            );
            let mut stable = Program::new(lf);
            stable.maximise_psi(lf);
            stable.cone_rows(lf, &cs, &gm.null, &fp);
            // More security than the free optimum has: the bound is active.
            let mut bounded = Program::new(ls);
            bounded.maximise_psi(ls);
            bounded.cone_rows(ls, &cs, &gm.null, &fp);
            bounded.security_rows(ls, &gm.null, Some(cs.omega_max() - free.omega - 1.0));
            let mut secure = Program::new(ls);
            secure.minimise_grasp_length(ls);
            secure.psi_at_least(ls, 0.5 * free.psi);
            secure.cone_rows(ls, &cs, &gm.null, &fp);
            secure.security_rows(ls, &gm.null, None);
            secure.bound_for_nonnegative_psi(&cs, std::slice::from_ref(&fp));
            for (name, p) in [("stable", stable), ("bounded", bounded), ("secure", secure)] {
                let mut k = dense_program(&p);
                assert_eq!(k.solve(), Ok(Verdict::Optimal), "{name} {shape:?} {w:?}");
                let Outcome::Optimal(xc) = solve_clarabel(&p) else {
                    panic!("clarabel: {name} {shape:?} {w:?}")
                };
                let (od, oc) = (objective(&p, k.solution()), objective(&p, &xc));
                assert!(
                    (od - oc).abs() <= 1e-7 * (1.0 + oc.abs()),
                    "{name} {shape:?} {w:?}: {od} vs clarabel {oc}"
                );
                // The optimum meets the bound the Farkas proof relies on.
                if p.x_bound.is_finite() {
                    let norm = k.solution().iter().map(|v| v * v).sum::<f64>().sqrt();
                    assert!(norm <= p.x_bound, "{name}: ‖x‖ = {norm} > {}", p.x_bound);
                }
            }
            // More stability than the best: the dense path proves it infeasible
            // by itself, as clarabel finds.
            let mut beyond = Program::new(ls);
            beyond.minimise_grasp_length(ls);
            beyond.psi_at_least(ls, free.psi + 0.01);
            beyond.cone_rows(ls, &cs, &gm.null, &fp);
            beyond.security_rows(ls, &gm.null, None);
            beyond.bound_for_nonnegative_psi(&cs, std::slice::from_ref(&fp));
            assert_eq!(dense_program(&beyond).solve(), Ok(Verdict::Infeasible));
            assert!(matches!(solve_clarabel(&beyond), Outcome::Infeasible));
        }
    }
}

/// A load no grasp can hold (a huge tangential force) is reported with the contact
/// and the deficit, never a panic.
#[test]
fn uncompensable_load_names_contact() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    let cs = GraspCones::uniform(&c, 1.0, ConeShape::Circular).unwrap();
    let w = Wrench::new(Vector3::new(0.0, 0.0, -50.0), Vector3::zeros());
    let e = stability_search(&gm, &cs, &w, 0.0).unwrap_err();
    match &e {
        StabilityError::OutsideCone { contact, deficit } => {
            assert!(contact.starts_with('c'));
            assert!(*deficit > 0.0);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(e.to_string().contains("outside by"));
}

#[test]
fn pyramid_search_is_no_more_stable_than_cone() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    let w = weight();
    let cone = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap();
    let pyr = GraspCones::uniform(&c, 10.0, ConeShape::Pyramid { facets: 8 }).unwrap();
    let a = stability_search(&gm, &cone, &w, 0.0).unwrap();
    let b = stability_search(&gm, &pyr, &w, 0.0).unwrap();
    assert!(b.psi <= a.psi + 1e-7);
    assert!(b.psi > 0.9 * a.psi);
    assert!(gm.residual(&b.f, &w).norm() <= 1e-9 * w.norm());
}

#[test]
fn bad_input_is_an_error() {
    let mut c = tripod();
    c[1].model = ContactModel::SF;
    let e = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap_err();
    assert!(matches!(e, StabilityError::UnsupportedModel { ref contact, .. } if contact == "c2"));
    let c = tripod();
    let e = GraspCones::new(&c, &[1.0, -1.0, 1.0], ConeShape::Circular).unwrap_err();
    assert!(matches!(e, StabilityError::InvalidCone { ref contact, .. } if contact == "c2"));
    let gm = GripMatrix::new(&c);
    let cs = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap();
    assert!(security_search(&gm, &cs, &weight(), -1.0).is_err());
    assert!(stability_search(&gm, &cs, &weight(), f64::NAN).is_err());
}

/// For three contacts the pair squeezes reproduce f_h exactly; a symmetric squeeze
/// of 1 N per pair gives each contact √3 N along its normal.
#[test]
fn pair_squeezes_of_symmetric_grasp() {
    let c = tripod();
    let gm = GripMatrix::new(&c);
    // Build f_h: every contact √3 N along its inward normal.
    let mut f_h = DVector::zeros(9);
    for i in 0..3 {
        f_h[3 * i + 2] = 3f64.sqrt();
    }
    let lambda = gm.null.transpose() * &f_h;
    assert!((&gm.null * &lambda - &f_h).norm() < 1e-12);
    let sq = pair_squeezes(&gm, &c, &lambda).unwrap();
    assert_eq!(sq.len(), 3);
    for s in &sq {
        assert!((s.force - 1.0).abs() < 1e-12, "{s:?}");
    }
}
