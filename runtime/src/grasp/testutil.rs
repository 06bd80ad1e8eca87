//! Grasps the grasp module's tests share: a PF tripod on a sphere's equator and a
//! frictionless pair of opposed fingers.

use crate::contact::{Contact, ContactModel};
use nalgebra::Vector3;

/// Three PF contacts on a sphere of radius 30 mm, 120° apart in the equator,
/// inward normals, μ = 0.5, named c1–c3.
pub fn tripod() -> Vec<Contact> {
    (0..3)
        .map(|i| {
            let a = i as f64 * 2.0 * std::f64::consts::PI / 3.0;
            let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.03;
            Contact::new(format!("c{}", i + 1), p, -p, ContactModel::PF, 0.5)
        })
        .collect()
}

/// Two frictionless (P) fingers opposed on the x axis at ±30 mm, named a and b.
pub fn frictionless_pair() -> Vec<Contact> {
    vec![
        Contact::new(
            "a",
            Vector3::x() * 0.03,
            -Vector3::x(),
            ContactModel::P,
            0.0,
        ),
        Contact::new(
            "b",
            -Vector3::x() * 0.03,
            Vector3::x(),
            ContactModel::P,
            0.0,
        ),
    ]
}
