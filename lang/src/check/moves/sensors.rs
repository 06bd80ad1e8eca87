//! Checking of sensor specs (the Karlsruhe paper §2, docs/design.md §3 `until COND`): the fingers
//! and bodies a condition names, measured quantities with their dimensions, and
//! `or`/`and` conditions of `contact`, `slip`, `timeout` and comparisons; the
//! expectations of `moves` measure the same quantities.

use super::*;

impl Checker {
    /// A contact of the active grasp named by its finger (or its label, without a
    /// hand). Without a grasp: a `no_grasp` error (none in a dry check of an
    /// uncalled task, which keeps no statements).
    fn contact_ref(&mut self, n: &Name, what: &str) -> Option<ContactRef> {
        let Some(gid) = self.grasp else {
            self.active_grasp(n.span, what);
            return None;
        };
        let g = &self.prog[gid];
        if let Some(i) = g.contacts.iter().position(|c| c.name == n.text) {
            return Some(ContactRef {
                grasp: gid,
                contact: i as u32,
            });
        }
        let (names, whose): (Vec<String>, String) = match g.hand {
            Some(h) => (
                self.prog[h]
                    .fingers
                    .iter()
                    .map(|f| f.name.clone())
                    .collect(),
                format!("hand `{}`", self.prog[h].name),
            ),
            None => (
                g.contacts.iter().map(|c| c.name.clone()).collect(),
                format!("the grasp of `{}`", self.prog[g.object].name),
            ),
        };
        let help = if names.contains(&n.text) {
            format!("`{}` makes no contact in the active grasp", n.text)
        } else {
            did_you_mean(&n.text, names.iter().map(|s| s.as_str()))
                .unwrap_or_else(|| format!("fingers: {}", names.join(", ")))
        };
        let d = Diagnostic::new(
            "dexl::grasp::finger",
            format!("{whose} has no finger `{}`", n.text),
            self.sp(n.span),
        )
        .label("not a finger here")
        .help(help);
        self.err(d);
        None
    }

    /// An object or fixture a sensor or report names.
    pub(super) fn body_ref(&mut self, n: &Name, what: &str) -> Option<BodyRef> {
        match self.resolve(n, &[Kind::Object, Kind::Fixture], what)? {
            Kind::Object => self.prog.object_id(&n.text).map(BodyRef::Object),
            _ => self.prog.fixture_id(&n.text).map(BodyRef::Fixture),
        }
    }

    /// The joint `f.j`: of the active grasp's hand, else of the first hand that
    /// has a finger `f` (its joints keep their values while another hand moves).
    fn joint_ref(&mut self, f: &Name, j: &Name) -> Option<JointRef> {
        let active = self.grasp.and_then(|g| self.prog[g].hand);
        let hands = active
            .into_iter()
            .chain((0..self.prog.hands.len()).map(HandId::of));
        let mut finger = None;
        for h in hands {
            if let Some(i) = self.prog[h].fingers.iter().position(|x| x.name == f.text) {
                finger = Some(FingerRef {
                    hand: h,
                    finger: i as u32,
                });
                break;
            }
        }
        let Some(finger) = finger else {
            let names: Vec<String> = self
                .prog
                .hands
                .iter()
                .flat_map(|h| h.fingers.iter().map(|f| f.name.clone()))
                .collect();
            let d = Diagnostic::new(
                "dexl::grasp::finger",
                if names.is_empty() {
                    format!("`{}` is not a finger: no hand is defined", f.text)
                } else {
                    format!("no hand has a finger `{}`", f.text)
                },
                self.sp(f.span),
            )
            .label("not a finger")
            .help(if names.is_empty() {
                "joint values need a hand: write `use hand karlsruhe` or define one".to_string()
            } else {
                did_you_mean(&f.text, names.iter().map(|s| s.as_str()))
                    .unwrap_or_else(|| format!("fingers: {}", names.join(", ")))
            });
            self.err(d);
            return None;
        };
        let fg = &self.prog[finger];
        if let Some(i) = fg.joints.iter().position(|x| x.name == j.text) {
            return Some(JointRef {
                finger,
                joint: i as u32,
            });
        }
        let names: Vec<&str> = fg.joints.iter().map(|j| j.name.as_str()).collect();
        let d = Diagnostic::new(
            "dexl::name::unknown",
            format!("finger `{}` has no joint `{}`", f.text, j.text),
            self.sp(j.span),
        )
        .label("not a joint of this finger")
        .help(
            did_you_mean(&j.text, names.iter().copied())
                .unwrap_or_else(|| format!("its joints are {}", names.join(", "))),
        );
        self.err(d);
        None
    }

    pub(super) fn measured(&mut self, m: &MeasuredDef) -> Option<(Measured, Dimension)> {
        match m {
            MeasuredDef::Wrench(n) => {
                let component = match n.text.as_str() {
                    "fx" => WrenchComponent::Fx,
                    "fy" => WrenchComponent::Fy,
                    "fz" => WrenchComponent::Fz,
                    "mx" => WrenchComponent::Mx,
                    "my" => WrenchComponent::My,
                    _ => WrenchComponent::Mz,
                };
                let dim = if n.text.starts_with('f') {
                    Dimension::FORCE
                } else {
                    Dimension::MOMENT
                };
                Some((Measured::ObjectWrench { component }, dim))
            }
            MeasuredDef::Finger(f, part, _) => {
                let contact = self.contact_ref(f, "a finger force");
                let e = Expr {
                    kind: ExprKind::Word(part.text.clone()),
                    span: part.span,
                };
                let p = self.word(&e, &["normal", "tangential", "force"], "finger force part")?;
                let part = match p.as_str() {
                    "normal" => FingerForcePart::Normal,
                    "tangential" => FingerForcePart::Tangential,
                    _ => FingerForcePart::Magnitude,
                };
                Some((
                    Measured::FingerForce {
                        contact: contact?,
                        part,
                    },
                    Dimension::FORCE,
                ))
            }
            MeasuredDef::Joint(f, j, _) => {
                let joint = self.joint_ref(f, j)?;
                let dim = match self.prog[joint].kind {
                    JointKind::Revolute => Dimension::ANGLE,
                    JointKind::Prismatic => Dimension::LENGTH,
                };
                Some((Measured::JointValue { joint }, dim))
            }
            MeasuredDef::Distance(a, b, _) | MeasuredDef::Depth(a, b, _) => {
                let oa = self.body_ref(a, "an object or fixture");
                let ob = self.body_ref(b, "an object or fixture");
                let (a, b) = (oa?, ob?);
                Some((
                    if matches!(m, MeasuredDef::Distance(..)) {
                        Measured::Distance { a, b }
                    } else {
                        Measured::Depth { a, b }
                    },
                    Dimension::LENGTH,
                ))
            }
            MeasuredDef::Pose(b, ax, _) => {
                let body = self.body_ref(b, "an object or fixture");
                let e = Expr {
                    kind: ExprKind::Word(ax.text.clone()),
                    span: ax.span,
                };
                let axw = self.word(&e, &["x", "y", "z"], "position axis")?;
                let axis = match axw.as_str() {
                    "x" => Axis::X,
                    "y" => Axis::Y,
                    _ => Axis::Z,
                };
                Some((Measured::Position { body: body?, axis }, Dimension::LENGTH))
            }
        }
    }

    fn measured_describe(m: &Measured) -> &'static str {
        match m {
            Measured::ObjectWrench { component } => match component {
                WrenchComponent::Fx | WrenchComponent::Fy | WrenchComponent::Fz => {
                    "this force component"
                }
                _ => "this moment component",
            },
            Measured::FingerForce { .. } => "a finger force",
            Measured::JointValue { .. } => "a joint value",
            Measured::Distance { .. } => "a distance",
            Measured::Depth { .. } => "a depth",
            Measured::Position { .. } => "a position",
        }
    }

    /// The bodies of `contact(a, b)`: objects and fixtures, or a finger of the
    /// active grasp with the grasped object (a fingertip is sensed only on the
    /// object it holds).
    fn contact_pair(&mut self, a: &Name, b: &Name) -> Option<(BodyRef, BodyRef)> {
        let finger = |c: &Self, n: &Name| {
            let g = c.grasp?;
            let i = c.prog[g].contacts.iter().position(|x| x.name == n.text)?;
            (!matches!(
                c.names.get(&n.text),
                Some((Kind::Object | Kind::Fixture, _))
            ))
            .then_some(ContactRef {
                grasp: g,
                contact: i as u32,
            })
        };
        let (fa, fb) = (finger(self, a), finger(self, b));
        let body = |c: &Self, n: &Name| {
            matches!(
                c.names.get(&n.text),
                Some((Kind::Object | Kind::Fixture, _))
            )
        };
        if self.grasp.is_none() && self.grasp_failed && !(body(self, a) && body(self, b)) {
            return None; // maybe a finger of the grasp that did not check
        }
        if fa.is_none() && fb.is_none() {
            let ra = self.body_ref(a, "a body");
            let rb = self.body_ref(b, "a body");
            return Some((ra?, rb?));
        }
        let (c, other) = match (fa, fb) {
            (Some(c), None) => (c, b),
            (None, Some(c)) => (c, a),
            _ => {
                let d = Diagnostic::new(
                    "dexl::name::kind",
                    "`contact` between two fingers is not sensed",
                    self.sp(b.span),
                )
                .label("a finger")
                .help("test a finger against the object it holds, e.g. `contact(f1, peg)`");
                self.err(d);
                return None;
            }
        };
        let held = self.prog[c.grasp].object;
        let ob = self.body_ref(other, "a body")?;
        if ob != BodyRef::Object(held) {
            let d = Diagnostic::new(
                "dexl::name::kind",
                format!(
                    "a fingertip is sensed only against the object it holds, `{}`",
                    self.prog[held].name
                ),
                self.sp(other.span),
            )
            .label("not the grasped object")
            .help("test the object against the fixture instead, e.g. `contact(peg, block)`");
            self.err(d);
            return None;
        }
        let c = BodyRef::Contact(c);
        Some(if fa.is_some() { (c, ob) } else { (ob, c) })
    }

    pub(super) fn condition(&mut self, c: &CondDef) -> Option<Condition> {
        let span = self.sp(c.span());
        let atom = |test| Some(Condition::Atom(ConditionAtom { test, span }));
        match c {
            CondDef::Or(v, _) | CondDef::And(v, _) => {
                let mut terms = Vec::new();
                let mut ok = true;
                for t in v {
                    match self.condition(t) {
                        Some(t) => terms.push(t),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                Some(if matches!(c, CondDef::Or(..)) {
                    Condition::Or { terms, span }
                } else {
                    Condition::And { terms, span }
                })
            }
            CondDef::Contact(a, b, _) => {
                let (a, b) = self.contact_pair(a, b)?;
                atom(SensorTest::Contact { a, b })
            }
            CondDef::Slip(f, _) => {
                if f.text == "any" {
                    return atom(SensorTest::Slip { contact: None });
                }
                let contact = self.contact_ref(f, "`slip`")?;
                atom(SensorTest::Slip {
                    contact: Some(contact),
                })
            }
            CondDef::Timeout(e, _) => {
                let t = self.num(e, Dimension::TIME, "the timeout")?;
                if !self.positive(t, e.span, "the timeout") {
                    return None;
                }
                atom(SensorTest::Timeout { duration_s: t })
            }
            CondDef::Compare(m, op, e, _) => {
                let q = self.measured(m);
                let Some((quantity, dim)) = q else {
                    self.eval(e);
                    return None;
                };
                let what = Self::measured_describe(&quantity);
                let v = self.num(e, dim, &format!("the threshold for {what}"))?;
                atom(SensorTest::Compare {
                    quantity,
                    op: cmp(*op),
                    value_si: v,
                })
            }
        }
    }
}
