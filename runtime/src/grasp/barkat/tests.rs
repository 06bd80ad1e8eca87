//! Tests of the Barkat–Lallemand securing model against seed 002, Table 2.

use super::*;

const MM: f64 = 1e-3;

/// Half distance between the revolute axes of fingers C2, C3, reconstructed from the
/// published S2 = 0.081211 N·m (docs/math/barkat.md §3): joints at (0, ±B_JOINT, 0).
const B_JOINT: f64 = 17.965 * MM;
/// Fig. 11 beams (reconstructed, docs/math/barkat.md §4): aluminium, h = l = 40 mm
/// for C1, l = joint–tip distance for C2/C3, square sections fitted to the published δq.
const E_ALU: f64 = 7.0e10;
const G_ALU: f64 = 2.6e10;
const BEAM_H: f64 = 40.0 * MM;
const BEAM_L1: f64 = 40.0 * MM;
const SECTION_C1: f64 = 5.093 * MM;
const SECTION_C23: f64 = 5.327 * MM;

fn table2_contacts() -> Vec<BarkatContact> {
    // Seed 002, Table 2-a: points in mm, outward normals; μ = 0.8391.
    let pts = [(-55.88, 0.0), (-31.88, 13.86), (-31.88, -13.86)];
    let outward = [(-1.0, 0.0), (0.5, 0.866), (0.5, -0.866)];
    pts.iter()
        .zip(outward)
        .map(|(&(x, y), (nx, ny))| BarkatContact {
            point: Vector3::new(x, y, 0.0) * MM,
            normal: -Vector3::new(nx, ny, 0.0),
            mu: 0.8391,
        })
        .collect()
}

fn beam(l_dir: Vector3<f64>, l: f64, section: f64) -> FingerBeam {
    FingerBeam {
        l,
        h: BEAM_H,
        a: section,
        b: section,
        young: E_ALU,
        shear: G_ALU,
        beta: 0.1406,
        l_dir,
        h_dir: Vector3::z(),
    }
}

/// The L.M.S. gripper of seed 002 §4.1 (Fig. 2–3): C1 prismatic along x, C2 and C3
/// revolute about z through (0, ±b, 0); bounds of Table 2-a.
fn lms_gripper(contacts: &[BarkatContact], s_max: [f64; 3]) -> BarkatModel {
    let j2 = Vector3::new(0.0, B_JOINT, 0.0);
    let j3 = Vector3::new(0.0, -B_JOINT, 0.0);
    let r2 = contacts[1].point - j2;
    let r3 = contacts[2].point - j3;
    BarkatModel {
        fingers: vec![
            BarkatFinger {
                name: "C1".into(),
                joints: vec![BarkatJoint::prismatic(Vector3::x(), s_max[0])],
                compliance: Compliance::Beam(beam(Vector3::x(), BEAM_L1, SECTION_C1)),
            },
            BarkatFinger {
                name: "C2".into(),
                joints: vec![BarkatJoint::revolute(Vector3::z(), j2, s_max[1])],
                compliance: Compliance::Beam(beam(r2.normalize(), r2.norm(), SECTION_C23)),
            },
            BarkatFinger {
                name: "C3".into(),
                joints: vec![BarkatJoint::revolute(Vector3::z(), j3, s_max[2])],
                compliance: Compliance::Beam(beam(r3.normalize(), r3.norm(), SECTION_C23)),
            },
        ],
    }
}

fn problem_with(contacts: Vec<BarkatContact>, s_max: [f64; 3]) -> BarkatProblem {
    let model = lms_gripper(&contacts, s_max);
    BarkatProblem::new(
        contacts,
        Vector3::new(-39.88, 0.0, 0.0) * MM,
        // Weight 8 N; z is vertical (the three T = 8/3 N carry it).
        Vector3::new(0.0, 0.0, -8.0),
        model,
    )
}

fn table2_problem() -> BarkatProblem {
    // Table 2-a bounds: S1max = 10 N, S2max = S3max = 0.150 N·m.
    problem_with(table2_contacts(), [10.0, 0.15, 0.15])
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, paper {want}, tolerance {tol}"
    );
}

/// Seed 002, Table 2-b: every grasping force (3.178, ≈0, 2.667) N in its contact
/// frame (normal, horizontal tangent, vertical tangent), on the cone boundary;
/// S1 = 3.17790 N, S2 = −S3 = 0.081211 N·m. Tolerance 0.002 N / 0.001 N·m.
#[test]
fn table2_symmetric_grasp_forces_and_securing() {
    let sol = solve(&table2_problem()).expect("Table 2 grasp is feasible");
    for f in &sol.fingers {
        close(&format!("{} N", f.name), f.force.normal, 3.178, 0.002);
        close(&format!("{} T", f.name), f.force.tangential_norm, 2.667, 0.002);
        close(&format!("{} T vertical", f.name), f.force.vector.z, 2.667, 0.002);
        let horizontal = f.force.vector - f.force.frame.rotation * Vector3::z() * f.force.normal;
        close(&format!("{} T horizontal", f.name), horizontal.xy().norm(), 0.0, 0.002);
        // On the cone boundary: arctan(T/N) = φ.
        close(
            &format!("{} cone angle", f.name),
            f.force.cone_angle,
            f.force.friction_angle,
            1e-6,
        );
    }
    let s = sol.securing();
    close("S1 (N)", s[0], 3.1779, 0.002);
    close("S2 (N·m)", s[1], 0.081211, 0.001);
    close("S3 (N·m)", s[2], -0.081211, 0.001);
    assert!(sol.objective < 1e-12, "objective {}", sol.objective);
}

/// Seed 002, Table 2-b: δq = (0.06603 mm, 0.001996 rad, −0.001996 rad). The finger
/// sections were fitted to these figures and rounded to 1 µm (δq ∝ a⁻⁴: ±0.04 %);
/// the forces carry the paper's 4-digit rounding (±0.03 %). Tolerance 0.5 %.
#[test]
fn table2_joint_variations() {
    let sol = solve(&table2_problem()).expect("feasible");
    let dq = sol.delta_q();
    close("δq1 (mm)", dq[0] / MM, 0.06603, 0.005 * 0.06603);
    close("δq2 (rad)", dq[1], 0.001996, 0.005 * 0.001996);
    close("δq3 (rad)", dq[2], -0.001996, 0.005 * 0.001996);
    // The displacement is symmetric: no y translation, rotation about y only.
    let d = sol.displacement;
    assert!(d.translation.y.abs() < 1e-12 && d.rotation.x.abs() < 1e-12 && d.rotation.z.abs() < 1e-12);
}

/// Equilibrium (eq. 1–2) to 1e-9 of the load, forces inside their cones, and the
/// continuity equation C F + J δq − H d = 0 (eq. 19, F = −P) to 1e-9.
#[test]
fn table2_solution_satisfies_the_model_equations() {
    let pb = table2_problem();
    let sol = solve(&pb).expect("feasible");
    let w = pb.external_wrench();
    let mut total = w;
    for (c, f) in pb.contacts.iter().zip(&sol.fingers) {
        total = total + Wrench::force_at(f.force.vector, &c.point);
        let t = f.force.tangential_norm;
        assert!(t <= c.mu * f.force.normal * (1.0 + 1e-7), "{} outside its cone", f.name);
        assert!(f.force.normal >= pb.min_normal);
    }
    assert!(total.norm() <= 1e-9 * w.norm(), "equilibrium residual {}", total.norm());
    for ((c, fm), fs) in pb.contacts.iter().zip(&pb.model.fingers).zip(&sol.fingers) {
        let cm = fm.compliance.matrix().expect("valid beam");
        let big_f = -fs.force.vector;
        let jdq: Vector3<f64> = fm
            .joints
            .iter()
            .zip(&fs.joint_variations)
            .map(|(j, dq)| j.jacobian_column(&c.point) * *dq)
            .sum();
        let hd = sol.displacement.point_displacement(&c.point, &pb.centre_of_mass);
        let r = cm * big_f + jdq - hd;
        assert!(r.norm() <= 1e-9 * hd.norm().max(jdq.norm()), "{}: continuity residual {:e}", fs.name, r.norm());
        // Securing S = −Jᵀ F (eq. 23).
        for (j, s) in fm.joints.iter().zip(&fs.securing) {
            close("securing", *s, -j.jacobian_column(&c.point).dot(&big_f), 1e-12);
        }
    }
}

/// Eq. 26 bound below what C1 must push (N1 ≥ (8/3)/μ = 3.178 N): infeasible,
/// naming C1 and the excess 3.178 − 2 = 1.178 N.
#[test]
fn securing_bound_below_the_need_is_reported_with_finger_and_excess() {
    let pb = problem_with(table2_contacts(), [2.0, 0.15, 0.15]);
    match solve(&pb) {
        Err(BarkatError::SecuringLimit {
            finger,
            joint,
            required,
            limit,
            excess,
        }) => {
            assert_eq!((finger.as_str(), joint), ("C1", 1));
            close("required S1", required, 3.178, 0.002);
            assert_eq!(limit, 2.0);
            close("excess", excess, 1.178, 0.002);
        }
        other => panic!("expected SecuringLimit, got {other:?}"),
    }
    let e = solve(&pb).unwrap_err();
    assert_eq!(e.code(), "dexl::grasp::infeasible");
    assert!(e.to_string().contains("C1"));
}

/// Tightened torque bounds on C2, C3 (below the unconstrained 0.0812 N·m): the
/// optimum respects them and leaves the cone boundary for some contact.
#[test]
fn active_torque_bounds_are_respected() {
    let pb = problem_with(table2_contacts(), [10.0, 0.07, 0.07]);
    let sol = solve(&pb).expect("still feasible with in-plane friction");
    let s = sol.securing();
    assert!(s[1].abs() <= 0.07 * (1.0 + 1e-7) && s[2].abs() <= 0.07 * (1.0 + 1e-7), "{s:?}");
    assert!(sol.objective > 1e-8, "objective {}", sol.objective);
    for (c, f) in pb.contacts.iter().zip(&sol.fingers) {
        assert!(f.force.tangential_norm <= c.mu * f.force.normal * (1.0 + 1e-7));
    }
}

/// Fingers that can only push downwards cannot carry the weight.
#[test]
fn no_force_inside_the_cones_is_reported() {
    let contacts: Vec<BarkatContact> = table2_contacts()
        .into_iter()
        .map(|mut c| {
            let a = 60f64.to_radians();
            c.normal = c.normal * a.cos() - Vector3::z() * a.sin();
            c.mu = 0.5;
            c
        })
        .collect();
    let pb = problem_with(contacts, [f64::INFINITY; 3]);
    assert_eq!(solve(&pb).unwrap_err(), BarkatError::NoFrictionalEquilibrium);
}

#[test]
fn mechanism_and_bad_input_are_errors() {
    let mut pb = table2_problem();
    pb.model.fingers[0].joints.push(BarkatJoint::prismatic(Vector3::y(), 10.0));
    pb.model.fingers[0].joints.push(BarkatJoint::prismatic(Vector3::z(), 10.0));
    assert!(matches!(solve(&pb), Err(BarkatError::Mechanism { dof: 2 })));

    let mut pb = table2_problem();
    pb.contacts[1].mu = -0.1;
    assert!(matches!(solve(&pb), Err(BarkatError::BadInput { finger: Some(2), .. })));

    let mut pb = table2_problem();
    pb.contacts.pop();
    assert_eq!(
        solve(&pb).unwrap_err(),
        BarkatError::ContactCount { contacts: 2, fingers: 3 }
    );
}

#[test]
fn zz_print() {
    for pb in [table2_problem(), problem_with(table2_contacts(), [10.0, 0.07, 0.07])] {
        let sol = solve(&pb).unwrap();
        for f in &sol.fingers {
            println!("{} P {:?} N {} T {} S {:?} dq {:?} defl {:?}", f.name, f.force.vector.as_slice(), f.force.normal, f.force.tangential_norm, f.securing, f.joint_variations, (f.deflection/MM).as_slice());
        }
        println!("d {:?} {:?} obj {} it {}", (sol.displacement.translation/MM).as_slice(), sol.displacement.rotation.as_slice(), sol.objective, sol.iterations);
    }
}
