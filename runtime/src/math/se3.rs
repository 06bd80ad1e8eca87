//! SE(3) types: `Pose` (nalgebra isometry), `Twist` and `Wrench` with their
//! adjoint transformations (Murray, Li & Sastry conventions, as in Murray 1989 §2).

use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3, Vector6};

/// A rigid transformation: rotation then translation, `x_world = R x_local + p`.
pub type Pose = Isometry3<f64>;

/// The skew-symmetric matrix `[v]×` with `hat(a) b = a × b`.
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A rigid-body velocity: `linear` is the velocity of the point at the origin of
/// the frame the twist is expressed in, `angular` the angular velocity (m/s, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Velocity of the reference point (m/s).
    pub linear: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub angular: Vector3<f64>,
}

impl Twist {
    /// The zero twist.
    pub fn zero() -> Self {
        Self::default()
    }

    /// A twist from its linear and angular parts.
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// Stacked as `[v; ω]`.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a stacked `[v; ω]`.
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            linear: Vector3::new(x[0], x[1], x[2]),
            angular: Vector3::new(x[3], x[4], x[5]),
        }
    }

    /// Velocity of the point `r` (given in the same frame as the twist).
    pub fn point_velocity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(r)
    }

    /// Expresses a twist given in frame `B` in frame `A`, where `a_from_b` maps
    /// B coordinates to A coordinates (the adjoint `Ad_{g_ab}`).
    pub fn transform(&self, a_from_b: &Pose) -> Self {
        let r = a_from_b.rotation;
        let p = a_from_b.translation.vector;
        let w = r * self.angular;
        Self {
            linear: r * self.linear + p.cross(&w),
            angular: w,
        }
    }
}

/// A force and a moment about the origin of the frame it is expressed in (N, N·m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Moment about the reference point (N·m).
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// The zero wrench.
    pub fn zero() -> Self {
        Self::default()
    }

    /// A wrench from its force and moment.
    pub fn new(force: Vector3<f64>, moment: Vector3<f64>) -> Self {
        Self { force, moment }
    }

    /// A pure force `f` acting at point `r`: moment `r × f` about the origin.
    pub fn force_at(f: Vector3<f64>, r: &Vector3<f64>) -> Self {
        Self {
            force: f,
            moment: r.cross(&f),
        }
    }

    /// Stacked as `[f; m]`.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.force.x,
            self.force.y,
            self.force.z,
            self.moment.x,
            self.moment.y,
            self.moment.z,
        )
    }

    /// From a stacked `[f; m]`.
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            force: Vector3::new(x[0], x[1], x[2]),
            moment: Vector3::new(x[3], x[4], x[5]),
        }
    }

    /// Expresses a wrench given in frame `B` in frame `A` (the co-adjoint
    /// `Ad*_{g_ba}`), moving the moment's reference point to A's origin.
    pub fn transform(&self, a_from_b: &Pose) -> Self {
        let r = a_from_b.rotation;
        let p = a_from_b.translation.vector;
        let f = r * self.force;
        Self {
            force: f,
            moment: r * self.moment + p.cross(&f),
        }
    }

    /// Euclidean norm of `[f; m]` (mixed units; use for tolerances only).
    pub fn norm(&self) -> f64 {
        self.to_vector().norm()
    }
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench::new(self.force + o.force, self.moment + o.moment)
    }
}

impl std::ops::Neg for Wrench {
    type Output = Wrench;
    fn neg(self) -> Wrench {
        Wrench::new(-self.force, -self.moment)
    }
}

/// The 6×6 wrench transformation matrix of `a_from_b`: `[f_a; m_a] = W [f_b; m_b]`.
/// A column block of the grip matrix G is `wrench_matrix(object_from_contact) Q_i`.
pub fn wrench_matrix(a_from_b: &Pose) -> Matrix6<f64> {
    let r = a_from_b.rotation.to_rotation_matrix().into_inner();
    let p = a_from_b.translation.vector;
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(hat(&p) * r));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn sample_pose() -> Pose {
        Pose::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1),
        )
    }

    #[test]
    fn wrench_transform_matches_matrix_and_keeps_power() {
        let g = sample_pose();
        let w = Wrench::new(Vector3::new(1.0, 2.0, -3.0), Vector3::new(0.5, -0.1, 0.2));
        let t = Twist::new(Vector3::new(-0.3, 0.2, 0.9), Vector3::new(0.4, 0.1, -0.6));
        let wa = w.transform(&g);
        assert!((wrench_matrix(&g) * w.to_vector() - wa.to_vector()).norm() < 1e-12);
        // Power is frame independent: <w_a, t_a> = <w_b, t_b>.
        let ta = t.transform(&g);
        let pa = wa.force.dot(&ta.linear) + wa.moment.dot(&ta.angular);
        let pb = w.force.dot(&t.linear) + w.moment.dot(&t.angular);
        assert!((pa - pb).abs() < 1e-12);
    }

    #[test]
    fn twist_transform_gives_point_velocities() {
        let g = sample_pose();
        let t = Twist::new(Vector3::new(-0.3, 0.2, 0.9), Vector3::new(0.4, 0.1, -0.6));
        let r_b = Vector3::new(0.05, 0.02, -0.01);
        let v_b = t.point_velocity(&r_b);
        let r_a = g * nalgebra::Point3::from(r_b);
        let v_a = t.transform(&g).point_velocity(&r_a.coords);
        assert!((g.rotation * v_b - v_a).norm() < 1e-12);
    }
}
