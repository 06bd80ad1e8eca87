//! Benchmark of the Barkat–Lallemand securing solver (Barkat & Lallemand 1994, Table 2 grasp).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::grasp::barkat::{lms, solve, BarkatContact, BarkatProblem};
use nalgebra::Vector3;
use std::hint::black_box;

fn table2() -> BarkatProblem {
    let mm = 1e-3;
    let pts = [(-55.88, 0.0), (-31.88, 13.86), (-31.88, -13.86)];
    let outward = [(-1.0, 0.0), (0.5, 0.866), (0.5, -0.866)];
    let contacts: [BarkatContact; 3] = std::array::from_fn(|i| BarkatContact {
        point: Vector3::new(pts[i].0, pts[i].1, 0.0) * mm,
        normal: -Vector3::new(outward[i].0, outward[i].1, 0.0),
        mu: 0.8391,
    });
    let model = lms::gripper(&contacts, [10.0, 0.15, 0.15]);
    BarkatProblem::new(
        contacts.to_vec(),
        Vector3::new(-39.88, 0.0, 0.0) * mm,
        Vector3::new(0.0, 0.0, -8.0),
        model,
    )
}

fn bench(c: &mut Criterion) {
    let pb = table2();
    c.bench_function("barkat_table2_solve", |b| {
        b.iter(|| solve(black_box(&pb)).expect("feasible"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
