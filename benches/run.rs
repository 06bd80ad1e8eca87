//! End-to-end runs (docs/design.md §7): `examples/peg_in_hole.dex` on the kinematic
//! backend (target ≤ 100 ms) and the Styx circle of Murray 1989 §4 on the Styx backend,
//! each from source text to the run report, without process start or trace I/O;
//! on rapier, the peg-in-hole end to end (3.3 s simulated at 1 ms; target ≤ 150 ms)
//! and a 10 s hold at 1 kHz (target ≤ 0.5 s). Before timing, the heap allocations
//! of the kinematic peg-in-hole's step loop: per step, after each move's first.

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_lang::program::Backend;
use dexl_runtime::interp::trace::{NullSink, TraceRecord, TraceSink};
use dexl_runtime::interp::{Interpreter, RunOptions};
use std::hint::black_box;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocated;

/// Counts the heap allocations between consecutive step records of one move: the
/// step loop's, each move's first step (its buffers sized there) and the run's
/// record at t = 0 left out. Allocates nothing itself.
#[derive(Default)]
struct StepAllocations {
    /// The move of the last record and the allocation count when it came.
    last: Option<(usize, usize)>,
    /// Records seen: the first is the run's start record at t = 0.
    records: usize,
    allocations: usize,
    steps: usize,
    /// The most allocations of one step, and that step's move and time.
    worst: (usize, usize, f64),
    /// Allocations and steps counted per move (the first eight moves).
    per_move: [(usize, usize); 8],
}

impl TraceSink for StepAllocations {
    fn record(&mut self, r: &TraceRecord) -> std::io::Result<()> {
        let now = allocated();
        self.records += 1;
        // The start record (t = 0) comes before the first move's first step.
        let step = self.records > 2 || r.t > 0.0;
        if let (true, Some((mv, before))) = (step, self.last) {
            if mv == r.step_move {
                let n = now - before;
                self.allocations += n;
                self.steps += 1;
                if let Some(pm) = self.per_move.get_mut(mv) {
                    pm.0 += n;
                    pm.1 += 1;
                }
                if n > self.worst.0 {
                    self.worst = (n, r.step_move, r.t);
                }
            }
        }
        self.last = step.then_some((r.step_move, now));
        Ok(())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The kinematic peg-in-hole's step loop allocations, printed.
fn step_allocations() {
    let path = format!("{}/examples/peg_in_hole.dex", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the example exists");
    let program = dexl_lang::check_source(&path, &text).expect("the example checks");
    let mut sink = StepAllocations::default();
    let report = Interpreter::new(program, RunOptions::default()).run(&mut sink);
    assert!(report.ok(), "peg_in_hole must run: {:?}", report.error);
    assert!(sink.steps > 1000, "too few steps counted: {}", sink.steps);
    let (worst, mv, t) = sink.worst;
    eprintln!(
        "peg_in_hole (kinematic) step loop: {:.1} heap allocations per step ({} over {} steps after each move's first; at most {worst}, move {mv} at t = {t:.4} s)",
        sink.allocations as f64 / sink.steps as f64,
        sink.allocations,
        sink.steps,
    );
    for (mv, (n, steps)) in sink.per_move.iter().enumerate().filter(|(_, m)| m.1 > 0) {
        eprintln!(
            "  move {mv}: {:.1} per step ({n} over {steps} steps)",
            *n as f64 / *steps as f64
        );
    }
}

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
    step_allocations();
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
