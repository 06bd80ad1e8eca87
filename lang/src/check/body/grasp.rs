//! Checking of grasps (contact model P / PF / SF, μ, surface coordinates or
//! point + inward normal, the Karlsruhe paper §4.1) and of the surface coordinates of each
//! analytic shape: the grasp half of the declarations of `body`.

use super::*;

impl Checker {
    /// `grasp OBJ with HAND { … }`: also a statement (it becomes the active grasp).
    pub fn grasp_def(&mut self, g: &GraspDef) {
        let obj_ok = self
            .resolve(&g.object, &[Kind::Object], "an object")
            .is_some();
        let hand_id = match &g.hand {
            Some(h) => match self.resolve(h, &[Kind::Hand], "a hand") {
                Some(_) => self.prog.hand_id(&h.text),
                None => None,
            },
            None => None,
        };
        let hand = hand_id.map(|h| self.prog[h].clone());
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
            let finger = match (&hand, hand_id) {
                (Some(h), Some(hid)) => {
                    let fi = h.fingers.iter().position(|f| f.name == c.name.text);
                    if fi.is_none() {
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
                    fi.map(|fi| FingerRef {
                        hand: hid,
                        finger: fi as u32,
                    })
                }
                _ => None,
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
        let object = self.prog.object_id(&g.object.text);
        let Some(object) = object.filter(|_| ok && !contacts.is_empty()) else {
            // The grasp is reported already: what follows is checked as if it
            // held an object (no `move::no_grasp` for every later move), but
            // against no grasp.
            self.grasp = None;
            self.grasp_failed = true;
            return;
        };
        let idx = GraspId::of(self.prog.grasps.len());
        let span = self.sp(g.span);
        self.prog.grasps.push(Grasp {
            object,
            hand: hand_id,
            contacts,
            normal_force_n: bounds,
            span,
        });
        self.grasp = Some(idx);
        self.grasp_failed = false;
        self.push_statements(vec![Statement::Grasp { grasp: idx, span }], g.span);
    }

    fn contact(
        &mut self,
        c: &ContactDef,
        shape: Option<Shape>,
        finger: Option<FingerRef>,
    ) -> Option<GraspContact> {
        let model = match c.model.text.as_str() {
            "P" => ContactModelKind::P,
            "PF" => ContactModelKind::PF,
            _ => ContactModelKind::SF,
        };
        let mut ok = true;
        let mut mu = None;
        let mut mu_t = None;
        let mut kappa = None;
        for (n, e) in &c.mus {
            let slot = match n.text.as_str() {
                "mu" => &mut mu,
                "mu_torsion" => &mut mu_t,
                _ => &mut kappa,
            };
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
            let v = match n.text.as_str() {
                "mu" => self
                    .num(e, Dimension::DIMENSIONLESS, "the friction coefficient μ")
                    .filter(|v| self.non_negative(*v, e.span, "the friction coefficient μ")),
                "mu_torsion" => self
                    .num(e, Dimension::LENGTH, "the torsional friction coefficient")
                    .filter(|v| {
                        self.non_negative(*v, e.span, "the torsional friction coefficient")
                    }),
                _ => self
                    .num(e, Dimension::ROLLING_RESISTANCE, "κ_f")
                    .filter(|v| self.non_negative(*v, e.span, "the rolling resistance κ_f")),
            };
            let slot = match n.text.as_str() {
                "mu" => &mut mu,
                "mu_torsion" => &mut mu_t,
                _ => &mut kappa,
            };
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
                if let Some(shape) = shape {
                    self.on_surface(shape, p, point, &c.name.text)?;
                }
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
        let tip = self.contact_tip(c, finger.is_some(), normal, &mut ok);
        let slide = self.slide(c, finger, &mut ok);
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
            slide,
            normal_force_n: None,
            rolling_resistance_m_s: kappa,
            tip,
            span: self.sp(c.span),
        })
    }

    /// `slips(velocity = (vx, vy) mm/s)`: the fingertip slides over the object at
    /// that velocity in the contact frame (the Karlsruhe paper §3.4, Montana §2).
    /// Only a hand's finger with a hemisphere tip slides: the contact kinematics
    /// need the fingertip's surface.
    fn slide(&mut self, c: &ContactDef, finger: Option<FingerRef>, ok: &mut bool) -> Option<Slide> {
        if let Some((second, _)) = c.slides.get(1) {
            let d = Diagnostic::new(
                "dexl::arg::duplicate",
                format!("contact `{}` has two sliding velocities", c.name.text),
                self.sp(*second),
            )
            .label("second `slips(…)`");
            self.err(d);
            *ok = false;
        }
        let (sp, args) = c.slides.first()?;
        let a = self.bind_args(args, &["velocity"], "a sliding contact");
        let Some(e) = a.get("velocity") else {
            self.missing("a sliding contact", "velocity", "(5, 0) mm/s", *sp);
            *ok = false;
            return None;
        };
        let Some(v) = self.vecn(e, 2, Dimension::VELOCITY, "the sliding velocity") else {
            *ok = false;
            return None;
        };
        if v[0] == 0.0 && v[1] == 0.0 {
            let d = Diagnostic::new(
                "dexl::range::zero",
                "a sliding velocity of zero has no sliding direction",
                self.sp(e.span),
            )
            .label("zero velocity")
            .help("give the contact a velocity to slide at, or write `slips` alone (a contact that may slip) or `rolls`");
            self.err(d);
            *ok = false;
            return None;
        }
        let hemisphere = finger.is_some_and(|f| {
            matches!(
                self.prog[f.hand].fingers[f.finger as usize].tip,
                Tip::Hemisphere { .. }
            )
        });
        if !hemisphere {
            let why = if finger.is_some() {
                "its finger has a point tip"
            } else {
                "no hand's finger makes it"
            };
            let d = Diagnostic::new(
                "dexl::grasp::slide",
                format!("contact `{}` cannot slide: {why}", c.name.text),
                self.sp(*sp),
            )
            .label("a slide without a fingertip surface")
            .help("sliding is integrated on a hand finger's `tip hemisphere(radius = …)`: grasp `with` such a hand, or drop the velocity (`slips` alone)");
            self.err(d);
            *ok = false;
            return None;
        }
        Some(Slide {
            velocity_m_s: [v[0], v[1]],
            span: self.sp(*sp),
        })
    }

    /// `tip sphere(radius = R)` or `tip curvatures(k1 = …, k2 = …, direction = …)`
    /// on a contact: the fingertip Montana's analysis uses (Montana §2). A contact
    /// made by a hand's finger has that finger's tip, so it takes none.
    fn contact_tip(
        &mut self,
        c: &ContactDef,
        by_finger: bool,
        normal: [f64; 3],
        ok: &mut bool,
    ) -> Option<ContactTip> {
        if let Some(second) = c.tips.get(1) {
            let d = Diagnostic::new(
                "dexl::arg::duplicate",
                format!("contact `{}` has two fingertips", c.name.text),
                self.sp(second.span),
            )
            .label("second `tip`");
            self.err(d);
            *ok = false;
        }
        let t = c.tips.first()?;
        if by_finger {
            let d = Diagnostic::new(
                "dexl::grasp::tip",
                format!(
                    "contact `{}` is made by the finger `{}`, whose tip the hand defines",
                    c.name.text, c.name.text
                ),
                self.sp(t.span),
            )
            .label("a second fingertip")
            .help("drop this `tip`, or change the finger's `tip` in the hand");
            self.err(d);
            *ok = false;
            return None;
        }
        let Some((shape, args)) = &t.shape else {
            let d = Diagnostic::new(
                "dexl::arg::value",
                format!("contact `{}`: a `tip point` has no curvature to analyse", c.name.text),
                self.sp(t.span),
            )
            .label("not a fingertip shape")
            .help("write `tip sphere(radius = 10 mm)` or `tip curvatures(k1 = 0.1 mm^-1, k2 = 0 mm^-1, direction = (1, 0, 0))`; without `tip` the pad is flat");
            self.err(d);
            *ok = false;
            return None;
        };
        let r = match shape.text.as_str() {
            "sphere" => {
                let a = self.bind_args(args, &["radius"], "a sphere fingertip");
                match a.get("radius") {
                    Some(e) => self
                        .num(e, Dimension::LENGTH, "the fingertip radius")
                        .filter(|v| self.positive(*v, e.span, "the fingertip radius"))
                        .map(|radius_m| ContactTip::Sphere { radius_m }),
                    None => {
                        self.missing("a sphere fingertip", "radius", "10 mm", shape.span);
                        None
                    }
                }
            }
            "curvatures" => {
                let a =
                    self.bind_args(args, &["k1", "k2", "direction"], "a fingertip's curvatures");
                let mut k = [None, None];
                for (i, key) in ["k1", "k2"].into_iter().enumerate() {
                    match a.get(key) {
                        Some(e) => {
                            k[i] = self.num(e, Dimension::CURVATURE, "a principal curvature")
                        }
                        None => {
                            self.missing("a fingertip's curvatures", key, "0.1 mm^-1", shape.span)
                        }
                    }
                }
                let dir = match a.get("direction") {
                    Some(e) => self.direction(e, "the direction of k1"),
                    None => {
                        self.missing(
                            "a fingertip's curvatures",
                            "direction",
                            "(1, 0, 0)",
                            shape.span,
                        );
                        None
                    }
                };
                // The direction of k1 is projected onto the tangent plane: it
                // must not lie along the normal.
                let dir = dir.and_then(|d| {
                    let along = d[0] * normal[0] + d[1] * normal[1] + d[2] * normal[2];
                    if along.abs() <= 1.0 - 1e-6 {
                        return Some(d);
                    }
                    let e = a.get("direction").map_or(shape.span, |e| e.span);
                    let diag = Diagnostic::new(
                        "dexl::range::zero",
                        "the direction of k1 lies along the contact normal",
                        self.sp(e),
                    )
                    .label("no tangent direction")
                    .help(
                        "give a direction in the contact's tangent plane (it is projected onto it)",
                    );
                    self.err(diag);
                    None
                });
                match (k, dir) {
                    ([Some(k1_per_m), Some(k2_per_m)], Some(direction)) => {
                        Some(ContactTip::Curvatures {
                            k1_per_m,
                            k2_per_m,
                            direction,
                        })
                    }
                    _ => None,
                }
            }
            other => {
                let d = Diagnostic::new(
                    "dexl::name::unknown",
                    format!("`{other}` is not a fingertip shape"),
                    self.sp(shape.span),
                )
                .label("unknown fingertip")
                .help(
                    did_you_mean(other, ["sphere", "curvatures"]).unwrap_or_else(|| {
                        "fingertips are `sphere(radius)` and `curvatures(k1, k2, direction)`".into()
                    }),
                );
                self.err(d);
                None
            }
        };
        if r.is_none() {
            *ok = false;
        }
        r
    }

    /// The surface coordinate `k` of `a`: an angle or a length (`dim`); missing,
    /// an error whose example is `0 deg` or `0 mm`.
    fn surface_coord(
        &mut self,
        dim: Dimension,
        a: &HashMap<&'static str, &Expr>,
        k: &'static str,
        sp: Sp,
    ) -> Option<f64> {
        match a.get(k) {
            Some(e) => self.num(e, dim, &format!("the surface coordinate `{k}`")),
            None => {
                let example = if dim == Dimension::ANGLE {
                    "0 deg"
                } else {
                    "0 mm"
                };
                self.missing("these surface coordinates", k, example, sp);
                None
            }
        }
    }

    /// The `longitude` and `latitude` of a sphere or an ellipsoid, the latitude
    /// in [-90, 90] deg.
    fn lon_lat(&mut self, args: &[Arg], sp: Sp, what: &str) -> Option<(f64, f64)> {
        let a = self.bind_args(args, &["longitude", "latitude"], what);
        let lon = self.surface_coord(Dimension::ANGLE, &a, "longitude", sp);
        let lat = self.surface_coord(Dimension::ANGLE, &a, "latitude", sp);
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
        Some((lon, lat))
    }

    /// A contact written as `point P normal N` must lie on a surface patch, an
    /// edge or a vertex of its object (within the rounding of mm coordinates):
    /// the grasp analyses have nothing to attach a point in the air to.
    fn on_surface(&mut self, shape: Shape, p: [f64; 3], e: &Expr, name: &str) -> Option<()> {
        let d = shape.surface_distance_m(p);
        let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if d <= ON_SURFACE_TOL_M * (1.0 + norm) {
            return Some(());
        }
        let msg =
            format!("contact `{name}` lies on no surface patch, edge or vertex of the object");
        let help = format!(
            "the point is {} mm from the object's surface (the script's frame of the shape); \
             move it onto the surface or write the contact with surface coordinates",
            crate::check::value::show((d * 1e6).round() / 1e3)
        );
        let d = Diagnostic::new("dexl::range::surface", msg, self.sp(e.span))
            .label("off the surface")
            .help(help);
        self.err(d);
        None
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
        let mm = |v: f64| format!("{} mm", crate::check::value::show(v * 1e3));
        match shape {
            Shape::Sphere { radius_m: r } => {
                let (lon, lat) = self.lon_lat(args, sp, "sphere coordinates")?;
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
                let (lon, lat) = self.lon_lat(args, sp, "ellipsoid coordinates")?;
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
                let ang = self.surface_coord(Dimension::ANGLE, &a, "angle", sp);
                let z = self.surface_coord(Dimension::LENGTH, &a, "z", sp);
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
                let ang = self.surface_coord(Dimension::ANGLE, &a, "angle", sp);
                let z = self.surface_coord(Dimension::LENGTH, &a, "z", sp);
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
                let u = self.surface_coord(Dimension::ANGLE, &a, "u", sp);
                let v = self.surface_coord(Dimension::ANGLE, &a, "v", sp);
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
                let x = self.surface_coord(Dimension::LENGTH, &a, "x", sp);
                let y = self.surface_coord(Dimension::LENGTH, &a, "y", sp);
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
                let u = self.surface_coord(Dimension::LENGTH, &a, "u", sp);
                let v = self.surface_coord(Dimension::LENGTH, &a, "v", sp);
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
