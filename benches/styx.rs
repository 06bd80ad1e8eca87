//! Benchmark of the Styx simulation (docs/design.md §7: "Styx 10 s simulated, any
//! controller ≤ 50 ms"): the §4 circle (Murray 1989) for 10 s at the 120 Hz / 25 Hz
//! loop rates with 4 RK4 steps per control period (4800 plant steps), for each
//! of the five controllers; and `examples/styx_compare.dex` end to end through the
//! interpreter (source text to run report, no trace I/O): nine 10 s trials of the
//! circle — the five laws with fixed gains (natural and stiffness lose the grasp
//! within 50 ms), two with a wrong radius, natural and stiffness with equivalent
//! gains (target: five 10 s runs ≤ 0.5 s, docs/math/styx.md).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::control::styx::{
    circle_experiment, CircleTrajectory, ControllerKind, StyxConfig,
};

fn bench_styx(c: &mut Criterion) {
    let circle = CircleTrajectory::experiment();
    let mut group = c.benchmark_group("styx 10 s circle");
    group.sample_size(20);
    for kind in ControllerKind::ALL {
        let cfg = StyxConfig {
            controller: kind,
            ..StyxConfig::default()
        };
        group.bench_function(kind.name(), |b| {
            b.iter(|| black_box(circle_experiment(black_box(&cfg), &circle, 10.0, 1.0).unwrap()))
        });
    }
    group.finish();
}

fn bench_compare(c: &mut Criterion) {
    use dexl_runtime::interp::trace::NullSink;
    use dexl_runtime::interp::{Interpreter, RunOptions};
    let path = format!("{}/examples/styx_compare.dex", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the example exists");
    let program = dexl_lang::check_source(&path, &text).expect("the example checks");
    let report = Interpreter::new(program, RunOptions::default()).run(&mut NullSink);
    assert!(report.ok(), "styx_compare must run: {:?}", report.error);
    let mut group = c.benchmark_group("styx compare");
    group.sample_size(10);
    group.bench_function("styx_compare_9_trials", |b| {
        b.iter(|| {
            let program = dexl_lang::check_source(&path, black_box(&text)).expect("checks");
            let report = Interpreter::new(program, RunOptions::default()).run(&mut NullSink);
            black_box(report.steps)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_styx, bench_compare);
criterion_main!(benches);
