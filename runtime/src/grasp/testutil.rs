//! Grasps the grasp module's tests share: a PF tripod on a sphere's equator and
//! pairs of opposed fingers (frictionless, or of any contact model).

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

/// Two fingers of `model` with coefficient `mu` opposed on the x axis at ±30 mm,
/// pushing towards each other, named `names`.
pub fn opposed_pair(model: ContactModel, mu: f64, names: [&str; 2]) -> Vec<Contact> {
    vec![
        Contact::new(names[0], Vector3::x() * 0.03, -Vector3::x(), model, mu),
        Contact::new(names[1], -Vector3::x() * 0.03, Vector3::x(), model, mu),
    ]
}

/// Two frictionless (P) fingers opposed on the x axis at ±30 mm, named a and b.
pub fn frictionless_pair() -> Vec<Contact> {
    opposed_pair(ContactModel::P, 0.0, ["a", "b"])
}
