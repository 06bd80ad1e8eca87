//! Inverse kinematics of one finger (the Karlsruhe paper §3.2: joint angles from fingertip
//! positions, and joint velocities from fingertip velocities through the finger
//! Jacobian J): damped least squares (Levenberg–Marquardt) for the position of a
//! point fixed in the last link (and its orientation when the finger has ≥ 6
//! joints), joint limits kept by projection with an active set, warm start from
//! the previous q, and the velocity-level step `θ̇ = J⁺ v`.
//!
//! Symbols: θ = q (joint positions), J (point or tip Jacobian), e = target −
//! current (residual), μ (Levenberg–Marquardt damping).

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use super::jacobian::{point_jacobian_of, spatial_jacobian_of};
use super::kinematics::{chain, chain_into, FingerKinematics};
use super::model::{FingerModel, HandError, JointKind};
use crate::math::buffers::{shaped, sized};
use crate::math::dense::{chol, chol_solve};
use crate::math::{Pose, Twist};

/// Why an inverse-kinematics problem has no solution.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// The target is out of the finger's reach (with its joint limits): the best
    /// point the finger reaches is `distance_m` from it.
    Unreachable {
        /// Finger name.
        finger: String,
        /// Distance from the target to the closest point reached (m).
        distance_m: f64,
    },
    /// The target is reachable only with joint `joint` beyond its limits: the
    /// solution found without limits needs `required`, outside `[lo, hi]`; with
    /// limits the closest point is `distance_m` away.
    JointLimit {
        /// Finger name.
        finger: String,
        /// Joint index (0 = closest to the base).
        joint: usize,
        /// Joint value the target needs (rad or m).
        required: f64,
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
        /// Distance from the target to the closest point reached within limits (m).
        distance_m: f64,
    },
    /// An orientation target needs at least `needed` joints; the finger has `dof`.
    TooFewJoints {
        /// Finger name.
        finger: String,
        /// Joints of the finger.
        dof: usize,
        /// Joints needed.
        needed: usize,
    },
    /// Bad input (wrong length, NaN, ...).
    Hand(HandError),
}

impl std::fmt::Display for IkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkError::Unreachable { finger, distance_m } => write!(
                f,
                "target out of reach of finger `{finger}`: the closest reachable point is {:.3} mm away",
                distance_m * 1e3
            ),
            IkError::JointLimit {
                finger,
                joint,
                required,
                lo,
                hi,
                distance_m,
            } => write!(
                f,
                "finger `{finger}` reaches the target only with joint {} at {required:.6}, outside [{lo:.6}, {hi:.6}]; within limits it stays {:.3} mm away",
                joint + 1,
                distance_m * 1e3
            ),
            IkError::TooFewJoints {
                finger,
                dof,
                needed,
            } => write!(
                f,
                "finger `{finger}` has {dof} joints; orientation control needs {needed}"
            ),
            IkError::Hand(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for IkError {}

impl From<HandError> for IkError {
    fn from(e: HandError) -> Self {
        IkError::Hand(e)
    }
}

/// What the finger should reach (hand frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkTarget {
    /// The point `p_tip` of the last link at this position.
    Position(Point3<f64>),
    /// The tip frame moved so that the point `p_tip` is at the pose's origin and
    /// the tip axes are the pose's axes (fingers with ≥ 6 joints).
    Pose(Pose),
}

/// Solver settings. Defaults: 1e-10 m and 1e-10 rad, 500 iterations per start,
/// initial damping 1e-9 of the largest diagonal entry of JᵀJ (a warm start's
/// first step is Gauss–Newton's; a rejected step grows it fourfold), orientation
/// weighted by a 50 mm length (rad → m), 8 restarts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Position tolerance (m).
    pub tolerance_m: f64,
    /// Orientation tolerance (rad), for [`IkTarget::Pose`].
    pub tolerance_rad: f64,
    /// Iteration limit (Jacobian evaluations).
    pub max_iterations: usize,
    /// Initial damping relative to the largest diagonal entry of JᵀJ.
    pub initial_damping: f64,
    /// Length (m) that converts orientation error (rad) into the residual.
    pub orientation_length_m: f64,
    /// Further starting points tried (spread over the joint ranges by a Halton
    /// sequence) when the warm start does not converge.
    pub restarts: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-10,
            tolerance_rad: 1e-10,
            max_iterations: 500,
            initial_damping: 1e-9,
            orientation_length_m: 0.05,
            restarts: 8,
        }
    }
}

/// A converged IK solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint positions, inside the limits.
    pub q: DVector<f64>,
    /// Iterations used.
    pub iterations: usize,
    /// Remaining position error (m).
    pub position_error_m: f64,
    /// Remaining orientation error (rad), 0 for position targets.
    pub orientation_error_rad: f64,
}

/// The residual at one iterate, with the finger's kinematics there: the chain the
/// solution's caller keeps, so that a solve costs no forward-kinematics pass of
/// its own after the last iterate.
#[derive(Debug, Clone)]
struct Residual {
    e: DVector<f64>,
    j: DMatrix<f64>,
    pos: f64,
    rot: f64,
    /// The chain at `kq`, of the finger [`IkWorkspace`]'s key names.
    k: FingerKinematics,
    /// The joint positions `k` was computed at (empty: none yet).
    kq: DVector<f64>,
}

impl Residual {
    fn empty() -> Self {
        Self {
            e: DVector::zeros(0),
            j: DMatrix::zeros(0, 0),
            pos: 0.0,
            rot: 0.0,
            k: FingerKinematics {
                links: Vec::new(),
                axes: Vec::new(),
                origins: Vec::new(),
                tip: Pose::identity(),
            },
            kq: DVector::zeros(0),
        }
    }

    /// The residual at `q`, written into `self` (its buffers reused): one
    /// forward-kinematics pass, then [`Residual::of_kept_chain`].
    fn compute(
        &mut self,
        finger: &FingerModel,
        q: &DVector<f64>,
        p_tip: &Vector3<f64>,
        target: &IkTarget,
        opts: &IkOptions,
    ) {
        chain_into(finger, q, &mut self.k);
        sized(&mut self.kq, q.len());
        self.kq.copy_from(q);
        self.of_kept_chain(finger, p_tip, target, opts);
    }

    /// The residual and its Jacobian from the chain already in `self.k` (no
    /// forward-kinematics pass): what [`Residual::compute`] gives at `self.kq`.
    fn of_kept_chain(
        &mut self,
        finger: &FingerModel,
        p_tip: &Vector3<f64>,
        target: &IkTarget,
        opts: &IkOptions,
    ) {
        let k = &self.k;
        let x = k.tip_point(p_tip);
        match target {
            IkTarget::Position(t) => {
                let e = t - x;
                self.pos = e.norm();
                self.rot = 0.0;
                sized(&mut self.e, 3);
                self.e.copy_from_slice(e.as_slice());
                // The point Jacobian's columns (`point_jacobian_of`) straight into J.
                let n = finger.dof();
                shaped(&mut self.j, 3, n);
                let jm = self.j.as_mut_slice();
                for (i, joint) in finger.joints.iter().enumerate() {
                    let a = k.axes[i];
                    let col = match joint.kind {
                        JointKind::Revolute => a.cross(&(x.coords - k.origins[i])),
                        JointKind::Prismatic => a,
                    };
                    jm[3 * i..3 * i + 3].copy_from_slice(col.as_slice());
                }
            }
            IkTarget::Pose(t) => {
                let jp = point_jacobian_of(finger, k, p_tip);
                let ep = t.translation.vector - x.coords;
                // Rotation error in the hand frame: log(R_t R⁻¹), consistent with ω.
                let er = (t.rotation * k.tip.rotation.inverse()).scaled_axis();
                let js = spatial_jacobian_of(finger, k);
                let l = opts.orientation_length_m;
                let n = finger.dof();
                let mut j = DMatrix::zeros(6, n);
                let mut e = DVector::zeros(6);
                for c in 0..n {
                    for r in 0..3 {
                        j[(r, c)] = jp[(r, c)];
                        j[(r + 3, c)] = js[(r + 3, c)] * l;
                    }
                }
                for r in 0..3 {
                    e[r] = ep[r];
                    e[r + 3] = er[r] * l;
                }
                self.pos = ep.norm();
                self.rot = er.norm();
                self.e = e;
                self.j = j;
            }
        }
    }
}

/// The finger whose chains a workspace keeps, as the bits of every number its
/// forward kinematics reads besides q, in this order: the base, then per joint its
/// kind (0 revolute, 1 prismatic), axis and offset, then the tip offset (not the
/// limits, the radius or the inertias, which the chain ignores); a pose as its
/// translation, then its quaternion's coordinates. A kept chain is reused only
/// for a finger equal to it bit for bit, so another finger, or the same finger
/// changed, computes its chain afresh.
#[derive(Debug, Clone, Default)]
struct ChainKey(Vec<u64>);

impl ChainKey {
    /// Feeds the key's numbers of `finger` to `f`, a slice at a time.
    fn walk(finger: &FingerModel, mut f: impl FnMut(&[f64]) -> bool) -> bool {
        let pose = |p: &Pose, f: &mut dyn FnMut(&[f64]) -> bool| {
            f(p.translation.vector.as_slice()) && f(p.rotation.coords.as_slice())
        };
        pose(&finger.base, &mut f)
            && finger.joints.iter().all(|j| {
                let kind = match j.kind {
                    JointKind::Revolute => 0.0,
                    JointKind::Prismatic => 1.0,
                };
                f(&[kind]) && f(j.axis.as_slice()) && pose(&j.offset, &mut f)
            })
            && pose(&finger.tip.offset, &mut f)
    }

    fn matches(&self, finger: &FingerModel) -> bool {
        let mut rest = self.0.as_slice();
        Self::walk(finger, |xs| {
            if rest.len() < xs.len() {
                return false;
            }
            let (head, tail) = rest.split_at(xs.len());
            rest = tail;
            head.iter().zip(xs).all(|(a, b)| *a == b.to_bits())
        }) && rest.is_empty()
    }

    fn record(&mut self, finger: &FingerModel) {
        self.0.clear();
        Self::walk(finger, |xs| {
            self.0.extend(xs.iter().map(|x| x.to_bits()));
            true
        });
    }
}

/// `a` and `b` of one length and equal bit for bit (−0 ≠ +0).
fn same_bits(a: &DVector<f64>, b: &DVector<f64>) -> bool {
    a.len() == b.len()
        && a.as_slice()
            .iter()
            .zip(b.as_slice())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

fn converged(r: &Residual, opts: &IkOptions) -> bool {
    r.pos <= opts.tolerance_m && r.rot <= opts.tolerance_rad
}

/// Joints at a limit whose descent direction `g = Jᵀe` pushes them outward,
/// written into `active`.
fn active_set_into(
    finger: &FingerModel,
    q: &DVector<f64>,
    g: &DVector<f64>,
    limits: bool,
    active: &mut Vec<bool>,
) {
    active.clear();
    active.extend(finger.joints.iter().enumerate().map(|(i, j)| {
        limits && ((q[i] <= j.limits.lo && g[i] < 0.0) || (q[i] >= j.limits.hi && g[i] > 0.0))
    }));
}

/// Joints at a limit whose descent direction `g = Jᵀe` pushes them outward.
fn active_set(finger: &FingerModel, q: &DVector<f64>, g: &DVector<f64>, limits: bool) -> Vec<bool> {
    let mut active = Vec::new();
    active_set_into(finger, q, g, limits, &mut active);
    active
}

/// Clamps `q` into the joint limits in place, when `limits` (the value
/// [`FingerModel::clamp`] gives).
fn project(finger: &FingerModel, q: &mut DVector<f64>, limits: bool) {
    if limits {
        for (x, j) in q.as_mut_slice().iter_mut().zip(&finger.joints) {
            *x = j.limits.clamp(*x);
        }
    }
}

/// The k-th (k ≥ 1) point of a Halton sequence over the joint box, one prime
/// base per joint.
fn halton_start(finger: &FingerModel, k: usize) -> DVector<f64> {
    const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    DVector::from_iterator(
        finger.dof(),
        finger.joints.iter().enumerate().map(|(i, j)| {
            let base = PRIMES[i % PRIMES.len()];
            let (mut f, mut x, mut n) = (1.0, 0.0, k);
            while n > 0 {
                f /= base as f64;
                x += f * (n % base) as f64;
                n /= base;
            }
            j.limits.lo + x * (j.limits.hi - j.limits.lo)
        }),
    )
}

/// The buffers of the inverse kinematics, kept by a caller that solves every step
/// (the projection of the fingers onto the contact constraint, one workspace per
/// finger): a warm-started solve allocates nothing once they are sized, and leaves
/// its solution here, q and the finger's kinematics at q ([`IkWorkspace::q`],
/// [`IkWorkspace::kinematics`]).
///
/// The workspace owns that chain and keeps it for the next solve: a solve whose
/// start, once clamped into the limits, equals the q of the kept chain bit for
/// bit, for a finger equal bit for bit to the one it was computed for (base,
/// joints' kinds, axes and offsets, tip offset), takes its first residual and
/// Jacobian from the kept chain instead of a forward-kinematics pass. Anything
/// else (another q, another or a changed finger) computes it afresh; the target
/// and the point `p_tip` never enter the chain, only the residual, which is
/// always recomputed. Callers read the chain ([`IkWorkspace::kinematics`]) or copy
/// it ([`IkWorkspace::copy_kinematics_into`]); none can change it.
#[derive(Debug, Clone)]
pub struct IkWorkspace {
    q: DVector<f64>,
    q_new: DVector<f64>,
    dq: DVector<f64>,
    g: DVector<f64>,
    rhs: DVector<f64>,
    /// JᵀJ (column-major n × n).
    jtj: Vec<f64>,
    /// JᵀJ + μI, factorised in place ([`chol`]).
    a: Vec<f64>,
    active: Vec<bool>,
    r: Residual,
    r_new: Residual,
    /// The finger of the chains in `r` and `r_new`.
    key: ChainKey,
    /// Forward-kinematics passes so far.
    passes: u64,
}

impl Default for IkWorkspace {
    fn default() -> Self {
        Self::new()
    }
}

impl IkWorkspace {
    /// Empty buffers, sized by the first solve.
    pub fn new() -> Self {
        Self {
            q: DVector::zeros(0),
            q_new: DVector::zeros(0),
            dq: DVector::zeros(0),
            g: DVector::zeros(0),
            rhs: DVector::zeros(0),
            jtj: Vec::new(),
            a: Vec::new(),
            active: Vec::new(),
            r: Residual::empty(),
            r_new: Residual::empty(),
            key: ChainKey::default(),
            passes: 0,
        }
    }

    /// The joint positions of the last solve (its solution when it converged).
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// The finger's kinematics at [`IkWorkspace::q`]: bit for bit
    /// `forward_kinematics(finger, q)`.
    pub fn kinematics(&self) -> &FingerKinematics {
        &self.r.k
    }

    /// Copies the kinematics at [`IkWorkspace::q`] into `k`, reusing its vectors
    /// (no allocation once they are sized); the workspace keeps its own for the
    /// next solve's warm start.
    pub fn copy_kinematics_into(&self, k: &mut FingerKinematics) {
        k.copy_from(&self.r.k);
    }

    /// The forward-kinematics passes of every solve in this workspace so far (one
    /// per residual evaluated, less those taken from the kept chain).
    pub fn forward_kinematics_passes(&self) -> u64 {
        self.passes
    }
}

/// Levenberg–Marquardt with projection from `ws.q`; leaves the final q and its
/// residual in `ws.q`, `ws.r` and returns the iterations.
fn lm(
    ws: &mut IkWorkspace,
    finger: &FingerModel,
    target: &IkTarget,
    p_tip: &Vector3<f64>,
    opts: &IkOptions,
    limits: bool,
) -> usize {
    let IkWorkspace {
        q, r, key, passes, ..
    } = ws;
    project(finger, q, limits);
    // The kept chain, when it is this finger's at this q (see `IkWorkspace`).
    let same_finger = key.matches(finger);
    if !same_finger {
        key.record(finger);
    }
    if same_finger && same_bits(&r.kq, q) {
        r.of_kept_chain(finger, p_tip, target, opts);
    } else {
        r.compute(finger, q, p_tip, target, opts);
        *passes += 1;
    }
    // J's shape is the same at every iterate: the common 3 × 3 (a point on a
    // three-joint finger) as constants, so that its loops are unrolled; the
    // arithmetic is the same either way.
    let shape = r.j.shape();
    if shape == (3, 3) {
        lm_iterations(ws, finger, target, p_tip, opts, limits, 3, 3)
    } else {
        lm_iterations(ws, finger, target, p_tip, opts, limits, shape.0, shape.1)
    }
}

/// The iterations of [`lm`] from the residual in `ws.r`, J `rows × cols`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lm_iterations(
    ws: &mut IkWorkspace,
    finger: &FingerModel,
    target: &IkTarget,
    p_tip: &Vector3<f64>,
    opts: &IkOptions,
    limits: bool,
    rows: usize,
    cols: usize,
) -> usize {
    let n = cols;
    let IkWorkspace {
        q,
        q_new,
        dq,
        g,
        rhs,
        jtj,
        a,
        active,
        r,
        r_new,
        passes,
        ..
    } = ws;
    let mut cost = r.e.norm_squared();
    let mut mu = -1.0;
    let mut it = 0;
    while it < opts.max_iterations && !converged(r, opts) {
        it += 1;
        // g = Jᵀe and JᵀJ by columns of J (n is a finger's few joints: plain
        // loops over the kept storage, no matrix temporaries).
        let jm = r.j.as_slice();
        let col = |i: usize| &jm[i * rows..(i + 1) * rows];
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(u, v)| u * v).sum::<f64>();
        sized(g, cols);
        for i in 0..cols {
            g[i] = dot(col(i), r.e.as_slice());
        }
        jtj.resize(cols * cols, 0.0);
        for i in 0..cols {
            for j in 0..=i {
                let v = dot(col(i), col(j));
                jtj[i * cols + j] = v;
                jtj[j * cols + i] = v;
            }
        }
        active_set_into(finger, q, g, limits, active);
        sized(rhs, cols);
        rhs.copy_from(g);
        for i in (0..n).filter(|&i| active[i]) {
            for k in 0..cols {
                jtj[i * cols + k] = 0.0;
                jtj[k * cols + i] = 0.0;
            }
            jtj[i * cols + i] = 1.0;
            rhs[i] = 0.0;
        }
        let scale = (0..n)
            .map(|i| jtj[i * cols + i])
            .fold(0.0, f64::max)
            .max(1e-30);
        if mu < 0.0 {
            mu = opts.initial_damping * scale;
        }
        let mut accepted = false;
        while mu <= 1e12 * scale {
            // A = JᵀJ + μI with μ > 0 is symmetric positive definite.
            a.clear();
            a.extend_from_slice(jtj);
            for i in 0..n {
                a[i * cols + i] += mu;
            }
            sized(dq, cols);
            dq.copy_from(rhs);
            // A is symmetric: its row-major and column-major forms agree.
            if !chol(a, cols) {
                mu *= 4.0;
                continue;
            }
            chol_solve(a, cols, dq.as_mut_slice());
            sized(q_new, cols);
            q_new.copy_from(q);
            for (x, d) in q_new.as_mut_slice().iter_mut().zip(dq.as_slice()) {
                *x += d;
            }
            project(finger, q_new, limits);
            r_new.compute(finger, q_new, p_tip, target, opts);
            *passes += 1;
            let c_new = r_new.e.norm_squared();
            if c_new < cost {
                // The step q_new − q, in dq (no longer needed).
                dq.copy_from(q_new);
                for (d, x) in dq.as_mut_slice().iter_mut().zip(q.as_slice()) {
                    *d -= x;
                }
                let step = dq.norm();
                std::mem::swap(q, q_new);
                std::mem::swap(r, r_new);
                let gain = cost - c_new;
                cost = c_new;
                mu = (mu / 3.0).max(1e-15 * scale);
                accepted = true;
                // Stagnation: the step no longer changes q or the cost.
                if step <= 1e-15 * (1.0 + q.norm()) || gain <= 1e-30 {
                    return it;
                }
                break;
            }
            mu *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    it
}

/// Solves for joint positions that bring the point `p_tip` (tip-frame
/// coordinates; zero = hemisphere centre) to `target`, starting from `q0`
/// (warm start: pass the previous q). Joint limits hold in the result.
pub fn solve(
    finger: &FingerModel,
    target: &IkTarget,
    p_tip: &Vector3<f64>,
    q0: &DVector<f64>,
    opts: &IkOptions,
) -> Result<IkSolution, IkError> {
    let mut ws = IkWorkspace::new();
    let s = solve_in(&mut ws, finger, target, p_tip, q0, opts)?;
    Ok(IkSolution {
        q: ws.q,
        iterations: s.iterations,
        position_error_m: s.position_error_m,
        orientation_error_rad: s.orientation_error_rad,
    })
}

/// [`solve`] in the buffers of `ws`: the solution's q and the finger's kinematics
/// there stay in `ws` ([`IkWorkspace::q`], [`IkWorkspace::kinematics`]); the `q`
/// of the returned value is empty. A warm start that converges allocates nothing
/// once `ws` is sized.
pub fn solve_in(
    ws: &mut IkWorkspace,
    finger: &FingerModel,
    target: &IkTarget,
    p_tip: &Vector3<f64>,
    q0: &DVector<f64>,
    opts: &IkOptions,
) -> Result<IkSolution, IkError> {
    finger.check_q(q0, "initial joint positions")?;
    let finite = match target {
        IkTarget::Position(p) => p.iter().all(|x| x.is_finite()),
        IkTarget::Pose(t) => {
            t.translation.vector.iter().all(|x| x.is_finite())
                && t.rotation.coords.iter().all(|x| x.is_finite())
        }
    } && p_tip.iter().all(|x| x.is_finite());
    if !finite {
        return Err(HandError::NonFinite {
            finger: finger.name.clone(),
            what: "IK target",
        }
        .into());
    }
    if matches!(target, IkTarget::Pose(_)) && finger.dof() < 6 {
        return Err(IkError::TooFewJoints {
            finger: finger.name.clone(),
            dof: finger.dof(),
            needed: 6,
        });
    }
    // With a pose target, the point p_tip is placed at the pose origin. First
    // the warm start, then (only if that fails) deterministic restarts spread
    // over the joint ranges; the best failure is the one reported.
    let mut iterations = 0;
    let mut best: Option<(DVector<f64>, Residual)> = None;
    for k in 0..=opts.restarts {
        if k == 0 {
            sized(&mut ws.q, q0.len());
            ws.q.copy_from(q0);
        } else {
            ws.q = halton_start(finger, k);
        }
        iterations += lm(ws, finger, target, p_tip, opts, true);
        let r = &ws.r;
        if converged(r, opts) {
            return Ok(IkSolution {
                q: DVector::zeros(0),
                iterations,
                position_error_m: r.pos,
                orientation_error_rad: r.rot,
            });
        }
        if best.as_ref().is_none_or(|(_, b)| r.e.norm() < b.e.norm()) {
            best = Some((ws.q.clone(), r.clone()));
        }
    }
    // The loop ran at least once (the warm start).
    let (q, r) = best.expect("at least one start");
    let distance_m = r.pos;
    // Is a limit the reason? Retry without limits from the constrained optimum.
    let g = r.j.transpose() * &r.e;
    if active_set(finger, &q, &g, true).iter().any(|&a| a) {
        ws.q = q.clone();
        lm(ws, finger, target, p_tip, opts, false);
        let (qf, rf) = (&ws.q, &ws.r);
        if converged(rf, opts) {
            let worst = finger
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let v = qf[i];
                    (i, (j.limits.lo - v).max(v - j.limits.hi))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((joint, excess)) = worst {
                if excess > 0.0 {
                    let l = finger.joints[joint].limits;
                    return Err(IkError::JointLimit {
                        finger: finger.name.clone(),
                        joint,
                        required: qf[joint],
                        lo: l.lo,
                        hi: l.hi,
                        distance_m,
                    });
                }
            }
        }
    }
    Err(IkError::Unreachable {
        finger: finger.name.clone(),
        distance_m,
    })
}

/// Damped pseudo-inverse solve `x = Jᵀ(JJᵀ + λ²I)⁻¹ b` through the SVD, with the
/// joints flagged in `locked` held still.
fn damped_pinv_solve(
    j: &DMatrix<f64>,
    b: &DVector<f64>,
    lambda: f64,
    locked: &[bool],
) -> DVector<f64> {
    let mut jl = j.clone();
    for (i, &l) in locked.iter().enumerate() {
        if l {
            jl.column_mut(i).fill(0.0);
        }
    }
    let svd = jl.svd(true, true);
    // Both factors were requested above.
    let (u, vt) = (svd.u.expect("U computed"), svd.v_t.expect("Vᵀ computed"));
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let mut x = DVector::zeros(j.ncols());
    for (k, &s) in svd.singular_values.iter().enumerate() {
        let w = if lambda > 0.0 {
            s / (s * s + lambda * lambda)
        } else if s > 1e-12 * smax.max(1e-300) {
            1.0 / s
        } else {
            0.0
        };
        let c = u.column(k).dot(b) * w;
        x += vt.row(k).transpose() * c;
    }
    for (i, &l) in locked.iter().enumerate() {
        if l {
            x[i] = 0.0;
        }
    }
    x
}

fn velocity_with_limits(
    finger: &FingerModel,
    q: &DVector<f64>,
    j: &DMatrix<f64>,
    v: &DVector<f64>,
    lambda: f64,
) -> DVector<f64> {
    let n = finger.dof();
    let mut locked = vec![false; n];
    loop {
        let qd = damped_pinv_solve(j, v, lambda, &locked);
        let mut changed = false;
        for (i, jt) in finger.joints.iter().enumerate() {
            let out =
                (q[i] <= jt.limits.lo && qd[i] < 0.0) || (q[i] >= jt.limits.hi && qd[i] > 0.0);
            if out && !locked[i] {
                locked[i] = true;
                changed = true;
            }
        }
        if !changed {
            return qd;
        }
    }
}

/// Velocity-level IK `θ̇ = J⁺ v` for the point `p_tip` of the last link moving
/// at `v` (hand frame, m/s). `damping` λ (m) regularises near singularities
/// (`J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹`; 0 = plain pseudo-inverse); joints at a limit are not
/// driven further out.
pub fn velocity_step(
    finger: &FingerModel,
    q: &DVector<f64>,
    p_tip: &Vector3<f64>,
    v: &Vector3<f64>,
    damping: f64,
) -> Result<DVector<f64>, IkError> {
    finger.check_q(q, "joint positions")?;
    if !(v.iter().all(|x| x.is_finite()) && damping.is_finite() && damping >= 0.0) {
        return Err(HandError::NonFinite {
            finger: finger.name.clone(),
            what: "velocity target or damping",
        }
        .into());
    }
    let k = chain(finger, q);
    let jp = point_jacobian_of(finger, &k, p_tip);
    let j = DMatrix::from_column_slice(3, finger.dof(), jp.as_slice());
    Ok(velocity_with_limits(
        finger,
        q,
        &j,
        &DVector::from_column_slice(v.as_slice()),
        damping,
    ))
}

/// Velocity-level IK for a full tip twist: `twist.linear` is the velocity of the
/// tip centre and `twist.angular` the angular velocity, both in the hand frame.
/// Least squares when the finger has fewer than 6 joints.
pub fn twist_step(
    finger: &FingerModel,
    q: &DVector<f64>,
    twist: &Twist,
    damping: f64,
) -> Result<DVector<f64>, IkError> {
    finger.check_q(q, "joint positions")?;
    let tv = twist.to_vector();
    if !(tv.iter().all(|x| x.is_finite()) && damping.is_finite() && damping >= 0.0) {
        return Err(HandError::NonFinite {
            finger: finger.name.clone(),
            what: "twist or damping",
        }
        .into());
    }
    let k = chain(finger, q);
    let jp = point_jacobian_of(finger, &k, &Vector3::zeros());
    let js = spatial_jacobian_of(finger, &k);
    let n = finger.dof();
    let mut j = DMatrix::zeros(6, n);
    for c in 0..n {
        for r in 0..3 {
            j[(r, c)] = jp[(r, c)];
            j[(r + 3, c)] = js[(r + 3, c)];
        }
    }
    Ok(velocity_with_limits(
        finger,
        q,
        &j,
        &DVector::from_column_slice(tv.as_slice()),
        damping,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::jacobian::point_jacobian;
    use crate::hand::kinematics::forward_kinematics;
    use crate::hand::model::{HandModel, Joint, JointLimits};
    use crate::hand::testutil::{random_q, Rng};
    use nalgebra::UnitQuaternion;

    /// A 6-R chain, axes z, y, y, x, y, x with 50/40/30 mm links and a 10 mm tip.
    fn six_r_arm() -> HandModel {
        let lim = JointLimits::degrees(-170.0, 170.0);
        let t = |x: f64| Pose::translation(x, 0.0, 0.0);
        let arm = FingerModel::new("arm", Pose::identity())
            .joint(Joint::revolute(Vector3::z(), Pose::identity(), lim, 1.0))
            .joint(Joint::revolute(Vector3::y(), t(0.05), lim, 1.0))
            .joint(Joint::revolute(Vector3::y(), t(0.04), lim, 1.0))
            .joint(Joint::revolute(Vector3::x(), t(0.03), lim, 1.0))
            .joint(Joint::revolute(Vector3::y(), Pose::identity(), lim, 1.0))
            .joint(Joint::revolute(Vector3::x(), Pose::identity(), lim, 1.0))
            .tip(0.005, t(0.01));
        HandModel::new("arm", vec![arm]).unwrap()
    }

    fn tip_at(f: &FingerModel, q: &DVector<f64>, p: &Vector3<f64>) -> Point3<f64> {
        forward_kinematics(f, q).unwrap().tip_point(p)
    }

    #[test]
    fn round_trip_fk_ik_within_1e9_m_for_every_preset() {
        // Reachable targets x = FK(q*) for random q* inside the limits; warm start
        // q* + uniform(±0.3) per joint (±10 mm prismatic), clamped. Asserted:
        // |FK(IK(x)) − x| ≤ 1e-9 m and the result inside the limits; 100 targets
        // per finger; point 2 mm off the tip centre.
        let p = Vector3::new(0.002, 0.0, 0.001);
        let mut rng = Rng::new(7);
        for hand in [
            HandModel::karlsruhe(),
            HandModel::styx(),
            HandModel::barkat(),
        ] {
            for f in hand.fingers() {
                for _ in 0..100 {
                    let qs = random_q(f, &mut rng);
                    let x = tip_at(f, &qs, &p);
                    let q0 = f.clamp(&DVector::from_iterator(
                        f.dof(),
                        qs.iter().zip(&f.joints).map(|(v, j)| {
                            let s = match j.kind {
                                crate::hand::JointKind::Revolute => 0.3,
                                crate::hand::JointKind::Prismatic => 0.01,
                            };
                            v + rng.range(-s, s)
                        }),
                    ));
                    let sol = solve(f, &IkTarget::Position(x), &p, &q0, &IkOptions::default())
                        .unwrap_or_else(|e| panic!("{} {}: {e}", hand.name, f.name));
                    let err = (tip_at(f, &sol.q, &p) - x).norm();
                    assert!(err <= 1e-9, "{} {}: {err}", hand.name, f.name);
                    for (v, j) in sol.q.iter().zip(&f.joints) {
                        assert!(j.limits.contains(*v, 0.0));
                    }
                }
            }
        }
    }

    #[test]
    fn cold_start_from_neutral_reaches_every_reachable_target() {
        // 100 targets FK(q*) per Karlsruhe and Styx finger, solved from the
        // neutral configuration (no warm start; restarts allowed): all within 1e-9 m.
        let mut rng = Rng::new(8);
        for hand in [HandModel::karlsruhe(), HandModel::styx()] {
            for f in hand.fingers() {
                for _ in 0..100 {
                    let x = tip_at(f, &random_q(f, &mut rng), &Vector3::zeros());
                    let sol = solve(
                        f,
                        &IkTarget::Position(x),
                        &Vector3::zeros(),
                        &f.neutral(),
                        &IkOptions::default(),
                    )
                    .unwrap_or_else(|e| panic!("{} {}: {e}", hand.name, f.name));
                    assert!((tip_at(f, &sol.q, &Vector3::zeros()) - x).norm() <= 1e-9);
                }
            }
        }
    }

    #[test]
    fn karlsruhe_ik_from_neutral_reaches_a_peg_grasp_point() {
        // A contact-like target 16 mm from the hand axis at z = −150 mm, on the
        // radius of finger f1's base (−y); solved from the neutral configuration.
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[0];
        let x = Point3::new(0.0, -0.016, -0.150);
        let sol = solve(
            f,
            &IkTarget::Position(x),
            &Vector3::zeros(),
            &f.neutral(),
            &IkOptions::default(),
        )
        .unwrap();
        assert!((tip_at(f, &sol.q, &Vector3::zeros()) - x).norm() <= 1e-9);
    }

    #[test]
    fn unreachable_target_reports_the_distance() {
        // Karlsruhe f1: the base x axis points down (−z_h). A target 200 mm below
        // the base along that axis is out of reach; the closest point is the
        // straight finger at l1 + l2 + l3 = 129 mm, so the distance is 71 mm.
        // Tolerance 1e-7 m.
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[0];
        let base = f.base.translation.vector;
        let x = Point3::from(base + Vector3::new(0.0, 0.0, -0.200));
        let q0 = DVector::from_vec(vec![0.1, 0.3, -0.4]);
        match solve(
            f,
            &IkTarget::Position(x),
            &Vector3::zeros(),
            &q0,
            &IkOptions::default(),
        ) {
            Err(IkError::Unreachable { finger, distance_m }) => {
                assert_eq!(finger, "f1");
                assert!((distance_m - 0.071).abs() < 1e-7, "distance {distance_m}");
            }
            other => panic!("expected Unreachable, got {other:?}"),
        }
        // Styx left finger: a target 40 cm from the base (reach 27.40 cm):
        // distance 40 − 27.40 = 12.60 cm.
        let hand = HandModel::styx();
        let f = &hand.fingers()[0];
        let base = f.base.translation.vector;
        let x = Point3::from(base + Vector3::new(0.4 * 0.6, 0.4 * 0.8, 0.0));
        match solve(
            f,
            &IkTarget::Position(x),
            &Vector3::zeros(),
            &DVector::from_vec(vec![0.2, 0.3]),
            &IkOptions::default(),
        ) {
            Err(IkError::Unreachable { distance_m, .. }) => {
                assert!(
                    (distance_m - (0.4 - 0.1524 - 0.1216)).abs() < 1e-7,
                    "{distance_m}"
                );
            }
            other => panic!("expected Unreachable, got {other:?}"),
        }
    }

    #[test]
    fn a_target_behind_a_limit_gives_joint_limit() {
        // Barkat c2 turns in [90°, 270°] about (0, b); a point on its circle at
        // angle 0° (x = +r) is reachable only beyond the limits. Expected:
        // JointLimit on joint 0, and the closest reachable point (at 90°) is
        // √2·r away. Tolerance 1e-7 m.
        let hand = HandModel::barkat();
        let f = &hand.fingers()[1];
        let r = crate::hand::presets::BARKAT_R_M;
        let b = crate::hand::presets::BARKAT_B_M;
        let x = Point3::new(r, b, 0.0);
        let q0 = DVector::from_element(1, 2.0);
        match solve(
            f,
            &IkTarget::Position(x),
            &Vector3::zeros(),
            &q0,
            &IkOptions::default(),
        ) {
            Err(IkError::JointLimit {
                joint,
                required,
                lo,
                hi,
                distance_m,
                ..
            }) => {
                assert_eq!(joint, 0);
                assert!(!(lo..=hi).contains(&required));
                assert!((distance_m - 2f64.sqrt() * r).abs() < 1e-7, "{distance_m}");
            }
            other => panic!("expected JointLimit, got {other:?}"),
        }
    }

    #[test]
    fn limits_are_kept_when_the_optimum_lies_on_them() {
        // Karlsruhe f1 with q2 capped at 10°: the target FK(0.1, 30°, 0.4) needs
        // q2 = 30° (the other branches are outside the limits too). Expected:
        // JointLimit on joint 2 (index 1) with required = 30° (1e-6 rad); the
        // constrained optimum keeps q2 ≤ 10° and stays ≥ 1 mm away.
        let hand = HandModel::karlsruhe();
        let mut f = hand.fingers()[0].clone();
        f.joints[1].limits = JointLimits::degrees(-90.0, 10.0);
        let qs = DVector::from_vec(vec![0.1, 30f64.to_radians(), 0.4]);
        let x = tip_at(&f, &qs, &Vector3::zeros());
        let q0 = DVector::zeros(3);
        match solve(
            &f,
            &IkTarget::Position(x),
            &Vector3::zeros(),
            &q0,
            &IkOptions::default(),
        ) {
            Err(IkError::JointLimit {
                finger,
                joint,
                required,
                hi,
                distance_m,
                ..
            }) => {
                assert_eq!((finger.as_str(), joint), ("f1", 1));
                assert!((required - 30f64.to_radians()).abs() < 1e-6, "{required}");
                assert_eq!(hi, 10f64.to_radians());
                assert!(distance_m > 1e-3, "{distance_m}");
            }
            other => panic!("expected JointLimit, got {other:?}"),
        }
    }

    #[test]
    fn velocity_step_tracks_v_and_respects_limits() {
        // λ = 0: J θ̇ = v to 1e-12 m/s at random non-singular configurations.
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[2];
        let mut rng = Rng::new(9);
        let p = Vector3::new(0.01, 0.0, 0.0);
        for _ in 0..50 {
            let q = random_q(f, &mut rng);
            let j = point_jacobian(f, &q, &p).unwrap();
            if (j.clone() * j.transpose()).determinant().abs() < 1e-14 {
                continue;
            }
            let v = Vector3::new(
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
            );
            let qd = velocity_step(f, &q, &p, &v, 0.0).unwrap();
            assert!((j * &qd - v).norm() < 1e-12);
        }
        // At q2 = upper limit, a velocity demanding q̇2 > 0 leaves joint 2 still.
        let q = DVector::from_vec(vec![0.0, f.joints[1].limits.hi, 0.3]);
        let j = point_jacobian(f, &q, &p).unwrap();
        let v = j.column(1).into_owned();
        let qd = velocity_step(f, &q, &p, &v, 0.0).unwrap();
        assert_eq!(qd[1], 0.0);
    }

    #[test]
    fn pose_target_needs_six_joints_and_a_6dof_chain_reaches_it() {
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[0];
        let t = IkTarget::Pose(Pose::identity());
        assert!(matches!(
            solve(
                f,
                &t,
                &Vector3::zeros(),
                &f.neutral(),
                &IkOptions::default()
            ),
            Err(IkError::TooFewJoints {
                dof: 3,
                needed: 6,
                ..
            })
        ));
        // A 6-R chain (axes z, y, y, x, y, x with 50/40/30 mm links): pose round
        // trip to 1e-9 m and 1e-9 rad from a warm start 0.2 rad off.
        let hand = six_r_arm();
        let f = &hand.fingers()[0];
        let mut rng = Rng::new(4);
        for _ in 0..20 {
            let qs = random_q(f, &mut rng).map(|v| v * 0.5);
            let target = forward_kinematics(f, &qs).unwrap().tip;
            let q0 = qs.map(|v| v + 0.2);
            let sol = solve(
                f,
                &IkTarget::Pose(target),
                &Vector3::zeros(),
                &q0,
                &IkOptions::default(),
            )
            .unwrap();
            let got = forward_kinematics(f, &sol.q).unwrap().tip;
            assert!((got.translation.vector - target.translation.vector).norm() < 1e-9);
            let dr: UnitQuaternion<f64> = got.rotation.inverse() * target.rotation;
            assert!(dr.angle() < 1e-9);
        }
    }

    /// Bits of a vector, for bit-for-bit comparisons.
    fn bits(v: &DVector<f64>) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Bits of a chain: every link, axis, origin and the tip.
    fn chain_bits(k: &FingerKinematics) -> Vec<u64> {
        let pose = |p: &Pose| {
            p.translation
                .vector
                .iter()
                .chain(p.rotation.coords.iter())
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        };
        let mut out = Vec::new();
        for l in &k.links {
            out.extend(pose(l));
        }
        for v in k.axes.iter().chain(&k.origins) {
            out.extend(v.iter().map(|x| x.to_bits()));
        }
        out.extend(pose(&k.tip));
        out
    }

    /// One solve in `ws` and the same solve in a fresh workspace: the same result
    /// bit for bit (q, iterations, errors, the kinematics at q, or the same error).
    /// Returns the forward-kinematics passes `ws` spent on it.
    fn same_as_fresh(
        ws: &mut IkWorkspace,
        f: &FingerModel,
        target: &IkTarget,
        p: &Vector3<f64>,
        q0: &DVector<f64>,
    ) -> u64 {
        let opts = IkOptions::default();
        let before = ws.forward_kinematics_passes();
        let kept = solve_in(ws, f, target, p, q0, &opts);
        let mut fresh_ws = IkWorkspace::new();
        let fresh = solve_in(&mut fresh_ws, f, target, p, q0, &opts);
        match (&kept, &fresh) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a.iterations, b.iterations);
                assert_eq!(a.position_error_m.to_bits(), b.position_error_m.to_bits());
                assert_eq!(
                    a.orientation_error_rad.to_bits(),
                    b.orientation_error_rad.to_bits()
                );
            }
            (a, b) => assert_eq!(a, b),
        }
        assert_eq!(bits(ws.q()), bits(fresh_ws.q()));
        assert_eq!(
            chain_bits(ws.kinematics()),
            chain_bits(fresh_ws.kinematics())
        );
        // The kept chain is the forward kinematics at the kept q.
        let fk = forward_kinematics(f, ws.q()).unwrap();
        assert_eq!(chain_bits(ws.kinematics()), chain_bits(&fk));
        ws.forward_kinematics_passes() - before
    }

    #[test]
    fn a_warm_start_from_the_kept_chain_equals_a_fresh_solve_bit_for_bit() {
        // Karlsruhe f1 tracking a target moving 2 µm a step (the rolling projection's
        // case), each solve from the last solution: bit for bit a fresh workspace's
        // solve, and one forward-kinematics pass fewer (the start's, from the chain
        // kept). Also with a point off the tip centre and with a pose target
        // (6-R chain), whose residual the kept chain gives too.
        let hand = HandModel::karlsruhe();
        let f = &hand.fingers()[0];
        let mut ws = IkWorkspace::new();
        let q_star = DVector::from_vec(vec![0.1, 0.3, 0.9]);
        let p = Vector3::new(0.002, 0.0, 0.001);
        let start = tip_at(f, &q_star, &p);
        let mut q = q_star.clone();
        let mut fresh_passes = 0;
        let mut kept_passes = 0;
        for k in 0..50 {
            let x = start + Vector3::new(2e-6, -1e-6, 1.5e-6) * k as f64;
            let target = IkTarget::Position(x);
            kept_passes += same_as_fresh(&mut ws, f, &target, &p, &q);
            let mut w = IkWorkspace::new();
            solve_in(&mut w, f, &target, &p, &q, &IkOptions::default()).unwrap();
            fresh_passes += w.forward_kinematics_passes();
            q = ws.q().clone();
        }
        // The first solve starts from a q no chain was kept for.
        assert_eq!(kept_passes, fresh_passes - 49);
        // The same q with another point p_tip: the chain is reused, the residual not.
        let x = tip_at(f, &q, &Vector3::zeros()) + Vector3::new(1e-5, 0.0, 0.0);
        let passes = same_as_fresh(&mut ws, f, &IkTarget::Position(x), &Vector3::zeros(), &q);
        assert!(passes >= 1);
        // A pose target on a 6-R chain (axes z, y, y, x, y, x), moving 2 µm and
        // 1 µrad a step.
        let hand = six_r_arm();
        let f = &hand.fingers()[0];
        let mut q = DVector::from_vec(vec![0.1, 0.2, -0.3, 0.4, 0.5, -0.6]);
        let start = forward_kinematics(f, &q).unwrap().tip;
        let mut ws = IkWorkspace::new();
        for k in 1..10 {
            let d = k as f64;
            let target = Pose::translation(2e-6 * d, 0.0, -1e-6 * d)
                * start
                * Pose::from_parts(
                    nalgebra::Translation3::identity(),
                    UnitQuaternion::from_scaled_axis(Vector3::new(1e-6 * d, 0.0, 0.0)),
                );
            same_as_fresh(&mut ws, f, &IkTarget::Pose(target), &Vector3::zeros(), &q);
            q = ws.q().clone();
        }
    }

    #[test]
    fn the_kept_chain_is_not_reused_for_another_q_finger_or_a_changed_finger() {
        let hand = HandModel::karlsruhe();
        let (f1, f2) = (&hand.fingers()[0], &hand.fingers()[1]);
        let mut ws = IkWorkspace::new();
        let q = DVector::from_vec(vec![0.1, 0.3, 0.9]);
        let x1 = tip_at(f1, &q, &Vector3::zeros()) + Vector3::new(1e-4, 0.0, 0.0);
        same_as_fresh(&mut ws, f1, &IkTarget::Position(x1), &Vector3::zeros(), &q);
        let q1 = ws.q().clone();
        // Another finger from the very q the chain was kept at: its own chain.
        let x2 = tip_at(f2, &q1, &Vector3::zeros()) + Vector3::new(0.0, 1e-4, 0.0);
        same_as_fresh(&mut ws, f2, &IkTarget::Position(x2), &Vector3::zeros(), &q1);
        let q2 = ws.q().clone();
        // The same finger changed (a link offset 1 mm longer), from the kept q.
        let mut g = f2.clone();
        g.joints[2].offset.translation.vector.x += 1e-3;
        same_as_fresh(&mut ws, &g, &IkTarget::Position(x2), &Vector3::zeros(), &q2);
        let q3 = ws.q().clone();
        // A finger that differs only in the sign of a zero.
        let mut g0 = g.clone();
        g0.base.translation.vector.x = 0.0;
        let mut g1 = g0.clone();
        g1.base.translation.vector.x = -0.0;
        same_as_fresh(
            &mut ws,
            &g0,
            &IkTarget::Position(x2),
            &Vector3::zeros(),
            &q3,
        );
        let q3 = ws.q().clone();
        same_as_fresh(
            &mut ws,
            &g1,
            &IkTarget::Position(x2),
            &Vector3::zeros(),
            &q3,
        );
        // Another q (one joint moved by one ulp).
        let mut q4 = ws.q().clone();
        q4[1] = f64::from_bits(q4[1].to_bits() + 1);
        same_as_fresh(
            &mut ws,
            &g1,
            &IkTarget::Position(x2),
            &Vector3::zeros(),
            &q4,
        );
        // A start outside the limits, clamped before the chain is looked up.
        let mut q5 = ws.q().clone();
        q5[1] = g1.joints[1].limits.hi + 0.5;
        same_as_fresh(
            &mut ws,
            &g1,
            &IkTarget::Position(x2),
            &Vector3::zeros(),
            &q5,
        );
        // A failed solve (out of reach, then limits off) and a solve after it.
        let far = Point3::new(0.0, 0.0, -1.0);
        let q6 = ws.q().clone();
        same_as_fresh(
            &mut ws,
            f1,
            &IkTarget::Position(far),
            &Vector3::zeros(),
            &q6,
        );
        let q7 = ws.q().clone();
        same_as_fresh(&mut ws, f1, &IkTarget::Position(x1), &Vector3::zeros(), &q7);
    }
}
