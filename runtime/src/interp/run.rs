//! The interpreter (docs/design.md §1): executes a checked program statement by
//! statement — grasps, moves, loads, reports, expectations — keeping the live
//! world between them (object poses, the active grasp, the hands' joints, the last
//! sensed snapshot). The rooms: `grasp.rs` (establishment and per-step contact
//! state), `step.rs` (the step loop of a move), `sense.rs` (conditions as pure
//! functions of `Sensors`), `checks.rs` (force checks). Everything the run
//! computed is streamed to the trace before an error is returned.

use super::analysis::GraspState;
use super::error::RunError;
use super::grasp::{ActiveGrasp, HandRuntime};
use super::report::{self, ExpectOutcome, RunReport};
use super::step::MoveRun;
use super::trace::TraceSink;
use crate::backend::{self, Sensors};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{self, CompareOp, ExpectCheck, Program, Span, Statement};
use dexl_lang::run_error::RunCode;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How a run is configured beyond the script.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Backend chosen on the command line; overrides `use backend`.
    pub backend: Option<program::Backend>,
    /// Only establish grasps and execute moves, skipping reports and expectations:
    /// `dexl check`'s physical feasibility pass (reach, cones, bounds, torques over
    /// every step of every move).
    pub feasibility_only: bool,
    /// Set from outside (Ctrl-C) to stop the run after the step under way.
    pub stop: Option<StopFlag>,
    /// The most steps the whole run may take (a test's budget); `None`: no limit
    /// beyond the per-move one.
    pub max_steps: Option<usize>,
}

/// A flag another thread or a signal handler sets to stop a run between steps.
#[derive(Debug, Clone, Default)]
pub struct StopFlag(pub Arc<std::sync::atomic::AtomicBool>);

impl StopFlag {
    /// Whether the flag has been set.
    pub fn is_set(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl PartialEq for StopFlag {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Executes checked programs.
pub struct Interpreter {
    pub(super) program: Arc<Program>,
    pub(super) options: RunOptions,
    pub(super) t: f64,
    pub(super) poses: Vec<Pose>,
    pub(super) loads: Vec<Wrench>,
    pub(super) hands: Vec<Option<HandRuntime>>,
    pub(super) grasp: Option<ActiveGrasp>,
    pub(super) env_wrench: Wrench,
    /// The last snapshot a backend sensed.
    pub(super) sensors: Option<Sensors>,
    pub(super) moves_done: usize,
    pub(super) steps: usize,
    /// How many of the program's statements have been executed.
    pub(super) executed: usize,
    /// The `expect final …` statements met so far, checked when the pending
    /// statements are done.
    deferred: Vec<usize>,
    /// A move stopped between two steps by a step budget or an interrupt.
    paused: Option<MoveRun>,
    /// Raised (by a signal handler, say) to stop the run between two steps.
    interrupt: Option<Arc<AtomicBool>>,
    /// A physics world kept from move to move of one grasp (rapier): the grasp's
    /// index and the backend.
    pub(super) live: Option<(usize, Box<dyn backend::Backend>)>,
    /// The `with backend` block under way, if any.
    pub(super) trial: Option<super::trial::Trial>,
    /// Every Styx move so far: its index and tracking errors (`report tracking`).
    pub(super) tracked: Vec<(usize, crate::backend::styx::StyxTracking)>,
    /// The tracking errors of a Styx move that has just failed.
    pub(super) failing: Option<(usize, crate::backend::styx::StyxTracking)>,
    /// The fixtures' wrench on the grasped object over every step, when asked for
    /// ([`Interpreter::track_env`]): what a sweep run measures.
    pub(super) env_track: Option<super::physics::EnvExtremes>,
}

/// A move stopped between two of its steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paused {
    /// The move's index in execution order (0-based).
    pub index: usize,
    /// Steps taken so far.
    pub steps: usize,
    /// Steps its motion plans.
    pub planned: usize,
    /// Simulated time of the last completed step (s).
    pub t: f64,
}

/// World-frame gravity wrench of an object about its origin, in object coordinates.
fn gravity_wrench(obj: &program::Object, pose: &Pose, g: &Vector3<f64>) -> Wrench {
    let f = pose.rotation.inverse() * (g * obj.mass_kg);
    Wrench::force_at(f, &Vector3::from(obj.center_of_mass_m))
}

impl Interpreter {
    /// An interpreter for `program` with every body at its initial pose.
    pub fn new(program: impl Into<Arc<Program>>, options: RunOptions) -> Self {
        let program = program.into();
        Self {
            options,
            t: 0.0,
            poses: program.objects.iter().map(|o| o.pose.to_pose()).collect(),
            loads: vec![Wrench::zero(); program.objects.len()],
            hands: program.hands.iter().map(|_| None).collect(),
            program,
            grasp: None,
            env_wrench: Wrench::zero(),
            sensors: None,
            moves_done: 0,
            steps: 0,
            executed: 0,
            deferred: Vec::new(),
            paused: None,
            interrupt: None,
            live: None,
            trial: None,
            tracked: Vec::new(),
            failing: None,
            env_track: None,
        }
    }

    /// From now on, keeps the extremes of the fixtures' wrench on the grasped object
    /// (object axes, about its origin) over every step ([`Interpreter::env_extremes`]).
    pub fn track_env(&mut self) {
        self.env_track.get_or_insert_with(Default::default);
    }

    /// The extremes kept since [`Interpreter::track_env`], if it was called.
    pub fn env_extremes(&self) -> Option<&super::physics::EnvExtremes> {
        self.env_track.as_ref()
    }

    /// Fills in the bounds of force area `id` from its sweep's result (N, N·m).
    pub fn derive_area(
        &mut self,
        id: program::ForceAreaId,
        force_n: [[f64; 2]; 3],
        moment_n_m: [[f64; 2]; 3],
    ) {
        let p = Arc::make_mut(&mut self.program);
        if let Some(a) = p.force_areas.get_mut(id.index()) {
            a.force_n = force_n;
            a.moment_n_m = moment_n_m;
            if let Some(s) = a.sweep.as_mut() {
                s.derived = true;
            }
        }
    }

    /// The error that stops the run after a step when it was asked to stop (Ctrl-C)
    /// or its step budget is spent; `None` to go on.
    pub(super) fn interrupted(&self) -> Option<RunError> {
        if self.options.stop.as_ref().is_some_and(StopFlag::is_set) {
            return Some(RunError::new(
                RunCode::Interrupted,
                format!("interrupted after {} steps", self.steps),
                "the run was stopped by Ctrl-C; its trace is complete up to here",
            ));
        }
        match self.options.max_steps {
            Some(n) if self.steps >= n => Some(RunError::new(
                RunCode::Interrupted,
                format!("the step budget of {n} steps is spent"),
                "raise the step budget, or shorten the moves",
            )),
            _ => None,
        }
    }

    /// How many steps the statements not yet executed plan at most: each move's
    /// duration over the timestep (a guarded move counted to the end of its
    /// motion), its start taken as the object's pose now. An estimate for warning
    /// before a long run; a move that cannot be planned counts 0 here (it fails
    /// when it runs).
    pub fn planned_steps(&self) -> u64 {
        let dt = self.program.settings.timestep_s;
        self.program.statements[self.executed.min(self.program.statements.len())..]
            .iter()
            .filter_map(|st| match st {
                Statement::Move(m) => Some(m),
                _ => None,
            })
            .map(|m| {
                let start = self
                    .poses
                    .get(m.object.index())
                    .copied()
                    .unwrap_or_else(Pose::identity);
                super::motion::PlannedMotion::new(&m.motion, &m.timing, m.profile, &start, m.span)
                    .map_or(0, |pm| (pm.duration() / dt).ceil().clamp(1.0, 1e15) as u64)
            })
            .fold(0u64, u64::saturating_add)
    }

    /// The backend the run uses.
    pub fn backend(&self) -> program::Backend {
        match &self.trial {
            Some(t) => t.backend,
            None => self
                .options
                .backend
                .unwrap_or(self.program.settings.backend),
        }
    }

    /// Runs every statement, streaming steps to `sink`. The report lists what was
    /// done; on failure it holds the error and everything before it.
    pub fn run(&mut self, sink: &mut dyn TraceSink) -> RunReport {
        self.run_pending(sink)
    }

    /// Runs the statements not yet executed (all of them for a new interpreter),
    /// then the deferred `expect final …` among them; see [`Interpreter::run`].
    pub fn run_pending(&mut self, sink: &mut dyn TraceSink) -> RunReport {
        self.run_pending_for(usize::MAX, sink)
    }

    /// [`Interpreter::run_pending`] for at most `budget` simulation steps: a move
    /// still under way when they are spent, or when the interrupt flag is raised,
    /// is paused between two steps with the world as of the last one
    /// ([`Interpreter::paused`]); the next call goes on from there.
    pub fn run_pending_for(&mut self, budget: usize, sink: &mut dyn TraceSink) -> RunReport {
        let mut rep = RunReport {
            backend: backend::choice_name(self.backend()).to_string(),
            ..Default::default()
        };
        if !self.backend().available() {
            let (msg, help) = self.backend().unavailable_message();
            rep.error = Some(RunError::new(RunCode::Backend, msg, help));
            return rep;
        }
        let program = Arc::clone(&self.program);
        if !self.options.feasibility_only {
            // One summary per move: room for them all at once (grown by
            // doubling, a long script's summaries would take a third more).
            let moves = program.statements[self.executed.min(program.statements.len())..]
                .iter()
                .filter(|s| matches!(s, Statement::Move(_)))
                .count();
            rep.moves.reserve_exact(moves);
        }
        let steps_before = self.steps;
        let mut run = self.paused.take().map(Ok);
        loop {
            let r = match run.take() {
                Some(started) => {
                    let left = budget.saturating_sub(self.steps - steps_before);
                    match started.and_then(|mut mr| match self.advance_move(&mut mr, left, sink) {
                        Ok(done) => Ok((done, mr)),
                        Err(e) => {
                            self.failing = mr.styx_tracking().map(|t| (mr.index(), t));
                            Err(e)
                        }
                    }) {
                        Ok((false, mr)) => {
                            self.paused = Some(mr);
                            Ok(())
                        }
                        Ok((true, mr)) => self.finish_move(mr).map(|s| {
                            rep.moves_run += 1;
                            // `dexl check` of a long script: no summary per move.
                            if !self.options.feasibility_only {
                                rep.order.push(report::Entry::Move(rep.moves.len()));
                                rep.moves.push(s)
                            }
                        }),
                        Err(e) => Err(e),
                    }
                }
                None => {
                    let Some(st) = program.statements.get(self.executed) else {
                        break;
                    };
                    self.executed += 1;
                    match st {
                        Statement::Grasp { grasp, span } => self.establish(*grasp, *span),
                        Statement::Move(m) => {
                            run = Some(self.begin_move(m));
                            continue;
                        }
                        Statement::Report(_) | Statement::Expect(_)
                            if self.options.feasibility_only =>
                        {
                            Ok(())
                        }
                        Statement::Report(r) => self.report(r).map(|v| {
                            rep.order.push(report::Entry::Report(rep.reports.len()));
                            rep.reports.push(v)
                        }),
                        Statement::Expect(e) if e.at_end => {
                            self.deferred.push(self.executed - 1);
                            Ok(())
                        }
                        Statement::Expect(e) => self.expect(e).map(|o| {
                            rep.order.push(report::Entry::Expect(rep.expects.len()));
                            rep.expects.push(o)
                        }),
                        Statement::Load(l) => self.load(l),
                        Statement::With {
                            backend,
                            styx,
                            rapier,
                            ..
                        } => self.begin_with(*backend, **styx, *rapier),
                        Statement::EndWith { .. } => self.end_with(),
                    }
                }
            };
            let flushed = sink.flush();
            let r = match r {
                Err(e) if self.trial.is_some() && super::trial::ends_trial(&e) => {
                    let v = self.trial_failed(e.when(self.t));
                    rep.order.push(report::Entry::Report(rep.reports.len()));
                    rep.reports.push(v);
                    Ok(())
                }
                r => r,
            };
            if let Err(e) = r {
                rep.error = Some(e.when(self.t));
                break;
            }
            if let Err(e) = flushed {
                rep.error = Some(RunError::new(
                    RunCode::Trace,
                    format!("cannot write the trace: {e}"),
                    "check the trace file's folder and free space",
                ));
                break;
            }
            if self.paused.is_some() {
                break;
            }
        }
        if rep.error.is_some() {
            self.deferred.clear();
        } else if self.paused.is_none() {
            for i in std::mem::take(&mut self.deferred) {
                let Statement::Expect(e) = &program.statements[i] else {
                    continue;
                };
                match self.expect(e) {
                    Ok(o) => rep.expects.push(o),
                    Err(err) => {
                        rep.error = Some(err);
                        break;
                    }
                }
            }
        }
        rep.t_end_s = self.t;
        rep.steps = self.steps;
        rep.final_poses = program
            .objects
            .iter()
            .zip(&self.poses)
            .map(|(o, p)| report::BodyPose::new(&o.name, p))
            .collect();
        rep
    }

    /// The move stopped between two steps, if any.
    pub fn paused(&self) -> Option<Paused> {
        self.paused.as_ref().map(|r| {
            let (steps, planned) = r.progress();
            Paused {
                index: r.index(),
                steps,
                planned,
                t: self.t,
            }
        })
    }

    /// Abandons the paused move and the statements after it that are pending: the
    /// world stays as of the move's last completed step. Returns what was paused.
    pub fn cancel(&mut self) -> Option<Paused> {
        let p = self.paused();
        if self.paused.take().is_some() {
            self.moves_done += 1;
            self.executed = self.program.statements.len();
            self.deferred.clear();
        }
        p
    }

    /// A flag that, once raised, stops the run between two steps (it is lowered
    /// again when read): the move is paused as by a spent step budget.
    pub fn set_interrupt(&mut self, flag: Option<Arc<AtomicBool>>) {
        self.interrupt = flag;
    }

    /// Overrides the backend for the moves still to begin.
    pub fn set_backend(&mut self, backend: Option<program::Backend>) {
        self.options.backend = backend;
    }

    /// Whether the REPL's interrupt flag asks the move to pause (lowering it).
    pub(super) fn pause_requested(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.swap(false, Ordering::Relaxed))
    }

    /// Replaces the program by `program`, which must extend the current one: the
    /// same definitions and statements first, then more (a session's next
    /// fragment). The live state is kept; new objects start at their poses.
    pub fn extend(&mut self, program: impl Into<Arc<Program>>) {
        let program = program.into();
        for o in &program.objects[self.poses.len().min(program.objects.len())..] {
            self.poses.push(o.pose.to_pose());
            self.loads.push(Wrench::zero());
        }
        self.hands
            .resize_with(program.hands.len().max(self.hands.len()), || None);
        self.program = program;
    }

    /// The program executed so far (and the statements still pending).
    pub fn program(&self) -> &Program {
        &self.program
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The pose of every object, in the program's order.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// What the world senses now: the last backend snapshot completed with the plan.
    pub fn sensors(&self) -> Sensors {
        self.snapshot()
    }

    fn load(&mut self, l: &program::Load) -> Result<(), RunError> {
        self.loads[l.object.index()] = Wrench::new(
            Vector3::from(l.wrench.force_n),
            Vector3::from(l.wrench.moment_n_m),
        );
        Ok(())
    }

    /// External wrench on the grasped object (object frame, about its origin):
    /// gravity, the persistent load, the move's load and the environment.
    pub(super) fn external_wrench(&self, extra: Option<&program::WrenchSi>) -> Wrench {
        let Some(g) = &self.grasp else {
            return Wrench::zero();
        };
        let pose = &self.poses[g.object];
        let rinv = pose.rotation.inverse();
        self.own_load(extra)
            + Wrench::new(rinv * self.env_wrench.force, rinv * self.env_wrench.moment)
    }

    /// The grasped object's load without the environment's wrench: gravity, the
    /// script's loads and the move's `load` (object frame). A force plan `optimal over`
    /// a task force area adds the area to this: the area is the environment's wrench,
    /// and adding the one measured as the move begins would count it twice.
    pub(super) fn own_load(&self, extra: Option<&program::WrenchSi>) -> Wrench {
        let Some(g) = &self.grasp else {
            return Wrench::zero();
        };
        let obj = &self.program.objects[g.object];
        let pose = &self.poses[g.object];
        let grav = Vector3::from(self.program.settings.gravity_m_s2);
        let mut w = gravity_wrench(obj, pose, &grav) + self.loads[g.object];
        if let Some(l) = extra {
            w = w + Wrench::new(Vector3::from(l.force_n), Vector3::from(l.moment_n_m));
        }
        w
    }

    fn expect(&mut self, e: &program::Expect) -> Result<ExpectOutcome, RunError> {
        let (passed, measured, text, shown) = match &e.check {
            ExpectCheck::Within {
                quantity,
                target_si,
                tolerance_si,
                unit,
                tolerance_unit,
            } => {
                let v = self.measure(quantity, e.span)?;
                let show = |x| report::shown_in(&self.program, x, quantity, unit.as_ref());
                let tol = report::shown_in(
                    &self.program,
                    *tolerance_si,
                    quantity,
                    tolerance_unit.as_ref(),
                );
                (
                    (v - target_si).abs() <= *tolerance_si,
                    Some(v),
                    format!(
                        "{} within {} of {}",
                        report::measured_name(&self.program, quantity),
                        tol,
                        show(*target_si)
                    ),
                    Some(show(v)),
                )
            }
            ExpectCheck::Compare {
                quantity,
                op,
                value_si,
                unit,
            } => {
                let v = self.measure(quantity, e.span)?;
                let show = |x| report::shown_in(&self.program, x, quantity, unit.as_ref());
                (
                    op.holds(v, *value_si),
                    Some(v),
                    format!(
                        "{} {} {}",
                        report::measured_name(&self.program, quantity),
                        op_str(*op),
                        show(*value_si)
                    ),
                    Some(show(v)),
                )
            }
            other => {
                let contacts = self.contacts_obj();
                // Feasible under the limits a move is held to: the grasp's normal
                // bounds and the fingers' torque limits.
                let limits = match &self.grasp {
                    Some(_) => self.contact_limits(&contacts)?,
                    None => Vec::new(),
                };
                let r =
                    report::grasp_property(&contacts, &limits, other, &self.external_wrench(None))
                        .map_err(|err| err.at(e.span))?;
                (r.0, None, r.1, None)
            }
        };
        let outcome = ExpectOutcome {
            passed,
            check: text,
            measured,
            span: e.span,
        };
        if passed {
            Ok(outcome)
        } else {
            Err(RunError::new(
                RunCode::Expect,
                format!(
                    "expectation failed: {}{}",
                    outcome.check,
                    shown
                        .map(|v| format!(" (measured {v})"))
                        .unwrap_or_default()
                ),
                "the run did not reach the state the script expects",
            )
            .at(e.span))
        }
    }

    fn report(&mut self, r: &program::Report) -> Result<serde_json::Value, RunError> {
        let contacts = self.contacts_obj();
        // The problem a move solves: every load, the normal bounds, the torque limits.
        let limits = match &self.grasp {
            Some(_) => self.contact_limits(&contacts).map_err(|e| e.at(r.span))?,
            None => Vec::new(),
        };
        let applied = self.grasp.as_ref().and_then(|g| g.forces.as_ref());
        // `report forces` after a move: the forces that move applied at its last step,
        // with the contacts and the wrench they balance.
        if let (program::ReportKind::Forces { method: None }, Some(gi), Some(f)) =
            (&r.kind, r.grasp, applied)
        {
            if let Some((at, w)) = self.grasp.as_ref().and_then(|g| g.forces_for.as_ref()) {
                let state = GraspState {
                    program: &self.program,
                    grasp: gi.index(),
                    contacts: at,
                    wrench: *w,
                    own_load: self.own_load(None),
                    limits: &limits,
                    applied,
                    span: r.span,
                };
                return Ok(state.applied_json(f));
            }
        }
        let state = r.grasp.map(|grasp| GraspState {
            program: &self.program,
            grasp: grasp.index(),
            contacts: &contacts,
            wrench: self.external_wrench(None),
            own_load: self.own_load(None),
            limits: &limits,
            applied,
            span: r.span,
        });
        report::report(
            &self.program,
            r,
            state.as_ref(),
            &self.poses,
            self.hands_q(),
            &self.tracked,
        )
        .map_err(|e| e.at(r.span))
    }

    fn hands_q(&self) -> Vec<report::FingerJoints> {
        self.hands
            .iter()
            .flatten()
            .flat_map(|h| {
                h.model
                    .fingers()
                    .iter()
                    .zip(&h.state.q)
                    .map(|(f, q)| report::FingerJoints {
                        hand: h.name.clone(),
                        name: f.name.clone(),
                        q: q.iter().copied().collect(),
                        prismatic: f
                            .joints
                            .iter()
                            .map(|j| j.kind == crate::hand::JointKind::Prismatic)
                            .collect(),
                    })
            })
            .collect()
    }
}

pub(super) fn no_grasp(span: Span) -> RunError {
    RunError::new(
        RunCode::NoGrasp,
        "no grasp is active here",
        "write a `grasp` before reading finger forces",
    )
    .at(span)
}

pub(super) fn op_str(op: CompareOp) -> &'static str {
    match op {
        CompareOp::Lt => "<",
        CompareOp::Le => "<=",
        CompareOp::Gt => ">",
        CompareOp::Ge => ">=",
    }
}
