//! `min_normal` grasp force optimisation (docs/design.md §4): minimise Σ f_n subject to
//! equilibrium `G f = −w` (the Karlsruhe paper §4.2), the exact Coulomb cones
//! `‖(f_x, f_y)‖ ≤ μ f_n` (Murray 1989 eq. 2.9), SF torsion `|m_n| ≤ γ f_n`, normal
//! bounds `f_min ≤ f_n ≤ f_max` and joint torque limits `|J_iᵀ f_i| ≤ τ_max`
//! (the Karlsruhe paper §6.1).
//!
//! Two solvers: the general one is a clarabel SOCP in f whose solver object is kept
//! between steps and updated in place (`update_A`, `update_b`) as long as the
//! problem structure (contact models, which bounds exist, joint counts) is
//! unchanged; the fast paths work in λ-space (f = G⁺(−w) + N λ): the primal–dual
//! interior point ([`PrimalDualMinNormal`]) and the log barrier
//! ([`BarrierMinNormal`]). [`MinNormalMethod::Auto`] takes the barrier (whose
//! start also proves most infeasible problems infeasible, by a checked
//! certificate over the circumscribed pyramids) and falls back to the primal–dual
//! path when it cannot start or fails, then to clarabel; [`MinNormalMethod::PrimalDual`]
//! is the primal–dual path alone (an error where it gives no verified answer).
//! Symbols: G, N, λ, μ, γ, τ = Jᵀ f.

use crate::contact::ContactModel;
use crate::grasp::barrier::{BarrierFailure, BarrierMinNormal};
use crate::grasp::conic::{self, Conic, Profile, Status};
use crate::grasp::gfo::{
    build_rows, particular_checked, validate, ConstraintKind, GfoError, GfoMethod, GfoProblem,
    GfoSolution, Pyramids, Row, SolveStatus,
};
use crate::grasp::primal_dual::{PrimalDualFailure, PrimalDualMinNormal, PrimalDualOutcome};
use clarabel::algebra::CscMatrix;
use nalgebra::DVector;

/// Which solver [`MinNormalSolver`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MinNormalMethod {
    /// The λ-space barrier method (the default: over the problem set about
    /// twice as fast as the primal–dual method, docs/performance.md), whose
    /// start says infeasible where the circumscribed pyramids' LP proves it (a
    /// checked Farkas certificate); where it cannot start otherwise or fails,
    /// the primal–dual method (an optimum or a checked certificate of
    /// infeasibility), and clarabel where that gives neither.
    Auto,
    /// The λ-space primal–dual method only (errors if it gives no verified answer).
    PrimalDual,
    /// The λ-space barrier method only: infeasible where its start proves it
    /// (the circumscribed pyramids' certificate), and also where it cannot
    /// start, which is not a proof (the inscribed pyramids have no interior
    /// point; the exact cones may still admit a force); other failures are
    /// errors.
    Barrier,
    /// clarabel only.
    Clarabel,
}

/// The structure of the SOCP: if it is unchanged the clarabel solver is updated
/// in place rather than rebuilt.
#[derive(Debug, Clone, PartialEq)]
struct Structure {
    models: Vec<ContactModel>,
    eq_rows: usize,
    rows: Vec<(usize, ConstraintKind)>,
}

struct Socp {
    structure: Structure,
    solver: Conic,
}

/// `min_normal` solver keeping its clarabel solver and fast-path workspace
/// between calls.
pub struct MinNormalSolver {
    /// Solver choice.
    pub method: MinNormalMethod,
    fast: BarrierMinNormal,
    pd: PrimalDualMinNormal,
    socp: Option<Socp>,
    rows: Vec<Row>,
    f0: Vec<f64>,
    nzval: Vec<f64>,
    b: Vec<f64>,
    /// Clarabel rebuilds (a new solver object) so far.
    pub rebuilds: usize,
    /// Clarabel in-place updates so far.
    pub updates: usize,
}

impl std::fmt::Debug for MinNormalSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MinNormalSolver")
            .field("method", &self.method)
            .field("rebuilds", &self.rebuilds)
            .field("updates", &self.updates)
            .finish()
    }
}

impl MinNormalSolver {
    /// A solver using `method`.
    pub fn new(method: MinNormalMethod) -> Self {
        Self {
            method,
            fast: BarrierMinNormal::new(),
            pd: PrimalDualMinNormal::new(),
            socp: None,
            rows: Vec::new(),
            f0: Vec::new(),
            nzval: Vec::new(),
            b: Vec::new(),
            rebuilds: 0,
            updates: 0,
        }
    }

    /// The barrier workspace (its last λ, f and objective).
    pub fn barrier(&self) -> &BarrierMinNormal {
        &self.fast
    }

    /// The primal–dual workspace (its last λ, f, objective and iterations).
    pub fn primal_dual(&self) -> &PrimalDualMinNormal {
        &self.pd
    }

    /// Minimises Σ f_n for `p`.
    pub fn solve(&mut self, p: &GfoProblem<'_>) -> Result<GfoSolution, GfoError> {
        let mut out = GfoSolution::empty();
        self.solve_into(p, &mut out)?;
        Ok(out)
    }

    /// Minimises Σ f_n for `p` into `out`, reusing its buffers: on the fast path
    /// nothing is allocated once `out` and the workspace have the problem's size.
    pub fn solve_into(
        &mut self,
        p: &GfoProblem<'_>,
        out: &mut GfoSolution,
    ) -> Result<(), GfoError> {
        validate(p)?;
        if self.method == MinNormalMethod::PrimalDual {
            return match self.try_primal_dual(p, out, false)? {
                Ok(()) => Ok(()),
                Err(e) => Err(GfoError::Solver {
                    status: format!("primal-dual: {e:?}"),
                }),
            };
        }
        if self.method != MinNormalMethod::Clarabel {
            match self.fast.solve_validated(p) {
                Ok(obj) => {
                    out.fill(
                        p,
                        self.fast.force(),
                        self.fast.lambda(),
                        obj,
                        GfoMethod::MinNormalBarrier,
                        SolveStatus::Optimal,
                    );
                    return Ok(());
                }
                Err(BarrierFailure::Problem(e)) => return Err(e),
                // Proved (the circumscribed pyramids' checked certificate).
                Err(BarrierFailure::Infeasible) => return Err(self.fast.diagnose(p, true)),
                Err(e) if self.method == MinNormalMethod::Barrier => {
                    return Err(match e {
                        BarrierFailure::NoInteriorStart => self.fast.diagnose(p, true),
                        _ => GfoError::Solver {
                            status: format!("barrier: {e:?}"),
                        },
                    })
                }
                Err(_) => {}
            }
        }
        if self.method == MinNormalMethod::Auto {
            // The barrier could not start (no interior point of the pyramids:
            // the infeasible problems its certificate left, and those feasible
            // only outside the pyramids) or failed: the primal–dual path needs
            // no interior start, and says infeasible only with a checked Farkas
            // certificate; clarabel decides what it leaves open.
            if self.try_primal_dual(p, out, true)?.is_ok() {
                return Ok(());
            }
        }
        *out = self.solve_clarabel(p)?;
        Ok(())
    }

    /// The primal–dual path: its optimum into `out`, or infeasible with the
    /// diagnosis (it says infeasible only with a checked Farkas certificate);
    /// `Ok(Err(…))` when it failed without deciding. `after_barrier`: the
    /// barrier has just been run on `p` (its kept pyramid rows serve the
    /// diagnosis).
    fn try_primal_dual(
        &mut self,
        p: &GfoProblem<'_>,
        out: &mut GfoSolution,
        after_barrier: bool,
    ) -> Result<Result<(), PrimalDualFailure>, GfoError> {
        match self.pd.solve(p) {
            Ok(PrimalDualOutcome::Optimal(obj)) => {
                out.fill(
                    p,
                    self.pd.force(),
                    self.pd.lambda(),
                    obj,
                    GfoMethod::MinNormalPrimalDual,
                    SolveStatus::Optimal,
                );
                Ok(Ok(()))
            }
            Ok(PrimalDualOutcome::Infeasible) => Err(self.fast.diagnose(p, after_barrier)),
            Err(PrimalDualFailure::Problem(e)) => Err(e),
            Err(e) => Ok(Err(e)),
        }
    }

    /// The clarabel SOCP (general contact models), kept and updated in place.
    pub fn solve_clarabel(&mut self, p: &GfoProblem<'_>) -> Result<GfoSolution, GfoError> {
        validate(p)?;
        particular_checked(p, &mut self.f0)?;
        let n = p.grip.ncols();
        // Equality rows: G itself at full row rank, else an orthonormal basis of
        // its row space (U_rᵀ G f = −U_rᵀ w), so that the rows are independent.
        let (eq, weq) = equality_rows(p);
        let r = eq.nrows();
        build_rows(p, Pyramids::None, &mut self.rows);
        let structure = Structure {
            models: p.contacts.iter().map(|c| c.model).collect(),
            eq_rows: r,
            rows: self.rows.iter().map(|r| (r.contact, r.kind)).collect(),
        };
        // Assemble A (column-major, fixed pattern) and b for A f + s = b, s ∈ K with
        // K = {0}^r × R₊^rows × SOC(3)^cones.
        let nrows_lin = self.rows.len();
        let (cone_contacts, cone_rows): (Vec<usize>, Vec<_>) = p
            .contacts
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some((i, c.model.friction_cone_rows(c.mu)?)))
            .unzip();
        let m = r + nrows_lin + 3 * cone_contacts.len();
        // Column j entries: (row, value), in row order.
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        self.nzval.clear();
        colptr.push(0);
        for j in 0..n {
            for i in 0..r {
                rowval.push(i);
                self.nzval.push(eq[(i, j)]);
            }
            for (k, row) in self.rows.iter().enumerate() {
                let off = p.grip.offsets[row.contact];
                let dof = p.contacts[row.contact].model.dof();
                if j >= off && j < off + dof {
                    rowval.push(r + k);
                    self.nzval.push(-row.h[j - off]);
                }
            }
            for (q, (&ci, cone)) in cone_contacts.iter().zip(&cone_rows).enumerate() {
                let off = p.grip.offsets[ci];
                let base = r + nrows_lin + 3 * q;
                // s = (μ f_n, f_x, f_y) = −A f.
                for (t, row) in cone.iter().enumerate() {
                    for &(k, v) in row.entries() {
                        if j == off + k {
                            rowval.push(base + t);
                            self.nzval.push(-v);
                        }
                    }
                }
            }
            colptr.push(rowval.len());
        }
        self.b.clear();
        self.b.extend(weq.iter().map(|v| -v));
        self.b.extend(self.rows.iter().map(|r| -r.g));
        self.b
            .extend(std::iter::repeat_n(0.0, 3 * cone_contacts.len()));

        // The pattern depends on the structure only (explicit zeros are kept).
        let reuse = matches!(&self.socp, Some(s) if s.structure == structure);
        if reuse {
            // Checked just above: `socp` is Some.
            let s = self.socp.as_mut().expect("socp present");
            s.solver
                .update(&self.nzval, &self.b)
                .map_err(|status| GfoError::Solver { status })?;
            self.updates += 1;
        } else {
            let a = CscMatrix::new(m, n, colptr, rowval, self.nzval.clone());
            let mut q = vec![0.0; n];
            for (i, c) in p.contacts.iter().enumerate() {
                q[p.grip.offsets[i] + c.model.normal_index()] = 1.0;
            }
            let mut cones = Vec::new();
            if r > 0 {
                cones.push(conic::zero(r));
            }
            if nrows_lin > 0 {
                cones.push(conic::nonneg(nrows_lin));
            }
            for _ in &cone_contacts {
                cones.push(conic::soc(3));
            }
            let solver = conic::Program::linear(&q, &a, &self.b, &cones)
                .setup(Profile::Updatable)
                .map_err(|status| GfoError::Solver { status })?;
            self.socp = Some(Socp { structure, solver });
            self.rebuilds += 1;
        }
        // Set or updated just above.
        let s = self.socp.as_mut().expect("socp present");
        let sol = s.solver.solve();
        match sol.status {
            Status::Solved => {
                // Project onto the equilibrium manifold f = f₀ + N λ: clarabel meets
                // G f = −w only to its feasibility tolerance (1e-8); the projection
                // makes it exact and moves f by no more than that residual.
                let raw = DVector::from_column_slice(&sol.x);
                let f0 = DVector::from_column_slice(&self.f0);
                let lambda = p.grip.null.transpose() * (&raw - &f0);
                let f = f0 + &p.grip.null * lambda;
                let obj = p.normal_sum(f.as_slice());
                Ok(GfoSolution::from_force(
                    p,
                    f,
                    obj,
                    GfoMethod::MinNormalClarabel,
                    SolveStatus::Optimal,
                ))
            }
            Status::Infeasible => Err(self.fast.diagnose(p, false)),
            other => Err(other.gfo_error()),
        }
    }
}

/// Equality rows E f = −w_E: G when it has full row rank, else U_rᵀ G.
fn equality_rows(p: &GfoProblem<'_>) -> (nalgebra::DMatrix<f64>, DVector<f64>) {
    let g = &p.grip.g;
    let w = DVector::from_column_slice(p.wrench.to_vector().as_slice());
    if p.grip.rank == g.nrows() {
        return (g.clone(), w);
    }
    let svd = nalgebra::SVD::new(g.clone(), true, false);
    // `compute_u = true` above, so U is present.
    let u = svd.u.expect("U computed");
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let ur = nalgebra::DMatrix::from_fn(g.nrows(), p.grip.rank, |i, k| u[(i, idx[k])]);
    (ur.transpose() * g, ur.transpose() * w)
}
