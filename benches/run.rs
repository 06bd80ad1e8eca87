//! End-to-end runs (docs/design.md §7): `examples/peg_in_hole.dex` on the kinematic
//! backend (target ≤ 100 ms) and the Styx circle of Murray 1989 §4 on the Styx backend,
//! each from source text to the run report, without process start or trace I/O;
//! on rapier, the peg-in-hole end to end (3.3 s simulated at 1 ms; target ≤ 150 ms)
//! and a 10 s hold at 1 kHz (target ≤ 0.5 s). Before timing, the heap allocations
//! of the kinematic peg-in-hole's step loop after each move's first step: none
//! (asserted; `DEXL_ALLOC_DEBUG=1` lists the steps that allocate).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_lang::program::Backend;
use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{Interpreter, RunOptions};
use std::hint::black_box;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
#[path = "common/step_allocations.rs"]
mod step_allocations;

fn run_example(c: &mut Criterion, name: &str, file: &str) {
    run_on(c, name, file, None);
}

fn run_on(c: &mut Criterion, name: &str, file: &str, backend: Option<Backend>) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the example exists");
    let options = RunOptions {
        backend,
        ..RunOptions::default()
    };
    // The bench measures a successful run.
    let program = dexl_lang::check_source(&path, &text).expect("the example checks");
    let report = Interpreter::new(program.clone(), options.clone()).run(&mut NullSink);
    assert!(report.ok(), "{file} must run: {:?}", report.error);
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function(name, |b| {
        b.iter(|| {
            let program = dexl_lang::check_source(&path, black_box(&text)).expect("checks");
            let report = Interpreter::new(program.clone(), options.clone()).run(&mut NullSink);
            black_box(report.steps)
        })
    });
    g.finish();
}

fn peg_in_hole(c: &mut Criterion) {
    step_allocations::assert_none();
    run_example(c, "peg_in_hole_kinematic", "examples/peg_in_hole.dex");
}

fn styx_circle(c: &mut Criterion) {
    run_example(c, "styx_circle_10s", "examples/styx_circle.dex");
}

fn rapier(c: &mut Criterion) {
    run_on(
        c,
        "peg_in_hole_rapier",
        "examples/peg_in_hole.dex",
        Some(Backend::Rapier),
    );
    run_on(
        c,
        "hold_10s_rapier",
        "benches/hold_10s.dex",
        Some(Backend::Rapier),
    );
}

criterion_group!(benches, peg_in_hole, styx_circle, rapier);
criterion_main!(benches);
