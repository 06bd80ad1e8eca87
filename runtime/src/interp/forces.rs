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
use crate::grasp::{
    confirm_with_exact_cones, grip_map, hooke_jeeves, interval_search, min_norm_force,
    pair_squeezes, security_search, squeeze_basis, stability_search, ConeShape, ContactLimits,
    ForceArea, GfoError, GfoProblem, GraspCones, GripMatrix, HookeJeevesSettings,
    IntervalSearchParams, MaxMarginSolver, MinNormalMethod, MinNormalSolver, StabilityError,
    TaskPolytope, WrenchComponent,
};
use crate::math::Wrench;
use dexl_lang::program::{self, Bounds, Effort, ForceSpec, Span};
use dexl_lang::run_error::RunCode;
use nalgebra::{DVector, Vector3};

/// Relative equilibrium residual |G f + w| / |w| every solution must reach.
pub const EQUILIBRIUM_TOL: f64 = 1e-9;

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
        let mut forces = Vec::with_capacity(contacts.len());
        let mut moments = Vec::with_capacity(contacts.len());
        let mut normal = Vec::with_capacity(contacts.len());
        let mut tangential = Vec::with_capacity(contacts.len());
        let mut margin = Vec::with_capacity(contacts.len());
        let mut k = 0;
        for c in contacts {
            let fi = &f.as_slice()[k..k + c.model.dof()];
            let (fn_, ft, _) = c.model.split(fi);
            forces.push(c.force_vector(fi));
            moments.push(match c.model {
                ContactModel::SF => c.frame.rotation * Vector3::new(0.0, 0.0, fi[3]),
                _ => Vector3::zeros(),
            });
            normal.push(fn_);
            tangential.push(ft);
            margin.push(c.friction_margin(fi));
            k += c.model.dof();
        }
        let (_, e) = squeeze_basis(contacts);
        let squeeze = e
            .svd(true, true)
            .solve(&f, 1e-12)
            .map(|x| x.iter().copied().collect())
            .unwrap_or_default();
        Self {
            f,
            forces,
            moments,
            normal,
            tangential,
            margin,
            squeeze,
        }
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
    RunError::new(
        e.code(),
        e.to_string(),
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
    /// external wrench `w` (object frame). `areas` resolves `optimal over AREA`.
    pub fn new(
        spec: &ForceSpec,
        contacts: &[Contact],
        w: &Wrench,
        bounds: &Bounds,
        limits: &[ContactLimits],
        areas: &[program::ForceArea],
        span: Span,
    ) -> Result<Self, RunError> {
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
            ForceSpec::Barkat { s_max, iterations } => {
                // Barkat & Lallemand 1994 §3–4: the most secure forces of the hyperstatic
                // grasp with the paper's gripper, planned once per move like the other
                // searches, under the move's load and the grasp's normal bounds.
                let Some(problem) =
                    barkat_problem(contacts, w, limits, s_max, *iterations, Vector3::zeros())
                else {
                    return Err(RunError::new(
                        RunCode::NotSupported,
                        "Barkat's hyperstatic model is for three PF fingertip contacts (Barkat & Lallemand 1994)",
                        "grasp with three PF contacts, or choose `min_normal` / `max_margin`",
                    )
                    .at(span));
                };
                let sol = barkat::solve(&problem).map_err(|e| {
                    RunError::new(
                        e.code(),
                        e.to_string(),
                        "raise the securing limits or the normal-force bounds, or move the contacts",
                    )
                    .at(span)
                })?;
                let mut f = DVector::zeros(3 * contacts.len());
                for (i, (fs, c)) in sol.fingers.iter().zip(contacts).enumerate() {
                    let local = c.frame.rotation.inverse() * fs.force.vector;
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
        if let ForcePlan::Squeeze(sq) = self {
            // The common case of a planned internal force: G⁺(−w) by a 6 × 6 solve.
            let (g, _) = grip_map(contacts);
            let (_, e) = squeeze_basis(contacts);
            let particular =
                min_norm_force(&g, w).unwrap_or_else(|| GripMatrix::new(contacts).particular(w));
            let f = particular + e * DVector::from_column_slice(sq);
            let r = (&g * &f + DVector::from_column_slice(w.to_vector().as_slice())).norm();
            return equilibrium(contacts, f, r, w, span);
        }
        let grip = GripMatrix::new(contacts);
        let gfo = |e: crate::grasp::GfoError| {
            RunError::new(
                RunCode::GraspInfeasible,
                e.to_string(),
                "no contact forces hold the object within the cones, bounds and torque limits: raise the normal force bound, add friction, or move the contacts",
            )
            .at(span)
        };
        let problem = GfoProblem {
            contacts,
            grip: &grip,
            limits,
            wrench: *w,
        };
        let f = match self {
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
                stability_search(&grip, &cones, w, *frac * cones.omega_max())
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
                security_search(&grip, &cones, w, *frac * psi_max)
                    .map_err(|e| stability_error(e, span))?
                    .f
            }
        };
        let r = grip.residual(&f, w).norm();
        equilibrium(contacts, f, r, w, span)
    }
}

/// Accepts `f` when its equilibrium residual `r` is within [`EQUILIBRIUM_TOL`] of |w|.
fn equilibrium(
    contacts: &[Contact],
    f: DVector<f64>,
    r: f64,
    w: &Wrench,
    span: Span,
) -> Result<ForceSolution, RunError> {
    if r > EQUILIBRIUM_TOL * w.norm().max(1e-12) + 1e-12 {
        let rank = GripMatrix::new(contacts).rank;
        return Err(RunError::new(
                RunCode::GraspEquilibrium,
                format!(
                    "the contacts cannot balance the object's load: {r:.3e} of {:.3e} N remains (G has rank {})",
                    w.norm(),
                    rank
                ),
                "the grasp cannot resist this wrench: add a contact or friction",
            )
            .at(span));
    }
    Ok(ForceSolution::new(contacts, f))
}

/// The script name of a force spec, for messages.
pub fn spec_name(spec: &ForceSpec) -> &'static str {
    match spec {
        ForceSpec::Internal { .. } => "internal",
        ForceSpec::MinNormal => "min_normal",
        ForceSpec::MaxMargin { .. } => "max_margin",
        ForceSpec::Stable { .. } => "stable",
        ForceSpec::Secure { .. } => "secure",
        ForceSpec::OptimalOver { .. } => "optimal over",
        ForceSpec::Barkat { .. } => "barkat",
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
/// `com` the reference point of the object displacement. `None` for any other grasp.
pub fn barkat_problem(
    contacts: &[Contact],
    w: &Wrench,
    limits: &[ContactLimits],
    s_max: &[Effort],
    iterations: Option<u32>,
    com: Vector3<f64>,
) -> Option<BarkatProblem> {
    if contacts.len() != 3 || contacts.iter().any(|c| c.model != ContactModel::PF) {
        return None;
    }
    let bc: Vec<BarkatContact> = contacts
        .iter()
        .map(|c| BarkatContact {
            point: c.point(),
            normal: c.normal(),
            mu: c.mu,
        })
        .collect();
    let model = barkat::lms::gripper(&[bc[0], bc[1], bc[2]], securing_bounds(s_max));
    let mut problem = BarkatProblem::new(bc, com, Vector3::zeros(), model);
    problem.max_iterations = iterations.map(|n| n as usize);
    problem.load = *w;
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
