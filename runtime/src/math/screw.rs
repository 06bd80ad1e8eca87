//! Screw motions of the object (the Karlsruhe paper §3.1): a rotation by φ(t) about the axis
//! `p + u·t` combined with a translation s(t) along the unit vector `a`. Pose and
//! velocity are closed form at every time; nothing is finite-differenced.
//! Translations (φ = 0) and rotations (s = 0) are special cases.

use super::{Pose, Profile, Twist};
use nalgebra::{Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// An elementary object motion from its start pose, timed by a profile.
#[derive(Debug, Clone, PartialEq)]
pub struct ScrewMotion {
    /// A point on the rotation axis (world, m).
    pub axis_point: Point3<f64>,
    /// Unit direction `u` of the rotation axis (world).
    pub axis: Unit<Vector3<f64>>,
    /// Total rotation angle φ_max (rad).
    pub angle: f64,
    /// Unit direction `a` of the translation (world).
    pub direction: Unit<Vector3<f64>>,
    /// Total translation s_max along `a` (m).
    pub distance: f64,
    /// Duration T (s), > 0.
    pub duration: f64,
    /// How φ(t)/φ_max = s(t)/s_max = σ(t/T) progresses.
    pub profile: Profile,
}

impl ScrewMotion {
    /// A pure translation by `v` (world, m) in `duration` seconds.
    pub fn translation(v: Vector3<f64>, duration: f64, profile: Profile) -> Self {
        let (direction, distance) = match Unit::try_new_and_get(v, 1e-300) {
            Some((d, n)) => (d, n),
            None => (Vector3::z_axis(), 0.0),
        };
        Self {
            axis_point: Point3::origin(),
            axis: Vector3::z_axis(),
            angle: 0.0,
            direction,
            distance,
            duration,
            profile,
        }
    }

    /// A pure rotation by `angle` about the axis through `point` along `axis`.
    pub fn rotation(
        point: Point3<f64>,
        axis: Unit<Vector3<f64>>,
        angle: f64,
        duration: f64,
        profile: Profile,
    ) -> Self {
        Self {
            axis_point: point,
            axis,
            angle,
            direction: axis,
            distance: 0.0,
            duration,
            profile,
        }
    }

    /// A screw about `axis` through `point`: rotation `angle`, advance `distance` along the axis.
    pub fn screw(
        point: Point3<f64>,
        axis: Unit<Vector3<f64>>,
        angle: f64,
        distance: f64,
        duration: f64,
        profile: Profile,
    ) -> Self {
        Self {
            axis_point: point,
            axis,
            angle,
            direction: axis,
            distance,
            duration,
            profile,
        }
    }

    fn tau(&self, t: f64) -> f64 {
        if self.duration > 0.0 {
            t / self.duration
        } else {
            1.0
        }
    }

    /// The object pose at time `t` ∈ [0, T] of the motion, from its pose `start` at t = 0:
    /// `p(t) = p + R(u, φ)(p₀ − p) + s·a`, `R(t) = R(u, φ) R₀`.
    pub fn pose_at(&self, start: &Pose, t: f64) -> Pose {
        let sigma = self.profile.position(self.tau(t));
        let rot = UnitQuaternion::from_axis_angle(&self.axis, self.angle * sigma);
        let p0 = start.translation.vector - self.axis_point.coords;
        let p = self.axis_point.coords
            + rot * p0
            + self.direction.into_inner() * (self.distance * sigma);
        Pose::from_parts(Translation3::from(p), rot * start.rotation)
    }

    /// The object velocity at time `t`: `linear` is the velocity of the object's
    /// origin (centre of mass) and `angular` its angular velocity, both in world axes:
    /// `ω = φ̇ u`, `v = ω × (p_o − p) + ṡ a`.
    pub fn velocity_at(&self, start: &Pose, t: f64) -> Twist {
        self.motion_at(start, t).1
    }

    /// [`ScrewMotion::pose_at`] and [`ScrewMotion::velocity_at`] at once, the pose
    /// evaluated once for both.
    pub fn motion_at(&self, start: &Pose, t: f64) -> (Pose, Twist) {
        let pose = self.pose_at(start, t);
        if self.duration <= 0.0 {
            return (pose, Twist::zero());
        }
        let dsigma = self.profile.velocity(self.tau(t)) / self.duration;
        let w = self.axis.into_inner() * (self.angle * dsigma);
        let r = pose.translation.vector - self.axis_point.coords;
        let twist = Twist::new(
            w.cross(&r) + self.direction.into_inner() * (self.distance * dsigma),
            w,
        );
        (pose, twist)
    }

    /// The end pose of the motion.
    pub fn end_pose(&self, start: &Pose) -> Pose {
        self.pose_at(start, self.duration)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> Pose {
        Pose::from_parts(
            Translation3::new(0.01, 0.02, -0.15),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        )
    }

    fn screw() -> ScrewMotion {
        ScrewMotion::screw(
            Point3::new(0.0, 0.01, 0.0),
            Unit::new_normalize(Vector3::new(0.2, 0.1, 1.0)),
            std::f64::consts::FRAC_PI_2,
            0.004,
            3.0,
            Profile::Quintic,
        )
    }

    #[test]
    fn screw_pose_closed_form_at_the_end() {
        let m = screw();
        let end = m.end_pose(&start());
        let rot = UnitQuaternion::from_axis_angle(&m.axis, m.angle);
        let expect = m.axis_point.coords
            + rot * (start().translation.vector - m.axis_point.coords)
            + m.axis.into_inner() * m.distance;
        assert!((end.translation.vector - expect).norm() < 1e-15);
        assert!(end.rotation.angle_to(&(rot * start().rotation)) < 1e-12);
        // A point on the axis only advances along it.
        let on_axis = Pose::from_parts(
            Translation3::from(m.axis_point.coords),
            UnitQuaternion::identity(),
        );
        let moved = m.end_pose(&on_axis).translation.vector - m.axis_point.coords;
        assert!((moved - m.axis.into_inner() * m.distance).norm() < 1e-15);
    }

    #[test]
    fn velocity_matches_finite_differences_of_pose() {
        let m = screw();
        let s = start();
        for &t in &[0.3, 1.0, 1.5, 2.2, 2.9] {
            let h = 1e-6;
            let a = m.pose_at(&s, t - h);
            let b = m.pose_at(&s, t + h);
            let v_fd = (b.translation.vector - a.translation.vector) / (2.0 * h);
            let w_fd = (b.rotation * a.rotation.inverse()).scaled_axis() / (2.0 * h);
            let tw = m.velocity_at(&s, t);
            assert!(
                (tw.linear - v_fd).norm() < 1e-8 * (1.0 + v_fd.norm()),
                "v at {t}"
            );
            assert!(
                (tw.angular - w_fd).norm() < 1e-8 * (1.0 + w_fd.norm()),
                "w at {t}"
            );
        }
    }

    #[test]
    fn translation_moves_by_the_vector() {
        let v = Vector3::new(0.0, 0.0, -0.05);
        let m = ScrewMotion::translation(v, 2.0, Profile::Trapezoid);
        let end = m.end_pose(&start());
        assert!((end.translation.vector - start().translation.vector - v).norm() < 1e-15);
        assert!(end.rotation.angle_to(&start().rotation) < 1e-15);
    }
}
