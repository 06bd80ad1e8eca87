//! Benchmarks of the hand algorithms (docs/design.md §7): FK + tip Jacobians of the
//! whole Karlsruhe hand, one IK solve, RNEA and CRBA of one finger.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::hand::jacobian::{body_jacobian_of, point_jacobian_of, spatial_jacobian_of};
use dexl_runtime::hand::{
    body_jacobian, crba, forward_kinematics, point_jacobian, rnea, solve_ik, spatial_jacobian,
    HandModel, IkOptions, IkTarget,
};
use nalgebra::{DVector, Vector3};

fn bench_hand(c: &mut Criterion) {
    let hand = HandModel::karlsruhe();
    let q = DVector::from_vec(vec![0.1, 0.6, 0.5]);
    c.bench_function("karlsruhe FK + J_s + J_b + J_p, 3 fingers", |b| {
        b.iter(|| {
            for f in hand.fingers() {
                let k = forward_kinematics(f, black_box(&q)).unwrap();
                black_box(&k);
                black_box(spatial_jacobian(f, &q).unwrap());
                black_box(body_jacobian(f, &q).unwrap());
                black_box(point_jacobian(f, &q, &Vector3::new(0.01, 0.0, 0.0)).unwrap());
            }
        })
    });
    c.bench_function(
        "karlsruhe FK once + J_s, J_b, J_p from it, 3 fingers",
        |b| {
            b.iter(|| {
                for f in hand.fingers() {
                    let k = forward_kinematics(f, black_box(&q)).unwrap();
                    black_box(spatial_jacobian_of(f, &k));
                    black_box(body_jacobian_of(f, &k));
                    black_box(point_jacobian_of(f, &k, &Vector3::new(0.01, 0.0, 0.0)));
                }
            })
        },
    );
    let f = &hand.fingers()[0];
    let target = forward_kinematics(f, &DVector::from_vec(vec![0.2, 0.5, 0.6]))
        .unwrap()
        .tip_point(&Vector3::zeros());
    let opts = IkOptions::default();
    c.bench_function("karlsruhe IK one finger, warm start 0.1 rad off", |b| {
        let q0 = DVector::from_vec(vec![0.3, 0.4, 0.7]);
        b.iter(|| {
            solve_ik(
                f,
                &IkTarget::Position(black_box(target)),
                &Vector3::zeros(),
                &q0,
                &opts,
            )
            .unwrap()
        })
    });
    c.bench_function("karlsruhe IK one finger, cold start (neutral)", |b| {
        let q0 = f.neutral();
        b.iter(|| {
            solve_ik(
                f,
                &IkTarget::Position(black_box(target)),
                &Vector3::zeros(),
                &q0,
                &opts,
            )
            .unwrap()
        })
    });
    let g = Vector3::new(0.0, 0.0, -9.80665);
    let qd = DVector::from_vec(vec![0.5, -0.3, 0.2]);
    c.bench_function("karlsruhe RNEA one finger", |b| {
        b.iter(|| rnea(f, black_box(&q), &qd, &qd, &g).unwrap())
    });
    c.bench_function("karlsruhe CRBA one finger", |b| {
        b.iter(|| crba(f, black_box(&q)).unwrap())
    });
}

criterion_group!(benches, bench_hand);
criterion_main!(benches);
