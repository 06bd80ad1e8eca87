//! Checking of declarations: objects and fixtures with their analytic shapes,
//! and hands (finger chains of joints and links, the Karlsruhe paper §7 for Karlsruhe);
//! grasps are checked in `grasp`.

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
    ("plate_with_hole", &["size", "hole_radius", "chamfer"]),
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
                // The chamfer is optional: 0 (none) unless given.
                let chamfer = match a.get("chamfer") {
                    Some(e) => {
                        let w = format!("the chamfer of {what}");
                        let v = self.num(e, Dimension::LENGTH, &w);
                        v.filter(|v| self.positive(*v, e.span, &w))
                    }
                    None => Some(0.0),
                };
                let (size, hole, chamfer) = (size?, hole?, chamfer?);
                if chamfer >= size[2] || 2.0 * (hole + chamfer) >= size[0].min(size[1]) {
                    let d = Diagnostic::new(
                        "dexl::range::interval",
                        "the chamfer does not fit the plate",
                        self.sp(sp),
                    )
                    .label("the chamfer must be below the plate's thickness, and 2 × (hole_radius + chamfer) below its x and y size");
                    self.err(d);
                    return None;
                }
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
                    chamfer_m: chamfer,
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
            &["mass", "pose", "com", "inertia", "products_of_inertia"]
        };
        let mut seen: HashMap<String, Sp> = HashMap::new();
        let mut mass = None;
        let mut pose = Placement::IDENTITY;
        let mut com = None;
        let mut inertia = None;
        let mut products: Option<([f64; 3], Sp)> = None;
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
                    Some(c) => com = Some(c),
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
                "products_of_inertia" => {
                    match self.vec3(&f.value, Dimension::INERTIA, "the products of inertia") {
                        Some(p) => products = Some((p, f.value.span)),
                        None => ok = false,
                    }
                }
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
        if let Some((p, sp)) = products {
            match inertia.as_mut() {
                Some(i) => ok &= self.full_inertia(i, p, sp),
                None if seen.contains_key("inertia") => {}
                None => {
                    let d = Diagnostic::new(
                        "dexl::arg::missing",
                        "`products_of_inertia` needs the moments `inertia = (Ixx, Iyy, Izz)`",
                        self.sp(sp),
                    )
                    .label("products without moments")
                    .help("add `inertia = (Ixx, Iyy, Izz) kg*m^2`, the tensor's diagonal in the object axes");
                    self.err(d);
                    ok = false;
                }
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
                center_of_mass_m: com.unwrap_or_else(|| shape.centroid_m()),
                inertia_kg_m2: inertia,
                span,
            });
        }
    }

    /// Completes the inertia tensor `i` (its diagonal set) with the off-diagonal
    /// entries `p` = (I_xy, I_xz, I_yz) and checks that a rigid body can have it:
    /// symmetric positive definite with principal moments obeying the triangle
    /// inequality (I₁ + I₂ ≥ I₃). `false` after an error at `sp`.
    fn full_inertia(&mut self, i: &mut [[f64; 3]; 3], p: [f64; 3], sp: Sp) -> bool {
        let (ixy, ixz, iyz) = (p[0], p[1], p[2]);
        i[0][1] = ixy;
        i[1][0] = ixy;
        i[0][2] = ixz;
        i[2][0] = ixz;
        i[1][2] = iyz;
        i[2][1] = iyz;
        let m = nalgebra::Matrix3::from_fn(|r, c| i[r][c]);
        let mut e: Vec<f64> = m.symmetric_eigen().eigenvalues.iter().copied().collect();
        e.sort_by(f64::total_cmp);
        let tol = 1e-9 * e[2].abs();
        let why = if e[0] <= 0.0 {
            Some(format!(
                "its smallest principal moment is {} kg·m², not positive",
                crate::check::value::show(e[0])
            ))
        } else if e[0] + e[1] < e[2] - tol {
            Some(format!(
                "its principal moments ({}, {}, {}) kg·m² break the triangle inequality I₁ + I₂ ≥ I₃",
                crate::check::value::show(e[0]),
                crate::check::value::show(e[1]),
                crate::check::value::show(e[2])
            ))
        } else {
            None
        };
        let Some(why) = why else {
            return true;
        };
        let d = Diagnostic::new(
            "dexl::range::inertia",
            format!("no rigid body has this inertia tensor: {why}"),
            self.sp(sp),
        )
        .label("with these products of inertia")
        .help("products of inertia are the tensor's off-diagonal entries I_xy = −∫ x y dm (object axes, about the centre of mass); check their signs and sizes");
        self.err(d);
        false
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
                        // A lumped tip compliance is used by no model: Barkat's
                        // uses the paper's finger beams (Barkat & Lallemand 1994,
                        // Appendix), so the field is refused rather than ignored.
                        let d = Diagnostic::new(
                            "dexl::hand::compliance",
                            format!("finger `{}`: a lumped `compliance` is used by no model", f.name.text),
                            self.sp(fl.span),
                        )
                        .label("not modelled")
                        .help("remove this line: Barkat's model uses the paper's finger beams (docs/math/barkat.md §4), the backends use rigid fingers");
                        self.err(d);
                        ok = false;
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
            compliance_m_per_n: None,
            span: self.sp(f.span),
        })
    }
}

mod grasp;
