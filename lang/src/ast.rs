//! The syntax tree of a dexl script (docs/design.md §3), every node with its byte span.
//!
//! The tree is close to the text: names are strings, quantities are number +
//! unit as written, nothing is resolved or converted (that is `check`'s job).
//! Binary chains and condition chains are flat lists so that the tree's depth is
//! bounded by the bracket nesting (which the parser limits), never by the
//! length of a line.

pub use crate::units::UnitOp;

/// A unit as written: factors joined by `*` and `/`, each with a power (`m/s^2`).
#[derive(Debug, Clone, PartialEq)]
pub struct UnitExpr {
    /// (operator before the factor, where its symbol is written, power); the
    /// first operator is `Mul`.
    pub factors: Vec<(UnitOp, Sp, i8)>,
    /// Where.
    pub span: Sp,
}

/// Byte range in the source (the file is implied by the script being checked).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sp {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// A name with its span.
#[derive(Debug, Clone, PartialEq)]
pub struct Name {
    /// The text.
    pub text: String,
    /// Where.
    pub span: Sp,
}

/// A whole script.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Script {
    /// Top-level items in source order.
    pub items: Vec<Item>,
}

/// A top-level item.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// `use hand karlsruhe`, `use backend rapier`, `use shapes sphere` (boxed:
    /// a few per script).
    Use(Box<UseDef>),
    /// `set timestep = 1 ms`.
    Set {
        /// Setting.
        name: Name,
        /// Value.
        value: Expr,
        /// Span.
        span: Sp,
    },
    /// `object` or `fixture` definition.
    Body(Box<BodyDef>),
    /// `hand` definition.
    Hand(HandDef),
    /// `grasp` definition.
    Grasp(GraspDef),
    /// `forces` area.
    Forces(ForcesDef),
    /// `task` definition (shared: the checker keeps it for calls without a copy).
    Task(std::sync::Arc<TaskDef>),
    /// A statement.
    Stmt(Stmt),
}

/// `object NAME = shape(args) { field = expr … }` (or `fixture`).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyDef {
    /// True for `fixture`.
    pub fixture: bool,
    /// Name.
    pub name: Name,
    /// Shape name.
    pub shape: Name,
    /// Shape arguments.
    pub args: Vec<Arg>,
    /// Span of the argument list.
    pub args_span: Sp,
    /// Fields of the block.
    pub fields: Vec<Field>,
    /// Span.
    pub span: Sp,
}

/// `name = expr` inside a block.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Field name.
    pub name: Name,
    /// Value.
    pub value: Expr,
    /// Span.
    pub span: Sp,
}

/// A call argument, positional or named.
#[derive(Debug, Clone, PartialEq)]
pub struct Arg {
    /// The name for `name = expr`.
    pub name: Option<Name>,
    /// Value.
    pub value: Expr,
    /// Span.
    pub span: Sp,
}

/// `hand NAME { pose = …  finger … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct HandDef {
    /// Name.
    pub name: Name,
    /// Fields (`pose`).
    pub fields: Vec<Field>,
    /// Fingers.
    pub fingers: Vec<FingerDef>,
    /// Span.
    pub span: Sp,
}

/// `finger NAME { base = …  joint …  link …  tip … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerDef {
    /// Name.
    pub name: Name,
    /// Parts in order.
    pub parts: Vec<FingerPart>,
    /// Span.
    pub span: Sp,
}

/// One part of a finger definition.
#[derive(Debug, Clone, PartialEq)]
pub enum FingerPart {
    /// `field = expr` (`base`, `compliance`).
    Field(Field),
    /// `joint q1 revolute axis (…) limits […] torque <= …`.
    Joint(Box<JointDef>),
    /// `link (…) mm` or `link at (…) mm rot …`.
    Link {
        /// Offset or pose.
        value: Expr,
        /// Span.
        span: Sp,
    },
    /// `tip point` / `tip hemisphere(radius = …)`.
    Tip {
        /// `None` for `point`.
        shape: Option<(Name, Vec<Arg>)>,
        /// Span.
        span: Sp,
    },
}

/// A joint definition.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDef {
    /// Name.
    pub name: Name,
    /// `revolute` / `prismatic`.
    pub kind: Name,
    /// `axis` option.
    pub axis: Option<Expr>,
    /// `limits` option.
    pub limits: Option<Interval>,
    /// `torque <= …` option.
    pub effort: Option<Expr>,
    /// `home = …` option.
    pub home: Option<Expr>,
    /// Span.
    pub span: Sp,
}

/// `[lo, hi] unit?`.
#[derive(Debug, Clone, PartialEq)]
pub struct Interval {
    /// Lower.
    pub lo: Expr,
    /// Upper.
    pub hi: Expr,
    /// Unit applied to both.
    pub unit: Option<UnitExpr>,
    /// Span.
    pub span: Sp,
}

/// `grasp OBJ with HAND { contacts … normal_force … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspDef {
    /// Object.
    pub object: Name,
    /// Hand.
    pub hand: Option<Name>,
    /// Contacts.
    pub contacts: Vec<ContactDef>,
    /// Normal-force bounds.
    pub bounds: Vec<NormalBound>,
    /// Span.
    pub span: Sp,
}

/// A contact line.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactDef {
    /// Label or finger.
    pub name: Name,
    /// `P` / `PF` / `SF`.
    pub model: Name,
    /// Location.
    pub location: LocationDef,
    /// `mu = …`, `mu_torsion = …`.
    pub mus: Vec<(Name, Expr)>,
    /// `rolls` / `slips` / `fixed` (a `slips(…)` too, as `slips`).
    pub modes: Vec<Name>,
    /// `slips(velocity = …)`: the arguments of each `slips(…)` written.
    pub slides: Vec<(Sp, Vec<Arg>)>,
    /// `tip SHAPE(args)` (the fingertip of a hand-less contact), each one written.
    pub tips: Vec<TipDef>,
    /// Span.
    pub span: Sp,
}

/// `tip point` or `tip SHAPE(args)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TipDef {
    /// The shape and its arguments; `None` for `tip point`.
    pub shape: Option<(Name, Vec<Arg>)>,
    /// Span.
    pub span: Sp,
}

/// Where a contact is.
#[derive(Debug, Clone, PartialEq)]
pub enum LocationDef {
    /// `surface(args)`.
    Surface {
        /// Arguments.
        args: Vec<Arg>,
        /// Span.
        span: Sp,
    },
    /// `point P normal N`.
    PointNormal {
        /// Point.
        point: Expr,
        /// Inward normal.
        normal: Expr,
    },
}

/// `normal_force <= 10 N` / `normal_force in [0, 20] N`.
#[derive(Debug, Clone, PartialEq)]
pub enum NormalBound {
    /// Comparison.
    Cmp {
        /// Operator.
        op: CmpOp,
        /// Value.
        value: Expr,
        /// Span.
        span: Sp,
    },
    /// Interval.
    In(Interval),
}

/// Comparison operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

/// `forces NAME { fx in [..] mN … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcesDef {
    /// Name.
    pub name: Name,
    /// Component ranges.
    pub ranges: Vec<(Name, Interval)>,
    /// `from sweep …`: the area derived from physics runs instead of written.
    pub sweep: Option<Box<SweepDef>>,
    /// Span.
    pub span: Sp,
}

/// `from sweep TASK(args) on BACKEND { x in [..] mm … samples = 64 }`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepDef {
    /// The swept task.
    pub task: Name,
    /// Its arguments.
    pub args: Vec<Arg>,
    /// Span of the call `TASK(args)`.
    pub call_span: Sp,
    /// The backend the runs use.
    pub backend: Name,
    /// The lines of the block, in order.
    pub lines: Vec<SweepLine>,
    /// Span of `from sweep … }`.
    pub span: Sp,
}

/// One line of a sweep block.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepLine {
    /// `offset NAME`: the body whose initial pose is offset.
    Offset(Name),
    /// `x in [lo, hi] mm`: a swept axis.
    Axis(Name, Interval),
    /// `samples = 64`, `margin = 0.1`.
    Set(Name, Expr, Sp),
    /// `force SPEC`: how the runs plan forces over the area being derived.
    Force(ForceSpecDef, Sp),
}

/// `task NAME(params) { … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskDef {
    /// Name.
    pub name: Name,
    /// Parameters with optional defaults.
    pub params: Vec<(Name, Option<Expr>)>,
    /// Body.
    pub body: Vec<Stmt>,
    /// Span.
    pub span: Sp,
}

/// A statement (top level or in a task / repeat body).
#[derive(Debug, Clone, PartialEq)]
pub enum Stmt {
    /// `let x = expr`.
    Let {
        /// Name.
        name: Name,
        /// Value.
        value: Expr,
        /// Span.
        span: Sp,
    },
    /// A move.
    Move(Box<MoveDef>),
    /// `NAME(args)`.
    Call {
        /// Task.
        name: Name,
        /// Arguments.
        args: Vec<Arg>,
        /// Span.
        span: Sp,
    },
    /// `with backend NAME(opts) { … }`: a trial of the body on that backend
    /// (boxed: a rare statement).
    With(Box<WithDef>),
    /// `repeat n { … }`.
    Repeat {
        /// Count.
        count: Expr,
        /// Body.
        body: Vec<Stmt>,
        /// Span.
        span: Sp,
    },
    /// `report …`.
    Report(ReportDef),
    /// `expect …` (boxed: the largest statement, and the rarest).
    Expect(Box<ExpectDef>),
    /// `load OBJ force … moment …`.
    Load {
        /// Object.
        object: Name,
        /// Wrench (boxed: two expressions, in a rare statement).
        wrench: Box<WrenchDef>,
        /// Span.
        span: Sp,
    },
}

/// `use KIND NAME(opts)`.
#[derive(Debug, Clone, PartialEq)]
pub struct UseDef {
    /// `hand` / `backend` / `shapes`.
    pub kind: Name,
    /// The module name.
    pub name: Name,
    /// Backend options `(name = value, …)`, each value an expression or a bare
    /// word (keywords included: `controller = joint`).
    pub opts: Vec<Arg>,
    /// Span of the option list, when there is one.
    pub opts_span: Option<Sp>,
    /// Span.
    pub span: Sp,
}

/// `with backend NAME(opts) { … }`.
#[derive(Debug, Clone, PartialEq)]
pub struct WithDef {
    /// The backend's name.
    pub backend: Name,
    /// Its options, as `use backend` takes them.
    pub opts: Vec<Arg>,
    /// Span of the option list, when there is one.
    pub opts_span: Option<Sp>,
    /// Body.
    pub body: Vec<Stmt>,
    /// Span.
    pub span: Sp,
}

/// `force expr moment expr`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WrenchDef {
    /// Force vector.
    pub force: Option<Expr>,
    /// Moment vector.
    pub moment: Option<Expr>,
}

/// One move.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveDef {
    /// The move keyword.
    pub kind: Name,
    /// Motion.
    pub motion: MotionDef,
    /// Clauses in written order.
    pub clauses: Vec<Clause>,
    /// Span.
    pub span: Sp,
}

/// Motion spec as written.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionDef {
    /// `translate v`.
    Translate(Expr),
    /// `rotate(args)`.
    Rotate(Vec<Arg>, Sp),
    /// `screw(args)`.
    Screw(Vec<Arg>, Sp),
    /// `to pose`.
    To(Expr),
    /// `circle(args)`.
    Circle(Vec<Arg>, Sp),
    /// `path [p, …]`.
    Path(Vec<Expr>),
}

/// A move clause.
#[derive(Debug, Clone, PartialEq)]
pub enum Clause {
    /// `in T`.
    In(Expr, Sp),
    /// `at speed`.
    At(Expr, Sp),
    /// `profile = name`.
    Profile(Name, Sp),
    /// `force spec [load …]`.
    Force(ForceSpecDef, Option<Box<WrenchDef>>, Sp),
    /// `until cond`.
    Until(CondDef, Sp),
    /// `stiffness …`.
    Stiffness(Box<StiffDef>, Sp),
    /// `damping …`.
    Damping(Box<DampDef>, Sp),
}

/// Force spec as written.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceSpecDef {
    /// `internal (λ…) N`.
    Internal(Expr),
    /// `min_normal`.
    MinNormal,
    /// `max_margin(args)`.
    MaxMargin(Vec<Arg>),
    /// `stable(args)`.
    Stable(Vec<Arg>, Sp),
    /// `secure(args)`.
    Secure(Vec<Arg>, Sp),
    /// `optimal over AREA (args)`.
    Optimal(Name, Vec<Arg>),
    /// `barkat(args)`.
    Barkat(Vec<Arg>),
}

/// Stiffness as written.
#[derive(Debug, Clone, PartialEq)]
pub enum StiffDef {
    /// `linear v angular w`.
    Diag {
        /// Linear part.
        linear: Option<Expr>,
        /// Angular part.
        angular: Option<Expr>,
    },
    /// `full (36 numbers)` in SI.
    Full(Vec<Expr>, Sp),
}

/// Damping as written.
#[derive(Debug, Clone, PartialEq)]
pub enum DampDef {
    /// `ratio ζ`.
    Ratio(Expr),
    /// `linear v angular w`.
    Diag {
        /// Linear part.
        linear: Option<Expr>,
        /// Angular part.
        angular: Option<Expr>,
    },
}

/// Condition as written.
#[derive(Debug, Clone, PartialEq)]
pub enum CondDef {
    /// `a or b or …`.
    Or(Vec<CondDef>, Sp),
    /// `a and b and …`.
    And(Vec<CondDef>, Sp),
    /// `contact(a, b)`.
    Contact(Name, Name, Sp),
    /// `slip(f)`.
    Slip(Name, Sp),
    /// `timeout T`.
    Timeout(Expr, Sp),
    /// `q op value`.
    Compare(MeasuredDef, CmpOp, Expr, Sp),
}

impl CondDef {
    /// Span of the condition.
    pub fn span(&self) -> Sp {
        match self {
            CondDef::Or(_, s)
            | CondDef::And(_, s)
            | CondDef::Contact(_, _, s)
            | CondDef::Slip(_, s)
            | CondDef::Timeout(_, s)
            | CondDef::Compare(_, _, _, s) => *s,
        }
    }
}

/// Measured quantity as written.
#[derive(Debug, Clone, PartialEq)]
pub enum MeasuredDef {
    /// `distance(a, b)`.
    Distance(Name, Name, Sp),
    /// `depth(a, b)`.
    Depth(Name, Name, Sp),
    /// `joint(f.q)`.
    Joint(Name, Name, Sp),
    /// `pose(obj).axis`.
    Pose(Name, Name, Sp),
    /// `fx` … `mz`.
    Wrench(Name),
    /// `finger.part`.
    Finger(Name, Name, Sp),
}

impl MeasuredDef {
    /// Span.
    pub fn span(&self) -> Sp {
        match self {
            MeasuredDef::Distance(_, _, s)
            | MeasuredDef::Depth(_, _, s)
            | MeasuredDef::Joint(_, _, s)
            | MeasuredDef::Pose(_, _, s)
            | MeasuredDef::Finger(_, _, s) => *s,
            MeasuredDef::Wrench(n) => n.span,
        }
    }
}

/// `report …`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportDef {
    /// Kind.
    pub kind: ReportKindDef,
    /// Span.
    pub span: Sp,
}

/// Report kinds as written.
#[derive(Debug, Clone, PartialEq)]
pub enum ReportKindDef {
    /// `report grasp`.
    Grasp,
    /// `report forces [with spec]`.
    Forces(Option<ForceSpecDef>),
    /// `report pose(x)`.
    Pose(Name),
    /// `report joints`.
    Joints,
    /// `report tracking`: the tracking errors of the Styx moves so far.
    Tracking,
}

/// `expect …`.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectDef {
    /// Written with `final`.
    pub at_end: bool,
    /// What.
    pub kind: ExpectKindDef,
    /// Span.
    pub span: Sp,
}

/// Expectation kinds as written.
#[derive(Debug, Clone, PartialEq)]
pub enum ExpectKindDef {
    /// `force_closure` / `feasible` / `prehensile`.
    Word(Name),
    /// `q within tol of target`.
    Within(MeasuredDef, Expr, Expr),
    /// `q op v`.
    Compare(MeasuredDef, CmpOp, Expr),
}

/// An expression with its span.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    /// What.
    pub kind: ExprKind,
    /// Where.
    pub span: Sp,
}

/// Binary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// Expression kinds.
#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    /// A number with an optional unit (as written: the span's text).
    Quantity {
        /// Parsed value (may be ±∞ for huge literals: the checker reports it).
        value: f64,
        /// Unit.
        unit: Option<Box<UnitExpr>>,
    },
    /// A name (variable, parameter or enum word like `hooke_jeeves`).
    Word(String),
    /// `-x` (an odd number of minus signs).
    Neg(Box<Expr>),
    /// `first op e op e …`, left to right, one precedence level.
    Chain(Box<Expr>, Vec<(BinOp, Expr)>),
    /// `(a, b, c) unit?`, or `(a) unit` with one element.
    Tuple(Vec<Expr>, Option<Box<UnitExpr>>),
    /// `at pos rot … rpy …`.
    Pose(Box<Expr>, Vec<Orient>),
}

/// An orientation step of a pose literal.
#[derive(Debug, Clone, PartialEq)]
pub enum Orient {
    /// `rot x|y|z angle`.
    Axis(char, Expr, Sp),
    /// `rot (axis) angle`.
    Vector(Expr, Expr, Sp),
    /// `rpy (r, p, y)`.
    Rpy(Expr, Sp),
}
