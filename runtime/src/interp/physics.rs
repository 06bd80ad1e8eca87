//! Plan versus physics (docs/running.md "The physical model"): on a dynamic backend
//! each step's measured object pose is compared with the plan and each finger's
//! measured force with the force it was commanded; the largest deviations go into
//! the move's summary. The failures physics can show and a plan cannot are coded
//! errors here: the object off its plan (dropped), a finger that lost contact, a
//! contact slipping outside a `slips` declaration, and, from the backend, a joint
//! saturated at its torque limit and a diverged simulation.

use super::error::RunError;
use super::grasp::ActiveGrasp;
use crate::backend::{ContactCommand, Sensors, Settle};
use crate::math::Pose;
use dexl_lang::program::{ContactMode, Span};
use dexl_lang::run_error::RunCode;
use serde::Serialize;

/// How far (m) the object may leave its planned pose before the run fails.
pub const OFF_PLAN_M: f64 = 0.005;
/// How far (rad) the object may turn off its planned pose before the run fails (5°).
pub const OFF_PLAN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Steps in a row without a normal force that make a lost contact.
pub const LOST_STEPS: usize = 10;
/// Steps in a row of sliding that make a slip outside `slips`.
pub const SLIP_STEPS: usize = 5;

/// The largest deviations of one move, and the settling before it.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct PhysicsSummary {
    /// Largest distance of the object from its planned position (m).
    pub max_position_dev_m: f64,
    /// Largest angle between the object's and the planned orientation (rad).
    pub max_rotation_dev_rad: f64,
    /// Per contact (grasp order): name and the largest |measured − planned| force (N).
    pub max_force_dev_n: Vec<(String, f64)>,
    /// Settle time before the move (s), when the grasp settled before it.
    pub settle_s: Option<f64>,
    /// How far the object moved while settling (m).
    pub settle_drift_m: Option<f64>,
}

/// The per-move state of the comparison.
pub(super) struct Observer {
    pub summary: PhysicsSummary,
    lost: Vec<usize>,
    sliding: Vec<usize>,
}

impl Observer {
    pub fn new(g: &ActiveGrasp, settle: Option<Settle>) -> Self {
        Self {
            summary: PhysicsSummary {
                max_force_dev_n: g.contacts.iter().map(|c| (c.name.clone(), 0.0)).collect(),
                settle_s: settle.map(|s| s.time_s),
                settle_drift_m: settle.map(|s| s.drift_m),
                ..Default::default()
            },
            lost: vec![0; g.contacts.len()],
            sliding: vec![0; g.contacts.len()],
        }
    }

    /// Compares one step's snapshot with its plan; fails on the coded physical failures.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        g: &ActiveGrasp,
        object: &str,
        planned: &Pose,
        sensed: &Sensors,
        commanded: &[ContactCommand],
        watched: &[bool],
        span: Span,
    ) -> Result<(), RunError> {
        let t = sensed.t;
        let dp = (sensed.object_pose.translation.vector - planned.translation.vector).norm();
        let dr = sensed.object_pose.rotation.angle_to(&planned.rotation);
        let s = &mut self.summary;
        s.max_position_dev_m = s.max_position_dev_m.max(dp);
        s.max_rotation_dev_rad = s.max_rotation_dev_rad.max(dr);
        for (i, (c, cmd)) in sensed.contacts.iter().zip(commanded).enumerate() {
            let d = (c.force - cmd.force).norm();
            if let Some(e) = s.max_force_dev_n.get_mut(i) {
                e.1 = e.1.max(d);
            }
        }
        if dp > OFF_PLAN_M || dr > OFF_PLAN_RAD {
            return Err(RunError::new(
                RunCode::OffPlan,
                format!(
                    "`{object}` left its plan: {:.3} mm and {:.3}° off the planned pose (the tolerance is {} mm, {}°)",
                    dp * 1e3,
                    dr.to_degrees(),
                    OFF_PLAN_M * 1e3,
                    OFF_PLAN_RAD.to_degrees()
                ),
                "the fingers did not hold it: raise the squeeze (`force internal …`), lower the accelerations, or check the friction coefficients",
            )
            .at(span)
            .when(t));
        }
        for (i, (c, gc)) in sensed.contacts.iter().zip(&g.contacts).enumerate() {
            self.lost[i] = if c.normal_n > 0.0 {
                0
            } else {
                self.lost[i] + 1
            };
            if self.lost[i] > LOST_STEPS {
                let planned_n = commanded.get(i).map_or(0.0, |cmd| cmd.force.norm());
                return Err(RunError::new(
                    RunCode::LostContact,
                    format!(
                        "finger `{}` lost contact with `{object}` for {} steps while {:.3} N were planned",
                        gc.name, self.lost[i], planned_n
                    ),
                    "the fingertip did not reach the object: check the grasp's contact points and the squeeze",
                )
                .at(span)
                .when(t));
            }
            let allowed = gc.mode == ContactMode::Slips || watched.get(i).copied().unwrap_or(false);
            self.sliding[i] = if c.slipping && !allowed {
                self.sliding[i] + 1
            } else {
                0
            };
            if self.sliding[i] > SLIP_STEPS {
                return Err(RunError::new(
                    RunCode::PhysicsSlip,
                    format!(
                        "contact `{}` slides over `{object}` at {:.3} mm/s for {} steps (|f_t| = {:.3} N, μ f_n = {:.3} N) and is not declared `slips`",
                        gc.name,
                        c.slip_velocity.norm() * 1e3,
                        self.sliding[i],
                        c.tangential_n,
                        gc.mu * c.normal_n
                    ),
                    "raise the squeeze, declare the contact `slips`, or stop the move on `slip(…)`",
                )
                .at(span)
                .when(t));
            }
        }
        Ok(())
    }
}

/// The fixtures' wrench on the object over a run: per component (fx fy fz mx my mz,
/// object axes, about the object's origin, N and N·m) the smallest and largest value
/// any step measured, and the time of that step. What a sweep reduces (`crate::sweep`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct EnvExtremes {
    /// Smallest value per component.
    pub lo: [f64; 6],
    /// Largest value per component.
    pub hi: [f64; 6],
    /// Time (s) of the step that measured `lo`.
    pub lo_t: [f64; 6],
    /// Time (s) of the step that measured `hi`.
    pub hi_t: [f64; 6],
    /// Steps measured.
    pub steps: usize,
}

impl Default for EnvExtremes {
    fn default() -> Self {
        Self {
            lo: [f64::INFINITY; 6],
            hi: [f64::NEG_INFINITY; 6],
            lo_t: [0.0; 6],
            hi_t: [0.0; 6],
            steps: 0,
        }
    }
}

impl EnvExtremes {
    /// Takes one step's wrench `w` (object axes) measured at time `t`. The first
    /// step to reach a bound keeps it (ties go to the earlier step).
    pub fn add(&mut self, t: f64, w: &[f64; 6]) {
        for (k, &v) in w.iter().enumerate() {
            if v < self.lo[k] {
                self.lo[k] = v;
                self.lo_t[k] = t;
            }
            if v > self.hi[k] {
                self.hi[k] = v;
                self.hi_t[k] = t;
            }
        }
        self.steps += 1;
    }
}
