//! `with backend NAME(…) { … }` (docs/language.md): the statements of the block
//! run on that backend from the world as the block begins, and when it ends the
//! world is put back as it found it (object poses, loads, hand joints; the grasp
//! is established again by the next move), so that blocks one after the other are
//! trials of one task from one start — Murray 1989 §4's comparison of control laws
//! on one circle. Time goes on across blocks. A physical failure inside a block
//! (the plant lost a contact, the object left its plan, a joint saturated, the
//! simulation diverged) is the trial's result, not the run's end: it is reported
//! in the summary and in `report tracking`, and the run goes on after the block.

use super::error::RunError;
use super::grasp::HandRuntime;
use super::run::Interpreter;
use crate::math::{Pose, Wrench};
use dexl_lang::program::{Backend, RapierSettings, Statement, StyxSettings};
use dexl_lang::run_error::RunCode;
use serde_json::{json, Value};

/// Whether a run error inside a `with backend` block is the trial's physical
/// outcome (the block ends, the run goes on) rather than a fault of the script.
pub(super) fn ends_trial(e: &RunError) -> bool {
    matches!(
        e.code,
        RunCode::LostContact
            | RunCode::PhysicsSlip
            | RunCode::OffPlan
            | RunCode::Saturated
            | RunCode::Diverged
    )
}

/// A `with backend` block under way: its backend and the world it began from.
pub(super) struct Trial {
    pub(super) backend: Backend,
    pub(super) styx: StyxSettings,
    pub(super) rapier: RapierSettings,
    poses: Vec<Pose>,
    loads: Vec<Wrench>,
    hands: Vec<Option<HandRuntime>>,
    env_wrench: Wrench,
}

impl Interpreter {
    /// The Styx settings the next move runs with: its block's, else the program's.
    pub(super) fn styx_settings(&self) -> StyxSettings {
        self.trial
            .as_ref()
            .map_or(self.program.settings.styx, |t| t.styx)
    }

    /// The rapier settings the next move runs with: its block's, else the program's.
    pub(super) fn rapier_settings(&self) -> RapierSettings {
        self.trial
            .as_ref()
            .map_or(self.program.settings.rapier, |t| t.rapier)
    }

    /// Enters a `with backend` block: the world as it is now is kept for its end.
    pub(super) fn begin_with(
        &mut self,
        backend: Backend,
        styx: StyxSettings,
        rapier: RapierSettings,
    ) -> Result<(), RunError> {
        self.trial = Some(Trial {
            backend,
            styx,
            rapier,
            poses: self.poses.clone(),
            loads: self.loads.clone(),
            hands: self.hands.clone(),
            env_wrench: self.env_wrench,
        });
        self.fresh_grasp();
        Ok(())
    }

    /// Leaves a `with backend` block: the world is put back as the block found it.
    pub(super) fn end_with(&mut self) -> Result<(), RunError> {
        if let Some(t) = self.trial.take() {
            self.poses = t.poses;
            self.loads = t.loads;
            self.hands = t.hands;
            self.env_wrench = t.env_wrench;
        }
        self.fresh_grasp();
        Ok(())
    }

    /// Ends the block under way on its physical failure `e`: the failed move's
    /// tracking row says how, the statements left in the block are skipped and the
    /// world is put back. Returns the summary entry of the failure.
    pub(super) fn trial_failed(&mut self, e: RunError) -> Value {
        let t = e.t.unwrap_or(self.t);
        let what = format!("{} at t = {t:.3} s: {}", e.code.as_str(), e.message);
        let index = self.moves_done;
        if let Some((i, mut row)) = self.failing.take() {
            row.failed = Some(what.clone());
            self.tracked.push((i, row));
        }
        let program = std::sync::Arc::clone(&self.program);
        while let Some(st) = program.statements.get(self.executed) {
            if matches!(st, Statement::EndWith { .. }) {
                break;
            }
            self.executed += 1;
        }
        // A move that failed has no summary: the next one keeps its index.
        self.moves_done = index + 1;
        json!({
            "kind": "trial_failed",
            "move": index + 1,
            "code": e.code.as_str(),
            "t_s": t,
            "message": e.message,
        })
    }

    /// Forgets the grasp, its last forces and sensing and any live physics world:
    /// the next move establishes its grasp on the world as it is.
    fn fresh_grasp(&mut self) {
        self.grasp = None;
        self.live = None;
        self.sensors = None;
    }
}
