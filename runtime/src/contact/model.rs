//! Contact models of seed 003 §4.1: frictionless point (P), point with friction (PF)
//! and soft finger (SF), each a wrench basis Q_i that maps the transmitted contact
//! force components `f_i` (in the contact frame) to a wrench at the contact point.
//!
//! Contact frame convention used throughout dexl: origin at the contact point, the
//! z-axis along the **inward** object normal (the direction a finger pushes), x and y
//! spanning the tangent plane. PF forces are `(f_x, f_y, f_n)`; SF adds the moment
//! `m_n` about the normal.

use crate::math::Pose;
use nalgebra::{DMatrix, Vector3};

/// Which wrenches a contact transmits (seed 003 §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactModel {
    /// Frictionless point contact: the normal force only (1 component).
    P,
    /// Point contact with Coulomb friction: force in a cone (3 components).
    PF,
    /// Soft finger: PF plus a torsional moment about the normal (4 components).
    SF,
}

impl ContactModel {
    /// Number of transmitted force components, the column count of Q_i.
    pub fn dof(self) -> usize {
        match self {
            ContactModel::P => 1,
            ContactModel::PF => 3,
            ContactModel::SF => 4,
        }
    }

    /// Index of the normal component within this contact's force vector.
    pub fn normal_index(self) -> usize {
        match self {
            ContactModel::P => 0,
            ContactModel::PF | ContactModel::SF => 2,
        }
    }

    /// The wrench basis Q_i (6 × dof): wrench `[f; m]` at the contact point, in the
    /// contact frame, produced by the force components.
    pub fn wrench_basis(self) -> DMatrix<f64> {
        let mut q = DMatrix::zeros(6, self.dof());
        match self {
            ContactModel::P => q[(2, 0)] = 1.0,
            ContactModel::PF => {
                for i in 0..3 {
                    q[(i, i)] = 1.0;
                }
            }
            ContactModel::SF => {
                for i in 0..3 {
                    q[(i, i)] = 1.0;
                }
                q[(5, 3)] = 1.0;
            }
        }
        q
    }
}

/// One contact of a grasp, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Name for reports (the finger or contact label of the script).
    pub name: String,
    /// `object_from_contact`: contact point and frame (z = inward normal) in object coordinates.
    pub frame: Pose,
    /// Transmitted wrenches.
    pub model: ContactModel,
    /// Coulomb friction coefficient μ ≥ 0 (ignored for P).
    pub mu: f64,
    /// Torsional friction coefficient γ (m) for SF: |m_n| ≤ γ f_n.
    pub mu_torsion: f64,
}

impl Contact {
    /// A contact at `point` (object frame, m) with inward normal `normal`.
    /// The tangent axes are chosen deterministically from the normal.
    pub fn new(
        name: impl Into<String>,
        point: Vector3<f64>,
        normal: Vector3<f64>,
        model: ContactModel,
        mu: f64,
    ) -> Self {
        Self {
            name: name.into(),
            frame: frame_from_normal(point, normal),
            model,
            mu,
            mu_torsion: 0.0,
        }
    }

    /// Contact point in object coordinates.
    pub fn point(&self) -> Vector3<f64> {
        self.frame.translation.vector
    }

    /// Inward unit normal in object coordinates.
    pub fn normal(&self) -> Vector3<f64> {
        self.frame.rotation * Vector3::z()
    }

    /// The contact force `f_i` (its components in the contact frame) as a force
    /// vector in object coordinates (the torsional SF component is left out).
    pub fn force_vector(&self, f: &[f64]) -> Vector3<f64> {
        let local = match self.model {
            ContactModel::P => Vector3::new(0.0, 0.0, f[0]),
            ContactModel::PF | ContactModel::SF => Vector3::new(f[0], f[1], f[2]),
        };
        self.frame.rotation * local
    }
}

/// A contact frame at `point` whose z-axis is `normal` (normalised); x is the
/// projection of the object axis least aligned with the normal, so the choice is
/// continuous almost everywhere and reproducible.
pub fn frame_from_normal(point: Vector3<f64>, normal: Vector3<f64>) -> Pose {
    let z = normal.normalize();
    let seed = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = (seed - z * z.dot(&seed)).normalize();
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
    Pose::from_parts(
        nalgebra::Translation3::from(point),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    )
}
