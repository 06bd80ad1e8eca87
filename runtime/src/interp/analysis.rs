//! The analysis reports of the active grasp: `report forces` by any method (the
//! Karlsruhe paper §5–6, Barkat & Lallemand 1994 §3–4) and Montana's stability of a
//! two-finger grasp in `report grasp` (Montana §3–5). Each solves the problem a move
//! would solve (the external wrench with every load, the normal bounds and the
//! fingers' torque limits), and each status is computed from the solution it
//! describes ([`super::verdict`]): a force that cannot be applied is never reported
//! as optimal, and a stability verdict is never computed from such forces.

use super::forces::{barkat_problem, gfo_error, planning_load, ForcePlan, ForceSolution};
use super::verdict::{wrench_json, Verdict};
use crate::contact::Contact;
use crate::geometry::Surface;
use crate::grasp::barkat;
use crate::grasp::montana::{self, MontanaContact, MontanaGrasp};
use crate::grasp::{
    confirm_with_exact_cones, hooke_jeeves, ContactLimits, GfoError, GfoProblem, GfoSolution,
    GripMatrix, HookeJeevesSettings, MaxMarginSolver, MinNormalMethod, MinNormalSolver,
    SolveStatus,
};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{self, ForceSpec, MarginMethod, Program, Span};
use nalgebra::{DVector, Matrix2, Point3, Vector3};
use serde_json::{json, Value};

/// The active grasp as the analyses see it.
pub struct GraspState<'a> {
    /// The program.
    pub program: &'a Program,
    /// Index of the grasp in `program.grasps`.
    pub grasp: usize,
    /// Its contacts, object frame.
    pub contacts: &'a [Contact],
    /// The external wrench on the object (object frame, about its origin): gravity
    /// and every load, as a move sees it.
    pub wrench: Wrench,
    /// The same without the environment's wrench: what a plan `optimal over` a
    /// task force area is made for, as a move makes it (`Interpreter::own_load`).
    pub own_load: Wrench,
    /// Normal bounds and torque limits of each contact, as a move is held to them.
    pub limits: &'a [ContactLimits],
    /// The forces the last move applied, if a move ran on this grasp.
    pub applied: Option<&'a ForceSolution>,
    /// Span of the report, for plan errors.
    pub span: Span,
}

/// Per-contact JSON of the stacked contact-frame components `f`.
fn contacts_json(contacts: &[Contact], s: &ForceSolution, margins: Option<&[f64]>) -> Vec<Value> {
    contacts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let p = c.point();
            json!({
                "name": c.name,
                "point_m": [p.x, p.y, p.z],
                "normal_N": s.normal[i],
                "tangential_N": s.tangential[i],
                "force_N": [s.forces[i].x, s.forces[i].y, s.forces[i].z],
                "moment_N_m": [s.moments[i].x, s.moments[i].y, s.moments[i].z],
                "margin_N": margins.map_or(s.margin[i], |m| m[i]),
            })
        })
        .collect()
}

impl GraspState<'_> {
    /// A forces report of `method` for the components `f`, its status computed
    /// from `f` (`converged`: the method reached its optimum; `stoppable`: it may
    /// end short of it and say so).
    fn forces_value(
        &self,
        method: &str,
        f: DVector<f64>,
        converged: bool,
        stoppable: bool,
        gfo: Option<&GfoSolution>,
    ) -> Value {
        let verdict = Verdict::check(self.contacts, self.limits, &self.wrench, &f);
        let s = ForceSolution::new(self.contacts, f);
        let margins: Option<Vec<f64>> =
            gfo.map(|g| g.contacts.iter().map(|c| c.force.cone_margin).collect());
        let mut v = json!({
            "kind": "forces",
            "method": method,
            "contacts": contacts_json(self.contacts, &s, margins.as_deref()),
            "external_wrench": wrench_json(&self.wrench),
        });
        match gfo {
            Some(g) => v["objective_N"] = json!(g.objective),
            None => v["squeeze_N"] = json!(s.squeeze),
        }
        verdict.annotate(&mut v, converged, stoppable);
        v
    }

    fn infeasible(&self, method: &str, why: String) -> Value {
        json!({
            "kind": "forces",
            "method": method,
            "status": "infeasible",
            "reason": why,
            "contacts": [],
            "external_wrench": wrench_json(&self.wrench),
        })
    }

    /// The forces the last step of a move applied, as a `forces` report.
    pub fn applied_json(&self, s: &ForceSolution) -> Value {
        let mut v = self.forces_value("applied", s.f.clone(), true, false, None);
        v["objective_N"] = json!(s.normal.iter().sum::<f64>());
        v
    }

    /// `report forces with METHOD`: infeasibility is a report, not a failure.
    pub fn forces(&self, spec: &ForceSpec) -> Value {
        let name = spec.word();
        let grip = GripMatrix::new(self.contacts);
        let problem = GfoProblem {
            contacts: self.contacts,
            grip: &grip,
            limits: self.limits,
            wrench: self.wrench,
        };
        match spec {
            ForceSpec::MinNormal if crate::grasp::kinetic::has_sliding(&problem) => {
                match crate::grasp::kinetic::min_normal_kinetic(&problem) {
                    Ok(s) => self.forces_value(name, s.f.clone(), true, false, Some(&s)),
                    Err(e) => self.infeasible(name, gfo_error(&e, self.contacts).message),
                }
            }
            ForceSpec::MinNormal => {
                match MinNormalSolver::new(MinNormalMethod::Auto).solve(&problem) {
                    Ok(s) => self.forces_value(name, s.f.clone(), true, false, Some(&s)),
                    Err(e) => self.infeasible(name, gfo_error(&e, self.contacts).message),
                }
            }
            ForceSpec::MaxMargin { method, facets } => {
                let facets = *facets as usize;
                match method {
                    MarginMethod::Lp => {
                        let r = confirm_with_exact_cones(&problem, facets, |n| {
                            MaxMarginSolver::new(n).solve(&problem)
                        });
                        match r {
                            Ok((s, used)) => {
                                let mut v =
                                    self.forces_value(name, s.f.clone(), true, false, Some(&s));
                                refined(&mut v, facets, used);
                                v
                            }
                            Err(e) => self.infeasible(name, gfo_error(&e, self.contacts).message),
                        }
                    }
                    MarginMethod::HookeJeeves => {
                        let r = confirm_with_exact_cones(&problem, facets, |n| {
                            hooke_jeeves(&problem, n, &HookeJeevesSettings::default())
                        });
                        match r {
                            Ok((r, used)) => {
                                let converged = r.solution.status == SolveStatus::Optimal;
                                let mut v = self.forces_value(
                                    "hooke_jeeves",
                                    r.solution.f.clone(),
                                    converged,
                                    true,
                                    Some(&r.solution),
                                );
                                v["lp_gap_N"] = json!(r.gap);
                                v["lp_margin_N"] = json!(r.lp_margin);
                                if v["status"] == "stopped" {
                                    v["reason"] = json!(format!(
                                        "the pattern search stopped {:.4} N short of the LP's margin {:.4} N",
                                        r.gap, r.lp_margin
                                    ));
                                }
                                refined(&mut v, facets, used);
                                v
                            }
                            Err(e) => self
                                .infeasible("hooke_jeeves", gfo_error(&e, self.contacts).message),
                        }
                    }
                }
            }
            ForceSpec::Barkat {
                s_max,
                iterations,
                start,
            } => self.barkat(s_max, *iterations, start.as_deref()),
            other => {
                let b = self.program.grasps[self.grasp].normal_force_n;
                let r = ForcePlan::new(
                    other,
                    self.contacts,
                    planning_load(other, &self.own_load, &self.wrench),
                    &b,
                    self.limits,
                    &self.program.force_areas,
                    &self.program[self.program.grasps[self.grasp].object]
                        .pose
                        .to_pose(),
                    self.span,
                )
                .and_then(|mut p| p.solve(self.contacts, &self.wrench, &b, self.limits, self.span));
                match r {
                    Ok(s) => self.forces_value(name, s.f, true, false, None),
                    Err(e) => self.infeasible(name, e.message),
                }
            }
        }
    }

    /// Barkat & Lallemand's hyperstatic grasp (Barkat & Lallemand 1994 §3–4) with the
    /// paper's gripper, on the problem a move solves: the whole external wrench and
    /// the grasp's normal bounds.
    fn barkat(
        &self,
        s_max: &[program::Effort],
        iterations: Option<u32>,
        start: Option<&[f64; 9]>,
    ) -> Value {
        let g = &self.program.grasps[self.grasp];
        let obj = &self.program[g.object];
        let com = Vector3::from(obj.center_of_mass_m);
        let to_r = obj.pose.to_pose();
        let Some(problem) = barkat_problem(
            self.contacts,
            &self.wrench,
            self.limits,
            s_max,
            iterations,
            com,
            &to_r,
        ) else {
            return self.infeasible(
                "barkat",
                "Barkat's model is for three PF fingertip contacts (Barkat & Lallemand 1994)"
                    .to_string(),
            );
        };
        // The start, written in the object frame, in the gripper frame R.
        let start: Option<Vec<Vector3<f64>>> = start.map(|v| {
            (0..3)
                .map(|i| to_r.rotation * Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]))
                .collect()
        });
        match barkat::solve_from(&problem, start.as_deref()) {
            Ok(s) => {
                let mut f = DVector::zeros(3 * self.contacts.len());
                for (i, (fs, c)) in s.fingers.iter().zip(self.contacts).enumerate() {
                    let local =
                        c.frame.rotation.inverse() * (to_r.rotation.inverse() * fs.force.vector);
                    f.rows_mut(3 * i, 3).copy_from(&local);
                }
                // Converged unless the optimisation ran out of steps.
                let cap = problem.max_iterations.unwrap_or(barkat::MAX_ITERATIONS);
                let converged = s.iterations < cap;
                let mut v = self.forces_value("barkat", f, converged, !converged, None);
                if !converged {
                    v["reason"] = json!(format!(
                        "the optimisation stopped at its limit of {cap} steps"
                    ));
                }
                if let Some(o) = v.as_object_mut() {
                    o.remove("squeeze_N");
                }
                v["objective_rad2"] = json!(s.objective);
                v["iterations"] = json!(s.iterations);
                v["s_max"] = json!(problem
                    .model
                    .fingers
                    .iter()
                    .flat_map(|f| f.joints.iter().map(|j| j.s_max))
                    .map(|x| if x.is_finite() { json!(x) } else { Value::Null })
                    .collect::<Vec<_>>());
                for (c, fs) in v["contacts"]
                    .as_array_mut()
                    .into_iter()
                    .flatten()
                    .zip(&s.fingers)
                {
                    c["margin_N"] = json!(fs.force.cone_margin);
                    c["cone_angle_rad"] = json!(fs.force.cone_angle());
                }
                let joints: Vec<Value> = problem
                    .model
                    .fingers
                    .iter()
                    .flat_map(|f| {
                        f.joints.iter().map(|j| {
                            json!({
                                "finger": f.name,
                                "prismatic": j.kind == barkat::JointKind::Prismatic,
                            })
                        })
                    })
                    .collect();
                v["barkat"] = json!({
                    "joints": joints,
                    "securing": s.securing(),
                    "delta_q": s.delta_q(),
                    "displacement_m": [s.displacement.translation.x, s.displacement.translation.y, s.displacement.translation.z],
                    "rotation_rad": [s.displacement.rotation.x, s.displacement.rotation.y, s.displacement.rotation.z],
                });
                v
            }
            Err(e) => self.infeasible("barkat", e.to_string()),
        }
    }

    /// The normal forces Montana's analysis uses: those the last move applied, or
    /// else those the default force spec (`min_normal`) plans under the grasp's
    /// load, bounds and torque limits. `Err` says why there are none to use.
    fn grip_forces(&self) -> Result<(Vec<Vector3<f64>>, &'static str), String> {
        if let Some(s) = self.applied {
            return Ok((s.forces.clone(), "applied by the last move"));
        }
        let grip = GripMatrix::new(self.contacts);
        MinNormalSolver::new(MinNormalMethod::Auto)
            .solve(&GfoProblem {
                contacts: self.contacts,
                grip: &grip,
                limits: self.limits,
                wrench: self.wrench,
            })
            .map(|s| {
                (
                    s.contacts.iter().map(|c| c.force.vector).collect(),
                    "planned by min_normal",
                )
            })
            .map_err(|e: GfoError| gfo_error(&e, self.contacts).message)
    }

    /// Montana's analysis of a two-contact grasp (Montana §3–5): the object's
    /// curvature at each contact from its surface patch, the fingertip curvature
    /// from the hand (flat pads for hand-less grasps), the normal forces of
    /// [`GraspState::grip_forces`]. `None` for other than two contacts; a JSON
    /// that says why when there is no force to analyse with.
    pub fn montana(&self) -> Option<Value> {
        if self.contacts.len() != 2 {
            return None;
        }
        let not_analysed = |why: String| Some(json!({"analysed": false, "reason": why}));
        let (forces, source) = match self.grip_forces() {
            Ok(x) => x,
            Err(why) => return not_analysed(why),
        };
        let fns: Vec<f64> = forces
            .iter()
            .zip(self.contacts)
            .map(|(f, c)| f.dot(&c.normal()))
            .collect();
        let scale = fns.iter().fold(1e-9_f64, |a, b| a.max(b.abs()));
        if let Some((i, f)) = fns
            .iter()
            .enumerate()
            .find(|(_, f)| **f <= 1e-9 * scale.max(1.0))
        {
            return not_analysed(format!(
                "the grip force {source} is {f:.3e} N at `{}`: Montana's analysis needs pressing contacts; apply an internal force in a move first",
                self.contacts[i].name
            ));
        }
        let g = &self.program.grasps[self.grasp];
        let obj = &self.program[g.object];
        let (solid, offset) = super::world::solid_of(&obj.shape);
        let shape = crate::geometry::Shape::new(solid).ok()?;
        let spec = |name: &str| g.contacts.iter().find(|c| c.name == name);
        let mut mc = Vec::with_capacity(2);
        for (i, c) in self.contacts.iter().enumerate() {
            let (frame, k_o) = match object_curvature(&shape, &offset, c) {
                Ok(x) => x,
                Err(why) => return not_analysed(why),
            };
            let pc = spec(&c.name);
            let k_f = match (pc.and_then(|p| p.finger), pc.and_then(|p| p.tip)) {
                (Some(f), _) => match self.program[f].tip {
                    program::Tip::Hemisphere { radius_m, .. } => Matrix2::identity() / radius_m,
                    program::Tip::Point { .. } => Matrix2::zeros(),
                },
                (None, Some(tip)) => tip_curvature(&tip, &frame),
                (None, None) => Matrix2::zeros(),
            };
            let kappa = pc
                .and_then(|p| p.rolling_resistance_m_s)
                .unwrap_or(program::DEFAULT_ROLLING_RESISTANCE_M_S);
            // The whole force, tangential components included, in the frame of K_o.
            mc.push(MontanaContact {
                frame,
                k_object: k_o,
                k_finger: k_f,
                force: frame.rotation.inverse() * forces[i],
                rolling_resistance: kappa,
            });
        }
        let grasp = MontanaGrasp {
            contacts: [mc[0].clone(), mc[1].clone()],
            center_of_mass: Point3::from(Vector3::from(obj.center_of_mass_m)),
            inertia: super::world::inertia_of(obj),
        };
        let rep = match montana::analyze(&grasp) {
            Ok(r) => r,
            Err(e) => return not_analysed(e.to_string()),
        };
        Some(json!({
            "analysed": true,
            "grip_force_N": fns,
            "grip_force_vectors_N": forces.iter().map(|f| [f.x, f.y, f.z]).collect::<Vec<_>>(),
            "grip_force_source": source,
            "rolling_resistance_m_s": grasp.contacts.iter().map(|c| c.rolling_resistance).collect::<Vec<_>>(),
            "tip_curvature_per_m": grasp.contacts.iter().map(|c| [[c.k_finger[(0, 0)], c.k_finger[(0, 1)]], [c.k_finger[(1, 0)], c.k_finger[(1, 1)]]]).collect::<Vec<_>>(),
            "class": format!("{:?}", rep.stability).to_lowercase(),
            "measure": rep.measure,
            "reduced": format!("{:?}", rep.reduced).to_lowercase(),
            "reduced_measure": rep.reduced_measure,
            "manipulability": rep.manipulability,
        }))
    }
}

/// How far (m) a contact point may lie from the surface, an edge or a vertex and
/// still be analysed there: the checker's bound (it refuses a point farther off).
const SURFACE_TOL: f64 = dexl_lang::program::ON_SURFACE_TOL_M;

/// The contact frame (z inward) and the object's curvature form K_o in its x, y
/// axes at contact `c`: a vertex has K⁻¹ = 0 (Montana §5, Examples 9 and 13: the peak
/// of a cone), an edge infinite curvature across it and its curve's along it
/// (Example 10), a smooth patch its own K. `Err` when the point lies on none.
fn object_curvature(
    shape: &crate::geometry::Shape,
    offset: &Pose,
    c: &Contact,
) -> Result<(Pose, Matrix2<f64>), String> {
    use crate::geometry::features::{feature_at, Feature};
    let p = offset
        .inverse_transform_point(&Point3::from(c.point()))
        .coords;
    let tol = SURFACE_TOL * (1.0 + p.norm());
    let n_out = -(offset.rotation.inverse() * c.normal());
    match feature_at(shape.solid(), &p, tol) {
        Some(Feature::Vertex) => {
            return Ok((c.frame, Matrix2::from_diagonal_element(f64::INFINITY)));
        }
        Some(e @ Feature::Edge { tangent, .. }) => {
            // x along the edge (in the tangent plane of the contact), y across it.
            let z = c.normal();
            let t = offset.rotation * tangent;
            let x = (t - z * z.dot(&t)).try_normalize(1e-12).ok_or_else(|| {
                format!(
                    "`{}` pushes along the edge it touches: its normal must be across the edge",
                    c.name
                )
            })?;
            let y = z.cross(&x);
            let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
            let frame = Pose::from_parts(
                nalgebra::Translation3::from(c.point()),
                nalgebra::UnitQuaternion::from_rotation_matrix(&r),
            );
            let along = e.along(&p, &n_out);
            return Ok((frame, Matrix2::new(along, 0.0, 0.0, f64::INFINITY)));
        }
        None => {}
    }
    let Some((pi, eta, d)) = shape.closest_patch(&p, 1e-9) else {
        return Err(format!(
            "`{}` lies on no surface patch, edge or vertex of the object",
            c.name
        ));
    };
    if d > tol {
        return Err(format!(
            "`{}` lies {:.3} mm from the object's surface, on no surface patch, edge or vertex",
            c.name,
            d * 1e3
        ));
    }
    let geo = shape.patches()[pi]
        .surface
        .geometry(&eta)
        .map_err(|e| format!("`{}`: {e}", c.name))?;
    // Contact frame (x, −y, −n) from the Gauss frame (x, y, n): z inward.
    let x = offset.rotation * geo.x();
    let y = -(offset.rotation * geo.y());
    let z = -(offset.rotation * geo.normal());
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
    let frame = Pose::from_parts(
        nalgebra::Translation3::from(c.point()),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    );
    let flip = Matrix2::new(1.0, 0.0, 0.0, -1.0);
    Ok((frame, flip * geo.curvature * flip))
}

/// The curvature form K_f (1/m) of a hand-less contact's fingertip in the x, y axes
/// of the contact frame `frame` (object coordinates): `I/R` for a ball, and for
/// principal curvatures k₁ along the tangent-plane projection e₁ of the written
/// direction, k₂ across it, `k₁ e₁e₁ᵀ + k₂ e₂e₂ᵀ` (Montana §2: positive convex).
fn tip_curvature(tip: &program::ContactTip, frame: &Pose) -> Matrix2<f64> {
    match *tip {
        program::ContactTip::Sphere { radius_m } => Matrix2::identity() / radius_m,
        program::ContactTip::Curvatures {
            k1_per_m,
            k2_per_m,
            direction,
        } => {
            let d = frame.rotation.inverse() * Vector3::from(direction);
            // The checker refuses a direction along the normal.
            let e1 = nalgebra::Vector2::new(d.x, d.y).normalize();
            let e2 = nalgebra::Vector2::new(-e1.y, e1.x);
            e1 * e1.transpose() * k1_per_m + e2 * e2.transpose() * k2_per_m
        }
    }
}

/// Notes in a report that the pyramid asked for was refined to `used` facets
/// because the exact cones admit a force it does not.
fn refined(v: &mut Value, asked: usize, used: usize) {
    v["facets"] = json!(used);
    if used != asked {
        let note = format!(
            "infeasible with the {asked}-facet pyramid (an inner approximation of the friction cones); feasible with exact cones: solved with the {used}-facet pyramid"
        );
        v["reason"] = json!(match v["reason"].as_str() {
            Some(r) => format!("{note}; {r}"),
            None => note,
        });
    }
}
