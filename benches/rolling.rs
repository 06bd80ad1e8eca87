//! Benchmark: one rolling-contact RK4 step for three fingers (docs/design.md §7, target
//! ≤ 5 µs): hemisphere tips (r = 10 mm) rolling without slipping on a cylinder
//! (R = 20 mm) that screws about its axis (the Karlsruhe paper §3.1 screw motion).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::contact::{
    rk4_rolling_step, ContactState, Finger, FingerMotion, FingerStep, ScrewTrajectory,
    TipConstraint,
};
use dexl_runtime::geometry::{CylinderSide, Hemisphere};
use dexl_runtime::math::{Pose, Profile, ScrewMotion};
use nalgebra::{Point3, Vector2, Vector3};
use std::hint::black_box;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

fn rolling_step(c: &mut Criterion) {
    let tip = Hemisphere::new(0.01).expect("positive radius");
    let side = CylinderSide::new(0.02, 0.05, false).expect("positive dimensions");
    let motion = FingerMotion::rolling(TipConstraint::Angular(Vector3::zeros()));
    let fingers = [0, 1, 2].map(|_| Finger {
        tip: &tip,
        object: &side,
        motion,
    });
    let screw = ScrewMotion::screw(
        Point3::origin(),
        Vector3::z_axis(),
        0.5,
        -0.04,
        2.0,
        Profile::Quintic,
    );
    let object = ScrewTrajectory {
        motion: &screw,
        start: Pose::identity(),
    };
    let start = [0.0, 2.1, -2.1].map(|a| ContactState {
        eta_f: Vector2::new(0.05, -0.02),
        eta_o: Vector2::new(a, 0.01),
        psi: 0.3,
    });
    let mut out = [FingerStep::default(); 3];
    // The hot path must not allocate.
    let mut s = start;
    let allocated = allocations(|| {
        rk4_rolling_step(&fingers, &mut s, &object, 0.7, 1e-3, &mut out)
            .expect("contacts stay on their patches");
    });
    assert_eq!(allocated, 0, "rolling step allocated {allocated} times");
    c.bench_function("rolling RK4 step, 3 fingers", |b| {
        let mut states = start;
        b.iter(|| {
            let mut s = states;
            rk4_rolling_step(
                black_box(&fingers),
                &mut s,
                &object,
                black_box(0.7),
                1e-3,
                &mut out,
            )
            .expect("contacts stay on their patches");
            states = black_box(start);
            black_box(&out);
        })
    });
}

criterion_group!(benches, rolling_step);
criterion_main!(benches);
