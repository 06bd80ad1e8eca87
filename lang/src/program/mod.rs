//! The checked program: what the language front end hands to the runtime, in SI units, without source text.
//!
//! Produced by `dexl_lang::check_source` (docs/design.md §1: AST → check → `Program`).
//! Everything is SI (m, kg, s, N, rad) and the field names say the unit
//! (`duration_s`, `radius_m`, `force_n`, `moment_n_m`). Vectors are `[f64; 3]`,
//! poses are a [`Placement`] (position + unit quaternion). Task calls and `repeat`
//! are already expanded: [`Program::statements`] is the ordered list the
//! interpreter executes. Spans are byte offsets into the file named by
//! `Program::files[span.file]`, for error reports only.
//!
//! Conventions kept from the papers: contact normals point INTO the object (the
//! direction a finger pushes, the Karlsruhe paper §4.1); a force area is a box of external
//! wrenches (fx … mz, the Karlsruhe paper §5); FREE_MOVE / GUARDED_MOVE / COMPLIANT_MOVE are
//! the three move types of the Karlsruhe paper §2.

use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

mod distance;
mod ids;
mod statements;
mod sweep;
pub use ids::*;
pub use statements::*;
pub use sweep::*;

/// A rigid pose, the runtime's `math::Pose`: a rotation and a translation (f64).
pub type Pose = nalgebra::Isometry3<f64>;

/// A byte range in a source file, for error reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Span {
    /// Index into [`Program::files`].
    pub file: u32,
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// The whole checked script.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Program {
    /// Source file names; `Span::file` indexes this list (0 = the main script,
    /// then stdlib files in the order they were used, e.g. `<stdlib>/hands/karlsruhe.dex`).
    pub files: Vec<String>,
    /// `set …` and `use backend …`.
    pub settings: Settings,
    /// Movable objects (`object`).
    pub objects: Vec<Object>,
    /// Fixed bodies of the environment (`fixture`).
    pub fixtures: Vec<Fixture>,
    /// Hands (from `hand` definitions and `use hand`).
    pub hands: Vec<Hand>,
    /// Grasps in declaration order; [`Statement::Grasp`] and [`Move::grasp`] index this.
    pub grasps: Vec<Grasp>,
    /// Task force areas (`forces`).
    pub force_areas: Vec<ForceArea>,
    /// The statements to execute, in order, with task calls and `repeat` expanded.
    pub statements: Vec<Statement>,
}

impl Program {
    /// The object with this name.
    pub fn object(&self, name: &str) -> Option<&Object> {
        self.objects.iter().find(|o| o.name == name)
    }
    /// The id of the object with this name.
    pub fn object_id(&self, name: &str) -> Option<ObjectId> {
        self.objects
            .iter()
            .position(|o| o.name == name)
            .map(ObjectId::of)
    }
    /// The id of the fixture with this name.
    pub fn fixture_id(&self, name: &str) -> Option<FixtureId> {
        self.fixtures
            .iter()
            .position(|o| o.name == name)
            .map(FixtureId::of)
    }
    /// The id of the hand with this name.
    pub fn hand_id(&self, name: &str) -> Option<HandId> {
        self.hands
            .iter()
            .position(|o| o.name == name)
            .map(HandId::of)
    }
    /// The id of the force area with this name.
    pub fn force_area_id(&self, name: &str) -> Option<ForceAreaId> {
        self.force_areas
            .iter()
            .position(|o| o.name == name)
            .map(ForceAreaId::of)
    }
    /// The fixture with this name.
    pub fn fixture(&self, name: &str) -> Option<&Fixture> {
        self.fixtures.iter().find(|o| o.name == name)
    }
    /// The hand with this name.
    pub fn hand(&self, name: &str) -> Option<&Hand> {
        self.hands.iter().find(|o| o.name == name)
    }
    /// The force area with this name.
    pub fn force_area(&self, name: &str) -> Option<&ForceArea> {
        self.force_areas.iter().find(|o| o.name == name)
    }
}

/// Global settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Integration / control step (`set timestep = 1 ms`), > 0.
    pub timestep_s: f64,
    /// World the program runs on (`use backend …`); the CLI may override it.
    pub backend: Backend,
    /// Gravity in world coordinates (`set gravity = (0, 0, -9.81) m/s^2`), default −9.81 z.
    pub gravity_m_s2: [f64; 3],
    /// The Styx backend's settings (`use backend styx(…)`, Murray 1989 §4).
    #[serde(default)]
    pub styx: StyxSettings,
    /// The rapier backend's settings (`use backend rapier(…)`).
    #[serde(default)]
    pub rapier: RapierSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            timestep_s: 1e-3,
            backend: Backend::Kinematic,
            gravity_m_s2: [0.0, 0.0, -9.81],
            styx: StyxSettings::default(),
            rapier: RapierSettings::default(),
        }
    }
}

/// `use backend rapier(fingers = …)`: how the rapier backend models a finger of
/// the hand (docs/running.md "The physical model").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RapierSettings {
    /// The finger model (default: a force-controlled ball at the tip).
    pub fingers: RapierFingers,
}

/// The rapier backend's finger models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RapierFingers {
    /// Each finger a force-controlled ball at its tip, its joint torques checked.
    #[default]
    Tips,
    /// Each finger a torque-controlled multibody chain of the hand's links (not yet
    /// able to hold the peg: docs/running.md "The fingers as chains").
    Chains,
}

impl RapierFingers {
    /// Both, with their script names.
    pub const ALL: [(RapierFingers, &'static str); 2] = [
        (RapierFingers::Tips, "tips"),
        (RapierFingers::Chains, "chains"),
    ];
}

/// The world a program runs on (docs/design.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Backend {
    /// Exact kinematics, no physics (the default).
    Kinematic,
    /// rapier3d physics.
    Rapier,
    /// Planar two-finger Styx dynamics (Murray 1989).
    Styx,
}

impl Backend {
    /// Every backend a script may name, with whether this build can run it: the
    /// one place that says which backends are available (the checker refuses an
    /// unavailable one with `dexl::run::backend`, as the run would).
    pub const ALL: &'static [(Backend, &'static str, bool)] = &[
        (Backend::Kinematic, "kinematic", true),
        (Backend::Rapier, "rapier", true),
        (Backend::Styx, "styx", true),
    ];

    /// The backend's name as written in scripts.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(b, _, _)| *b == self)
            .map_or("kinematic", |(_, n, _)| n)
    }

    /// The backend a script names, if any.
    pub fn from_name(name: &str) -> Option<Backend> {
        Self::ALL
            .iter()
            .find(|(_, n, _)| *n == name)
            .map(|(b, _, _)| *b)
    }

    /// Whether this build can run the backend.
    pub fn available(self) -> bool {
        Self::ALL.iter().any(|(b, _, ok)| *b == self && *ok)
    }

    /// The error message and help line for a backend this build cannot run.
    pub fn unavailable_message(self) -> (String, &'static str) {
        (
            format!("the {} backend is not available in this build", self.name()),
            "run on the kinematic backend: `--backend kinematic` or `use backend kinematic`",
        )
    }
}

/// The control law of the Styx backend (Murray 1989 §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StyxController {
    /// Individual joint control (eq. 3.4).
    Joint,
    /// Force transformation (eq. 3.6).
    ForceTransform,
    /// Generalised computed torque (eq. 3.7).
    ComputedTorque,
    /// Natural control (eq. 3.10).
    Natural,
    /// Stiffness control (eq. 3.11).
    Stiffness,
}

impl StyxController {
    /// All five, in the paper's order, with their script names.
    pub const ALL: [(StyxController, &'static str); 5] = [
        (StyxController::Joint, "joint"),
        (StyxController::ForceTransform, "force_transform"),
        (StyxController::ComputedTorque, "computed_torque"),
        (StyxController::Natural, "natural"),
        (StyxController::Stiffness, "stiffness"),
    ];

    /// The name as written in scripts.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("computed_torque", |(_, n)| n)
    }
}

/// How K_p = ω_n², K_v = 2ζω_n enter the natural and stiffness laws (Murray 1989
/// §4.1 "fixed", §4.2 "equivalent": scaled by the diagonal of M_h at the grasp).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StyxGains {
    /// The same numbers as the other laws (§4.1).
    Fixed,
    /// Scaled by the hand's inertia in object coordinates (§4.2).
    Equivalent,
}

/// The internal force the Styx controller adds (Murray 1989 §3.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StyxInternal {
    /// A constant squeeze: the move's `force internal (s) N`, else 0.3 N.
    Constant,
    /// The smallest squeeze ≥ `min_n` that puts the forces the motion needs inside
    /// a design cone of coefficient `design_mu`.
    Minimum {
        /// Design friction coefficient μ_d.
        design_mu: f64,
        /// Smallest squeeze (N).
        min_n: f64,
    },
}

/// `use backend styx(controller = …, gains = …, update_rate = …, control_rate = …,
/// radius_estimate = …, internal = …)`; the defaults are Murray 1989 §4's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StyxSettings {
    /// The control law (default computed torque).
    pub controller: StyxController,
    /// Gain scaling of the natural and stiffness laws (default fixed, §4.1).
    pub gains: StyxGains,
    /// Update loop rate (Hz, default 25).
    pub update_hz: f64,
    /// Control loop rate (Hz, default 120).
    pub control_hz: f64,
    /// The object radius the controller assumes (m); `None`: the true one.
    pub radius_estimate_m: Option<f64>,
    /// The internal force (default constant).
    pub internal: StyxInternal,
}

impl Default for StyxSettings {
    fn default() -> Self {
        StyxSettings {
            controller: StyxController::ComputedTorque,
            gains: StyxGains::Fixed,
            update_hz: 25.0,
            control_hz: 120.0,
            radius_estimate_m: None,
            internal: StyxInternal::Constant,
        }
    }
}

/// A rigid transform: position (m) and orientation as a unit quaternion `[w, x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Translation, m.
    pub position_m: [f64; 3],
    /// Unit quaternion `[w, x, y, z]`.
    pub rotation_wxyz: [f64; 4],
}

impl Default for Placement {
    fn default() -> Self {
        Placement::IDENTITY
    }
}

impl Placement {
    /// No translation, no rotation.
    pub const IDENTITY: Placement = Placement {
        position_m: [0.0; 3],
        rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
    };

    /// As a nalgebra isometry ([`Pose`]).
    pub fn to_pose(&self) -> Pose {
        let [w, x, y, z] = self.rotation_wxyz;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let [px, py, pz] = self.position_m;
        Pose::from_parts(Translation3::new(px, py, pz), q)
    }

    /// From a nalgebra isometry.
    pub fn from_pose(p: &Pose) -> Placement {
        let q = p.rotation.quaternion();
        Placement {
            position_m: [p.translation.x, p.translation.y, p.translation.z],
            rotation_wxyz: [q.w, q.i, q.j, q.k],
        }
    }

    /// Translation only.
    pub fn translation(position_m: [f64; 3]) -> Placement {
        Placement {
            position_m,
            rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
        }
    }

    /// Position as a nalgebra vector.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::from(self.position_m)
    }
}

/// Analytic shapes (docs/design.md §2 geometry), parameters in SI. Each shape's own frame:
/// centred at the origin unless noted, symmetry axis z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// Sphere about the origin.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
    /// Cylinder along z, z ∈ [−h/2, h/2].
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// Ellipsoid x²/a² + y²/b² + z²/c² = 1.
    Ellipsoid {
        /// Semi-axes (a, b, c), m.
        semi_axes_m: [f64; 3],
    },
    /// Axis-aligned box centred at the origin.
    Box {
        /// Edge lengths (x, y, z), m.
        size_m: [f64; 3],
    },
    /// The plane z = 0, outward normal +z (the solid side is z < 0).
    Plane,
    /// Cone with its base circle (radius) in z = 0 and apex at z = height.
    Cone {
        /// Base radius, m.
        radius_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// Torus about z: major radius R (centre to tube centre), minor radius r (tube).
    Torus {
        /// R, m.
        major_radius_m: f64,
        /// r, m.
        minor_radius_m: f64,
    },
    /// Box with a cylindrical through-hole along z at its centre.
    PlateWithHole {
        /// Edge lengths (x, y, z), m.
        size_m: [f64; 3],
        /// Hole radius, m.
        hole_radius_m: f64,
        /// Width (= depth) of the 45° chamfer at the hole's top rim, m; 0 for none.
        #[serde(default, skip_serializing_if = "is_zero")]
        chamfer_m: f64,
    },
}

/// How far (m, times 1 + |p| in m) a contact point may lie from its object's
/// surface and still be on it: the rounding of coordinates written in mm.
pub const ON_SURFACE_TOL_M: f64 = 1e-5;

impl Shape {
    /// The centroid of the solid of uniform density, in the script's frame of the
    /// shape (m): the default centre of mass of an object, about which its default
    /// inertia is taken. A cone's is a quarter of its height above its base; every
    /// other shape is symmetric about its origin.
    pub fn centroid_m(&self) -> [f64; 3] {
        match *self {
            Shape::Cone { height_m, .. } => [0.0, 0.0, height_m / 4.0],
            _ => [0.0; 3],
        }
    }
}

/// Whether a length is zero (a chamfer not written is not serialised).
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A movable object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// Name in the script.
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// Mass, kg (> 0).
    pub mass_kg: f64,
    /// Initial pose in the world (hand base frame).
    pub pose: Placement,
    /// Centre of mass in the object frame (`com = (…) mm`), m; by default the
    /// shape's centroid ([`Shape::centroid_m`]).
    pub center_of_mass_m: [f64; 3],
    /// Inertia about the centre of mass, object axes, kg·m² (`inertia = (Ixx, Iyy, Izz) kg*m^2`).
    pub inertia_kg_m2: Option<[[f64; 3]; 3]>,
    /// Definition span.
    pub span: Span,
}

/// A fixed body of the environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fixture {
    /// Name in the script.
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// Pose in the world.
    pub pose: Placement,
    /// Contact stiffness the kinematic backend uses for it (`stiffness = 10 N/mm`), N/m.
    pub stiffness_n_m: Option<f64>,
    /// Definition span.
    pub span: Span,
}

/// A multi-fingered hand: serial-chain fingers on a common base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hand {
    /// Name.
    pub name: String,
    /// Hand base frame in the world (`pose = …`), identity by default.
    pub pose: Placement,
    /// Fingers in definition order.
    pub fingers: Vec<Finger>,
    /// Definition span.
    pub span: Span,
}

impl Hand {
    /// The finger with this name.
    pub fn finger(&self, name: &str) -> Option<&Finger> {
        self.fingers.iter().find(|f| f.name == name)
    }
}

/// One finger: base frame, joints outward from the base, fingertip.
///
/// Chain: `hand_from_tip = base · J₁.offset · M₁(q₁) · J₂.offset · M₂(q₂) … · tip.offset`,
/// with Mᵢ a rotation about (revolute) or translation along (prismatic) `axis`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finger {
    /// Name (`f1`).
    pub name: String,
    /// Finger base frame in the hand frame.
    pub base: Placement,
    /// Joints from the base outward (at least one).
    pub joints: Vec<Joint>,
    /// Fingertip.
    pub tip: Tip,
    /// Always `None`: a finger's lumped `compliance` is refused by the checker
    /// (`dexl::hand::compliance`, no model uses it); kept for the JSON's shape.
    pub compliance_m_per_n: Option<f64>,
    /// Definition span.
    pub span: Span,
}

/// Joint type.
pub use crate::vocab::JointKind;

/// One joint of a finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Name (`q1`), unique within its finger.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// Fixed transform from the previous joint frame (or the finger base) to this
    /// joint's frame: the link(s) written before the joint.
    pub offset: Placement,
    /// Joint limits [lower, upper] (rad or m), lower ≤ upper; ±∞ when not given
    /// (serialised as null).
    #[serde(with = "inf_pair_as_null")]
    pub limits: [f64; 2],
    /// Actuator limit: |τ| ≤ N·m (revolute) or |F| ≤ N (prismatic).
    pub effort_limit: Option<f64>,
    /// Initial joint value (rad or m), 0 unless `home = …`.
    pub home: f64,
    /// Definition span.
    pub span: Span,
}

/// Fingertip geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Tip {
    /// A point at `offset_m` in the last joint frame.
    Point {
        /// Offset from the last joint frame, m.
        offset_m: [f64; 3],
    },
    /// A hemisphere whose centre is at `offset_m` in the last joint frame.
    Hemisphere {
        /// Centre offset from the last joint frame, m.
        offset_m: [f64; 3],
        /// Radius, m.
        radius_m: f64,
    },
}

/// Contact model (the Karlsruhe paper §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactModelKind {
    /// Frictionless point.
    P,
    /// Point with friction.
    PF,
    /// Soft finger.
    SF,
}

/// Whether a contact rolls, slips or stays fixed on the object during moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContactMode {
    /// Rolling without slipping (default).
    Rolls,
    /// Sliding allowed.
    Slips,
    /// Fixed contact point (no rolling).
    Fixed,
}

/// A grasp of an object, by a hand or analysed alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// The grasped object.
    pub object: ObjectId,
    /// The hand, when the grasp is `with` one; contacts then name its fingers.
    pub hand: Option<HandId>,
    /// Contacts.
    pub contacts: Vec<GraspContact>,
    /// Bounds on every normal force (`normal_force <= 10 N`), N; a contact's own bounds override.
    pub normal_force_n: Bounds,
    /// Definition span.
    pub span: Span,
}

/// Closed interval [min, max]; `max` may be +∞.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower bound.
    pub min: f64,
    /// Upper bound (f64::INFINITY when unbounded; serialised as null).
    #[serde(with = "inf_as_null")]
    pub max: f64,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            min: 0.0,
            max: f64::INFINITY,
        }
    }
}

/// One contact of a grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspContact {
    /// Label (`c1`) or finger name (`f1`).
    pub name: String,
    /// The finger making this contact (Some exactly when the grasp has a hand).
    pub finger: Option<FingerRef>,
    /// Where the contact is on the object.
    pub location: ContactLocation,
    /// Contact point in the object frame, m (resolved from the location).
    pub point_m: [f64; 3],
    /// Unit INWARD normal in the object frame (resolved from the location).
    pub normal: [f64; 3],
    /// Contact model.
    pub model: ContactModelKind,
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Torsional friction (SF): |m_n| ≤ γ f_n, γ in m.
    pub mu_torsion_m: f64,
    /// Rolling / slipping / fixed.
    pub mode: ContactMode,
    /// The prescribed slide of a `slips(velocity = …)` contact: it slides over the
    /// object during moves, with kinetic friction (docs/math/contact_kinematics.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slide: Option<Slide>,
    /// Per-contact normal force bounds (override the grasp's), N.
    pub normal_force_n: Option<Bounds>,
    /// Coefficient of rolling resistance κ_f of the fingertip (Montana §3, eq. 7:
    /// τ_d = −κ_f F_n ω), m·s (`rolling_resistance = 2 mm*s`); `None`: 2 mm·s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_resistance_m_s: Option<f64>,
    /// The fingertip of a hand-less contact (`tip sphere(…)`, `tip
    /// curvatures(…)`); `None`: a flat pad, or the hand's finger's tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<ContactTip>,
    /// Definition span.
    pub span: Span,
}

/// The prescribed slide of a sliding contact (`slips(velocity = (5, 0) mm/s)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Slide {
    /// Velocity of the fingertip over the object surface at the contact, in the
    /// contact frame's tangent axes (x, y), m/s; never zero.
    pub velocity_m_s: [f64; 2],
    /// Span of the `slips(…)`.
    pub span: Span,
}

/// The rolling resistance Montana's analysis uses when a contact gives none, m·s.
pub const DEFAULT_ROLLING_RESISTANCE_M_S: f64 = 0.002;

/// The fingertip of a hand-less contact, for Montana's analysis (Montana §2: the
/// curvature form K_f of the finger at the contact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ContactTip {
    /// A ball of this radius (m): K_f = I / R, convex.
    Sphere {
        /// Radius, m (> 0).
        radius_m: f64,
    },
    /// Principal curvatures (1/m; positive convex, negative concave, 0 flat) and
    /// the direction of the first, in the object frame (a unit vector not along the
    /// contact normal; it is projected onto the tangent plane).
    Curvatures {
        /// Curvature along `direction`, 1/m.
        k1_per_m: f64,
        /// Curvature across it, 1/m.
        k2_per_m: f64,
        /// Unit direction of `k1`, object frame.
        direction: [f64; 3],
    },
}

/// A contact location as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ContactLocation {
    /// Shape coordinates (`at surface(angle = 0 deg, z = 10 mm)`), validated against the shape.
    Surface(SurfaceCoords),
    /// Explicit point and inward normal in the object frame.
    PointNormal {
        /// Point, m.
        point_m: [f64; 3],
        /// Unit inward normal.
        normal: [f64; 3],
    },
}

/// Box face, named by its outward normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BoxFace {
    /// +x face.
    PosX,
    /// −x face.
    NegX,
    /// +y face.
    PosY,
    /// −y face.
    NegY,
    /// +z face.
    PosZ,
    /// −z face.
    NegZ,
}

/// Surface coordinates per shape, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SurfaceCoords {
    /// Sphere and ellipsoid: longitude about z from +x, latitude from the xy plane.
    LongitudeLatitude {
        /// rad.
        longitude_rad: f64,
        /// rad, in [−π/2, π/2].
        latitude_rad: f64,
    },
    /// Cylinder or cone mantle: angle about z from +x and height z.
    AngleHeight {
        /// rad.
        angle_rad: f64,
        /// m.
        z_m: f64,
    },
    /// A box (or plate) face with in-face coordinates: ±x face (y, z), ±y face (x, z), ±z face (x, y).
    Face {
        /// Which face.
        face: BoxFace,
        /// First in-face coordinate, m.
        u_m: f64,
        /// Second in-face coordinate, m.
        v_m: f64,
    },
    /// The plane z = 0: (x, y).
    PlaneXY {
        /// m.
        x_m: f64,
        /// m.
        y_m: f64,
    },
    /// Torus: u about z, v about the tube.
    Torus {
        /// rad.
        u_rad: f64,
        /// rad.
        v_rad: f64,
    },
}

/// A task force area: a box of external wrenches on the object (the Karlsruhe paper §5),
/// components not written are [0, 0].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceArea {
    /// Name.
    pub name: String,
    /// [lo, hi] of fx, fy, fz, N.
    pub force_n: [[f64; 2]; 3],
    /// [lo, hi] of mx, my, mz, N·m.
    pub moment_n_m: [[f64; 2]; 3],
    /// Definition span.
    pub span: Span,
    /// The sweep that derives the bounds (`from sweep …`); `None` for a written area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<Box<Sweep>>,
}

impl ForceArea {
    /// Whether the area waits for its sweep: derived from physics, not yet filled in.
    pub fn pending(&self) -> bool {
        self.sweep.as_ref().is_some_and(|s| !s.derived)
    }
}

/// An external wrench on an object about its origin, object coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WrenchSi {
    /// Force, N.
    pub force_n: [f64; 3],
    /// Moment, N·m.
    pub moment_n_m: [f64; 3],
}

/// Serialise ±∞ as JSON null (JSON has no infinity).
mod inf_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// Serialise a `[lower, upper]` pair with ±∞ as JSON null (−∞ below, +∞ above).
mod inf_pair_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
        let f = |x: f64| x.is_finite().then_some(x);
        [f(v[0]), f(v[1])].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let [lo, hi] = <[Option<f64>; 2]>::deserialize(d)?;
        Ok([lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_round_trips_through_pose() {
        let p = Placement {
            position_m: [0.01, -0.02, 0.15],
            rotation_wxyz: [(0.5f64).sqrt(), 0.0, 0.0, (0.5f64).sqrt()],
        };
        let back = Placement::from_pose(&p.to_pose());
        for i in 0..3 {
            assert!((back.position_m[i] - p.position_m[i]).abs() < 1e-15);
        }
        for i in 0..4 {
            assert!((back.rotation_wxyz[i] - p.rotation_wxyz[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn unbounded_max_serialises_as_null() {
        let b = Bounds::default();
        let s = serde_json::to_string(&b).expect("serialise");
        assert_eq!(s, r#"{"min":0.0,"max":null}"#);
        let back: Bounds = serde_json::from_str(&s).expect("parse");
        assert_eq!(back.max, f64::INFINITY);
    }
}
