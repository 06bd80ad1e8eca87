//! The interval search of the Karlsruhe paper §5 ("optimal grasp force with respect to MA" /
//! "optimal internal force with respect to EA"): one internal force λ that
//! compensates every wrench of a task force area with stability Ψ ≥ Ψ_0, where Ψ_0
//! is the largest value found by bisection on the stability interval
//! I = [Ψ_min, Ψ_max] to accuracy ε; among the λ reaching Ψ_0 the most secure
//! (largest Ω, shortest grasp forces f_h = Nλ) is returned.
//!
//! Symbols: G, N, λ, f = G⁺(−w_k) + Nλ for the corner wrenches w_k of the task
//! polytope EA, Ψ, Ω, I = [Ψ_min, Ψ_max], ε; HA the grasp-force area of the paper's
//! first run (per-corner most stable grasp forces, their hull and centre).
//!
//! Why corners suffice: f is affine in w and Ψ is concave in f, so Ψ(G⁺(−w) + Nλ) is
//! concave in w and its minimum over the convex polytope EA is taken at a corner.

use super::stability::{self, GraspCones, Layout, Outcome, Program, StabilityError, PAD_REL};
use super::task_polytope::{GraspForceArea, TaskPolytope};
use super::GripMatrix;
use nalgebra::{DVector, Vector3};

/// How the bisection decides whether one λ reaches Ψ_0 over the whole area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BisectionOracle {
    /// Solve the max-min program `max_λ min_{k,i} Ψ_i(f_k)` once; then Ψ_0 is
    /// reachable iff Ψ_0 ≤ its optimum Ψ*. The feasible set shrinks monotonically in
    /// Ψ_0, so this answers every bisection step exactly as `Feasibility` does, with
    /// two conic solves in all instead of one per step.
    #[default]
    MaxMin,
    /// The paper's loop: one "security search with minimum stability Ψ_0" over all
    /// corners per bisection step.
    Feasibility,
}

/// Parameters of the interval search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalSearchParams {
    /// Lower bound Ψ_min of the stability interval (N); the paper uses 0.
    pub psi_min: f64,
    /// Upper bound Ψ_max (N); `None` takes the paper's: the smallest over the corners
    /// of the pure stability search (minimum security 0).
    pub psi_max: Option<f64>,
    /// Accuracy ε: the search stops when Ψ_max − Ψ_min < ε (N). The paper's 0.01
    /// (mN) is 1e-5 N.
    pub epsilon: f64,
    /// The bisection's feasibility test.
    pub oracle: BisectionOracle,
}

impl Default for IntervalSearchParams {
    fn default() -> Self {
        Self {
            psi_min: 0.0,
            psi_max: None,
            epsilon: 1e-5,
            oracle: BisectionOracle::MaxMin,
        }
    }
}

/// The paper's first run: the most stable grasp force of every corner on its own,
/// the grasp-force area HA they span and its centre, and whether that centre
/// compensates the whole area (the paper's `Success`; for the peg-in-hole example it
/// fails, which is why the interval search follows).
#[derive(Debug, Clone, PartialEq)]
pub struct FirstRun {
    /// λ_k of the stability search (minimum security 0) for each corner.
    pub corner_lambdas: Vec<DVector<f64>>,
    /// The stability Ψ_k reached at each corner alone (N).
    pub corner_psi: Vec<f64>,
    /// HA = CH{λ_k} when λ-space is three-dimensional and the λ_k span a volume.
    pub area: Option<GraspForceArea>,
    /// The centre of HA (the mean of the λ_k when there is no hull).
    pub lambda: DVector<f64>,
    /// min over the corners of Ψ with that centre λ (N).
    pub psi: f64,
    /// Whether `psi ≥ Ψ_min`.
    pub success: bool,
}

/// The result of the interval search.
#[derive(Debug, Clone, PartialEq)]
pub struct AreaGraspForce {
    /// The internal force λ (basis N of [`GripMatrix::null`]) valid for the whole area.
    pub lambda: DVector<f64>,
    /// The grasp part f_h = Nλ.
    pub f_h: DVector<f64>,
    /// The certified stability Ψ_0: every corner has Ψ ≥ `psi` with this λ (N).
    pub psi: f64,
    /// The bisection's upper bound: no λ was found for it (or it is Ψ_max);
    /// `psi_upper − psi < ε` unless Ψ_max itself was reached.
    pub psi_upper: f64,
    /// The initial stability interval [Ψ_min, Ψ_max] (N).
    pub interval: (f64, f64),
    /// min over the corners of Ψ with the returned λ (≥ `psi`).
    pub psi_achieved: f64,
    /// Security Ω(f_h) (N).
    pub omega: f64,
    /// Number of bisection steps.
    pub iterations: usize,
    /// Contact forces at each corner, `G⁺(−w_k) + Nλ`.
    pub corner_forces: Vec<DVector<f64>>,
    /// Ψ at each corner (N).
    pub corner_psi: Vec<f64>,
    /// The paper's first run over the corners.
    pub first_run: FirstRun,
}

/// The Karlsruhe paper §5 interval search over the corners of `polytope` (external wrenches on
/// the object about its origin). Errors name the corner wrench that cannot be
/// compensated and the contact that limits it.
pub fn interval_search(
    grip: &GripMatrix,
    cones: &GraspCones,
    polytope: &TaskPolytope,
    params: &IntervalSearchParams,
) -> Result<AreaGraspForce, StabilityError> {
    if grip.ncols() != 3 * cones.len() {
        return Err(StabilityError::DimensionMismatch {
            what: "grip matrix columns (3 per PF contact)",
            expected: 3 * cones.len(),
            got: grip.ncols(),
        });
    }
    if polytope.is_empty() {
        return Err(StabilityError::DimensionMismatch {
            what: "task polytope corners",
            expected: 1,
            got: 0,
        });
    }
    let bad = |what, value| StabilityError::InvalidParameter { what, value };
    if !(params.epsilon.is_finite() && params.epsilon > 0.0) {
        return Err(bad("accuracy epsilon (N)", params.epsilon));
    }
    if !(params.psi_min.is_finite() && params.psi_min >= 0.0) {
        return Err(bad("minimum stability psi_min (N)", params.psi_min));
    }
    let fps: Vec<DVector<f64>> = polytope
        .corners
        .iter()
        .map(|w| grip.particular(w))
        .collect();

    // First run: the most stable grasp force of each corner alone (security ≥ 0).
    let mut corner_lambdas = Vec::with_capacity(fps.len());
    let mut corner_psi = Vec::with_capacity(fps.len());
    for (k, w) in polytope.corners.iter().enumerate() {
        let g = stability::most_stable(grip, cones, w, Some(0.0))?;
        if g.psi < params.psi_min {
            return Err(StabilityError::CornerNotCompensable {
                corner: k,
                wrench: *w,
                contact: cones.name(g.weakest).to_string(),
                required: params.psi_min,
                best: g.psi,
            });
        }
        corner_psi.push(g.psi);
        corner_lambdas.push(g.lambda);
    }
    let first_run = first_run(
        grip,
        cones,
        &fps,
        corner_lambdas,
        corner_psi,
        params.psi_min,
    );
    let psi_max = match params.psi_max {
        Some(p) if !(p.is_finite() && p >= params.psi_min) => {
            return Err(bad("maximum stability psi_max (N, must be >= psi_min)", p))
        }
        Some(p) => p,
        None => first_run
            .corner_psi
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
    };

    let finish = |lambda: DVector<f64>, psi: f64, psi_upper: f64, iterations: usize, fr| {
        let f_h = &grip.null * &lambda;
        let corner_forces: Vec<DVector<f64>> = fps.iter().map(|fp| fp + &f_h).collect();
        let corner_psi: Vec<f64> = corner_forces
            .iter()
            .map(|f| cones.stability_unchecked(f).psi)
            .collect();
        let psi_achieved = corner_psi.iter().cloned().fold(f64::INFINITY, f64::min);
        AreaGraspForce {
            omega: cones.security_unchecked(&f_h),
            lambda,
            f_h,
            psi,
            psi_upper,
            interval: (params.psi_min, psi_max),
            psi_achieved,
            iterations,
            corner_forces,
            corner_psi,
            first_run: fr,
        }
    };

    match params.oracle {
        BisectionOracle::Feasibility => {
            if let Some(lambda) = common_lambda(grip, cones, &fps, psi_max) {
                return Ok(finish(lambda, psi_max, psi_max, 0, first_run));
            }
            let Some(mut best) = common_lambda(grip, cones, &fps, params.psi_min) else {
                return Err(no_common(grip, cones, polytope, &fps, params.psi_min));
            };
            let (lo, hi, iterations) = bisect(params, psi_max, |psi0| {
                match common_lambda(grip, cones, &fps, psi0) {
                    Some(l) => {
                        best = l;
                        true
                    }
                    None => false,
                }
            });
            Ok(finish(best, lo, hi, iterations, first_run))
        }
        BisectionOracle::MaxMin => {
            let (star_lambda, star) = max_min(grip, cones, &fps)?;
            if star < params.psi_min {
                return Err(no_common(grip, cones, polytope, &fps, params.psi_min));
            }
            let (lo, hi, iterations) = if star >= psi_max {
                (psi_max, psi_max, 0)
            } else {
                bisect(params, psi_max, |psi0| psi0 <= star)
            };
            // The most secure λ at Ψ_0 = lo; the max-min λ reaches Ψ* ≥ lo and
            // stands in if the solver misses the (nearly point-like) feasible set.
            let lambda = common_lambda(grip, cones, &fps, lo).unwrap_or(star_lambda);
            Ok(finish(lambda, lo, hi, iterations, first_run))
        }
    }
}

/// Bisection of [Ψ_min, Ψ_max] to width < ε; `reached(Ψ_0)` says whether one λ
/// attains Ψ_0 over the area (Ψ_min is known to be reached, Ψ_max not).
fn bisect(
    params: &IntervalSearchParams,
    psi_max: f64,
    mut reached: impl FnMut(f64) -> bool,
) -> (f64, f64, usize) {
    let (mut lo, mut hi) = (params.psi_min, psi_max);
    let mut iterations = 0;
    while hi - lo >= params.epsilon {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            // An accuracy below the float spacing at Ψ: no halving makes progress.
            break;
        }
        iterations += 1;
        if reached(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi, iterations)
}

fn first_run(
    grip: &GripMatrix,
    cones: &GraspCones,
    fps: &[DVector<f64>],
    corner_lambdas: Vec<DVector<f64>>,
    corner_psi: Vec<f64>,
    psi_min: f64,
) -> FirstRun {
    let ndim = grip.internal_dim();
    let area = if ndim == 3 {
        let pts: Vec<Vector3<f64>> = corner_lambdas
            .iter()
            .map(|l| Vector3::new(l[0], l[1], l[2]))
            .collect();
        GraspForceArea::hull(&pts).ok()
    } else {
        None
    };
    let lambda = match &area {
        Some(a) => DVector::from_column_slice(a.centroid.as_slice()),
        None => {
            corner_lambdas
                .iter()
                .fold(DVector::zeros(ndim), |s, l| s + l)
                / corner_lambdas.len() as f64
        }
    };
    let f_h = &grip.null * &lambda;
    let psi = fps
        .iter()
        .map(|fp| cones.stability_unchecked(&(fp + &f_h)).psi)
        .fold(f64::INFINITY, f64::min);
    FirstRun {
        corner_lambdas,
        corner_psi,
        area,
        lambda,
        psi,
        success: psi >= psi_min,
    }
}

/// The most secure λ with Ψ ≥ `psi0` at every corner, verified by re-evaluating Ψ;
/// `None` when the solver finds none (or fails, which near the interval's upper end
/// is treated as "not reached": the certified lower bound stays valid).
fn common_lambda(
    grip: &GripMatrix,
    cones: &GraspCones,
    fps: &[DVector<f64>],
    psi0: f64,
) -> Option<DVector<f64>> {
    let pad = PAD_REL * cones.force_scale();
    let l = Layout::new(grip.internal_dim(), cones.len(), true);
    let mut p = Program::new(l);
    p.minimise_grasp_length(l);
    p.psi_at_least(l, psi0 + pad);
    for fp in fps {
        p.cone_rows(l, cones, &grip.null, fp);
    }
    p.security_rows(l, &grip.null, None);
    p.bound_for_nonnegative_psi(cones, fps);
    match stability::solve(&p) {
        Outcome::Optimal(x) => {
            let lambda = l.lambda(&x);
            let f_h = &grip.null * &lambda;
            let ok = fps
                .iter()
                .all(|fp| cones.stability_unchecked(&(fp + &f_h)).psi >= psi0);
            ok.then_some(lambda)
        }
        Outcome::Infeasible | Outcome::Failed(_) => None,
    }
}

/// The largest Ψ one λ reaches over all corners (max-min program) and that λ.
fn max_min(
    grip: &GripMatrix,
    cones: &GraspCones,
    fps: &[DVector<f64>],
) -> Result<(DVector<f64>, f64), StabilityError> {
    let l = Layout::new(grip.internal_dim(), cones.len(), false);
    let mut p = Program::new(l);
    p.maximise_psi(l);
    for fp in fps {
        p.cone_rows(l, cones, &grip.null, fp);
    }
    match stability::solve(&p) {
        Outcome::Optimal(x) => {
            let lambda = l.lambda(&x);
            let f_h = &grip.null * &lambda;
            let psi = fps
                .iter()
                .map(|fp| cones.stability_unchecked(&(fp + &f_h)).psi)
                .fold(f64::INFINITY, f64::min);
            Ok((lambda, psi))
        }
        Outcome::Infeasible => Err(StabilityError::Solver {
            what: "max-min stability over the area",
            status: "infeasible".into(),
        }),
        Outcome::Failed(status) => Err(StabilityError::Solver {
            what: "max-min stability over the area",
            status,
        }),
    }
}

/// The error when no common λ reaches Ψ_min: the weakest corner and contact at the
/// max-min λ.
fn no_common(
    grip: &GripMatrix,
    cones: &GraspCones,
    polytope: &TaskPolytope,
    fps: &[DVector<f64>],
    psi_min: f64,
) -> StabilityError {
    let (lambda, best) = match max_min(grip, cones, fps) {
        Ok(r) => r,
        Err(e) => return e,
    };
    let f_h = &grip.null * &lambda;
    let (mut corner, mut contact, mut worst) = (0, 0, f64::INFINITY);
    for (k, fp) in fps.iter().enumerate() {
        let st = cones.stability_unchecked(&(fp + &f_h));
        if st.psi < worst {
            (corner, contact, worst) = (k, st.weakest, st.psi);
        }
    }
    if best >= psi_min {
        return StabilityError::Solver {
            what: "interval search",
            status: format!(
                "feasibility at Ψ_min = {psi_min} N not confirmed, max-min Ψ = {best} N"
            ),
        };
    }
    StabilityError::NoCommonInternalForce {
        corner,
        wrench: polytope.corners[corner],
        contact: cones.name(contact).to_string(),
        required: psi_min,
        best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Contact, ContactModel};
    use crate::grasp::stability::pair_squeezes;
    use crate::grasp::task_polytope::{ForceArea, WrenchComponent};
    use crate::grasp::testutil::tripod;
    use crate::grasp::ConeShape;
    use dexl_lang::run_error::RunCode;

    /// The Karlsruhe paper §7 grasp of the peg: a cylinder of radius 6 mm, axis z (the insertion
    /// direction), the object origin on the axis in the plane of the contacts. The
    /// three fingers touch the peg at the azimuths of their bases on the hand's 50 mm
    /// circle (§7: r_b1 = (0, 50) mm, r_b2,3 = (±50 cos 30°, −50 sin 30°) mm), i.e. at
    /// 90°, −30°, 210°: f1 = (0, 6, 0) mm, f2 = (5.196, −3, 0) mm, f3 = (−5.196, −3, 0)
    /// mm, inward normals horizontal. μ = 0.5 and f_max = 10 N (docs/design.md §3 example
    /// script; the paper gives neither).
    fn peg_grasp() -> Vec<Contact> {
        (0..3)
            .map(|i| {
                let a = (90.0 - i as f64 * 120.0_f64).to_radians();
                let p = Vector3::new(0.006 * a.cos(), 0.006 * a.sin(), 0.0);
                let n = -Vector3::new(a.cos(), a.sin(), 0.0);
                Contact::new(format!("f{}", i + 1), p, n, ContactModel::PF, 0.5)
            })
            .collect()
    }

    /// The Karlsruhe paper §7 task area in SI: fx ∈ [0, 0.55] N, fz ∈ [0, 0.32] N,
    /// my ∈ [−0.033, 0] N·m (= [−33000, 0] mN·mm).
    fn peg_area() -> TaskPolytope {
        let a = ForceArea::zero()
            .with(WrenchComponent::Fx, 0.0, 0.55)
            .and_then(|a| a.with(WrenchComponent::Fz, 0.0, 0.32))
            .and_then(|a| a.with(WrenchComponent::My, -0.033, 0.0))
            .unwrap();
        TaskPolytope::from_area(&a)
    }

    fn peg_setup() -> (Vec<Contact>, GripMatrix, GraspCones, TaskPolytope) {
        let c = peg_grasp();
        let gm = GripMatrix::new(&c);
        let cs = GraspCones::uniform(&c, 10.0, ConeShape::Circular).unwrap();
        (c, gm, cs, peg_area())
    }

    /// An accuracy below the float spacing (1e-320 N at Ψ ≈ 1 N) used to bisect
    /// for ever; the halving stops when it no longer moves, at adjacent floats.
    #[test]
    fn bisection_ends_for_an_accuracy_below_the_float_spacing() {
        let params = IntervalSearchParams {
            epsilon: 1e-320,
            ..IntervalSearchParams::default()
        };
        let (lo, hi, n) = bisect(&params, 2.0, |psi| psi <= 1.0);
        assert!(lo <= 1.0 && hi > 1.0, "[{lo}, {hi}]");
        assert!(hi - lo <= 2.0 * f64::EPSILON, "[{lo}, {hi}]");
        // About 53 halvings of [0, 2] down to one ulp at 1, plus the subnormal
        // range below 1 never reached: well under 1,100.
        assert!(n < 1_100, "{n} halvings");
    }

    /// The Karlsruhe paper §7: task area fx ∈ [0, 550] mN, fz ∈ [0, 320] mN, my ∈ [−33000, 0]
    /// mN·mm, accuracy 0.01 mN → the paper reports a stability interval up to 1100 mN
    /// and internal forces (λ1, λ2, λ3) = (5400, 6300, 5200) mN. Our grasp (see
    /// `peg_grasp`) gives Ψ_max = 1061.7 mN (paper 1100: within 5 %), Ψ_0 = 1012.7 mN
    /// and pair squeezes (5097, 5054, 5097) mN for the pairs (f1,f2), (f1,f3), (f2,f3): each within a
    /// factor 2 of the paper's figure. Ψ_max and Ψ_0 are asserted to 1e-6 relative.
    /// Here Ψ_0 lies within the padding of the max-min optimum Ψ*, so λ is the
    /// max-min λ, and that is not unique: along one direction Ψ* stays the same
    /// to 1e-10, and clarabel stopped 6e-3 N (pair (f1,f3): 5049 mN) from where the
    /// dense interior point stops. The squeezes are asserted to 1e-3 relative.
    #[test]
    fn peg_in_hole_internal_forces() {
        let (c, gm, cs, poly) = peg_setup();
        let params = IntervalSearchParams::default();
        assert_eq!(params.epsilon, 1e-5); // 0.01 mN
        let r = interval_search(&gm, &cs, &poly, &params).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        // Stability interval [0, Ψ_max] and the bisection result (N).
        assert_eq!(r.interval.0, 0.0);
        assert!(
            rel(r.interval.1, 1.061_724_824_323) < 1e-6,
            "{}",
            r.interval.1
        );
        assert!(rel(r.interval.1, 1.100) < 0.05, "paper: 1100 mN");
        assert!(rel(r.psi, 1.012_661_200_811) < 1e-6, "{}", r.psi);
        assert!(r.psi_upper - r.psi < 1e-5);
        assert_eq!(r.iterations, 17);
        // The internal force as pair squeezes (mN).
        let sq = pair_squeezes(&gm, &c, &r.lambda).unwrap();
        let ours = [5_097.176, 5_053.959, 5_097.175];
        let paper = [5400.0, 6300.0, 5200.0];
        for ((s, o), p) in sq.iter().zip(ours).zip(paper) {
            let mn = s.force * 1e3;
            assert!(
                rel(mn, o) < 1e-3,
                "pair ({}, {}): {mn} mN",
                s.a + 1,
                s.b + 1
            );
            assert!(
                mn > p / 2.0 && mn < 2.0 * p,
                "pair ({}, {}): {mn} mN vs paper {p}",
                s.a + 1,
                s.b + 1
            );
        }
        // Every corner holds with that λ; the security is positive.
        assert!(r.corner_psi.iter().all(|&p| p >= r.psi));
        assert!(r.psi_achieved >= r.psi);
        assert!(r.omega > 0.0);
        // The paper's first run (centre of the grasp-force area HA of the eight
        // per-corner most stable forces) spans a volume in λ-space and is less stable
        // than the interval search's λ. (Its value, ≈ 0.72 N, is not asserted: each
        // corner's most stable λ is not unique, so the centre depends on the solver.)
        let area = r.first_run.area.as_ref().unwrap();
        assert!(area.volume > 0.0);
        assert!(r.first_run.psi < r.psi);
    }

    /// Bisection correctness: λ is valid at every corner with Ψ ≥ Ψ_0, and no λ
    /// reaches Ψ_0 + ε; the direct max-min optimum lies in [Ψ_0, Ψ_0 + ε].
    #[test]
    fn peg_area_bisection_is_tight() {
        let (_c, gm, cs, poly) = peg_setup();
        let params = IntervalSearchParams::default();
        let r = interval_search(&gm, &cs, &poly, &params).unwrap();
        let fps: Vec<DVector<f64>> = poly.corners.iter().map(|w| gm.particular(w)).collect();
        // Every corner, evaluated independently.
        for (k, w) in poly.corners.iter().enumerate() {
            let f = gm.force(w, &r.lambda);
            let st = cs.stability(&f).unwrap();
            assert!(st.psi >= r.psi, "corner {k}: Ψ = {} < {}", st.psi, r.psi);
            // Equilibrium relative to the load and the contact forces.
            assert!(gm.residual(&f, w).norm() <= 1e-9 * (w.norm() + f.norm()));
        }
        assert!(r.psi_upper - r.psi < params.epsilon);
        assert!(common_lambda(&gm, &cs, &fps, r.psi + params.epsilon).is_none());
        let (_, star) = max_min(&gm, &cs, &fps).unwrap();
        let pad = PAD_REL * cs.force_scale();
        assert!(star >= r.psi - 1e-9 && star <= r.psi + params.epsilon + pad);
    }

    /// Three contacts 120° apart on a sphere of radius 30 mm, μ = 0.5, f_max = 2 N;
    /// task area fx, fy ∈ [−F, F] N.
    fn planar_case(f: f64) -> (GripMatrix, GraspCones, TaskPolytope) {
        let c = tripod();
        let a = ForceArea::zero()
            .with(WrenchComponent::Fx, -f, f)
            .and_then(|a| a.with(WrenchComponent::Fy, -f, f))
            .unwrap();
        (
            GripMatrix::new(&c),
            GraspCones::uniform(&c, 2.0, ConeShape::Circular).unwrap(),
            TaskPolytope::from_area(&a),
        )
    }

    /// Every wrench of the area, not only the corners, is held (Ψ concave in w):
    /// a 3 × 3 × 3 grid inside the peg-in-hole box.
    #[test]
    fn interior_wrenches_are_held() {
        let (_c, gm, cs, _poly) = peg_setup();
        let area = ForceArea::zero()
            .with(WrenchComponent::Fx, 0.0, 0.55)
            .and_then(|a| a.with(WrenchComponent::Fz, 0.0, 0.32))
            .and_then(|a| a.with(WrenchComponent::My, -0.033, 0.0))
            .unwrap();
        let r = interval_search(
            &gm,
            &cs,
            &TaskPolytope::from_area(&area),
            &Default::default(),
        )
        .unwrap();
        for i in 0..27 {
            let t = |k: usize| [0.25, 0.5, 0.75][k % 3];
            let w = area.at(&[t(i), 0.0, t(i / 3), 0.0, t(i / 9), 0.0]);
            let psi = cs.stability(&gm.force(&w, &r.lambda)).unwrap().psi;
            assert!(psi >= r.psi, "{w:?}: Ψ = {psi}");
        }
    }

    /// A corner that cannot be held even alone is named with the limiting contact:
    /// F = 2 N, corner 0 = (−2, −2, 0) N, best Ψ = −0.2356 N.
    #[test]
    fn uncompensable_corner_is_named() {
        let (gm, cs, poly) = planar_case(2.0);
        let e = interval_search(&gm, &cs, &poly, &Default::default()).unwrap_err();
        assert_eq!(e.code(), RunCode::GraspInfeasible);
        match &e {
            StabilityError::CornerNotCompensable {
                corner,
                wrench,
                contact,
                best,
                ..
            } => {
                assert_eq!(*corner, 0);
                assert_eq!(wrench.force, Vector3::new(-2.0, -2.0, 0.0));
                assert!((best + 0.235_593).abs() < 1e-5, "{best}");
                // The named contact is (one of) the weakest at that corner's optimum
                // (c1 and c2 tie by symmetry).
                let g = stability::most_stable(&gm, &cs, wrench, Some(0.0)).unwrap();
                let st = cs.stability(&g.f).unwrap();
                let i = (0..3).find(|&i| cs.name(i) == contact).unwrap();
                assert!((st.per_contact[i] - best).abs() < 1e-6);
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(e.to_string().contains("corner wrench 0"));
    }

    /// F = 1 N: each corner alone reaches Ψ ≥ 0.1912 N, one λ for all only 0.1636 N.
    /// Asking Ψ_min = 0.18 N names the corner and contact of the common optimum.
    #[test]
    fn no_common_internal_force_is_named() {
        let (gm, cs, poly) = planar_case(1.0);
        let r = interval_search(&gm, &cs, &poly, &Default::default()).unwrap();
        assert!(
            (r.interval.1 - 0.191_220_380_8).abs() < 1e-6,
            "{:?}",
            r.interval
        );
        assert!((r.psi - 0.163_618_07).abs() < 2e-5, "{}", r.psi);
        let params = IntervalSearchParams {
            psi_min: 0.18,
            ..Default::default()
        };
        let e = interval_search(&gm, &cs, &poly, &params).unwrap_err();
        match &e {
            StabilityError::NoCommonInternalForce {
                corner,
                wrench,
                contact,
                required,
                best,
            } => {
                assert_eq!(*required, 0.18);
                assert!((best - r.psi).abs() < params.epsilon + 1e-6, "{best}");
                assert_eq!(*wrench, poly.corners[*corner]);
                // The weakest contact at that corner really is at Ψ = best.
                let (lambda, _) = max_min(
                    &gm,
                    &cs,
                    &poly
                        .corners
                        .iter()
                        .map(|w| gm.particular(w))
                        .collect::<Vec<_>>(),
                )
                .unwrap();
                let st = cs.stability(&gm.force(wrench, &lambda)).unwrap();
                assert_eq!(cs.name(st.weakest), contact);
                assert!((st.psi - best).abs() < 1e-12);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    /// With Ψ_max set below the common optimum the search stops at once (no
    /// bisection); the pyramid variant is no more stable than the cone.
    #[test]
    fn reachable_upper_bound_and_pyramid() {
        let (gm, cs, poly) = planar_case(1.0);
        let params = IntervalSearchParams {
            psi_max: Some(0.1),
            ..Default::default()
        };
        let r = interval_search(&gm, &cs, &poly, &params).unwrap();
        assert_eq!((r.iterations, r.psi), (0, 0.1));
        assert!(r.corner_psi.iter().all(|&p| p >= 0.1));
        let cone = interval_search(&gm, &cs, &poly, &Default::default()).unwrap();
        let c = tripod();
        let pyr = GraspCones::uniform(&c, 2.0, ConeShape::Pyramid { facets: 4 }).unwrap();
        let p = interval_search(&gm, &pyr, &poly, &Default::default()).unwrap();
        assert!(p.psi <= cone.psi + 1e-5 && p.psi > 0.0);
        for (w, f) in poly.corners.iter().zip(&p.corner_forces) {
            assert!(pyr.stability(f).unwrap().psi >= p.psi);
            assert!(gm.residual(f, w).norm() <= 1e-9 * (w.norm() + f.norm()));
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let (gm, cs, poly) = planar_case(1.0);
        for params in [
            IntervalSearchParams {
                epsilon: 0.0,
                ..Default::default()
            },
            IntervalSearchParams {
                psi_min: -1.0,
                ..Default::default()
            },
            IntervalSearchParams {
                psi_min: 0.1,
                psi_max: Some(0.05),
                ..Default::default()
            },
        ] {
            let e = interval_search(&gm, &cs, &poly, &params).unwrap_err();
            assert_eq!(e.code(), RunCode::GraspInvalid);
        }
        let empty = TaskPolytope {
            corners: vec![],
            free: vec![],
        };
        assert!(interval_search(&gm, &cs, &empty, &Default::default()).is_err());
    }

    /// The paper's loop (one security search per bisection step) and the max-min
    /// oracle find the same Ψ_0 within ε, and both λ hold every corner.
    #[test]
    fn both_oracles_agree_on_peg_area() {
        let (_c, gm, cs, poly) = peg_setup();
        let fast = interval_search(&gm, &cs, &poly, &Default::default()).unwrap();
        let paper = interval_search(
            &gm,
            &cs,
            &poly,
            &IntervalSearchParams {
                oracle: BisectionOracle::Feasibility,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(
            (fast.psi - paper.psi).abs() < 1e-5,
            "{} {}",
            fast.psi,
            paper.psi
        );
        assert!(paper.psi_upper - paper.psi < 1e-5);
        for r in [&fast, &paper] {
            assert!(r.corner_psi.iter().all(|&p| p >= r.psi));
        }
    }
}
