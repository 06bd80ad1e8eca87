//! What a force report may claim: the constraints of the grasp force problem
//! (the Karlsruhe paper §6.1: equilibrium `G f + w = 0`, the exact Coulomb cones, the
//! soft fingers' torsional friction, the normal-force bounds and the joint torque
//! limits `|J_iᵀ f_i| ≤ τ_max`) checked on a solution, whatever method produced it.
//! A report's status is computed here from the forces it prints, never written as a
//! literal: `optimal` only when every constraint holds and the method converged.

use super::forces::EQUILIBRIUM_TOL;
use crate::contact::Contact;
use crate::grasp::{grip_map, ConstraintKind, ContactLimits};
use crate::math::Wrench;
use nalgebra::DVector;
use serde_json::{json, Value};

/// Slack on the inequality constraints, relative to the force scale of the
/// solution (the interior-point and barrier solvers stop within ~1e-9 of a face).
pub const CONSTRAINT_TOL: f64 = 1e-7;

/// The constraint a solution violates most, in its own units (N or N·m).
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The contact (finger) concerned; empty for equilibrium.
    pub contact: String,
    /// What is violated, in words.
    pub constraint: String,
    /// By how much (> 0).
    pub amount: f64,
}

/// Every constraint of the problem measured on one solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// |G f + w| (N and N·m together).
    pub residual: f64,
    /// The worst violated constraint beyond tolerance, if any.
    pub violation: Option<Violation>,
}

impl Verdict {
    /// Checks the stacked contact-frame components `f` of `contacts` against
    /// equilibrium with `w` and the cones, bounds and torque limits `limits` (one
    /// per contact; missing entries mean no bound).
    pub fn check(
        contacts: &[Contact],
        limits: &[ContactLimits],
        w: &Wrench,
        f: &DVector<f64>,
    ) -> Self {
        let (g, offsets) = grip_map(contacts);
        let wv = DVector::from_column_slice(w.to_vector().as_slice());
        let residual = if g.ncols() == f.len() {
            (&g * f + &wv).norm()
        } else {
            f64::INFINITY
        };
        let scale = f.iter().fold(1e-3_f64, |a, b| a.max(b.abs()));
        let tol = CONSTRAINT_TOL * scale;
        let mut worst: Option<Violation> = None;
        let mut note = |contact: &str, constraint: String, amount: f64| {
            if amount > tol && worst.as_ref().is_none_or(|v| amount > v.amount) {
                worst = Some(Violation {
                    contact: contact.to_string(),
                    constraint,
                    amount,
                });
            }
        };
        if residual > EQUILIBRIUM_TOL * w.norm().max(1.0) {
            note(
                "",
                "equilibrium G f + w = 0".to_string(),
                residual.max(2.0 * tol),
            );
        }
        for (i, c) in contacts.iter().enumerate() {
            let Some(fi) = offsets
                .get(i)
                .and_then(|&o| f.as_slice().get(o..o + c.model.dof()))
            else {
                continue;
            };
            let (normal, _, m_n) = c.model.split(fi);
            note(
                &c.name,
                ConstraintKind::FrictionCone.to_string(),
                -c.friction_margin(fi),
            );
            if let Some(limit) = c.torsion_limit(normal) {
                note(
                    &c.name,
                    ConstraintKind::Torsion { upper: m_n > 0.0 }.to_string(),
                    m_n.abs() - limit,
                );
            }
            let Some(l) = limits.get(i) else { continue };
            note(
                &c.name,
                ConstraintKind::MinNormal.to_string(),
                l.f_min - normal,
            );
            note(
                &c.name,
                ConstraintKind::MaxNormal.to_string(),
                normal - l.f_max,
            );
            if let Some(t) = &l.torque {
                for j in 0..t.jt.nrows().min(t.tau_max.len()) {
                    let tau: f64 = (0..t.jt.ncols().min(fi.len()))
                        .map(|k| t.jt[(j, k)] * fi[k])
                        .sum();
                    note(
                        &c.name,
                        ConstraintKind::JointTorque {
                            joint: j,
                            upper: tau > 0.0,
                        }
                        .to_string(),
                        tau.abs() - t.tau_max[j],
                    );
                }
            }
        }
        Self {
            residual,
            violation: worst,
        }
    }

    /// Whether every constraint holds to tolerance.
    pub fn holds(&self) -> bool {
        self.violation.is_none()
    }

    /// The report status of a solution with this verdict: `optimal` when every
    /// constraint holds and the method `converged`; `stopped` when the method
    /// ended short of its optimum (`stoppable`, e.g. a pattern search), or
    /// `infeasible` when the forces break a constraint.
    pub fn status(&self, converged: bool, stoppable: bool) -> &'static str {
        match (self.holds(), converged) {
            (true, true) => "optimal",
            (true, false) => "stopped",
            (false, _) if stoppable => "stopped",
            (false, _) => "infeasible",
        }
    }

    /// Writes `status`, the residual and the violation (if any) into a report.
    pub fn annotate(&self, v: &mut Value, converged: bool, stoppable: bool) {
        v["status"] = json!(self.status(converged, stoppable));
        v["equilibrium_residual"] = json!(self.residual);
        if let Some(x) = &self.violation {
            v["violation"] = json!({
                "contact": x.contact,
                "constraint": x.constraint,
                "amount": x.amount,
            });
        }
    }
}

/// The external wrench of a report, as JSON (object frame, about its origin).
pub fn wrench_json(w: &Wrench) -> Value {
    json!({
        "force_N": [w.force.x, w.force.y, w.force.z],
        "moment_N_m": [w.moment.x, w.moment.y, w.moment.z],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use nalgebra::Vector3;

    fn pair() -> Vec<Contact> {
        vec![
            Contact::new(
                "a",
                Vector3::new(0.01, 0.0, 0.0),
                -Vector3::x(),
                ContactModel::PF,
                0.5,
            ),
            Contact::new(
                "b",
                Vector3::new(-0.01, 0.0, 0.0),
                Vector3::x(),
                ContactModel::PF,
                0.5,
            ),
        ]
    }

    /// Squeezing two opposed fingers with 2 N holds a 1 N weight; pulling does not.
    #[test]
    fn a_verdict_is_computed_from_the_forces() {
        let c = pair();
        let w = Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
        // Local frames: the weight is shared as tangential force along the world z.
        let mut f = DVector::zeros(6);
        let za = c[0].frame.rotation.inverse() * Vector3::new(-2.0, 0.0, 0.5);
        let zb = c[1].frame.rotation.inverse() * Vector3::new(2.0, 0.0, 0.5);
        f.rows_mut(0, 3).copy_from(&za);
        f.rows_mut(3, 3).copy_from(&zb);
        let limits = vec![ContactLimits::default(); 2];
        let v = Verdict::check(&c, &limits, &w, &f);
        assert!(v.residual < 1e-12, "{v:?}");
        assert_eq!(v.status(true, false), "optimal");
        // Pulling: the normal components change sign; equilibrium still holds.
        let pulled = -f.clone() + {
            let mut g = DVector::zeros(6);
            g.rows_mut(0, 3)
                .copy_from(&(c[0].frame.rotation.inverse() * Vector3::new(0.0, 0.0, 1.0)));
            g.rows_mut(3, 3)
                .copy_from(&(c[1].frame.rotation.inverse() * Vector3::new(0.0, 0.0, 1.0)));
            g
        };
        let v = Verdict::check(&c, &limits, &w, &pulled);
        assert!(v.residual < 1e-12, "{v:?}");
        let x = v
            .violation
            .as_ref()
            .expect("a pulling force breaks a constraint");
        // f_n = −2 N: 2 N below the smallest normal force 0 (and 1.5 N outside the
        // cone, μ f_n − |f_t| = 0.5 · (−2) − 0.5, the lesser violation).
        assert_eq!(
            (x.contact.as_str(), x.constraint.as_str()),
            ("a", "minimum normal force")
        );
        assert!((x.amount - 2.0).abs() < 1e-12, "{x:?}");
        assert_eq!(v.status(true, false), "infeasible");
        assert_eq!(v.status(true, true), "stopped");
        // A bound of 1 N on the honest solution is broken by 1 N.
        let bounded = vec![
            ContactLimits {
                f_max: 1.0,
                ..Default::default()
            };
            2
        ];
        let v = Verdict::check(&c, &bounded, &w, &f);
        let x = v.violation.expect("over the bound");
        assert_eq!(x.constraint, "maximum normal force");
        assert!((x.amount - 1.0).abs() < 1e-12);
    }
}
