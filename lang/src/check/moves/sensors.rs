//! Checking of sensor specs (the Karlsruhe paper §2, docs/design.md §3 `until COND`): the fingers
//! and bodies a condition names, measured quantities with their dimensions, and
//! `or`/`and` conditions of `contact`, `slip`, `timeout` and comparisons; the
//! expectations of `moves` measure the same quantities.

use super::*;

impl Checker {
    /// Names a finger (of the active grasp's hand, or a contact label without a hand).
    fn finger_name(&mut self, n: &Name) -> bool {
        let Some(g) = self.grasp.and_then(|g| self.prog.grasps.get(g)) else {
            return true; // reported as no_grasp elsewhere, or a dry check
        };
        // The usual case first, without collecting names for the diagnostic.
        let known = match &g.hand {
            Some(h) => match self.prog.hand(h) {
                Some(hand) => hand.fingers.iter().any(|f| f.name == n.text),
                None => return true,
            },
            None => g.contacts.iter().any(|c| c.name == n.text),
        };
        if known {
            return true;
        }
        let (names, whose): (Vec<String>, String) = match &g.hand {
            Some(h) => match self.prog.hand(h) {
                Some(hand) => (
                    hand.fingers.iter().map(|f| f.name.clone()).collect(),
                    format!("hand `{h}`"),
                ),
                None => return true,
            },
            None => (
                g.contacts.iter().map(|c| c.name.clone()).collect(),
                format!("the grasp of `{}`", g.object),
            ),
        };
        if names.contains(&n.text) {
            return true;
        }
        let d = Diagnostic::new(
            "dexl::grasp::finger",
            format!("{whose} has no finger `{}`", n.text),
            self.sp(n.span),
        )
        .label("not a finger here")
        .help(
            did_you_mean(&n.text, names.iter().map(|s| s.as_str()))
                .unwrap_or_else(|| format!("fingers: {}", names.join(", "))),
        );
        self.err(d);
        false
    }

    /// A body a sensor may name: an object, a fixture or a finger.
    fn body_name(&mut self, n: &Name) -> bool {
        if matches!(
            self.names.get(&n.text),
            Some((Kind::Object | Kind::Fixture, _))
        ) {
            return true;
        }
        if self.grasp.is_none() && self.grasp_failed {
            return true; // maybe a finger of the grasp that did not check
        }
        let is_finger = self
            .grasp
            .and_then(|g| self.prog.grasps.get(g))
            .map(|g| {
                g.contacts.iter().any(|c| c.name == n.text)
                    || g.hand
                        .as_ref()
                        .and_then(|h| self.prog.hand(h))
                        .is_some_and(|h| h.finger(&n.text).is_some())
            })
            .unwrap_or(false);
        if is_finger {
            return true;
        }
        self.resolve(n, &[Kind::Object, Kind::Fixture], "a body")
            .is_some()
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
                let fok = self.finger_name(f);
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
                fok.then(|| {
                    (
                        Measured::FingerForce {
                            finger: f.text.clone(),
                            part,
                        },
                        Dimension::FORCE,
                    )
                })
            }
            MeasuredDef::Joint(f, j, _) => {
                if !self.finger_name(f) {
                    return None;
                }
                let hand = self
                    .grasp
                    .and_then(|g| self.prog.grasps.get(g))
                    .and_then(|g| g.hand.clone())
                    .and_then(|h| self.prog.hand(&h).cloned());
                let dim = match hand.as_ref().and_then(|h| h.finger(&f.text)) {
                    Some(fg) => match fg.joints.iter().find(|jt| jt.name == j.text) {
                        Some(jt) => match jt.kind {
                            JointKind::Revolute => Dimension::ANGLE,
                            JointKind::Prismatic => Dimension::LENGTH,
                        },
                        None => {
                            let names: Vec<&str> =
                                fg.joints.iter().map(|j| j.name.as_str()).collect();
                            let d = Diagnostic::new(
                                "dexl::name::unknown",
                                format!("finger `{}` has no joint `{}`", f.text, j.text),
                                self.sp(j.span),
                            )
                            .label("not a joint of this finger")
                            .help(
                                did_you_mean(&j.text, names.iter().copied()).unwrap_or_else(|| {
                                    format!("its joints are {}", names.join(", "))
                                }),
                            );
                            self.err(d);
                            return None;
                        }
                    },
                    None if self.grasp.is_some() && !self.dry => {
                        let d = Diagnostic::new(
                            "dexl::grasp::finger",
                            "joint angles need a grasp with a hand",
                            self.sp(f.span),
                        )
                        .label("this grasp has no hand")
                        .help("write `grasp OBJECT with HAND { … }`");
                        self.err(d);
                        return None;
                    }
                    None => Dimension::ANGLE,
                };
                Some((
                    Measured::JointValue {
                        finger: f.text.clone(),
                        joint: j.text.clone(),
                    },
                    dim,
                ))
            }
            MeasuredDef::Distance(a, b, _) | MeasuredDef::Depth(a, b, _) => {
                let oa = self.body_name(a);
                let ob = self.body_name(b);
                if !(oa && ob) {
                    return None;
                }
                let (a, b) = (a.text.clone(), b.text.clone());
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
                let ok = self
                    .resolve(b, &[Kind::Object, Kind::Fixture], "an object or fixture")
                    .is_some();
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
                ok.then(|| {
                    (
                        Measured::Position {
                            body: b.text.clone(),
                            axis,
                        },
                        Dimension::LENGTH,
                    )
                })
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
                let oa = self.body_name(a);
                let ob = self.body_name(b);
                if !(oa && ob) {
                    return None;
                }
                atom(SensorTest::Contact {
                    a: a.text.clone(),
                    b: b.text.clone(),
                })
            }
            CondDef::Slip(f, _) => {
                if f.text == "any" {
                    return atom(SensorTest::Slip { finger: None });
                }
                if !self.finger_name(f) {
                    return None;
                }
                atom(SensorTest::Slip {
                    finger: Some(f.text.clone()),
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
