//! What a physics backend needs of a hand beyond its kinematics: each joint's servo
//! gains (a joint PD on the planned trajectory) and, for links the hand leaves
//! massless, plausible masses (docs/running.md "The physical model", "The fingers").
//!
//! Gains. A joint's [`JointGains`] are the hand's when it gives them
//! ([`Joint::gains`](super::Joint)); the default makes the fingertip about as stiff
//! as the rapier backend's fingertip spring, [`TIP_STIFFNESS_N_M`]: for a revolute
//! joint `kp = k_tip · d²`, `d` the distance of the tip centre from the joint's axis
//! with the finger in its neutral configuration (a prismatic joint: `kp = k_tip`),
//! and `kd = kp · T_d` with the damping time [`DAMPING_TIME_S`]: the tip's spring
//! damped as a dashpot of k_tip · T_d = 20 N·s/m. The physics backend integrates
//! the PD implicitly (a multibody joint motor), so no gain is too high for its step;
//! the damping is what keeps a held object's rocking on its fingertips from ringing
//! (the peg of `examples/peg_in_hole.dex` rocked ±0.4° at 4 Hz on critically damped
//! joints, more than its hole's 0.2 mm clearance allows).
//!
//! Masses. A link without mass (script hands carry none) becomes a uniform rod from
//! its joint to the next joint (the last link: to the tip centre) of
//! [`ROD_KG_PER_M`], at least [`MIN_LINK_KG`], and the last link carries the
//! fingertip, a point mass of [`TIP_KG`] at the tip centre. These are the
//! assumptions of the runtime's Karlsruhe preset (30/60/50 g rods for 20/55/54 mm
//! links, a 10 g tip: about 1.1 kg/m, `HandModel::karlsruhe`), made a rule.

use nalgebra::Vector3;

use super::kinematics::chain;
use super::model::{FingerModel, JointKind, LinkInertia};

/// The fingertip stiffness the default gains aim at (N/m).
pub const TIP_STIFFNESS_N_M: f64 = 2000.0;
/// The default gains' `kd / kp` (s).
pub const DAMPING_TIME_S: f64 = 0.01;
/// Linear density of a link that has no mass (kg/m).
pub const ROD_KG_PER_M: f64 = 1.1;
/// Smallest mass of a link that has no mass (kg).
pub const MIN_LINK_KG: f64 = 0.005;
/// Mass of the fingertip of a hand whose links have no mass (kg).
pub const TIP_KG: f64 = 0.010;

/// A joint's PD gains: τ = kp (q_d − q) + kd (q̇_d − q̇).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGains {
    /// Position gain (N·m/rad, or N/m for a prismatic joint).
    pub kp: f64,
    /// Velocity gain (N·m·s/rad, or N·s/m).
    pub kd: f64,
}

/// `finger` with every massless link given the rod mass of the module doc.
pub fn with_default_masses(finger: &FingerModel) -> FingerModel {
    let mut out = finger.clone();
    let n = out.dof();
    if out.joints.iter().any(|j| j.inertia.mass > 0.0) {
        return out;
    }
    for i in 0..n {
        // The link's extent in its own frame: to the next joint frame, or the tip.
        let end = if i + 1 < n {
            out.joints[i + 1].offset.translation.vector
        } else {
            out.tip.offset.translation.vector
        };
        let mass = (ROD_KG_PER_M * end.norm()).max(MIN_LINK_KG);
        let mut inertia = LinkInertia::rod(mass, end);
        if i + 1 == n {
            inertia = inertia.combine(&LinkInertia::point_masses(&[(TIP_KG, end)]));
        }
        out.joints[i].inertia = inertia;
    }
    out
}

/// The gains of each joint of `finger` (its own, or the default of the module doc;
/// `finger` should carry masses, see [`with_default_masses`]).
pub fn gains(finger: &FingerModel) -> Vec<JointGains> {
    let k = chain(finger, &finger.neutral());
    let tip = k.tip.translation.vector;
    finger
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            if let Some(g) = j.gains {
                return g;
            }
            let kp = match j.kind {
                JointKind::Revolute => {
                    let r = tip - k.origins[i];
                    let d: Vector3<f64> = r - k.axes[i] * k.axes[i].dot(&r);
                    TIP_STIFFNESS_N_M * d.norm_squared().max(1e-6)
                }
                JointKind::Prismatic => TIP_STIFFNESS_N_M,
            };
            JointGains {
                kp,
                kd: kp * DAMPING_TIME_S,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::HandModel;

    /// The Karlsruhe preset's default gains: kp = 2000 N/m times the squared
    /// distances of the straight finger's tip from the axes (129, 109, 54 mm).
    #[test]
    fn default_gains_make_the_tip_about_2000_n_per_m() {
        let h = HandModel::karlsruhe();
        let g = gains(&h.fingers()[0]);
        let d = [0.129, 0.109, 0.054];
        for (gi, di) in g.iter().zip(d) {
            assert!((gi.kp - 2000.0 * di * di).abs() < 1e-6, "{g:?}");
            assert!((gi.kd - gi.kp * 0.01).abs() < 1e-9, "{g:?}");
        }
    }

    /// A massless finger gets 1.1 kg/m rods and a 10 g tip.
    #[test]
    fn massless_links_get_rods() {
        let mut f = HandModel::karlsruhe().fingers()[0].clone();
        for j in &mut f.joints {
            j.inertia = LinkInertia::zero();
        }
        let f = with_default_masses(&f);
        let m: Vec<f64> = f.joints.iter().map(|j| j.inertia.mass).collect();
        assert!((m[0] - 0.022).abs() < 1e-12, "{m:?}");
        assert!((m[1] - 0.0605).abs() < 1e-12, "{m:?}");
        assert!((m[2] - (0.0594 + 0.010)).abs() < 1e-12, "{m:?}");
    }
}
