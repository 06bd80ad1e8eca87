//! The checks every step's grasp forces must pass (the Karlsruhe paper §4–6): each contact
//! inside its friction cone (and, for soft fingers, its torsional limit), normal
//! forces within the grasp's bounds, joint torques τ = J_pᵀ R f within the hand's
//! limits; each failure names the finger and says by how much. Which contacts slip
//! is the same test, read by `slip(…)` conditions on the kinematic world.

use super::error::RunError;
use super::forces::ForceSolution;
use super::grasp::GraspContact;
use super::run::Interpreter;
use crate::grasp::ContactLimits;
use dexl_lang::program::Span;
use dexl_lang::run_error::RunCode;

/// Relative slack on cone, bound and torque checks (rounding of the solvers).
pub(super) const CHECK_TOL: f64 = 1e-7;

/// The scale the slack of a solution's checks is relative to (N).
pub(super) fn scale_of(sol: &ForceSolution) -> f64 {
    sol.normal.iter().fold(1e-3_f64, |a, b| a.max(b.abs()))
}

/// Whether a contact's cone margin (N) is outside its cone, with the checks' slack.
fn out_of_cone(margin: f64, scale: f64) -> bool {
    margin < -CHECK_TOL * scale
}

/// Whether contact `c` (index `i` of `sol`) slips under the planned forces: leaves
/// its cone or, for a soft finger, its torsional limit; `scale` is [`scale_of`]`(sol)`.
pub(super) fn slips(c: &GraspContact, sol: &ForceSolution, i: usize, scale: f64) -> bool {
    out_of_cone(sol.margin[i], scale)
        || c.model
            .torsion_limit(sol.normal[i], c.mu_torsion)
            .is_some_and(|limit| torsion_slips(sol.moments[i].norm(), limit, scale, c.mu_torsion))
}

/// Whether a soft finger's torsional moment `m_n` is over its limit μ_torsion·f_n.
fn torsion_slips(m_n: f64, limit: f64, scale: f64, mu_torsion: f64) -> bool {
    m_n > limit.max(0.0) * (1.0 + CHECK_TOL) + CHECK_TOL * scale * mu_torsion
}

impl Interpreter {
    /// Cone, normal-bound and torque checks of a solution. A contact the move's
    /// condition watches for slip (`watched`) may leave its cone: that is sensed as
    /// a slip, and its error is returned as `Ok(Some(_))`, to be raised unless the
    /// condition stops the move at this step.
    pub(super) fn check_forces(
        &self,
        sol: &ForceSolution,
        limits: &[ContactLimits],
        span: Span,
        watched: &[bool],
    ) -> Result<Option<RunError>, RunError> {
        let mut slip = None;
        let g = self.grasp.as_ref().expect("active grasp");
        let scale = scale_of(sol);
        for (i, c) in g.contacts.iter().enumerate() {
            let m = sol.margin[i];
            let watched = watched.get(i).copied().unwrap_or(false);
            if out_of_cone(m, scale) {
                let e = RunError::new(
                    RunCode::GraspCone,
                    format!(
                        "`{}`'s force is {:.4} N outside its friction cone (tangential {:.4} N, μ·normal {:.4} N)",
                        c.name,
                        -m,
                        sol.tangential[i],
                        c.mu * sol.normal[i]
                    ),
                    if c.mu == 0.0 {
                        format!("`{}` has μ = 0: no squeeze gives it a tangential force; give it friction (`mu = 0.5`) or place the contacts so that normal forces alone hold the object", c.name)
                    } else {
                        "raise the internal forces, add friction, or choose `min_normal` / `max_margin`".to_string()
                    },
                )
                .at(span);
                if !watched {
                    return Err(e);
                }
                slip.get_or_insert(e);
            }
            // The soft finger's torsional friction: |m_n| ≤ μ_torsion · f_n.
            if let Some(limit) = c.model.torsion_limit(sol.normal[i], c.mu_torsion) {
                let m_n = sol.moments[i].norm();
                if torsion_slips(m_n, limit, scale, c.mu_torsion) {
                    let e = RunError::new(
                        RunCode::GraspCone,
                        format!(
                            "`{}`'s torsional moment {:.4} N·mm is {:.4} N·mm over its torsional friction limit (μ_torsion·normal {:.4} N·mm)",
                            c.name,
                            m_n * 1e3,
                            (m_n - limit) * 1e3,
                            limit * 1e3
                        ),
                        if c.mu_torsion == 0.0 {
                            format!("`{}` has mu_torsion = 0: pressing harder cannot resist the moment about its normal; give it torsional friction (`mu_torsion = 1 mm`) or add a contact", c.name)
                        } else {
                            "raise the internal forces or mu_torsion, or choose `min_normal` / `max_margin`".to_string()
                        },
                    )
                    .at(span);
                    if !watched {
                        return Err(e);
                    }
                    slip.get_or_insert(e);
                }
            }
            let n = sol.normal[i];
            let b = c.bounds;
            if n > b.max * (1.0 + CHECK_TOL) || n < b.min - CHECK_TOL * scale {
                let (by, which) = if n > b.max {
                    (n - b.max, "above its upper")
                } else {
                    (b.min - n, "below its lower")
                };
                return Err(RunError::new(
                    RunCode::GraspNormalBound,
                    format!(
                        "`{}`'s normal force {n:.4} N is {by:.4} N {which} bound",
                        c.name
                    ),
                    "change the normal force bounds of the grasp or the internal forces",
                )
                .at(span));
            }
        }
        // Joint torques τ = J_pᵀ R f_i with the maps `contact_limits` built this step.
        let mut k = 0;
        for (c, l) in g.contacts.iter().zip(limits) {
            let dof = c.model.dof();
            let fi = &sol.f.as_slice()[k..k + dof];
            k += dof;
            let Some(tl) = &l.torque else { continue };
            // J_pᵀ R column-major: row j's entry m at m·rows + j.
            let (rows, jt) = (tl.jt.nrows(), tl.jt.as_slice());
            for (j, lim) in tl.tau_max.as_slice().iter().enumerate() {
                // τ_j = (J_pᵀ R f)_j, summed in the order `&tl.jt * fi` sums.
                let row = |m: usize| jt[m * rows + j];
                let t = (1..dof).fold(row(0) * fi[0], |acc, m| row(m) * fi[m] + acc);
                if t.abs() > lim * (1.0 + CHECK_TOL) {
                    // The joint as the hand names it (`q2`), else its number.
                    let joint = self.program.grasps[g.index]
                        .hand
                        .map(|h| &self.program[h])
                        .zip(c.finger)
                        .and_then(|(h, fi)| h.fingers.get(fi)?.joints.get(j))
                        .map_or_else(|| format!("{}", j + 1), |jt| format!("`{}`", jt.name));
                    return Err(RunError::new(
                        RunCode::GraspTorqueLimit,
                        format!(
                            "finger `{}` joint {} needs {:.4} N·m, {:.0}% over its limit of {lim:.4} N·m",
                            c.name,
                            joint,
                            t.abs(),
                            (t.abs() / lim - 1.0) * 100.0
                        ),
                        "lower the internal forces or move the contacts so the fingers work with better leverage",
                    )
                    .at(span));
                }
            }
        }
        Ok(slip)
    }
}
