//! Tests of grasp force optimisation (the Karlsruhe paper §6, docs/design.md §4/§7): closed-form
//! cases, error reporting, and seeded property tests on random 3- and 4-contact PF
//! grasps comparing the barrier fast path, clarabel, the dense-simplex LP and
//! Hooke–Jeeves.

use crate::contact::{Contact, ContactModel};
use crate::grasp::{
    hooke_jeeves, max_margin_clarabel, BarrierMinNormal, ConstraintKind, ContactLimits, GfoError,
    GfoMethod, GfoProblem, GfoSolution, GripMatrix, HookeJeevesSettings, MaxMarginSolver,
    MinNormalMethod, MinNormalSolver, TorqueLimit,
};
use crate::math::Wrench;
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestRunner};

/// Three PF contacts in the equator of a sphere of radius r, 120° apart, normals
/// pointing at the centre.
fn tripod(r: f64, mu: f64) -> Vec<Contact> {
    (0..3)
        .map(|i| {
            let a = i as f64 * 2.0 * std::f64::consts::PI / 3.0;
            let p = Vector3::new(a.cos(), a.sin(), 0.0) * r;
            Contact::new(format!("finger{}", i + 1), p, -p, ContactModel::PF, mu)
        })
        .collect()
}

fn limits(m: usize, f_max: f64) -> Vec<ContactLimits> {
    vec![
        ContactLimits {
            f_min: 0.0,
            f_max,
            torque: None
        };
        m
    ]
}

/// The Karlsruhe paper §6 / docs/design.md §4, closed form: a symmetric tripod holding a weight W
/// along its axis needs, per contact, |f_t| = W/3 and hence at least
/// f_n = W/(3μ): Σ f_n = W/μ. W = 1 N, μ = 0.5 → 2 N. Tolerance 1e-6 relative
/// (docs/design.md §7: the solvers agree to ~1e-7). The barrier ends by its
/// active-set polish (barrier.rs, docs/math/grasp_forces.md) at the closed form
/// to 1e-10 relative (the KKT point itself, pulled back by at most 1e-11), every
/// force strictly inside its cone and within 1e-9 N of its boundary (all three
/// cones are active), in fewer Newton steps than the path to its own gap of
/// 1e-8 takes (about 20).
#[test]
fn tripod_holding_a_weight_needs_w_over_mu() {
    let contacts = tripod(0.03, 0.5);
    let grip = GripMatrix::new(&contacts);
    let lim = limits(3, 20.0);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros()),
    };
    for method in [MinNormalMethod::Barrier, MinNormalMethod::Clarabel] {
        let s = MinNormalSolver::new(method).solve(&p).unwrap();
        assert!(
            (s.objective - 2.0).abs() < 2e-6,
            "{method:?}: {}",
            s.objective
        );
        for c in &s.contacts {
            assert!(
                (c.force.normal - 2.0 / 3.0).abs() < 1e-4,
                "{method:?} {c:?}"
            );
            assert!(
                (c.force.tangential_norm - 1.0 / 3.0).abs() < 1e-4,
                "{method:?} {c:?}"
            );
        }
    }
    let mut b = BarrierMinNormal::new();
    let obj = b.solve(&p).unwrap();
    assert!(b.polished, "the polish did not end the solve");
    assert!((obj - 2.0).abs() <= 1e-10 * 2.0, "{obj}");
    assert!(b.newton_steps < 15, "{} Newton steps", b.newton_steps);
    for (i, f) in b.force().chunks_exact(3).enumerate() {
        let margin = 0.5 * f[2] - f[0].hypot(f[1]);
        assert!(
            margin > 0.0 && margin < 1e-9,
            "contact {i}: margin {margin}"
        );
    }
}

/// Infeasible: 40 N along the axis of a μ = 0.5 tripod needs f_n ≥ 26.7 N per
/// finger, but f_max = 10 N. The error names a finger, the violated constraint and
/// by how much (> 0).
#[test]
fn infeasible_grasp_names_the_violated_constraint() {
    let contacts = tripod(0.03, 0.5);
    let grip = GripMatrix::new(&contacts);
    let lim = limits(3, 10.0);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::new(Vector3::new(0.0, 0.0, -40.0), Vector3::zeros()),
    };
    for method in [
        MinNormalMethod::Auto,
        MinNormalMethod::Clarabel,
        MinNormalMethod::Barrier,
    ] {
        let err = MinNormalSolver::new(method).solve(&p).unwrap_err();
        match err {
            GfoError::Infeasible {
                contact,
                constraint,
                violation,
            } => {
                assert!(contact.starts_with("finger"), "{contact}");
                assert!(
                    matches!(
                        constraint,
                        ConstraintKind::MaxNormal | ConstraintKind::FrictionFace(_)
                    ),
                    "{constraint:?}"
                );
                assert!(violation > 0.1, "{violation}");
            }
            other => panic!("{method:?}: expected Infeasible, got {other:?}"),
        }
    }
    assert!(matches!(
        MaxMarginSolver::new(8).solve(&p),
        Err(GfoError::Infeasible { .. })
    ));
}

/// Two frictionless fingers on the x axis cannot balance a sideways force: the
/// wrench is outside the range of G (rank 1), |residual| = 1 N.
#[test]
fn wrench_outside_the_range_of_g_is_not_force_closure() {
    let contacts = super::testutil::frictionless_pair();
    let grip = GripMatrix::new(&contacts);
    let lim = limits(2, 10.0);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::new(Vector3::new(0.0, 1.0, 0.0), Vector3::zeros()),
    };
    for method in [MinNormalMethod::Auto, MinNormalMethod::Clarabel] {
        match MinNormalSolver::new(method).solve(&p) {
            Err(GfoError::NotForceClosure { rank, residual }) => {
                assert_eq!(rank, 1);
                assert!((residual - 1.0).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }
    // Along the squeeze axis the same grasp is fine: min Σ f_n = 2 N, all of it
    // on finger a, which the load pushes against (f_min = 0).
    let p2 = GfoProblem {
        wrench: Wrench::new(Vector3::new(2.0, 0.0, 0.0), Vector3::zeros()),
        ..p
    };
    for method in [MinNormalMethod::Clarabel, MinNormalMethod::Barrier] {
        let s = MinNormalSolver::new(method).solve(&p2).unwrap();
        assert!(
            (s.objective - 2.0).abs() < 1e-6,
            "{method:?} {}",
            s.objective
        );
        assert!(
            (s.contacts[0].force.normal - 2.0).abs() < 1e-6
                && s.contacts[1].force.normal.abs() < 1e-6
        );
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let contacts = tripod(0.03, 0.5);
    let grip = GripMatrix::new(&contacts);
    let mut lim = limits(3, 10.0);
    lim[1].torque = Some(TorqueLimit {
        jt: DMatrix::zeros(3, 2),
        tau_max: DVector::from_element(3, 1.0),
    });
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::zero(),
    };
    match MinNormalSolver::new(MinNormalMethod::Auto).solve(&p) {
        Err(GfoError::BadInput { contact, .. }) => assert_eq!(contact, "finger2"),
        other => panic!("{other:?}"),
    }
    let lim = limits(2, 10.0);
    let p = GfoProblem { limits: &lim, ..p };
    assert!(matches!(
        MaxMarginSolver::new(4).solve(&p),
        Err(GfoError::BadInput { .. })
    ));
}

/// Without f_max or torque limits the max-margin LP is unbounded (the Karlsruhe paper §6
/// always has f_max).
#[test]
fn margin_without_upper_bounds_is_unbounded() {
    let contacts = tripod(0.03, 0.5);
    let grip = GripMatrix::new(&contacts);
    let lim = limits(3, f64::INFINITY);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros()),
    };
    assert_eq!(MaxMarginSolver::new(8).solve(&p), Err(GfoError::Unbounded));
    // min_normal still works: the barrier's warm start is capped.
    let s = MinNormalSolver::new(MinNormalMethod::Barrier)
        .solve(&p)
        .unwrap();
    assert!((s.objective - 2.0).abs() < 2e-6);
}

/// The clarabel solver is kept and updated in place when only the numbers change,
/// and the updated solve equals a fresh one.
#[test]
fn clarabel_solver_is_updated_not_rebuilt() {
    let mut kept = MinNormalSolver::new(MinNormalMethod::Clarabel);
    let lim = limits(3, 20.0);
    for (k, r) in [0.03, 0.035, 0.04].iter().enumerate() {
        let contacts = tripod(*r, 0.5 + 0.1 * k as f64);
        let grip = GripMatrix::new(&contacts);
        let p = GfoProblem {
            contacts: &contacts,
            grip: &grip,
            limits: &lim,
            wrench: Wrench::new(Vector3::new(0.2, 0.0, -1.0), Vector3::new(0.0, 0.01, 0.0)),
        };
        let a = kept.solve(&p).unwrap();
        let b = MinNormalSolver::new(MinNormalMethod::Clarabel)
            .solve(&p)
            .unwrap();
        assert!((a.objective - b.objective).abs() < 1e-7 * b.objective);
    }
    assert_eq!(kept.rebuilds, 1);
    assert_eq!(kept.updates, 2);
}

/// One PF and three P contacts in general position: n = 6 = rank G, N(G) = {0},
/// so the force is unique. With w = −G f_true for an admissible f_true every
/// method returns f_true (1e-6), Σ f_n = 4 N, and the margin is the smallest
/// distance of f_true to a face: min over the P normals (0.8 N) and the PF
/// pyramid faces (μ cos(π/8) f_n − cos θ f_x − sin θ f_y)/√(1 + μ² cos²(π/8)),
/// 1e-9 (G⁺ of `GripMatrix` comes from the eigenvalues of GᵀG).
#[test]
fn grasp_without_internal_forces_has_a_unique_force() {
    let contacts = vec![
        Contact::new(
            "pf",
            Vector3::new(0.03, 0.0, 0.0),
            -Vector3::x(),
            ContactModel::PF,
            0.8,
        ),
        Contact::new(
            "p1",
            Vector3::new(-0.03, 0.01, 0.0),
            Vector3::x(),
            ContactModel::P,
            0.0,
        ),
        Contact::new(
            "p2",
            Vector3::new(0.0, -0.03, 0.01),
            Vector3::y(),
            ContactModel::P,
            0.0,
        ),
        Contact::new(
            "p3",
            Vector3::new(0.01, 0.0, -0.03),
            Vector3::z(),
            ContactModel::P,
            0.0,
        ),
    ];
    let grip = GripMatrix::new(&contacts);
    assert_eq!(grip.internal_dim(), 0);
    let f_true = DVector::from_vec(vec![0.1, 0.2, 1.0, 1.0, 0.8, 1.2]);
    let gf = &grip.g * &f_true;
    let w = Wrench::new(
        -Vector3::new(gf[0], gf[1], gf[2]),
        -Vector3::new(gf[3], gf[4], gf[5]),
    );
    let lim = limits(4, 20.0);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: w,
    };
    for method in [MinNormalMethod::Barrier, MinNormalMethod::Clarabel] {
        let s = MinNormalSolver::new(method).solve(&p).unwrap();
        assert!((&s.f - &f_true).norm() < 1e-6, "{method:?} {}", s.f);
        assert!(
            (s.objective - 4.0).abs() < 1e-6,
            "{method:?} {}",
            s.objective
        );
    }
    let mm = MaxMarginSolver::new(8).solve(&p).unwrap();
    assert!((&mm.f - &f_true).norm() < 1e-9);
    let k = 0.8 * (std::f64::consts::PI / 8.0).cos();
    let face = (0..8)
        .map(|i| {
            let th = i as f64 * std::f64::consts::PI / 4.0;
            (k * 1.0 - th.cos() * 0.1 - th.sin() * 0.2) / (1.0 + k * k).sqrt()
        })
        .fold(0.8, f64::min);
    assert!(
        (mm.objective - face).abs() < 1e-9,
        "{} vs {face}",
        mm.objective
    );
}

// ---------------------------------------------------------------------------
// Property tests on random PF grasps.

/// A random PF grasp: contacts spread around a sphere of radius r, normals tilted
/// from the radial direction, random μ, load, and per-finger joint torque limits.
#[derive(Debug, Clone)]
struct RandomGrasp {
    contacts: Vec<Contact>,
    limits: Vec<ContactLimits>,
    wrench: Wrench,
}

impl RandomGrasp {
    /// One grasp of `random_grasp(3, harsh)` drawn by `runner`.
    fn draw(runner: &mut TestRunner, harsh: bool) -> Self {
        random_grasp(3, harsh).new_tree(runner).unwrap().current()
    }

    /// The grasp force problem of this grasp with its grip matrix `grip`.
    fn problem<'a>(&'a self, grip: &'a GripMatrix) -> GfoProblem<'a> {
        GfoProblem {
            contacts: &self.contacts,
            grip,
            limits: &self.limits,
            wrench: self.wrench,
        }
    }
}

/// `harsh` widens μ to [0.15, 1) and triples the load, so that many grasps are
/// infeasible and some are feasible only with the exact cones.
fn random_grasp(m: usize, harsh: bool) -> impl Strategy<Value = RandomGrasp> {
    let (mu_lo, load) = if harsh { (0.15, 3.0) } else { (0.4, 1.0) };
    let contact = (
        -0.5..0.5f64,
        -0.5..0.5f64,
        -0.25..0.25f64,
        -0.25..0.25f64,
        mu_lo..1.0f64,
        prop::collection::vec(-0.08..0.08f64, 9),
        0.0..0.3f64,
    );
    (
        prop::collection::vec(contact, m),
        0.02..0.05f64,
        prop::collection::vec(-1.0..1.0f64, 6),
    )
        .prop_map(move |(cs, r, w)| {
            let mut contacts = Vec::new();
            let mut limits = Vec::new();
            for (i, (da, el, tx, ty, mu, jt, fmin)) in cs.into_iter().enumerate() {
                let a = 2.0 * std::f64::consts::PI * i as f64 / m as f64 + da;
                let p = Vector3::new(a.cos() * el.cos(), a.sin() * el.cos(), el.sin()) * r;
                let radial = -p.normalize();
                let tilt = Vector3::new(tx, ty, 0.0);
                let normal = (radial + tilt - radial * radial.dot(&tilt)).normalize();
                contacts.push(Contact::new(
                    format!("c{i}"),
                    p,
                    normal,
                    ContactModel::PF,
                    mu,
                ));
                limits.push(ContactLimits {
                    f_min: fmin,
                    f_max: 25.0,
                    torque: Some(TorqueLimit {
                        jt: DMatrix::from_row_slice(3, 3, &jt),
                        tau_max: DVector::from_element(3, 0.4),
                    }),
                });
            }
            let wrench = Wrench::new(
                Vector3::new(w[0], w[1], w[2]) * 2.0 * load,
                Vector3::new(w[3], w[4], w[5]) * 0.02 * load,
            );
            RandomGrasp {
                contacts,
                limits,
                wrench,
            }
        })
}

/// Every solution: equilibrium |G f + w| ≤ 1e-9 (1 + |w|), every cone, normal
/// bound and torque bound (tolerance 1e-7 N, the interior-point accuracy).
fn assert_admissible(p: &GfoProblem<'_>, s: &GfoSolution) {
    let res = p.grip.residual(&s.f, &p.wrench).norm();
    assert!(
        res <= 1e-9 * (1.0 + p.wrench.norm()),
        "{:?} residual {res}",
        s.method
    );
    let tol = 1e-7;
    for (c, l) in s.contacts.iter().zip(p.limits) {
        assert!(c.force.cone_margin >= -tol, "{:?} cone {c:?}", s.method);
        assert!(
            c.force.normal >= l.f_min - tol && c.force.normal <= l.f_max + tol,
            "{c:?}"
        );
        assert!(c.torque_use <= 1.0 + tol, "{:?} torque {c:?}", s.method);
    }
}

fn check(g: &RandomGrasp) -> Result<(), TestCaseError> {
    let grip = GripMatrix::new(&g.contacts);
    let p = g.problem(&grip);
    let mut mm = MaxMarginSolver::new(8);
    let lp = mm.solve(&p);
    prop_assume!(lp.as_ref().is_ok_and(|s| s.objective > 1e-6));
    let lp = lp.unwrap();
    assert_admissible(&p, &lp);
    let fast = MinNormalSolver::new(MinNormalMethod::Barrier)
        .solve(&p)
        .unwrap();
    let clar = MinNormalSolver::new(MinNormalMethod::Clarabel)
        .solve(&p)
        .unwrap();
    assert_eq!(fast.method, GfoMethod::MinNormalBarrier);
    assert_admissible(&p, &fast);
    assert_admissible(&p, &clar);
    // Never worse than a feasible point of another method (the max-margin force).
    let lp_sum: f64 = lp.contacts.iter().map(|c| c.force.normal).sum();
    prop_assert!(fast.objective <= lp_sum + 1e-9 * lp_sum);
    prop_assert!(clar.objective <= lp_sum + 1e-7 * lp_sum);
    // Fast path agrees with clarabel on the objective (≤ 1e-6 relative).
    let rel = (fast.objective - clar.objective).abs() / clar.objective.max(1e-9);
    prop_assert!(
        rel <= 1e-6,
        "fast {} clarabel {} rel {rel}",
        fast.objective,
        clar.objective
    );
    // The dense simplex agrees with clarabel on the LP optimum.
    let (d_cl, _) = max_margin_clarabel(&p, 8).unwrap();
    prop_assert!((lp.objective - d_cl).abs() <= 1e-6 * (1.0 + d_cl.abs()));
    // LP ≥ Hooke–Jeeves (same pyramids), and the report's gap is consistent.
    let hj = hooke_jeeves(&p, 8, &HookeJeevesSettings::default()).unwrap();
    prop_assert!(lp.objective >= hj.solution.objective - 1e-12);
    prop_assert!((hj.gap - (lp.objective - hj.solution.objective)).abs() < 1e-9);
    Ok(())
}

fn config(seed: u64) -> Config {
    Config {
        cases: 48,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(0x6f0_0003))]
    #[test]
    fn random_three_contact_pf_grasps(g in random_grasp(3, false)) {
        check(&g)?;
    }
}

proptest! {
    #![proptest_config(config(0x6f0_0004))]
    #[test]
    fn random_four_contact_pf_grasps(g in random_grasp(4, false)) {
        check(&g)?;
    }
}

/// Soft fingers (the Karlsruhe paper §4.1 SF): two opposed SF fingers hold a weight W = 1 N
/// along z and a torque M = 2 mN·m about their common axis x. The weight needs
/// Σ f_n ≥ W/μ from friction alone; the torque is carried by torsion
/// |m_n| ≤ γ f_n (M/2 per finger, f_n ≥ M/(2γ) = 0.2 N < W/(2μ) = 1 N, so the
/// friction bound binds): Σ f_n = W/μ = 2 N. Barrier and clarabel agree to 1e-6.
#[test]
fn two_soft_fingers_carry_weight_and_torsion() {
    let mut contacts = super::testutil::opposed_pair(ContactModel::SF, 0.5, ["left", "right"]);
    for c in &mut contacts {
        c.mu_torsion = 0.005;
    }
    let grip = GripMatrix::new(&contacts);
    let lim = limits(2, 20.0);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &lim,
        wrench: Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.002, 0.0, 0.0)),
    };
    let fast = MinNormalSolver::new(MinNormalMethod::Barrier)
        .solve(&p)
        .unwrap();
    let clar = MinNormalSolver::new(MinNormalMethod::Clarabel)
        .solve(&p)
        .unwrap();
    assert!((fast.objective - 2.0).abs() < 2e-6, "{}", fast.objective);
    assert!((clar.objective - 2.0).abs() < 2e-6, "{}", clar.objective);
    for c in &fast.contacts {
        assert!((c.force.torsion.abs() - 0.001).abs() < 1e-6, "{c:?}");
    }
}

/// Hooke–Jeeves from λ = 0 (the Karlsruhe paper §6.3) on the seeded random 3-finger grasps:
/// it never beats the LP, and whenever it stops short the report says so with
/// the gap. docs/design.md §4 records that it stops short in practice (35 of 1000 grasps
/// ended with a non-positive margin in a Python cross-check); here at least one
/// of 40 grasps must stop short, so the report path is exercised.
#[test]
fn hooke_jeeves_reports_when_it_stops_short() {
    let mut runner = TestRunner::new(config(0x4a));
    let mut short = 0;
    for _ in 0..40 {
        let g = RandomGrasp::draw(&mut runner, false);
        let grip = GripMatrix::new(&g.contacts);
        let p = g.problem(&grip);
        let Ok(hj) = hooke_jeeves(&p, 8, &HookeJeevesSettings::default()) else {
            continue;
        };
        assert!(hj.solution.objective <= hj.lp_margin + 1e-12);
        if hj.stopped_short {
            short += 1;
            assert!(hj.gap > 1e-6 * (1.0 + hj.lp_margin.abs()));
            assert_eq!(hj.solution.status, crate::grasp::SolveStatus::StoppedShort);
        }
    }
    assert!(short > 0);
}

/// Hooke–Jeeves searches along the pairwise squeezes (the Karlsruhe paper §4's λ), not along
/// the columns of N: on random 3- and 4-contact PF grasps (and the 3-contact ones
/// as SF contacts, where unit forces cover the torsions the squeezes leave out),
/// replacing N by N Q for an orthogonal Q (another orthonormal basis of ker G)
/// changes neither the end force nor the evaluations, bit for bit.
#[test]
fn hooke_jeeves_does_not_depend_on_the_null_basis() {
    let mut runner = TestRunner::new(config(0x4b));
    let mut compared = 0;
    for (m, sf) in [(3, false), (4, false), (3, true)] {
        for _ in 0..12 {
            let mut g = random_grasp(m, false)
                .new_tree(&mut runner)
                .unwrap()
                .current();
            if sf {
                for c in &mut g.contacts {
                    c.model = ContactModel::SF;
                    c.mu_torsion = 0.002;
                }
                g.limits = limits(m, 20.0);
            }
            let grip = GripMatrix::new(&g.contacts);
            let l = grip.internal_dim();
            // Q: the orthonormal factor of a fixed well-conditioned matrix.
            let q = DMatrix::from_fn(l, l, |i, j| {
                if i == j {
                    2.0
                } else {
                    ((3 * i + 7 * j) % 5) as f64 * 0.3 - 0.6
                }
            })
            .qr()
            .q();
            let mut rotated = grip.clone();
            rotated.null = &grip.null * &q;
            let settings = HookeJeevesSettings::default();
            let (Ok(a), Ok(b)) = (
                hooke_jeeves(&g.problem(&grip), 8, &settings),
                hooke_jeeves(&g.problem(&rotated), 8, &settings),
            ) else {
                continue;
            };
            assert_eq!(a.solution.f, b.solution.f, "{m} contacts, SF {sf}");
            assert_eq!(a.evaluations, b.evaluations);
            assert_eq!(a.solution.objective, b.solution.objective);
            compared += 1;
        }
    }
    assert!(compared >= 24, "{compared}");
}

/// On harsh random grasps (many infeasible), `Auto` and clarabel agree: both
/// solve with the same Σ f_n (1e-6 relative) — `Auto` falls back to clarabel
/// where the 8-facet pyramids are infeasible but the exact cones are not (about
/// 1 % of such grasps in a 400-grasp run) — or both report `Infeasible` naming a
/// contact. At least one grasp of each outcome.
#[test]
fn auto_and_clarabel_agree_on_feasibility() {
    let mut runner = TestRunner::new(config(99));
    let (mut both_ok, mut both_infeasible) = (0, 0);
    for _ in 0..60 {
        let g = RandomGrasp::draw(&mut runner, true);
        let grip = GripMatrix::new(&g.contacts);
        let p = g.problem(&grip);
        let auto = MinNormalSolver::new(MinNormalMethod::Auto).solve(&p);
        let clar = MinNormalSolver::new(MinNormalMethod::Clarabel).solve(&p);
        match (&auto, &clar) {
            (Ok(a), Ok(c)) => {
                both_ok += 1;
                assert!((a.objective - c.objective).abs() <= 1e-6 * c.objective);
                assert_admissible(&p, a);
            }
            (
                Err(GfoError::Infeasible {
                    contact, violation, ..
                }),
                Err(GfoError::Infeasible { .. }),
            ) => {
                both_infeasible += 1;
                assert!(contact.starts_with('c') && *violation > 0.0);
            }
            _ => panic!("disagree: {auto:?} / {clar:?}"),
        }
    }
    assert!(
        both_ok > 0 && both_infeasible > 0,
        "{both_ok} {both_infeasible}"
    );
}
