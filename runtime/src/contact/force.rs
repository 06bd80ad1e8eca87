//! The force one contact transmits to the object (the Karlsruhe paper §4.1, Barkat & Lallemand 1994 §2):
//! its contact-frame components, the force vector in the grasp's frame and its
//! reserve to the contact's cone, as every grasp solver reports it.

use super::model::{Contact, ContactModel};
use crate::math::Pose;
use nalgebra::Vector3;

/// The force of one finger on the object at one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Contact frame (origin at the contact point, z = inward normal, x/y tangent),
    /// in the grasp's frame (object or gripper).
    pub frame: Pose,
    /// Normal component f_n (N), positive = pushing the object.
    pub normal: f64,
    /// Tangential components `(f_x, f_y)` along the frame's x and y axes (N).
    pub tangential: [f64; 2],
    /// Tangential magnitude |f_t| (N).
    pub tangential_norm: f64,
    /// Torsional moment m_n about the normal (N·m, SF only, else 0).
    pub torsion: f64,
    /// The force as a vector in the grasp's frame (N).
    pub vector: Vector3<f64>,
    /// Reserve to the contact's cone, [`Contact::cone_margin`] (N). Negative = outside.
    pub cone_margin: f64,
}

impl ContactForce {
    /// The force of contact `c` with contact-frame components `f` (its model's
    /// `dof` entries: `f_n` for P, `(f_x, f_y, f_n)` for PF, SF adds `m_n`).
    pub fn new(c: &Contact, f: &[f64]) -> Self {
        Self::in_frame(c.frame, c.model, c.mu, c.mu_torsion, f)
    }

    /// The force with components `f` of a `model` contact with coefficients μ, γ
    /// whose frame is `frame`.
    pub fn in_frame(frame: Pose, model: ContactModel, mu: f64, mu_torsion: f64, f: &[f64]) -> Self {
        let (normal, tangential_norm, torsion) = model.split(f);
        let (tangential, local) = match model {
            ContactModel::P => ([0.0, 0.0], Vector3::new(0.0, 0.0, f[0])),
            ContactModel::PF | ContactModel::SF => ([f[0], f[1]], Vector3::new(f[0], f[1], f[2])),
        };
        Self {
            frame,
            normal,
            tangential,
            tangential_norm,
            torsion,
            vector: frame.rotation * local,
            cone_margin: model.cone_margin_of(normal, tangential_norm, torsion, mu, mu_torsion),
        }
    }

    /// The cone angle arctan(|f_t| / f_n) (rad), Barkat & Lallemand 1994 eq. 24.
    pub fn cone_angle(&self) -> f64 {
        self.tangential_norm.atan2(self.normal)
    }
}
