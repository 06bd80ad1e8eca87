//! The one place grasp problems become clarabel conic programs (docs/design.md §4: the exact
//! SOCP/LP of Murray 1989 §2.2, Barkat & Lallemand 1994 §3 and the Karlsruhe paper §5–6): settings profiles,
//! CSC assembly, the λ-space form of a contact's cone rows, solver set-up, solve and
//! the mapping of clarabel's status.
//!
//! Programs are `min ½xᵀPx + qᵀx` s.t. `A x + s = b`, `s ∈ K` (clarabel's form).

use crate::contact::ConeRow;
use crate::grasp::gfo::GfoError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

/// Zero cone `A x = b` of `n` rows.
pub(crate) fn zero(n: usize) -> SupportedConeT<f64> {
    SupportedConeT::ZeroConeT(n)
}

/// Nonnegative cone `A x ≤ b` of `n` rows.
pub(crate) fn nonneg(n: usize) -> SupportedConeT<f64> {
    SupportedConeT::NonnegativeConeT(n)
}

/// Second-order cone of dimension `n`: `s₀ ≥ ‖(s₁, …)‖`.
pub(crate) fn soc(n: usize) -> SupportedConeT<f64> {
    SupportedConeT::SecondOrderConeT(n)
}

/// Which clarabel settings a program is solved with (all quiet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Profile {
    /// clarabel's defaults.
    Default,
    /// Defaults without presolve.
    NoPresolve,
    /// Without presolve and keeping explicit zeros, so that `A`'s pattern is fixed
    /// and the solver can be updated in place.
    Updatable,
    /// Small, well-scaled λ-space programs: no presolve, no equilibration, no
    /// iterative refinement.
    Lean,
}

impl Profile {
    /// The clarabel settings of this profile.
    pub(crate) fn settings(self) -> DefaultSettings<f64> {
        let quiet = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        match self {
            Profile::Default => quiet,
            Profile::NoPresolve => DefaultSettings {
                presolve_enable: false,
                ..quiet
            },
            Profile::Updatable => DefaultSettings {
                presolve_enable: false,
                input_sparse_dropzeros: false,
                ..quiet
            },
            Profile::Lean => DefaultSettings {
                presolve_enable: false,
                iterative_refinement_enable: false,
                equilibrate_enable: false,
                ..quiet
            },
        }
    }
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Status {
    /// Solved or almost solved.
    Solved,
    /// (Almost) primal infeasible: no x meets the constraints.
    Infeasible,
    /// (Almost) dual infeasible: the objective is unbounded below.
    Unbounded,
    /// Any other status (iteration limit, numerical trouble …).
    Failed(SolverStatus),
}

impl Status {
    fn of(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Status::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Status::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Status::Unbounded,
            other => Status::Failed(other),
        }
    }

    /// clarabel's own name for a status other than solved.
    pub(crate) fn describe(self) -> String {
        match self {
            Status::Solved => "Solved".into(),
            Status::Infeasible => "PrimalInfeasible".into(),
            Status::Unbounded => "DualInfeasible".into(),
            Status::Failed(s) => format!("{s:?}"),
        }
    }

    /// The grasp-force error of an unexpected status.
    pub(crate) fn gfo_error(self) -> GfoError {
        GfoError::Solver {
            status: format!("clarabel: {}", self.describe()),
        }
    }
}

/// The outcome of a solve: the status, x and the objective value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Solution {
    /// How it ended.
    pub status: Status,
    /// clarabel's raw status (for messages that name it).
    pub raw: SolverStatus,
    /// The primal point.
    pub x: Vec<f64>,
    /// `½xᵀPx + qᵀx` at x.
    pub objective: f64,
}

/// One program `min ½xᵀPx + qᵀx` s.t. `A x + s = b`, `s ∈ cones`, x ∈ R^len q.
pub(crate) struct Program<'a> {
    p: CscMatrix<f64>,
    q: &'a [f64],
    a: &'a CscMatrix<f64>,
    b: &'a [f64],
    cones: &'a [SupportedConeT<f64>],
}

impl<'a> Program<'a> {
    /// A program with P = 0 (an LP or SOCP).
    pub(crate) fn linear(
        q: &'a [f64],
        a: &'a CscMatrix<f64>,
        b: &'a [f64],
        cones: &'a [SupportedConeT<f64>],
    ) -> Self {
        Self::quadratic(zeros(q.len()), q, a, b, cones)
    }

    /// A program with the quadratic term P (upper triangle).
    pub(crate) fn quadratic(
        p: CscMatrix<f64>,
        q: &'a [f64],
        a: &'a CscMatrix<f64>,
        b: &'a [f64],
        cones: &'a [SupportedConeT<f64>],
    ) -> Self {
        Self { p, q, a, b, cones }
    }

    /// Sets the program up for solving (and updating); the error is clarabel's
    /// set-up message.
    pub(crate) fn setup(&self, profile: Profile) -> Result<Conic, String> {
        DefaultSolver::new(
            &self.p,
            self.q,
            self.a,
            self.b,
            self.cones,
            profile.settings(),
        )
        .map(|solver| Conic { solver })
        .map_err(|e| format!("clarabel setup: {e:?}"))
    }

    /// Sets up and solves the program once.
    pub(crate) fn solve(&self, profile: Profile) -> Result<Solution, String> {
        Ok(self.setup(profile)?.solve())
    }
}

/// A clarabel solver kept between solves (its `A` and `b` can be updated in place
/// when the pattern is unchanged, see [`Profile::Updatable`]).
pub(crate) struct Conic {
    solver: DefaultSolver<f64>,
}

impl Conic {
    /// Replaces the values of `A` (same pattern) and `b`.
    // clarabel's update traits take a sized container, so `&Vec` rather than a slice.
    #[allow(clippy::ptr_arg)]
    pub(crate) fn update(&mut self, a_nzval: &Vec<f64>, b: &Vec<f64>) -> Result<(), String> {
        self.solver
            .update_A(a_nzval)
            .and_then(|_| self.solver.update_b(b))
            .map_err(|e| format!("clarabel update: {e}"))
    }

    /// Solves the current program.
    pub(crate) fn solve(&mut self) -> Solution {
        self.solver.solve();
        let s = &self.solver.solution;
        Solution {
            status: Status::of(s.status),
            raw: s.status,
            x: s.x.clone(),
            objective: s.obj_val,
        }
    }
}

/// The `n × n` zero matrix (an LP's or SOCP's P).
pub(crate) fn zeros(n: usize) -> CscMatrix<f64> {
    CscMatrix::zeros((n, n))
}

/// Dense rows (a constraint matrix, or the upper triangle of P) to CSC.
pub(crate) fn from_rows(rows: &[Vec<f64>], ncols: usize) -> CscMatrix<f64> {
    if rows.is_empty() {
        return CscMatrix::zeros((0, ncols));
    }
    CscMatrix::from(rows.iter().map(|r| r.iter()))
}

/// A fully dense `m × n` CSC matrix (every entry stored, zeros too) of `at(i, j)`.
pub(crate) fn dense(m: usize, n: usize, at: impl Fn(usize, usize) -> f64) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let mut rowval = Vec::with_capacity(m * n);
    let mut nzval = Vec::with_capacity(m * n);
    for j in 0..n {
        for i in 0..m {
            rowval.push(i);
            nzval.push(at(i, j));
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// CSC from `(row, column, value)` triplets (repeated entries summed).
pub(crate) fn from_triplets(m: usize, n: usize, trip: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let (ii, jj, vv) = trip.iter().fold(
        (Vec::new(), Vec::new(), Vec::new()),
        |(mut ii, mut jj, mut vv), &(i, j, v)| {
            ii.push(i);
            jj.push(j);
            vv.push(v);
            (ii, jj, vv)
        },
    );
    CscMatrix::new_from_triplets(m, n, ii, jj, vv)
}

/// A contact's cone row `r · f_i` in λ-space, for forces `f = point + N λ` whose
/// contact block starts at row `off` of `null`: returns `(a, b)` with
/// `a = −r N_i` (the first `null.ncols()` of `ncols` entries, the rest 0) and
/// `b = r · point_i`, so that `A x + s = b` gives `s = r · f_i` on the λ columns.
pub(crate) fn lambda_row(
    null: &DMatrix<f64>,
    off: usize,
    point: &DVector<f64>,
    r: &ConeRow,
    ncols: usize,
) -> (Vec<f64>, f64) {
    let k = null.ncols();
    let mut a = vec![0.0; ncols];
    let mut b = 0.0;
    for (e, &(j, coef)) in r.entries().iter().enumerate() {
        let x = coef * point[off + j];
        b = if e == 0 { x } else { b + x };
        for (col, ac) in a.iter_mut().enumerate().take(k) {
            let v = -coef * null[(off + j, col)];
            *ac = if e == 0 { v } else { *ac + v };
        }
    }
    (a, b)
}
