//! The interpreter (docs/design.md §1): executes a checked program statement by
//! statement — grasps, moves, loads, reports, expectations — keeping the live
//! world between them (object poses, the active grasp, the hands' joints, the last
//! sensed snapshot). The rooms: `grasp.rs` (establishment and per-step contact
//! state), `step.rs` (the step loop of a move), `sense.rs` (conditions as pure
//! functions of `Sensors`), `checks.rs` (force checks). Everything the run
//! computed is streamed to the trace before an error is returned.

use super::error::RunError;
use super::grasp::{ActiveGrasp, HandRuntime};
use super::report::{self, ExpectOutcome, RunReport};
use super::trace::TraceSink;
use crate::backend::{self, Sensors};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{self, CompareOp, ExpectCheck, Program, Span, Statement};
use nalgebra::Vector3;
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
}

/// Executes checked programs.
pub struct Interpreter {
    pub(super) program: Arc<Program>,
    pub(super) options: RunOptions,
    pub(super) t: f64,
    pub(super) poses: Vec<Pose>,
    loads: Vec<Wrench>,
    pub(super) hands: Vec<Option<HandRuntime>>,
    pub(super) grasp: Option<ActiveGrasp>,
    pub(super) env_wrench: Wrench,
    /// The last snapshot a backend sensed.
    pub(super) sensors: Option<Sensors>,
    pub(super) moves_done: usize,
    pub(super) steps: usize,
    /// How many of the program's statements have been executed.
    executed: usize,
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
        }
    }

    /// The backend the run uses.
    pub fn backend(&self) -> program::Backend {
        self.options
            .backend
            .unwrap_or(self.program.settings.backend)
    }

    /// Runs every statement, streaming steps to `sink`. The report lists what was
    /// done; on failure it holds the error and everything before it.
    pub fn run(&mut self, sink: &mut dyn TraceSink) -> RunReport {
        self.run_pending(sink)
    }

    /// Runs the statements not yet executed (all of them for a new interpreter),
    /// then the deferred `expect final …` among them; see [`Interpreter::run`].
    pub fn run_pending(&mut self, sink: &mut dyn TraceSink) -> RunReport {
        let mut rep = RunReport {
            backend: backend::choice_name(self.backend()).to_string(),
            ..Default::default()
        };
        if self.backend() == program::Backend::Rapier {
            rep.error = Some(RunError::new(
                "dexl::run::backend",
                format!("the {} backend is not available in this build", rep.backend),
                "run on the kinematic backend: `--backend kinematic` or `use backend kinematic`",
            ));
            return rep;
        }
        let mut deferred = Vec::new();
        let program = Arc::clone(&self.program);
        let pending = &program.statements[self.executed.min(program.statements.len())..];
        for st in pending {
            self.executed += 1;
            let r = match st {
                Statement::Grasp { grasp, span } => self.establish(*grasp, *span),
                Statement::Move(m) => self.run_move(m, sink).map(|s| {
                    rep.order.push(report::Entry::Move(rep.moves.len()));
                    rep.moves.push(s)
                }),
                Statement::Report(_) | Statement::Expect(_) if self.options.feasibility_only => {
                    Ok(())
                }
                Statement::Report(r) => self.report(r).map(|v| {
                    rep.order.push(report::Entry::Report(rep.reports.len()));
                    rep.reports.push(v)
                }),
                Statement::Expect(e) if e.at_end => {
                    deferred.push(e);
                    Ok(())
                }
                Statement::Expect(e) => self.expect(e).map(|o| {
                    rep.order.push(report::Entry::Expect(rep.expects.len()));
                    rep.expects.push(o)
                }),
                Statement::Load(l) => self.load(l),
            };
            let flushed = sink.flush();
            if let Err(e) = r {
                rep.error = Some(e.when(self.t));
                break;
            }
            if let Err(e) = flushed {
                rep.error = Some(RunError::new(
                    "dexl::run::trace",
                    format!("cannot write the trace: {e}"),
                    "check the trace file's folder and free space",
                ));
                break;
            }
        }
        if rep.error.is_none() {
            for e in deferred {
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

    pub(super) fn object_index(&self, name: &str) -> Option<usize> {
        self.program.objects.iter().position(|o| o.name == name)
    }

    fn load(&mut self, l: &program::Load) -> Result<(), RunError> {
        let i = self
            .object_index(&l.object)
            .ok_or_else(|| unknown(&l.object, l.span))?;
        self.loads[i] = Wrench::new(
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
        let obj = &self.program.objects[g.object];
        let pose = &self.poses[g.object];
        let grav = Vector3::from(self.program.settings.gravity_m_s2);
        let mut w = gravity_wrench(obj, pose, &grav) + self.loads[g.object];
        if let Some(l) = extra {
            w = w + Wrench::new(Vector3::from(l.force_n), Vector3::from(l.moment_n_m));
        }
        let rinv = pose.rotation.inverse();
        w + Wrench::new(rinv * self.env_wrench.force, rinv * self.env_wrench.moment)
    }

    fn expect(&mut self, e: &program::Expect) -> Result<ExpectOutcome, RunError> {
        let (passed, measured, text, shown) = match &e.check {
            ExpectCheck::Within {
                quantity,
                target_si,
                tolerance_si,
            } => {
                let v = self.measure(quantity, e.span)?;
                (
                    (v - target_si).abs() <= *tolerance_si,
                    Some(v),
                    format!(
                        "{} within {} of {}",
                        report::measured_name(quantity),
                        report::si_in(&self.program, *tolerance_si, quantity),
                        report::si_in(&self.program, *target_si, quantity)
                    ),
                    Some(report::si_in(&self.program, v, quantity)),
                )
            }
            ExpectCheck::Compare {
                quantity,
                op,
                value_si,
            } => {
                let v = self.measure(quantity, e.span)?;
                (
                    op.holds(v, *value_si),
                    Some(v),
                    format!(
                        "{} {} {}",
                        report::measured_name(quantity),
                        op_str(*op),
                        report::si_in(&self.program, *value_si, quantity)
                    ),
                    Some(report::si_in(&self.program, v, quantity)),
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
                "dexl::run::expect",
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
        let w = self.external_wrench(None);
        // `report forces` after a move: the forces that move applied at its last step.
        if let (program::ReportKind::Forces { method: None }, Some(g)) = (&r.kind, &self.grasp) {
            if let Some(f) = &g.forces {
                return Ok(report::applied_forces_json(&contacts, f));
            }
        }
        report::report(&self.program, r, &contacts, &w, &self.poses, self.hands_q())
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

pub(super) fn unknown(name: &str, span: Span) -> RunError {
    RunError::new(
        "dexl::name::unknown",
        format!("`{name}` is not defined"),
        "check the name",
    )
    .at(span)
}

pub(super) fn no_grasp(span: Span) -> RunError {
    RunError::new(
        "dexl::run::no_grasp",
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
