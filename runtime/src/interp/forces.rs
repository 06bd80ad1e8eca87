//! Grasp forces during a run: turns a move's force spec into contact forces at every
//! step, `f = G⁺(−w) + (internal part)`, and checks what every solution must satisfy:
//! equilibrium, friction cones, normal-force bounds and joint torque limits, naming
//! the finger and the amount when one fails (the Karlsruhe paper §4–6).
//!
//! Internal forces given by the script (`internal (λ…)`) and found by the interval
//! search over a task area are held as pairwise squeezes (the Karlsruhe paper §4.3,
//! [`squeeze_basis`]) rather than as coordinates in an arbitrary null-space basis, so
//! they keep their meaning while the contacts roll.

use super::error::RunError;
use crate::contact::{Contact, ContactModel};
use crate::grasp::barkat::{self, BarkatContact, BarkatProblem};
use crate::grasp::kinetic;
use crate::grasp::{
    confirm_with_exact_cones, hooke_jeeves, interval_search, pair_squeezes, security_search,
    squeeze_basis, stability_search, ConeShape, ContactLimits, ForceArea, GfoError, GfoProblem,
    GraspCones, GripMatrix, HookeJeevesSettings, IntervalSearchParams, MaxMarginSolver,
    MinNormalMethod, MinNormalSolver, StabilityError, TaskPolytope, WrenchComponent,
};
use crate::math::buffers::{sized, zeroed};
use crate::math::{Pose, Wrench};
use dexl_lang::program::{self, Bounds, Effort, ForceSpec, Span};
use dexl_lang::run_error::RunCode;
use nalgebra::{DMatrix, DVector, Vector3};

/// Relative equilibrium residual every solution must reach: the unbalanced force
/// |(G f + w)_force| against the load W (the larger of |w_force| and
/// |w_moment| / L, L the grasp's size), the unbalanced moment against W · L
/// (docs/running.md, "Tolerances").
pub const EQUILIBRIUM_TOL: f64 = 1e-9;

/// The geometric tolerance of contact positions (m): the contact invariant the
/// kinematics holds (and `tests/trace_invariants.rs` asserts), so a moment of the
/// load times 1e-9 m is below what the kinematics resolves and is not an
/// unbalanced load (docs/running.md, "Tolerances").
pub const POSITION_TOL_M: f64 = 1e-9;

/// The size of a grasp for tolerances (m): the largest distance of a contact
/// from the object origin, at least 1 mm.
fn grasp_size(contacts: &[Contact]) -> f64 {
    contacts
        .iter()
        .map(|c| c.point().norm())
        .fold(1e-3, f64::max)
}

/// Whether the residual `r = G f + w` of a load `w` is within the equilibrium
/// tolerances ([`EQUILIBRIUM_TOL`], [`POSITION_TOL_M`]).
pub fn balanced(contacts: &[Contact], r: &Wrench, w: &Wrench) -> bool {
    let (force, moment) = balanced_parts(contacts, r, w);
    force && moment
}

/// [`balanced`] for the force and the moment of the residual apart.
fn balanced_parts(contacts: &[Contact], r: &Wrench, w: &Wrench) -> (bool, bool) {
    let l = grasp_size(contacts);
    let load = w.force.norm().max(w.moment.norm() / l).max(1e-12);
    (
        r.force.norm() <= EQUILIBRIUM_TOL * load + 1e-12,
        r.moment.norm() <= (EQUILIBRIUM_TOL * load + 1e-12) * l + POSITION_TOL_M * load,
    )
}

/// The contact forces of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSolution {
    /// Contact-frame components of all contacts (N).
    pub f: DVector<f64>,
    /// Force of each contact on the object, object frame (N).
    pub forces: Vec<Vector3<f64>>,
    /// Moment of each contact on the object about its contact point, object frame
    /// (N·m): the torsional moment about the normal of SF contacts, zero otherwise.
    pub moments: Vec<Vector3<f64>>,
    /// Normal component of each contact (N).
    pub normal: Vec<f64>,
    /// Tangential magnitude of each contact (N).
    pub tangential: Vec<f64>,
    /// Reserve to the Coulomb cone, [`Contact::friction_margin`]: μ f_n − |f_t| (N,
    /// f_n for P); negative outside.
    pub margin: Vec<f64>,
    /// The internal part as pairwise squeezes (N), pairs (1,2), (1,3), …, (2,3), ….
    pub squeeze: Vec<f64>,
}

impl ForceSolution {
    /// Splits `f` per contact and measures it against each contact's cone.
    pub fn new(contacts: &[Contact], f: DVector<f64>) -> Self {
        let mut s = Self::measured(contacts, f, None);
        s.squeeze = squeeze_of(contacts, &s.f);
        s
    }

    /// [`ForceSolution::new`] without the squeezes (left empty), its vectors those
    /// of `reuse` when given: the step loop's form, which allocates nothing once
    /// sized (no step reads a solution's squeezes; the plans and reports that do
    /// take [`ForceSolution::new`]'s).
    fn measured(contacts: &[Contact], f: DVector<f64>, reuse: Option<Self>) -> Self {
        let mut s = reuse.unwrap_or_else(|| Self {
            f: DVector::zeros(0),
            forces: Vec::with_capacity(contacts.len()),
            moments: Vec::with_capacity(contacts.len()),
            normal: Vec::with_capacity(contacts.len()),
            tangential: Vec::with_capacity(contacts.len()),
            margin: Vec::with_capacity(contacts.len()),
            squeeze: Vec::new(),
        });
        s.forces.clear();
        s.moments.clear();
        s.normal.clear();
        s.tangential.clear();
        s.margin.clear();
        s.squeeze.clear();
        let mut k = 0;
        for c in contacts {
            let fi = &f.as_slice()[k..k + c.model.dof()];
            let (fn_, ft, _) = c.model.split(fi);
            s.forces.push(c.force_vector(fi));
            s.moments.push(match c.model {
                ContactModel::SF => c.frame.rotation * Vector3::new(0.0, 0.0, fi[3]),
                _ => Vector3::zeros(),
            });
            s.normal.push(fn_);
            s.tangential.push(ft);
            s.margin.push(c.friction_margin(fi));
            k += c.model.dof();
        }
        s.f = f;
        s
    }
}

/// The internal part of `f` as pairwise squeezes (N), pairs (1,2), (1,3), …:
/// the least-squares solution of E s = f ([`squeeze_basis`]).
fn squeeze_of(contacts: &[Contact], f: &DVector<f64>) -> Vec<f64> {
    let (_, e) = squeeze_basis(contacts);
    e.svd(true, true)
        .solve(f, 1e-12)
        .map(|x| x.iter().copied().collect())
        .unwrap_or_default()
}

/// The buffers of the step loop's force solutions, kept from step to step: the
/// grip matrix ([`GripMatrix::update`]), and G, E and the vectors of a planned
/// squeeze's f = G⁺(−w) + E s, so that a step allocates nothing once sized.
#[derive(Default)]
pub struct StepBuffers {
    /// The grip matrix of the last step, rebuilt only when G changes.
    pub grip: Option<GripMatrix>,
    /// The last step's solution, whose vectors the next one reuses.
    pub spare: Option<ForceSolution>,
    g: DMatrix<f64>,
    min_norm: crate::grasp::MinNormBuffers,
    e: DMatrix<f64>,
    offsets: Vec<usize>,
    s: DVector<f64>,
    es: DVector<f64>,
    gf: DVector<f64>,
}

impl StepBuffers {
    /// f = G⁺(−w) + E s for a planned squeeze `sq`, and the residual G f (the
    /// operations of `grip_map`, `squeeze_basis` and `min_norm_force`, in place).
    fn squeeze_force(
        &mut self,
        contacts: &[Contact],
        w: &Wrench,
        sq: &[f64],
        f: &mut DVector<f64>,
    ) -> Wrench {
        let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
        zeroed(&mut self.g, 6, n);
        self.offsets.clear();
        crate::grasp::fill_grip_map(contacts, &mut self.g, &mut self.offsets);
        crate::grasp::fill_squeeze_basis(contacts, &mut self.e);
        sized(f, n);
        if !crate::grasp::min_norm_force_into(&self.g, w, &mut self.min_norm, f) {
            f.copy_from(&GripMatrix::new(contacts).particular(w));
        }
        sized(&mut self.s, sq.len());
        self.s.copy_from_slice(sq);
        sized(&mut self.es, n);
        self.e.mul_to(&self.s, &mut self.es);
        for (x, e) in f.as_mut_slice().iter_mut().zip(self.es.as_slice()) {
            *x += e;
        }
        sized(&mut self.gf, 6);
        self.g.mul_to(f, &mut self.gf);
        Wrench::from_vector(&nalgebra::Vector6::from_column_slice(self.gf.as_slice())) + *w
    }
}

/// The load a force plan of `spec` is made for: the object's own load `own`
/// (gravity and loads, no environment) for a plan `optimal over` a task force
/// area, which is the environment's wrench already; the wrench as sensed,
/// `sensed`, for the others.
pub fn planning_load<'a>(spec: &ForceSpec, own: &'a Wrench, sensed: &'a Wrench) -> &'a Wrench {
    match spec {
        ForceSpec::OptimalOver { .. } => own,
        _ => sensed,
    }
}

/// Converts a checked force area to the grasp module's (SI, object frame).
pub fn force_area(area: &program::ForceArea) -> Result<ForceArea, RunError> {
    let mut fa = ForceArea::zero();
    for (i, c) in WrenchComponent::ALL.into_iter().enumerate() {
        let [lo, hi] = if i < 3 {
            area.force_n[i]
        } else {
            area.moment_n_m[i - 3]
        };
        fa = fa.with(c, lo, hi).map_err(|e| {
            RunError::new(
                RunCode::GraspArea,
                format!("force area `{}`: {e}", area.name),
                "write each interval as [lo, hi] with lo ≤ hi",
            )
            .at(area.span)
        })?;
    }
    Ok(fa)
}

fn stability_error(e: StabilityError, span: Span) -> RunError {
    // The search's own words (corner wrenches, λ) come after a plain sentence.
    let message = match &e {
        StabilityError::CornerNotCompensable { contact, best, required, .. }
        | StabilityError::NoCommonInternalForce { contact, best, required, .. } => format!(
            "no internal forces hold the object stably under every load of the force area: at best `{contact}` keeps {} N of the {} N stability asked for (search: {e})",
            sig(*best),
            sig(*required)
        ),
        _ => e.to_string(),
    };
    RunError::new(
        e.code(),
        message,
        "lower the required stability or security, add friction, or move the contacts",
    )
    .at(span)
}

/// How one move chooses its forces; state that lasts the move (the λ of an
/// interval search) lives here.
///
/// The stability and security searches and the interval search plan the internal
/// forces once, at the start of the move, as the paper's planner does (the Karlsruhe paper §7:
/// the force parameters are determined for the task, then executed); equilibrium
/// is kept exactly at every step by the G⁺(−w) part. The interpreter re-plans when
/// a contact would leave its friction cone.
#[derive(Debug)]
pub enum ForcePlan {
    /// f = G⁺(−w) + E s with fixed squeezes s.
    Squeeze(Vec<f64>),
    /// Least total normal force over exact cones, re-solved every step (the Karlsruhe paper §6);
    /// the solver is kept between steps.
    MinNormal(Box<MinNormalSolver>),
    /// Largest distance to the friction-pyramid faces, every step (the Karlsruhe paper §6).
    MaxMargin(Box<MaxMarginSolver>),
    /// The paper's Hooke–Jeeves search for the same margin, every step.
    HookeJeeves(usize),
    /// Stability search with minimum security Ω ≥ fraction · Ω_max.
    Stable(f64),
    /// Security search with minimum stability Ψ ≥ fraction · Ψ_max.
    Secure(f64),
}

/// The largest normal force of a grasp, required by the stability measures.
fn f_max(bounds: &Bounds, span: Span) -> Result<f64, RunError> {
    if bounds.max.is_finite() && bounds.max > 0.0 {
        Ok(bounds.max)
    } else {
        Err(RunError::new(
            RunCode::GraspUnbounded,
            "stability and security need a largest normal force",
            "add `normal_force <= 10 N` (or your hand's limit) to the grasp",
        )
        .at(span))
    }
}

impl ForcePlan {
    /// The plan for `spec` at the start of a move with contacts `contacts` and
    /// external wrench `w` (object frame). `areas` resolves `optimal over AREA`;
    /// `gripper` is the object's declared pose in the gripper frame of Barkat's
    /// model (the world), as `report forces with barkat` uses it.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        spec: &ForceSpec,
        contacts: &[Contact],
        w: &Wrench,
        bounds: &Bounds,
        limits: &[ContactLimits],
        areas: &[program::ForceArea],
        gripper: &Pose,
        span: Span,
    ) -> Result<Self, RunError> {
        refuse_sliding(contacts, Some(spec), span)?;
        match spec {
            ForceSpec::Internal { lambda_n } => {
                let (pairs, _) = squeeze_basis(contacts);
                if lambda_n.len() != pairs.len() {
                    return Err(RunError::new(
                        RunCode::GraspInternal,
                        format!(
                            "this grasp has {} contact pairs, so `internal` takes {} squeezes; {} given",
                            pairs.len(),
                            pairs.len(),
                            lambda_n.len()
                        ),
                        "give one squeezing force per contact pair: (1,2), (1,3), …, (2,3), …",
                    )
                    .at(span));
                }
                if contacts.iter().any(|c| c.model == ContactModel::P) {
                    return Err(RunError::new(
                        RunCode::GraspInternal,
                        "frictionless (P) contacts cannot squeeze along the lines between contacts",
                        "use PF or SF contacts, or let dexl choose the forces (`min_normal`)",
                    )
                    .at(span));
                }
                Ok(ForcePlan::Squeeze(lambda_n.clone()))
            }
            ForceSpec::Stable { min_security } => {
                let mut plan = ForcePlan::Stable(*min_security);
                Ok(ForcePlan::Squeeze(
                    plan.solve(contacts, w, bounds, &[], span)?.squeeze,
                ))
            }
            ForceSpec::Secure { min_stability } => {
                let mut plan = ForcePlan::Secure(*min_stability);
                Ok(ForcePlan::Squeeze(
                    plan.solve(contacts, w, bounds, &[], span)?.squeeze,
                ))
            }
            ForceSpec::OptimalOver {
                area,
                max_stability,
                accuracy,
            } => {
                let Some(a) = areas.get(area.index()) else {
                    return Err(RunError::new(
                        RunCode::NameUnknown,
                        format!("the program has no force area #{}", area.0),
                        "define it with `forces NAME { … }`",
                    )
                    .at(span));
                };
                if a.pending() {
                    return Err(RunError::new(
                        RunCode::SweepPending,
                        format!(
                            "force area `{}` is derived by a sweep that has not been run",
                            a.name
                        ),
                        "`dexl run FILE` and `dexl sweep FILE` run the sweep (or take it from the cache) before the script",
                    )
                    .at(span));
                }
                let grip = GripMatrix::new(contacts);
                let cones =
                    GraspCones::uniform(contacts, f_max(bounds, span)?, ConeShape::Circular)
                        .map_err(|e| stability_error(e, span))?;
                let polytope = TaskPolytope::from_area(&force_area(a)?).with_load(w);
                let params = IntervalSearchParams {
                    psi_max: *max_stability,
                    epsilon: accuracy.unwrap_or(IntervalSearchParams::default().epsilon),
                    ..Default::default()
                };
                let r = interval_search(&grip, &cones, &polytope, &params)
                    .map_err(|e| stability_error(e, span))?;
                let s = pair_squeezes(&grip, contacts, &r.lambda)
                    .map_err(|e| stability_error(e, span))?;
                Ok(ForcePlan::Squeeze(s.iter().map(|p| p.force).collect()))
            }
            ForceSpec::MinNormal => Ok(ForcePlan::MinNormal(Box::new(MinNormalSolver::new(
                MinNormalMethod::Auto,
            )))),
            ForceSpec::MaxMargin { method, facets } => Ok(match method {
                program::MarginMethod::Lp => {
                    ForcePlan::MaxMargin(Box::new(MaxMarginSolver::new(*facets as usize)))
                }
                program::MarginMethod::HookeJeeves => ForcePlan::HookeJeeves(*facets as usize),
            }),
            ForceSpec::Barkat {
                s_max,
                iterations,
                start,
            } => {
                // Barkat & Lallemand 1994 §3–4: the most secure forces of the hyperstatic
                // grasp with the paper's gripper, planned once per move like the other
                // searches, under the move's load and the grasp's normal bounds.
                let Some(problem) = barkat_problem(
                    contacts,
                    w,
                    limits,
                    s_max,
                    *iterations,
                    Vector3::zeros(),
                    gripper,
                ) else {
                    return Err(RunError::new(
                        RunCode::NotSupported,
                        "Barkat's hyperstatic model is for three PF fingertip contacts (Barkat & Lallemand 1994)",
                        "grasp with three PF contacts, or choose `min_normal` / `max_margin`",
                    )
                    .at(span));
                };
                let start: Option<Vec<Vector3<f64>>> = start.as_deref().map(|v| {
                    (0..3)
                        .map(|i| {
                            gripper.rotation * Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
                        })
                        .collect()
                });
                let sol = barkat::solve_from(&problem, start.as_deref()).map_err(|e| {
                    RunError::new(
                        e.code(),
                        e.to_string(),
                        "raise the securing limits or the normal-force bounds, or move the contacts",
                    )
                    .at(span)
                })?;
                let mut f = DVector::zeros(3 * contacts.len());
                for (i, (fs, c)) in sol.fingers.iter().zip(contacts).enumerate() {
                    let local =
                        c.frame.rotation.inverse() * (gripper.rotation.inverse() * fs.force.vector);
                    f.rows_mut(3 * i, 3).copy_from(&local);
                }
                Ok(ForcePlan::Squeeze(ForceSolution::new(contacts, f).squeeze))
            }
        }
    }

    /// The contact forces for contacts `contacts` under external wrench `w`, with
    /// per-contact normal bounds and joint torque limits `limits` (the optimisers
    /// respect them; the interpreter checks every method's result against them).
    pub fn solve(
        &mut self,
        contacts: &[Contact],
        w: &Wrench,
        bounds: &Bounds,
        limits: &[ContactLimits],
        span: Span,
    ) -> Result<ForceSolution, RunError> {
        let mut s = self.solve_in(
            &mut StepBuffers::default(),
            contacts,
            w,
            bounds,
            limits,
            span,
        )?;
        s.squeeze = squeeze_of(contacts, &s.f);
        Ok(s)
    }

    /// [`ForcePlan::solve`] in the step loop's buffers `buf`, kept from one call to
    /// the next (the grip matrix by [`GripMatrix::update`]: the same result,
    /// rebuilt only when G changes; the last solution's vectors, `buf.spare`,
    /// refilled). The solution's squeezes are left empty.
    pub fn solve_in(
        &mut self,
        buf: &mut StepBuffers,
        contacts: &[Contact],
        w: &Wrench,
        bounds: &Bounds,
        limits: &[ContactLimits],
        span: Span,
    ) -> Result<ForceSolution, RunError> {
        let mut reuse = buf.spare.take();
        if let ForcePlan::Squeeze(sq) = self {
            // The common case of a planned internal force: G⁺(−w) by a 6 × 6 solve.
            let mut f = reuse.as_mut().map_or_else(
                || DVector::zeros(0),
                |s| std::mem::replace(&mut s.f, DVector::zeros(0)),
            );
            let r = buf.squeeze_force(contacts, w, sq, &mut f);
            return equilibrium(contacts, f, &r, w, span, reuse);
        }
        let grip = &mut buf.grip;
        let grip: &GripMatrix = match grip {
            Some(g) => {
                g.update(contacts);
                g
            }
            None => grip.insert(GripMatrix::new(contacts)),
        };
        let gfo = |e: crate::grasp::GfoError| gfo_error(&e, contacts).at(span);
        let problem = GfoProblem {
            contacts,
            grip,
            limits,
            wrench: *w,
        };
        let f = match self {
            // Sliding contacts: kinetic friction fixes their forces' directions.
            ForcePlan::MinNormal(_) if kinetic::has_sliding(&problem) => {
                kinetic::min_normal_kinetic(&problem).map_err(gfo)?.f
            }
            ForcePlan::MinNormal(s) => s.solve(&problem).map_err(gfo)?.f,
            ForcePlan::MaxMargin(s) => match s.solve(&problem) {
                Ok(x) => x.f,
                // The pyramid is an inner approximation: ask the exact cones first.
                Err(GfoError::Infeasible { .. }) => {
                    confirm_with_exact_cones(&problem, s.facets, |n| {
                        MaxMarginSolver::new(n).solve(&problem)
                    })
                    .map_err(gfo)?
                    .0
                    .f
                }
                Err(e) => return Err(gfo(e)),
            },
            ForcePlan::HookeJeeves(facets) => {
                confirm_with_exact_cones(&problem, *facets, |n| {
                    hooke_jeeves(&problem, n, &HookeJeevesSettings::default())
                })
                .map_err(gfo)?
                .0
                .solution
                .f
            }
            ForcePlan::Squeeze(_) => unreachable!("solved above"),
            ForcePlan::Stable(frac) => {
                let cones =
                    GraspCones::uniform(contacts, f_max(bounds, span)?, ConeShape::Circular)
                        .map_err(|e| stability_error(e, span))?;
                stability_search(grip, &cones, w, *frac * cones.omega_max())
                    .map_err(|e| stability_error(e, span))?
                    .f
            }
            ForcePlan::Secure(frac) => {
                let cones =
                    GraspCones::uniform(contacts, f_max(bounds, span)?, ConeShape::Circular)
                        .map_err(|e| stability_error(e, span))?;
                let psi_max = cones
                    .cones
                    .iter()
                    .map(|c| c.max_stability())
                    .fold(f64::INFINITY, f64::min);
                security_search(grip, &cones, w, *frac * psi_max)
                    .map_err(|e| stability_error(e, span))?
                    .f
            }
        };
        let r = grip.residual(&f, w);
        equilibrium(contacts, f, &r, w, span, reuse)
    }
}

/// Refuses a grasp with a sliding contact (its force is kinetic friction on its
/// cone's boundary) where `spec` cannot hold it there: every force spec but
/// `min_normal`, and Montana's analysis (`spec` None), which is for contacts at
/// rest. The checker refuses the same with the same code.
pub fn refuse_sliding(
    contacts: &[Contact],
    spec: Option<&ForceSpec>,
    span: Span,
) -> Result<(), RunError> {
    let Some(c) = contacts.iter().find(|c| c.sliding.is_some()) else {
        return Ok(());
    };
    let (msg, help) = match spec {
        Some(ForceSpec::MinNormal) => return Ok(()),
        Some(other) => (
            format!(
                "contact `{}` slides, and `{}` cannot hold its force on the friction cone's boundary (kinetic friction)",
                c.name,
                other.word()
            ),
            "use `force min_normal` (the default) with sliding contacts",
        ),
        None => (
            format!(
                "contact `{}` slides, and Montana's stability analysis (`report grasp`) is for contacts that do not slide",
                c.name
            ),
            "report the grasp before a sliding grasp, or without `slips(velocity = …)`",
        ),
    };
    Err(RunError::new(RunCode::Sliding, msg, help).at(span))
}

/// Accepts `f` when its equilibrium residual `r` is within the tolerances of
/// [`balanced`]; otherwise says what stays unbalanced, in N and N·mm, and why.
fn equilibrium(
    contacts: &[Contact],
    f: DVector<f64>,
    r: &Wrench,
    w: &Wrench,
    span: Span,
    reuse: Option<ForceSolution>,
) -> Result<ForceSolution, RunError> {
    let (force_ok, moment_ok) = balanced_parts(contacts, r, w);
    if !(force_ok && moment_ok) {
        let rank = GripMatrix::new_qr(contacts).rank;
        let frictionless = contacts
            .iter()
            .all(|c| c.model == ContactModel::P || c.mu == 0.0);
        let no_torsion = contacts.iter().all(|c| c.model != ContactModel::SF);
        let help = if contacts.len() == 2
            && no_torsion
            && r.moment.norm() > r.force.norm() * grasp_size(contacts)
        {
            format!(
                "two point contacts cannot resist a moment about the line through `{}` and `{}`, whatever their friction: make them soft fingers (`SF … mu_torsion = 1 mm`) or add a third contact",
                contacts[0].name, contacts[1].name
            )
        } else if frictionless {
            "frictionless contacts push only along their normals: give them friction (`PF … mu = 0.5`) or add contacts whose normals oppose the load".to_string()
        } else {
            "the contacts cannot resist the load in this direction: add a contact or move them"
                .to_string()
        };
        return Err(RunError::new(
                RunCode::GraspEquilibrium,
                format!(
                    "the contacts cannot balance the object's load: {} (the load is {} N, {} N·mm; the grasp resists {rank} of 6 directions)",
                    // A part within its tolerance is balanced: its residual is
                    // rounding, not worth a figure.
                    match (force_ok, moment_ok) {
                        (false, false) => format!(
                            "{} N of force and {} N·mm of moment stay unbalanced",
                            sig(r.force.norm()),
                            sig(r.moment.norm() * 1e3)
                        ),
                        (false, true) => format!(
                            "{} N of force stays unbalanced (the moment balances)",
                            sig(r.force.norm())
                        ),
                        _ => format!(
                            "{} N·mm of moment stays unbalanced (the force balances)",
                            sig(r.moment.norm() * 1e3)
                        ),
                    },
                    sig(w.force.norm()),
                    sig(w.moment.norm() * 1e3),
                ),
                help,
            )
            .at(span));
    }
    Ok(ForceSolution::measured(contacts, f, reuse))
}

/// A force optimiser's failure in the script's terms: a plain sentence first
/// (which contact, which limit, by how much, in N, N·mm or N·m), the solver's
/// own words after it, and a help line for that cause.
pub(crate) fn gfo_error(e: &crate::grasp::GfoError, contacts: &[Contact]) -> RunError {
    use crate::grasp::{ConstraintKind as K, GfoError as E};
    const PLAIN: &str = "no contact forces hold the object within the friction cones, the normal force bounds and the joint torque limits";
    match e {
        E::Infeasible {
            contact,
            constraint,
            violation,
        } => {
            let c = contacts.iter().find(|c| &c.name == contact);
            let mu = c.map_or(f64::NAN, |c| c.mu);
            let (limit, amount, help) = match constraint {
                K::FrictionFace(_) | K::FrictionCone if mu == 0.0 => (
                    "its friction cone".to_string(),
                    format!("{} N", sig(*violation)),
                    format!("`{contact}` has μ = 0: no squeeze gives it a tangential force; give it friction (`mu = 0.5`) or place the contacts so that normal forces alone hold the object"),
                ),
                K::FrictionFace(_) | K::FrictionCone => (
                    "its friction cone".to_string(),
                    format!("{} N", sig(*violation)),
                    "add friction (a larger `mu`), raise the largest normal force, or move the contacts".to_string(),
                ),
                K::Torsion { .. } if c.is_some_and(|c| c.mu_torsion == 0.0) => (
                    "its torsional friction limit".to_string(),
                    format!("{} N·mm", sig(violation * 1e3)),
                    format!("`{contact}` has mu_torsion = 0: pressing harder cannot resist the moment about its normal; give it torsional friction (`mu_torsion = 1 mm`) or add a contact"),
                ),
                K::Torsion { .. } => (
                    "its torsional friction limit".to_string(),
                    format!("{} N·mm", sig(violation * 1e3)),
                    "raise `mu_torsion` or the largest normal force, or add a contact".to_string(),
                ),
                K::MinNormal => (
                    "its smallest normal force".to_string(),
                    format!("{} N", sig(*violation)),
                    "lower the grasp's smallest normal force (`normal_force in [lo, hi]`)".to_string(),
                ),
                K::MaxNormal => (
                    "the grasp's largest normal force".to_string(),
                    format!("{} N", sig(*violation)),
                    "raise the grasp's largest normal force (`normal_force <= …`) or add friction".to_string(),
                ),
                K::JointTorque { joint, .. } => (
                    format!("the torque limit of its joint {}", joint + 1),
                    format!("{} N·m", sig(*violation)),
                    "move the contacts so the fingers work with better leverage, or lighten the load".to_string(),
                ),
            };
            RunError::new(
                RunCode::GraspInfeasible,
                format!("{PLAIN}: at best `{contact}` is {amount} beyond {limit} (solver: {constraint})"),
                help,
            )
        }
        E::NotForceClosure { rank, residual } => RunError::new(
            RunCode::GraspInfeasible,
            format!("{PLAIN}: the contacts cannot balance the load at all ({} of it stays unbalanced; the grasp resists {rank} of 6 directions)", sig(*residual)),
            "add a contact, or contacts whose normals oppose the load",
        ),
        E::PyramidInfeasible { .. } => RunError::new(
            RunCode::GraspInfeasible,
            format!("{PLAIN} with any margin: {e}"),
            "raise the largest normal force or add friction: the exact cones hold the object only with forces on their boundary",
        ),
        E::Unbounded => RunError::new(
            RunCode::GraspInfeasible,
            "the largest friction margin is unbounded: squeezing harder always helps without a largest normal force",
            "give the grasp a largest normal force (`normal_force <= 10 N`)",
        ),
        E::BadInput { contact, reason } => RunError::new(
            RunCode::GraspInfeasible,
            format!("the forces of contact `{contact}` cannot be computed: {reason}"),
            "check the contact's model and friction",
        ),
        E::Solver { status } => RunError::new(
            RunCode::GraspInfeasible,
            format!("the force optimiser did not reach a solution ({status})"),
            "try another force spec (`max_margin`, `internal (…)`), or move the contacts",
        ),
    }
}

/// A value with four significant digits, in plain decimals where it reads well.
fn sig(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&v.abs()) {
        let d = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.d$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The securing bounds of the paper's gripper (C1 prismatic, C2 and C3 revolute):
/// three in joint order, or one bounding every joint of its dimension (a force the
/// prismatic joint, a moment the revolute ones); +∞ where none applies.
pub fn securing_bounds(s_max: &[Effort]) -> [f64; 3] {
    let inf = f64::INFINITY;
    let v = |e: &Effort| match *e {
        Effort::Force(v) | Effort::Moment(v) => v,
    };
    match s_max {
        [Effort::Force(f)] => [*f, inf, inf],
        [Effort::Moment(m)] => [inf, *m, *m],
        [a, b, c] => [v(a), v(b), v(c)],
        _ => [inf; 3],
    }
}

/// Barkat & Lallemand's securing problem (Barkat & Lallemand 1994 §3–4) for three PF
/// contacts held by the paper's gripper: the whole external wrench `w` (object frame,
/// about its origin) as the load, the normal bounds of `limits`, the securing
/// limits `s_max` ([`securing_bounds`]), at most `iterations` optimisation steps,
/// `com` (object frame) the reference point of the object displacement, and
/// `gripper_from_object` the object's pose in the gripper frame R (the world, the
/// hand's base frame, as the object is declared): the paper's gripper has its
/// joints at fixed places of R, so the contacts, G and the load are expressed in
/// R. The solution's forces are then in R. `None` for any other grasp.
pub fn barkat_problem(
    contacts: &[Contact],
    w: &Wrench,
    limits: &[ContactLimits],
    s_max: &[Effort],
    iterations: Option<u32>,
    com: Vector3<f64>,
    gripper_from_object: &Pose,
) -> Option<BarkatProblem> {
    if contacts.len() != 3 || contacts.iter().any(|c| c.model != ContactModel::PF) {
        return None;
    }
    let to_r = gripper_from_object;
    let bc: Vec<BarkatContact> = contacts
        .iter()
        .map(|c| BarkatContact {
            point: to_r.transform_point(&c.point().into()).coords,
            normal: to_r.rotation * c.normal(),
            mu: c.mu,
        })
        .collect();
    let model = barkat::lms::gripper(&[bc[0], bc[1], bc[2]], securing_bounds(s_max));
    let com = to_r.transform_point(&com.into()).coords;
    let mut problem = BarkatProblem::new(bc, com, Vector3::zeros(), model);
    problem.max_iterations = iterations.map(|n| n as usize);
    problem.load = w.transform(to_r);
    problem.min_normal = (1e-3 * w.force.norm()).max(1e-9);
    problem.normal_limits = (0..contacts.len())
        .map(|i| {
            limits
                .get(i)
                .map_or([0.0, f64::INFINITY], |l| [l.f_min, l.f_max])
        })
        .collect();
    Some(problem)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A securing bound bounds the joints of its own dimension (Barkat & Lallemand 1994
    /// §4: S1 in N for the sliding C1, S2 and S3 in N·m for the turning C2, C3):
    /// `s_max = 0.15 N*m` leaves C1 unbounded instead of bounding it to "0.15".
    #[test]
    fn securing_bounds_have_their_joints_dimension() {
        let inf = f64::INFINITY;
        assert_eq!(securing_bounds(&[Effort::Moment(0.15)]), [inf, 0.15, 0.15]);
        assert_eq!(securing_bounds(&[Effort::Force(10.0)]), [10.0, inf, inf]);
        assert_eq!(
            securing_bounds(&[
                Effort::Force(8.0),
                Effort::Moment(0.29),
                Effort::Moment(0.29)
            ]),
            [8.0, 0.29, 0.29]
        );
        assert_eq!(securing_bounds(&[]), [inf; 3]);
    }
}
