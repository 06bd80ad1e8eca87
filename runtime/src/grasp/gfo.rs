//! Grasp force optimisation (the Karlsruhe paper §6, docs/design.md §4): the problem data shared by
//! every method (contacts, G, N, external wrench w, normal bounds, joint torque
//! limits), the linear constraint system `H f ≥ g` of the Karlsruhe paper §6.1–6.2 (friction
//! pyramids, bounds, torque limits) and its λ-space form `H N λ ≥ g − H G⁺(−w)`,
//! the result types ([`GfoSolution`], [`ContactSolution`]) and the error enum.
//!
//! Symbols kept from the papers: G (grip matrix), N (null matrix), λ (internal-force
//! parameters), f = G⁺(−w) + Nλ, H, g, μ (Coulomb), γ (torsional, SF), τ = Jᵀf.
//! Contact forces are in contact-frame components (`(f_x, f_y, f_n)`, SF adds m_n,
//! P has only f_n), z = inward normal.

use crate::contact::{Contact, ContactForce, ContactModel};
use crate::grasp::GripMatrix;
use crate::math::buffers::sized;
use crate::math::Wrench;
use nalgebra::{DMatrix, DVector};

/// Joint-torque limit of the finger that makes one contact: `|J_iᵀ f_i| ≤ τ_max`
/// componentwise (the Karlsruhe paper §6.1).
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueLimit {
    /// `J_iᵀ` restricted to this contact: joints × dof_i, mapping the contact-frame
    /// force components to joint torques (N·m per N).
    pub jt: DMatrix<f64>,
    /// Largest admissible |τ_j| per joint (N·m), > 0.
    pub tau_max: DVector<f64>,
}

/// Bounds on one contact's force.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLimits {
    /// Smallest normal force (N), ≥ 0.
    pub f_min: f64,
    /// Largest normal force (N), `f64::INFINITY` for none.
    pub f_max: f64,
    /// The finger's joint-torque limit, if any.
    pub torque: Option<TorqueLimit>,
}

impl Default for ContactLimits {
    fn default() -> Self {
        Self {
            f_min: 0.0,
            f_max: f64::INFINITY,
            torque: None,
        }
    }
}

/// One grasp force optimisation problem: the contacts, their grip matrix, the
/// limits per contact and the external wrench w (`G f + w = 0`).
#[derive(Debug, Clone, Copy)]
pub struct GfoProblem<'a> {
    /// The contacts, in the column order of `grip`.
    pub contacts: &'a [Contact],
    /// `GripMatrix::new(contacts)`.
    pub grip: &'a GripMatrix,
    /// One entry per contact.
    pub limits: &'a [ContactLimits],
    /// External wrench on the object (object frame, about its origin).
    pub wrench: Wrench,
}

impl GfoProblem<'_> {
    /// Σ f_n of the stacked contact force `f` (the `min_normal` objective).
    pub fn normal_sum(&self, f: &[f64]) -> f64 {
        self.contacts
            .iter()
            .enumerate()
            .map(|(i, c)| f[self.grip.offsets[i] + c.model.normal_index()])
            .sum()
    }
}

/// Which constraint a row of `H f ≥ g` (or an exact cone) stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// Facet `k` of the friction pyramid (PF/SF).
    FrictionFace(usize),
    /// The exact Coulomb cone `|f_t| ≤ μ f_n`.
    FrictionCone,
    /// Torsional friction `|m_n| ≤ γ f_n` (SF), `upper` for `m_n ≤ γ f_n`.
    Torsion {
        /// True for the `+m_n` side.
        upper: bool,
    },
    /// `f_n ≥ f_min` (the cone's bottom face).
    MinNormal,
    /// `f_n ≤ f_max`.
    MaxNormal,
    /// `|τ_j| ≤ τ_max,j` of joint `joint`; `upper` for `τ_j ≤ τ_max`.
    JointTorque {
        /// Joint index within the finger.
        joint: usize,
        /// True for the `+τ_max` side.
        upper: bool,
    },
}

impl std::fmt::Display for ConstraintKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConstraintKind::FrictionFace(k) => write!(f, "friction pyramid face {k}"),
            ConstraintKind::FrictionCone => write!(f, "friction cone"),
            ConstraintKind::Torsion { upper } => {
                write!(f, "torsional friction ({})", if *upper { "+" } else { "−" })
            }
            ConstraintKind::MinNormal => write!(f, "minimum normal force"),
            ConstraintKind::MaxNormal => write!(f, "maximum normal force"),
            ConstraintKind::JointTorque { joint, upper } => write!(
                f,
                "joint {joint} torque limit ({})",
                if *upper { "+" } else { "−" }
            ),
        }
    }
}

/// Why a grasp force could not be computed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GfoError {
    /// The input is malformed (dimension mismatch, negative μ, f_min > f_max …).
    BadInput {
        /// The contact concerned (empty when global).
        contact: String,
        /// What is wrong.
        reason: String,
    },
    /// No force satisfies the constraints. `contact` and `constraint` name the
    /// constraint that stays most violated at the best compromise (the Chebyshev
    /// point, margin capped at 1 N, of the circumscribed pyramids' LP, or of the
    /// inscribed pyramids' where the circumscribed ones admit a force; for the
    /// max-margin method its own pyramid's), `violation` by how much, in the
    /// constraint's own units (N for forces, N·m for torques).
    Infeasible {
        /// Contact (finger) name.
        contact: String,
        /// The violated constraint.
        constraint: ConstraintKind,
        /// Amount of violation (> 0).
        violation: f64,
    },
    /// The external wrench is outside the range of G: no contact force balances
    /// it whatever the cones (the grasp does not have full rank in that direction).
    NotForceClosure {
        /// Rank of G.
        rank: usize,
        /// |G G⁺ w − w|, the unbalanced part of w.
        residual: f64,
    },
    /// The `facets`-sided friction pyramids (inner approximations of the cones)
    /// admit no force, nor do finer ones up to `tried` facets, though the exact
    /// cones do: the admissible forces lie on the cones' boundary.
    PyramidInfeasible {
        /// The pyramid asked for.
        facets: usize,
        /// The finest pyramid tried.
        tried: usize,
    },
    /// The margin is unbounded: without `f_max` or torque limits, squeezing harder
    /// always increases it (the Karlsruhe paper assumes `f_max`).
    Unbounded,
    /// The numerical solver gave up.
    Solver {
        /// The solver's own status.
        status: String,
    },
}

impl std::fmt::Display for GfoError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GfoError::BadInput { contact, reason } => {
                write!(f, "bad grasp-force input at contact `{contact}`: {reason}")
            }
            GfoError::Infeasible {
                contact,
                constraint,
                violation,
            } => write!(
                f,
                "no admissible grasp force: contact `{contact}` violates its {constraint} by {violation:.3e}"
            ),
            GfoError::NotForceClosure { rank, residual } => write!(
                f,
                "the external wrench cannot be balanced: rank G = {rank}, unbalanced part {residual:.3e}"
            ),
            GfoError::PyramidInfeasible { facets, tried } => write!(
                f,
                "infeasible with the {facets}-facet friction pyramid and finer ones up to {tried} facets, though the exact friction cones admit a force: every admissible force lies on a cone's boundary, where the margin is zero"
            ),
            GfoError::Unbounded => write!(
                f,
                "the force margin is unbounded: give f_max or joint torque limits"
            ),
            GfoError::Solver { status } => write!(f, "the solver failed: {status}"),
        }
    }
}

impl std::error::Error for GfoError {}

/// Which method produced a [`GfoSolution`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GfoMethod {
    /// min Σ f_n, exact cones, barrier method in λ-space.
    MinNormalBarrier,
    /// min Σ f_n, exact cones, primal–dual interior point in λ-space (fast path).
    MinNormalPrimalDual,
    /// min Σ f_n, exact cones, clarabel SOCP.
    MinNormalClarabel,
    /// max margin, Chebyshev-centre LP by the dense simplex.
    MaxMarginLp,
    /// max margin by the paper's Hooke–Jeeves search.
    HookeJeeves,
}

/// How well a method converged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// Converged to the optimum within the method's tolerance.
    Optimal,
    /// Stopped at a feasible point short of the optimum (Hooke–Jeeves).
    StoppedShort,
}

/// The outcome at one contact: its force and how much of its finger's joint
/// torque limits it uses.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSolution {
    /// Contact (finger) name.
    pub name: String,
    /// The force, in the object frame, with its reserve to the exact cone.
    pub force: ContactForce,
    /// max_j |τ_j| / τ_max,j over the finger's joints (0 without torque limits).
    pub torque_use: f64,
}

/// A grasp force: `f = G⁺(−w) + N λ` with per-contact detail.
#[derive(Debug, Clone, PartialEq)]
pub struct GfoSolution {
    /// Stacked contact-frame components, in contact order (n).
    pub f: DVector<f64>,
    /// Per contact.
    pub contacts: Vec<ContactSolution>,
    /// Internal-force parameters λ (dim ker G).
    pub lambda: DVector<f64>,
    /// The method's objective: Σ f_n (min_normal) or the margin d (max_margin).
    pub objective: f64,
    /// Smallest `cone_margin` over the contacts (N).
    pub cone_margin: f64,
    /// Method used.
    pub method: GfoMethod,
    /// Convergence.
    pub status: SolveStatus,
}

impl GfoSolution {
    /// An empty solution, to be filled by the `solve_into` methods.
    pub fn empty() -> Self {
        Self {
            f: DVector::zeros(0),
            contacts: Vec::new(),
            lambda: DVector::zeros(0),
            objective: f64::NAN,
            cone_margin: f64::NAN,
            method: GfoMethod::MinNormalBarrier,
            status: SolveStatus::Optimal,
        }
    }

    /// Assembles the per-contact report of `f` (λ = Nᵀ(f − G⁺(−w))).
    pub fn from_force(
        p: &GfoProblem<'_>,
        f: DVector<f64>,
        objective: f64,
        method: GfoMethod,
        status: SolveStatus,
    ) -> Self {
        let particular = p.grip.particular(&p.wrench);
        let lambda = p.grip.null.transpose() * (&f - particular);
        let mut out = Self::empty();
        out.fill(
            p,
            f.as_slice(),
            lambda.as_slice(),
            objective,
            method,
            status,
        );
        out
    }

    /// Overwrites `self` with the report of `f` and `λ`, reusing its buffers:
    /// no allocation when the sizes and contact names fit the previous ones.
    pub(crate) fn fill(
        &mut self,
        p: &GfoProblem<'_>,
        f: &[f64],
        lambda: &[f64],
        objective: f64,
        method: GfoMethod,
        status: SolveStatus,
    ) {
        sized(&mut self.f, f.len());
        self.f.copy_from_slice(f);
        sized(&mut self.lambda, lambda.len());
        self.lambda.copy_from_slice(lambda);
        self.contacts.truncate(p.contacts.len());
        let mut cone_margin = f64::INFINITY;
        for (i, c) in p.contacts.iter().enumerate() {
            let off = p.grip.offsets[i];
            let fi = &f[off..off + c.model.dof()];
            let force = ContactForce::new(c, fi);
            let torque_use = torque_use(&p.limits[i], fi);
            cone_margin = cone_margin.min(force.cone_margin);
            match self.contacts.get_mut(i) {
                Some(slot) => {
                    // In a step loop the names are those of the last solve.
                    if slot.name != c.name {
                        slot.name.clone_from(&c.name);
                    }
                    slot.force = force;
                    slot.torque_use = torque_use;
                }
                None => self.contacts.push(ContactSolution {
                    name: c.name.clone(),
                    force,
                    torque_use,
                }),
            }
        }
        self.objective = objective;
        self.cone_margin = cone_margin;
        self.method = method;
        self.status = status;
    }
}

/// max_j |τ_j| / τ_max,j of the components `fi` under the finger's torque limit.
fn torque_use(lim: &ContactLimits, fi: &[f64]) -> f64 {
    lim.torque.as_ref().map_or(0.0, |t| {
        (0..t.jt.nrows())
            .map(|j| {
                let tau: f64 = (0..t.jt.ncols()).map(|k| t.jt[(j, k)] * fi[k]).sum();
                tau.abs() / t.tau_max[j]
            })
            .fold(0.0, f64::max)
    })
}

/// Checks the problem's dimensions and numbers.
pub(crate) fn validate(p: &GfoProblem<'_>) -> Result<(), GfoError> {
    let bad = |contact: &str, reason: String| GfoError::BadInput {
        contact: contact.to_string(),
        reason,
    };
    if p.limits.len() != p.contacts.len() {
        return Err(bad(
            "",
            format!(
                "{} limits for {} contacts",
                p.limits.len(),
                p.contacts.len()
            ),
        ));
    }
    if p.grip.offsets.len() != p.contacts.len() {
        return Err(bad("", "grip matrix built for other contacts".to_string()));
    }
    if !p.wrench.to_vector().iter().all(|v| v.is_finite()) {
        return Err(bad("", "external wrench is not finite".to_string()));
    }
    for (c, l) in p.contacts.iter().zip(p.limits) {
        if !(c.mu >= 0.0 && c.mu.is_finite()) {
            return Err(bad(&c.name, format!("friction coefficient μ = {}", c.mu)));
        }
        if c.model == ContactModel::SF && !(c.mu_torsion >= 0.0 && c.mu_torsion.is_finite()) {
            return Err(bad(
                &c.name,
                format!("torsional coefficient γ = {}", c.mu_torsion),
            ));
        }
        if !(l.f_min >= 0.0 && l.f_min.is_finite()) || l.f_max.is_nan() || l.f_max < l.f_min {
            return Err(bad(
                &c.name,
                format!("normal bounds [{}, {}] N", l.f_min, l.f_max),
            ));
        }
        if let Some(t) = &l.torque {
            if t.jt.ncols() != c.model.dof() || t.jt.nrows() != t.tau_max.len() {
                return Err(bad(
                    &c.name,
                    format!(
                        "Jᵀ is {}×{}, τ_max has {} entries, contact has {} force components",
                        t.jt.nrows(),
                        t.jt.ncols(),
                        t.tau_max.len(),
                        c.model.dof()
                    ),
                ));
            }
            if let Some(j) = t.tau_max.iter().position(|v| v.is_nan() || *v <= 0.0) {
                return Err(bad(
                    &c.name,
                    format!("τ_max of joint {j} is {}", t.tau_max[j]),
                ));
            }
            if !t.jt.iter().all(|v| v.is_finite()) {
                return Err(bad(&c.name, "Jᵀ is not finite".to_string()));
            }
        }
    }
    Ok(())
}

/// Writes f₀ = G⁺(−w) into `f0` (no allocation once sized) and checks that w lies
/// in the range of G.
pub(crate) fn particular_checked(p: &GfoProblem<'_>, f0: &mut Vec<f64>) -> Result<(), GfoError> {
    let w = p.wrench.to_vector();
    let (pinv, g) = (&p.grip.pinv, &p.grip.g);
    let n = pinv.nrows();
    // G⁺ w and G f₀ summed column by column (contiguous in the column-major
    // matrices), each entry's terms in the order of its row.
    f0.clear();
    f0.resize(n, 0.0);
    for (col, wj) in pinv.as_slice().chunks_exact(n).zip(w.iter()) {
        for (s, pij) in f0.iter_mut().zip(col) {
            *s += pij * wj;
        }
    }
    for s in f0.iter_mut() {
        *s = -*s;
    }
    // G has the wrench's six rows: a column as one fixed-size block.
    let mut gf = [0.0; 6];
    for (col, fj) in g.as_slice().chunks_exact(6).zip(f0.iter()) {
        let col: &[f64; 6] = col.try_into().expect("a column of six rows");
        for (s, gij) in gf.iter_mut().zip(col) {
            *s += gij * fj;
        }
    }
    let mut r2 = 0.0;
    for (wi, s) in w.iter().zip(&gf) {
        let ri = wi + s;
        r2 += ri * ri;
    }
    let residual = r2.sqrt();
    if residual > 1e-9 * (1.0 + p.wrench.norm()) {
        return Err(GfoError::NotForceClosure {
            rank: p.grip.rank,
            residual,
        });
    }
    Ok(())
}

/// A bound B on ‖λ‖ over the feasible set, from the normal bounds: with N
/// orthonormal, ‖λ‖ = ‖N λ‖ = ‖f − f₀‖ ≤ ‖f₀‖ + Σ_i ‖f_i‖, and in its cone (and
/// torsion range) a contact's force has ‖f_i‖ ≤ f_max √(1 + μ² + γ²) (μ = 0 for
/// P, γ = 0 but for SF). ∞ when some f_max is. The infeasibility certificates
/// of the primal–dual path and of the circumscribed-pyramid LP need it.
pub(crate) fn lambda_bound(p: &GfoProblem<'_>, f0: &[f64]) -> f64 {
    let f0_norm = f0.iter().map(|v| v * v).sum::<f64>().sqrt();
    f0_norm
        + p.contacts
            .iter()
            .zip(p.limits)
            .map(|(ct, lim)| {
                let g = if ct.model == ContactModel::SF {
                    ct.mu_torsion
                } else {
                    0.0
                };
                let mu = if ct.model == ContactModel::P {
                    0.0
                } else {
                    ct.mu
                };
                lim.f_max * (1.0 + mu * mu + g * g).sqrt()
            })
            .sum::<f64>()
}

/// One row `h · f_i ≥ g` of `H f ≥ g`, acting on the components of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    /// Contact index.
    pub contact: usize,
    /// What the row means.
    pub kind: ConstraintKind,
    /// Coefficients on the contact's components (first `dof` used).
    pub h: [f64; 4],
    /// Right-hand side.
    pub g: f64,
}

/// The friction pyramids [`build_rows`] writes, with their number of facets n.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pyramids {
    /// None: the friction faces are left out (the barrier method treats the
    /// exact cones itself).
    None,
    /// Inscribed in the Coulomb cones: faces `cos θ_k f_x + sin θ_k f_y ≤
    /// μ cos(π/n) f_n`, θ_k = 2πk/n (n = 4 gives the Karlsruhe paper's μ/√2).
    Inscribed(usize),
    /// Circumscribed about them: the same directions u_k with the
    /// coefficient μ ‖u_k‖ (μ to rounding, so that each face holds on the
    /// exact cone however u_k was rounded; [`crate::grasp::certificate`]).
    Circumscribed(usize),
}

/// Appends the rows of `H f ≥ g` (the Karlsruhe paper §6.1): the friction
/// pyramids `pyramids` asks for, SF torsion, normal bounds, joint torque
/// limits.
pub(crate) fn build_rows(p: &GfoProblem<'_>, pyramids: Pyramids, rows: &mut Vec<Row>) {
    rows.clear();
    let (facets, circumscribed) = match pyramids {
        Pyramids::None => (0, false),
        Pyramids::Inscribed(n) => (n, false),
        Pyramids::Circumscribed(n) => (n, true),
    };
    for (i, (c, l)) in p.contacts.iter().zip(p.limits).enumerate() {
        let ni = c.model.normal_index();
        let unit = |k: usize, s: f64| {
            let mut h = [0.0; 4];
            h[k] = s;
            h
        };
        if facets > 0 {
            for (k, h) in c.model.friction_pyramid_rows(c.mu, facets).enumerate() {
                let mut h = h.dense();
                if circumscribed {
                    // ‖u_k‖ as a plain square root: the directions have unit
                    // length to rounding, where `hypot`'s guard against
                    // overflow buys nothing.
                    h[ni] = c.mu * (h[0] * h[0] + h[1] * h[1]).sqrt();
                }
                rows.push(Row {
                    contact: i,
                    kind: ConstraintKind::FrictionFace(k),
                    h,
                    g: 0.0,
                });
            }
        }
        if let Some(torsion) = c.model.torsion_rows(c.mu_torsion) {
            for (h, upper) in torsion.into_iter().zip([true, false]) {
                rows.push(Row {
                    contact: i,
                    kind: ConstraintKind::Torsion { upper },
                    h: h.dense(),
                    g: 0.0,
                });
            }
        }
        if facets > 0 || c.model == ContactModel::P || l.f_min > 0.0 {
            rows.push(Row {
                contact: i,
                kind: ConstraintKind::MinNormal,
                h: unit(ni, 1.0),
                g: l.f_min,
            });
        }
        if l.f_max.is_finite() {
            rows.push(Row {
                contact: i,
                kind: ConstraintKind::MaxNormal,
                h: unit(ni, -1.0),
                g: -l.f_max,
            });
        }
        if let Some(t) = &l.torque {
            for j in 0..t.jt.nrows() {
                for upper in [true, false] {
                    let s = if upper { -1.0 } else { 1.0 };
                    let mut h = [0.0; 4];
                    for (k, hk) in h.iter_mut().enumerate().take(c.model.dof()) {
                        *hk = s * t.jt[(j, k)];
                    }
                    rows.push(Row {
                        contact: i,
                        kind: ConstraintKind::JointTorque { joint: j, upper },
                        h,
                        g: -t.tau_max[j],
                    });
                }
            }
        }
    }
}

/// The λ-space form of the rows: `a_k · λ + c_k ≥ 0` with
/// `a_k = h_k N_i` and `c_k = h_k f₀,i − g_k` (row k of `H N λ ≥ g − H f₀`).
/// `null_rm` is N row-major (n × L, see [`null_row_major`]). Writes `a`
/// row-major (rows × L) and `c`, sized here.
pub(crate) fn lambda_rows(
    p: &GfoProblem<'_>,
    rows: &[Row],
    f0: &[f64],
    null_rm: &[f64],
    a: &mut Vec<f64>,
    c: &mut Vec<f64>,
) {
    let l = p.grip.null.ncols();
    a.clear();
    a.resize(rows.len() * l, 0.0);
    c.clear();
    c.resize(rows.len(), 0.0);
    if l == 0 {
        for (r, ck) in rows.iter().zip(c.iter_mut()) {
            let off = p.grip.offsets[r.contact];
            let dof = p.contacts[r.contact].model.dof();
            *ck = r.h[..dof]
                .iter()
                .zip(&f0[off..off + dof])
                .fold(-r.g, |s, (h, f)| s + h * f);
        }
        return;
    }
    // Up to L = 6 with L a constant (each row's λ-part summed on the stack,
    // the contact's blocks of f₀ and N copied once per run of its rows); as a
    // run-time value beyond.
    match l {
        1 => lambda_rows_fixed::<1>(p, rows, f0, null_rm, a, c),
        2 => lambda_rows_fixed::<2>(p, rows, f0, null_rm, a, c),
        3 => lambda_rows_fixed::<3>(p, rows, f0, null_rm, a, c),
        4 => lambda_rows_fixed::<4>(p, rows, f0, null_rm, a, c),
        5 => lambda_rows_fixed::<5>(p, rows, f0, null_rm, a, c),
        6 => lambda_rows_fixed::<6>(p, rows, f0, null_rm, a, c),
        _ => lambda_rows_of(p, rows, f0, null_rm, l, a, c),
    }
}

/// The rows of [`lambda_rows`] for L = `L` (1 ≤ L ≤ 6).
fn lambda_rows_fixed<const L: usize>(
    p: &GfoProblem<'_>,
    rows: &[Row],
    f0: &[f64],
    null_rm: &[f64],
    a: &mut [f64],
    c: &mut [f64],
) {
    let (mut contact, mut dof) = (usize::MAX, 0);
    let mut f = [0.0; 4];
    let mut n = [[0.0; L]; 4];
    for ((r, ck), ak) in rows.iter().zip(c.iter_mut()).zip(a.chunks_exact_mut(L)) {
        if r.contact != contact {
            contact = r.contact;
            let off = p.grip.offsets[contact];
            dof = p.contacts[contact].model.dof();
            for j in 0..dof {
                f[j] = f0[off + j];
                n[j].copy_from_slice(&null_rm[(off + j) * L..(off + j + 1) * L]);
            }
        }
        let mut cv = -r.g;
        let mut av = [0.0; L];
        for j in 0..dof {
            let hj = r.h[j];
            cv += hj * f[j];
            for q in 0..L {
                av[q] += hj * n[j][q];
            }
        }
        *ck = cv;
        ak.copy_from_slice(&av);
    }
}

/// The rows of [`lambda_rows`] for L = `l` > 6 (below, [`lambda_rows_fixed`]),
/// `a` and `c` sized and zero.
fn lambda_rows_of(
    p: &GfoProblem<'_>,
    rows: &[Row],
    f0: &[f64],
    null_rm: &[f64],
    l: usize,
    a: &mut [f64],
    c: &mut [f64],
) {
    // The contact's blocks of f₀ and N, looked up once per run of its rows.
    let (mut contact, mut f, mut n): (usize, &[f64], &[f64]) = (usize::MAX, &[], &[]);
    for ((r, ck), ak) in rows.iter().zip(c.iter_mut()).zip(a.chunks_exact_mut(l)) {
        if r.contact != contact {
            contact = r.contact;
            let off = p.grip.offsets[contact];
            let dof = p.contacts[contact].model.dof();
            f = &f0[off..off + dof];
            n = &null_rm[off * l..(off + dof) * l];
        }
        let mut cv = -r.g;
        for ((&hj, &fj), nrow) in r.h.iter().zip(f).zip(n.chunks_exact(l)) {
            // No test for h_j = 0 (the normal bounds' zeros): a branch the
            // rows' mixed pattern mispredicts costs more than the products.
            cv += hj * fj;
            for (x, y) in ak.iter_mut().zip(nrow) {
                *x += hj * y;
            }
        }
        *ck = cv;
    }
}

/// N (column-major in `GripMatrix`) copied row-major into `out` (n × L).
pub(crate) fn null_row_major(p: &GfoProblem<'_>, out: &mut Vec<f64>) {
    let (n, l) = p.grip.null.shape();
    let col = p.grip.null.as_slice();
    out.clear();
    out.resize(n * l, 0.0);
    // Row by row, with L a constant in each arm up to six (the copy of a row
    // unrolls), a run-time value beyond.
    match l {
        0 => {}
        1 => rows_of(col, n, 1, out),
        2 => rows_of(col, n, 2, out),
        3 => rows_of(col, n, 3, out),
        4 => rows_of(col, n, 4, out),
        5 => rows_of(col, n, 5, out),
        6 => rows_of(col, n, 6, out),
        _ => rows_of(col, n, l, out),
    }
}

/// The rows of [`null_row_major`] for L = `l` ≥ 1 from N's columns `col` (n
/// each), `out` sized.
#[inline(always)]
fn rows_of(col: &[f64], n: usize, l: usize, out: &mut [f64]) {
    for (i, row) in out.chunks_exact_mut(l).enumerate() {
        for (q, x) in row.iter_mut().enumerate() {
            *x = col[q * n + i];
        }
    }
}
