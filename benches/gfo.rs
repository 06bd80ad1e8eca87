//! Grasp force optimisation benchmarks (docs/design.md §7): `min_normal` with exact cones
//! (λ-space barrier fast path, and clarabel kept and updated), the max-margin
//! Chebyshev LP by the dense simplex (8-facet pyramids + joint torque limits),
//! on three PF contacts; `GripMatrix` by the squeeze path (`new`, asserted to
//! allocate only its results, and `update_squeeze` in place, asserted
//! allocation-free), the eigen path it falls back on (`new_eigen`) and the stack QR (`new_qr`, and `update_qr` reusing
//! its buffers, asserted allocation-free).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::contact::{Contact, ContactModel};
use dexl_runtime::grasp::barrier::BarrierFailure;
use dexl_runtime::grasp::{
    BarrierMinNormal, ContactLimits, GfoProblem, GfoSolution, GripMatrix, MaxMarginSolver,
    MinNormalMethod, MinNormalSolver, TorqueLimit,
};
use dexl_runtime::math::Wrench;
use nalgebra::{DMatrix, DVector, Vector3};
use std::hint::black_box;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;
#[path = "common/problem_set.rs"]
#[allow(dead_code)]
mod problem_set;

/// Three PF fingers on a 30 mm sphere, unevenly spaced, tilted normals, each
/// finger with a 3-joint torque limit of 0.08 N·m (about 60 % used at the optimum).
fn fixture() -> (Vec<Contact>, Vec<ContactLimits>, Wrench) {
    let angles = [0.1f64, 2.2, 4.3];
    let contacts: Vec<Contact> = angles
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            let p = Vector3::new(a.cos(), a.sin(), 0.2 * (i as f64 - 1.0)) * 0.03;
            let n = (-p.normalize() + Vector3::new(0.05, -0.03, 0.1)).normalize();
            Contact::new(format!("f{i}"), p, n, ContactModel::PF, 0.6)
        })
        .collect();
    let limits = (0..3)
        .map(|i| ContactLimits {
            f_min: 0.1,
            f_max: 20.0,
            torque: Some(TorqueLimit {
                jt: DMatrix::from_fn(3, 3, |r, c| {
                    0.05 * ((r * 3 + c + i) as f64 * 1.3).sin() + if r == c { 0.03 } else { 0.0 }
                }),
                tau_max: DVector::from_element(3, 0.08),
            }),
        })
        .collect();
    let w = Wrench::new(
        Vector3::new(0.3, -0.2, -1.5),
        Vector3::new(0.004, 0.01, -0.002),
    );
    (contacts, limits, w)
}

fn bench(c: &mut Criterion) {
    let (contacts, limits, w) = fixture();
    let grip = GripMatrix::new(&contacts);
    let p = GfoProblem {
        contacts: &contacts,
        grip: &grip,
        limits: &limits,
        wrench: w,
    };
    // docs/design.md §7 target case: 3 PF contacts, exact cones (normal bounds, no
    // joint torque limits).
    let plain: Vec<ContactLimits> = limits
        .iter()
        .map(|l| ContactLimits {
            torque: None,
            ..l.clone()
        })
        .collect();
    let p_plain = GfoProblem {
        limits: &plain,
        ..p
    };
    let mut fast = BarrierMinNormal::new();
    let mut mm = MaxMarginSolver::new(8);
    // Size the buffers, then check that further solves do not allocate.
    fast.solve(&p).unwrap();
    mm.solve_lambda(&p, None).unwrap();
    let n_fast = allocations(|| {
        for _ in 0..100 {
            black_box(fast.solve(black_box(&p)).unwrap());
            black_box(fast.solve(black_box(&p_plain)).unwrap());
        }
    });
    let mut full = MinNormalSolver::new(MinNormalMethod::Barrier);
    let mut out = GfoSolution::empty();
    full.solve_into(&p_plain, &mut out).unwrap();
    let n_full = allocations(|| {
        for _ in 0..100 {
            full.solve_into(black_box(&p_plain), &mut out).unwrap();
        }
    });
    let n_lp = allocations(|| {
        for _ in 0..100 {
            black_box(mm.solve_lambda(black_box(&p), None).unwrap());
        }
    });
    assert_eq!((n_fast, n_full, n_lp), (0, 0, 0), "fast paths allocated");
    eprintln!(
        "allocations per solve after warm-up: barrier 0, MinNormalSolver::solve_into 0, dense-simplex LP 0"
    );
    c.bench_function("min_normal barrier, 3 PF, exact cones", |b| {
        b.iter(|| black_box(fast.solve(black_box(&p_plain)).unwrap()))
    });
    c.bench_function(
        "min_normal barrier, 3 PF, exact cones + torque limits",
        |b| b.iter(|| black_box(fast.solve(black_box(&p)).unwrap())),
    );
    c.bench_function(
        "min_normal MinNormalSolver::solve_into (barrier + GfoSolution), exact cones",
        |b| b.iter(|| full.solve_into(black_box(&p_plain), &mut out).unwrap()),
    );
    c.bench_function(
        "max_margin LP dense simplex, 3 PF, 8 facets + torque limits",
        |b| b.iter(|| black_box(mm.solve_lambda(black_box(&p), None).unwrap())),
    );
    let mut clar = MinNormalSolver::new(MinNormalMethod::Clarabel);
    c.bench_function(
        "min_normal clarabel kept and updated, exact cones (reference)",
        |b| b.iter(|| black_box(clar.solve(black_box(&p_plain)).unwrap())),
    );
    let mut clar_t = MinNormalSolver::new(MinNormalMethod::Clarabel);
    c.bench_function(
        "min_normal clarabel kept and updated, + torque limits (reference)",
        |b| b.iter(|| black_box(clar_t.solve(black_box(&p)).unwrap())),
    );
    c.bench_function("GripMatrix::new, 3 PF (reference)", |b| {
        b.iter(|| black_box(GripMatrix::new(black_box(&contacts))))
    });
}

/// The solvers over the 1,000 problems of `benches/data/gfo_problems.json`, one
/// after the other (never the same problem twice in a row, so warm starts are
/// not flattered). Before timing, every method is checked against the set's
/// verdicts and clarabel's objectives.
fn bench_set(c: &mut Criterion) {
    let set = problem_set::load();
    let all: Vec<problem_set::Gfo> = set.problems.iter().map(problem_set::Gfo::of).collect();
    let feasible: Vec<(&problem_set::Gfo, f64)> = all
        .iter()
        .zip(&set.problems)
        .filter_map(|(g, p)| p.sum_normal_n.map(|s| (g, s)))
        .collect();
    let mut barrier = MinNormalSolver::new(MinNormalMethod::Auto);
    let mut clar = MinNormalSolver::new(MinNormalMethod::Clarabel);
    // Against the stored objective (clarabel solved afresh on each problem by
    // the generator) and against clarabel solved afresh here: the two agree,
    // so both bounds are issue 13's 1e-7 relative.
    let mut gaps: Vec<(f64, f64)> = feasible
        .iter()
        .map(|(g, sum)| {
            let s = barrier
                .solve(&g.problem())
                .expect("a feasible problem solves");
            let fresh = MinNormalSolver::new(MinNormalMethod::Clarabel)
                .solve(&g.problem())
                .expect("clarabel solves a feasible problem")
                .objective;
            (
                (s.objective - fresh).abs() / fresh.abs().max(1e-9),
                (s.objective - sum).abs() / sum.abs().max(1e-9),
            )
        })
        .collect();
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let worst = gaps.last().map_or(0.0, |g| g.0);
    let median = gaps.get(gaps.len() / 2).map_or(0.0, |g| g.0);
    let worst_stored = gaps.iter().map(|g| g.1).fold(0.0, f64::max);
    let mut certifier = BarrierMinNormal::new();
    let mut certified = 0;
    for (g, p) in all.iter().zip(&set.problems) {
        let proved = certifier.solve(&g.problem()) == Err(BarrierFailure::Infeasible);
        assert!(!(proved && p.feasible), "a feasible problem certified");
        if !p.feasible {
            certified += usize::from(proved);
            assert!(
                barrier.solve(&g.problem()).is_err(),
                "an infeasible problem solved"
            );
        }
    }
    eprintln!(
        "min_normal barrier: {certified} of the {} infeasible problems proved infeasible by the circumscribed pyramids' LP (its checked certificate), the others by the primal-dual path's",
        all.len() - feasible.len()
    );
    // Issue 13: the same objective as clarabel to 1e-7 relative.
    assert!(
        worst <= 1e-7,
        "min_normal off clarabel's objective by {worst:e} (relative)"
    );
    assert!(
        worst_stored <= 1e-7,
        "min_normal off the stored objective by {worst_stored:e} (relative)"
    );
    eprintln!(
        "problem set: {} of {} feasible; min_normal (Auto) off clarabel's objective (solved afresh) by {median:.1e} (median), {worst:.1e} (worst), off the stored one by {worst_stored:.1e} (worst), relative",
        feasible.len(),
        all.len()
    );
    // Auto over the feasible problems: one pass sizes every buffer (the start's
    // LPs run on some problems only), the second allocates nothing.
    let mut auto_out = GfoSolution::empty();
    for (g, _) in &feasible {
        barrier.solve_into(&g.problem(), &mut auto_out).unwrap();
    }
    let auto_allocs = allocations(|| {
        for (g, _) in &feasible {
            barrier.solve_into(&g.problem(), &mut auto_out).unwrap();
        }
    });
    assert_eq!(auto_allocs, 0, "min_normal Auto allocated");
    let n = start_counts(
        &mut barrier,
        feasible.iter().map(|(g, _)| *g),
        &mut auto_out,
    );
    eprintln!(
        "min_normal Auto over the {} feasible problems: 0 allocations after one pass; barrier started by the squeeze on {}, by the pyramids' Chebyshev centre on {}, other paths on {}",
        feasible.len(),
        n[0],
        n[1],
        n[2]
    );
    let mut group = c.benchmark_group("problem set");
    let mut k = 0usize;
    let mut next = |n: usize| {
        k = (k + 1) % n;
        k
    };
    group.bench_function("min_normal Auto (barrier), feasible problems", |b| {
        b.iter(|| {
            let (g, _) = feasible[next(feasible.len())];
            black_box(barrier.solve(black_box(&g.problem())).unwrap())
        })
    });
    // Infeasible problems too: their verdict comes from the circumscribed
    // pyramids' certificate in the barrier's start, or, where that LP is
    // feasible, from the primal–dual path's.
    group.bench_function("min_normal Auto, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(barrier.solve(black_box(&g.problem())).ok())
        })
    });
    // The primal–dual path over the whole set, with and without joint-torque
    // limits: every problem's verdict, no allocation after the first solve.
    let torque = problem_set::torque_set(&set);
    let mut pd = MinNormalSolver::new(MinNormalMethod::PrimalDual);
    let mut out = GfoSolution::empty();
    let _ = pd.solve_into(&all[0].problem(), &mut out);
    let pd_allocs = allocations(|| {
        for g in all.iter().chain(&torque) {
            if let Err(e) = pd.solve_into(&g.problem(), &mut out) {
                assert!(
                    matches!(e, dexl_runtime::grasp::GfoError::Infeasible { .. }),
                    "primal-dual: {e}"
                );
            }
        }
    });
    let feasible_pd = all
        .iter()
        .filter(|g| pd.solve_into(&g.problem(), &mut out).is_ok())
        .count();
    assert_eq!(feasible_pd, feasible.len(), "primal-dual verdicts");
    let feasible_torque: Vec<&problem_set::Gfo> = torque
        .iter()
        .filter(|g| pd.solve_into(&g.problem(), &mut out).is_ok())
        .collect();
    eprintln!(
        "primal-dual over the set: {pd_allocs} heap allocations over all 2000 problems (an infeasible one allocates its diagnosis, the error naming the finger); {} of {} feasible with torque limits",
        feasible_torque.len(),
        torque.len()
    );
    // Auto (the barrier, which takes the torque rows as linear rows) with
    // joint-torque limits: the primal–dual path's verdict on every problem,
    // clarabel's objective (solved afresh) to 1e-7 on every feasible one, and
    // no allocation in a second pass over the feasible ones.
    let mut auto_t = MinNormalSolver::new(MinNormalMethod::Auto);
    let mut worst_t = 0.0f64;
    for g in &torque {
        let pd_ok = pd.solve_into(&g.problem(), &mut out).is_ok();
        match auto_t.solve_into(&g.problem(), &mut auto_out) {
            Ok(()) => {
                assert!(pd_ok, "Auto solved a problem primal-dual finds infeasible");
                let fresh = MinNormalSolver::new(MinNormalMethod::Clarabel)
                    .solve(&g.problem())
                    .expect("clarabel solves a feasible problem")
                    .objective;
                worst_t = worst_t.max((auto_out.objective - fresh).abs() / fresh.abs().max(1e-9));
            }
            Err(e) => {
                assert!(!pd_ok, "Auto failed on a feasible problem: {e}");
                assert!(
                    matches!(e, dexl_runtime::grasp::GfoError::Infeasible { .. }),
                    "Auto: {e}"
                );
            }
        }
    }
    assert!(
        worst_t <= 1e-7,
        "min_normal Auto + torque limits off clarabel's objective by {worst_t:e} (relative)"
    );
    let auto_t_allocs = allocations(|| {
        for g in &feasible_torque {
            auto_t.solve_into(&g.problem(), &mut auto_out).unwrap();
        }
    });
    assert_eq!(
        auto_t_allocs, 0,
        "min_normal Auto + torque limits allocated"
    );
    let n = start_counts(&mut auto_t, feasible_torque.iter().copied(), &mut auto_out);
    eprintln!(
        "min_normal Auto + torque limits: the primal-dual verdict on all {} problems, off clarabel's objective (solved afresh) by {worst_t:.1e} (worst, relative) on the {} feasible ones, 0 allocations in a second pass; barrier started by the squeeze on {}, by the pyramids' Chebyshev centre on {}, other paths on {}",
        torque.len(),
        feasible_torque.len(),
        n[0],
        n[1],
        n[2]
    );
    group.bench_function(
        "min_normal Auto (barrier) + torque limits, feasible problems",
        |b| {
            b.iter(|| {
                let g = feasible_torque[next(feasible_torque.len())];
                auto_t
                    .solve_into(black_box(&g.problem()), &mut auto_out)
                    .unwrap();
                black_box(auto_out.objective)
            })
        },
    );
    let mut pd_ok = MinNormalSolver::new(MinNormalMethod::PrimalDual);
    // One solve of each size (with and without the torque rows) sizes the buffers.
    pd_ok
        .solve_into(&feasible[0].0.problem(), &mut out)
        .unwrap();
    pd_ok
        .solve_into(&feasible_torque[0].problem(), &mut out)
        .unwrap();
    let ok_allocs = allocations(|| {
        for (g, _) in &feasible {
            pd_ok.solve_into(&g.problem(), &mut out).unwrap();
        }
        for g in &feasible_torque {
            pd_ok.solve_into(&g.problem(), &mut out).unwrap();
        }
    });
    assert_eq!(ok_allocs, 0, "primal-dual min_normal allocated");
    eprintln!("allocations in primal-dual min_normal over the feasible problems (both variants) after one of each size: 0");
    group.bench_function("min_normal primal-dual, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(pd.solve_into(black_box(&g.problem()), &mut out).ok())
        })
    });
    group.bench_function(
        "min_normal primal-dual + torque limits, feasible problems",
        |b| {
            b.iter(|| {
                let g = feasible_torque[next(feasible_torque.len())];
                black_box(pd.solve_into(black_box(&g.problem()), &mut out).ok())
            })
        },
    );
    group.bench_function(
        "min_normal primal-dual + torque limits, all problems",
        |b| {
            b.iter(|| {
                let g = &torque[next(torque.len())];
                black_box(pd.solve_into(black_box(&g.problem()), &mut out).ok())
            })
        },
    );
    let mut barrier_only = MinNormalSolver::new(MinNormalMethod::Barrier);
    group.bench_function("min_normal barrier alone, feasible problems", |b| {
        b.iter(|| {
            let (g, _) = feasible[next(feasible.len())];
            black_box(barrier_only.solve(black_box(&g.problem())).ok())
        })
    });
    group.bench_function(
        "min_normal clarabel kept and updated, feasible problems",
        |b| {
            b.iter(|| {
                let (g, _) = feasible[next(feasible.len())];
                black_box(clar.solve(black_box(&g.problem())).unwrap())
            })
        },
    );
    let mut mm = MaxMarginSolver::new(8);
    group.bench_function("max_margin LP, 8 facets, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(mm.solve_lambda(black_box(&g.problem()), None).ok())
        })
    });
    group.bench_function("GripMatrix::new_eigen, 3 PF, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(GripMatrix::new_eigen(black_box(&g.contacts)))
        })
    });
    // The squeeze path takes every problem of the set: no allocation but its four
    // results (G, N, G⁺ and the block offsets), and none at all in place.
    let squeeze_allocs = allocations(|| {
        for g in &all {
            let gm = GripMatrix::new(&g.contacts);
            assert_eq!(gm.rank, 6, "a problem of the set is rank-deficient");
            black_box(gm);
        }
    });
    assert_eq!(
        squeeze_allocs,
        4 * all.len(),
        "GripMatrix::new allocated beyond its four results"
    );
    let mut moving = GripMatrix::new(&all[0].contacts);
    let moving_allocs = allocations(|| {
        for g in &all {
            moving.update_squeeze(&g.contacts);
        }
    });
    assert_eq!(moving_allocs, 0, "GripMatrix::update_squeeze allocated");
    eprintln!(
        "allocations in GripMatrix::new over the set: 4 per call (its G, N, G⁺ and offsets); in GripMatrix::update_squeeze, contacts changing every call: 0"
    );
    group.bench_function("GripMatrix::new, 3 PF, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(GripMatrix::new(black_box(&g.contacts)))
        })
    });
    group.bench_function("GripMatrix::update_squeeze, 3 PF, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            moving.update_squeeze(black_box(&g.contacts));
            black_box(&moving);
        })
    });
    // The stack QR path: every problem of the set is certified full rank, and
    // update_qr allocates nothing once its buffers are sized.
    let mut grip = GripMatrix::new_qr(&all[0].contacts);
    let qr_allocs = allocations(|| {
        for g in &all {
            grip.update_qr(&g.contacts);
            assert_eq!(grip.rank, 6, "a problem of the set is rank-deficient");
        }
    });
    assert_eq!(qr_allocs, 0, "GripMatrix::update_qr allocated");
    eprintln!("allocations in GripMatrix::update_qr over the set after the first: 0");
    // The step loop's form: GripMatrix::update keeps new's result while G is the
    // same (a grasp whose contacts have not moved on the object).
    let mut held = GripMatrix::new(&all[0].contacts);
    let held_allocs = allocations(|| {
        for _ in 0..100 {
            held.update(&all[0].contacts);
        }
    });
    assert_eq!(
        held_allocs, 0,
        "GripMatrix::update allocated for unchanged contacts"
    );
    eprintln!("allocations in GripMatrix::update, contacts unchanged: 0");
    group.bench_function("GripMatrix::update, contacts unchanged", |b| {
        b.iter(|| {
            held.update(black_box(&all[0].contacts));
            black_box(&held);
        })
    });
    group.bench_function("GripMatrix::new_qr, 3 PF, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            black_box(GripMatrix::new_qr(black_box(&g.contacts)))
        })
    });
    group.bench_function("GripMatrix::update_qr, 3 PF, all problems", |b| {
        b.iter(|| {
            let g = &all[next(all.len())];
            grip.update_qr(black_box(&g.contacts));
            black_box(&grip);
        })
    });
    group.finish();
}

/// How Auto's solves of `gs` went: [barrier started by the squeeze, by the
/// pyramids' Chebyshev centre, another path (primal–dual or clarabel)].
fn start_counts<'a>(
    s: &mut MinNormalSolver,
    gs: impl Iterator<Item = &'a problem_set::Gfo>,
    out: &mut GfoSolution,
) -> [usize; 3] {
    let mut n = [0usize; 3];
    for g in gs {
        if s.solve_into(&g.problem(), out).is_ok()
            && out.method == dexl_runtime::grasp::GfoMethod::MinNormalBarrier
        {
            n[s.barrier().start_lps.min(1)] += 1;
        } else {
            n[2] += 1;
        }
    }
    n
}

criterion_group!(benches, bench, bench_set);
criterion_main!(benches);
