//! Cost of one `min_normal` solve against the number of contacts (issue 13):
//! 2, 3, 4, 6 and 8 PF or SF contacts, seeded random grasps on a 30 mm sphere
//! (contacts spread in longitude, latitude in ±30°, μ in [0.5, 1], SF γ = 2 mm,
//! 0 ≤ f_n ≤ 10 N, the external wrench projected onto the range of G), the
//! primal–dual path (`MinNormalMethod::PrimalDual`) and clarabel kept and
//! updated, over the feasible problems, never the same one twice in a row.
//! docs/performance.md holds the table.

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::contact::{Contact, ContactModel};
use dexl_runtime::grasp::{
    ContactLimits, GfoError, GfoMethod, GfoProblem, GfoSolution, GripMatrix, MinNormalMethod,
    MinNormalSolver,
};
use dexl_runtime::math::Wrench;
use nalgebra::{DVector, Vector3};
use std::hint::black_box;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;
#[path = "common/problem_set.rs"]
#[allow(dead_code)]
mod problem_set;

/// Problems generated per size (the feasible ones are timed).
const PER_SIZE: usize = 200;

struct Grasp {
    contacts: Vec<Contact>,
    grip: GripMatrix,
    limits: Vec<ContactLimits>,
    wrench: Wrench,
}

impl Grasp {
    fn problem(&self) -> GfoProblem<'_> {
        GfoProblem {
            contacts: &self.contacts,
            grip: &self.grip,
            limits: &self.limits,
            wrench: self.wrench,
        }
    }
}

fn grasps(n: usize, model: ContactModel, seed: u64) -> Vec<Grasp> {
    let mut rng = problem_set::SplitMix64(seed);
    (0..PER_SIZE)
        .map(|_| {
            let contacts: Vec<Contact> = (0..n)
                .map(|k| {
                    let lat = rng.uniform(-30f64.to_radians(), 30f64.to_radians());
                    let lon = std::f64::consts::TAU * k as f64 / n as f64 + rng.uniform(-0.3, 0.3);
                    let out = Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
                    let mut c = Contact::new(
                        format!("f{}", k + 1),
                        out * problem_set::RADIUS_M,
                        -out,
                        model,
                        rng.uniform(0.5, 1.0),
                    );
                    if model == ContactModel::SF {
                        c.mu_torsion = 0.002;
                    }
                    c
                })
                .collect();
            let grip = GripMatrix::new(&contacts);
            let raw = Wrench::new(
                rng.direction() * rng.uniform(0.2, 2.0),
                rng.direction() * rng.uniform(0.0, 0.005),
            );
            // The part of w that G can balance (two PF contacts leave the
            // rotation about their axis free).
            let wv = DVector::from_column_slice(raw.to_vector().as_slice());
            let inr = &grip.g * (&grip.pinv * wv);
            let wrench = Wrench::new(
                Vector3::new(inr[0], inr[1], inr[2]),
                Vector3::new(inr[3], inr[4], inr[5]),
            );
            let limits = vec![
                ContactLimits {
                    f_min: 0.0,
                    f_max: problem_set::F_MAX_N,
                    torque: None,
                };
                n
            ];
            Grasp {
                contacts,
                grip,
                limits,
                wrench,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    for model in [ContactModel::PF, ContactModel::SF] {
        for n in [2usize, 3, 4, 6, 8] {
            let all = grasps(n, model, 2026 + n as u64);
            let mut clar = MinNormalSolver::new(MinNormalMethod::Clarabel);
            let mut auto = MinNormalSolver::new(MinNormalMethod::PrimalDual);
            let mut out = GfoSolution::empty();
            let mut feasible = Vec::new();
            let mut worst = 0.0f64;
            let mut fallbacks = 0usize;
            for g in &all {
                let a = auto.solve(&g.problem());
                let b = clar.solve(&g.problem());
                match (a, b) {
                    (Ok(a), Ok(b)) => {
                        assert_eq!(a.method, GfoMethod::MinNormalPrimalDual);
                        worst = worst
                            .max((a.objective - b.objective).abs() / b.objective.abs().max(1e-9));
                        feasible.push(g);
                    }
                    (Err(GfoError::Infeasible { .. }), Err(_)) => {}
                    // No verified answer from the primal–dual path (Auto would
                    // hand it to clarabel): counted, not timed.
                    (Err(GfoError::Solver { .. }), _) => fallbacks += 1,
                    (a, b) => panic!(
                        "{n} {model:?}: verdicts differ: {:?} / {:?}",
                        a.map(|s| s.objective),
                        b.map(|s| s.objective)
                    ),
                }
            }
            assert!(worst <= 1e-6, "{n} {model:?}: off clarabel by {worst:e}");
            assert!(!feasible.is_empty(), "{n} {model:?}: nothing feasible");
            auto.solve_into(&feasible[0].problem(), &mut out).unwrap();
            let allocs = allocations(|| {
                for g in &feasible {
                    auto.solve_into(&g.problem(), &mut out).unwrap();
                }
            });
            eprintln!(
                "scaling {n} {model:?}: {} of {PER_SIZE} feasible, {fallbacks} to clarabel, off clarabel by {worst:.1e} at worst, {allocs} allocations after the first",
                feasible.len()
            );
            let mut k = 0usize;
            group.bench_function(format!("min_normal primal-dual, {n} {model:?}"), |b| {
                b.iter(|| {
                    k = (k + 1) % feasible.len();
                    auto.solve_into(black_box(&feasible[k].problem()), &mut out)
                        .unwrap()
                })
            });
            group.bench_function(format!("min_normal clarabel, {n} {model:?}"), |b| {
                b.iter(|| {
                    k = (k + 1) % feasible.len();
                    black_box(clar.solve(black_box(&feasible[k].problem())).unwrap())
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
