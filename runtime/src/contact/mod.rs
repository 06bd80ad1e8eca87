//! Contacts: contact models P / PF / SF with their wrench bases Q_i (seed 003 §4.1),
//! and the rolling and slipping contact kinematics (seed 003 §3.2–3.3, seed 004 §2).

mod model;

pub use model::{frame_from_normal, Contact, ContactModel};
