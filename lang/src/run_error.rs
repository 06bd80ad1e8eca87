//! Run errors: every failure of a run is a value with a stable code, a
//! [`RunCode`] (`dexl::run::…`, `dexl::grasp::…`, `dexl::contact::…`, listed in
//! [`RUN_CODES`]), a message that names the finger and says by how
//! much, a help line, and the span of the statement at fault; rendered here as a
//! diagnostic at that statement, against the script and the stdlib files the
//! program used (`Program::files`), with the fixed theme of [`Diagnostics::render`].
//! The runtime produces them; `dexl run` and the golden run tests render them.

use crate::program::Span;
use crate::{Diagnostic, Diagnostics, Program};
use std::fmt;
use std::sync::Arc;

/// Defines [`RunCode`] and [`RUN_CODES`] from one list: variant, code, meaning.
macro_rules! run_codes {
    ($($variant:ident = $code:literal => $meaning:literal,)*) => {
        /// The code of a run error: one variant per documented code, rendered by
        /// [`RunCode::as_str`] (`RunCode::GraspCone` is `dexl::grasp::cone`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum RunCode {
            $(
                #[doc = $meaning]
                $variant,
            )*
        }

        impl RunCode {
            /// Every run code, in the order of the reference.
            pub const ALL: &'static [RunCode] = &[$(RunCode::$variant,)*];

            /// The documented code, e.g. `dexl::grasp::cone`.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(RunCode::$variant => $code,)*
                }
            }

            /// What the code means, in one line.
            pub const fn meaning(self) -> &'static str {
                match self {
                    $(RunCode::$variant => $meaning,)*
                }
            }
        }

        /// Every run error code with a one-line meaning (the reference in
        /// `docs/running.md`): what the runtime reports when a checked script cannot
        /// be executed. Together with [`crate::diag::CODES`] the registry of every code
        /// a user can see; [`crate::diag::is_known`] looks one up. A run may also
        /// report a checker code (`dexl::name::unknown`) where it meets the same fault.
        pub const RUN_CODES: &[(&str, &str)] = &[$(($code, $meaning),)*];
    };
}

run_codes! {
    Unreachable = "dexl::run::unreachable" => "a finger cannot reach its contact",
    GuardNotMet = "dexl::run::guard_not_met" => "a guarded move ended without its condition and without `or timeout`",
    Expect = "dexl::run::expect" => "an `expect` did not hold",
    Motion = "dexl::run::motion" => "a motion that cannot be planned",
    TooLong = "dexl::run::too_long" => "a move of more than 10⁷ steps",
    Backend = "dexl::run::backend" => "the backend cannot run this script, or diverged",
    NoGrasp = "dexl::run::no_grasp" => "a report, condition or expectation needs a grasp",
    NotSupported = "dexl::run::not_supported" => "an analysis the grasp's contacts do not support",
    Sliding = "dexl::run::sliding" => "a sliding contact where the backend, force method or analysis cannot honour its slide",
    Hand = "dexl::run::hand" => "a hand the runtime cannot build",
    Geometry = "dexl::run::geometry" => "a shape the runtime cannot build",
    Trace = "dexl::run::trace" => "the trace file cannot be written",
    ContactRolling = "dexl::contact::rolling" => "a rolling contact left its surface patch or met a singular chart",
    ContactFingertip = "dexl::contact::fingertip" => "a contact left its fingertip chart",
    GraspCone = "dexl::grasp::cone" => "a contact force outside its friction cone",
    GraspNormalBound = "dexl::grasp::normal_bound" => "a normal force outside the grasp's bounds",
    GraspTorqueLimit = "dexl::grasp::torque_limit" => "a joint torque over its limit",
    GraspEquilibrium = "dexl::grasp::equilibrium" => "the contacts cannot balance the load",
    GraspInfeasible = "dexl::grasp::infeasible" => "no forces satisfy cones, bounds and torque limits",
    GraspInternal = "dexl::grasp::internal" => "internal forces of the wrong count, or on frictionless contacts",
    GraspUnbounded = "dexl::grasp::unbounded" => "stability or security without a largest normal force",
    GraspArea = "dexl::grasp::area" => "a force area the grasp cannot use",
    GraspInvalidArea = "dexl::grasp::invalid_area" => "a force area with an empty interval",
    GraspHull = "dexl::grasp::hull" => "a task polytope whose hull cannot be built",
    GraspInvalid = "dexl::grasp::invalid" => "an invalid cone or search parameter",
    GraspDimension = "dexl::grasp::dimension" => "matrices of mismatched dimensions",
    GraspUnsupportedModel = "dexl::grasp::unsupported_model" => "a contact model the analysis does not support",
    GraspSolver = "dexl::grasp::solver" => "the convex solver failed",
    GraspClosure = "dexl::grasp::closure" => "the force-closure test failed",
    GraspNoEquilibrium = "dexl::grasp::no_equilibrium" => "Barkat's hyperstatic grasp has no equilibrium",
    GraspBarkatMechanism = "dexl::grasp::barkat::mechanism" => "Barkat's grasp is a mechanism (fingers and object move without strain)",
    GraspBarkatInput = "dexl::grasp::barkat::input" => "invalid input to Barkat's model",
    GraspMontanaNonFinite = "dexl::grasp::montana::non_finite" => "Montana's model met a non-finite value",
    GraspMontanaAsymmetricCurvature = "dexl::grasp::montana::asymmetric_curvature" => "a curvature form that is not symmetric",
    GraspMontanaRelativeCurvature = "dexl::grasp::montana::relative_curvature" => "a relative curvature that is singular",
    GraspMontanaNotPushing = "dexl::grasp::montana::not_pushing" => "a finger that does not push on the object",
    GraspMontanaRollingResistance = "dexl::grasp::montana::rolling_resistance" => "an invalid rolling resistance",
    GraspMontanaInertia = "dexl::grasp::montana::inertia" => "an invalid mass or inertia",
    GraspMontanaCoincidentContacts = "dexl::grasp::montana::coincident_contacts" => "two contacts at one point",
    GraspMontanaEigen = "dexl::grasp::montana::eigen" => "the eigenvalues of the system matrix could not be computed",
    NameUnknown = "dexl::name::unknown" => "a name the program does not define (the checker reports it first)",
    NameKind = "dexl::name::kind" => "a body of the wrong kind for the measurement (the checker reports it first)",
    NotMeasured = "dexl::run::not_measured" => "an expectation on a quantity nothing has planned or measured yet",
    Interrupted = "dexl::run::interrupted" => "the run was stopped before its end (Ctrl-C, or a step budget)",
    ReplCommand = "dexl::repl::command" => "a REPL command that cannot be carried out",
    ReplayTrace = "dexl::replay::trace" => "a trace (or report) the replay cannot read: not JSON lines, or a record without its fields",
    ReplayScript = "dexl::replay::script" => "a replay whose script is missing, does not check, or is not the one that wrote the trace",
    ReplayWrite = "dexl::replay::write" => "the replay page cannot be written",
    Diverged = "dexl::run::diverged" => "the physics simulation produced a non-finite state",
    OffPlan = "dexl::run::off_plan" => "in physics the object left its planned pose (dropped or pushed away)",
    LostContact = "dexl::run::lost_contact" => "in physics a finger lost contact with the object",
    PhysicsSlip = "dexl::run::physics_slip" => "in physics a contact slid that is not declared `slips`",
    Saturated = "dexl::run::saturated" => "in physics a finger's joints stayed at their torque limits",
    SweepPending = "dexl::run::sweep_pending" => "a move plans over a force area whose sweep has not been run",
    SweepMerge = "dexl::sweep::merge" => "sweep parts that do not make one sweep (another script, shard count or sample list; a shard missing or twice)",
    SweepEmpty = "dexl::sweep::empty" => "a sweep none of whose runs measured a step",
    SweepFile = "dexl::sweep::file" => "a sweep part or cache entry that cannot be read or written",
}

impl serde::Serialize for RunCode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl fmt::Display for RunCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A failure while running a program.
#[derive(Debug, Clone, PartialEq)]
pub struct RunError {
    /// Stable code, e.g. `dexl::grasp::cone`.
    pub code: RunCode,
    /// What went wrong, with the finger and the amount.
    pub message: String,
    /// How to fix it.
    pub help: String,
    /// The statement (or condition) at fault.
    pub span: Option<Span>,
    /// Simulated time at which it happened (s).
    pub t: Option<f64>,
}

impl RunError {
    /// A new error without a span.
    pub fn new(code: RunCode, message: impl Into<String>, help: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            help: help.into(),
            span: None,
            t: None,
        }
    }

    /// Attaches the span of the statement at fault (keeps an existing one).
    pub fn at(mut self, span: Span) -> Self {
        self.span.get_or_insert(span);
        self
    }

    /// Attaches the simulated time (keeps an existing one).
    pub fn when(mut self, t: f64) -> Self {
        self.t.get_or_insert(t);
        self
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.t {
            Some(t) => write!(f, "{} (at t = {:.3} s)", self.message, t),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for RunError {}

/// The text of a stdlib file named as in `Program::files` (`<stdlib>/hands/karlsruhe.dex`).
pub(crate) fn stdlib_text(file: &str) -> Arc<str> {
    let rel = file
        .trim_start_matches("<stdlib>/")
        .trim_end_matches(".dex");
    let (dir, name) = rel.split_once('/').unwrap_or(("", rel));
    Arc::from(crate::stdlib::file(dir, name).unwrap_or(""))
}

/// The sources a program's spans refer to: the script (`name`, `text`), then the
/// stdlib files it used.
pub fn sources(program: &Program, name: &str, text: &str) -> Vec<(String, Arc<str>)> {
    program
        .files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if i == 0 {
                (name.to_string(), Arc::from(text))
            } else {
                (f.clone(), stdlib_text(f))
            }
        })
        .collect()
}

/// A run error as a rendered diagnostic (unicode, no colour, width 80): its code,
/// message (with the simulated time), a `here` label on its span and its help line.
pub fn render_run_error(program: &Program, name: &str, text: &str, e: &RunError) -> String {
    render(&sources(program, name, text), e)
}

/// [`render_run_error`] against the given sources (e.g. [`crate::Fragments::sources`]).
pub fn render(sources: &[(String, Arc<str>)], e: &RunError) -> String {
    diagnostics(sources, e).render()
}

/// A run error as a diagnostic against the given sources (rendered by
/// [`render`], or as JSON with line:column spans by [`Diagnostics::to_json`]).
pub fn diagnostics(sources: &[(String, Arc<str>)], e: &RunError) -> Diagnostics {
    let msg = e.to_string();
    let d = match e.span {
        Some(span) => Diagnostic::new(e.code.as_str(), msg, span)
            .label("here")
            .help(e.help.clone()),
        None => Diagnostic::global(e.code.as_str(), msg).help(e.help.clone()),
    };
    Diagnostics::new(sources, vec![d])
}
