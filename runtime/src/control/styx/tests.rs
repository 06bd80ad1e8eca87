//! Tests of the Styx model, plant and controllers against Murray 1989 (§2, §4,
//! App. A.1–A.3) and against the hand module.

use super::model::{grasp_map_offsets, hand_jacobian, pseudo_inverse};
use super::*;
use crate::hand::{crba, rnea, tip_pose, HandModel};
use nalgebra::{DVector, Matrix4, SVD};

fn fingers() -> [StyxFinger; 2] {
    [StyxFinger::seed001(0), StyxFinger::seed001(1)]
}

const QS: [[f64; 2]; 4] = [[-0.3, 1.7], [0.2, 1.2], [-0.6, 2.3], [0.5, -1.4]];

#[test]
fn closed_form_kinematics_equal_hand_module_and_finite_differences() {
    // App. A.1: x = l1 s1 + l2 s12 ∓ b/2, y = l1 c1 + l2 c12 against
    // HandModel::styx() FK (1e-12 m); J against central differences (h = 1e-6,
    // 1e-8 m/rad); J̇θ̇ against differences of J θ̇ along θ̇ (1e-6).
    let hand = HandModel::styx();
    for (i, f) in fingers().iter().enumerate() {
        for q in QS {
            let p = f.tip(q);
            let pose = tip_pose(&hand.fingers()[i], &DVector::from_row_slice(&q)).unwrap();
            let t = pose.translation.vector;
            assert!((p[0] - t.x).abs() < 1e-12 && (p[1] - t.y).abs() < 1e-12 && t.z.abs() < 1e-12);
            let j = f.jacobian(q);
            let h = 1e-6;
            for c in 0..2 {
                let (mut qp, mut qm) = (q, q);
                qp[c] += h;
                qm[c] -= h;
                let (a, b) = (f.tip(qp), f.tip(qm));
                for r in 0..2 {
                    assert!((j[r][c] - (a[r] - b[r]) / (2.0 * h)).abs() < 1e-8);
                }
            }
            let qd = [0.7, -1.3];
            let jd = f.jdot_qdot(q, qd);
            let (qp, qm) = (
                [q[0] + h * qd[0], q[1] + h * qd[1]],
                [q[0] - h * qd[0], q[1] - h * qd[1]],
            );
            let (jp, jm) = (f.jacobian(qp), f.jacobian(qm));
            let jdm = f.jacobian_dot(q, qd);
            for r in 0..2 {
                let fd: f64 = (0..2)
                    .map(|c| (jp[r][c] - jm[r][c]) / (2.0 * h) * qd[c])
                    .sum();
                assert!((jd[r] - fd).abs() < 1e-6, "{} vs {fd}", jd[r]);
                let jdq = jdm[r][0] * qd[0] + jdm[r][1] * qd[1];
                assert!((jd[r] - jdq).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn closed_form_dynamics_equal_crba_and_rnea() {
    // App. A.2's M(θ) and C(θ, θ̇)θ̇ (A1, A2, B1, B2 from App. A.3) against the
    // hand module's CRBA and RNEA on HandModel::styx(), gravity off; 1e-12.
    let hand = HandModel::styx();
    let zero = nalgebra::Vector3::zeros();
    for (i, f) in fingers().iter().enumerate() {
        for q in QS {
            let qd = [1.1, -0.4];
            let qv = DVector::from_row_slice(&q);
            let m = crba(&hand.fingers()[i], &qv).unwrap();
            let mc = f.mass(q);
            for r in 0..2 {
                for c in 0..2 {
                    assert!((m[(r, c)] - mc[r][c]).abs() < 1e-12);
                }
            }
            let c = rnea(
                &hand.fingers()[i],
                &qv,
                &DVector::from_row_slice(&qd),
                &DVector::zeros(2),
                &zero,
            )
            .unwrap();
            let cc = f.coriolis(q, qd);
            let cm = f.coriolis_matrix(q, qd);
            for r in 0..2 {
                assert!((c[r] - cc[r]).abs() < 1e-12);
                assert!((cm[r][0] * qd[0] + cm[r][1] * qd[1] - cc[r]).abs() < 1e-12);
            }
            // Ṁ − 2C is skew-symmetric (§2.4): Ṁ by central differences along θ̇.
            let h = 1e-6;
            let mp = f.mass([q[0] + h * qd[0], q[1] + h * qd[1]]);
            let mm = f.mass([q[0] - h * qd[0], q[1] - h * qd[1]]);
            let s = |r: usize, c: usize| (mp[r][c] - mm[r][c]) / (2.0 * h) - 2.0 * cm[r][c];
            assert!(s(0, 0).abs() < 1e-9 && s(1, 1).abs() < 1e-9);
            assert!((s(0, 1) + s(1, 0)).abs() < 1e-9);
        }
    }
}

#[test]
fn grasp_map_is_eq_a1_and_its_null_space_is_eq_a2() {
    // Murray 1989 eq. A.1/A.2: G = [[1,0,1,0],[0,1,0,1],[±r sin φ, ∓r cos φ, …]] has
    // rank 3 and null space [cos φ, sin φ, −cos φ, −sin φ]ᵀ; r = 2.5 cm. The SVD
    // null vector is parallel to it (|cos| = 1 within 1e-12) and G n = 0 (1e-15).
    let r = 0.025;
    for phi in [0.0, 0.3, -1.2, 2.5] {
        let g = grasp_map(r, phi);
        // Against the offsets form: left contact at −r(cos φ, sin φ).
        let (s, c) = f64::sin_cos(phi);
        let g2 = grasp_map_offsets([-r * c, -r * s], [r * c, r * s]);
        assert!((g - g2).abs().max() < 1e-15);
        assert_eq!((g[(2, 0)], g[(2, 1)]), (r * s, -r * c));
        let n = null_vector(phi);
        assert!((g * n).norm() < 1e-15);
        let svd = SVD::new(g.transpose() * g, true, true);
        let v = svd.v_t.unwrap();
        let (k, _) = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        let nullv = v.row(k).transpose();
        assert!((nullv.dot(&n).abs() / n.norm() - 1.0).abs() < 1e-12);
        assert_eq!(
            svd.singular_values.iter().filter(|s| **s > 1e-12).count(),
            3
        );
        // Prehensile (eq. 2.11): the squeeze n is along both inward normals, so it is
        // in the interior of any friction cone μ > 0; G has full row rank.
        let normals = [[c, s], [-c, -s]];
        for (i, nn) in normals.iter().enumerate() {
            let f = [n[2 * i], n[2 * i + 1]];
            assert!(f[0] * nn[0] + f[1] * nn[1] > 0.99);
            assert!((f[0] * -nn[1] + f[1] * nn[0]).abs() < 1e-15);
        }
        let gp = pseudo_inverse(&g).unwrap();
        assert!((g * gp - nalgebra::Matrix3::identity()).abs().max() < 1e-12);
    }
}

#[test]
fn inverse_kinematics_round_trip_and_unreachable_target() {
    for (i, f) in fingers().iter().enumerate() {
        for target in [[-0.044, 0.18], [0.044, 0.2], [0.0, 0.15]] {
            let q = f.inverse(i, target).unwrap();
            let p = f.tip(q);
            assert!((p[0] - target[0]).abs() < 1e-12 && (p[1] - target[1]).abs() < 1e-12);
            // Working configuration: elbow out (θ_12 > 0 left, θ_22 < 0 right).
            assert!(q[1] * f.elbow > 0.0);
        }
        match f.inverse(i, [0.0, 0.5]) {
            Err(StyxError::Unreachable { finger, distance }) => {
                assert_eq!(finger, i);
                assert!(distance > 0.2);
            }
            other => panic!("expected Unreachable, got {other:?}"),
        }
    }
}

fn grasp_plant() -> Plant {
    let pose = PlanarPose {
        x: 0.0,
        y: 0.18,
        phi: 0.0,
    };
    Plant::new(fingers(), Disc::experiment(), model::TIP_RADIUS_M, pose).unwrap()
}

#[test]
fn grasped_object_at_rest_stays_at_rest() {
    // Gravity off (horizontal plane), zero torques: nothing moves (1e-12 m over
    // 1 s at 1/1200 s RK4 steps). With a pure squeeze τ = J_hᵀ f_N, f_N = 0.3 N
    // along the line: still at rest, and each normal force is 0.3 N, tangential 0
    // (1e-9 N).
    for s in [0.0, 0.3] {
        let mut p = grasp_plant();
        let q0 = p.state.q;
        let jh = hand_jacobian(&p.fingers, &p.joints());
        let tau_v = jh.transpose() * internal::squeeze(s, [1.0, 0.0]);
        let tau = [tau_v[0], tau_v[1], tau_v[2], tau_v[3]];
        for _ in 0..1200 {
            p.step(&tau, 1.0 / 1200.0).unwrap();
        }
        for (m, (a, b)) in p.state.q.iter().zip(&q0).enumerate() {
            assert!((a - b).abs() < 1e-12, "s = {s}, q[{m}]");
        }
        let f = p.contact_forces(&tau).unwrap();
        for c in f {
            assert!((c.normal - s).abs() < 1e-9 && c.tangential.abs() < 1e-9);
        }
    }
}

#[test]
fn passive_motion_conserves_energy_and_keeps_contact() {
    // Zero torques, an initial velocity projected onto the rolling constraints:
    // rolling contacts do no work, so ½ q̇ᵀ M q̇ is constant (relative 1e-8 over
    // 0.5 s); the fingertips stay on the disc (1e-12 m).
    let mut p = grasp_plant();
    p.set_velocity([0.3, -0.5, 0.2, 0.4, 0.0, 0.0, 0.0])
        .unwrap();
    let e0 = p.kinetic_energy();
    assert!(e0 > 1e-5);
    for _ in 0..600 {
        p.step(&[0.0; 4], 1.0 / 1200.0).unwrap();
    }
    assert!((p.kinetic_energy() - e0).abs() <= 1e-8 * e0);
    assert!(p.constraint_error() < 1e-12);
    assert!(p.constraint_velocity_error() < 1e-12);
}

#[test]
fn contact_forces_are_the_object_newton_euler_forces() {
    // Σ F_i = m_o c̈ and Σ (p_i − c) × F_i = I_o φ̈ (eq. 2.35), with c̈, φ̈ from a
    // short step (central differences of the velocity, h = 1e-5): 1e-5 relative.
    let mut p = grasp_plant();
    p.set_velocity([0.2, -0.3, 0.1, 0.2, 0.0, 0.0, 0.0])
        .unwrap();
    let tau = [0.05, -0.01, 0.02, 0.015];
    let f = p.contact_forces(&tau).unwrap();
    let c = p.object_pose();
    let h = 1e-5;
    let (mut a, mut b) = (p.clone(), p.clone());
    a.step(&tau, h).unwrap();
    // Backwards: a negative step of the same ODE.
    b.step(&tau, -h).unwrap();
    let acc: Vec<f64> = (4..7)
        .map(|m| (a.state.v[m] - b.state.v[m]) / (2.0 * h))
        .collect();
    let fx = f[0].force[0] + f[1].force[0];
    let fy = f[0].force[1] + f[1].force[1];
    let mz: f64 = f
        .iter()
        .map(|k| (k.point[0] - c.x) * k.force[1] - (k.point[1] - c.y) * k.force[0])
        .sum();
    let d = Disc::experiment();
    let scale = fx.abs() + fy.abs() + 1e-3;
    assert!(
        (fx - d.mass * acc[0]).abs() < 1e-5 * scale,
        "{fx} {}",
        d.mass * acc[0]
    );
    assert!((fy - d.mass * acc[1]).abs() < 1e-5 * scale);
    assert!((mz - d.inertia * acc[2]).abs() < 1e-5 * (mz.abs() + 1e-6));
}

#[test]
fn hand_in_object_coordinates_maps_object_forces_to_joint_torques() {
    // Eq. 2.34: G J_h⁻ᵀ (J_hᵀ G⁺ F) = F, θ̇ = W Ẋ puts the fingertips at the
    // rigid-body velocities Gᵀ Ẋ, and M_h = Wᵀ M W + M_o is symmetric positive
    // definite (1e-12).
    let p = grasp_plant();
    let q = p.joints();
    let h = HandInObject::new(&fingers(), &Disc::experiment(), &q, &[0.0; 4]).unwrap();
    let f = nalgebra::Vector3::new(0.3, -0.2, 0.01);
    let back = h.g * h.jh_inv.transpose() * (h.torque_map * f);
    assert!((back - f).norm() < 1e-12);
    let xd = nalgebra::Vector3::new(0.02, -0.01, 0.3);
    let tipv = h.jh * (h.w * xd);
    assert!((tipv - h.g.transpose() * xd).norm() < 1e-12);
    assert!((h.mh - h.mh.transpose()).abs().max() < 1e-12);
    assert!(h.mh.cholesky().is_some());
    let eye: Matrix4<f64> = h.jh * h.jh_inv;
    assert!((eye - Matrix4::identity()).abs().max() < 1e-12);
}

#[test]
fn hand_dynamics_in_object_coordinates_are_skew_symmetric() {
    // §2.4: Ṁ_h − 2C_h is skew-symmetric. Along a rigid point-contact motion
    // X(t) (θ = IK(X), θ̇ = W Ẋ), Ṁ_h by central differences (h = 1e-6);
    // tolerance 1e-7 relative to |C_h|.
    let f = fingers();
    let rho = Disc::experiment().radius + model::TIP_RADIUS_M;
    let x = nalgebra::Vector3::new(0.01, 0.18, 0.1);
    let xd = nalgebra::Vector3::new(0.03, -0.02, 0.4);
    let pose = |v: nalgebra::Vector3<f64>| PlanarPose {
        x: v[0],
        y: v[1],
        phi: v[2],
    };
    let mh_at = |v: nalgebra::Vector3<f64>| {
        let q = plant::initial_joints(&f, rho, &pose(v)).unwrap();
        HandInObject::new(&f, &Disc::experiment(), &q, &[0.0; 4]).unwrap()
    };
    let h0 = mh_at(x);
    let qd_v = h0.w * xd;
    let qd = [qd_v[0], qd_v[1], qd_v[2], qd_v[3]];
    let q = plant::initial_joints(&f, rho, &pose(x)).unwrap();
    let hv = HandInObject::new(&f, &Disc::experiment(), &q, &qd).unwrap();
    let step = 1e-6;
    let mdot = (mh_at(x + xd * step).mh - mh_at(x - xd * step).mh) / (2.0 * step);
    let n = mdot - hv.ch * 2.0;
    let skew = (n + n.transpose()).abs().max();
    assert!(
        skew <= 1e-7 * hv.ch.abs().max().max(1e-9),
        "{skew} {}",
        hv.ch
    );
    assert!(hv.ch.abs().max() > 1e-6);
}

fn run(cfg: &StyxConfig) -> ExperimentResult {
    // 3 s: a 1 s ramp-in, then one full period of the 0.5 Hz circle measured.
    circle_experiment(cfg, &CircleTrajectory::experiment(), 3.0, 1.0).unwrap()
}

#[test]
fn circle_experiment_reproduces_the_paper_ranking() {
    // Murray 1989 §4: 5 cm circle at 0.5 Hz, ω_n = 2.5 Hz, ζ = 0.5, 25 Hz update /
    // 120 Hz control, 2000-count encoders. Paper (§4.1, §4.4): computed torque and
    // joint control best, force transformation poor, computed torque's
    // orientation error "much lower" than joint control's. Asserted: FT's RMS
    // position error ≥ 2× CT's and ≥ 1.5× joint's; CT's orientation error below
    // joint's, FT's the largest; contacts held and no slip under CT.
    let r: Vec<ExperimentResult> = ControllerKind::ALL
        .iter()
        .map(|&k| {
            run(&StyxConfig {
                controller: k,
                ..StyxConfig::default()
            })
        })
        .collect();
    let [joint, ft, ct, nat, stiff] = [&r[0], &r[1], &r[2], &r[3], &r[4]];
    assert!(
        ft.rms_position_m >= 2.0 * ct.rms_position_m,
        "{ft:?} {ct:?}"
    );
    assert!(
        ft.rms_position_m >= 1.5 * joint.rms_position_m,
        "{ft:?} {joint:?}"
    );
    assert!(ct.rms_orientation_rad < joint.rms_orientation_rad);
    for x in [joint, ct, nat, stiff] {
        assert!(ft.rms_orientation_rad > x.rms_orientation_rad);
    }
    assert_eq!(ct.slip_ticks, 0);
    assert!(ct.max_constraint_error_m < 1e-12);
    // §4.3.1 "fixed hardware": joint control at a 100 Hz update and ω_n = 5 Hz
    // overcomes its model errors and tracks as well as computed torque (within
    // 1.5× of CT at 25 Hz).
    let joint_fast = run(&StyxConfig {
        controller: ControllerKind::Joint,
        update_hz: 100.0,
        gains: StyxGains {
            omega_n_hz: 5.0,
            ..StyxGains::default()
        },
        ..StyxConfig::default()
    });
    assert!(
        joint_fast.rms_position_m <= 1.5 * ct.rms_position_m,
        "{joint_fast:?}"
    );
    // The tracking errors are physical: CT's true centre stays within 1 cm.
    assert!(ct.max_position_m < 0.01);
}

#[test]
fn joint_control_is_sensitive_to_the_object_radius() {
    // §4.1.1: a wrong radius r̂ in the inverse kinematics moves the joint
    // setpoints; too small squeezes harder, too large pulls the fingertips off
    // their setpoints. 2000-count encoders, continuous PWM (the 1 % PWM steps
    // make the joint-controlled grasp chaotic at the ±30 % level, which would
    // hide the smooth dependence on r̂; docs/math/styx.md), 5 s (two periods
    // measured). With r̂ = r ± 5 mm (±20 %) the RMS position error at least
    // doubles and the RMS internal-force error grows by ≥ 1.3×; computed torque
    // does not use r̂ and is unaffected.
    let circle = CircleTrajectory::experiment();
    let cfg = |kind, dr: f64| StyxConfig {
        controller: kind,
        model_radius: Disc::experiment().radius + dr,
        pwm_levels: 0,
        ..StyxConfig::default()
    };
    let go = |c: &StyxConfig| circle_experiment(c, &circle, 5.0, 1.0).unwrap();
    let nominal = go(&cfg(ControllerKind::Joint, 0.0));
    for dr in [-0.005, 0.005] {
        let wrong = go(&cfg(ControllerKind::Joint, dr));
        assert!(
            wrong.rms_position_m >= 2.0 * nominal.rms_position_m,
            "dr = {dr}: {wrong:?} vs {nominal:?}"
        );
        assert!(wrong.rms_internal_n >= 1.3 * nominal.rms_internal_n);
    }
    let ct = go(&cfg(ControllerKind::ComputedTorque, 0.0));
    let ct_wrong = go(&cfg(ControllerKind::ComputedTorque, 0.005));
    assert_eq!(ct.rms_position_m, ct_wrong.rms_position_m);
}

#[test]
fn natural_control_needs_equivalent_gains() {
    // §4.1.4/§4.2: with K_p = ω_n² I, K_v = 2ζω_n I taken as forces per metre the
    // natural law does not track (here its orientation loop is too stiff for the
    // 120 Hz loop and the run saturates); scaled by diag(M_h) it tracks — the
    // position error is ≥ 10× smaller.
    let mut fixed = StyxConfig {
        controller: ControllerKind::Natural,
        ..StyxConfig::default()
    };
    fixed.gains.scaling = GainScaling::Fixed;
    let equivalent = StyxConfig {
        controller: ControllerKind::Natural,
        ..StyxConfig::default()
    };
    let (f, e) = (run(&fixed), run(&equivalent));
    assert!(f.rms_position_m >= 10.0 * e.rms_position_m, "{f:?} {e:?}");
}

#[test]
fn bad_parameters_are_errors() {
    let cfg = StyxConfig {
        model_radius: -0.01,
        ..StyxConfig::default()
    };
    assert!(matches!(
        StyxSim::new(cfg),
        Err(StyxError::BadParameter {
            what: "model object radius",
            ..
        })
    ));
    let cfg = StyxConfig {
        initial: PlanarPose {
            x: 0.0,
            y: 0.6,
            phi: 0.0,
        },
        ..StyxConfig::default()
    };
    assert!(matches!(
        StyxSim::new(cfg),
        Err(StyxError::Unreachable { .. })
    ));
    assert_eq!(
        ControllerKind::parse("computed_torque"),
        Some(ControllerKind::ComputedTorque)
    );
    assert_eq!(ControllerKind::parse("pid"), None);
}

#[test]
fn adaptive_internal_force_puts_both_contacts_in_the_cone() {
    // §3.6: the smallest s ≥ s_min with f_c,i + s n_i inside |f_t| ≤ μ_d f_n; the
    // binding contact ends on the cone boundary (1e-12), the other inside.
    let line = [0.8f64.cos(), 0.8f64.sin()];
    let rule = InternalForce::Adaptive { min: 0.05, mu: 0.4 };
    let fc = nalgebra::Vector4::new(0.1, -0.3, -0.05, 0.2);
    let s = rule.magnitude(&fc, line);
    let f = fc + internal::squeeze(s, line);
    let mut ratios = Vec::new();
    for (i, sign) in [(0usize, 1.0), (1, -1.0)] {
        let n = [sign * line[0], sign * line[1]];
        let fi = [f[2 * i], f[2 * i + 1]];
        let fn_ = fi[0] * n[0] + fi[1] * n[1];
        let ft = -fi[0] * n[1] + fi[1] * n[0];
        assert!(fn_ > 0.0);
        ratios.push(ft.abs() / fn_);
    }
    let worst = ratios.iter().cloned().fold(0.0, f64::max);
    assert!((worst - 0.4).abs() < 1e-12 && s > 0.05, "{ratios:?} {s}");
    assert_eq!(
        InternalForce::Constant { force: 0.3 }.magnitude(&fc, line),
        0.3
    );
    assert!(InternalForce::Constant { force: -1.0 }.check().is_err());
}

#[test]
fn slip_is_reported_when_the_squeeze_is_too_small() {
    // The disc needs ≈ m_o R ω² = 12 mN of tangential force on the circle; a
    // 5 mN squeeze with μ = 0.8 cannot hold it: slip is flagged on many ticks,
    // while the default 0.3 N squeeze holds (computed torque, 3 s).
    let weak = run(&StyxConfig {
        internal: InternalForce::Constant { force: 0.005 },
        ..StyxConfig::default()
    });
    let firm = run(&StyxConfig::default());
    assert!(weak.slip_ticks >= 20, "{weak:?}");
    assert_eq!(firm.slip_ticks, 0);
    assert!(matches!(
        circle_experiment(
            &StyxConfig::default(),
            &CircleTrajectory::experiment(),
            1.0,
            2.0
        ),
        Err(StyxError::BadParameter {
            what: "start of the measured window",
            ..
        })
    ));
}

#[test]
fn a_held_squeeze_torque_destabilises_the_grasp_at_larger_squeezes() {
    // Holding J_hᵀ f_N over the 40 ms update period: as the grasp turns, the held
    // J_h maps the squeeze to fingertip forces along the *old* line, a torque on
    // the disc that grows with its turn — a negative object stiffness ∝ s. With
    // a 1 N squeeze computed torque's orientation error at a 25 Hz update is
    // several times the 0.3 N one, and refreshing J_h at every control tick
    // (update = control = 120 Hz) takes most of it away: the hold, not the
    // squeeze, is the cause. Measured (3 s, errors over the last 2 s): rms
    // orientation 2.47° (0.3 N, 25 Hz), 18.95° (1 N, 25 Hz), 1.40° (1 N, 120 Hz);
    // rms position 2.53, 9.67, 2.43 mm.
    let ct = |squeeze: f64, update_hz: f64| {
        run(&StyxConfig {
            internal: InternalForce::Constant { force: squeeze },
            update_hz,
            ..StyxConfig::default()
        })
    };
    let light = ct(0.3, 25.0);
    let held = ct(1.0, 25.0);
    let fresh = ct(1.0, 120.0);
    assert!(
        held.rms_orientation_rad >= 4.0 * light.rms_orientation_rad,
        "{held:?} {light:?}"
    );
    assert!(
        fresh.rms_orientation_rad <= 0.25 * held.rms_orientation_rad,
        "{fresh:?} {held:?}"
    );
}
