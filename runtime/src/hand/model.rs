//! Hand description (`HandModel`, constant) and per-step data (`HandState`), after
//! Pinocchio's Model/Data split. Each finger is a serial chain of revolute or
//! prismatic joints on a base pose `hA_b` in the hand frame C_h, ending in a
//! hemispherical fingertip (the Karlsruhe paper §3.2 and §7: `hA_b`, `bA_f`; Murray 1989 App. A.1).
//!
//! Frame convention. For joint `i` of a finger, the frame *before* the joint is
//! `prev · offset_i` (`prev` = the finger base for `i = 0`, else link frame `i−1`);
//! the link frame `i` is that frame moved by the joint: a rotation by `q_i` about
//! `axis_i` (revolute) or a translation by `q_i · axis_i` (prismatic). The
//! fingertip frame is `link_{n−1} · tip.offset`; its origin is the centre of the
//! fingertip hemisphere, whose pole points along the tip frame's +x axis.
//! Inertial parameters of link `i` are given in link frame `i`.

use nalgebra::{DVector, Matrix3, Unit, Vector3};

use crate::math::Pose;

/// Errors in a hand description or in the per-finger data passed to the hand
/// algorithms. Every variant names the finger it concerns.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum HandError {
    /// A hand needs at least one finger.
    NoFingers {
        /// Hand name.
        hand: String,
    },
    /// Two fingers share a name.
    DuplicateFinger {
        /// The repeated name.
        finger: String,
    },
    /// A finger has no joints.
    NoJoints {
        /// Finger name.
        finger: String,
    },
    /// A joint parameter is invalid (zero axis, `lo > hi`, non-positive effort
    /// limit, non-finite number, negative mass, ...).
    InvalidJoint {
        /// Finger name.
        finger: String,
        /// Joint index (0 = closest to the base).
        joint: usize,
        /// What is wrong.
        reason: String,
    },
    /// The fingertip radius is negative or not finite, or the tip offset is not finite.
    InvalidTip {
        /// Finger name.
        finger: String,
        /// What is wrong.
        reason: String,
    },
    /// No finger of that name (or index) in the hand.
    UnknownFinger {
        /// The name (or index, as text) asked for.
        finger: String,
    },
    /// A per-finger list (joint vectors, contact points) has the wrong length.
    FingerCount {
        /// Hand name.
        hand: String,
        /// What the list holds.
        what: &'static str,
        /// Number of fingers.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A joint vector has the wrong length for the finger.
    DimensionMismatch {
        /// Finger name.
        finger: String,
        /// Number of joints of the finger.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A joint torque (force) exceeds the joint's effort limit.
    EffortLimit {
        /// Finger name.
        finger: String,
        /// Joint index (0 = closest to the base).
        joint: usize,
        /// The effort asked for (N·m or N).
        effort: f64,
        /// The limit |effort| ≤ limit.
        limit: f64,
    },
    /// A joint vector or a target contains NaN or ±∞.
    NonFinite {
        /// Finger name.
        finger: String,
        /// Which input.
        what: &'static str,
    },
}

impl std::fmt::Display for HandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HandError::NoFingers { hand } => write!(f, "hand `{hand}` has no fingers"),
            HandError::DuplicateFinger { finger } => {
                write!(f, "two fingers are named `{finger}`")
            }
            HandError::NoJoints { finger } => write!(f, "finger `{finger}` has no joints"),
            HandError::InvalidJoint {
                finger,
                joint,
                reason,
            } => write!(f, "finger `{finger}`, joint {}: {reason}", joint + 1),
            HandError::InvalidTip { finger, reason } => {
                write!(f, "finger `{finger}` fingertip: {reason}")
            }
            HandError::FingerCount {
                hand,
                what,
                expected,
                found,
            } => write!(
                f,
                "hand `{hand}` has {expected} fingers, but {found} {what} were given"
            ),
            HandError::UnknownFinger { finger } => write!(f, "no finger `{finger}` in the hand"),
            HandError::DimensionMismatch {
                finger,
                expected,
                found,
            } => write!(
                f,
                "finger `{finger}` has {expected} joints, but {found} values were given"
            ),
            HandError::EffortLimit {
                finger,
                joint,
                effort,
                limit,
            } => write!(
                f,
                "finger `{finger}`, joint {}: effort {effort:.6} exceeds its limit {limit:.6} by {:.6}",
                joint + 1,
                effort.abs() - limit
            ),
            HandError::NonFinite { finger, what } => {
                write!(f, "finger `{finger}`: {what} is not finite")
            }
        }
    }
}

impl std::error::Error for HandError {}

/// Kind of a one-degree-of-freedom joint: the checked program's word for it.
pub use dexl_lang::vocab::JointKind;

/// Closed interval `[lo, hi]` of admissible joint positions (rad or m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl JointLimits {
    /// The interval `[lo, hi]` (checked when the hand is built).
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// `[lo, hi]` given in degrees, stored in radians.
    pub fn degrees(lo: f64, hi: f64) -> Self {
        Self::new(lo.to_radians(), hi.to_radians())
    }

    /// `q` moved into the interval.
    pub fn clamp(&self, q: f64) -> f64 {
        q.max(self.lo).min(self.hi)
    }

    /// Whether `lo − tol ≤ q ≤ hi + tol`.
    pub fn contains(&self, q: f64, tol: f64) -> bool {
        q >= self.lo - tol && q <= self.hi + tol
    }
}

/// Mass, centre of mass and rotational inertia of one link, in its link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, link-frame axes (kg·m²).
    pub inertia: Matrix3<f64>,
}

impl LinkInertia {
    /// A massless link.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    /// A body made of point masses `(m, position in the link frame)`; its inertia
    /// about the common centre of mass is `Σ m (|d|² I − d dᵀ)`.
    pub fn point_masses(points: &[(f64, Vector3<f64>)]) -> Self {
        let mass: f64 = points.iter().map(|(m, _)| m).sum();
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = points.iter().map(|(m, p)| p * *m).sum::<Vector3<f64>>() / mass;
        let inertia = points.iter().fold(Matrix3::zeros(), |acc, (m, p)| {
            let d = p - com;
            acc + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m
        });
        Self { mass, com, inertia }
    }

    /// A thin uniform rod of `mass` from the link origin to `end` (link frame):
    /// centre of mass at `end / 2`, inertia `m L²/12` about the transverse axes.
    pub fn rod(mass: f64, end: Vector3<f64>) -> Self {
        let l2 = end.norm_squared();
        let u = if l2 > 0.0 {
            end / l2.sqrt()
        } else {
            Vector3::zeros()
        };
        Self {
            mass,
            com: end / 2.0,
            inertia: (Matrix3::identity() - u * u.transpose()) * (mass * l2 / 12.0),
        }
    }

    /// This body and `other` (both in the same frame) as one rigid body.
    pub fn combine(&self, other: &LinkInertia) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &LinkInertia| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        Self {
            mass,
            com,
            inertia: shift(self) + shift(other),
        }
    }
}

/// One joint of a finger and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame (normalised when the hand is built).
    pub axis: Vector3<f64>,
    /// Fixed transform from the previous frame (finger base or previous link) to
    /// the joint frame: the link offset.
    pub offset: Pose,
    /// Admissible positions.
    pub limits: JointLimits,
    /// Largest joint torque (N·m, revolute) or force (N, prismatic) magnitude.
    pub effort_max: f64,
    /// Inertia of the link this joint moves, in its link frame.
    pub inertia: LinkInertia,
    /// Reflected rotor inertia added to the diagonal of the mass matrix
    /// (kg·m² or kg), Pinocchio's `armature`.
    pub armature: f64,
    /// Servo gains of a physics backend's joint PD; `None`: the default of
    /// [`servo`](super::servo).
    pub gains: Option<super::servo::JointGains>,
}

impl Joint {
    /// A revolute joint: `axis` in the joint frame, `offset` from the previous
    /// frame, `limits` in rad, `tau_max` in N·m. Massless until [`Joint::with_inertia`].
    pub fn revolute(axis: Vector3<f64>, offset: Pose, limits: JointLimits, tau_max: f64) -> Self {
        Self {
            kind: JointKind::Revolute,
            axis,
            offset,
            limits,
            effort_max: tau_max,
            inertia: LinkInertia::zero(),
            armature: 0.0,
            gains: None,
        }
    }

    /// A prismatic joint: `axis` in the joint frame, `offset` from the previous
    /// frame, `limits` in m, `force_max` in N.
    pub fn prismatic(
        axis: Vector3<f64>,
        offset: Pose,
        limits: JointLimits,
        force_max: f64,
    ) -> Self {
        Self {
            kind: JointKind::Prismatic,
            ..Self::revolute(axis, offset, limits, force_max)
        }
    }

    /// The same joint with the inertia of its link.
    pub fn with_inertia(mut self, inertia: LinkInertia) -> Self {
        self.inertia = inertia;
        self
    }

    /// The same joint with a rotor (armature) inertia.
    pub fn with_armature(mut self, armature: f64) -> Self {
        self.armature = armature;
        self
    }
}

/// The hemispherical fingertip fixed to the last link.
#[derive(Debug, Clone, PartialEq)]
pub struct Fingertip {
    /// Hemisphere radius (m); 0 for a point fingertip.
    pub radius: f64,
    /// Transform from the last link frame to the tip frame, whose origin is the
    /// hemisphere centre and whose +x axis is the hemisphere's pole.
    pub offset: Pose,
}

/// One finger: a named serial chain on a base pose in the hand frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerModel {
    /// Name used by scripts and errors (`f1`, `left`, ...).
    pub name: String,
    /// Finger base frame in the hand frame (`hA_b`, `hr_b` of the Karlsruhe paper §7).
    pub base: Pose,
    /// Joints from the base outwards.
    pub joints: Vec<Joint>,
    /// Fingertip (a point tip at the last link frame until [`FingerModel::tip`]).
    pub tip: Fingertip,
}

impl FingerModel {
    /// A finger with no joints yet, based at `base` in the hand frame.
    pub fn new(name: impl Into<String>, base: Pose) -> Self {
        Self {
            name: name.into(),
            base,
            joints: Vec::new(),
            tip: Fingertip {
                radius: 0.0,
                offset: Pose::identity(),
            },
        }
    }

    /// Appends a joint (outwards).
    pub fn joint(mut self, joint: Joint) -> Self {
        self.joints.push(joint);
        self
    }

    /// Sets the fingertip: hemisphere `radius` (m) and the tip frame `offset`
    /// from the last link frame.
    pub fn tip(mut self, radius: f64, offset: Pose) -> Self {
        self.tip = Fingertip { radius, offset };
        self
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks `q` against this finger: length and finiteness.
    pub fn check_q(&self, q: &DVector<f64>, what: &'static str) -> Result<(), HandError> {
        if q.len() != self.dof() {
            return Err(HandError::DimensionMismatch {
                finger: self.name.clone(),
                expected: self.dof(),
                found: q.len(),
            });
        }
        if q.as_slice().iter().any(|x| !x.is_finite()) {
            return Err(HandError::NonFinite {
                finger: self.name.clone(),
                what,
            });
        }
        Ok(())
    }

    /// `q` with every joint clamped into its limits.
    pub fn clamp(&self, q: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            q.len(),
            q.iter().zip(&self.joints).map(|(x, j)| j.limits.clamp(*x)),
        )
    }

    /// Effort limits τ_max per joint (N·m or N).
    pub fn effort_limits(&self) -> DVector<f64> {
        DVector::from_iterator(self.dof(), self.joints.iter().map(|j| j.effort_max))
    }

    /// Checks `|τ_i| ≤ τ_max,i`; the error names the joint that exceeds its limit
    /// by the most.
    pub fn check_efforts(&self, tau: &DVector<f64>) -> Result<(), HandError> {
        self.check_q(tau, "joint efforts")?;
        let worst = tau
            .iter()
            .zip(&self.joints)
            .enumerate()
            .map(|(i, (t, j))| (i, t.abs() - j.effort_max))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((joint, excess)) if excess > 0.0 => Err(HandError::EffortLimit {
                finger: self.name.clone(),
                joint,
                effort: tau[joint],
                limit: self.joints[joint].effort_max,
            }),
            _ => Ok(()),
        }
    }

    /// The neutral configuration: every joint at 0 clamped into its limits.
    pub fn neutral(&self) -> DVector<f64> {
        self.clamp(&DVector::zeros(self.dof()))
    }

    fn validate(&mut self) -> Result<(), HandError> {
        let finger = self.name.clone();
        if self.joints.is_empty() {
            return Err(HandError::NoJoints { finger });
        }
        let finite_pose = |p: &Pose| {
            p.translation.vector.iter().all(|x| x.is_finite())
                && p.rotation.coords.iter().all(|x| x.is_finite())
        };
        if !finite_pose(&self.base) {
            return Err(HandError::InvalidJoint {
                finger,
                joint: 0,
                reason: "the finger base pose is not finite".into(),
            });
        }
        for (i, j) in self.joints.iter_mut().enumerate() {
            let bad = |reason: String| HandError::InvalidJoint {
                finger: finger.clone(),
                joint: i,
                reason,
            };
            let n = j.axis.norm();
            if !n.is_finite() || n < 1e-12 {
                return Err(bad(format!("axis {:?} is zero or not finite", j.axis)));
            }
            j.axis = Unit::new_normalize(j.axis).into_inner();
            if !finite_pose(&j.offset) {
                return Err(bad("link offset is not finite".into()));
            }
            if !(j.limits.lo.is_finite() && j.limits.hi.is_finite()) || j.limits.lo > j.limits.hi {
                return Err(bad(format!(
                    "limits [{}, {}] are not an interval",
                    j.limits.lo, j.limits.hi
                )));
            }
            // +∞ is a joint without an effort limit (the script wrote none).
            if j.effort_max.is_nan() || j.effort_max <= 0.0 {
                return Err(bad(format!(
                    "effort limit {} must be positive",
                    j.effort_max
                )));
            }
            let inertia_ok = j.inertia.mass.is_finite()
                && j.inertia.mass >= 0.0
                && j.inertia.com.iter().all(|x| x.is_finite())
                && j.inertia.inertia.iter().all(|x| x.is_finite())
                && j.armature.is_finite()
                && j.armature >= 0.0;
            if !inertia_ok {
                return Err(bad(
                    "negative or non-finite mass, inertia or armature".into()
                ));
            }
        }
        if !(self.tip.radius.is_finite() && self.tip.radius >= 0.0) {
            return Err(HandError::InvalidTip {
                finger,
                reason: format!("radius {} must be ≥ 0", self.tip.radius),
            });
        }
        if !finite_pose(&self.tip.offset) {
            return Err(HandError::InvalidTip {
                finger,
                reason: "tip offset is not finite".into(),
            });
        }
        Ok(())
    }
}

/// A hand: its fingers, each a serial chain in the hand frame C_h. Constant
/// during a run; built (and checked) once by [`HandModel::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct HandModel {
    /// Hand name (`karlsruhe`, `styx`, `barkat`, or a script's own).
    pub name: String,
    fingers: Vec<FingerModel>,
}

impl HandModel {
    /// Checks the fingers (non-empty chains, unit axes, intervals, positive
    /// effort limits, tip radius ≥ 0, unique names) and builds the hand.
    pub fn new(name: impl Into<String>, fingers: Vec<FingerModel>) -> Result<Self, HandError> {
        let name = name.into();
        if fingers.is_empty() {
            return Err(HandError::NoFingers { hand: name });
        }
        let mut fingers = fingers;
        for (i, f) in fingers.iter().enumerate() {
            if fingers[..i].iter().any(|g| g.name == f.name) {
                return Err(HandError::DuplicateFinger {
                    finger: f.name.clone(),
                });
            }
        }
        for f in &mut fingers {
            f.validate()?;
        }
        Ok(Self { name, fingers })
    }

    /// The fingers in order.
    pub fn fingers(&self) -> &[FingerModel] {
        &self.fingers
    }

    /// Finger `i`, or `UnknownFinger`.
    pub fn finger(&self, i: usize) -> Result<&FingerModel, HandError> {
        self.fingers.get(i).ok_or_else(|| HandError::UnknownFinger {
            finger: format!("#{i}"),
        })
    }

    /// Index of the finger called `name`.
    pub fn finger_index(&self, name: &str) -> Result<usize, HandError> {
        self.fingers
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| HandError::UnknownFinger {
                finger: name.to_string(),
            })
    }

    /// Total number of joints of the hand.
    pub fn nq(&self) -> usize {
        self.fingers.iter().map(FingerModel::dof).sum()
    }
}

/// Per-step data of a hand (Pinocchio's `Data`): joint positions and velocities
/// per finger and the forward-kinematics workspace filled by
/// [`HandState::update_kinematics`](crate::hand::HandState::update_kinematics).
#[derive(Debug, Clone, PartialEq)]
pub struct HandState {
    /// Joint positions per finger (rad or m).
    pub q: Vec<DVector<f64>>,
    /// Joint velocities per finger (rad/s or m/s).
    pub qd: Vec<DVector<f64>>,
    /// Link frames and tip frame per finger, as of the last kinematics update.
    pub kinematics: Vec<crate::hand::FingerKinematics>,
}

impl HandState {
    /// The hand at rest in its neutral configuration (0 clamped into the limits),
    /// kinematics already computed.
    pub fn new(model: &HandModel) -> Self {
        let q: Vec<_> = model.fingers.iter().map(FingerModel::neutral).collect();
        let qd = model
            .fingers
            .iter()
            .map(|f| DVector::zeros(f.dof()))
            .collect();
        let kinematics = model
            .fingers
            .iter()
            .zip(&q)
            .map(|(f, q)| crate::hand::kinematics::chain(f, q))
            .collect();
        Self { q, qd, kinematics }
    }

    /// Sets the joint positions of finger `i` (checked) and recomputes its kinematics.
    pub fn set_q(&mut self, model: &HandModel, i: usize, q: DVector<f64>) -> Result<(), HandError> {
        let f = model.finger(i)?;
        f.check_q(&q, "joint positions")?;
        self.kinematics[i] = crate::hand::kinematics::chain(f, &q);
        self.q[i] = q;
        Ok(())
    }

    /// Sets the joint positions of finger `i` to an inverse-kinematics solution and
    /// copies its kinematics from the solve (computed at exactly that q, so bit for
    /// bit what [`HandState::set_q`] would compute): no second forward-kinematics
    /// pass, and no allocation once the vectors are sized. The workspace keeps its
    /// own chain, the next solve's warm start.
    pub fn set_q_solved(
        &mut self,
        model: &HandModel,
        i: usize,
        ik: &crate::hand::IkWorkspace,
    ) -> Result<(), HandError> {
        let f = model.finger(i)?;
        f.check_q(ik.q(), "joint positions")?;
        if self.q[i].len() == ik.q().len() {
            self.q[i].copy_from(ik.q());
        } else {
            self.q[i] = ik.q().clone();
        }
        ik.copy_kinematics_into(&mut self.kinematics[i]);
        Ok(())
    }

    /// Recomputes the link and tip frames of every finger from `q`.
    pub fn update_kinematics(&mut self, model: &HandModel) -> Result<(), HandError> {
        for (i, f) in model.fingers.iter().enumerate() {
            let q = self.q.get(i).ok_or_else(|| HandError::UnknownFinger {
                finger: f.name.clone(),
            })?;
            f.check_q(q, "joint positions")?;
            self.kinematics[i] = crate::hand::kinematics::chain(f, q);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finger(name: &str) -> FingerModel {
        FingerModel::new(name, Pose::identity())
            .joint(Joint::revolute(
                Vector3::z(),
                Pose::identity(),
                JointLimits::degrees(-90.0, 90.0),
                1.0,
            ))
            .tip(0.01, Pose::translation(0.05, 0.0, 0.0))
    }

    #[test]
    fn bad_descriptions_are_errors_naming_finger_and_joint() {
        assert!(matches!(
            HandModel::new("h", vec![]),
            Err(HandError::NoFingers { .. })
        ));
        assert_eq!(
            HandModel::new("h", vec![finger("a"), finger("a")]).unwrap_err(),
            HandError::DuplicateFinger { finger: "a".into() }
        );
        assert_eq!(
            HandModel::new("h", vec![FingerModel::new("e", Pose::identity())]).unwrap_err(),
            HandError::NoJoints { finger: "e".into() }
        );
        let mut f = finger("z");
        f.joints[0].axis = Vector3::zeros();
        assert!(matches!(
            HandModel::new("h", vec![f]),
            Err(HandError::InvalidJoint { ref finger, joint: 0, .. }) if finger == "z"
        ));
        let mut f = finger("l");
        f.joints[0].limits = JointLimits::new(1.0, -1.0);
        assert!(matches!(
            HandModel::new("h", vec![f]),
            Err(HandError::InvalidJoint { joint: 0, .. })
        ));
        let mut f = finger("t");
        f.joints[0].effort_max = 0.0;
        assert!(HandModel::new("h", vec![f]).is_err());
        let f = finger("r").tip(-0.01, Pose::identity());
        assert!(matches!(
            HandModel::new("h", vec![f]),
            Err(HandError::InvalidTip { .. })
        ));
        let hand = HandModel::new("h", vec![finger("a")]).unwrap();
        assert!(matches!(
            hand.finger_index("b"),
            Err(HandError::UnknownFinger { .. })
        ));
        assert!(hand.finger(3).is_err());
        let f = &hand.fingers()[0];
        assert!(f.check_efforts(&DVector::from_element(1, -1.0)).is_ok());
        assert_eq!(
            f.check_efforts(&DVector::from_element(1, -1.5))
                .unwrap_err(),
            HandError::EffortLimit {
                finger: "a".into(),
                joint: 0,
                effort: -1.5,
                limit: 1.0
            }
        );
    }

    #[test]
    fn axes_are_normalised_and_state_follows_the_model() {
        let mut f = finger("a");
        f.joints[0].axis = Vector3::new(0.0, 0.0, 2.0);
        let hand = HandModel::new("h", vec![f]).unwrap();
        assert_eq!(hand.fingers()[0].joints[0].axis, Vector3::z());
        assert_eq!(hand.nq(), 1);
        let mut s = HandState::new(&hand);
        // Neutral: tip 50 mm along x.
        let tip = s.kinematics[0].tip.translation.vector;
        assert!((tip - Vector3::new(0.05, 0.0, 0.0)).norm() < 1e-15);
        s.set_q(
            &hand,
            0,
            DVector::from_element(1, std::f64::consts::FRAC_PI_2),
        )
        .unwrap();
        let tip = s.kinematics[0].tip.translation.vector;
        assert!((tip - Vector3::new(0.0, 0.05, 0.0)).norm() < 1e-15);
        assert!(s.set_q(&hand, 0, DVector::zeros(2)).is_err());
        s.q[0] = DVector::from_element(1, f64::NAN);
        assert!(matches!(
            s.update_kinematics(&hand),
            Err(HandError::NonFinite { .. })
        ));
    }

    #[test]
    fn point_mass_and_rod_inertias() {
        // Two 1 kg points at ±1 m on x: com 0, I = diag(0, 2, 2) kg m².
        let b = LinkInertia::point_masses(&[
            (1.0, Vector3::new(1.0, 0.0, 0.0)),
            (1.0, Vector3::new(-1.0, 0.0, 0.0)),
        ]);
        assert!(b.com.norm() < 1e-15);
        assert!((b.inertia - Matrix3::from_diagonal(&Vector3::new(0.0, 2.0, 2.0))).norm() < 1e-15);
        // Rod 3 kg, 2 m along y: I = m L²/12 = 1 about x and z.
        let r = LinkInertia::rod(3.0, Vector3::new(0.0, 2.0, 0.0));
        assert!((r.inertia - Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0))).norm() < 1e-15);
        let c = b.combine(&LinkInertia::zero());
        assert_eq!(c, b);
    }
}
