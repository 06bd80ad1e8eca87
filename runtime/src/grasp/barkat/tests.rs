//! Tests of the Barkat–Lallemand securing model against Barkat & Lallemand 1994, Tables 1 and 2.

use super::securing::{build, residuals, validate};
use super::*;
use dexl_lang::run_error::RunCode;
use nalgebra::DVector;

const MM: f64 = 1e-3;

fn table2_contacts() -> Vec<BarkatContact> {
    // Barkat & Lallemand 1994, Table 2-a: points in mm, outward normals; μ = 0.8391.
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

fn problem_with(contacts: Vec<BarkatContact>, s_max: [f64; 3]) -> BarkatProblem {
    let model = lms::gripper(&contacts[..3].try_into().expect("three contacts"), s_max);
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

/// The finger's cone angle arctan(T/N) equals its friction angle φ within `tol` (rad).
fn on_cone_boundary(f: &FingerSolution, tol: f64) {
    close(
        &format!("{} cone angle", f.name),
        f.force.cone_angle(),
        f.friction_angle,
        tol,
    );
}

/// Barkat & Lallemand 1994, Table 2-b: every grasping force (3.178, ≈0, 2.667) N in its contact
/// frame (normal, horizontal tangent, vertical tangent), on the cone boundary;
/// S1 = 3.17790 N, S2 = −S3 = 0.081211 N·m. Tolerance 0.002 N / 0.001 N·m.
#[test]
fn table2_symmetric_grasp_forces_and_securing() {
    let sol = solve(&table2_problem()).expect("Table 2 grasp is feasible");
    for f in &sol.fingers {
        close(&format!("{} N", f.name), f.force.normal, 3.178, 0.002);
        close(
            &format!("{} T", f.name),
            f.force.tangential_norm,
            2.667,
            0.002,
        );
        close(
            &format!("{} T vertical", f.name),
            f.force.vector.z,
            2.667,
            0.002,
        );
        let horizontal = f.force.vector - f.force.frame.rotation * Vector3::z() * f.force.normal;
        close(
            &format!("{} T horizontal", f.name),
            horizontal.xy().norm(),
            0.0,
            0.002,
        );
        // On the cone boundary: arctan(T/N) = φ.
        on_cone_boundary(f, 1e-6);
    }
    let s = sol.securing();
    close("S1 (N)", s[0], 3.1779, 0.002);
    close("S2 (N·m)", s[1], 0.081211, 0.001);
    close("S3 (N·m)", s[2], -0.081211, 0.001);
    assert!(sol.objective < 1e-12, "objective {}", sol.objective);
}

/// Barkat & Lallemand 1994, Table 2-b: δq = (0.06603 mm, 0.001996 rad, −0.001996 rad),
/// GG' = (0.04092, ≈0, −0.01077) mm, θ = (≈0, 0.8241e-3, ≈0) rad. They depend on the
/// Fig. 11 beams, whose dimensions the scan lacks: with the reconstructed round
/// parameters (aluminium, 5 mm square, h = 35 mm, l = 15 / 32.14 mm) the model gives
/// δq within 0.4 % and d within 0.3 %. Tolerance 0.5 % of each figure (1e-4 mm on the
/// components the paper prints as ≈ 0).
#[test]
fn table2_joint_variations_and_object_displacement() {
    let sol = solve(&table2_problem()).expect("feasible");
    let dq = sol.delta_q();
    close("δq1 (mm)", dq[0] / MM, 0.06603, 0.005 * 0.06603);
    close("δq2 (rad)", dq[1], 0.001996, 0.005 * 0.001996);
    close("δq3 (rad)", dq[2], -0.001996, 0.005 * 0.001996);
    let d = sol.displacement;
    close("GG'x (mm)", d.translation.x / MM, 0.04092, 0.005 * 0.04092);
    close("GG'y (mm)", d.translation.y / MM, -0.5701e-6, 1e-4);
    close("GG'z (mm)", d.translation.z / MM, -0.01077, 0.005 * 0.01077);
    close("θx (rad)", d.rotation.x, -0.5383e-8, 1e-7);
    close("θy (rad)", d.rotation.y, 0.8241e-3, 0.005 * 0.8241e-3);
    close("θz (rad)", d.rotation.z, -0.2323e-7, 1e-7);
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
        assert!(
            t <= c.mu * f.force.normal * (1.0 + 1e-7),
            "{} outside its cone",
            f.name
        );
        assert!(f.force.normal >= pb.min_normal);
    }
    assert!(
        total.norm() <= 1e-9 * w.norm(),
        "equilibrium residual {}",
        total.norm()
    );
    for ((c, fm), fs) in pb.contacts.iter().zip(&pb.model.fingers).zip(&sol.fingers) {
        let cm = fm.compliance.matrix().expect("valid beam");
        let big_f = -fs.force.vector;
        let jdq: Vector3<f64> = fm
            .joints
            .iter()
            .zip(&fs.joint_variations)
            .map(|(j, dq)| j.jacobian_column(&c.point) * *dq)
            .sum();
        let hd = sol
            .displacement
            .point_displacement(&c.point, &pb.centre_of_mass);
        let r = cm * big_f + jdq - hd;
        assert!(
            r.norm() <= 1e-9 * hd.norm().max(jdq.norm()),
            "{}: continuity residual {:e}",
            fs.name,
            r.norm()
        );
        // Securing S = −Jᵀ F (eq. 23).
        for (j, s) in fm.joints.iter().zip(&fs.securing) {
            close(
                "securing",
                *s,
                -j.jacobian_column(&c.point).dot(&big_f),
                1e-12,
            );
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
    assert_eq!(e.code(), RunCode::GraspInfeasible);
    assert!(e.to_string().contains("C1"));
}

/// Tightened torque bounds on C2, C3 (below the unconstrained 0.0812 N·m): the
/// optimum respects them and leaves the cone boundary for some contact.
#[test]
fn active_torque_bounds_are_respected() {
    let pb = problem_with(table2_contacts(), [10.0, 0.07, 0.07]);
    let sol = solve(&pb).expect("still feasible with in-plane friction");
    let s = sol.securing();
    assert!(
        s[1].abs() <= 0.07 * (1.0 + 1e-7) && s[2].abs() <= 0.07 * (1.0 + 1e-7),
        "{s:?}"
    );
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
    assert_eq!(
        solve(&pb).unwrap_err(),
        BarkatError::NoFrictionalEquilibrium
    );
}

#[test]
fn mechanism_and_bad_input_are_errors() {
    let mut pb = table2_problem();
    pb.model.fingers[0]
        .joints
        .push(BarkatJoint::prismatic(Vector3::y(), 10.0));
    pb.model.fingers[0]
        .joints
        .push(BarkatJoint::prismatic(Vector3::z(), 10.0));
    assert!(matches!(solve(&pb), Err(BarkatError::Mechanism { dof: 2 })));

    let mut pb = table2_problem();
    pb.contacts[1].mu = -0.1;
    assert!(matches!(
        solve(&pb),
        Err(BarkatError::BadInput {
            finger: Some(2),
            ..
        })
    ));

    let mut pb = table2_problem();
    pb.contacts.pop();
    assert_eq!(
        solve(&pb).unwrap_err(),
        BarkatError::ContactCount {
            contacts: 2,
            fingers: 3
        }
    );
}

/// The nonsymmetrical workpiece of Barkat & Lallemand 1994, Table 1 (Fig. 5), with S_max =
/// (8 N, 0.29 N·m, 0.29 N·m) and μ = (0.90, 0.589, 0.70).
fn table1_problem() -> BarkatProblem {
    let pts = [(-66.34, -0.000121), (-5.247, 49.67), (-31.67, -12.46)];
    let outward = [(-0.9766, -0.2152), (0.5384, 0.8427), (0.02493, -0.9997)];
    let mu = [0.90, 0.589, 0.70];
    let contacts: Vec<BarkatContact> = (0..3)
        .map(|i| BarkatContact {
            point: Vector3::new(pts[i].0, pts[i].1, 0.0) * MM,
            normal: -Vector3::new(outward[i].0, outward[i].1, 0.0),
            mu: mu[i],
        })
        .collect();
    let model = lms::gripper(
        &contacts[..3].try_into().expect("three contacts"),
        [8.0, 0.29, 0.29],
    );
    BarkatProblem::new(
        contacts,
        Vector3::new(-32.16, 12.53, 0.0) * MM,
        Vector3::new(0.0, 0.0, -8.0),
        model,
    )
}

/// Table 1-b lists the forces of the object on the fingers (global frame); the
/// grasping forces on the object are their opposites.
fn table1_paper_forces() -> Vec<Vector3<f64>> {
    [
        Vector3::new(-0.7934e1, 0.4147e1, -0.2227e1),
        Vector3::new(0.1582e1, 0.5422e1, -0.2772e1),
        Vector3::new(0.6352e1, -0.9569e1, -0.3002e1),
    ]
    .iter()
    .map(|f| -f)
    .collect()
}

/// Barkat & Lallemand 1994, Table 1-b, evaluated through the model (no optimisation): the paper's
/// forces balance the 8 N weight, lie on their cones, and give S1 = 7.9340 N,
/// S2 = 0.07861 N·m (the scan prints 0.7861, above its own 0.29 bound: a dropped
/// zero), S3 = −0.268 N·m — an independent check of the joint geometry b = 17.965 mm
/// and r = 32.14 mm, which were read off Table 2. The displacements check the
/// reconstructed beams on a second configuration: δq = (0.2027 mm, −0.002034 rad,
/// −0.008833 rad), GG' = (0.1292, 0.06587, −0.009991) mm, θ = (0.001466, 0.001051,
/// 0.0004906) rad, within 0.5 % (δq) and 1.5 % (d).
#[test]
fn table1_published_forces_reproduce_securing_and_displacements() {
    let pb = table1_problem();
    let sol = evaluate(&pb, &table1_paper_forces()).expect("published forces are in equilibrium");
    let s = sol.securing();
    close("S1 (N)", s[0], 7.9340, 0.002);
    close("S2 (N·m)", s[1], 0.07861, 0.0001);
    close("S3 (N·m)", s[2], -0.268, 0.0005);
    for f in &sol.fingers {
        // On the cone boundary to the paper's four digits.
        on_cone_boundary(f, 3e-4);
    }
    table1_displacements(&sol, "", 0.005, 0.015);
}

/// Table 1's joint variations δq and object displacement (GG′, θ) for `sol`,
/// within `dq_tol` and `disp_tol` relative.
fn table1_displacements(sol: &BarkatSolution, label: &str, dq_tol: f64, disp_tol: f64) {
    let dq = sol.delta_q();
    close(
        &format!("{label}δq1 (mm)"),
        dq[0] / MM,
        0.2027,
        dq_tol * 0.2027,
    );
    close(
        &format!("{label}δq2 (rad)"),
        dq[1],
        -0.002034,
        dq_tol * 0.002034,
    );
    close(
        &format!("{label}δq3 (rad)"),
        dq[2],
        -0.008833,
        dq_tol * 0.008833,
    );
    let d = sol.displacement;
    let want_t = [0.1292, 0.06587, -0.009991];
    let want_r = [0.001466, 0.001051, 0.0004906];
    for k in 0..3 {
        let (t, r) = (want_t[k], want_r[k]);
        close(
            &format!("{label}GG' (mm)"),
            d.translation[k] / MM,
            t,
            disp_tol * t.abs(),
        );
        close(
            &format!("{label}θ (rad)"),
            d.rotation[k],
            r,
            disp_tol * r.abs(),
        );
    }
}

/// Table 1 solved from the published distribution: the optimiser moves it onto the
/// cones (the paper's force 1 is 2e-4 rad outside) and stays within 0.02 N of it.
/// Started from nothing, it finds another zero of the criterion with smaller
/// forces: Σ(arctan(T/N) − φ)² does not single out one distribution here.
#[test]
fn table1_criterion_has_several_zeros() {
    let pb = table1_problem();
    let paper = table1_paper_forces();
    let near = solve_from(&pb, Some(&paper)).expect("feasible");
    assert!(near.objective < 1e-12, "objective {}", near.objective);
    for (f, p) in near.fingers.iter().zip(&paper) {
        assert!(
            (f.force.vector - p).norm() < 0.02,
            "{}: {:?} vs {:?}",
            f.name,
            f.force.vector,
            p
        );
    }
    close("S1 (N)", near.securing()[0], 7.9340, 0.02);
    let dq = near.delta_q();
    close("δq1 (mm)", dq[0] / MM, 0.2027, 0.01 * 0.2027);

    let other = solve(&pb).expect("feasible");
    assert!(other.objective < 1e-12, "objective {}", other.objective);
    for (f, c) in other.fingers.iter().zip(&pb.contacts) {
        assert!(f.force.tangential_norm <= c.mu * f.force.normal * (1.0 + 1e-7));
    }
    assert!(near.fingers[0].force.normal - other.fingers[0].force.normal > 1.0);
    let s = other.securing();
    assert!(
        s[0].abs() <= 8.0 && s[1].abs() <= 0.29 && s[2].abs() <= 0.29,
        "{s:?}"
    );
}

/// ∂r/∂λ of the criterion's residuals r_i = arctan(T_i/N_i) − φ_i against central
/// differences, at an admissible λ off the optimum.
#[test]
fn residual_jacobian_matches_finite_differences() {
    let pb = table1_problem();
    let cs = validate(&pb).expect("valid");
    let af = build(&pb, &cs).expect("determinate");
    let lambda = DVector::from_vec(vec![0.7, -1.3, 2.1]);
    let (_, jac) = residuals(&pb, &af, &lambda);
    let h = 1e-6;
    for c in 0..lambda.len() {
        let mut lp = lambda.clone();
        let mut lm = lambda.clone();
        lp[c] += h;
        lm[c] -= h;
        let fd = (residuals(&pb, &af, &lp).0 - residuals(&pb, &af, &lm).0) / (2.0 * h);
        for i in 0..fd.len() {
            assert!(
                (fd[i] - jac[(i, c)]).abs() < 1e-7 * (1.0 + jac.amax()),
                "∂r{}/∂λ{}: analytic {}, FD {}",
                i + 1,
                c + 1,
                jac[(i, c)],
                fd[i]
            );
        }
    }
}

/// An unpowered joint (S_max = 0) must have S = 0. C2 of Table 2 would have to hold
/// its 25.6 mm moment arm by in-plane friction alone, which its cone cannot give:
/// reported as a securing excess at C2 with limit 0.
#[test]
fn unpowered_joint_that_must_carry_a_moment_is_reported() {
    let pb = problem_with(table2_contacts(), [10.0, 0.0, 0.15]);
    match solve(&pb) {
        Err(BarkatError::SecuringLimit {
            finger,
            joint,
            required,
            limit,
            excess,
        }) => {
            assert_eq!((finger.as_str(), joint, limit), ("C2", 1, 0.0));
            assert!(
                required > 1e-3 && (excess - required).abs() < 1e-15,
                "{required}"
            );
        }
        other => panic!("expected SecuringLimit, got {other:?}"),
    }
}

/// A given compliance matrix must be symmetric positive semi-definite.
#[test]
fn indefinite_compliance_matrix_is_rejected() {
    let mut pb = table2_problem();
    pb.model.fingers[2].compliance =
        Compliance::Matrix(Matrix3::from_diagonal(&Vector3::new(1e-5, -1e-5, 1e-5)));
    assert!(matches!(
        solve(&pb),
        Err(BarkatError::BadInput {
            finger: Some(3),
            ..
        })
    ));
    // The beam's own matrix, given directly, solves the same as the beam.
    let mut pb = table2_problem();
    let reference = solve(&pb).expect("feasible");
    let c = pb.model.fingers[1].compliance.matrix().expect("valid beam");
    pb.model.fingers[1].compliance = Compliance::Matrix(c);
    let sol = solve(&pb).expect("feasible");
    assert!((sol.delta_q()[1] - reference.delta_q()[1]).abs() < 1e-12);
}

/// The normal-force bounds of the grasp are part of the securing problem: Table 2's
/// forces (N = 3.178 N) lie in [3, 20] N; a lower bound of 5 N lifts every normal
/// force to at least 5 N, and an upper bound of 3 N (below the 2.667/0.8391 =
/// 3.178 N the cones need to carry the weight) leaves no admissible force.
#[test]
fn normal_bounds_are_constraints() {
    let mut pb = table2_problem();
    pb.normal_limits = vec![[5.0, 20.0]; 3];
    let sol = solve(&pb).expect("feasible with 5 N");
    for f in &sol.fingers {
        assert!(
            f.force.normal >= 5.0 - 1e-6 && f.force.normal <= 20.0 + 1e-6,
            "{}: normal {} N outside [5, 20] N",
            f.name,
            f.force.normal
        );
    }
    pb.normal_limits = vec![[0.0, 3.0]; 3];
    assert_eq!(solve(&pb), Err(BarkatError::NoFrictionalEquilibrium));
}

/// `iterations` caps the optimisation: one step is one step.
#[test]
fn the_iteration_limit_is_used() {
    let mut pb = problem_with(table2_contacts(), [10.0, 0.15, 0.15]);
    pb.weight = Vector3::new(1.0, -2.0, -8.0);
    let free = solve(&pb).expect("solves");
    pb.max_iterations = Some(1);
    let capped = solve(&pb).expect("solves");
    assert!(capped.iterations <= 1, "{} iterations", capped.iterations);
    assert!(
        free.iterations > 1,
        "the uncapped solve takes {} iterations: the cap would not be tested",
        free.iterations
    );
}

/// Barkat & Lallemand 1994, Table 1-b, reached as a script reaches it
/// (`barkat(start = …)`, i.e. `solve_from` the printed distribution): every printed
/// force component within 0.02 N (the paper's force 1 lies 2e-4 rad outside its
/// cone, which the optimiser corrects), S within 0.02 N and 0.002 N·m of the
/// printed S1 = 7.934 N, S2 = 0.07861 N·m (the scan's 0.7861 with its zero
/// restored), S3 = −0.268 N·m, and every force on its cone boundary (1e-6 rad).
#[test]
fn table1_forces_at_the_papers_root() {
    let pb = table1_problem();
    let paper = table1_paper_forces();
    let sol = solve_from(&pb, Some(&paper)).expect("feasible");
    for (f, p) in sol.fingers.iter().zip(&paper) {
        for k in 0..3 {
            close(
                &format!("{} P[{k}] (N)", f.name),
                f.force.vector[k],
                p[k],
                0.02,
            );
        }
        on_cone_boundary(f, 1e-6);
    }
    let s = sol.securing();
    close("S1 (N)", s[0], 7.934, 0.02);
    close("S2 (N·m)", s[1], 0.07861, 0.002);
    close("S3 (N·m)", s[2], -0.268, 0.002);
}

/// `pb` with its finger beams given the section side `a`, the tip length `h` and
/// C1's arm `l1` (m); C2 and C3 keep their arms (the joint–tip radius).
fn with_beams(mut pb: BarkatProblem, a: f64, h: f64, l1: f64) -> BarkatProblem {
    for (i, f) in pb.model.fingers.iter_mut().enumerate() {
        if let Compliance::Beam(b) = &mut f.compliance {
            b.a = a;
            b.b = a;
            b.h = h;
            if i == 0 {
                b.l = l1;
            }
        }
    }
    pb
}

/// The reconstructed beams refitted on Table 2 alone and checked on Table 1, so
/// that no displacement is checked against the table it was fitted to
/// (docs/math/barkat.md §4 fits both at once). The fit: section side a, tip length
/// h and C1's arm l₁ (E = 72 GPa, ν = 0.33, C2/C3 arms 32.14 mm as in `lms.rs`),
/// from a round start (4, 30, 20) mm, minimising the relative residuals of Table 2's
/// δq₁, δq₂, GG'ₓ, GG'_z, θ_y under its printed forces by a pattern search. Then
/// Table 1's printed forces through the refitted model: δq within 1 %, GG' and θ
/// within 3 % of the paper.
#[test]
fn beams_fitted_on_table2_predict_table1() {
    let t2_forces: Vec<Vector3<f64>> = table2_contacts()
        .iter()
        .map(|c| c.normal * 3.178 + Vector3::z() * 2.667)
        .collect();
    let want2 = [
        0.06603 * MM,
        0.001996,
        0.04092 * MM,
        -0.01077 * MM,
        0.8241e-3,
    ];
    let cost = |x: &[f64; 3]| -> f64 {
        if x.iter().any(|v| *v <= 0.0) {
            return f64::INFINITY;
        }
        let pb = with_beams(table2_problem(), x[0], x[1], x[2]);
        let Ok(s) = evaluate(&pb, &t2_forces) else {
            return f64::INFINITY;
        };
        let dq = s.delta_q();
        let d = &s.displacement;
        let got = [dq[0], dq[1], d.translation.x, d.translation.z, d.rotation.y];
        got.iter()
            .zip(want2)
            .map(|(g, w)| ((g - w) / w).powi(2))
            .sum()
    };
    let mut x = [4.0 * MM, 30.0 * MM, 20.0 * MM];
    let mut fx = cost(&x);
    let mut step = 0.2;
    while step > 1e-7 {
        let mut moved = false;
        for k in 0..3 {
            for s in [1.0 + step, 1.0 / (1.0 + step)] {
                let mut y = x;
                y[k] *= s;
                let fy = cost(&y);
                if fy < fx {
                    (x, fx, moved) = (y, fy, true);
                }
            }
        }
        if !moved {
            step /= 2.0;
        }
    }
    println!(
        "Table 2 fit: a = {:.4} mm, h = {:.4} mm, l1 = {:.4} mm, residual {:.2e}",
        x[0] / MM,
        x[1] / MM,
        x[2] / MM,
        fx.sqrt()
    );
    assert!(fx.sqrt() < 0.01, "Table 2 is not fitted: {}", fx.sqrt());
    let pb = with_beams(table1_problem(), x[0], x[1], x[2]);
    let sol = evaluate(&pb, &table1_paper_forces()).expect("published forces are in equilibrium");
    table1_displacements(&sol, "T1 ", 0.01, 0.03);
}
