//! Benchmark of the Styx simulation (docs/design.md §7: "Styx 10 s simulated, any
//! controller ≤ 50 ms"): the §4 circle (Murray 1989) for 10 s at the 120 Hz / 25 Hz
//! loop rates with 4 RK4 steps per control period (4800 plant steps), for each
//! of the five controllers.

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

criterion_group!(benches, bench_styx);
criterion_main!(benches);
