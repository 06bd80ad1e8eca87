//! Criterion benchmark of Montana's contact stability analysis (Montana §3–§6): one
//! `analyze` of an antipodal ellipsoid grasp (modal path) and of a general grasp
//! with tangential forces (circulatory path, Schur of the reduced 6×6).

use criterion::{criterion_group, criterion_main, Criterion};
use dexl_runtime::grasp::montana::{analyze, MontanaContact, MontanaGrasp};
use dexl_runtime::math::Pose;
use nalgebra::{Matrix2, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;

fn frame(p: Vector3<f64>, n: Vector3<f64>, x: Vector3<f64>) -> Pose {
    let z = n.normalize();
    let x = (x - z * z.dot(&x)).normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Pose::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn ellipsoid() -> MontanaGrasp {
    let (a, b, c, m) = (0.03, 0.04, 0.05, 0.1);
    let k_o = Matrix2::new(a / (b * b), 0.0, 0.0, a / (c * c));
    let contact = |x: f64, n: Vector3<f64>| {
        MontanaContact::normal(
            frame(Vector3::new(x, 0.0, 0.0), n, Vector3::y()),
            k_o,
            Matrix2::zeros(),
            4.0,
            0.003,
        )
    };
    MontanaGrasp {
        contacts: [contact(a, -Vector3::x()), contact(-a, Vector3::x())],
        center_of_mass: Point3::origin(),
        inertia: Matrix3::from_diagonal(&Vector3::new(
            m * (b * b + c * c) / 5.0,
            m * (a * a + c * c) / 5.0,
            m * (a * a + b * b) / 5.0,
        )),
    }
}

fn general() -> MontanaGrasp {
    let c1 = MontanaContact {
        frame: frame(
            Vector3::new(0.04, 0.01, 0.0),
            Vector3::new(-1.0, -0.1, 0.05),
            Vector3::new(0.1, 1.0, 0.3),
        ),
        k_object: Matrix2::new(20.0, 3.0, 3.0, 35.0),
        k_finger: Matrix2::new(40.0, -2.0, -2.0, 25.0),
        force: Vector3::new(0.3, -0.2, 4.0),
        rolling_resistance: 0.002,
    };
    let c2 = MontanaContact {
        frame: frame(
            Vector3::new(-0.035, -0.005, 0.012),
            Vector3::new(0.9, 0.2, -0.3),
            Vector3::new(0.0, 0.2, 1.0),
        ),
        k_object: Matrix2::new(25.0, -4.0, -4.0, 30.0),
        k_finger: Matrix2::new(50.0, 0.0, 0.0, 50.0),
        force: Vector3::new(-0.1, 0.4, 3.5),
        rolling_resistance: 0.004,
    };
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::new(0.003, -0.002, 0.004),
        inertia: Matrix3::new(2e-4, 1e-5, -2e-5, 1e-5, 3e-4, 3e-5, -2e-5, 3e-5, 2.5e-4),
    }
}

fn bench(c: &mut Criterion) {
    let e = ellipsoid();
    c.bench_function("montana_analyze_antipodal", |b| {
        b.iter(|| analyze(black_box(&e)))
    });
    let g = general();
    c.bench_function("montana_analyze_general", |b| {
        b.iter(|| analyze(black_box(&g)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
