//! The 64-sample peg-in-hole sweep of `benches/peg_in_hole_sweep.dex` (the Karlsruhe
//! paper's tolerances: x in [−5, 5] mm, z in [−3, 3] mm, ry in [−7, 7] deg) on
//! rapier, on 1 and on 2 threads, from the checked program to the derived area
//! (docs/running.md, "Task force areas from physics"; target ≤ 10 s on 2 cores and
//! ≥ 1.8× over one thread).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_lang::program::ForceAreaId;
use dexl_runtime::sweep::{self, Shard};
use std::hint::black_box;

fn peg_in_hole_sweep(c: &mut Criterion) {
    let path = format!(
        "{}/benches/peg_in_hole_sweep.dex",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).expect("the script exists");
    let program = dexl_lang::check_source(&path, &text).expect("the script checks");
    let id = ForceAreaId::of(0);
    let n = program.force_areas[0]
        .sweep
        .as_ref()
        .expect("a sweep")
        .samples;
    let all = Shard::ALL.indices(n);
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(format!("peg_in_hole_64_threads_{threads}"), |b| {
            b.iter(|| {
                let runs = sweep::run_samples(&program, id, &all, threads, None, &|_| {});
                black_box(sweep::reduce(&runs).map(|d| d.steps))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, peg_in_hole_sweep);
criterion_main!(benches);
