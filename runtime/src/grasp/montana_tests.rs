//! Tests of Montana's contact stability (Montana §3–§6): the examples 7–14 and
//! their boundaries, eq. 13 and eq. 16–21 against the numerical A, the corrected
//! closed-form eigenvalues, the structural zero modes and degenerate input.

use super::*;
use dexl_lang::run_error::RunCode;
use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector2};

/// Contact frame at `p`, z along the inward normal `n`, x along `x` (projected).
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

fn diag(a: f64, b: f64) -> Matrix2<f64> {
    Matrix2::new(a, 0.0, 0.0, b)
}

/// Ellipsoid x²/a² + y²/b² + z²/c² = 1 of mass `m`, grasped at (±a, 0, 0) by flat
/// fingertips (Montana example 7). Frame x axes along y; curvature a/b², a/c².
fn ellipsoid(a: f64, b: f64, c: f64, f_n: f64, kappa: f64, m: f64) -> MontanaGrasp {
    let k_o = diag(a / (b * b), a / (c * c));
    let c1 = MontanaContact::normal(
        frame(Vector3::new(a, 0.0, 0.0), -Vector3::x(), Vector3::y()),
        k_o,
        Matrix2::zeros(),
        f_n,
        kappa,
    );
    let c2 = MontanaContact::normal(
        frame(Vector3::new(-a, 0.0, 0.0), Vector3::x(), Vector3::y()),
        k_o,
        Matrix2::zeros(),
        f_n,
        kappa,
    );
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        m * (b * b + c * c) / 5.0,
        m * (a * a + c * c) / 5.0,
        m * (a * a + b * b) / 5.0,
    ));
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::origin(),
        inertia,
    }
}

/// Cube of side `l`, mass `m`, grasped at the centres of opposite faces by ball
/// fingertips of radius `r_tip` (Montana example 8).
fn cube(l: f64, r_tip: f64, f_n: f64, kappa: f64, m: f64) -> MontanaGrasp {
    let k_f = diag(1.0 / r_tip, 1.0 / r_tip);
    let c1 = MontanaContact::normal(
        frame(Vector3::new(0.5 * l, 0.0, 0.0), -Vector3::x(), Vector3::y()),
        Matrix2::zeros(),
        k_f,
        f_n,
        kappa,
    );
    let c2 = MontanaContact::normal(
        frame(Vector3::new(-0.5 * l, 0.0, 0.0), Vector3::x(), Vector3::z()),
        Matrix2::zeros(),
        k_f,
        f_n,
        kappa,
    );
    let inertia = Matrix3::identity() * (m * l * l / 6.0);
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::origin(),
        inertia,
    }
}

/// Right circular cone of height `h`, base radius `rho`, mass `m`, base centre at
/// the origin, apex at (0, 0, h); ball tips of radius `r_base` on the base centre
/// and `r_tip` on the apex (Montana examples 9 and 13). The apex is a vertex.
fn cone(h: f64, rho: f64, r_base: f64, r_tip: f64, f_n: f64, kappa: f64) -> MontanaGrasp {
    let m = 0.2;
    let c1 = MontanaContact::normal(
        frame(Vector3::zeros(), Vector3::z(), Vector3::x()),
        Matrix2::zeros(),
        diag(1.0 / r_base, 1.0 / r_base),
        f_n,
        kappa,
    );
    let c2 = MontanaContact::normal(
        frame(Vector3::new(0.0, 0.0, h), -Vector3::z(), Vector3::x()),
        diag(f64::INFINITY, f64::INFINITY),
        diag(1.0 / r_tip, 1.0 / r_tip),
        f_n,
        kappa,
    );
    let i_xx = m * (3.0 / 20.0 * rho * rho + 3.0 / 80.0 * h * h);
    let inertia = Matrix3::from_diagonal(&Vector3::new(i_xx, i_xx, 0.3 * m * rho * rho));
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::new(0.0, 0.0, 0.25 * h),
        inertia,
    }
}

/// Sphere of radius `rho` grasped at (±ρ, 0, 0) by tips of curvature `k_tip` I.
fn sphere(rho: f64, k_tip: f64, f_n: f64, kappa: f64) -> MontanaGrasp {
    let m = 0.1;
    let k_o = diag(1.0 / rho, 1.0 / rho);
    let k_f = diag(k_tip, k_tip);
    let c1 = MontanaContact::normal(
        frame(Vector3::new(rho, 0.0, 0.0), -Vector3::x(), Vector3::y()),
        k_o,
        k_f,
        f_n,
        kappa,
    );
    let c2 = MontanaContact::normal(
        frame(Vector3::new(-rho, 0.0, 0.0), Vector3::x(), Vector3::y()),
        k_o,
        k_f,
        f_n,
        kappa,
    );
    let inertia = Matrix3::identity() * (0.4 * m * rho * rho);
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::origin(),
        inertia,
    }
}

/// The value of `x` in [lo, hi] where `unstable(x)` changes, by bisection.
fn bisect(mut lo: f64, mut hi: f64, unstable: impl Fn(f64) -> bool) -> f64 {
    let at_lo = unstable(lo);
    assert_ne!(
        at_lo,
        unstable(hi),
        "bracket does not straddle the boundary"
    );
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid) == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn is_unstable(g: &MontanaGrasp) -> bool {
    analyze(g).expect("valid grasp").stability == Stability::Unstable
}

/// Montana's frame of a dexl frame: (x, −y, −z).
fn montana_rot(p: &Pose) -> Matrix3<f64> {
    let r = p.rotation.to_rotation_matrix().into_inner();
    Matrix3::from_columns(&[r.column(0).into_owned(), -r.column(1), -r.column(2)])
}

/// Eq. 13–14 assembled literally in C_1 coordinates (R_0, R_22, M_22, M̃_22).
fn paper_eq13(g: &MontanaGrasp) -> SMatrix<f64, 8, 8> {
    let r1 = montana_rot(&g.contacts[0].frame);
    let r2 = montana_rot(&g.contacts[1].frame);
    let r0 = r1.transpose() * r2;
    let r22 = r0.fixed_view::<2, 2>(0, 0).into_owned();
    let m_inv = (r1.transpose() * g.inertia * r1).try_inverse().unwrap();
    let i23 = SMatrix::<f64, 2, 3>::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let m22 = i23 * m_inv * i23.transpose();
    let m22t = i23 * r0.transpose() * m_inv * r0 * i23.transpose();
    let t = diag(1.0, -1.0);
    let block = |i: usize, mm: &Matrix2<f64>, rot: &Matrix3<f64>| {
        let c = &g.contacts[i];
        let k_r = t * (c.k_object + c.k_finger) * t;
        let comp = k_r.try_inverse().unwrap();
        let r = rot.transpose() * (c.frame.translation.vector - g.center_of_mass.coords);
        let f = Vector3::new(c.force.x, -c.force.y, -c.force.z);
        let stiff = mm
            * (f.z * j().transpose() * comp * j() - r.z * f.z * Matrix2::identity()
                + Vector2::new(r.y, -r.x) * nalgebra::RowVector2::new(-f.y, f.x));
        let damp = c.rolling_resistance * f.z * mm;
        (stiff, damp)
    };
    let (a1, a3) = block(0, &m22, &r1);
    let (a2, a4) = block(1, &m22t, &r2);
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    a.fixed_view_mut::<4, 4>(0, 4)
        .copy_from(&Matrix4::identity());
    a.fixed_view_mut::<2, 2>(4, 0).copy_from(&a1);
    a.fixed_view_mut::<2, 2>(4, 2).copy_from(&(r22 * a2));
    a.fixed_view_mut::<2, 2>(4, 4).copy_from(&a3);
    a.fixed_view_mut::<2, 2>(4, 6).copy_from(&(r22 * a4));
    a.fixed_view_mut::<2, 2>(6, 0)
        .copy_from(&(r22.transpose() * a1));
    a.fixed_view_mut::<2, 2>(6, 2).copy_from(&a2);
    a.fixed_view_mut::<2, 2>(6, 4)
        .copy_from(&(r22.transpose() * a3));
    a.fixed_view_mut::<2, 2>(6, 6).copy_from(&a4);
    a
}

/// Corrected closed form of eq. 23–26 (one mode): λ = (F_n/m)(−κ ± √(κ² + m B/F_n)),
/// B = d − k_1⁻¹ − k_2⁻¹ (see docs/math/montana.md).
fn closed_form_mode(f_n: f64, m: f64, kappa: f64, b: f64) -> [Complex<f64>; 2] {
    let g = f_n / m;
    let disc = Complex::new(kappa * kappa + b / g, 0.0).sqrt();
    [g * (-kappa + disc), g * (-kappa - disc)]
}

fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    v
}

/// A non-antipodal grasp of an ellipsoid with tangential forces and an off-axis
/// centre of mass: no symmetry at all.
fn skew_grasp(kappa: f64) -> MontanaGrasp {
    let p1 = Vector3::new(0.04, 0.01, 0.0);
    let p2 = Vector3::new(-0.035, -0.005, 0.012);
    let c1 = MontanaContact {
        frame: frame(
            p1,
            Vector3::new(-1.0, -0.1, 0.05),
            Vector3::new(0.1, 1.0, 0.3),
        ),
        k_object: Matrix2::new(20.0, 3.0, 3.0, 35.0),
        k_finger: Matrix2::new(40.0, -2.0, -2.0, 25.0),
        force: Vector3::new(0.3, -0.2, 4.0),
        rolling_resistance: kappa,
    };
    let c2 = MontanaContact {
        frame: frame(
            p2,
            Vector3::new(0.9, 0.2, -0.3),
            Vector3::new(0.0, 0.2, 1.0),
        ),
        k_object: Matrix2::new(25.0, -4.0, -4.0, 30.0),
        k_finger: Matrix2::new(50.0, 0.0, 0.0, 50.0),
        force: Vector3::new(-0.1, 0.4, 3.5),
        rolling_resistance: 2.0 * kappa,
    };
    MontanaGrasp {
        contacts: [c1, c2],
        center_of_mass: Point3::new(0.003, -0.002, 0.004),
        inertia: Matrix3::new(2e-4, 1e-5, -2e-5, 1e-5, 3e-4, 3e-5, -2e-5, 3e-5, 2.5e-4),
    }
}

// ---- Curvature input (finite differences) ----

/// Example 7's curvature at (a, 0, 0) is a/b² and a/c² (the scan prints 1/b, 1/c):
/// central differences of the outward normal along the surface, h = 1e-5, rel 1e-6.
#[test]
fn ellipsoid_curvature_is_a_over_b_squared() {
    let (a, b, c) = (0.03_f64, 0.045_f64, 0.06_f64);
    let normal =
        |p: Vector3<f64>| Vector3::new(p.x / (a * a), p.y / (b * b), p.z / (c * c)).normalize();
    let h = 1e-5;
    let on_y = |s: f64| Vector3::new(a * (1.0 - s * s / (b * b)).sqrt(), s, 0.0);
    let on_z = |s: f64| Vector3::new(a * (1.0 - s * s / (c * c)).sqrt(), 0.0, s);
    let k_yy = (normal(on_y(h)).y - normal(on_y(-h)).y) / (2.0 * h);
    let k_zz = (normal(on_z(h)).z - normal(on_z(-h)).z) / (2.0 * h);
    assert!(
        (k_yy - a / (b * b)).abs() < 1e-6 * a / (b * b),
        "k_yy = {k_yy}"
    );
    assert!(
        (k_zz - a / (c * c)).abs() < 1e-6 * a / (c * c),
        "k_zz = {k_zz}"
    );
    assert!(
        (k_yy - 1.0 / b).abs() > 0.1 / b,
        "the scan's 1/b is not the curvature"
    );
}

// ---- Montana §5, examples 7–9: stability boundaries by bisection, tol 1e-6 ----

/// Example 7: ellipsoid, flat tips, contacts (±a, 0, 0): borderline iff b ≥ a and
/// c ≥ a. Bisection on b (c = 2a) and on c (b = 2a) finds a within 1e-6.
#[test]
fn example7_ellipsoid_boundary_is_b_eq_a_and_c_eq_a() {
    let a = 0.03;
    let b_star = bisect(0.5 * a, 2.0 * a, |b| {
        is_unstable(&ellipsoid(a, b, 2.0 * a, 5.0, 0.002, 0.1))
    });
    assert!(
        (b_star - a).abs() < 1e-6,
        "boundary b = {b_star}, expected {a}"
    );
    let c_star = bisect(0.5 * a, 2.0 * a, |c| {
        is_unstable(&ellipsoid(a, 2.0 * a, c, 5.0, 0.002, 0.1))
    });
    assert!(
        (c_star - a).abs() < 1e-6,
        "boundary c = {c_star}, expected {a}"
    );
    assert!(is_unstable(&ellipsoid(
        a,
        0.9 * a,
        2.0 * a,
        5.0,
        0.002,
        0.1
    )));
    let inside = analyze(&ellipsoid(a, 1.1 * a, 1.2 * a, 5.0, 0.002, 0.1)).unwrap();
    assert_eq!(inside.stability, Stability::Borderline);
    assert_eq!(inside.measure, 0.0);
}

/// Example 8: cube of side l, ball tips of radius R at face centres: borderline iff
/// 2R ≥ l. Bisection on R (l = 0.05 m) finds l/2 within 1e-6.
#[test]
fn example8_cube_boundary_is_2r_eq_l() {
    let l = 0.05;
    let r_star = bisect(0.1 * l, 2.0 * l, |r| {
        is_unstable(&cube(l, r, 3.0, 0.001, 0.2))
    });
    assert!(
        (2.0 * r_star - l).abs() < 1e-6,
        "boundary R = {r_star}, expected {}",
        0.5 * l
    );
    let l_star = bisect(0.01, 0.2, |l| is_unstable(&cube(l, 0.04, 3.0, 0.001, 0.2)));
    assert!(
        (l_star - 0.08).abs() < 1e-6,
        "boundary l = {l_star}, expected 0.08"
    );
}

/// Example 9: cone of height h, ball tips of radius R on the apex (a vertex,
/// k = ∞) and on the base centre: borderline iff R ≥ h. Bisection on R, h = 0.04 m.
#[test]
fn example9_cone_boundary_is_r_eq_h() {
    let h = 0.04;
    let r_star = bisect(0.1 * h, 3.0 * h, |r| {
        is_unstable(&cone(h, 0.02, r, r, 2.0, 0.001))
    });
    assert!(
        (r_star - h).abs() < 1e-6,
        "boundary R = {r_star}, expected {h}"
    );
    let h_star = bisect(0.01, 0.2, |h| {
        is_unstable(&cone(h, 0.02, 0.05, 0.05, 2.0, 0.001))
    });
    assert!(
        (h_star - 0.05).abs() < 1e-6,
        "boundary h = {h_star}, expected 0.05"
    );
}

/// Example 13: unequal ball tips r_1 < r_2; with r_1 on the base the grasp is
/// borderline iff h ≤ r_1 and the manipulability is 1/r_1 (the apex has k = ∞).
#[test]
fn example13_cone_matching_and_manipulability() {
    let (r1, r2) = (0.02, 0.035);
    let small_base = |h: f64| analyze(&cone(h, 0.015, r1, r2, 2.0, 0.001)).unwrap();
    let large_base = |h: f64| analyze(&cone(h, 0.015, r2, r1, 2.0, 0.001)).unwrap();
    assert_eq!(small_base(0.9 * r1).stability, Stability::Borderline);
    assert_eq!(small_base(1.1 * r1).stability, Stability::Unstable);
    assert_eq!(large_base(1.1 * r1).stability, Stability::Borderline);
    assert!((small_base(0.01).manipulability - 1.0 / r1).abs() < 1e-9 / r1);
    assert!((large_base(0.01).manipulability - 1.0 / r2).abs() < 1e-9 / r2);
    // For a tall cone both are unstable and r_2 on the base is the less unstable.
    assert!(large_base(0.1).measure < small_base(0.1).measure);
}

/// Example 11: cube of side d, tips k_0 I: on the boundary k_0 = 2/d the grasp is
/// borderline (λ_6 = λ_8 = 0 exactly), a percent more curvature makes it unstable.
#[test]
fn example11_cube_on_the_boundary_is_borderline() {
    let d = 0.05;
    let on = analyze(&cube(d, d / 2.0, 3.0, 0.001, 0.2)).unwrap();
    assert_eq!(on.stability, Stability::Borderline);
    assert_eq!(on.measure, 0.0);
    assert_eq!(on.reduced, Stability::Borderline);
    assert!(
        on.eigenvalues
            .iter()
            .filter(|z| z.re == 0.0 && z.im == 0.0)
            .count()
            >= 6
    );
    let off = analyze(&cube(d, d / 2.02, 3.0, 0.001, 0.2)).unwrap();
    assert_eq!(off.stability, Stability::Unstable);
    assert!(off.measure > 0.0);
}

// ---- The system matrix against the paper's eq. 13–21 ----

/// For antipodal grasps the rigid-body A equals eq. 13 assembled from eq. 14, also
/// with a tilted inertia and tangential forces; tol 1e-12 relative.
#[test]
fn a_equals_eq13_for_antipodal_grasps() {
    let mut g = ellipsoid(0.03, 0.04, 0.05, 4.0, 0.003, 0.1);
    let q = Rotation3::from_euler_angles(0.3, -0.2, 0.5).into_inner();
    g.inertia = q * g.inertia * q.transpose();
    g.contacts[0].force = Vector3::new(0.2, -0.1, 4.0);
    g.contacts[1].force = Vector3::new(-0.3, 0.05, 3.0);
    g.contacts[1].k_finger = Matrix2::new(10.0, 2.0, 2.0, 5.0);
    g.center_of_mass = Point3::new(0.002, 0.001, -0.003);
    let a = system_matrix(&g).unwrap();
    let p = paper_eq13(&g);
    assert!(
        (a - p).amax() <= 1e-12 * p.amax(),
        "A − eq.13 = {}",
        (a - p).amax()
    );
}

/// Example 7 (a, b, c) = (30, 40, 50) mm, F_n = 4 N, κ_f = 3 mm·s, m = 0.1 kg: the
/// blocks of A are eq. 16–21 with k_1a = k_2a = a/b², k_1b = k_2b = a/c², r = a;
/// tol 1e-12 relative.
#[test]
fn a_blocks_match_eq16_to_eq21() {
    let (a, b, c, f_n, kappa, m) = (0.03, 0.04, 0.05, 4.0, 0.003, 0.1);
    let g = ellipsoid(a, b, c, f_n, kappa, m);
    let am = system_matrix(&g).unwrap();
    let (m_a, m_b) = (m * (a * a + c * c) / 5.0, m * (a * a + b * b) / 5.0);
    let (k_a, k_b) = (a / (b * b), a / (c * c));
    let a1 = diag(f_n / m_a * (a - 1.0 / k_b), f_n / m_b * (a - 1.0 / k_a)); // eq. 16, 17
    let a3 = diag(-f_n / m_a * kappa, -f_n / m_b * kappa); // eq. 20
    let flip = diag(1.0, -1.0);
    let close = |x: Matrix2<f64>, y: Matrix2<f64>| (x - y).amax() <= 1e-12 * y.amax().max(1.0);
    let blk = |i: usize, k: usize| am.fixed_view::<2, 2>(i, k).into_owned();
    assert!(close(blk(4, 0), a1), "A_1");
    assert!(close(blk(6, 2), a1), "A_2");
    assert!(close(blk(6, 0), flip * a1), "R_22ᵀ A_1, eq. 18");
    assert!(close(blk(4, 2), flip * a1), "R_22 A_2, eq. 19");
    assert!(close(blk(4, 4), a3) && close(blk(6, 6), a3), "A_3 = A_4");
    assert!(
        close(blk(6, 4), flip * a3) && close(blk(4, 6), flip * a3),
        "eq. 21"
    );
}

/// The eigenvalues: λ_1…λ_4 = 0 exactly (eq. 22) and the others equal the corrected
/// closed form λ = (F_n/m)(−κ ± √(κ² + m B/F_n)); tol 1e-10 relative. The scan's
/// eq. 24 (F_n/2m)(−κ + √(κ² + B)) is dimensionally inconsistent and differs.
#[test]
fn eigenvalues_match_corrected_closed_form() {
    let (a, b, c, f_n, kappa, m) = (0.03, 0.025, 0.05, 4.0, 0.003, 0.1);
    let g = ellipsoid(a, b, c, f_n, kappa, m);
    let rep = analyze(&g).unwrap();
    assert_eq!(rep.structural_zeros, 4);
    assert!(rep.eigenvalues[..4]
        .iter()
        .all(|z| z.re == 0.0 && z.im == 0.0));
    let (m_a, m_b) = (m * (a * a + c * c) / 5.0, m * (a * a + b * b) / 5.0);
    let d = 2.0 * a;
    let b_x = d - 2.0 * c * c / a; // rotation about C_1's x: curvature a/c²
    let b_y = d - 2.0 * b * b / a; // rotation about C_1's y: curvature a/b²
    let mut expected: Vec<_> = closed_form_mode(f_n, m_a, kappa, b_x).to_vec();
    expected.extend(closed_form_mode(f_n, m_b, kappa, b_y));
    let expected = sorted(expected);
    let got = sorted(rep.eigenvalues[4..].to_vec());
    for (x, y) in got.iter().zip(&expected) {
        assert!((x - y).norm() <= 1e-10 * y.norm().max(1.0), "{x} vs {y}");
    }
    assert_eq!(rep.stability, Stability::Unstable);
    assert!((rep.measure - expected[0].re).abs() <= 1e-10 * expected[0].re);
    // The scan's eq. 26 for the unstable mode (b < a): not the eigenvalue of A.
    let printed = f_n / (2.0 * m_b) * (-kappa + (kappa * kappa + b_y).sqrt());
    assert!(
        (printed - rep.measure).abs() > 0.5 * rep.measure,
        "printed {printed}"
    );
    // Also the full A's eigenvalues (Schur, no deflation) agree away from zero.
    let full = schur_eigenvalues(DMatrix::from_fn(8, 8, |i, k| {
        system_matrix(&g).unwrap()[(i, k)]
    }))
    .unwrap();
    for y in &expected {
        let nearest = full
            .iter()
            .map(|z| (z - y).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-8 * y.norm(), "{y} not in eig(A)");
    }
}

// ---- Exact handling of the structural zero modes ----

/// A borderline grasp reports Borderline with measure exactly 0, while a plain
/// eigen-solve of the 8×8 A puts the defective zero pairs at √ε-noise.
#[test]
fn structural_zero_modes_are_exact() {
    let g = ellipsoid(0.03, 0.04, 0.05, 4.0, 0.003, 0.1);
    let rep = analyze(&g).unwrap();
    assert_eq!(rep.stability, Stability::Borderline);
    assert_eq!(rep.measure, 0.0);
    assert_eq!(rep.reduced, Stability::Stable);
    assert!(rep.reduced_measure < 0.0);
    let a = system_matrix(&g).unwrap();
    let naive = schur_eigenvalues(DMatrix::from_fn(8, 8, |i, k| a[(i, k)])).unwrap();
    let near_zero: Vec<_> = naive.iter().filter(|z| z.norm() < 1e-4).collect();
    assert_eq!(near_zero.len(), 4, "{naive:?}");
    // With no damping the oscillating modes sit exactly on the imaginary axis.
    let undamped = analyze(&ellipsoid(0.03, 0.04, 0.05, 4.0, 0.0, 0.1)).unwrap();
    assert_eq!(undamped.stability, Stability::Borderline);
    assert_eq!(undamped.reduced, Stability::Borderline);
    assert!(undamped.eigenvalues.iter().all(|z| z.re == 0.0));
    assert!(undamped.eigenvalues[4..].iter().all(|z| z.im != 0.0));
}

/// A non-antipodal grasp has one structural pair (2 zeros); its other six
/// eigenvalues are those of the full A (tol 1e-8 relative), and eq. 13's R_22
/// remote term is then only an approximation of the rigid-body A.
#[test]
fn non_antipodal_grasp_has_two_structural_zeros() {
    let g = skew_grasp(0.002);
    let rep = analyze(&g).unwrap();
    assert_eq!(rep.structural_zeros, 2);
    assert_eq!(rep.method, EigenMethod::Circulatory);
    let a = system_matrix(&g).unwrap();
    let full = schur_eigenvalues(DMatrix::from_fn(8, 8, |i, k| a[(i, k)])).unwrap();
    for y in &rep.eigenvalues[2..] {
        let nearest = full
            .iter()
            .map(|z| (z - y).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1e-8 * y.norm().max(1.0),
            "{y} not in eig(A): {full:?}"
        );
    }
    let p = paper_eq13(&g);
    assert!(
        (a - p).amax() > 1e-3 * a.amax(),
        "eq. 13 differs off the antipodal class"
    );
}

// ---- Spheres (Montana §5: d vs k_1⁻¹ + k_2⁻¹) ----

/// Sphere of radius ρ = 30 mm at antipodal points. Flat tips: k⁻¹ sums to 2ρ = d,
/// exactly on the boundary (neutral rolling) → Borderline, measure 0, with or
/// without damping. Round convex tips (R = 20 mm): k⁻¹ = ρR/(ρ+R) < ρ → Unstable
/// with the closed-form rate. Concave tips (R = 60 mm): Borderline, reduced Stable.
#[test]
fn sphere_with_flat_round_and_concave_tips() {
    let rho = 0.03;
    for kappa in [0.0, 0.002] {
        let flat = analyze(&sphere(rho, 0.0, 3.0, kappa)).unwrap();
        assert_eq!(flat.stability, Stability::Borderline, "κ = {kappa}");
        assert_eq!(flat.measure, 0.0);
        assert_eq!(flat.reduced, Stability::Borderline);
        assert_eq!(flat.reduced_measure, 0.0);
        assert!((flat.manipulability - 1.0 / rho).abs() < 1e-9);
    }
    let r_tip = 0.02;
    let round = analyze(&sphere(rho, 1.0 / r_tip, 3.0, 0.002)).unwrap();
    assert_eq!(round.stability, Stability::Unstable);
    let m = 0.4 * 0.1 * rho * rho;
    let b = 2.0 * rho - 2.0 * rho * r_tip / (rho + r_tip);
    let expected = closed_form_mode(3.0, m, 0.002, b)[0].re;
    assert!(
        (round.measure - expected).abs() <= 1e-10 * expected,
        "{} vs {expected}",
        round.measure
    );
    assert!((round.manipulability - (1.0 / rho + 1.0 / r_tip)).abs() < 1e-9);
    let concave = analyze(&sphere(rho, -1.0 / 0.06, 3.0, 0.002)).unwrap();
    assert_eq!(concave.stability, Stability::Borderline);
    assert_eq!(concave.reduced, Stability::Stable);
}

// ---- §5.3: effects of force, viscoelasticity and mass on an unstable grasp ----

/// Unstable ellipsoid (b = 0.8a): the measure grows with F_n (example 5), falls
/// with κ_f (example 4) and falls with the mass (example 6).
#[test]
fn unstable_measure_trends() {
    let measure = |f_n: f64, kappa: f64, m: f64| {
        analyze(&ellipsoid(0.03, 0.024, 0.05, f_n, kappa, m))
            .unwrap()
            .measure
    };
    let base = measure(4.0, 0.003, 0.1);
    assert!(base > 0.0);
    assert!(measure(8.0, 0.003, 0.1) > base);
    assert!(measure(4.0, 0.006, 0.1) < base);
    assert!(measure(4.0, 0.003, 0.2) < base);
    // Large κ_f: λ ≈ B/(2κ_f), inverse in κ_f (§5.3), here within 1 %.
    let b = 0.06 - 2.0 * 0.024 * 0.024 / 0.03;
    let big = measure(4.0, 1.0, 0.1);
    assert!(
        (big - b / 2.0).abs() < 0.01 * b / 2.0,
        "{big} vs {}",
        b / 2.0
    );
}

/// Example 14 / heuristic 6: a cylinder of radius r = 20 mm (K_o = diag(1/r, 0) in
/// the transverse and axial directions) grasped across a cross-section by tips with
/// principal curvatures 10 and 60 1/m. Crossing the axes (minor tip axis along the
/// object's major) gives K_r = 60 I: manipulability 60 instead of 10 and a smaller
/// instability than aligning them (K_r = diag(110, 10)).
#[test]
fn example14_cross_the_principal_axes() {
    let r = 0.02;
    let m = 0.1;
    let grasp = |k_f: Matrix2<f64>| {
        let k_o = diag(1.0 / r, 0.0);
        let c1 = MontanaContact::normal(
            frame(Vector3::new(r, 0.0, 0.0), -Vector3::x(), Vector3::y()),
            k_o,
            k_f,
            3.0,
            0.002,
        );
        let c2 = MontanaContact::normal(
            frame(Vector3::new(-r, 0.0, 0.0), Vector3::x(), Vector3::y()),
            k_o,
            k_f,
            3.0,
            0.002,
        );
        // Length L = √3 r: I_xx = I_yy = m (3r² + L²)/12 = I_zz = m r²/2.
        let inertia = Matrix3::identity() * (m * r * r / 2.0);
        MontanaGrasp {
            contacts: [c1, c2],
            center_of_mass: Point3::origin(),
            inertia,
        }
    };
    let crossed = analyze(&grasp(diag(10.0, 60.0))).unwrap();
    let aligned = analyze(&grasp(diag(60.0, 10.0))).unwrap();
    assert!((crossed.manipulability - 60.0).abs() < 1e-9);
    assert!((aligned.manipulability - 10.0).abs() < 1e-9);
    for k in crossed.principal_relative_curvatures[0] {
        assert!((k - 60.0).abs() < 1e-9);
    }
    assert!(crossed.measure < aligned.measure);
}

// ---- Frame conventions ----

/// The eigenvalues do not depend on the object frame nor on the choice of x axis
/// of a contact frame (K and the tangential force turned with it); tol 1e-9.
#[test]
fn eigenvalues_are_frame_invariant() {
    let g = skew_grasp(0.002);
    let rep = analyze(&g).unwrap();
    let q = UnitQuaternion::from_euler_angles(0.7, -0.4, 1.1);
    let mut moved = g.clone();
    for c in moved.contacts.iter_mut() {
        c.frame = Pose::from_parts(Translation3::identity(), q) * c.frame;
    }
    moved.center_of_mass = q * g.center_of_mass;
    let qm = q.to_rotation_matrix().into_inner();
    moved.inertia = qm * g.inertia * qm.transpose();
    let mut spun = g.clone();
    let alpha: f64 = 0.9;
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), alpha);
    let r2 = nalgebra::Rotation2::new(alpha).into_inner();
    let c = &mut spun.contacts[0];
    c.frame *= Pose::from_parts(Translation3::identity(), rz);
    c.k_object = r2.transpose() * c.k_object * r2;
    c.k_finger = r2.transpose() * c.k_finger * r2;
    let t = r2.transpose() * Vector2::new(c.force.x, c.force.y);
    c.force = Vector3::new(t.x, t.y, c.force.z);
    for other in [analyze(&moved).unwrap(), analyze(&spun).unwrap()] {
        for (x, y) in rep.eigenvalues.iter().zip(&other.eigenvalues) {
            assert!((x - y).norm() <= 1e-9 * x.norm().max(1.0), "{x} vs {y}");
        }
        assert!((rep.manipulability - other.manipulability).abs() < 1e-9);
    }
}

/// Eq. 27 contains no inertia: with the inertia turned about the grasp axis (so M
/// no longer shares the curvature axes and the damping is not modal) the boundary
/// of example 7 is still b = a within 1e-6, decided by the stiffness inertia.
#[test]
fn boundary_does_not_depend_on_inertia_axes() {
    let tilted = |b: f64| {
        let mut g = ellipsoid(0.03, b, 0.06, 5.0, 0.002, 0.1);
        let q = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.6).into_inner();
        g.inertia = q * Matrix3::from_diagonal(&Vector3::new(4e-5, 3e-5, 7e-5)) * q.transpose();
        g
    };
    let inside = analyze(&tilted(0.04)).unwrap();
    assert_eq!(inside.method, EigenMethod::Symmetric);
    assert_eq!(inside.stability, Stability::Borderline);
    assert_eq!(inside.measure, 0.0);
    assert_eq!(inside.reduced, Stability::Stable);
    let b_star = bisect(0.015, 0.06, |b| is_unstable(&tilted(b)));
    assert!((b_star - 0.03).abs() < 1e-6, "boundary b = {b_star}");
    // The Schur eigenvalues of the reduced system are those of the full A.
    let g = tilted(0.02);
    let rep = analyze(&g).unwrap();
    let a = system_matrix(&g).unwrap();
    let full = schur_eigenvalues(DMatrix::from_fn(8, 8, |i, k| a[(i, k)])).unwrap();
    for y in &rep.eigenvalues[4..] {
        let nearest = full
            .iter()
            .map(|z| (z - y).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-8 * y.norm().max(1.0), "{y} not in eig(A)");
    }
}

// ---- The linearisation against finite differences ----

/// The stiffness blocks S_i of eq. 14 (attractive eq. 5 + repulsive eq. 6) are the
/// derivative of the torque `τ_i(Θ) = (r_i + [Δs_i; 0]) × F_i(Θ)` of a finite
/// object rotation Θ: the contact moves by `Δs_i = K_r⁻¹ Jᵀ Δθ_i` (eq. 2) and the
/// force, fixed in the fingertip, turns by `exp(−[Θ]×)`. Central differences,
/// h = 1e-6 rad, on the general grasp (tangential forces, off-axis centre of mass);
/// tol 1e-6 relative. Spin about the normal is excluded, as in the paper (ω_z = 0).
#[test]
fn stiffness_matches_finite_differences_of_the_torque() {
    let g = skew_grasp(0.002);
    let model = Model::new(&g).unwrap();
    let h = 1e-6;
    for (i, c) in g.contacts.iter().enumerate() {
        let rot = montana_rot(&c.frame);
        let t = diag(1.0, -1.0);
        let comp = (t * (c.k_object + c.k_finger) * t).try_inverse().unwrap();
        let r0 = rot.transpose() * (c.frame.translation.vector - g.center_of_mass.coords);
        let f0 = Vector3::new(c.force.x, -c.force.y, -c.force.z);
        let torque = |theta: Vector3<f64>| {
            let local = rot.transpose() * theta;
            let ds = comp * j().transpose() * Vector2::new(local.x, local.y);
            let r = r0 + Vector3::new(ds.x, ds.y, 0.0);
            let turn = rot.transpose() * Rotation3::new(-theta).into_inner() * rot;
            let tau = r.cross(&(turn * f0));
            Vector2::new(tau.x, tau.y)
        };
        // Rolling only (ω_z = 0, assumption (2)): Θ along C_i's x and y axes.
        let mut fd = Matrix2::zeros();
        for k in 0..2 {
            let e = rot.column(k) * h;
            fd.set_column(k, &((torque(e) - torque(-e)) / (2.0 * h)));
        }
        let lin = model.s.fixed_view::<2, 2>(2 * i, 2 * i).into_owned();
        assert!(
            (fd - lin).amax() <= 1e-6 * lin.amax(),
            "contact {}: {fd} vs {lin}",
            i + 1
        );
    }
}

/// Wiring from dexl contacts: the cube of example 8 built from `Contact::new`
/// (tangent axes chosen by `frame_from_normal`) gives the same eigenvalues as the
/// hand-built frames, tol 1e-9 relative, since K_o = 0 and K_f = I/R are isotropic.
#[test]
fn from_dexl_contacts() {
    use crate::contact::ContactModel;
    let (l, r) = (0.05, 0.02);
    let k_f = diag(1.0 / r, 1.0 / r);
    let mk = |x: f64, n: Vector3<f64>| {
        let c = Contact::new("f", Vector3::new(x, 0.0, 0.0), n, ContactModel::PF, 0.5);
        MontanaContact::from_contact(
            &c,
            Matrix2::zeros(),
            k_f,
            Vector3::new(0.0, 0.0, 3.0),
            0.001,
        )
    };
    let g = MontanaGrasp {
        contacts: [mk(0.5 * l, -Vector3::x()), mk(-0.5 * l, Vector3::x())],
        center_of_mass: Point3::origin(),
        inertia: Matrix3::identity() * (0.2 * l * l / 6.0),
    };
    let got = analyze(&g).unwrap();
    let want = analyze(&cube(l, r, 3.0, 0.001, 0.2)).unwrap();
    assert_eq!(got.stability, Stability::Unstable);
    for (x, y) in got.eigenvalues.iter().zip(&want.eigenvalues) {
        assert!((x - y).norm() <= 1e-9 * y.norm().max(1.0), "{x} vs {y}");
    }
}

// ---- Degenerate input: coded errors ----

#[test]
fn degenerate_input_is_reported() {
    // A flat pad on a flat face: K_f + K_o = 0 is singular.
    let g = cube(0.05, 0.02, 3.0, 0.001, 0.2);
    let mut flat = g.clone();
    flat.contacts[1].k_finger = Matrix2::zeros();
    let e = analyze(&flat).unwrap_err();
    assert!(
        matches!(e, MontanaError::RelativeCurvature { contact: 2, .. }),
        "{e}"
    );
    assert_eq!(e.code(), RunCode::GraspMontanaRelativeCurvature);
    // A concave tip tighter than the object: K_r indefinite.
    let mut tight = sphere(0.03, -1.0 / 0.02, 3.0, 0.0);
    tight.contacts[0].k_finger = diag(-1.0 / 0.02, 10.0);
    assert!(matches!(
        analyze(&tight),
        Err(MontanaError::RelativeCurvature { contact: 1, .. })
    ));
    let mut pull = g.clone();
    pull.contacts[0].force.z = -1.0;
    assert_eq!(
        analyze(&pull),
        Err(MontanaError::NotPushing {
            contact: 1,
            normal_force: -1.0
        })
    );
    let mut neg = g.clone();
    neg.contacts[1].rolling_resistance = -0.1;
    assert!(matches!(
        analyze(&neg),
        Err(MontanaError::RollingResistance { contact: 2, .. })
    ));
    let mut bad_m = g.clone();
    bad_m.inertia[(2, 2)] = -1.0;
    assert!(matches!(analyze(&bad_m), Err(MontanaError::Inertia { .. })));
    let mut nan = g.clone();
    nan.contacts[0].k_object[(0, 1)] = f64::NAN;
    assert!(matches!(
        analyze(&nan),
        Err(MontanaError::NonFinite {
            contact: Some(1),
            ..
        })
    ));
    let mut asym = g.clone();
    asym.contacts[0].k_object = Matrix2::new(1.0, 0.5, 0.0, 1.0);
    assert!(matches!(
        analyze(&asym),
        Err(MontanaError::AsymmetricCurvature {
            contact: 1,
            surface: Surface::Object,
            ..
        })
    ));
    let mut same = g.clone();
    same.contacts[1].frame = frame(Vector3::new(0.025, 0.0, 0.0), Vector3::x(), Vector3::y());
    assert!(matches!(
        analyze(&same),
        Err(MontanaError::CoincidentContacts { .. })
    ));
    let mut inf = g;
    inf.contacts[0].k_object = diag(f64::INFINITY, 0.0);
    inf.contacts[0].k_finger = diag(f64::NEG_INFINITY, 0.0);
    assert!(matches!(
        analyze(&inf),
        Err(MontanaError::NonFinite {
            contact: Some(1),
            ..
        })
    ));
}
