//! The benchmarks' GFO problem set (`benches/data/gfo_problems.json`) is what
//! its generator gives, verdicts included; `DEXL_BLESS=1` rewrites the file.

#[path = "../benches/common/problem_set.rs"]
#[allow(dead_code)]
mod problem_set;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn the_problem_set_file_is_what_the_generator_gives() {
    let set = problem_set::generate();
    assert_eq!(set.problems.len(), problem_set::COUNT);
    let feasible = set.problems.iter().filter(|p| p.feasible).count();
    // Both verdicts are represented (the peers are compared on both).
    assert!(feasible > 100 && feasible < 900, "{feasible} feasible");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(problem_set::PATH);
    if std::env::var_os("DEXL_BLESS").is_some() {
        std::fs::write(&path, set.to_text()).expect("writes the set");
    }
    // Compared with tolerances, not bytes: the contact points go through the
    // platform's sin and cos, and a verdict through clarabel's arithmetic.
    let stored = problem_set::load();
    assert_eq!(stored.seed, set.seed);
    assert_eq!(stored.problems.len(), set.problems.len());
    for (i, (a, b)) in stored.problems.iter().zip(&set.problems).enumerate() {
        let numbers = |p: &problem_set::Problem| -> Vec<f64> {
            let mut v: Vec<f64> = p
                .contacts
                .iter()
                .flat_map(|c| c.point_m.iter().chain(&c.normal).copied().chain([c.mu]))
                .collect();
            v.extend(p.force_n.iter().chain(&p.moment_n_m));
            v
        };
        let same_problem = numbers(a)
            .iter()
            .zip(&numbers(b))
            .all(|(x, y)| close(*x, *y, 1e-12));
        assert!(same_problem, "problem {i} is not the generator's");
        assert_eq!(a.feasible, b.feasible, "problem {i}: verdict");
        if let (Some(x), Some(y)) = (a.sum_normal_n, b.sum_normal_n) {
            assert!(close(x, y, 1e-7), "problem {i}: Σ f_n {x} stored, {y} now");
        }
    }
}

/// Issue 13: the primal–dual `min_normal` (alone, no fallback) gives clarabel's
/// objective to 1e-7 relative on every feasible problem of the set (the stored
/// objective, clarabel solved afresh by the generator) and proves every
/// infeasible one infeasible; the same with joint-torque limits added, against
/// clarabel solved here.
#[test]
fn primal_dual_min_normal_matches_clarabel_on_every_problem_of_the_set() {
    use dexl_runtime::grasp::{GfoError, GfoMethod, MinNormalMethod, MinNormalSolver};
    let set = problem_set::load();
    let mut pd = MinNormalSolver::new(MinNormalMethod::PrimalDual);
    let mut clar = MinNormalSolver::new(MinNormalMethod::Clarabel);
    let mut worst = 0.0f64;
    let mut checked = [0usize; 4];
    for (i, p) in set.problems.iter().enumerate() {
        let mut g = problem_set::Gfo::of(p);
        for torque in [false, true] {
            if torque {
                g.limits = problem_set::torque_limits(g.contacts.len());
            }
            let expected = if torque {
                clar.solve(&g.problem()).ok().map(|s| s.objective)
            } else {
                p.sum_normal_n
            };
            let got = pd.solve(&g.problem());
            match (expected, got) {
                (Some(e), Ok(s)) => {
                    assert_eq!(s.method, GfoMethod::MinNormalPrimalDual);
                    let rel = (s.objective - e).abs() / e.abs().max(1e-9);
                    assert!(
                        rel <= 1e-7,
                        "problem {i} (torque limits {torque}): Σ f_n {} against clarabel's {e} ({rel:e})",
                        s.objective
                    );
                    worst = worst.max(rel);
                    checked[usize::from(torque) * 2] += 1;
                }
                (None, Err(GfoError::Infeasible { .. })) => {
                    checked[usize::from(torque) * 2 + 1] += 1
                }
                (e, got) => panic!(
                    "problem {i} (torque limits {torque}): clarabel {e:?}, primal-dual {:?}",
                    got.map(|s| s.objective)
                ),
            }
        }
    }
    // Both verdicts occur in both variants.
    assert!(checked.iter().all(|&n| n > 0), "{checked:?}");
    eprintln!("primal-dual against clarabel: worst {worst:e}; {checked:?} (feasible, infeasible; with torque limits)");
}

/// Issue 13: the barrier (alone) gives clarabel's objective (the stored one) to
/// 1e-7 relative on every feasible problem it solves, and starts without an LP
/// — along the normals' squeeze or a combination of the pairwise squeezes,
/// strictly inside every cone and row (checked by the barrier) — on nearly
/// all of them: 538 of the 574 it solves, of the 584 (457 by the normals'
/// squeeze alone, before the pairwise squeezes).
#[test]
fn the_barrier_starts_without_an_lp_on_nearly_every_feasible_problem() {
    use dexl_runtime::grasp::BarrierMinNormal;
    let set = problem_set::load();
    let mut barrier = BarrierMinNormal::new();
    let (mut solved, mut without_lp, mut worst) = (0usize, 0usize, 0.0f64);
    for (i, p) in set.problems.iter().enumerate() {
        let Some(expected) = p.sum_normal_n else {
            continue;
        };
        let g = problem_set::Gfo::of(p);
        let Ok(objective) = barrier.solve(&g.problem()) else {
            continue;
        };
        let rel = (objective - expected).abs() / expected.abs().max(1e-9);
        assert!(
            rel <= 1e-7,
            "problem {i}: Σ f_n {objective} against clarabel's {expected} ({rel:e}), {} start LPs",
            barrier.start_lps
        );
        worst = worst.max(rel);
        solved += 1;
        without_lp += usize::from(barrier.start_lps == 0);
    }
    eprintln!("barrier: {solved} feasible problems solved, {without_lp} started without an LP; worst {worst:e}");
    assert!(solved >= 570, "{solved} solved");
    assert!(without_lp >= 530, "{without_lp} started without an LP");
}

/// Issue 13: `min_normal` Auto decides every infeasible problem of the set (with
/// and without joint-torque limits) with the diagnosis a fresh solver gives (the
/// Chebyshev point, d ≤ 1 N, of the circumscribed 8-facet pyramids' LP where it
/// has no interior point, else of the inscribed pyramids' LP), and the
/// barrier's certificate is given to infeasible problems only: a feasible
/// problem is never certified.
#[test]
fn the_certificate_proves_only_infeasible_problems_and_auto_names_as_a_fresh_lp() {
    use dexl_runtime::grasp::barrier::BarrierFailure;
    use dexl_runtime::grasp::{
        BarrierMinNormal, MaxMarginSolver, MinNormalMethod, MinNormalSolver,
    };
    let set = problem_set::load();
    let mut auto = MinNormalSolver::new(MinNormalMethod::Auto);
    let mut clar = MinNormalSolver::new(MinNormalMethod::Clarabel);
    let mut barrier = BarrierMinNormal::new();
    let mut counts = [[0usize; 2]; 2];
    for (i, p) in set.problems.iter().enumerate() {
        let mut g = problem_set::Gfo::of(p);
        for torque in [false, true] {
            if torque {
                g.limits = problem_set::torque_limits(g.contacts.len());
            }
            let feasible = if torque {
                clar.solve(&g.problem()).is_ok()
            } else {
                p.feasible
            };
            let certified = barrier.solve(&g.problem()) == Err(BarrierFailure::Infeasible);
            assert!(
                !(feasible && certified),
                "problem {i} (torque limits {torque}): feasible, but certified infeasible"
            );
            if feasible {
                continue;
            }
            counts[usize::from(torque)][usize::from(certified)] += 1;
            let fresh = MaxMarginSolver::circumscribed(8)
                .solve_lambda(&g.problem(), Some(1.0))
                .err()
                .unwrap_or_else(|| {
                    MaxMarginSolver::new(8)
                        .solve_lambda(&g.problem(), Some(1.0))
                        .expect_err("the inscribed pyramid LP of an infeasible problem")
                });
            assert_eq!(
                auto.solve(&g.problem()).expect_err("infeasible"),
                fresh,
                "problem {i} (torque limits {torque})"
            );
        }
    }
    // Most infeasible problems are certified (402 of the 416 without torque limits).
    assert!(counts.iter().all(|c| c[1] > 10 * c[0]), "{counts:?}");
    eprintln!(
        "infeasible problems (not certified, certified): {counts:?} (without, with torque limits)"
    );
}

/// Issue 13: `GripMatrix::new` takes the squeeze path on every problem of the set
/// (three PF contacts, never collinear) and its N spans the eigen path's ker G:
/// the singular values of N_newᵀ N_eig are 1 to 1e-12, NᵀN = I, G N = 0,
/// G G⁺ = I and G⁺ G + N Nᵀ = I to 1e-12 κ, G⁺ the eigen path's to 1e-12 κ²
/// relative (both paths square G: G⁺ from G Gᵀ, the eigen path from GᵀG;
/// κ = σ_max / σ_min of G, up to about 400 on the set).
#[test]
fn the_squeeze_null_basis_spans_the_eigen_paths_on_every_problem_of_the_set() {
    use dexl_runtime::grasp::GripMatrix;
    use nalgebra::DMatrix;
    let set = problem_set::load();
    let mut worst = [0.0f64; 6];
    for (i, p) in set.problems.iter().enumerate() {
        let g = problem_set::Gfo::of(p);
        let sq = GripMatrix::new(&g.contacts);
        let eig = GripMatrix::new_eigen(&g.contacts);
        assert_eq!(sq.g, eig.g, "problem {i}");
        assert_eq!(
            (sq.rank, eig.rank, sq.internal_dim()),
            (6, 6, 3),
            "problem {i}"
        );
        let id = |k| DMatrix::<f64>::identity(k, k);
        let gn = sq.g.norm();
        let span = (sq.null.transpose() * &eig.null)
            .singular_values()
            .iter()
            .map(|s| (s - 1.0).abs())
            .fold(0.0, f64::max);
        let d = [
            span,
            (sq.null.transpose() * &sq.null - id(3)).norm(),
            (&sq.g * &sq.null).norm() / gn,
            (&sq.g * &sq.pinv - id(6)).norm(),
            (&sq.pinv * &sq.g + &sq.null * sq.null.transpose() - id(9)).norm(),
            (&sq.pinv - &eig.pinv).norm() / eig.pinv.norm(),
        ];
        let sv = sq.g.singular_values();
        let kappa = sv.max() / sv.min();
        let tol = [
            1e-12,
            1e-12,
            1e-12,
            1e-12 * kappa,
            1e-12 * kappa,
            1e-12 * kappa * kappa,
        ];
        for ((w, x), t) in worst.iter_mut().zip(d).zip(tol) {
            assert!(x < t, "problem {i}: {d:?}, κ {kappa:e}");
            *w = w.max(x);
        }
    }
    eprintln!("worst over the set: span, NᵀN, G N, G G⁺, completeness, G⁺ (relative): {worst:?}");
}
