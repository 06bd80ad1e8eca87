//! Sensing and stop conditions (docs/design.md §5, the Karlsruhe paper §2's sensor spec): a move's
//! `until` condition and an `expect`'s quantity are compiled once against the
//! program and the active grasp — names resolved to indices, the bodies a distance
//! needs built — and then evaluated as pure functions of a [`Sensors`] snapshot.
//! What a snapshot cannot hold by itself, distances and depths between bodies, the
//! compiled condition asks for as probes, which the interpreter measures into
//! [`Sensors::probes`] at the sensed object pose.

use super::error::RunError;
use super::report::{self, Held};
use super::run::{no_grasp, op_str, Interpreter};
use super::world;
use crate::backend::Sensors;
use crate::geometry::body::{self, Body, CONTACT_DISTANCE};
use crate::math::Pose;
use dexl_lang::program::{
    Axis, BodyRef, CompareOp, Condition, ContactRef, FingerForcePart, Measured, ObjectId,
    SensorTest, Span, WrenchComponent,
};
use dexl_lang::run_error::RunCode;
use std::sync::Arc;

/// Where a body's pose comes from during a move.
#[derive(Clone, Copy)]
pub(super) enum At {
    /// The grasped object: the sensed pose.
    Sensed,
    /// Anything else: it does not move during the move.
    Fixed(Pose),
}

impl At {
    fn pose(&self, s: &Sensors) -> Pose {
        match self {
            At::Sensed => s.object_pose,
            At::Fixed(p) => *p,
        }
    }
}

/// A body and where its pose comes from.
#[derive(Clone)]
pub(super) struct Located {
    body: Body,
    at: At,
}

/// A geometric measurement a condition asks for each step.
#[derive(Clone)]
pub(super) enum Probe {
    /// Smallest distance between two bodies (m).
    Distance(Located, Located, Span),
    /// Insertion depth of the first body into the second (m).
    Depth(Located, Located),
    /// Whether the grasped object touches fixture `i` of the grasp's world: 0 when
    /// it does, +∞ when it does not (the fixtures' conservative advancement skips
    /// the query while the object cannot have reached it).
    Touch(usize, Span),
}

/// A measured quantity, resolved.
#[derive(Clone)]
pub(super) enum Quantity {
    /// A component of the fixtures' wrench on the grasped object.
    EnvWrench(WrenchComponent),
    /// A part of a grasp contact's force.
    Contact(usize, FingerForcePart),
    /// A joint of a finger of the active hand.
    Joint(usize, usize),
    /// A value that does not change during a move (a hand not holding the object).
    Fixed(f64),
    /// Probe `i`.
    Probe(usize),
    /// A coordinate of a body's position.
    Position(At, Axis),
}

impl Quantity {
    /// The value in a snapshot (SI).
    pub(super) fn value(&self, s: &Sensors) -> f64 {
        match self {
            Quantity::EnvWrench(c) => {
                let w = &s.env_wrench;
                match c {
                    WrenchComponent::Fx => w.force.x,
                    WrenchComponent::Fy => w.force.y,
                    WrenchComponent::Fz => w.force.z,
                    WrenchComponent::Mx => w.moment.x,
                    WrenchComponent::My => w.moment.y,
                    WrenchComponent::Mz => w.moment.z,
                }
            }
            Quantity::Contact(i, part) => s.contacts.get(*i).map_or(0.0, |c| match part {
                FingerForcePart::Normal => c.normal_n,
                FingerForcePart::Tangential => c.tangential_n,
                FingerForcePart::Magnitude => c.force.norm(),
            }),
            Quantity::Joint(f, j) => s
                .joints
                .get(*f)
                .and_then(|q| q.q.get(*j))
                .copied()
                .unwrap_or(0.0),
            Quantity::Fixed(v) => *v,
            Quantity::Probe(i) => s.probes[*i],
            Quantity::Position(at, axis) => {
                let v = at.pose(s).translation.vector;
                match axis {
                    Axis::X => v.x,
                    Axis::Y => v.y,
                    Axis::Z => v.z,
                }
            }
        }
    }
}

/// A stop condition, resolved: each atom carries the text it stops with.
#[derive(Clone)]
pub(super) enum Cond {
    /// Any term holds (the first that does gives the reason).
    Or(Vec<Cond>),
    /// Every term holds.
    And(Vec<Cond>),
    /// Holds always: `contact(f1, peg)` for a contact of the grasp on its object.
    Always(Arc<str>),
    /// `contact(a, b)` through a probe: holds when it is within [`CONTACT_DISTANCE`].
    Touch(usize, Arc<str>),
    /// A comparison of a quantity with a threshold.
    Compare(Quantity, CompareOp, f64, Arc<str>),
    /// A grasp contact slips, or (`None`) any contact does.
    Slip(Option<usize>),
    /// The move has lasted this long (s).
    Timeout(f64),
}

/// A move's compiled `until`: the condition and the probes it reads.
#[derive(Clone)]
pub(super) struct Watch {
    pub(super) cond: Cond,
    pub(super) probes: Vec<Probe>,
    /// Per grasp contact: whether the condition watches it for slip. A watched
    /// contact whose force leaves its cone is a sensed slip, not an error.
    pub(super) slip: Vec<bool>,
    /// The contacts' names, for the slip reasons.
    names: Vec<Arc<str>>,
    /// Whether the condition reads contact forces or slip (which a preview before
    /// the move's first plan cannot know).
    pub(super) reads_forces: bool,
}

impl Watch {
    /// The atoms that make the condition hold in `s` after `elapsed` seconds of
    /// the move; `None` while it does not.
    #[cfg(test)]
    pub(super) fn holds(&self, s: &Sensors, elapsed: f64) -> Option<Vec<Held>> {
        let mut held = Vec::new();
        self.holds_into(s, elapsed, &mut held).then_some(held)
    }

    /// [`Watch::holds`] into `held` (cleared first): nothing is allocated when
    /// `held` has room for [`Watch::atoms`] atoms.
    pub(super) fn holds_into(&self, s: &Sensors, elapsed: f64, held: &mut Vec<Held>) -> bool {
        held.clear();
        self.eval(&self.cond, s, elapsed, &mut Some(held))
    }

    /// How many atoms the condition has: the most that can hold at once.
    pub(super) fn atoms(&self) -> usize {
        fn count(c: &Cond) -> usize {
            match c {
                Cond::Or(t) | Cond::And(t) => t.iter().map(count).sum(),
                _ => 1,
            }
        }
        count(&self.cond)
    }

    /// Whether the condition holds in `s` after `elapsed` seconds, without naming
    /// the atoms: the step loop's and the stop search's test, which allocates nothing.
    pub(super) fn met(&self, s: &Sensors, elapsed: f64) -> bool {
        self.eval(&self.cond, s, elapsed, &mut None)
    }

    /// Evaluates `c`; the atoms that hold are pushed to `held` when it is given
    /// (they are built only then).
    fn eval(&self, c: &Cond, s: &Sensors, elapsed: f64, held: &mut Option<&mut Vec<Held>>) -> bool {
        // An atom that holds: named only when the atoms are wanted.
        fn atom(holds: bool, held: &mut Option<&mut Vec<Held>>, h: impl FnOnce() -> Held) -> bool {
            if let (true, Some(v)) = (holds, held.as_deref_mut()) {
                v.push(h());
            }
            holds
        }
        let mark = held.as_deref().map_or(0, Vec::len);
        let truncate = |held: &mut Option<&mut Vec<Held>>| {
            if let Some(v) = held.as_deref_mut() {
                v.truncate(mark);
            }
        };
        match c {
            Cond::Or(terms) => {
                for t in terms {
                    if self.eval(t, s, elapsed, held) {
                        return true;
                    }
                    truncate(held);
                }
                false
            }
            Cond::And(terms) => {
                let all = terms.iter().all(|t| self.eval(t, s, elapsed, held));
                if !all {
                    truncate(held);
                }
                all
            }
            Cond::Always(why) => atom(true, held, || Held::Atom(why.clone())),
            Cond::Touch(i, why) => atom(s.probes[*i] <= CONTACT_DISTANCE, held, || {
                Held::Atom(why.clone())
            }),
            Cond::Compare(q, op, v, why) => {
                atom(op.holds(q.value(s), *v), held, || Held::Atom(why.clone()))
            }
            Cond::Slip(which) => {
                let slips = |i: &usize| s.contacts.get(*i).is_some_and(|c| c.slipping);
                let i = match which {
                    Some(i) => slips(i).then_some(*i),
                    None => (0..s.contacts.len()).find(slips),
                };
                match i {
                    Some(i) => atom(true, held, || Held::Slip {
                        contact: self.names[i].clone(),
                    }),
                    None => false,
                }
            }
            Cond::Timeout(d) => atom(elapsed >= *d - 1e-12, held, || Held::Timeout {
                duration_s: *d,
            }),
        }
    }

    /// The timeout the condition accepts, if any.
    pub(super) fn timeout(&self) -> Option<f64> {
        fn find(c: &Cond) -> Option<f64> {
            match c {
                Cond::Or(t) | Cond::And(t) => t.iter().find_map(find),
                Cond::Timeout(d) => Some(*d),
                _ => None,
            }
        }
        find(&self.cond)
    }
}

/// Whether a condition reads a contact's force or slip.
fn reads_forces(c: &Cond) -> bool {
    match c {
        Cond::Or(t) | Cond::And(t) => t.iter().any(reads_forces),
        Cond::Compare(Quantity::Contact(..), ..) | Cond::Slip(_) => true,
        _ => false,
    }
}

/// Measures every probe at the sensed pose into `s.probes`.
pub(super) fn measure_probes(
    probes: &[Probe],
    interp: &Interpreter,
    s: &mut Sensors,
) -> Result<(), RunError> {
    s.probes.clear();
    for p in probes {
        let v = match p {
            Probe::Distance(a, b, span) => {
                body::distance(&a.body, &a.at.pose(s), &b.body, &b.at.pose(s))
                    .map_err(|e| world::distance_error(&a.body, &b.body, e).at(*span))?
            }
            Probe::Depth(a, b) => body::depth(&a.body, &a.at.pose(s), &b.body, &b.at.pose(s)),
            Probe::Touch(i, span) => {
                let g = interp.grasp.as_ref().expect("touch probes need a grasp");
                let touches = g.fixtures.touches(*i, &s.object_pose).map_err(|e| {
                    world::distance_error(&g.body, &g.fixtures.fixtures[*i].body, e).at(*span)
                })?;
                if touches {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
        };
        s.probes.push(v);
    }
    Ok(())
}

impl Interpreter {
    /// Whether the active grasp's contact forces have been planned or sensed (a
    /// move has run on it since it was established).
    pub(super) fn forces_planned(&self) -> bool {
        self.grasp.as_ref().is_some_and(|g| g.forces.is_some())
    }

    /// Compiles a move's `until` against the program and the active grasp.
    pub(super) fn watch(&mut self, c: &Condition) -> Result<Watch, RunError> {
        let n = self.grasp.as_ref().map_or(0, |g| g.contacts.len());
        let mut w = Watch {
            cond: Cond::Always(Arc::from("")),
            probes: Vec::new(),
            slip: vec![false; n],
            names: self
                .grasp
                .as_ref()
                .map(|g| {
                    g.contacts
                        .iter()
                        .map(|c| Arc::from(c.name.as_str()))
                        .collect()
                })
                .unwrap_or_default(),
            reads_forces: false,
        };
        w.cond = self.compile(c, &mut w)?;
        w.reads_forces = reads_forces(&w.cond);
        Ok(w)
    }

    fn compile(&mut self, c: &Condition, w: &mut Watch) -> Result<Cond, RunError> {
        Ok(match c {
            Condition::Or { terms, .. } => Cond::Or(
                terms
                    .iter()
                    .map(|t| self.compile(t, w))
                    .collect::<Result<_, _>>()?,
            ),
            Condition::And { terms, .. } => Cond::And(
                terms
                    .iter()
                    .map(|t| self.compile(t, w))
                    .collect::<Result<_, _>>()?,
            ),
            Condition::Atom(a) => match &a.test {
                SensorTest::Contact { a: x, b: y } => self.contact(*x, *y, a.span, w)?,
                SensorTest::Compare {
                    quantity,
                    op,
                    value_si,
                } => Cond::Compare(
                    self.quantity(quantity, a.span, &mut w.probes)?,
                    *op,
                    *value_si,
                    format!(
                        "{} {} {}",
                        report::measured_name(&self.program, quantity),
                        op_str(*op),
                        report::si_in(&self.program, *value_si, quantity)
                    )
                    .into(),
                ),
                SensorTest::Slip { contact: None } => {
                    w.slip.iter_mut().for_each(|s| *s = true);
                    Cond::Slip(None)
                }
                SensorTest::Slip { contact: Some(c) } => {
                    let i = self.contact_of(*c, a.span)?;
                    w.slip[i] = true;
                    Cond::Slip(Some(i))
                }
                SensorTest::Timeout { duration_s } => Cond::Timeout(*duration_s),
            },
        })
    }

    /// `contact(x, y)`: a grasp contact on its object always touches (the checker
    /// pairs a fingertip only with the object it holds); the grasped object and a
    /// fixture of its world are asked through the fixtures; any other pair through
    /// the distance of their bodies.
    fn contact(
        &mut self,
        x: BodyRef,
        y: BodyRef,
        span: Span,
        w: &mut Watch,
    ) -> Result<Cond, RunError> {
        let why = format!(
            "contact({}, {})",
            self.program.name_of(x),
            self.program.name_of(y)
        );
        if let (BodyRef::Contact(c), _) | (_, BodyRef::Contact(c)) = (x, y) {
            self.contact_of(c, span)?;
            return Ok(Cond::Always(why.into()));
        }
        if let Some(g) = &self.grasp {
            let obj = BodyRef::Object(ObjectId::of(g.object));
            let other = if obj == x {
                Some(y)
            } else if obj == y {
                Some(x)
            } else {
                None
            };
            if let Some(BodyRef::Fixture(f)) = other {
                if f.index() < g.fixtures.fixtures.len() {
                    w.probes.push(Probe::Touch(f.index(), span));
                    return Ok(Cond::Touch(w.probes.len() - 1, why.into()));
                }
            }
        }
        let (a, b) = (self.locate(x, span)?, self.locate(y, span)?);
        w.probes.push(Probe::Distance(a, b, span));
        Ok(Cond::Touch(w.probes.len() - 1, why.into()))
    }

    /// The active grasp's index of contact `c`.
    fn contact_of(&self, c: ContactRef, span: Span) -> Result<usize, RunError> {
        let g = self.grasp.as_ref().ok_or_else(|| no_grasp(span))?;
        if g.index != c.grasp.index() {
            return Err(RunError::new(
                RunCode::NoGrasp,
                format!(
                    "`{}` is a contact of another grasp than the active one",
                    self.program[c].name
                ),
                "read a finger's force while the grasp that names it is active",
            )
            .at(span));
        }
        Ok(c.contact as usize)
    }

    /// Resolves a measured quantity; probes it needs are appended to `probes`.
    pub(super) fn quantity(
        &mut self,
        q: &Measured,
        span: Span,
        probes: &mut Vec<Probe>,
    ) -> Result<Quantity, RunError> {
        Ok(match q {
            Measured::ObjectWrench { component } => Quantity::EnvWrench(*component),
            Measured::FingerForce { contact, part } => {
                Quantity::Contact(self.contact_of(*contact, span)?, *part)
            }
            Measured::JointValue { joint } => {
                let hi = self.hand_runtime(joint.finger.hand)?;
                let (fi, ji) = (joint.finger.finger as usize, joint.joint as usize);
                if self.grasp.as_ref().and_then(|g| g.hand) == Some(hi) {
                    Quantity::Joint(fi, ji)
                } else {
                    Quantity::Fixed(self.hands[hi].as_ref().expect("built").state.q[fi][ji])
                }
            }
            Measured::Distance { a, b } => {
                let (a, b) = (self.locate(*a, span)?, self.locate(*b, span)?);
                probes.push(Probe::Distance(a, b, span));
                Quantity::Probe(probes.len() - 1)
            }
            Measured::Depth { a, b } => {
                let (a, b) = (self.locate(*a, span)?, self.locate(*b, span)?);
                probes.push(Probe::Depth(a, b));
                Quantity::Probe(probes.len() - 1)
            }
            Measured::Position { body, axis } => {
                Quantity::Position(self.locate(*body, span)?.at, *axis)
            }
        })
    }

    /// An object or fixture and where its pose comes from. Bodies of the active
    /// grasp's world are reused (building a plate's collider takes milliseconds).
    fn locate(&self, b: BodyRef, span: Span) -> Result<Located, RunError> {
        if let Some(g) = &self.grasp {
            match b {
                BodyRef::Object(o) if o.index() == g.object => {
                    return Ok(Located {
                        body: g.body.clone(),
                        at: At::Sensed,
                    })
                }
                BodyRef::Fixture(f) => {
                    if let Some(f) = g.fixtures.fixtures.get(f.index()) {
                        return Ok(Located {
                            body: f.body.clone(),
                            at: At::Fixed(f.pose),
                        });
                    }
                }
                _ => {}
            }
        }
        match b {
            BodyRef::Object(i) => {
                let o = &self.program[i];
                Ok(Located {
                    body: world::body(&o.name, &o.shape, o.span)?,
                    at: At::Fixed(self.poses[i.index()]),
                })
            }
            BodyRef::Fixture(i) => {
                let f = &self.program[i];
                Ok(Located {
                    body: world::body(&f.name, &f.shape, f.span)?,
                    at: At::Fixed(f.pose.to_pose()),
                })
            }
            BodyRef::Contact(c) => Err(RunError::new(
                RunCode::NameKind,
                format!(
                    "`{}` is a fingertip: distances are measured between objects and fixtures",
                    self.program[c].name
                ),
                "measure the grasped object against the fixture instead",
            )
            .at(span)),
        }
    }

    /// The value of a measured quantity now (SI), for `expect`.
    pub(super) fn measure(&mut self, q: &Measured, span: Span) -> Result<f64, RunError> {
        let mut probes = Vec::new();
        let quantity = self.quantity(q, span, &mut probes)?;
        if matches!(quantity, Quantity::Contact(..)) && !self.forces_planned() {
            // Nothing has planned or sensed these forces: 0 would be a lie.
            return Err(RunError::new(
                RunCode::NotMeasured,
                format!(
                    "`{}` has not been measured yet: no move has run on this grasp",
                    report::measured_name(&self.program, q)
                ),
                "expect finger forces after a move; for the grasp as it stands use \
                 `expect feasible` or `report forces`",
            )
            .at(span));
        }
        let mut s = self.snapshot();
        measure_probes(&probes, self, &mut s)?;
        Ok(quantity.value(&s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::ContactSensor;
    use crate::math::{Twist, Wrench};
    use nalgebra::Vector3;

    fn sensors(slipping: [bool; 3], fz: f64) -> Sensors {
        Sensors {
            t: 0.0,
            object_pose: Pose::identity(),
            object_twist: Twist::zero(),
            env_wrench: Wrench::new(Vector3::new(0.0, 0.0, fz), Vector3::zeros()),
            fixture_wrenches: Vec::new(),
            env_contacts: Vec::new(),
            contacts: slipping
                .iter()
                .map(|&s| ContactSensor {
                    slipping: s,
                    ..Default::default()
                })
                .collect(),
            joints: Vec::new(),
            probes: Vec::new(),
        }
    }

    fn watch(cond: Cond) -> Watch {
        Watch {
            cond,
            probes: Vec::new(),
            slip: vec![true; 3],
            names: vec!["f1".into(), "f2".into(), "f3".into()],
            reads_forces: true,
        }
    }

    fn fz_over(v: f64) -> Cond {
        Cond::Compare(
            Quantity::EnvWrench(WrenchComponent::Fz),
            CompareOp::Gt,
            v,
            format!("fz > {v} N").into(),
        )
    }

    fn text(h: Option<Vec<Held>>) -> Option<String> {
        h.map(|h| report::StopReason::Held(h).to_string())
    }

    /// A named slip holds for its contact only; `any` names the first that slips.
    #[test]
    fn slip_names_its_contact() {
        let s = sensors([false, true, false], 0.0);
        assert_eq!(text(watch(Cond::Slip(Some(0))).holds(&s, 0.0)), None);
        assert_eq!(
            text(watch(Cond::Slip(Some(1))).holds(&s, 0.0)).as_deref(),
            Some("slip(f2)")
        );
        assert_eq!(
            text(watch(Cond::Slip(None)).holds(&s, 0.0)).as_deref(),
            Some("slip(f2)")
        );
    }

    /// `and` needs every term, `or` the first that holds; nesting composes, and a
    /// failed branch leaves no atoms behind.
    #[test]
    fn and_or_compose_on_one_snapshot() {
        let s = sensors([true, false, false], 0.5);
        let both = Cond::And(vec![Cond::Slip(Some(0)), fz_over(0.1)]);
        assert_eq!(
            text(watch(both).holds(&s, 0.0)).as_deref(),
            Some("slip(f1) and fz > 0.1 N")
        );
        let not_yet = Cond::And(vec![Cond::Slip(Some(0)), Cond::Timeout(1.0)]);
        assert_eq!(text(watch(not_yet.clone()).holds(&s, 0.5)), None);
        assert_eq!(
            text(watch(not_yet).holds(&s, 1.0)).as_deref(),
            Some("slip(f1) and timeout 1.000 s")
        );
        let nested = Cond::Or(vec![
            Cond::And(vec![Cond::Slip(Some(1)), fz_over(0.1)]),
            Cond::And(vec![fz_over(0.2), Cond::Slip(None)]),
        ]);
        assert_eq!(
            text(watch(nested).holds(&s, 0.0)).as_deref(),
            Some("fz > 0.2 N and slip(f1)")
        );
        assert_eq!(text(watch(fz_over(1.0)).holds(&s, 0.0)), None);
    }
}
