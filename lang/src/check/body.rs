//! Checking of declarations: objects and fixtures with their analytic shapes,
//! hands (finger chains of joints and links, seed 003 §7 for Karlsruhe), and
//! grasps (contact model P / PF / SF, μ, surface coordinates or point + inward
//! normal, seed 003 §4.1).

use super::{Checker, Kind};
use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::*;
use crate::units::Dimension;
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

/// Shape names and their parameters.
pub(crate) const SHAPES: &[(&str, &[&str])] = &[
    ("sphere", &["radius"]),
    ("cylinder", &["radius", "height"]),
    ("ellipsoid", &["a", "b", "c"]),
    ("box", &["size"]),
    ("plane", &[]),
    ("cone", &["radius", "height"]),
    ("torus", &["major_radius", "minor_radius"]),
    ("plate_with_hole", &["size", "hole_radius"]),
];

impl Checker {
    fn len_arg(
        &mut self,
        a: &HashMap<&'static str, &Expr>,
        k: &'static str,
        what: &str,
        sp: Sp,
    ) -> Option<f64> {
        match a.get(k) {
            Some(e) => {
                let v = self.num(e, Dimension::LENGTH, &format!("the {k} of {what}"))?;
                self.positive(v, e.span, &format!("the {k} of {what}"))
                    .then_some(v)
            }
            None => {
                self.missing(what, k, "10 mm", sp);
                None
            }
        }
    }

    fn size_arg(
        &mut self,
        a: &HashMap<&'static str, &Expr>,
        what: &str,
        sp: Sp,
    ) -> Option<[f64; 3]> {
        match a.get("size") {
            Some(e) => {
                let v = self.vec3(e, Dimension::LENGTH, &format!("the size of {what}"))?;
                let mut ok = true;
                for c in v {
                    ok &= self.positive(c, e.span, &format!("every edge of {what}"));
                    if !ok {
                        break;
                    }
                }
                ok.then_some(v)
            }
            None => {
                self.missing(what, "size", "(10, 10, 10) mm", sp);
                None
            }
        }
    }

    /// Checks a shape call `name(args)`.
    pub fn shape(&mut self, shape: &Name, args: &[Arg], args_span: Sp) -> Option<Shape> {
        let Some((_, params)) = SHAPES.iter().find(|(n, _)| *n == shape.text) else {
            let d = Diagnostic::new(
                "dexl::name::unknown",
                format!("unknown shape `{}`", shape.text),
                self.sp(shape.span),
            )
            .label("not a shape")
            .help(
                did_you_mean(&shape.text, SHAPES.iter().map(|(n, _)| *n)).unwrap_or_else(|| {
                    format!(
                        "shapes are {}",
                        SHAPES
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }),
            );
            self.err(d);
            for a in args {
                self.eval(&a.value);
            }
            return None;
        };
        let what = format!("a {}", shape.text);
        let a = self.bind_args(args, params, &what);
        let sp = args_span;
        match shape.text.as_str() {
            "sphere" => Some(Shape::Sphere {
                radius_m: self.len_arg(&a, "radius", &what, sp)?,
            }),
            "cylinder" => {
                let r = self.len_arg(&a, "radius", &what, sp);
                let h = self.len_arg(&a, "height", &what, sp);
                Some(Shape::Cylinder {
                    radius_m: r?,
                    height_m: h?,
                })
            }
            "cone" => {
                let r = self.len_arg(&a, "radius", &what, sp);
                let h = self.len_arg(&a, "height", &what, sp);
                Some(Shape::Cone {
                    radius_m: r?,
                    height_m: h?,
                })
            }
            "ellipsoid" => {
                let x = self.len_arg(&a, "a", &what, sp);
                let y = self.len_arg(&a, "b", &what, sp);
                let z = self.len_arg(&a, "c", &what, sp);
                Some(Shape::Ellipsoid {
                    semi_axes_m: [x?, y?, z?],
                })
            }
            "box" => Some(Shape::Box {
                size_m: self.size_arg(&a, &what, sp)?,
            }),
            "plane" => Some(Shape::Plane),
            "torus" => {
                let big = self.len_arg(&a, "major_radius", &what, sp);
                let small = self.len_arg(&a, "minor_radius", &what, sp);
                let (big, small) = (big?, small?);
                if small >= big {
                    let d = Diagnostic::new(
                        "dexl::range::interval",
                        "a torus needs minor_radius < major_radius",
                        self.sp(sp),
                    )
                    .label("the tube would cross the axis");
                    self.err(d);
                    return None;
                }
                Some(Shape::Torus {
                    major_radius_m: big,
                    minor_radius_m: small,
                })
            }
            _ => {
                let size = self.size_arg(&a, &what, sp);
                let hole = self.len_arg(&a, "hole_radius", &what, sp);
                let (size, hole) = (size?, hole?);
                if 2.0 * hole >= size[0].min(size[1]) {
                    let d = Diagnostic::new(
                        "dexl::range::interval",
                        "the hole is wider than the plate",
                        self.sp(sp),
                    )
                    .label("2 × hole_radius must be below the plate's x and y size");
                    self.err(d);
                    return None;
                }
                Some(Shape::PlateWithHole {
                    size_m: size,
                    hole_radius_m: hole,
                })
            }
        }
    }

    fn unknown_field(&mut self, f: &Field, allowed: &[&str], what: &str) {
        let d = Diagnostic::new(
            "dexl::arg::unknown",
            format!("{what} has no field `{}`", f.name.text),
            self.sp(f.name.span),
        )
        .label("unknown field")
        .help(
            did_you_mean(&f.name.text, allowed.iter().copied())
                .unwrap_or_else(|| format!("fields are {}", allowed.join(", "))),
        );
        self.err(d);
    }

    fn dup_field(&mut self, f: &Field, prev: Sp) {
        let d = Diagnostic::new(
            "dexl::arg::duplicate",
            format!("field `{}` is given twice", f.name.text),
            self.sp(f.name.span),
        )
        .label("second value")
        .note(self.sp(prev), "first value");
        self.err(d);
    }

    /// `object` / `fixture`.
    pub fn body(&mut self, b: &BodyDef) {
        let kind = if b.fixture {
            Kind::Fixture
        } else {
            Kind::Object
        };
        let defined = self.define(&b.name, kind);
        let shape = self.shape(&b.shape, &b.args, b.args_span);
        let what = format!("{} `{}`", kind.word(), b.name.text);
        let allowed: &[&str] = if b.fixture {
            &["pose", "stiffness"]
        } else {
            &["mass", "pose", "com", "inertia"]
        };
        let mut seen: HashMap<String, Sp> = HashMap::new();
        let mut mass = None;
        let mut pose = Placement::IDENTITY;
        let mut com = [0.0; 3];
        let mut inertia = None;
        let mut stiffness = None;
        let mut ok = true;
        for f in &b.fields {
            if !allowed.contains(&f.name.text.as_str()) {
                self.unknown_field(f, allowed, &what);
                continue;
            }
            if let Some(prev) = seen.insert(f.name.text.clone(), f.name.span) {
                self.dup_field(f, prev);
                continue;
            }
            match f.name.text.as_str() {
                "mass" => match self.num(&f.value, Dimension::MASS, "the mass") {
                    Some(m) if self.positive(m, f.value.span, "the mass") => mass = Some(m),
                    _ => ok = false,
                },
                "pose" => match self.pose(&f.value, "the pose") {
                    Some(p) => pose = p,
                    None => ok = false,
                },
                "com" => match self.vec3(&f.value, Dimension::LENGTH, "the centre of mass") {
                    Some(c) => com = c,
                    None => ok = false,
                },
                "inertia" => match self.vec3(&f.value, Dimension::INERTIA, "the inertia") {
                    Some(i) => {
                        for v in i {
                            ok &= self.positive(v, f.value.span, "each principal inertia");
                            if !ok {
                                break;
                            }
                        }
                        inertia = Some([[i[0], 0.0, 0.0], [0.0, i[1], 0.0], [0.0, 0.0, i[2]]]);
                    }
                    None => ok = false,
                },
                _ => match self.num(
                    &f.value,
                    Dimension::LINEAR_STIFFNESS,
                    "the fixture stiffness",
                ) {
                    Some(k) if self.positive(k, f.value.span, "the fixture stiffness") => {
                        stiffness = Some(k)
                    }
                    _ => ok = false,
                },
            }
        }
        if !b.fixture && mass.is_none() && !seen.contains_key("mass") {
            let d = Diagnostic::new(
                "dexl::arg::missing",
                format!("object `{}` needs a mass", b.name.text),
                self.sp(b.name.span),
            )
            .label("no `mass`")
            .help(format!(
                "add a block: `object {} = … {{ mass = 50 g }}`",
                b.name.text
            ));
            self.err(d);
            ok = false;
        }
        let (Some(shape), true, true) = (shape, ok, defined) else {
            return;
        };
        let span = self.sp(b.span);
        if b.fixture {
            self.prog.fixtures.push(Fixture {
                name: b.name.text.clone(),
                shape,
                pose,
                stiffness_n_m: stiffness,
                span,
            });
        } else if let Some(mass_kg) = mass {
            self.prog.objects.push(Object {
                name: b.name.text.clone(),
                shape,
                mass_kg,
                pose,
                center_of_mass_m: com,
                inertia_kg_m2: inertia,
                span,
            });
        }
    }

    /// `hand NAME { … }`.
    pub fn hand(&mut self, h: &HandDef) {
        let defined = self.define(&h.name, Kind::Hand);
        let what = format!("hand `{}`", h.name.text);
        let mut pose = Placement::IDENTITY;
        let mut seen: HashMap<String, Sp> = HashMap::new();
        for f in &h.fields {
            if f.name.text != "pose" {
                self.unknown_field(f, &["pose"], &what);
                continue;
            }
            if let Some(prev) = seen.insert(f.name.text.clone(), f.name.span) {
                self.dup_field(f, prev);
                continue;
            }
            if let Some(p) = self.pose(&f.value, "the hand pose") {
                pose = p;
            }
        }
        if h.fingers.is_empty() {
            let d = Diagnostic::new(
                "dexl::hand::empty",
                format!("hand `{}` has no fingers", h.name.text),
                self.sp(h.name.span),
            )
            .label("no `finger` inside")
            .help("add `finger f1 { joint q1 revolute axis (0, 0, 1)  link (50, 0, 0) mm  tip point }`");
            self.err(d);
        }
        let mut fingers = Vec::new();
        let mut names: HashMap<String, Sp> = HashMap::new();
        let mut ok = true;
        for f in &h.fingers {
            if let Some(prev) = names.insert(f.name.text.clone(), f.name.span) {
                let d = Diagnostic::new(
                    "dexl::name::duplicate",
                    format!(
                        "hand `{}` has two fingers named `{}`",
                        h.name.text, f.name.text
                    ),
                    self.sp(f.name.span),
                )
                .label("second finger of this name")
                .note(self.sp(prev), "first finger");
                self.err(d);
                ok = false;
                continue;
            }
            match self.finger(f) {
                Some(fg) => fingers.push(fg),
                None => ok = false,
            }
        }
        if defined && ok && !h.fingers.is_empty() {
            self.prog.hands.push(Hand {
                name: h.name.text.clone(),
                pose,
                fingers,
                span: self.sp(h.span),
            });
        }
    }

    fn finger(&mut self, f: &FingerDef) -> Option<Finger> {
        let mut base = Placement::IDENTITY;
        let mut pending = UnitQuaternion::identity();
        let mut pending_t = Vector3::zeros();
        let mut joints: Vec<Joint> = Vec::new();
        let mut tip: Option<Tip> = None;
        let mut compliance = None;
        let mut ok = true;
        let mut seen: HashMap<String, Sp> = HashMap::new();
        let mut joint_names: HashMap<String, Sp> = HashMap::new();
        let what = format!("finger `{}`", f.name.text);
        for part in &f.parts {
            match part {
                FingerPart::Field(fl) => {
                    let allowed = ["base", "compliance"];
                    if !allowed.contains(&fl.name.text.as_str()) {
                        self.unknown_field(fl, &allowed, &what);
                        ok = false;
                        continue;
                    }
                    if let Some(prev) = seen.insert(fl.name.text.clone(), fl.name.span) {
                        self.dup_field(fl, prev);
                        continue;
                    }
                    if fl.name.text == "base" {
                        match self.pose(&fl.value, "the finger base") {
                            Some(p) => base = p,
                            None => ok = false,
                        }
                    } else {
                        match self.num(&fl.value, Dimension::COMPLIANCE, "the finger compliance") {
                            Some(c) if self.non_negative(c, fl.value.span, "the compliance") => {
                                compliance = Some(c)
                            }
                            _ => ok = false,
                        }
                    }
                }
                FingerPart::Link { value, .. } => {
                    if tip.is_some() {
                        ok = false;
                        let d = Diagnostic::new(
                            "dexl::arg::unknown",
                            "a link after the tip",
                            self.sp(value.span),
                        )
                        .label("the tip ends the finger")
                        .help("write the tip last");
                        self.err(d);
                        continue;
                    }
                    match self.pose(value, "a link") {
                        Some(p) => {
                            let pp = p.to_pose();
                            pending_t += pending * pp.translation.vector;
                            pending *= pp.rotation;
                        }
                        None => ok = false,
                    }
                }
                FingerPart::Joint(j) => {
                    if let Some(prev) = joint_names.insert(j.name.text.clone(), j.name.span) {
                        let d = Diagnostic::new(
                            "dexl::name::duplicate",
                            format!("{what} has two joints named `{}`", j.name.text),
                            self.sp(j.name.span),
                        )
                        .label("second joint of this name")
                        .note(self.sp(prev), "first joint");
                        self.err(d);
                        ok = false;
                    }
                    let prismatic = j.kind.text == "prismatic";
                    let (qdim, edim) = if prismatic {
                        (Dimension::LENGTH, Dimension::FORCE)
                    } else {
                        (Dimension::ANGLE, Dimension::MOMENT)
                    };
                    let axis = match &j.axis {
                        Some(e) => self.direction(e, "the joint axis"),
                        None => Some([0.0, 0.0, 1.0]),
                    };
                    let limits = match &j.limits {
                        Some(iv) => self.interval(iv, qdim, "the joint limits"),
                        None => Some([f64::NEG_INFINITY, f64::INFINITY]),
                    };
                    let effort = match &j.effort {
                        Some(e) => {
                            let w = if prismatic {
                                "the joint force limit"
                            } else {
                                "the joint torque limit"
                            };
                            match self.num(e, edim, w) {
                                Some(v) if self.positive(v, e.span, w) => Some(Some(v)),
                                _ => None,
                            }
                        }
                        None => Some(None),
                    };
                    let home = match &j.home {
                        Some(e) => self.num(e, qdim, "the joint home value"),
                        None => Some(0.0),
                    };
                    match (axis, limits, effort, home) {
                        (Some(axis), Some(limits), Some(effort_limit), Some(home)) => {
                            let offset = Placement {
                                position_m: [pending_t.x, pending_t.y, pending_t.z],
                                rotation_wxyz: [pending.w, pending.i, pending.j, pending.k],
                            };
                            joints.push(Joint {
                                name: j.name.text.clone(),
                                kind: if prismatic {
                                    JointKind::Prismatic
                                } else {
                                    JointKind::Revolute
                                },
                                axis,
                                offset,
                                limits,
                                effort_limit,
                                home,
                                span: self.sp(j.span),
                            });
                            pending = UnitQuaternion::identity();
                            pending_t = Vector3::zeros();
                        }
                        _ => ok = false,
                    }
                }
                FingerPart::Tip { shape, span } => {
                    if tip.is_some() {
                        let d = Diagnostic::new(
                            "dexl::arg::duplicate",
                            format!("{what} has two tips"),
                            self.sp(*span),
                        )
                        .label("second tip");
                        self.err(d);
                        ok = false;
                        continue;
                    }
                    let offset_m = [pending_t.x, pending_t.y, pending_t.z];
                    match shape {
                        None => tip = Some(Tip::Point { offset_m }),
                        Some((n, args)) => {
                            if n.text != "hemisphere" && n.text != "sphere" {
                                let d = Diagnostic::new(
                                    "dexl::name::unknown",
                                    format!("unknown fingertip shape `{}`", n.text),
                                    self.sp(n.span),
                                )
                                .label("not a fingertip")
                                .help(
                                    did_you_mean(&n.text, ["hemisphere", "sphere"]).unwrap_or_else(
                                        || {
                                            "fingertips are `point` and `hemisphere(radius = …)`"
                                                .into()
                                        },
                                    ),
                                );
                                self.err(d);
                                ok = false;
                                continue;
                            }
                            let a = self.bind_args(args, &["radius"], "a fingertip");
                            match self.len_arg(&a, "radius", "a fingertip", *span) {
                                Some(r) => {
                                    tip = Some(Tip::Hemisphere {
                                        offset_m,
                                        radius_m: r,
                                    })
                                }
                                None => ok = false,
                            }
                        }
                    }
                }
            }
        }
        if !f.parts.iter().any(|p| matches!(p, FingerPart::Joint(_))) {
            let d = Diagnostic::new(
                "dexl::hand::empty",
                format!("{what} has no joints"),
                self.sp(f.name.span),
            )
            .label("a finger needs at least one joint")
            .help("add `joint q1 revolute axis (0, 0, 1)`");
            self.err(d);
            return None;
        }
        if joints.is_empty() {
            return None;
        }
        let tip = tip.unwrap_or(Tip::Point {
            offset_m: [pending_t.x, pending_t.y, pending_t.z],
        });
        ok.then(|| Finger {
            name: f.name.text.clone(),
            base,
            joints,
            tip,
            compliance_m_per_n: compliance,
            span: self.sp(f.span),
        })
    }

    /// `grasp OBJ with HAND { … }`: also a statement (it becomes the active grasp).
    pub fn grasp_def(&mut self, g: &GraspDef) {
        let obj_ok = self
            .resolve(&g.object, &[Kind::Object], "an object")
            .is_some();
        let hand = match &g.hand {
            Some(h) => match self.resolve(h, &[Kind::Hand], "a hand") {
                Some(_) => self.prog.hand(&h.text).cloned(),
                None => None,
            },
            None => None,
        };
        let hand_failed = g.hand.is_some() && hand.is_none();
        let shape = self.prog.object(&g.object.text).map(|o| o.shape);
        if g.contacts.is_empty() {
            let d = Diagnostic::new(
                "dexl::grasp::empty",
                format!("the grasp of `{}` has no contacts", g.object.text),
                self.sp(g.object.span),
            )
            .label("no contacts")
            .help("add a contact line, e.g. `f1: PF at surface(angle = 0 deg, z = 0 mm) mu = 0.5`");
            self.err(d);
        }
        let mut contacts = Vec::new();
        let mut seen: HashMap<String, Sp> = HashMap::new();
        let mut ok = obj_ok && !hand_failed;
        for c in &g.contacts {
            if let Some(prev) = seen.insert(c.name.text.clone(), c.name.span) {
                let d = Diagnostic::new(
                    "dexl::name::duplicate",
                    format!("`{}` makes two contacts in this grasp", c.name.text),
                    self.sp(c.name.span),
                )
                .label("second contact")
                .note(self.sp(prev), "first contact")
                .help("one finger, one contact: give each contact its own name");
                self.err(d);
                ok = false;
                continue;
            }
            let finger = match &hand {
                Some(h) => {
                    if h.finger(&c.name.text).is_none() {
                        let names: Vec<&str> = h.fingers.iter().map(|f| f.name.as_str()).collect();
                        let d = Diagnostic::new(
                            "dexl::grasp::finger",
                            format!("hand `{}` has no finger `{}`", h.name, c.name.text),
                            self.sp(c.name.span),
                        )
                        .label("not a finger of this hand")
                        .help(
                            did_you_mean(&c.name.text, names.iter().copied())
                                .unwrap_or_else(|| format!("its fingers are {}", names.join(", "))),
                        );
                        self.err(d);
                        ok = false;
                    }
                    Some(c.name.text.clone())
                }
                None => None,
            };
            match self.contact(c, shape, finger) {
                Some(gc) => contacts.push(gc),
                None => ok = false,
            }
        }
        let mut bounds = Bounds::default();
        let mut have: HashMap<&str, Sp> = HashMap::new();
        for b in &g.bounds {
            match b {
                NormalBound::Cmp { op, value, span } => {
                    let key = match op {
                        CmpOp::Lt | CmpOp::Le => "max",
                        _ => "min",
                    };
                    if let Some(prev) = have.insert(key, *span) {
                        let d = Diagnostic::new(
                            "dexl::arg::duplicate",
                            "the normal force bound is given twice",
                            self.sp(*span),
                        )
                        .label("second bound")
                        .note(self.sp(prev), "first bound");
                        self.err(d);
                        continue;
                    }
                    if let Some(v) = self.num(value, Dimension::FORCE, "the normal force bound") {
                        if key == "max" {
                            if self.positive(v, value.span, "the largest normal force") {
                                bounds.max = v;
                            }
                        } else if self.non_negative(v, value.span, "the smallest normal force") {
                            bounds.min = v;
                        }
                    } else {
                        ok = false;
                    }
                }
                NormalBound::In(iv) => {
                    if let Some(prev) = have.insert("max", iv.span).or(have.insert("min", iv.span))
                    {
                        let d = Diagnostic::new(
                            "dexl::arg::duplicate",
                            "the normal force bound is given twice",
                            self.sp(iv.span),
                        )
                        .label("second bound")
                        .note(self.sp(prev), "first bound");
                        self.err(d);
                        continue;
                    }
                    match self.interval(iv, Dimension::FORCE, "the normal force range") {
                        Some([lo, hi]) => {
                            if self.non_negative(lo, iv.lo.span, "the smallest normal force") {
                                bounds = Bounds { min: lo, max: hi };
                            }
                        }
                        None => ok = false,
                    }
                }
            }
        }
        if bounds.min > bounds.max {
            let d = Diagnostic::new(
                "dexl::range::interval",
                "the smallest normal force is above the largest",
                self.sp(g.span),
            )
            .label("empty normal force range");
            self.err(d);
            ok = false;
        }
        if !ok || contacts.is_empty() {
            return;
        }
        let idx = self.prog.grasps.len();
        let span = self.sp(g.span);
        self.prog.grasps.push(Grasp {
            object: g.object.text.clone(),
            hand: g.hand.as_ref().map(|h| h.text.clone()),
            contacts,
            normal_force_n: bounds,
            span,
        });
        self.grasp = Some(idx);
        self.push_statements(vec![Statement::Grasp { grasp: idx, span }], g.span);
    }

    fn contact(
        &mut self,
        c: &ContactDef,
        shape: Option<Shape>,
        finger: Option<String>,
    ) -> Option<GraspContact> {
        let model = match c.model.text.as_str() {
            "P" => ContactModelKind::P,
            "PF" => ContactModelKind::PF,
            _ => ContactModelKind::SF,
        };
        let mut ok = true;
        let mut mu = None;
        let mut mu_t = None;
        for (n, e) in &c.mus {
            let slot = if n.text == "mu" { &mut mu } else { &mut mu_t };
            if slot.is_some() {
                let d = Diagnostic::new(
                    "dexl::arg::duplicate",
                    format!("`{}` is given twice for contact `{}`", n.text, c.name.text),
                    self.sp(n.span),
                )
                .label("second value");
                self.err(d);
                ok = false;
                continue;
            }
            let v = if n.text == "mu" {
                self.num(e, Dimension::DIMENSIONLESS, "the friction coefficient μ")
                    .filter(|v| self.non_negative(*v, e.span, "the friction coefficient μ"))
            } else {
                self.num(e, Dimension::LENGTH, "the torsional friction coefficient")
                    .filter(|v| self.non_negative(*v, e.span, "the torsional friction coefficient"))
            };
            let slot = if n.text == "mu" { &mut mu } else { &mut mu_t };
            match v {
                Some(v) => *slot = Some(v),
                None => {
                    *slot = Some(0.0);
                    ok = false;
                }
            }
        }
        if model != ContactModelKind::P && mu.is_none() {
            let d = Diagnostic::new(
                "dexl::arg::missing",
                format!(
                    "contact `{}` ({}) needs a friction coefficient",
                    c.name.text, c.model.text
                ),
                self.sp(c.model.span),
            )
            .label("friction contact without `mu`")
            .help("add `mu = 0.5` (or use the frictionless model `P`)");
            self.err(d);
            ok = false;
        }
        if mu_t.is_some() && model != ContactModelKind::SF {
            let d = Diagnostic::new(
                "dexl::arg::unknown",
                "`mu_torsion` applies to soft-finger (SF) contacts only",
                self.sp(c.model.span),
            )
            .label(format!("this contact is {}", c.model.text))
            .help("write `SF` or drop `mu_torsion`");
            self.err(d);
            ok = false;
        }
        let mut mode = ContactMode::Rolls;
        if c.modes.len() > 1 {
            let d = Diagnostic::new(
                "dexl::arg::duplicate",
                format!(
                    "contact `{}` has more than one of rolls / slips / fixed",
                    c.name.text
                ),
                self.sp(c.modes[1].span),
            )
            .label("second mode");
            self.err(d);
            ok = false;
        }
        if let Some(m) = c.modes.first() {
            mode = match m.text.as_str() {
                "slips" => ContactMode::Slips,
                "fixed" => ContactMode::Fixed,
                _ => ContactMode::Rolls,
            };
        }
        let (location, point, normal) = match &c.location {
            LocationDef::PointNormal { point, normal } => {
                let p = self.vec3(point, Dimension::LENGTH, "the contact point");
                let n = self.direction(normal, "the contact normal");
                let (p, n) = (p?, n?);
                (
                    ContactLocation::PointNormal {
                        point_m: p,
                        normal: n,
                    },
                    p,
                    n,
                )
            }
            LocationDef::Surface { args, span } => {
                let Some(shape) = shape else {
                    // The object failed to check: nothing to place the contact on.
                    for a in args {
                        self.eval(&a.value);
                    }
                    return None;
                };
                let (coords, p, n) = self.surface(shape, args, *span)?;
                (ContactLocation::Surface(coords), p, n)
            }
        };
        ok.then(|| GraspContact {
            name: c.name.text.clone(),
            finger,
            location,
            point_m: point,
            normal,
            model,
            mu: mu.unwrap_or(0.0),
            mu_torsion_m: mu_t.unwrap_or(0.0),
            mode,
            normal_force_n: None,
            span: self.sp(c.span),
        })
    }

    fn angle_arg(
        &mut self,
        a: &HashMap<&'static str, &Expr>,
        k: &'static str,
        sp: Sp,
    ) -> Option<f64> {
        match a.get(k) {
            Some(e) => self.num(
                e,
                Dimension::ANGLE,
                &format!("the surface coordinate `{k}`"),
            ),
            None => {
                self.missing("these surface coordinates", k, "0 deg", sp);
                None
            }
        }
    }

    fn coord_arg(
        &mut self,
        a: &HashMap<&'static str, &Expr>,
        k: &'static str,
        sp: Sp,
    ) -> Option<f64> {
        match a.get(k) {
            Some(e) => self.num(
                e,
                Dimension::LENGTH,
                &format!("the surface coordinate `{k}`"),
            ),
            None => {
                self.missing("these surface coordinates", k, "0 mm", sp);
                None
            }
        }
    }

    fn out_of_surface(&mut self, e: Option<&&Expr>, sp: Sp, msg: String, help: String) {
        let span = e.map(|e| e.span).unwrap_or(sp);
        let d = Diagnostic::new("dexl::range::surface", msg, self.sp(span))
            .label("outside the surface")
            .help(help);
        self.err(d);
    }

    /// Surface coordinates on a shape → (coords, point, inward normal).
    fn surface(
        &mut self,
        shape: Shape,
        args: &[Arg],
        sp: Sp,
    ) -> Option<(SurfaceCoords, [f64; 3], [f64; 3])> {
        let mm = |v: f64| format!("{} mm", super::value::show(v * 1e3));
        match shape {
            Shape::Sphere { radius_m: r } => {
                let a = self.bind_args(args, &["longitude", "latitude"], "sphere coordinates");
                let lon = self.angle_arg(&a, "longitude", sp);
                let lat = self.angle_arg(&a, "latitude", sp);
                let (lon, lat) = (lon?, lat?);
                if lat.abs() > FRAC_PI_2 + 1e-12 {
                    self.out_of_surface(
                        a.get("latitude"),
                        sp,
                        "the latitude must lie in [-90, 90] deg".into(),
                        "latitude is measured from the equator".into(),
                    );
                    return None;
                }
                let n = [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()];
                Some((
                    SurfaceCoords::LongitudeLatitude {
                        longitude_rad: lon,
                        latitude_rad: lat,
                    },
                    [r * n[0], r * n[1], r * n[2]],
                    [-n[0], -n[1], -n[2]],
                ))
            }
            Shape::Ellipsoid {
                semi_axes_m: [ea, eb, ec],
            } => {
                let a = self.bind_args(args, &["longitude", "latitude"], "ellipsoid coordinates");
                let lon = self.angle_arg(&a, "longitude", sp);
                let lat = self.angle_arg(&a, "latitude", sp);
                let (lon, lat) = (lon?, lat?);
                if lat.abs() > FRAC_PI_2 + 1e-12 {
                    self.out_of_surface(
                        a.get("latitude"),
                        sp,
                        "the latitude must lie in [-90, 90] deg".into(),
                        "latitude is measured from the equator".into(),
                    );
                    return None;
                }
                let p = [
                    ea * lat.cos() * lon.cos(),
                    eb * lat.cos() * lon.sin(),
                    ec * lat.sin(),
                ];
                let g =
                    Vector3::new(p[0] / (ea * ea), p[1] / (eb * eb), p[2] / (ec * ec)).normalize();
                Some((
                    SurfaceCoords::LongitudeLatitude {
                        longitude_rad: lon,
                        latitude_rad: lat,
                    },
                    p,
                    [-g.x, -g.y, -g.z],
                ))
            }
            Shape::Cylinder {
                radius_m: r,
                height_m: h,
            } => {
                let a = self.bind_args(args, &["angle", "z"], "cylinder coordinates");
                let ang = self.angle_arg(&a, "angle", sp);
                let z = self.coord_arg(&a, "z", sp);
                let (ang, z) = (ang?, z?);
                if z.abs() > h / 2.0 + 1e-12 {
                    self.out_of_surface(
                        a.get("z"),
                        sp,
                        format!("z = {} is outside the cylinder (height {})", mm(z), mm(h)),
                        format!(
                            "z runs from {} to {} (the cylinder is centred on its origin)",
                            mm(-h / 2.0),
                            mm(h / 2.0)
                        ),
                    );
                    return None;
                }
                Some((
                    SurfaceCoords::AngleHeight {
                        angle_rad: ang,
                        z_m: z,
                    },
                    [r * ang.cos(), r * ang.sin(), z],
                    [-ang.cos(), -ang.sin(), 0.0],
                ))
            }
            Shape::Cone {
                radius_m: r,
                height_m: h,
            } => {
                let a = self.bind_args(args, &["angle", "z"], "cone coordinates");
                let ang = self.angle_arg(&a, "angle", sp);
                let z = self.coord_arg(&a, "z", sp);
                let (ang, z) = (ang?, z?);
                if !(0.0..h).contains(&z) {
                    self.out_of_surface(
                        a.get("z"),
                        sp,
                        format!("z = {} is outside the cone's mantle", mm(z)),
                        format!("z runs from 0 mm (base) to below {} (apex)", mm(h)),
                    );
                    return None;
                }
                let rz = r * (1.0 - z / h);
                let n = Vector3::new(ang.cos(), ang.sin(), r / h).normalize();
                Some((
                    SurfaceCoords::AngleHeight {
                        angle_rad: ang,
                        z_m: z,
                    },
                    [rz * ang.cos(), rz * ang.sin(), z],
                    [-n.x, -n.y, -n.z],
                ))
            }
            Shape::Torus {
                major_radius_m: big,
                minor_radius_m: small,
            } => {
                let a = self.bind_args(args, &["u", "v"], "torus coordinates");
                let u = self.angle_arg(&a, "u", sp);
                let v = self.angle_arg(&a, "v", sp);
                let (u, v) = (u?, v?);
                let n = [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()];
                Some((
                    SurfaceCoords::Torus { u_rad: u, v_rad: v },
                    [
                        (big + small * v.cos()) * u.cos(),
                        (big + small * v.cos()) * u.sin(),
                        small * v.sin(),
                    ],
                    [-n[0], -n[1], -n[2]],
                ))
            }
            Shape::Plane => {
                let a = self.bind_args(args, &["x", "y"], "plane coordinates");
                let x = self.coord_arg(&a, "x", sp);
                let y = self.coord_arg(&a, "y", sp);
                let (x, y) = (x?, y?);
                Some((
                    SurfaceCoords::PlaneXY { x_m: x, y_m: y },
                    [x, y, 0.0],
                    [0.0, 0.0, -1.0],
                ))
            }
            Shape::Box { size_m } | Shape::PlateWithHole { size_m, .. } => {
                let a = self.bind_args(args, &["face", "u", "v"], "box coordinates");
                let face = match a.get("face") {
                    Some(e) => self.word(e, &["px", "nx", "py", "ny", "pz", "nz"], "box face"),
                    None => {
                        self.missing("these surface coordinates", "face", "px", sp);
                        None
                    }
                };
                let u = self.coord_arg(&a, "u", sp);
                let v = self.coord_arg(&a, "v", sp);
                let (face, u, v) = (face?, u?, v?);
                let (f, axis, sign, iu, iv) = match face.as_str() {
                    "px" => (BoxFace::PosX, 0, 1.0, 1, 2),
                    "nx" => (BoxFace::NegX, 0, -1.0, 1, 2),
                    "py" => (BoxFace::PosY, 1, 1.0, 0, 2),
                    "ny" => (BoxFace::NegY, 1, -1.0, 0, 2),
                    "pz" => (BoxFace::PosZ, 2, 1.0, 0, 1),
                    _ => (BoxFace::NegZ, 2, -1.0, 0, 1),
                };
                for (val, i, k) in [(u, iu, "u"), (v, iv, "v")] {
                    if val.abs() > size_m[i] / 2.0 + 1e-12 {
                        self.out_of_surface(
                            a.get(k),
                            sp,
                            format!("{k} = {} is off the {face} face", mm(val)),
                            format!(
                                "{k} runs from {} to {}",
                                mm(-size_m[i] / 2.0),
                                mm(size_m[i] / 2.0)
                            ),
                        );
                        return None;
                    }
                }
                if let Shape::PlateWithHole { hole_radius_m, .. } = shape {
                    if axis == 2 && u.hypot(v) < hole_radius_m {
                        self.out_of_surface(
                            a.get("u"),
                            sp,
                            "this point is inside the hole".into(),
                            format!("stay at least {} from the centre", mm(hole_radius_m)),
                        );
                        return None;
                    }
                }
                let mut p = [0.0; 3];
                p[axis] = sign * size_m[axis] / 2.0;
                p[iu] = u;
                p[iv] = v;
                let mut n = [0.0; 3];
                n[axis] = -sign;
                Some((
                    SurfaceCoords::Face {
                        face: f,
                        u_m: u,
                        v_m: v,
                    },
                    p,
                    n,
                ))
            }
        }
    }
}
