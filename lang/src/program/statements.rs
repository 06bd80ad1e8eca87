//! The executable part of the checked program: statements in execution order —
//! grasps, loads, the three move types of the Karlsruhe paper §2 with their motion, force,
//! sensor and stiffness specs, reports and expectations — and the measured
//! quantities conditions and expectations read. SI units, spans, no source text.

use super::{
    BodyRef, ContactRef, ForceAreaId, GraspId, JointRef, ObjectId, Placement, Span, WrenchSi,
};
use serde::{Deserialize, Serialize};

/// One executable statement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Statement {
    /// Establish grasp `grasp` (index into [`Program::grasps`]) at this point.
    Grasp {
        /// The grasp.
        grasp: GraspId,
        /// Span of the grasp definition.
        span: Span,
    },
    /// A move of the grasped object (boxed: it is the largest statement).
    Move(Box<Move>),
    /// A report (boxed, as the expectation and the load: a statement is as
    /// small as a grasp's, and a long script holds many).
    Report(Box<Report>),
    /// A check of the world that fails the run when it does not hold.
    Expect(Box<Expect>),
    /// A persistent external load on an object (replaces the previous one).
    Load(Box<Load>),
    /// `with backend …{`: the statements up to the matching [`Statement::EndWith`]
    /// run on this backend, from the world as it is here.
    With {
        /// The backend.
        backend: super::Backend,
        /// Its Styx settings (the defaults on another backend; boxed: they are
        /// larger than every other statement).
        styx: Box<super::StyxSettings>,
        /// Its rapier settings (the defaults on another backend).
        rapier: super::RapierSettings,
        /// Span of the whole block.
        span: Span,
    },
    /// The end of a `with backend` block: the world is put back as the block found it.
    EndWith {
        /// Span of the whole block.
        span: Span,
    },
}

impl Statement {
    /// The span of the statement.
    pub fn span(&self) -> Span {
        match self {
            Statement::Grasp { span, .. } => *span,
            Statement::Move(m) => m.span,
            Statement::Report(r) => r.span,
            Statement::Expect(e) => e.span,
            Statement::Load(l) => l.span,
            Statement::With { span, .. } | Statement::EndWith { span } => *span,
        }
    }
}

/// A `load obj force (…) N moment (…) N*m` statement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Load {
    /// The loaded object.
    pub object: ObjectId,
    /// The wrench about the object origin, object coordinates (gravity is added by the runtime).
    pub wrench: WrenchSi,
    /// Span.
    pub span: Span,
}

/// The three move types of the Karlsruhe paper §2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MoveKind {
    /// FREE_MOVE: motion without environment contact.
    Free,
    /// GUARDED_MOVE: motion until a sensor condition holds.
    Guarded,
    /// COMPLIANT_MOVE: motion under object stiffness control.
    Compliant,
}

/// A task call that led to a statement (outermost first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CallSite {
    /// Task name.
    pub task: String,
    /// Span of the call.
    pub span: Span,
}

/// One move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Move {
    /// FREE / GUARDED / COMPLIANT.
    pub kind: MoveKind,
    /// The active grasp.
    pub grasp: GraspId,
    /// The moved object (the grasp's object).
    pub object: ObjectId,
    /// What the object does, in the world (hand base) frame.
    pub motion: Motion,
    /// How long it takes.
    pub timing: Timing,
    /// Velocity profile (quintic by default).
    pub profile: ProfileKind,
    /// How the grasp forces are chosen; `None` = the runtime's default (min_normal).
    pub force: Option<ForceSpec>,
    /// Extra external load during this move (gravity is always included).
    pub load: Option<WrenchSi>,
    /// Stop condition (GUARDED_MOVE always has one).
    pub until: Option<Condition>,
    /// Object stiffness (COMPLIANT_MOVE always has one).
    pub stiffness: Option<Box<Stiffness>>,
    /// Task calls that led here (outermost first); empty at top level.
    pub call_stack: Vec<CallSite>,
    /// Span of the move.
    pub span: Span,
}

/// Object motion of a move (the Karlsruhe paper §3.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// Translation by a displacement, m.
    Translate {
        /// Displacement, m.
        displacement_m: [f64; 3],
    },
    /// Rotation about an axis through a point.
    Rotate {
        /// Unit axis.
        axis: [f64; 3],
        /// Angle, rad.
        angle_rad: f64,
        /// Point on the axis, world frame, m; `None` = the object's current origin.
        about_m: Option<[f64; 3]>,
    },
    /// Screw: rotation by `angle_rad` about the axis through `point_m` plus
    /// translation `distance_m` along it (`pitch` is resolved to distance = pitch·angle/2π).
    Screw {
        /// Unit axis.
        axis: [f64; 3],
        /// Point on the axis, m; `None` = the object's current origin.
        point_m: Option<[f64; 3]>,
        /// Rotation, rad.
        angle_rad: f64,
        /// Translation along the axis, m.
        distance_m: f64,
    },
    /// Move to an absolute pose.
    To {
        /// Target pose in the world.
        pose: Placement,
    },
    /// Circle of the object origin in a plane (Styx experiment, Murray 1989 §4).
    Circle {
        /// Centre, m.
        center_m: [f64; 3],
        /// Radius, m.
        radius_m: f64,
        /// Unit normal of the circle's plane.
        normal: [f64; 3],
        /// Revolutions per second, Hz.
        frequency_hz: f64,
    },
    /// Through a list of poses.
    Path {
        /// Via poses, world.
        poses: Vec<Placement>,
    },
}

/// How long a move takes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Timing {
    /// `in T`.
    Duration {
        /// T, s.
        duration_s: f64,
    },
    /// `at v` (m/s): duration = path length / v.
    LinearSpeed {
        /// m/s.
        speed_m_s: f64,
    },
    /// `at ω` (rad/s): duration = angle / ω.
    AngularSpeed {
        /// rad/s.
        speed_rad_s: f64,
    },
}

/// Velocity profile (runtime `math::Profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ProfileKind {
    /// Quintic (default).
    Quintic,
    /// Trapezoidal.
    Trapezoid,
    /// Constant velocity.
    Linear,
}

/// How the max-margin problem is solved (the Karlsruhe paper §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MarginMethod {
    /// Exact Chebyshev-centre LP (default).
    Lp,
    /// The paper's Hooke–Jeeves search.
    HookeJeeves,
}

/// How grasp forces are chosen (docs/design.md §3 force_spec, §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ForceSpec {
    /// Fixed internal force coordinates λ (N), f = G⁺(−w) + Nλ.
    Internal {
        /// λ, N.
        lambda_n: Vec<f64>,
    },
    /// Minimise Σ f_n.
    MinNormal,
    /// Maximise the smallest distance to a friction pyramid face (the Karlsruhe paper §6).
    MaxMargin {
        /// Solver.
        method: MarginMethod,
        /// Pyramid facets (4 = μ/√2 inscribed); default 4.
        facets: u32,
    },
    /// Stability search Ψ with a minimum security Ω (the Karlsruhe paper §5).
    Stable {
        /// Ω_min (dimensionless, as in the paper).
        min_security: f64,
    },
    /// Security search Ω with a minimum stability Ψ (the Karlsruhe paper §5).
    Secure {
        /// Ψ_min (dimensionless).
        min_stability: f64,
    },
    /// Interval search over a task force area (the Karlsruhe paper §5).
    OptimalOver {
        /// The [`ForceArea`](super::ForceArea).
        area: ForceAreaId,
        /// Ψ_max of the interval search (N), if given.
        max_stability: Option<f64>,
        /// Accuracy ε of the interval search (N), if given.
        accuracy: Option<f64>,
    },
    /// Barkat & Lallemand hyperstatic grasp (Barkat & Lallemand 1994).
    Barkat {
        /// Securing limits |S_j| ≤ S_max,j (Barkat & Lallemand 1994 eq. 26), each in its
        /// joint's dimension: three, one per joint of the gripper (C1 prismatic, C2
        /// and C3 revolute), or one that bounds every joint of its dimension; empty
        /// for none.
        s_max: Box<[Effort]>,
        /// Iteration limit of the optimiser, if given.
        iterations: Option<u32>,
        /// Where the optimisation starts (`start = (P1, P2, P3) N`, nine
        /// components): the grasping forces on the object in the object frame, N.
        /// The criterion can have several zeros; this picks the one nearest.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        start: Option<Box<[f64; 9]>>,
    },
}

impl ForceSpec {
    /// The spec's word in a script (`min_normal`, `optimal over`, …), for messages.
    pub fn word(&self) -> &'static str {
        match self {
            ForceSpec::Internal { .. } => "internal",
            ForceSpec::MinNormal => "min_normal",
            ForceSpec::MaxMargin { .. } => "max_margin",
            ForceSpec::Stable { .. } => "stable",
            ForceSpec::Secure { .. } => "secure",
            ForceSpec::OptimalOver { .. } => "optimal over",
            ForceSpec::Barkat { .. } => "barkat",
        }
    }
}

/// A bound on a joint's securing effort (Barkat & Lallemand 1994 eq. 26), in the
/// dimension of the joint it bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Effort {
    /// A force (N), for a prismatic joint.
    Force(f64),
    /// A moment (N·m), for a revolute joint.
    Moment(f64),
}

/// Stop condition tree (`until …`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Condition {
    /// Any term holds.
    Or {
        /// Terms.
        terms: Vec<Condition>,
        /// Span.
        span: Span,
    },
    /// All terms hold.
    And {
        /// Terms.
        terms: Vec<Condition>,
        /// Span.
        span: Span,
    },
    /// One sensor test.
    Atom(ConditionAtom),
}

/// A sensor test with its span.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionAtom {
    /// What is tested.
    pub test: SensorTest,
    /// Span.
    pub span: Span,
}

/// The sensor tests of docs/design.md §3 sensor_spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SensorTest {
    /// The two bodies touch (`contact(peg, block)`).
    Contact {
        /// A body (object, fixture, or a finger with its grasped object).
        a: BodyRef,
        /// A body.
        b: BodyRef,
    },
    /// Compare a measured quantity with a value.
    Compare {
        /// The measured quantity.
        quantity: Measured,
        /// Comparison.
        op: CompareOp,
        /// Threshold in SI (the quantity's unit).
        value_si: f64,
    },
    /// A finger slips (`slip(f1)`), or any finger (`slip(any)`).
    Slip {
        /// The contact; `None` = any.
        contact: Option<ContactRef>,
    },
    /// The move has lasted this long.
    Timeout {
        /// s.
        duration_s: f64,
    },
}

/// Comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CompareOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl CompareOp {
    /// Evaluates `lhs op rhs`.
    pub fn holds(self, lhs: f64, rhs: f64) -> bool {
        match self {
            CompareOp::Lt => lhs < rhs,
            CompareOp::Le => lhs <= rhs,
            CompareOp::Gt => lhs > rhs,
            CompareOp::Ge => lhs >= rhs,
        }
    }
}

/// Component of a wrench.
pub use crate::vocab::WrenchComponent;

/// Which part of a finger's contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FingerForcePart {
    /// Normal component, N.
    Normal,
    /// Magnitude of the tangential component, N.
    Tangential,
    /// Magnitude of the whole force, N.
    Magnitude,
}

/// Axis of a position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

/// A measured quantity a condition or an expectation reads (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Measured {
    /// Component of the measured environment wrench on the grasped object
    /// (world axes, about the object origin): `fz > 300 mN`.
    ObjectWrench {
        /// Component.
        component: WrenchComponent,
    },
    /// A finger's contact force: `f2.normal > 2 N`.
    FingerForce {
        /// The contact, named by its finger or label.
        contact: ContactRef,
        /// Part.
        part: FingerForcePart,
    },
    /// A joint value (rad or m): `joint(f1.q2) > 30 deg`.
    JointValue {
        /// The joint.
        joint: JointRef,
    },
    /// Smallest distance between two bodies, m.
    Distance {
        /// Body (object or fixture).
        a: BodyRef,
        /// Body (object or fixture).
        b: BodyRef,
    },
    /// Insertion depth of `a` into `b`, m (how far a has passed b's top face along −z of b).
    Depth {
        /// Body (object or fixture).
        a: BodyRef,
        /// Body (object or fixture).
        b: BodyRef,
    },
    /// A coordinate of an object's position in the world: `pose(peg).z`, m.
    Position {
        /// Object or fixture.
        body: BodyRef,
        /// Axis.
        axis: Axis,
    },
}

/// Object stiffness for COMPLIANT_MOVE (the Karlsruhe paper §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stiffness {
    /// The 6×6 stiffness matrix in SI, rows/columns (x, y, z, rx, ry, rz):
    /// N/m in the upper-left block, N·m/rad in the lower-right, N/rad and N
    /// in the coupling blocks. Diagonal for `stiffness linear … angular …`.
    pub matrix: [[f64; 6]; 6],
    /// True when written as a diagonal (`linear` / `angular`).
    pub diagonal: bool,
    /// Optional damping.
    pub damping: Option<Damping>,
}

/// Damping of a compliant move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Damping {
    /// Damping ratio ζ of each axis.
    Ratio {
        /// ζ ≥ 0.
        zeta: f64,
    },
    /// Diagonal damping.
    Diagonal {
        /// N·s/m.
        linear_n_s_m: [f64; 3],
        /// N·m·s/rad.
        angular_n_m_s_rad: [f64; 3],
    },
}

/// A report request (`report grasp`, `report forces with …`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// What to report.
    pub kind: ReportKind,
    /// The active grasp, if any.
    pub grasp: Option<GraspId>,
    /// Task calls that led here.
    pub call_stack: Vec<CallSite>,
    /// Span.
    pub span: Span,
}

/// Report kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ReportKind {
    /// G rank, force closure, prehensility, Montana measures.
    Grasp,
    /// Contact forces by a method (`None` = min_normal).
    Forces {
        /// Method.
        method: Option<ForceSpec>,
    },
    /// Pose of a body.
    Pose {
        /// Object or fixture.
        body: BodyRef,
    },
    /// Joint values of the active hand.
    Joints,
    /// The tracking errors of every Styx move so far, one row each (Murray 1989 §4).
    Tracking,
}

/// An expectation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expect {
    /// What must hold.
    pub check: ExpectCheck,
    /// Written with `final` (evaluated at the end of the run instead of here).
    pub at_end: bool,
    /// Task calls that led here.
    pub call_stack: Vec<CallSite>,
    /// Span.
    pub span: Span,
}

/// A unit as the script wrote it (`mN`, `N*mm`, `deg`), with its SI scale: the
/// runtime shows a value the script compares with in the script's own unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WrittenUnit {
    /// As written.
    pub symbol: String,
    /// SI value of one of it (1e-3 for `mN`).
    pub scale: f64,
}

impl WrittenUnit {
    /// `v` (SI) in this unit: `0.0153` as `15.3 mN`.
    pub fn show(&self, v: f64) -> String {
        let x = v / self.scale;
        let a = x.abs();
        let digits = if a == 0.0 || a >= 1e4 {
            0
        } else {
            // Five significant digits, trailing zeros dropped.
            (4 - a.log10().floor() as i32).clamp(0, 9) as usize
        };
        let mut t = format!("{x:.digits$}");
        if t.contains('.') {
            t = t.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        if t == "-0" {
            t = "0".to_string();
        }
        format!("{t} {}", self.symbol)
    }
}

/// What an expectation tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ExpectCheck {
    /// `|q − target| ≤ tolerance`.
    Within {
        /// Quantity.
        quantity: Measured,
        /// Target, SI.
        target_si: f64,
        /// Tolerance ≥ 0, SI.
        tolerance_si: f64,
        /// The unit the script wrote the target in: messages show the target
        /// and the measured value in it.
        unit: Option<WrittenUnit>,
        /// The unit the script wrote the tolerance in.
        tolerance_unit: Option<WrittenUnit>,
    },
    /// `q op value`.
    Compare {
        /// Quantity.
        quantity: Measured,
        /// Operator.
        op: CompareOp,
        /// SI value.
        value_si: f64,
        /// The unit the script wrote the value in: messages show values in it.
        unit: Option<WrittenUnit>,
    },
    /// The active grasp is force closure.
    ForceClosure,
    /// The active grasp's forces are feasible (a solution within cones and bounds exists).
    Feasible,
    /// The active grasp is prehensile.
    Prehensile,
}

#[cfg(test)]
mod tests {
    use super::WrittenUnit;

    #[test]
    fn a_value_shows_in_the_unit_written() {
        let mn = WrittenUnit {
            symbol: "mN".into(),
            scale: 1e-3,
        };
        assert_eq!(mn.show(0.0153), "15.3 mN");
        assert_eq!(mn.show(1.5), "1500 mN");
        assert_eq!(mn.show(17.3206), "17321 mN");
        assert_eq!(mn.show(-0.0), "0 mN");
        assert_eq!(mn.show(-1e-9), "-0.000001 mN");
        let deg = WrittenUnit {
            symbol: "deg".into(),
            scale: std::f64::consts::PI / 180.0,
        };
        assert_eq!(deg.show(std::f64::consts::FRAC_PI_2), "90 deg");
    }
}
