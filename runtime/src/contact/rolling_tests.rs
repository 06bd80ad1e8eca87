//! Tests of the contact kinematics (Montana §3, the Karlsruhe paper §3.3–3.4): the rate function
//! against finite differences of the contact constraint, sphere on plane and sphere on
//! sphere rolling (path length = rolled angle × radius, arc ratio R_o/R_f), three
//! tips on a turning cylinder, and the constraint residual after many RK4 steps.

use super::*;
use crate::geometry::{
    CylinderSide, Ellipsoid, Flat, Hemisphere, Sphere, Surface, SurfaceKind, Torus,
};
use crate::math::{Pose, Twist};
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use std::f64::consts::PI;

fn rot(axis: Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(axis.normalize() * angle)
}

fn pose(p: Vector3<f64>, r: UnitQuaternion<f64>) -> Pose {
    Pose::from_parts(Translation3::from(p), r)
}

/// `tip_from_object` realising the contact state (both L_f's coincide).
fn contact_pose(tip: &dyn Surface, obj: &dyn Surface, s: &ContactState) -> Pose {
    let gf = tip.geometry(&s.eta_f).unwrap();
    let go = obj.geometry(&s.eta_o).unwrap();
    tip_contact_frame(&gf) * object_contact_frame(&go, s.psi).inverse()
}

/// The rate function against the constraint: move the object relative to the tip
/// with the twist `rel` (L_f axes, about the contact point), re-solve the contact at
/// t = ±h with `project`, and compare central differences with `contact_rates`.
/// Tolerance 1e-6 relative to |rate|; step h = 1e-5 s.
fn check_rates_against_constraint(
    tip: &dyn Surface,
    obj: &dyn Surface,
    s0: ContactState,
    rel: Twist,
) {
    let g0 = contact_pose(tip, obj, &s0);
    let gf = tip.geometry(&s0.eta_f).unwrap();
    let w = gf.frame * rel.angular;
    let v = gf.frame * rel.linear;
    let pc = gf.point;
    let g = |t: f64| {
        pose(pc + v * t, UnitQuaternion::identity())
            * pose(Vector3::zeros(), UnitQuaternion::from_scaled_axis(w * t))
            * pose(-pc, UnitQuaternion::identity())
            * g0
    };
    let h = 1e-5;
    let sp = project(tip, obj, &g(h), &s0).unwrap();
    let sm = project(tip, obj, &g(-h), &s0).unwrap();
    assert!(
        sp.gap.abs() < 1e-7 && sm.gap.abs() < 1e-7,
        "second-order gap only"
    );
    let fd = ContactRates {
        eta_f: (sp.state.eta_f - sm.state.eta_f) / (2.0 * h),
        eta_o: (sp.state.eta_o - sm.state.eta_o) / (2.0 * h),
        psi: wrap_angle(sp.state.psi - sm.state.psi) / (2.0 * h),
    };
    let r = contact_rates(tip, obj, &s0, &rel).unwrap();
    let scale = r.eta_f.norm() + r.eta_o.norm() + r.psi.abs();
    let err = (r.eta_f - fd.eta_f).norm() + (r.eta_o - fd.eta_o).norm() + (r.psi - fd.psi).abs();
    assert!(
        err <= 1e-6 * scale,
        "{} on {}: rates {r:?} vs finite differences {fd:?}",
        tip.name(),
        obj.name()
    );
}

#[test]
fn rate_function_matches_differentiated_constraint() {
    let tip = Hemisphere::new(0.01).unwrap();
    let s = |ef: (f64, f64), eo: (f64, f64), psi: f64| ContactState {
        eta_f: Vector2::new(ef.0, ef.1),
        eta_o: Vector2::new(eo.0, eo.1),
        psi,
    };
    // Rolling with spin, and rolling with slip (v_x, v_y ≠ 0, v_z = 0).
    let twists = [
        Twist::new(Vector3::zeros(), Vector3::new(0.3, -0.5, 0.8)),
        Twist::new(
            Vector3::new(0.01, -0.02, 0.0),
            Vector3::new(-0.4, 0.2, -0.3),
        ),
    ];
    let objects: Vec<(SurfaceKind, ContactState)> = vec![
        (
            SurfaceKind::Ellipsoid(Ellipsoid::new(0.04, 0.03, 0.05).unwrap()),
            s((0.2, -0.1), (0.5, 0.3), 0.7),
        ),
        (
            SurfaceKind::CylinderSide(CylinderSide::new(0.02, 0.05, false).unwrap()),
            s((-0.3, 0.4), (1.0, 0.01), -2.0),
        ),
        (
            SurfaceKind::Torus(Torus::new(0.05, 0.02).unwrap()),
            s((0.1, 0.2), (0.4, 2.8), 1.2),
        ),
        (
            SurfaceKind::Flat(Flat::plane()),
            s((0.5, 0.5), (0.01, 0.02), 0.3),
        ),
        (
            SurfaceKind::Sphere(Sphere::new(0.03).unwrap()),
            s((0.0, 0.0), (-1.0, 0.6), 2.5),
        ),
    ];
    for (obj, st) in &objects {
        for rel in &twists {
            check_rates_against_constraint(&tip, obj, *st, *rel);
        }
    }
}

/// Hemisphere tip (R = 10 mm) rolling on a table without slipping, tip turning at
/// Ω = 2 rad/s about world y for 0.25 s: θ = 0.5 rad. Closed form: the centre moves
/// R θ = 5 mm along x, the tip turns by θ about y, the contact path is R θ on the
/// table and R θ on the tip (great circle). Tolerance 1e-12 m (rates are constant
/// along these chart lines, RK4 is exact up to rounding).
#[test]
fn sphere_rolls_on_plane_closed_form() {
    let r = 0.01;
    let tip = Hemisphere::new(r).unwrap();
    let table = Flat::plane();
    let omega = 2.0;
    let fingers = [Finger {
        tip: &tip,
        object: &table,
        motion: FingerMotion::rolling(TipConstraint::Angular(Vector3::new(0.0, omega, 0.0))),
    }];
    let mut states = [ContactState::default()];
    let mut out = [FingerStep::default()];
    let obj = AtRest(Pose::identity());
    let r0 = rot(Vector3::x(), PI);
    let start = fingertip_pose(&tip, &table, &Pose::identity(), &states[0]).unwrap();
    assert!((start.translation.vector - Vector3::new(0.0, 0.0, r)).norm() <= 1e-15);
    assert!(start.rotation.angle_to(&r0) <= 1e-15);
    let (h, n) = (1e-3, 250);
    for k in 0..n {
        rk4_rolling_step(&fingers, &mut states, &obj, k as f64 * h, h, &mut out).unwrap();
        assert!(out[0].residual <= 1e-9);
    }
    let theta = omega * h * n as f64;
    let step = &out[0];
    let want_centre = Vector3::new(r * theta, 0.0, r);
    assert!((step.tip_pose.translation.vector - want_centre).norm() <= 1e-12);
    let want_rot = rot(Vector3::y(), theta) * r0;
    assert!(step.tip_pose.rotation.angle_to(&want_rot) <= 1e-12);
    // Path lengths: table (arc-length chart) and tip (great-circle angle × R).
    assert!((step.state.eta_o - Vector2::new(r * theta, 0.0)).norm() <= 1e-12);
    let a = tip.point(&Vector2::zeros());
    let b = tip.point(&step.state.eta_f);
    let tip_path = r * a.angle(&b);
    assert!((tip_path - r * theta).abs() <= 1e-12, "tip path {tip_path}");
    // Tip twist: centre velocity Ω R along x.
    assert!((step.tip_twist.linear - Vector3::new(omega * r, 0.0, 0.0)).norm() <= 1e-12);
}

/// Hemisphere tip (r = 10 mm) rolling on a fixed sphere (R_o = 30 mm) about world z
/// at Ω = 1 rad/s for 0.8 s (θ = 0.8 rad). Closed form: arcs on both surfaces are
/// s = θ r R_o/(r + R_o) = 6 mm; the angles are φ_o = θ r/(r + R_o) = 0.2 rad,
/// φ_f = θ R_o/(r + R_o) = 0.6 rad (ratio φ_f/φ_o = R_o/r = 3, φ_f + φ_o = θ); the tip
/// centre is at (R_o + r)(cos φ_o, sin φ_o, 0). Tolerance 1e-12.
#[test]
fn sphere_rolls_on_sphere_arc_ratio() {
    let (r, ro) = (0.01, 0.03);
    let tip = Hemisphere::new(r).unwrap();
    let ball = Sphere::new(ro).unwrap();
    let fingers = [Finger {
        tip: &tip,
        object: &ball,
        motion: FingerMotion::rolling(TipConstraint::Angular(Vector3::new(0.0, 0.0, 1.0))),
    }];
    let mut states = [ContactState::default()];
    let mut out = [FingerStep::default()];
    let obj = AtRest(Pose::identity());
    let (h, n) = (1e-3, 800);
    for k in 0..n {
        rk4_rolling_step(&fingers, &mut states, &obj, k as f64 * h, h, &mut out).unwrap();
    }
    let theta = 0.8;
    let phi_o = ball
        .point(&Vector2::zeros())
        .angle(&ball.point(&states[0].eta_o));
    let phi_f = tip
        .point(&Vector2::zeros())
        .angle(&tip.point(&states[0].eta_f));
    assert!((phi_o - 0.2).abs() <= 1e-12, "φ_o = {phi_o}");
    assert!((phi_f - 0.6).abs() <= 1e-12, "φ_f = {phi_f}");
    assert!((ro * phi_o - r * phi_f).abs() <= 1e-12, "equal arcs");
    assert!((phi_f + phi_o - theta).abs() <= 1e-12);
    let c = (ro + r) * Vector3::new(0.2f64.cos(), 0.2f64.sin(), 0.0);
    assert!((out[0].tip_pose.translation.vector - c).norm() <= 1e-12);
    assert!(out[0].residual <= 1e-9);
}

/// Three hemisphere tips (r = 10 mm, orientation held fixed) on a cylinder
/// (R = 20 mm) turning about its axis at Ω = 1.5 rad/s for 1 s: the contacts roll
/// without slipping, so each world contact angle advances by θ R/(R + r) = 1.0 rad,
/// the material point on the cylinder moves back by θ r/(R + r) = 0.5 rad, the
/// height stays; the contact residual stays ≤ 1e-9 m after 1000 RK4 steps.
#[test]
fn three_tips_on_turning_cylinder() {
    let (rc, r, omega) = (0.02, 0.01, 1.5);
    let tip = Hemisphere::new(r).unwrap();
    let side = CylinderSide::new(rc, 0.05, false).unwrap();
    let motion = FingerMotion::rolling(TipConstraint::Angular(Vector3::zeros()));
    let fingers = [0, 1, 2].map(|_| Finger {
        tip: &tip,
        object: &side,
        motion,
    });
    let alphas = [0.0, 2.0 * PI / 3.0, -2.0 * PI / 3.0];
    let mut states = alphas.map(|a| ContactState {
        eta_f: Vector2::zeros(),
        eta_o: Vector2::new(a, 0.01),
        psi: 0.3,
    });
    let mut out = [FingerStep::default(); 3];
    let obj = move |t: f64| {
        (
            pose(Vector3::zeros(), rot(Vector3::z(), omega * t)),
            Twist::new(Vector3::zeros(), Vector3::new(0.0, 0.0, omega)),
        )
    };
    let (h, n) = (1e-3, 1000);
    for k in 0..n {
        rk4_rolling_step(&fingers, &mut states, &obj, k as f64 * h, h, &mut out).unwrap();
        for o in &out {
            assert!(o.residual <= 1e-9, "residual {}", o.residual);
        }
    }
    let theta = omega * h * n as f64;
    for (i, o) in out.iter().enumerate() {
        let world_angle = o.point.y.atan2(o.point.x);
        let want = wrap_angle(alphas[i] + theta * rc / (rc + r));
        assert!(wrap_angle(world_angle - want).abs() <= 1e-9, "finger {i}");
        let material = wrap_angle(o.state.eta_o.x - alphas[i]);
        assert!(
            (material + theta * r / (rc + r)).abs() <= 1e-9,
            "finger {i}"
        );
        assert!((o.state.eta_o.y - 0.01).abs() <= 1e-12);
        assert!((o.point.z - 0.01).abs() <= 1e-12);
        // The tip's orientation did not change.
        let start = fingertip_pose(
            &tip,
            &side,
            &Pose::identity(),
            &ContactState {
                eta_f: Vector2::zeros(),
                eta_o: Vector2::new(alphas[i], 0.01),
                psi: 0.3,
            },
        )
        .unwrap();
        assert!(o.tip_pose.rotation.angle_to(&start.rotation) <= 1e-9);
    }
}

/// Both motions known (tip rolling on a table in closed form): 600 RK4 steps under
/// the relative twist with projection onto the constraint every step; the residual
/// |tip point − table point| and the gap stay ≤ 1e-9 m and η_o = (R θ, 0) at the end.
#[test]
fn relative_step_keeps_the_constraint() {
    let r = 0.01;
    let omega = 2.0;
    let tip = Hemisphere::new(r).unwrap();
    let table = Flat::plane();
    let r0 = rot(Vector3::x(), PI);
    let tip_motion = move |t: f64| {
        (
            pose(
                Vector3::new(r * omega * t, 0.0, r),
                rot(Vector3::y(), omega * t) * r0,
            ),
            Twist::new(
                Vector3::new(r * omega, 0.0, 0.0),
                Vector3::new(0.0, omega, 0.0),
            ),
        )
    };
    let fingers = [DrivenFinger {
        tip: &tip,
        object: &table,
        motion: &tip_motion,
    }];
    let mut states = [ContactState::default()];
    let mut out = [FingerStep::default()];
    let obj = AtRest(Pose::identity());
    let (h, n) = (1e-3, 600);
    for k in 0..n {
        rk4_relative_step(&fingers, &mut states, &obj, k as f64 * h, h, &mut out).unwrap();
        assert!(out[0].residual <= 1e-9 && out[0].gap.abs() <= 1e-9);
    }
    let theta = omega * h * n as f64;
    assert!((states[0].eta_o - Vector2::new(r * theta, 0.0)).norm() <= 1e-9);
    let tip_path = r * tip
        .point(&Vector2::zeros())
        .angle(&tip.point(&states[0].eta_f));
    assert!((tip_path - r * theta).abs() <= 1e-9);

    // Poses that push the tip 1 mm into the table: the projection reports the gap.
    let sunk = move |t: f64| {
        let (p, v) = tip_motion(t);
        (
            pose(
                p.translation.vector - Vector3::new(0.0, 0.0, 1e-3),
                p.rotation,
            ),
            v,
        )
    };
    let fingers = [DrivenFinger {
        tip: &tip,
        object: &table,
        motion: &sunk,
    }];
    let mut states = [ContactState::default()];
    rk4_relative_step(&fingers, &mut states, &obj, 0.0, h, &mut out).unwrap();
    assert!((out[0].gap + 1e-3).abs() <= 1e-12, "gap {}", out[0].gap);
}

/// Bad input is an error naming the finger: a flat tip on a table (singular relative
/// curvature), a contact running off the hemisphere, mismatched slices.
#[test]
fn errors_name_the_finger() {
    let tip = Hemisphere::new(0.01).unwrap();
    let flat = Flat::rectangle(0.01, 0.01).unwrap();
    let table = Flat::plane();
    let roll = FingerMotion::rolling(TipConstraint::Angular(Vector3::new(0.0, 2.0, 0.0)));
    let fingers = [
        Finger {
            tip: &tip,
            object: &table,
            motion: roll,
        },
        Finger {
            tip: &flat,
            object: &table,
            motion: roll,
        },
    ];
    let mut states = [ContactState::default(); 2];
    let mut out = [FingerStep::default(); 2];
    let obj = AtRest(Pose::identity());
    let e = rk4_rolling_step(&fingers, &mut states, &obj, 0.0, 1e-3, &mut out).unwrap_err();
    assert!(
        matches!(e, ContactError::RelativeCurvatureSingular { finger: 1, .. }),
        "{e}"
    );

    // Rolling 2 rad takes the contact past the hemisphere's rim (u = π/2).
    let mut st = [ContactState::default()];
    let mut o1 = [FingerStep::default()];
    let e = (0..2000)
        .find_map(|k| {
            rk4_rolling_step(&fingers[..1], &mut st, &obj, k as f64 * 1e-3, 1e-3, &mut o1).err()
        })
        .unwrap();
    assert!(matches!(e, ContactError::Geometry { finger: 0, .. }), "{e}");

    let e = rk4_rolling_step(&fingers, &mut st, &obj, 0.0, 1e-3, &mut out).unwrap_err();
    assert!(matches!(e, ContactError::LengthMismatch { .. }));
}

/// A tip coupled to its finger (ω = A v) and slipping: the rolling step's fingertip
/// twist satisfies the coupling and the contact velocity condition exactly.
#[test]
fn coupled_tip_and_slip_satisfy_their_conditions() {
    let tip = Hemisphere::new(0.01).unwrap();
    let side = CylinderSide::new(0.02, 0.05, false).unwrap();
    let a = nalgebra::Matrix3::new(10.0, -3.0, 2.0, 1.0, 20.0, -4.0, 0.5, 2.0, 15.0);
    let slip = Vector2::new(0.003, -0.002);
    let fingers = [Finger {
        tip: &tip,
        object: &side,
        motion: FingerMotion {
            slide_o: Vector2::zeros(),
            tip: TipConstraint::Coupled(a),
            slip,
        },
    }];
    let mut states = [ContactState {
        eta_f: Vector2::new(0.1, -0.05),
        eta_o: Vector2::new(0.3, 0.0),
        psi: 0.4,
    }];
    let mut out = [FingerStep::default()];
    let twist = Twist::new(Vector3::new(0.01, 0.0, -0.02), Vector3::new(0.0, 0.0, 1.0));
    let obj = move |t: f64| {
        (
            pose(Vector3::new(0.01, 0.0, -0.02) * t, rot(Vector3::z(), t)),
            twist,
        )
    };
    rk4_rolling_step(&fingers, &mut states, &obj, 0.0, 1e-3, &mut out).unwrap();
    let o = out[0];
    let tw = o.tip_twist;
    assert!((tw.angular - a * tw.linear).norm() <= 1e-12 * tw.angular.norm().max(1.0));
    // Object point velocity minus tip point velocity at the contact = slip (L_f axes).
    let (po, vo) = obj(1e-3);
    let rel = relative_twist(&tip, &o.state, &o.tip_pose, &tw, &po, &vo).unwrap();
    assert!((rel.linear - Vector3::new(slip.x, slip.y, 0.0)).norm() <= 1e-12);
}

/// `initial_contact` recovers the contact state of a tip placed on an ellipsoid from
/// the two poses alone (1e-9), and `fingertip_pose` inverts it.
#[test]
fn initial_contact_from_poses() {
    let tip = Hemisphere::new(0.01).unwrap();
    let ell = Ellipsoid::new(0.04, 0.03, 0.05).unwrap();
    let s = ContactState {
        eta_f: Vector2::new(0.2, -0.3),
        eta_o: Vector2::new(0.8, 0.4),
        psi: -1.1,
    };
    let object_pose = pose(
        Vector3::new(0.1, -0.2, 0.3),
        rot(Vector3::new(1.0, 2.0, 3.0), 0.7),
    );
    let tip_pose = fingertip_pose(&tip, &ell, &object_pose, &s).unwrap();
    let p = initial_contact(&tip, &ell, &tip_pose, &object_pose).unwrap();
    assert!((p.state.eta_f - s.eta_f).norm() <= 1e-9);
    assert!((p.state.eta_o - s.eta_o).norm() <= 1e-9);
    assert!(wrap_angle(p.state.psi - s.psi).abs() <= 1e-9);
    assert!(p.gap.abs() <= 1e-12 && p.residual <= 1e-12);
}

/// Tips that do not roll (`Fixed`) on a cylinder screwing 40 mm down with a quintic
/// profile (the Karlsruhe paper §3.1): the contact coordinates stay put (1e-12) and each tip
/// frame moves rigidly with the object, over the whole 500-step motion.
#[test]
fn fixed_tips_follow_a_screw_motion_rigidly() {
    use crate::math::{Profile, ScrewMotion};
    let tip = Hemisphere::new(0.01).unwrap();
    let side = CylinderSide::new(0.02, 0.05, false).unwrap();
    let fingers = [0, 1, 2].map(|_| Finger {
        tip: &tip,
        object: &side,
        motion: FingerMotion::rolling(TipConstraint::Fixed),
    });
    let start = [0.0, 2.1, -2.1].map(|a| ContactState {
        eta_f: Vector2::new(0.05, -0.02),
        eta_o: Vector2::new(a, 0.01),
        psi: 0.3,
    });
    let mut states = start;
    let mut out = [FingerStep::default(); 3];
    let screw = ScrewMotion::screw(
        nalgebra::Point3::new(0.001, 0.0, 0.0),
        Vector3::z_axis(),
        0.5,
        -0.04,
        0.5,
        Profile::Quintic,
    );
    let p0 = pose(Vector3::new(0.0, 0.0, 0.1), rot(Vector3::x(), 0.2));
    let traj = ScrewTrajectory {
        motion: &screw,
        start: p0,
    };
    let h = 1e-3;
    for k in 0..500 {
        rk4_rolling_step(&fingers, &mut states, &traj, k as f64 * h, h, &mut out).unwrap();
    }
    let p_end = screw.end_pose(&p0);
    for i in 0..3 {
        assert!((states[i].eta_f - start[i].eta_f).norm() <= 1e-12);
        assert!((states[i].eta_o - start[i].eta_o).norm() <= 1e-12);
        assert!(wrap_angle(states[i].psi - start[i].psi).abs() <= 1e-12);
        let rigid = p_end * fingertip_pose(&tip, &side, &Pose::identity(), &start[i]).unwrap();
        let got = out[i].tip_pose;
        assert!((got.translation.vector - rigid.translation.vector).norm() <= 1e-12);
        assert!(got.rotation.angle_to(&rigid.rotation) <= 1e-12);
        // The tip's twist is the object's rigid velocity at the tip origin.
        let (_, v) = traj.at(0.5);
        let want = v.point_velocity(&(got.translation.vector - p_end.translation.vector));
        assert!((out[i].tip_twist.linear - want).norm() <= 1e-12);
    }
}

/// Integrates a tip of radius `r_tip` sliding at `slide_o` (C_o axes) over `obj`
/// at rest, the tip keeping its orientation (`TipConstraint::Fixed`: no rolling),
/// from `s0` for `n` steps of `h`; the last step's output.
fn slide_at_rest(
    obj: &dyn Surface,
    r_tip: f64,
    s0: ContactState,
    slide_o: Vector2<f64>,
    n: usize,
    h: f64,
) -> (FingerStep, Pose) {
    let tip = Sphere::new(r_tip).unwrap();
    let fingers = [Finger {
        tip: &tip,
        object: obj,
        motion: FingerMotion::sliding(TipConstraint::Fixed, slide_o),
    }];
    let start = fingertip_pose(&tip, obj, &Pose::identity(), &s0).unwrap();
    let mut states = [s0];
    let mut out = [FingerStep::default()];
    let rest = AtRest(Pose::identity());
    for k in 0..n {
        rk4_rolling_step(&fingers, &mut states, &rest, k as f64 * h, h, &mut out).unwrap();
    }
    (out[0], start)
}

/// A fingertip (R = 10 mm) sliding without rolling along a generator of a cylinder
/// (radius 20 mm) at 5 mm/s for 2 s: the contact moves 10 mm along z and nowhere
/// else, the tip point and ψ stay (the generator is straight, K_o = 0 along it, and
/// T = 0: the Karlsruhe paper §3.4, Montana §2). Closed form, tolerance 1e-9 m.
#[test]
fn slide_along_a_cylinder_generator_goes_speed_times_time() {
    let side = CylinderSide::new(0.02, 0.1, false).unwrap();
    let s0 = ContactState {
        eta_f: Vector2::new(0.2, 0.1),
        eta_o: Vector2::new(0.3, -0.01),
        psi: 0.4,
    };
    let (o, start) = slide_at_rest(&side, 0.01, s0, Vector2::new(0.0, 0.005), 200, 0.01);
    assert!(
        (o.state.eta_o.y - (-0.01 + 0.010)).abs() <= 1e-9,
        "{:?}",
        o.state
    );
    assert!((o.state.eta_o.x - 0.3).abs() <= 1e-12);
    assert!((o.state.eta_f - s0.eta_f).norm() <= 1e-12);
    assert!((o.state.psi - 0.4).abs() <= 1e-12);
    let moved = o.tip_pose.translation.vector - start.translation.vector;
    assert!(
        (moved - Vector3::new(0.0, 0.0, 0.010)).norm() <= 1e-9,
        "{moved}"
    );
    assert!(o.residual <= 1e-12);
}

/// A fingertip (R = 10 mm) sliding east without rolling along the equator of a
/// sphere (ρ = 30 mm) at 4 mm/s for 3 s: its centre goes round the circle of radius
/// ρ + R, so the contact's longitude is v t / (ρ + R) = 0.3 rad, its latitude stays
/// 0, and ψ stays (T_o = T_f = 0 on both equators). Closed form, tolerance 1e-9 m.
#[test]
fn slide_round_a_sphere_equator_follows_the_circle() {
    let (rho, r, v, t) = (0.03, 0.01, 0.004, 3.0);
    let ball = Sphere::new(rho).unwrap();
    let s0 = ContactState {
        eta_f: Vector2::new(0.0, 0.0),
        eta_o: Vector2::new(0.0, 0.0),
        psi: 0.0,
    };
    let (o, start) = slide_at_rest(&ball, r, s0, Vector2::new(v, 0.0), 300, 0.01);
    let phi = v * t / (rho + r);
    assert!((o.state.eta_o.x - phi).abs() * rho <= 1e-9, "{:?}", o.state);
    assert!(o.state.eta_o.y.abs() * rho <= 1e-9);
    assert!((o.state.psi - s0.psi).abs() <= 1e-9);
    let p = rho * Vector3::new(phi.cos(), phi.sin(), 0.0);
    assert!((o.point - p).norm() <= 1e-9, "{} vs {p}", o.point);
    let centre = (rho + r) * Vector3::new(phi.cos(), phi.sin(), 0.0);
    assert!((o.tip_pose.translation.vector - centre).norm() <= 1e-9);
    // No rolling: the tip keeps its orientation.
    assert!(o.tip_pose.rotation.angle_to(&start.rotation) <= 1e-9);
}

/// `slide_o` given in C_o is the slip −R(ψ)ᵀ… of L_f: the same step as the
/// equivalent `slip`, at any ψ (the two frames' relation, the Karlsruhe paper §3.4).
#[test]
fn slide_in_object_frame_is_the_equivalent_tip_frame_slip() {
    let m = FingerMotion::sliding(TipConstraint::Fixed, Vector2::new(0.003, -0.001));
    for psi in [0.0, 0.7, -2.1, 3.0] {
        let s = m.slip_at(psi);
        // Back to C_o: the object relative to the tip is −slide_o there.
        let (sn, cs) = f64::sin_cos(psi);
        let back = Vector2::new(s.x * cs - s.y * sn, -s.x * sn - s.y * cs);
        assert!((back + m.slide_o).norm() <= 1e-15, "{psi}: {back}");
    }
}

/// The rolling step with geometry kept from the step before (and, for one finger,
/// kept at another η, which it must ignore) equals the step without, bit for bit:
/// three hemisphere tips on a turning cylinder, 200 steps, the tip coordinates
/// nudged by one ulp between steps on alternate steps (as the hand's projection
/// moves them), so that the kept tip geometry is stale there.
#[test]
fn kept_geometry_gives_the_same_steps_bit_for_bit() {
    let tip = Hemisphere::new(0.01).unwrap();
    let side = CylinderSide::new(0.02, 0.05, false).unwrap();
    let motion = FingerMotion::sliding(
        TipConstraint::Angular(Vector3::new(0.0, 0.1, 0.0)),
        Vector2::new(0.001, -0.002),
    );
    let fingers = [0, 1, 2].map(|_| Finger {
        tip: &tip,
        object: &side,
        motion,
    });
    let start = [0.0, 2.0 * PI / 3.0, -2.0 * PI / 3.0].map(|a| ContactState {
        eta_f: Vector2::new(0.01, -0.02),
        eta_o: Vector2::new(a, 0.01),
        psi: 0.3,
    });
    let obj = move |t: f64| {
        (
            pose(Vector3::new(0.0, 0.0, 0.01 * t), rot(Vector3::z(), 1.5 * t)),
            Twist::new(Vector3::new(0.0, 0.0, 0.01), Vector3::new(0.0, 0.0, 1.5)),
        )
    };
    let (mut plain, mut with) = (start, start);
    let mut out_plain = [FingerStep::default(); 3];
    let mut out_with = [FingerStep::default(); 3];
    let mut kept = [(None, None); 3];
    let h = 1e-3;
    for k in 0..200 {
        let t = k as f64 * h;
        rk4_rolling_step(&fingers, &mut plain, &obj, t, h, &mut out_plain).unwrap();
        rk4_rolling_step_kept(&fingers, &mut with, &kept, &obj, t, h, &mut out_with).unwrap();
        assert_eq!(out_plain, out_with, "step {k}");
        for (i, o) in out_with.iter().enumerate() {
            // The kept geometry is the surfaces' at the end state.
            let gf = tip.geometry(&o.state.eta_f).unwrap();
            let go = side.geometry(&o.state.eta_o).unwrap();
            assert_eq!(o.tip_geometry.unwrap().geometry, gf);
            assert_eq!(o.object_geometry.unwrap().geometry, go);
            kept[i] = (o.tip_geometry, o.object_geometry);
        }
        // Finger 1 keeps another finger's geometry: another η, ignored.
        kept[1] = kept[2];
        if k % 2 == 0 {
            for s in plain.iter_mut().chain(with.iter_mut()) {
                s.eta_f.x = f64::from_bits(s.eta_f.x.to_bits() + 1);
            }
        }
    }
}
