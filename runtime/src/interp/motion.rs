//! Planned object motions of a move (the Karlsruhe paper §3.1): the motion specs of a checked
//! program (`translate`, `rotate`, `screw`, `to`, `circle`, `path`) turned into
//! closed-form trajectories with exact velocities, timed by `in T` or `at speed`.

use super::error::RunError;
use crate::contact::Trajectory;
use crate::math::{Pose, Profile, ScrewMotion, Twist};
use dexl_lang::program::{Motion, ProfileKind, Span, Timing};
use dexl_lang::run_error::RunCode;
use nalgebra::{Point3, Translation3, Unit, Vector3};

/// The object's planned motion over one move, from its start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedMotion {
    start: Pose,
    kind: MotionKind,
    duration: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum MotionKind {
    /// One screw motion (translations and rotations included).
    Screw(ScrewMotion),
    /// The origin runs around a circle, orientation fixed; the angle swept,
    /// 2π·freq·T, follows the move's profile like every other motion.
    Circle {
        center: Vector3<f64>,
        e1: Vector3<f64>,
        e2: Vector3<f64>,
        radius: f64,
        sweep: f64,
        profile: Profile,
    },
    /// Screw segments one after the other, each from the previous end pose.
    Path(Vec<(Pose, ScrewMotion, f64)>),
}

/// The runtime's velocity profile for a program's.
pub fn profile_of(p: ProfileKind) -> Profile {
    match p {
        ProfileKind::Quintic => Profile::Quintic,
        ProfileKind::Trapezoid => Profile::Trapezoid,
        ProfileKind::Linear => Profile::Linear,
    }
}

fn unit(v: [f64; 3], what: &str, span: Span) -> Result<Unit<Vector3<f64>>, RunError> {
    Unit::try_new(Vector3::from(v), 1e-12).ok_or_else(|| {
        RunError::new(
            RunCode::Motion,
            format!("the {what} has zero length"),
            "give a non-zero direction",
        )
        .at(span)
    })
}

/// The screw from `from` to `to`: rotation about an axis through `from`'s origin
/// and a straight translation of the origin.
fn screw_between(from: &Pose, to: &Pose, duration: f64, profile: Profile) -> ScrewMotion {
    let dq = to.rotation * from.rotation.inverse();
    let (axis, angle) = dq.axis_angle().unwrap_or((Vector3::z_axis(), 0.0));
    let d = to.translation.vector - from.translation.vector;
    let (direction, distance) =
        Unit::try_new_and_get(d, 1e-300).unwrap_or((Vector3::z_axis(), 0.0));
    ScrewMotion {
        axis_point: Point3::from(from.translation.vector),
        axis,
        angle,
        direction,
        distance,
        duration,
        profile,
    }
}

impl PlannedMotion {
    /// Plans `motion` from `start`, timed by `timing`.
    pub fn new(
        motion: &Motion,
        timing: &Timing,
        profile: ProfileKind,
        start: &Pose,
        span: Span,
    ) -> Result<Self, RunError> {
        let profile = profile_of(profile);
        let origin = start.translation.vector;
        // Path length of the origin and rotation angle, for `at speed`.
        let (length, angle) = match motion {
            Motion::Translate { displacement_m } => (Vector3::from(*displacement_m).norm(), 0.0),
            Motion::Rotate {
                angle_rad,
                axis,
                about_m,
            } => {
                let r = about_m.map_or(0.0, |p| {
                    let a = Vector3::from(*axis).normalize();
                    let d = origin - Vector3::from(p);
                    (d - a * a.dot(&d)).norm()
                });
                (r * angle_rad.abs(), angle_rad.abs())
            }
            Motion::Screw {
                distance_m,
                angle_rad,
                ..
            } => (distance_m.abs(), angle_rad.abs()),
            Motion::To { pose } => {
                let t = pose.to_pose();
                (
                    (t.translation.vector - origin).norm(),
                    start.rotation.angle_to(&t.rotation),
                )
            }
            Motion::Circle { radius_m, .. } => (2.0 * std::f64::consts::PI * radius_m, 0.0),
            Motion::Path { poses } => {
                let mut prev = *start;
                let mut l = 0.0;
                let mut a = 0.0;
                for p in poses {
                    let p = p.to_pose();
                    l += (p.translation.vector - prev.translation.vector).norm();
                    a += prev.rotation.angle_to(&p.rotation);
                    prev = p;
                }
                (l, a)
            }
        };
        let duration = match *timing {
            Timing::Duration { duration_s } => duration_s,
            Timing::LinearSpeed { speed_m_s } => length / speed_m_s,
            Timing::AngularSpeed { speed_rad_s } => angle / speed_rad_s,
        };
        if !(duration.is_finite() && duration > 0.0) {
            return Err(RunError::new(
                RunCode::Motion,
                format!("this move would take {duration} s"),
                "a move must have a positive, finite duration: check its speed and its length",
            )
            .at(span));
        }
        let kind =
            match motion {
                Motion::Translate { displacement_m } => MotionKind::Screw(
                    ScrewMotion::translation(Vector3::from(*displacement_m), duration, profile),
                ),
                Motion::Rotate {
                    axis,
                    angle_rad,
                    about_m,
                } => MotionKind::Screw(ScrewMotion::rotation(
                    Point3::from(about_m.map_or(origin, Vector3::from)),
                    unit(*axis, "rotation axis", span)?,
                    *angle_rad,
                    duration,
                    profile,
                )),
                Motion::Screw {
                    axis,
                    point_m,
                    angle_rad,
                    distance_m,
                } => MotionKind::Screw(ScrewMotion::screw(
                    Point3::from(point_m.map_or(origin, Vector3::from)),
                    unit(*axis, "screw axis", span)?,
                    *angle_rad,
                    *distance_m,
                    duration,
                    profile,
                )),
                Motion::To { pose } => {
                    MotionKind::Screw(screw_between(start, &pose.to_pose(), duration, profile))
                }
                Motion::Circle {
                    center_m,
                    radius_m,
                    normal,
                    frequency_hz,
                } => {
                    let n = unit(*normal, "circle normal", span)?.into_inner();
                    let c = Vector3::from(*center_m);
                    let r0 = origin - c;
                    let in_plane = r0 - n * n.dot(&r0);
                    let off = (in_plane.norm() - radius_m).abs() + n.dot(&r0).abs();
                    if off > 1e-6 {
                        return Err(RunError::new(
                            RunCode::Motion,
                            format!(
                                "the object is {:.3} mm off the circle it should follow",
                                off * 1e3
                            ),
                            "put the circle's centre one radius away from the object, in its plane",
                        )
                        .at(span));
                    }
                    let e1 = in_plane.normalize();
                    MotionKind::Circle {
                        center: c,
                        e1,
                        e2: n.cross(&e1),
                        radius: *radius_m,
                        sweep: 2.0 * std::f64::consts::PI * frequency_hz * duration,
                        profile,
                    }
                }
                Motion::Path { poses } if poses.is_empty() => {
                    return Err(RunError::new(
                        RunCode::Motion,
                        "this path has no poses",
                        "list at least one pose: `path [to (…) mm]`",
                    )
                    .at(span));
                }
                Motion::Path { poses } => {
                    let n = poses.len() as f64;
                    let mut prev = *start;
                    let mut segs = Vec::with_capacity(poses.len());
                    let mut t0 = 0.0;
                    for p in poses {
                        let p = p.to_pose();
                        segs.push((prev, screw_between(&prev, &p, duration / n, profile), t0));
                        t0 += duration / n;
                        prev = p;
                    }
                    MotionKind::Path(segs)
                }
            };
        Ok(Self {
            start: *start,
            kind,
            duration,
        })
    }

    /// Duration T of the move (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Pose at time `t` ∈ [0, T] of the move.
    pub fn pose(&self, t: f64) -> Pose {
        self.at(t).0
    }
}

impl Trajectory for PlannedMotion {
    fn at(&self, t: f64) -> (Pose, Twist) {
        match &self.kind {
            MotionKind::Screw(m) => m.motion_at(&self.start, t),
            MotionKind::Circle {
                center,
                e1,
                e2,
                radius,
                sweep,
                profile,
            } => {
                let tau = t / self.duration;
                let th = sweep * profile.position(tau);
                let omega = sweep * profile.velocity(tau) / self.duration;
                let (s, c) = th.sin_cos();
                let p = center + (e1 * c + e2 * s) * *radius;
                let v = (e2 * c - e1 * s) * (radius * omega);
                (
                    Pose::from_parts(Translation3::from(p), self.start.rotation),
                    Twist::new(v, Vector3::zeros()),
                )
            }
            MotionKind::Path(segs) => {
                let k = segs.iter().rposition(|(_, _, t0)| *t0 <= t).unwrap_or(0);
                let (from, m, t0) = &segs[k];
                m.motion_at(from, t - t0)
            }
        }
    }
}
