//! Finger Jacobians (the Karlsruhe paper §3.2: `(hv_f, hω_f)ᵀ = hJ_f θ̇`; Murray 1989 App. A.1
//! hand Jacobian J_h): the spatial and body Jacobians of the fingertip frame
//! (6×n, rows `[v; ω]`, Murray–Li–Sastry conventions) and the point Jacobian
//! (3×n) of any point fixed in the last link, used for τ = Jᵀ f and for IK of a
//! contact point.
//!
//! Spatial column i: revolute `[−ω_i × p_i; ω_i]` (ω_i axis, p_i a point on it,
//! both in the hand frame), prismatic `[a_i; 0]`. Body: `J_b = Ad(g_hf⁻¹) J_s`.

use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX, Vector3};

use super::kinematics::{forward_kinematics, FingerKinematics};
use super::model::{FingerModel, HandError, HandModel, JointKind};
use crate::math::{Twist, Wrench};

/// Spatial Jacobian from a computed chain: column i is the unit twist of joint i
/// in the hand frame (linear part = velocity of the point at the hand origin).
pub fn spatial_jacobian_of(finger: &FingerModel, k: &FingerKinematics) -> Matrix6xX<f64> {
    let mut j = Matrix6xX::zeros(finger.dof());
    for (i, joint) in finger.joints.iter().enumerate() {
        let (a, p) = (k.axes[i], k.origins[i]);
        let col = match joint.kind {
            JointKind::Revolute => Twist::new(-a.cross(&p), a),
            JointKind::Prismatic => Twist::new(a, Vector3::zeros()),
        };
        j.set_column(i, &col.to_vector());
    }
    j
}

/// Spatial Jacobian `J_s(q)` of `finger` (6×n, hand frame).
pub fn spatial_jacobian(
    finger: &FingerModel,
    q: &DVector<f64>,
) -> Result<Matrix6xX<f64>, HandError> {
    let k = forward_kinematics(finger, q)?;
    Ok(spatial_jacobian_of(finger, &k))
}

/// Body Jacobian from a computed chain: tip twist in tip-frame coordinates.
pub fn body_jacobian_of(finger: &FingerModel, k: &FingerKinematics) -> Matrix6xX<f64> {
    let js = spatial_jacobian_of(finger, k);
    let inv = k.tip.inverse();
    let mut jb = Matrix6xX::zeros(finger.dof());
    for i in 0..finger.dof() {
        let col = Twist::from_vector(&js.fixed_view::<6, 1>(0, i).into_owned()).transform(&inv);
        jb.set_column(i, &col.to_vector());
    }
    jb
}

/// Body Jacobian `J_b(q)` of the fingertip frame (6×n, tip frame).
pub fn body_jacobian(finger: &FingerModel, q: &DVector<f64>) -> Result<Matrix6xX<f64>, HandError> {
    let k = forward_kinematics(finger, q)?;
    Ok(body_jacobian_of(finger, &k))
}

/// Point Jacobian from a computed chain: `ẋ = J θ̇` for the point with tip-frame
/// coordinates `p_tip`, velocity in hand coordinates.
pub fn point_jacobian_of(
    finger: &FingerModel,
    k: &FingerKinematics,
    p_tip: &Vector3<f64>,
) -> Matrix3xX<f64> {
    let x = k.tip_point(p_tip).coords;
    let mut j = Matrix3xX::zeros(finger.dof());
    for (i, joint) in finger.joints.iter().enumerate() {
        let a = k.axes[i];
        let col = match joint.kind {
            JointKind::Revolute => a.cross(&(x - k.origins[i])),
            JointKind::Prismatic => a,
        };
        j.set_column(i, &col);
    }
    j
}

/// Point Jacobian (3×n) of the point `p_tip` (tip-frame coordinates, fixed in
/// the last link) of `finger` at `q`; `Vector3::zeros()` is the tip centre.
pub fn point_jacobian(
    finger: &FingerModel,
    q: &DVector<f64>,
    p_tip: &Vector3<f64>,
) -> Result<Matrix3xX<f64>, HandError> {
    let k = forward_kinematics(finger, q)?;
    Ok(point_jacobian_of(finger, &k, p_tip))
}

/// Joint torques `τ = Jᵀ f`: the torques the joints must exert so that the finger applies `force` (hand frame, N) at the point `p_tip`
/// of its last link (τ in N·m or N per joint).
pub fn point_force_torques(
    finger: &FingerModel,
    q: &DVector<f64>,
    p_tip: &Vector3<f64>,
    force: &Vector3<f64>,
) -> Result<DVector<f64>, HandError> {
    Ok(point_jacobian(finger, q, p_tip)?.transpose() * force)
}

/// Joint torques `τ = J_sᵀ w` for a wrench `w` the fingertip applies, given in the
/// hand frame with its moment about the hand origin.
pub fn wrench_torques(
    finger: &FingerModel,
    q: &DVector<f64>,
    wrench: &Wrench,
) -> Result<DVector<f64>, HandError> {
    Ok(spatial_jacobian(finger, q)?.transpose() * wrench.to_vector())
}

/// The hand Jacobian J_h (Murray 1989 eq. 2.18, the Karlsruhe paper §4.3): block diagonal,
/// rows `3i..3i+3` the point Jacobian of `points[i]` (tip-frame coordinates) of
/// finger i, columns the joints of all fingers in order (3·fingers × nq). With
/// `f` the stacked contact forces the fingers apply (hand frame), `τ = J_hᵀ f`.
pub fn hand_point_jacobian(
    model: &HandModel,
    q: &[DVector<f64>],
    points: &[Vector3<f64>],
) -> Result<DMatrix<f64>, HandError> {
    let nf = model.fingers().len();
    for (len, what) in [(q.len(), "joint vectors"), (points.len(), "contact points")] {
        if len != nf {
            return Err(HandError::FingerCount {
                hand: model.name.clone(),
                what,
                expected: nf,
                found: len,
            });
        }
    }
    let mut j = DMatrix::zeros(3 * nf, model.nq());
    let mut col = 0;
    for (i, f) in model.fingers().iter().enumerate() {
        let jp = point_jacobian(f, &q[i], &points[i])?;
        j.view_mut((3 * i, col), (3, f.dof())).copy_from(&jp);
        col += f.dof();
    }
    Ok(j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::kinematics::tip_pose;
    use crate::hand::testutil::{random_q, Rng};
    use nalgebra::{Matrix3, Vector6};

    /// `[v; ω]` of the spatial velocity `ġ g⁻¹` by central differences of FK.
    fn fd_spatial_column(f: &FingerModel, q: &DVector<f64>, i: usize, h: f64) -> Vector6<f64> {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[i] += h;
        qm[i] -= h;
        let (gp, gm) = (tip_pose(f, &qp).unwrap(), tip_pose(f, &qm).unwrap());
        let g = tip_pose(f, q).unwrap();
        let rdot = (gp.rotation.to_rotation_matrix().matrix()
            - gm.rotation.to_rotation_matrix().matrix())
            / (2.0 * h);
        let pdot = (gp.translation.vector - gm.translation.vector) / (2.0 * h);
        let r = g.rotation.to_rotation_matrix().into_inner();
        let w_hat: Matrix3<f64> = rdot * r.transpose();
        let w = Vector3::new(w_hat[(2, 1)], w_hat[(0, 2)], w_hat[(1, 0)]);
        // v_s = ṗ − ω × p (velocity of the point at the hand origin).
        let v = pdot - w.cross(&g.translation.vector);
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    fn rel_err(a: &Vector6<f64>, b: &Vector6<f64>) -> f64 {
        (a - b).norm() / b.norm().max(1e-3)
    }

    #[test]
    fn jacobians_of_every_preset_match_finite_differences() {
        // Central differences, h = 1e-6; relative error ≤ 1e-6 for the spatial,
        // body and point Jacobians (point at (3, −2, 5) mm in the tip frame),
        // 50 random configurations per finger.
        let h = 1e-6;
        let p = Vector3::new(0.003, -0.002, 0.005);
        let mut rng = Rng::new(11);
        for hand in [
            HandModel::karlsruhe(),
            HandModel::styx(),
            HandModel::barkat(),
        ] {
            for f in hand.fingers() {
                for _ in 0..50 {
                    let q = random_q(f, &mut rng);
                    let js = spatial_jacobian(f, &q).unwrap();
                    let jb = body_jacobian(f, &q).unwrap();
                    let jp = point_jacobian(f, &q, &p).unwrap();
                    let g = tip_pose(f, &q).unwrap();
                    for i in 0..f.dof() {
                        let fd = fd_spatial_column(f, &q, i, h);
                        let col: Vector6<f64> = js.column(i).into_owned();
                        let e = rel_err(&col, &fd);
                        assert!(e <= 1e-6, "{} {} J_s col {i}: {e}", hand.name, f.name);
                        let fd_b = Twist::from_vector(&fd).transform(&g.inverse()).to_vector();
                        let colb: Vector6<f64> = jb.column(i).into_owned();
                        let e = rel_err(&colb, &fd_b);
                        assert!(e <= 1e-6, "{} {} J_b col {i}: {e}", hand.name, f.name);
                        let mut qp = q.clone();
                        let mut qm = q.clone();
                        qp[i] += h;
                        qm[i] -= h;
                        let xp = (tip_pose(f, &qp).unwrap() * nalgebra::Point3::from(p)).coords;
                        let xm = (tip_pose(f, &qm).unwrap() * nalgebra::Point3::from(p)).coords;
                        let fdp = (xp - xm) / (2.0 * h);
                        let e = (jp.column(i) - fdp).norm() / fdp.norm().max(1e-3);
                        assert!(e <= 1e-6, "{} {} J_p col {i}: {e}", hand.name, f.name);
                    }
                }
            }
        }
    }

    #[test]
    fn styx_point_jacobian_equals_seed001_a1() {
        // Murray 1989 App. A.1: J = [[l1 c1 + l2 c12, l2 c12], [−l1 s1 − l2 s12, −l2 s12]]
        // for the fingertip centre (x, y rows); tolerance 1e-12.
        let hand = HandModel::styx();
        let mut rng = Rng::new(5);
        for (f, [l1, l2]) in hand
            .fingers()
            .iter()
            .zip(crate::hand::presets::STYX_LINKS_M)
        {
            for _ in 0..100 {
                let q = random_q(f, &mut rng);
                let j = point_jacobian(f, &q, &Vector3::zeros()).unwrap();
                let (s1, c1) = q[0].sin_cos();
                let (s12, c12) = (q[0] + q[1]).sin_cos();
                let e = [
                    [l1 * c1 + l2 * c12, l2 * c12],
                    [-l1 * s1 - l2 * s12, -l2 * s12],
                    [0.0, 0.0],
                ];
                for (r, row) in e.iter().enumerate() {
                    for (c, v) in row.iter().enumerate() {
                        assert!((j[(r, c)] - v).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn styx_jacobian_determinant_and_inverse_equal_seed001_a1() {
        // Murray 1989 App. A.1: det(J_l) = −y_l l12 s112 + (x_l + b/2) l12 c112 and
        // J_l⁻¹ = [[−l12 s112, −l12 c112], [x_l + b/2, y_l]] / det(J_l). For the
        // right finger the scan prints det(J_r) with (x_r + b/2); its own J_r⁻¹
        // and the derivation give (x_r − b/2), which is asserted here (see
        // docs/math/hand.md). Tolerance 1e-12 relative.
        let hand = HandModel::styx();
        let b = crate::hand::presets::STYX_BASELINE_M;
        let mut rng = Rng::new(6);
        for (f, side) in hand.fingers().iter().zip([1.0, -1.0]) {
            let l2 = f.tip.offset.translation.vector.y;
            for _ in 0..100 {
                let q = random_q(f, &mut rng);
                let jp = point_jacobian(f, &q, &Vector3::zeros()).unwrap();
                let j = nalgebra::Matrix2::new(jp[(0, 0)], jp[(0, 1)], jp[(1, 0)], jp[(1, 1)]);
                let c = tip_pose(f, &q).unwrap().translation.vector;
                let (s12, c12) = (q[0] + q[1]).sin_cos();
                let xb = c.x + side * b / 2.0;
                let det = -c.y * l2 * s12 + xb * l2 * c12;
                if det.abs() < 1e-6 {
                    continue;
                }
                assert!((j.determinant() - det).abs() <= 1e-12 * det.abs().max(1e-3));
                let inv = nalgebra::Matrix2::new(-l2 * s12, -l2 * c12, xb, c.y) / det;
                let e = (j.try_inverse().unwrap() - inv).abs().max();
                assert!(e <= 1e-9 * inv.abs().max(), "{e}");
            }
        }
    }

    #[test]
    fn barkat_table2_securing_efforts_from_jt_f() {
        // Barkat & Lallemand 1994 Table 2 (symmetric grasp): normal forces 3.178 N at
        // A1 = (−55.88, 0, 0), A2 = (−31.88, 13.86, 0), A3 = (−31.88, −13.86, 0) mm
        // along the inward normals (1, 0, 0), (−0.5, −0.866, 0), (−0.5, 0.866, 0),
        // tangential 2.667 N along +z (carrying the 8 N weight). Expected S1 =
        // 3.1779 N, S2 = −S3 = 0.081211 N·m. S1 and the z forces are geometry-free
        // (tolerance 5e-4 N, the printed precision of 3.178); S2 is the value b was reconstructed from, so this checks
        // the chain against that reconstruction (tolerance 1e-5 N·m).
        let hand = HandModel::barkat();
        let c = 3f64.sqrt() / 2.0;
        let targets = [
            (-0.05588, 0.0, Vector3::new(1.0, 0.0, 0.0)),
            (-0.03188, 0.01386, Vector3::new(-0.5, -c, 0.0)),
            (-0.03188, -0.01386, Vector3::new(-0.5, c, 0.0)),
        ];
        let mut s = Vec::new();
        for (f, (x, y, n)) in hand.fingers().iter().zip(targets) {
            let q = match f.joints[0].kind {
                JointKind::Prismatic => DVector::from_element(1, x),
                JointKind::Revolute => {
                    let yb = f.base.translation.vector.y;
                    DVector::from_element(
                        1,
                        (y - yb).atan2(x).rem_euclid(2.0 * std::f64::consts::PI),
                    )
                }
            };
            let a = tip_pose(f, &q).unwrap().translation.vector;
            assert!(
                (a - Vector3::new(x, y, 0.0)).norm() < 1e-9,
                "{}: {a:?}",
                f.name
            );
            let force = n * 3.178 + Vector3::z() * 2.667;
            s.push(point_force_torques(f, &q, &Vector3::zeros(), &force).unwrap()[0]);
        }
        assert!((s[0] - 3.1779).abs() < 5e-4, "S1 = {}", s[0]);
        assert!((s[1] - 0.081211).abs() < 1e-5, "S2 = {}", s[1]);
        assert!((s[2] + 0.081211).abs() < 1e-5, "S3 = {}", s[2]);
    }

    #[test]
    fn hand_jacobian_is_block_diagonal_of_finger_point_jacobians() {
        // Styx: J_h (4×4 in the plane, here 6×4 with the z rows) equals App. A.1's
        // block-diagonal J_h; checked block by block against point_jacobian (exact).
        let hand = HandModel::styx();
        let q = vec![
            DVector::from_vec(vec![0.3, -0.8]),
            DVector::from_vec(vec![-0.2, 0.9]),
        ];
        let pts = [Vector3::zeros(), Vector3::zeros()];
        let jh = hand_point_jacobian(&hand, &q, &pts).unwrap();
        assert_eq!(jh.shape(), (6, 4));
        for (i, f) in hand.fingers().iter().enumerate() {
            let jp = point_jacobian(f, &q[i], &pts[i]).unwrap();
            for r in 0..3 {
                for c in 0..4 {
                    let expected = if c / 2 == i { jp[(r, c % 2)] } else { 0.0 };
                    assert_eq!(jh[(3 * i + r, c)], expected);
                }
            }
        }
        assert!(hand_point_jacobian(&hand, &q[..1], &pts).is_err());
    }

    #[test]
    fn wrench_torques_equal_point_force_torques_for_a_pure_force() {
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[1];
        let q = DVector::from_vec(vec![0.2, 0.5, -0.7]);
        let p = Vector3::new(0.01, 0.0, 0.0);
        let force = Vector3::new(1.0, -2.0, 0.5);
        let x = (tip_pose(f, &q).unwrap() * nalgebra::Point3::from(p)).coords;
        let t1 = point_force_torques(f, &q, &p, &force).unwrap();
        let t2 = wrench_torques(f, &q, &Wrench::force_at(force, &x)).unwrap();
        assert!((t1 - t2).norm() < 1e-14);
    }
}
