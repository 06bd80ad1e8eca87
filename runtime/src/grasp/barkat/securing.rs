//! The numerical model of Barkat & Lallemand's securing problem (Barkat & Lallemand 1994 §3–4):
//! the affine family of states left by equilibrium (eq. 1–2), continuity
//! (eq. 19) and securing (eq. 23), its exact cone and bound constraints (eq. 26,
//! `T ≤ μ N`), the phase-1 SOCP and the Levenberg–Marquardt steps on the
//! criterion Σ (arctan(T_i/N_i) − φ_i)² (eq. 24–25).

use super::{
    BarkatError, BarkatModel, BarkatProblem, BarkatSolution, FingerSolution, ObjectDisplacement,
};
use crate::contact::{frame_from_normal, Contact, ContactForce, ContactModel};
use crate::grasp::conic::{self, Profile, Status};
use crate::grasp::GripMatrix;
use crate::math::{hat, Pose};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Relative singular-value threshold for ranks of the small dense systems.
const RANK_TOL: f64 = 1e-10;
/// Smoothing of |T| at the cone axis (N), so that arctan(|T|/N) is differentiable.
const T_SMOOTH: f64 = 1e-12;
/// Phase-1 relative tolerance on the securing-bound excess τ.
const TAU_TOL: f64 = 1e-7;
/// Maximum Levenberg–Marquardt / SQP iterations.
pub const MAX_ITER: usize = 200;

/// The affine description of every admissible state, `x = x₀ + Z λ`, and what the
/// optimisation needs of it. Force components p are per contact (t₁, t₂, n).
pub(super) struct Affine {
    /// Contact frames.
    frames: Vec<Pose>,
    /// p = p0 + N λ (3n).
    p0: DVector<f64>,
    n: DMatrix<f64>,
    /// S = s0 + L λ (m).
    s0: DVector<f64>,
    l: DMatrix<f64>,
    /// y = (δq, d) = y0 + Y λ (m + 6).
    y0: DVector<f64>,
    y: DMatrix<f64>,
}

fn bad(finger: Option<usize>, what: impl Into<String>) -> BarkatError {
    BarkatError::BadInput {
        finger,
        what: what.into(),
    }
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

pub(super) fn validate(pb: &BarkatProblem) -> Result<Vec<Matrix3<f64>>, BarkatError> {
    let n = pb.contacts.len();
    if n != pb.model.fingers.len() {
        return Err(BarkatError::ContactCount {
            contacts: n,
            fingers: pb.model.fingers.len(),
        });
    }
    if n == 0 {
        return Err(bad(None, "no contacts"));
    }
    if !finite(&pb.centre_of_mass) || !finite(&pb.weight) || !pb.load.norm().is_finite() {
        return Err(bad(None, "centre of mass, weight and load must be finite"));
    }
    if let Some(i) = pb
        .normal_limits
        .iter()
        .position(|[lo, hi]| !(lo.is_finite() && *lo >= 0.0 && !hi.is_nan() && hi >= lo))
    {
        return Err(bad(
            Some(i + 1),
            format!("normal bounds {:?} N", pb.normal_limits[i]),
        ));
    }
    if !(pb.min_normal.is_finite() && pb.min_normal >= 0.0) {
        return Err(bad(
            None,
            format!("min_normal = {} must be ≥ 0", pb.min_normal),
        ));
    }
    let mut cs = Vec::with_capacity(n);
    for (i, (c, f)) in pb.contacts.iter().zip(&pb.model.fingers).enumerate() {
        let k = Some(i + 1);
        if !finite(&c.point) || !finite(&c.normal) || c.normal.norm() < 1e-12 {
            return Err(bad(
                k,
                "contact point and normal must be finite, normal non-zero",
            ));
        }
        if !(c.mu.is_finite() && c.mu > 0.0) {
            return Err(bad(
                k,
                format!("friction coefficient μ = {} must be > 0", c.mu),
            ));
        }
        for (j, jt) in f.joints.iter().enumerate() {
            if !finite(&jt.axis) || jt.axis.norm() < 1e-12 || !finite(&jt.point) {
                return Err(bad(
                    k,
                    format!("joint {}: axis must be finite and non-zero", j + 1),
                ));
            }
            if jt.s_max.is_nan() || jt.s_max < 0.0 {
                return Err(bad(
                    k,
                    format!("joint {}: S_max = {} must be ≥ 0", j + 1, jt.s_max),
                ));
            }
        }
        let cm = f.compliance.matrix().ok_or_else(|| {
            bad(
                k,
                "compliance: invalid beam, or matrix not symmetric positive semi-definite",
            )
        })?;
        cs.push(cm);
    }
    Ok(cs)
}

/// Orthonormal null basis, pseudo-inverse and rank of a dense matrix (any shape).
fn null_pinv(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>, usize) {
    let (r, c) = a.shape();
    // Pad to a tall matrix so the thin SVD returns the full right singular base.
    let tall = if r >= c {
        a.clone()
    } else {
        let mut t = DMatrix::zeros(c, c);
        t.view_mut((0, 0), (r, c)).copy_from(a);
        t
    };
    let svd = tall.svd(true, true);
    // Invariant: both factors were requested above.
    let u = svd.u.as_ref().expect("u requested");
    let vt = svd.v_t.as_ref().expect("v_t requested");
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let tol = RANK_TOL * smax.max(1e-300);
    let idx_r: Vec<usize> = (0..c).filter(|&i| svd.singular_values[i] > tol).collect();
    let idx_n: Vec<usize> = (0..c).filter(|&i| svd.singular_values[i] <= tol).collect();
    let mut null = DMatrix::zeros(c, idx_n.len());
    for (k, &i) in idx_n.iter().enumerate() {
        null.set_column(k, &vt.row(i).transpose());
    }
    let mut pinv = DMatrix::zeros(c, r);
    for &i in &idx_r {
        let v = vt.row(i).transpose();
        let ucol = u.column(i).rows(0, r).into_owned();
        pinv += (v * ucol.transpose()) / svd.singular_values[i];
    }
    (null, pinv, idx_r.len())
}

pub(super) fn build(pb: &BarkatProblem, cs: &[Matrix3<f64>]) -> Result<Affine, BarkatError> {
    let n = pb.contacts.len();
    let m = pb.model.mobilities();
    let contacts: Vec<Contact> = pb
        .contacts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            Contact::new(
                format!("A{}", i + 1),
                c.point,
                c.normal,
                ContactModel::PF,
                c.mu,
            )
        })
        .collect();
    let frames: Vec<Pose> = pb
        .contacts
        .iter()
        .map(|c| frame_from_normal(c.point, c.normal))
        .collect();
    let grip = GripMatrix::new(&contacts);
    let w = pb.external_wrench();
    let wv = DVector::from_column_slice(w.to_vector().as_slice());

    // M = blockdiag(C_i R_i) (3n × 3n), K = [J  −H] (3n × (m + 6)), Jᵀ R (m × 3n).
    let mut mm = DMatrix::zeros(3 * n, 3 * n);
    let mut k = DMatrix::zeros(3 * n, m + 6);
    let mut jtr = DMatrix::zeros(m, 3 * n);
    let mut col = 0;
    for (i, (c, f)) in pb.contacts.iter().zip(&pb.model.fingers).enumerate() {
        let r = frames[i].rotation.to_rotation_matrix().into_inner();
        mm.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&(cs[i] * r));
        for jt in &f.joints {
            let jc = jt.jacobian_column(&c.point);
            k.view_mut((3 * i, col), (3, 1)).copy_from(&jc);
            jtr.view_mut((col, 3 * i), (1, 3))
                .copy_from(&(jc.transpose() * r));
            col += 1;
        }
        let rel = c.point - pb.centre_of_mass;
        k.view_mut((3 * i, m), (3, 3))
            .copy_from(&(-Matrix3::identity()));
        k.view_mut((3 * i, m + 3), (3, 3)).copy_from(&hat(&rel));
    }
    let (k_null, k_pinv, k_rank) = null_pinv(&k);
    if k_null.ncols() > 0 {
        return Err(BarkatError::Mechanism {
            dof: k_null.ncols(),
        });
    }
    // Continuity is solvable for (δq, d) iff (I − K K⁺) M p = 0; stack it with
    // equilibrium G p = −w, the rows scaled to comparable size.
    // With K of full row rank (one joint per finger: K square) I − K K⁺ is 0
    // exactly; computed, it is rounding noise that can break the rank of the stack.
    let proj = if k_rank == 3 * n {
        DMatrix::zeros(3 * n, 3 * n)
    } else {
        DMatrix::identity(3 * n, 3 * n) - &k * &k_pinv
    };
    let mut compat = &proj * &mm;
    let cscale = mm.amax();
    if cscale > 0.0 {
        compat /= cscale;
    }
    let mut e = DMatrix::zeros(6 + 3 * n, 3 * n);
    e.view_mut((0, 0), (6, 3 * n)).copy_from(&grip.g);
    e.view_mut((6, 0), (3 * n, 3 * n)).copy_from(&compat);
    let mut rhs = DVector::zeros(6 + 3 * n);
    rhs.rows_mut(0, 6).copy_from(&(-&wv));
    let (null, pinv, _) = null_pinv(&e);
    let p0 = &pinv * &rhs;
    let res = (&e * &p0 - &rhs).norm() / wv.norm().max(1e-300);
    if res > 1e-9 {
        return Err(BarkatError::NoEquilibrium { residual: res });
    }
    let s0 = &jtr * &p0;
    let l = &jtr * &null;
    let y0 = &k_pinv * (&mm * &p0);
    let y = &k_pinv * (&mm * &null);
    Ok(Affine {
        frames,
        p0,
        n: null,
        s0,
        l,
        y0,
        y,
    })
}

/// Joint bounds flattened in joint order: (finger index, joint index, S_max).
fn joint_bounds(model: &BarkatModel) -> Vec<(usize, usize, f64)> {
    model
        .fingers
        .iter()
        .enumerate()
        .flat_map(|(i, f)| {
            f.joints
                .iter()
                .enumerate()
                .map(move |(j, jt)| (i, j, jt.s_max))
        })
        .collect()
}

/// Constraint rows `A δ + s = b` of the admissible set at `λ + δ` (exact: every
/// constraint is affine or a second-order cone in λ). Extra trailing columns are
/// zero-padded to `ncols`; `tau_col` (phase 1) adds `−S_max τ` to the bound rows.
struct Cons {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

fn constraints(
    pb: &BarkatProblem,
    af: &Affine,
    lambda: &DVector<f64>,
    ncols: usize,
    tau_col: Option<usize>,
) -> Cons {
    let k = af.n.ncols();
    let p = &af.p0 + &af.n * lambda;
    let s = &af.s0 + &af.l * lambda;
    let bounds = joint_bounds(&pb.model);
    let row = |src: &DMatrix<f64>, r: usize, scale: f64| -> Vec<f64> {
        let mut v = vec![0.0; ncols];
        for c in 0..k {
            v[c] = scale * src[(r, c)];
        }
        v
    };
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut cones = Vec::new();
    // Unpowered joints: S = 0 (in phase 1 relaxed to |S| ≤ τ · 1 N or N·m, so that
    // an impossible S = 0 is reported as a securing excess, not as infeasibility).
    let zero: Vec<usize> = (0..bounds.len())
        .filter(|&j| bounds[j].2 == 0.0 && tau_col.is_none())
        .collect();
    for &j in &zero {
        a.push(row(&af.l, j, 1.0));
        b.push(-s[j]);
    }
    if !zero.is_empty() {
        cones.push(conic::zero(zero.len()));
    }
    let mut nn = 0;
    for (j, &(_, _, smax)) in bounds.iter().enumerate() {
        let relaxed_zero = smax == 0.0 && tau_col.is_some();
        if (smax > 0.0 && smax.is_finite()) || relaxed_zero {
            for sign in [1.0, -1.0] {
                let mut r = row(&af.l, j, sign);
                if let Some(t) = tau_col {
                    r[t] = if relaxed_zero { -1.0 } else { -smax };
                }
                a.push(r);
                b.push(smax - sign * s[j]);
                nn += 1;
            }
        }
    }
    for i in 0..pb.contacts.len() {
        let [lo, hi] = pb.normal_bounds(i);
        a.push(row(&af.n, 3 * i + 2, -1.0));
        b.push(p[3 * i + 2] - lo);
        nn += 1;
        if hi.is_finite() {
            a.push(row(&af.n, 3 * i + 2, 1.0));
            b.push(hi - p[3 * i + 2]);
            nn += 1;
        }
    }
    if let Some(t) = tau_col {
        let mut r = vec![0.0; ncols];
        r[t] = -1.0;
        a.push(r);
        b.push(0.0);
        nn += 1;
    }
    cones.push(conic::nonneg(nn));
    for (i, c) in pb.contacts.iter().enumerate() {
        // (μ n, t1, t2) ∈ SOC₃ at λ + δ, the rows of the PF cone on p = p₀ + N λ.
        let Some(cone) = ContactModel::PF.friction_cone_rows(c.mu) else {
            continue;
        };
        for r in &cone {
            let (v, bi) = conic::lambda_row(&af.n, 3 * i, &p, r, ncols);
            a.push(v);
            b.push(bi);
        }
        cones.push(conic::soc(3));
    }
    Cons { a, b, cones }
}

fn run_clarabel(
    stage: &'static str,
    p: CscMatrix<f64>,
    q: &[f64],
    cons: &Cons,
    ncols: usize,
) -> Result<(Vec<f64>, Status), BarkatError> {
    let a = conic::from_rows(&cons.a, ncols);
    let sol = conic::Program::quadratic(p, q, &a, &cons.b, &cons.cones)
        .solve(Profile::Default)
        .map_err(|status| BarkatError::Solver { stage, status })?;
    Ok((sol.x, sol.status))
}

/// Residuals r_i = arctan(T_i/N_i) − φ_i and their Jacobian ∂r/∂λ.
pub(super) fn residuals(
    pb: &BarkatProblem,
    af: &Affine,
    lambda: &DVector<f64>,
) -> (DVector<f64>, DMatrix<f64>) {
    let nc = pb.contacts.len();
    let k = af.n.ncols();
    let p = &af.p0 + &af.n * lambda;
    let mut r = DVector::zeros(nc);
    let mut jac = DMatrix::zeros(nc, k);
    for (i, c) in pb.contacts.iter().enumerate() {
        let (t1, t2, nrm) = (p[3 * i], p[3 * i + 1], p[3 * i + 2]);
        let t = (t1 * t1 + t2 * t2 + T_SMOOTH * T_SMOOTH).sqrt();
        r[i] = t.atan2(nrm) - c.mu.atan();
        let den = nrm * nrm + t * t;
        // dθ = (N dT − T dN)/(N² + T²), dT = (t1 dt1 + t2 dt2)/T.
        let g = [nrm * t1 / t / den, nrm * t2 / t / den, -t / den];
        for col in 0..k {
            jac[(i, col)] = (0..3).map(|a| g[a] * af.n[(3 * i + a, col)]).sum();
        }
    }
    (r, jac)
}

/// Phase 1: an admissible λ, minimising the relative securing excess τ (plus a tiny
/// weight on the normal forces so the optimum is bounded). Returns λ and τ.
fn phase_one(pb: &BarkatProblem, af: &Affine) -> Result<(DVector<f64>, f64), BarkatError> {
    let k = af.n.ncols();
    let ncols = k + 1;
    let zero = DVector::zeros(k);
    let cons = constraints(pb, af, &zero, ncols, Some(k));
    let fscale = pb
        .external_wrench()
        .force
        .norm()
        .max(pb.min_normal)
        .max(1e-9);
    let mut q = vec![0.0; ncols];
    for i in 0..pb.contacts.len() {
        for (c, qc) in q.iter_mut().enumerate().take(k) {
            *qc += 1e-6 * af.n[(3 * i + 2, c)] / fscale;
        }
    }
    q[k] = 1.0;
    let (x, status) = run_clarabel("phase 1", conic::zeros(ncols), &q, &cons, ncols)?;
    match status {
        Status::Solved => {}
        Status::Infeasible => return Err(BarkatError::NoFrictionalEquilibrium),
        s => {
            return Err(BarkatError::Solver {
                stage: "phase 1",
                status: s.describe(),
            })
        }
    }
    Ok((DVector::from_column_slice(&x[..k]), x[k]))
}

/// Solves the Barkat–Lallemand securing problem (Barkat & Lallemand 1994 §3): among all states
/// satisfying equilibrium, continuity and securing, with forces inside their cones
/// and |S| ≤ S_max, the one minimising Σ (arctan(T_i/N_i) − φ_i)².
///
/// Method: the linear equations leave an affine family of forces `P = P₀ + N λ`
/// (λ has m components for a square `[J −H]`); a phase-1 SOCP finds an admissible λ
/// (or proves the bounds infeasible and names the finger); then Levenberg–Marquardt
/// steps, each a small convex QP with the exact cone and bound constraints, minimise
/// the criterion. δq and d follow from continuity.
pub fn solve(pb: &BarkatProblem) -> Result<BarkatSolution, BarkatError> {
    solve_from(pb, None)
}

/// As [`solve`], but the optimisation starts from the given grasping forces (one
/// vector per contact, gripper frame) when they are admissible. The criterion can
/// have several zeros (every force on its cone boundary); this picks the one
/// nearest a known distribution (e.g. a previous solution, or a published one).
pub fn solve_from(
    pb: &BarkatProblem,
    start: Option<&[Vector3<f64>]>,
) -> Result<BarkatSolution, BarkatError> {
    let cs = validate(pb)?;
    let af = build(pb, &cs)?;
    let k = af.n.ncols();
    if k == 0 {
        // Forces are determined by equilibrium and continuity: check the bounds.
        let lambda = DVector::zeros(0);
        admissible(pb, &af, &lambda)?;
        return Ok(assemble(pb, &af, &cs, &lambda, 0));
    }
    let given = match start {
        Some(forces) => {
            let l = lambda_of(pb, &af, forces)?;
            match admissible(pb, &af, &l) {
                Ok(()) => Some(l),
                Err(_) => nearest_admissible(pb, &af, &l)?,
            }
        }
        None => None,
    };
    let lambda = match given {
        Some(l) => l,
        None => {
            let (l0, tau) = phase_one(pb, &af)?;
            if tau > TAU_TOL {
                return Err(securing_excess(pb, &af, &l0));
            }
            l0
        }
    };
    let (lambda, iterations) = optimise(pb, &af, lambda)?;
    Ok(assemble(pb, &af, &cs, &lambda, iterations))
}

/// Evaluates a given force distribution (one force per contact, on the object,
/// gripper frame): securing efforts, δq, d and the criterion, without optimising.
/// Errors when the forces are not in equilibrium with the load or not compatible.
pub fn evaluate(
    pb: &BarkatProblem,
    forces: &[Vector3<f64>],
) -> Result<BarkatSolution, BarkatError> {
    let cs = validate(pb)?;
    let af = build(pb, &cs)?;
    let lambda = lambda_of(pb, &af, forces)?;
    Ok(assemble(pb, &af, &cs, &lambda, 0))
}

/// λ of the affine family reproducing `forces` (least squares), or NoEquilibrium
/// when they are not in it (relative residual above 1e-3: published figures are
/// rounded to four digits).
fn lambda_of(
    pb: &BarkatProblem,
    af: &Affine,
    forces: &[Vector3<f64>],
) -> Result<DVector<f64>, BarkatError> {
    if forces.len() != pb.contacts.len() {
        return Err(BarkatError::ContactCount {
            contacts: forces.len(),
            fingers: pb.contacts.len(),
        });
    }
    let mut p = DVector::zeros(3 * forces.len());
    for (i, f) in forces.iter().enumerate() {
        if !finite(f) {
            return Err(bad(Some(i + 1), "given force must be finite"));
        }
        let local = af.frames[i].rotation.inverse() * f;
        p.rows_mut(3 * i, 3).copy_from(&local);
    }
    // N has orthonormal columns.
    let lambda = af.n.transpose() * (&p - &af.p0);
    let fit = &af.p0 + &af.n * &lambda;
    let residual = (&p - fit).norm() / p.norm().max(1e-300);
    if residual > 1e-3 {
        return Err(BarkatError::NoEquilibrium { residual });
    }
    Ok(lambda)
}

/// The admissible λ nearest `ls` (min ‖λ − ls‖² over the exact admissible set), or
/// `None` when the admissible set is empty (phase 1 then reports why).
fn nearest_admissible(
    pb: &BarkatProblem,
    af: &Affine,
    ls: &DVector<f64>,
) -> Result<Option<DVector<f64>>, BarkatError> {
    let k = af.n.ncols();
    let cons = constraints(pb, af, ls, k, None);
    let prow: Vec<Vec<f64>> = (0..k)
        .map(|a| (0..k).map(|b| if a == b { 2.0 } else { 0.0 }).collect())
        .collect();
    let (x, status) = run_clarabel("start", conic::from_rows(&prow, k), &vec![0.0; k], &cons, k)?;
    Ok(match status {
        Status::Solved => Some(ls + DVector::from_vec(x)),
        _ => None,
    })
}

/// Checks cones, minimum normal force and securing bounds at λ.
fn admissible(pb: &BarkatProblem, af: &Affine, lambda: &DVector<f64>) -> Result<(), BarkatError> {
    let s = &af.s0 + &af.l * lambda;
    if let Some(e) = bound_violation(pb, &s) {
        return Err(e);
    }
    let p = &af.p0 + &af.n * lambda;
    for (i, c) in pb.contacts.iter().enumerate() {
        let pi = &p.as_slice()[3 * i..3 * i + 3];
        let n = pi[2];
        let [lo, hi] = pb.normal_bounds(i);
        if n < lo || n > hi || ContactModel::PF.friction_margin(pi, c.mu) < -1e-9 * c.mu * n {
            return Err(BarkatError::NoFrictionalEquilibrium);
        }
    }
    Ok(())
}

/// Levenberg–Marquardt on the criterion from an admissible λ; every step is a
/// convex QP over the exact admissible set, so iterates stay admissible.
fn optimise(
    pb: &BarkatProblem,
    af: &Affine,
    mut lambda: DVector<f64>,
) -> Result<(DVector<f64>, usize), BarkatError> {
    let k = af.n.ncols();
    let mut iterations = 0;
    let (mut r, mut jac) = residuals(pb, af, &lambda);
    let mut f = r.norm_squared();
    let mut rho = 1e-3 * (jac.transpose() * &jac).amax().max(1e-12);
    let max_iter = pb.max_iterations.unwrap_or(MAX_ITER);
    while iterations < max_iter && f > 1e-28 {
        iterations += 1;
        // The step QP min ‖r + Aδ‖² + ρ‖δ‖², scaled by 1/f so that the solver's
        // absolute gap tolerance stays meaningful as f → 0.
        let scale = 1.0 / f;
        let jtj = jac.transpose() * &jac;
        let mut prow = vec![vec![0.0; k]; k];
        for (a, pr) in prow.iter_mut().enumerate() {
            for (b, v) in pr.iter_mut().enumerate().skip(a) {
                *v = 2.0 * scale * (jtj[(a, b)] + if a == b { rho } else { 0.0 });
            }
        }
        let q: Vec<f64> = (jac.transpose() * &r * (2.0 * scale))
            .iter()
            .cloned()
            .collect();
        let cons = constraints(pb, af, &lambda, k, None);
        let (x, status) = run_clarabel("step", conic::from_rows(&prow, k), &q, &cons, k)?;
        if status != Status::Solved {
            // The current point is admissible, so the step problem is feasible;
            // a failure here is numerical: stop at the current point.
            break;
        }
        let delta = DVector::from_vec(x);
        let trial = &lambda + &delta;
        let (rt, jt) = residuals(pb, af, &trial);
        let ft = rt.norm_squared();
        if ft < f {
            let small = delta.norm() <= 1e-13 * (1.0 + lambda.norm());
            let stalled = f - ft <= 1e-16 * f;
            lambda = trial;
            r = rt;
            jac = jt;
            f = ft;
            rho = (rho / 4.0).max(1e-16);
            if small || stalled {
                break;
            }
        } else {
            rho *= 8.0;
            if rho > 1e12 || delta.norm() <= 1e-13 * (1.0 + lambda.norm()) {
                break;
            }
        }
    }
    Ok((lambda, iterations))
}

fn bound_violation(pb: &BarkatProblem, s: &DVector<f64>) -> Option<BarkatError> {
    let bounds = joint_bounds(&pb.model);
    bounds
        .iter()
        .enumerate()
        .map(|(j, &(fi, ji, smax))| (fi, ji, smax, s[j].abs() - smax))
        .filter(|v| v.3 > TAU_TOL * v.2.max(1e-12))
        .max_by(|a, b| a.3.total_cmp(&b.3))
        .map(|(fi, ji, smax, excess)| BarkatError::SecuringLimit {
            finger: pb.model.fingers[fi].name.clone(),
            joint: ji + 1,
            required: smax + excess,
            limit: smax,
            excess,
        })
}

fn securing_excess(pb: &BarkatProblem, af: &Affine, lambda: &DVector<f64>) -> BarkatError {
    let s = &af.s0 + &af.l * lambda;
    bound_violation(pb, &s).unwrap_or(BarkatError::Solver {
        stage: "phase 1",
        status: "positive excess without a violated bound".into(),
    })
}

fn assemble(
    pb: &BarkatProblem,
    af: &Affine,
    cs: &[Matrix3<f64>],
    lambda: &DVector<f64>,
    iterations: usize,
) -> BarkatSolution {
    let p = &af.p0 + &af.n * lambda;
    let s = &af.s0 + &af.l * lambda;
    let y = &af.y0 + &af.y * lambda;
    let m = pb.model.mobilities();
    let displacement = ObjectDisplacement {
        translation: Vector3::new(y[m], y[m + 1], y[m + 2]),
        rotation: Vector3::new(y[m + 3], y[m + 4], y[m + 5]),
    };
    let mut objective = 0.0;
    let mut col = 0;
    let mut fingers = Vec::with_capacity(pb.contacts.len());
    for (i, (c, f)) in pb.contacts.iter().zip(&pb.model.fingers).enumerate() {
        let force = ContactForce::in_frame(
            af.frames[i],
            ContactModel::PF,
            c.mu,
            0.0,
            &p.as_slice()[3 * i..3 * i + 3],
        );
        let friction_angle = c.mu.atan();
        objective += (force.cone_angle() - friction_angle).powi(2);
        let nj = f.joints.len();
        fingers.push(FingerSolution {
            name: f.name.clone(),
            force,
            friction_angle,
            securing: s.rows(col, nj).iter().cloned().collect(),
            joint_variations: y.rows(col, nj).iter().cloned().collect(),
            deflection: -(cs[i] * force.vector),
        });
        col += nj;
    }
    BarkatSolution {
        fingers,
        displacement,
        objective,
        iterations,
    }
}
