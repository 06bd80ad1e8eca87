//! Object stiffness for COMPLIANT_MOVE (the Karlsruhe paper §2): the object yields to the
//! environment through a 6×6 stiffness K about its centre of mass, so the pose
//! it reaches is the quasi-static equilibrium `K δ = w_env(planned ⊕ δ)`.
//!
//! The environment is a set of penetrating point contacts, each pushing the object
//! with `k_e · depth` along its normal. Newton's method on δ = (δp, δθ) with the
//! contacts' linearised stiffness `K_env = Σ k_e a aᵀ`, `a = [n; r × n]`, finds the
//! equilibrium in a few iterations even when k_e ≫ K.

use crate::math::{Pose, Wrench};
use nalgebra::{Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};

/// A penetrating contact between the object and a fixture, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvContact {
    /// Contact point (m).
    pub point: Vector3<f64>,
    /// Unit normal along which the fixture pushes the object.
    pub normal: Vector3<f64>,
    /// Penetration depth (m), ≥ 0.
    pub depth: f64,
    /// Contact stiffness k_e (N/m).
    pub stiffness: f64,
}

impl EnvContact {
    /// The force on the object (N).
    pub fn force(&self) -> Vector3<f64> {
        self.normal * (self.stiffness * self.depth.max(0.0))
    }
}

/// The total environment wrench on an object whose centre of mass is at `centre`,
/// about the centre, world axes.
pub fn env_wrench(contacts: &[EnvContact], centre: &Vector3<f64>) -> Wrench {
    env_wrench_of(contacts, centre)
}

/// [`env_wrench`] of contacts in any container (the same sum in the same order).
pub fn env_wrench_of<'a>(
    contacts: impl IntoIterator<Item = &'a EnvContact>,
    centre: &Vector3<f64>,
) -> Wrench {
    contacts.into_iter().fold(Wrench::zero(), |acc, c| {
        acc + Wrench::force_at(c.force(), &(c.point - centre))
    })
}

/// Applies a world-frame deviation δ = (δp, δθ) about the object's centre to `pose`.
pub fn displace(pose: &Pose, delta: &Vector6<f64>) -> Pose {
    let dp = Vector3::new(delta[0], delta[1], delta[2]);
    let dth = Vector3::new(delta[3], delta[4], delta[5]);
    Pose::from_parts(
        Translation3::from(pose.translation.vector + dp),
        UnitQuaternion::from_scaled_axis(dth) * pose.rotation,
    )
}

/// The outcome of a compliance solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Compliance {
    /// The pose the object reaches.
    pub pose: Pose,
    /// Its deviation from the planned pose (δp in m, δθ in rad).
    pub deviation: Vector6<f64>,
    /// The environment wrench at that pose (about the centre, world axes).
    pub env: Wrench,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Iterations in a row without a lower residual after which [`comply`] gives up
/// and returns its best iterate.
pub const STALLED: usize = 5;

/// Finds the pose near `planned` where the object stiffness `k` balances the
/// environment: `K δ = w_env`. `contacts_at(pose)` reports the penetrating contacts
/// of the object at a pose. Stops when the force residual is below `tol` N, or
/// when [`STALLED`] iterations in a row have not lowered it (a contact that jumps
/// between features from one iterate to the next, e.g. a peg tilted in a hole
/// whose plate is a compound of prisms), or after 50 iterations, returning the
/// best iterate. Without the stall test such a step ran all 50 iterations, each a
/// collision query against every prism.
pub fn comply(
    planned: &Pose,
    k: &Matrix6<f64>,
    tol: f64,
    mut contacts_at: impl FnMut(&Pose) -> Vec<EnvContact>,
) -> Compliance {
    comply_into(
        planned,
        k,
        tol,
        |p, out| *out = contacts_at(p),
        &mut Vec::new(),
    )
}

/// [`comply`] with `contacts_at(pose, out)` writing the contacts into `out`, a
/// buffer kept by the caller (`contacts`): no allocation once it has grown to the
/// largest contact count, the same iterates as `comply`.
pub fn comply_into(
    planned: &Pose,
    k: &Matrix6<f64>,
    tol: f64,
    mut contacts_at: impl FnMut(&Pose, &mut Vec<EnvContact>),
    contacts: &mut Vec<EnvContact>,
) -> Compliance {
    let mut delta = Vector6::zeros();
    let mut best: Option<(f64, Compliance)> = None;
    let mut stalled = 0;
    for it in 0..50 {
        let pose = displace(planned, &delta);
        let centre = pose.translation.vector;
        contacts_at(&pose, contacts);
        let env = env_wrench(contacts, &centre);
        let residual = env.to_vector() - k * delta;
        let rnorm = residual.norm();
        let candidate = Compliance {
            pose,
            deviation: delta,
            env,
            iterations: it + 1,
        };
        if best.as_ref().is_none_or(|(r, _)| rnorm < *r) {
            best = Some((rnorm, candidate));
            stalled = 0;
        } else {
            stalled += 1;
        }
        if rnorm <= tol || stalled >= STALLED {
            break;
        }
        let mut k_env = Matrix6::zeros();
        for c in contacts.iter().filter(|c| c.depth > 0.0) {
            let r = c.point - centre;
            let a = Vector6::from_iterator(
                c.normal
                    .iter()
                    .copied()
                    .chain(r.cross(&c.normal).iter().copied()),
            );
            k_env += a * a.transpose() * c.stiffness;
        }
        let Some(step) = (k + k_env).lu().solve(&residual) else {
            break;
        };
        delta += step;
    }
    // `best` is set in the first iteration, which always runs.
    best.map(|(_, c)| c).expect("at least one iteration")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A floor z = 0 touching a peg whose bottom face is 30 mm below its centre.
    fn floor(pose: &Pose) -> Vec<EnvContact> {
        let bottom = pose.translation.vector.z - 0.03;
        if bottom >= 0.0 {
            return vec![];
        }
        vec![EnvContact {
            point: Vector3::new(pose.translation.vector.x, pose.translation.vector.y, 0.0),
            normal: Vector3::z(),
            depth: -bottom,
            stiffness: 1e6,
        }]
    }

    /// A contact that jumps with every query (as the deepest prism of a plate does
    /// for a peg tilted in its hole) never lets the residual reach the tolerance:
    /// the search gives up after the first iterate plus [`STALLED`] that do not
    /// improve on the best (it ran all 50 before, each a collision query).
    #[test]
    fn a_jumping_contact_stops_the_search_when_it_stalls() {
        let k = Matrix6::from_diagonal(&Vector6::new(200.0, 200.0, 2000.0, 0.05, 0.05, 0.05));
        let mut calls = 0usize;
        let c = comply(&Pose::translation(0.0, 0.0, 0.0), &k, 1e-9, |_| {
            calls += 1;
            // A 1 mm deep contact whose normal alternates between +x and +y.
            let normal = if calls % 2 == 0 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            vec![EnvContact {
                point: Vector3::zeros(),
                normal,
                depth: 1e-3 * calls as f64,
                stiffness: 1e6,
            }]
        });
        assert!(calls < 50, "{calls} queries");
        assert!(
            calls <= c.iterations + STALLED,
            "{calls} queries, best at {}",
            c.iterations
        );
    }

    #[test]
    fn springs_in_series_share_the_penetration() {
        // Planned 1 mm into the floor; K = 2 N/mm in z: δ = k_e/(k_e+K)·1 mm.
        let k = Matrix6::from_diagonal(&Vector6::new(200.0, 200.0, 2000.0, 0.05, 0.05, 0.05));
        let planned = Pose::translation(0.0, 0.0, 0.029);
        let c = comply(&planned, &k, 1e-9, floor);
        let expect = 0.001 * 1e6 / (1e6 + 2000.0);
        assert!(
            (c.deviation[2] - expect).abs() < 1e-12,
            "{}",
            c.deviation[2]
        );
        // The environment force equals the spring force.
        assert!((c.env.force.z - 2000.0 * c.deviation[2]).abs() < 1e-6);
        assert!(c.iterations <= 5);
    }

    #[test]
    fn free_space_leaves_the_plan_unchanged() {
        let k = Matrix6::identity() * 100.0;
        let planned = Pose::translation(0.0, 0.0, 0.1);
        let c = comply(&planned, &k, 1e-12, floor);
        assert_eq!(c.deviation, Vector6::zeros());
        assert_eq!(c.iterations, 1);
    }

    #[test]
    fn off_centre_contact_tilts_the_object() {
        // A contact 10 mm off the centre line also produces a moment.
        let k = Matrix6::from_diagonal(&Vector6::new(1e3, 1e3, 1e3, 1.0, 1.0, 1.0));
        let planned = Pose::translation(0.0, 0.0, 0.0299);
        let c = comply(&planned, &k, 1e-9, |p: &Pose| {
            let mut cs = floor(p);
            for c in &mut cs {
                c.point.x += 0.01;
            }
            cs
        });
        // Moment about y from a +z force at +x is negative.
        assert!(c.env.moment.y < 0.0);
        let balance = c.env.to_vector() - k * c.deviation;
        assert!(balance.norm() < 1e-9);
    }
}
