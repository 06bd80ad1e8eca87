//! Rigid-body dynamics of one finger on a fixed hand: the recursive Newton–Euler
//! algorithm (RNEA, inverse dynamics `τ = M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ)`) and the
//! composite rigid body algorithm (CRBA, mass matrix `M(θ)`), for the dynamic
//! backends. Generalises Murray 1989 App. A.2 (Styx's Lagrangian `M`, `C`), which the
//! tests reproduce.
//!
//! Formulation: all vectors in the hand frame; link i has mass m_i, centre of
//! mass c_i and inertia I_i (about c_i) from [`LinkInertia`](super::LinkInertia),
//! plus a rotor inertia (armature) on the diagonal of M. Gravity `g` is a vector
//! in the hand frame (m/s²), entered as a base acceleration −g.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::kinematics::chain;
use super::model::{FingerModel, HandError, JointKind};

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.80665;

struct Bodies {
    axes: Vec<Vector3<f64>>,
    origins: Vec<Vector3<f64>>,
    coms: Vec<Vector3<f64>>,
    inertias: Vec<Matrix3<f64>>,
}

fn bodies(finger: &FingerModel, q: &DVector<f64>) -> Bodies {
    let k = chain(finger, q);
    let mut coms = Vec::with_capacity(finger.dof());
    let mut inertias = Vec::with_capacity(finger.dof());
    for (j, link) in finger.joints.iter().zip(&k.links) {
        coms.push((link * nalgebra::Point3::from(j.inertia.com)).coords);
        let r = link.rotation.to_rotation_matrix().into_inner();
        inertias.push(r * j.inertia.inertia * r.transpose());
    }
    // Link frame origins: on the joint axis for revolute joints; for prismatic
    // joints they move with q (the recursion accounts for that).
    Bodies {
        axes: k.axes,
        origins: k.links.iter().map(|l| l.translation.vector).collect(),
        coms,
        inertias,
    }
}

fn check(
    finger: &FingerModel,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    qdd: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<(), HandError> {
    finger.check_q(q, "joint positions")?;
    finger.check_q(qd, "joint velocities")?;
    finger.check_q(qdd, "joint accelerations")?;
    if !gravity.iter().all(|x| x.is_finite()) {
        return Err(HandError::NonFinite {
            finger: finger.name.clone(),
            what: "gravity",
        });
    }
    Ok(())
}

/// Inverse dynamics (RNEA): the joint torques (N·m, or N for prismatic joints)
/// that produce accelerations `qdd` at `q`, `qd` under `gravity` (hand frame,
/// m/s²; e.g. `(0, 0, −9.80665)` with z up). External contact forces are not
/// included: add `−Jᵀ f` for a force `f` the object exerts on the finger.
pub fn rnea(
    finger: &FingerModel,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    qdd: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<DVector<f64>, HandError> {
    check(finger, q, qd, qdd, gravity)?;
    let n = finger.dof();
    let b = bodies(finger, q);
    // Forward pass: angular velocity ω, angular acceleration ω̇, acceleration of
    // the link origin a_o, acceleration of the centre of mass a_c.
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    let mut a = -gravity;
    let mut o_prev = finger.base.translation.vector;
    let mut force = vec![Vector3::zeros(); n];
    let mut moment = vec![Vector3::zeros(); n];
    for (i, j) in finger.joints.iter().enumerate() {
        let (ax, o) = (b.axes[i], b.origins[i]);
        let d = o - o_prev;
        let a_o = a + wd.cross(&d) + w.cross(&w.cross(&d));
        let (w_i, wd_i, a_i) = match j.kind {
            JointKind::Revolute => (
                w + ax * qd[i],
                wd + ax * qdd[i] + w.cross(&(ax * qd[i])),
                a_o,
            ),
            JointKind::Prismatic => (w, wd, a_o + ax * qdd[i] + w.cross(&(ax * qd[i])) * 2.0),
        };
        w = w_i;
        wd = wd_i;
        a = a_i;
        o_prev = o;
        let r = b.coms[i] - o;
        let a_c = a + wd.cross(&r) + w.cross(&w.cross(&r));
        let m = j.inertia.mass;
        let ii = b.inertias[i];
        force[i] = a_c * m;
        // Newton–Euler: moment about the link origin.
        moment[i] = ii * wd + w.cross(&(ii * w)) + r.cross(&force[i]);
    }
    // Backward pass: accumulate the forces transmitted through each joint.
    let mut tau = DVector::zeros(n);
    let mut f_next = Vector3::zeros();
    let mut n_next = Vector3::zeros();
    let mut o_next = Vector3::zeros();
    for i in (0..n).rev() {
        let o = b.origins[i];
        let f = force[i] + f_next;
        let mo = moment[i] + n_next + (o_next - o).cross(&f_next);
        let j = &finger.joints[i];
        tau[i] = match j.kind {
            JointKind::Revolute => b.axes[i].dot(&mo),
            JointKind::Prismatic => b.axes[i].dot(&f),
        } + j.armature * qdd[i];
        f_next = f;
        n_next = mo;
        o_next = o;
    }
    Ok(tau)
}

/// Gravity torques `g(θ) = RNEA(θ, 0, 0)`.
pub fn gravity_torques(
    finger: &FingerModel,
    q: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<DVector<f64>, HandError> {
    let z = DVector::zeros(finger.dof());
    rnea(finger, q, &z, &z, gravity)
}

/// Coriolis, centrifugal and gravity torques `C(θ, θ̇) θ̇ + g(θ) = RNEA(θ, θ̇, 0)`.
pub fn nonlinear_effects(
    finger: &FingerModel,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<DVector<f64>, HandError> {
    rnea(finger, q, qd, &DVector::zeros(finger.dof()), gravity)
}

/// Potential energy `V = −Σ m_i g·c_i` (J) of the finger's links.
pub fn potential_energy(
    finger: &FingerModel,
    q: &DVector<f64>,
    gravity: &Vector3<f64>,
) -> Result<f64, HandError> {
    finger.check_q(q, "joint positions")?;
    let b = bodies(finger, q);
    Ok(finger
        .joints
        .iter()
        .zip(&b.coms)
        .map(|(j, c)| -j.inertia.mass * gravity.dot(c))
        .sum())
}

/// Mass matrix `M(θ)` by the composite rigid body algorithm: M_ij (j ≤ i) is the
/// effort at joint j needed to give the composite body of links i..n the unit
/// motion of joint i; armatures on the diagonal. Symmetric positive
/// (semi-)definite; definite when every joint moves some mass or has an armature.
pub fn crba(finger: &FingerModel, q: &DVector<f64>) -> Result<DMatrix<f64>, HandError> {
    finger.check_q(q, "joint positions")?;
    let n = finger.dof();
    let b = bodies(finger, q);
    let k = chain(finger, q);
    // Composite bodies, outermost first: mass, centre of mass, inertia about it.
    let mut comp_m = vec![0.0; n];
    let mut comp_c = vec![Vector3::zeros(); n];
    let mut comp_i = vec![Matrix3::zeros(); n];
    let (mut m, mut c, mut ii) = (0.0, Vector3::zeros(), Matrix3::zeros());
    for i in (0..n).rev() {
        let mi = finger.joints[i].inertia.mass;
        let mt = m + mi;
        let ct = if mt > 0.0 {
            (c * m + b.coms[i] * mi) / mt
        } else {
            b.coms[i]
        };
        let shift = |mass: f64, d: Vector3<f64>| {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
        };
        ii = ii + shift(m, c - ct) + b.inertias[i] + shift(mi, b.coms[i] - ct);
        m = mt;
        c = ct;
        comp_m[i] = m;
        comp_c[i] = c;
        comp_i[i] = ii;
    }
    let mut mm = DMatrix::zeros(n, n);
    for i in 0..n {
        let ai = b.axes[i];
        // Force and moment (about the composite centre) for a unit rate of joint i.
        let (f, n_c) = match finger.joints[i].kind {
            JointKind::Revolute => (
                ai.cross(&(comp_c[i] - k.origins[i])) * comp_m[i],
                comp_i[i] * ai,
            ),
            JointKind::Prismatic => (ai * comp_m[i], Vector3::zeros()),
        };
        for jj in 0..=i {
            let aj = b.axes[jj];
            let v = match finger.joints[jj].kind {
                JointKind::Revolute => aj.dot(&(n_c + (comp_c[i] - k.origins[jj]).cross(&f))),
                JointKind::Prismatic => aj.dot(&f),
            };
            mm[(i, jj)] = v;
            mm[(jj, i)] = v;
        }
        mm[(i, i)] += finger.joints[i].armature;
    }
    Ok(mm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::model::HandModel;
    use crate::hand::testutil::{random_q, Rng};

    fn random_vec(n: usize, s: f64, rng: &mut Rng) -> DVector<f64> {
        DVector::from_iterator(n, (0..n).map(|_| rng.range(-s, s)))
    }

    fn g_down() -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -STANDARD_GRAVITY)
    }

    #[test]
    fn crba_is_symmetric_positive_definite_and_matches_rnea() {
        // For every preset finger, 30 random (q, q̈): M symmetric to 1e-15 (exact
        // by construction), Cholesky succeeds, and M q̈ = RNEA(q, 0, q̈) −
        // RNEA(q, 0, 0) within 1e-12 (relative to |M q̈|).
        let mut rng = Rng::new(21);
        for hand in [
            HandModel::karlsruhe(),
            HandModel::styx(),
            HandModel::barkat(),
        ] {
            for f in hand.fingers() {
                for _ in 0..30 {
                    let q = random_q(f, &mut rng);
                    let qdd = random_vec(f.dof(), 5.0, &mut rng);
                    let m = crba(f, &q).unwrap();
                    assert!((&m - m.transpose()).abs().max() <= 1e-15);
                    assert!(m.clone().cholesky().is_some(), "{} not PD", f.name);
                    let z = DVector::zeros(f.dof());
                    let lhs = &m * &qdd;
                    let rhs = rnea(f, &q, &z, &qdd, &g_down()).unwrap()
                        - rnea(f, &q, &z, &z, &g_down()).unwrap();
                    let e = (&lhs - &rhs).norm() / lhs.norm().max(1e-12);
                    assert!(e <= 1e-12, "{} {}: {e}", hand.name, f.name);
                }
            }
        }
    }

    #[test]
    fn rnea_gravity_is_the_potential_energy_gradient() {
        // g(θ) = ∂V/∂θ, V = −Σ m g·c; central differences h = 1e-6, gravity
        // (0.3, −2, −9.8) m/s² (not aligned with any axis); tolerance 1e-7 N·m
        // absolute + 1e-6 relative.
        let grav = Vector3::new(0.3, -2.0, -9.8);
        let mut rng = Rng::new(22);
        let h = 1e-6;
        for hand in [
            HandModel::karlsruhe(),
            HandModel::styx(),
            HandModel::barkat(),
        ] {
            for f in hand.fingers() {
                for _ in 0..30 {
                    let q = random_q(f, &mut rng);
                    let g = gravity_torques(f, &q, &grav).unwrap();
                    for i in 0..f.dof() {
                        let mut qp = q.clone();
                        let mut qm = q.clone();
                        qp[i] += h;
                        qm[i] -= h;
                        let fd = (potential_energy(f, &qp, &grav).unwrap()
                            - potential_energy(f, &qm, &grav).unwrap())
                            / (2.0 * h);
                        assert!(
                            (g[i] - fd).abs() <= 1e-7 + 1e-6 * fd.abs(),
                            "{} {} joint {i}: {} vs {fd}",
                            hand.name,
                            f.name,
                            g[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rnea_velocity_terms_match_the_mass_matrix_derivative() {
        // Lagrange: C(θ, θ̇)θ̇ = Ṁ θ̇ − ½ ∂(θ̇ᵀ M θ̇)/∂θ, with Ṁ and ∂/∂θ by central
        // differences of CRBA (h = 1e-6). Tolerance 1e-7 relative + 1e-9 absolute.
        let mut rng = Rng::new(23);
        let h = 1e-6;
        let zero_g = Vector3::zeros();
        for hand in [
            HandModel::karlsruhe(),
            HandModel::styx(),
            HandModel::barkat(),
        ] {
            for f in hand.fingers() {
                for _ in 0..20 {
                    let n = f.dof();
                    let q = random_q(f, &mut rng);
                    let qd = random_vec(n, 2.0, &mut rng);
                    let c = nonlinear_effects(f, &q, &qd, &zero_g).unwrap();
                    let mdot = (crba(f, &(&q + &qd * h)).unwrap()
                        - crba(f, &(&q - &qd * h)).unwrap())
                        / (2.0 * h);
                    let mut expected = &mdot * &qd;
                    for i in 0..n {
                        let mut qp = q.clone();
                        let mut qm = q.clone();
                        qp[i] += h;
                        qm[i] -= h;
                        let kp = (qd.transpose() * crba(f, &qp).unwrap() * &qd)[0];
                        let km = (qd.transpose() * crba(f, &qm).unwrap() * &qd)[0];
                        expected[i] -= 0.5 * (kp - km) / (2.0 * h);
                    }
                    let e = (&c - &expected).norm();
                    assert!(
                        e <= 1e-9 + 1e-7 * expected.norm(),
                        "{} {}: {e}",
                        hand.name,
                        f.name
                    );
                }
            }
        }
    }

    #[test]
    fn styx_dynamics_equal_seed001_a2() {
        // Murray 1989 App. A.2 with the App. A.3 parameters (left finger: l1 = 15.24 cm,
        // l2 = 12.16 cm, m1 = 53 g, m2 = 20 g, motor M2 = 328 g, M_f = 3 g,
        // J1 = 18.0 g cm², J2 = 1.74 g cm²):
        // A1 = m1 (l1/2)² + M2 l1² + J1 + (m2 + M_f) l1², A2 = J2,
        // B1 = m2 (l2/2)² + M_f l2², B2 = 2 m2 l1 (l2/2) + 2 M_f l1 l2,
        // M = [[A1 + B1 + B2 c2, B1 + ½B2 c2], [B1 + ½B2 c2, A2 + B1]],
        // C θ̇ = [B2 s2 (−½θ̇2² − θ̇1θ̇2), ½ B2 s2 θ̇1²]; U = 0 (horizontal plane).
        // Tolerance 1e-12 (kg m², N m).
        let hand = HandModel::styx();
        let f = &hand.fingers()[0];
        let (l1, l2) = (0.1524, 0.1216);
        let (m1, m2, mm2, mf) = (0.053, 0.020, 0.328, 0.003);
        let (j1, j2) = (18.0e-7, 1.74e-7);
        let a1 = m1 * (l1 / 2.0f64).powi(2) + mm2 * l1 * l1 + j1 + (m2 + mf) * l1 * l1;
        let a2 = j2;
        let b1 = m2 * (l2 / 2.0f64).powi(2) + mf * l2 * l2;
        let b2 = 2.0 * m2 * l1 * (l2 / 2.0) + 2.0 * mf * l1 * l2;
        let mut rng = Rng::new(24);
        for _ in 0..50 {
            let q = random_q(f, &mut rng);
            let qd = random_vec(2, 3.0, &mut rng);
            let (s2, c2) = q[1].sin_cos();
            let m = crba(f, &q).unwrap();
            let e = [
                [a1 + b1 + b2 * c2, b1 + 0.5 * b2 * c2],
                [b1 + 0.5 * b2 * c2, a2 + b1],
            ];
            for r in 0..2 {
                for c in 0..2 {
                    assert!((m[(r, c)] - e[r][c]).abs() < 1e-12);
                }
            }
            // Vertical gravity (normal to the plane) does no work: U = 0.
            let c = nonlinear_effects(f, &q, &qd, &g_down()).unwrap();
            let ce = [
                b2 * s2 * (-0.5 * qd[1] * qd[1] - qd[0] * qd[1]),
                0.5 * b2 * s2 * qd[0] * qd[0],
            ];
            assert!((c[0] - ce[0]).abs() < 1e-12 && (c[1] - ce[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn kinetic_energy_from_crba_equals_sum_over_links() {
        // ½ θ̇ᵀ M θ̇ = Σ ½ (m |v_c|² + ωᵀ I ω) + ½ Σ armature θ̇²; link velocities
        // from finite differences of the link frames (h = 1e-7): tolerance 1e-6 relative.
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[1];
        let mut rng = Rng::new(25);
        let h = 1e-7;
        for _ in 0..10 {
            let q = random_q(f, &mut rng);
            let qd = random_vec(3, 2.0, &mut rng);
            let m = crba(f, &q).unwrap();
            let t_m = 0.5 * (qd.transpose() * &m * &qd)[0];
            let bp = bodies(f, &(&q + &qd * h));
            let bm = bodies(f, &(&q - &qd * h));
            let kp = chain(f, &(&q + &qd * h));
            let km = chain(f, &(&q - &qd * h));
            let b0 = bodies(f, &q);
            let mut t = 0.0;
            for i in 0..3 {
                let v = (bp.coms[i] - bm.coms[i]) / (2.0 * h);
                let rd = (kp.links[i].rotation.to_rotation_matrix().into_inner()
                    - km.links[i].rotation.to_rotation_matrix().into_inner())
                    / (2.0 * h);
                let r = chain(f, &q).links[i]
                    .rotation
                    .to_rotation_matrix()
                    .into_inner();
                let wh = rd * r.transpose();
                let w = Vector3::new(wh[(2, 1)], wh[(0, 2)], wh[(1, 0)]);
                t += 0.5 * f.joints[i].inertia.mass * v.norm_squared()
                    + 0.5 * w.dot(&(b0.inertias[i] * w));
            }
            assert!((t - t_m).abs() <= 1e-6 * t_m, "{t} vs {t_m}");
        }
    }
}
