//! Benchmark: the interval search of the Karlsruhe paper §5 over the 2³-corner peg-in-hole task
//! polytope of §7 (three PF fingers on a 6 mm peg, μ = 0.5, f_max = 10 N, ε = 0.01 mN).
//! Target (docs/design.md §7): ≤ 5 ms median.

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::contact::{Contact, ContactModel};
use dexl_runtime::grasp::{
    interval_search, BisectionOracle, ConeShape, ForceArea, GraspCones, GripMatrix,
    IntervalSearchParams, TaskPolytope, WrenchComponent,
};
use nalgebra::Vector3;
use std::hint::black_box;

fn peg() -> (GripMatrix, GraspCones, TaskPolytope) {
    let contacts: Vec<Contact> = (0..3)
        .map(|i| {
            let a = (90.0 - i as f64 * 120.0_f64).to_radians();
            let p = Vector3::new(0.006 * a.cos(), 0.006 * a.sin(), 0.0);
            let n = -Vector3::new(a.cos(), a.sin(), 0.0);
            Contact::new(format!("f{}", i + 1), p, n, ContactModel::PF, 0.5)
        })
        .collect();
    let area = ForceArea::zero()
        .with(WrenchComponent::Fx, 0.0, 0.55)
        .and_then(|a| a.with(WrenchComponent::Fz, 0.0, 0.32))
        .and_then(|a| a.with(WrenchComponent::My, -0.033, 0.0))
        .expect("valid intervals");
    let cones = GraspCones::uniform(&contacts, 10.0, ConeShape::Circular).expect("PF contacts");
    (
        GripMatrix::new(&contacts),
        cones,
        TaskPolytope::from_area(&area),
    )
}

fn bench(c: &mut Criterion) {
    let (grip, cones, poly) = peg();
    let params = IntervalSearchParams::default();
    c.bench_function("interval_search_peg_in_hole_8_corners", |b| {
        b.iter(|| interval_search(black_box(&grip), &cones, black_box(&poly), &params))
    });
    // The paper's loop: one security search per bisection step.
    let paper = IntervalSearchParams {
        oracle: BisectionOracle::Feasibility,
        ..params
    };
    c.bench_function("interval_search_peg_in_hole_8_corners_paper_loop", |b| {
        b.iter(|| interval_search(black_box(&grip), &cones, black_box(&poly), &paper))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
