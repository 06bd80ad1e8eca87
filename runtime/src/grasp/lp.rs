//! A small dense linear-programming solver for the grasp-force LPs of the Karlsruhe paper §6.3
//! (the Chebyshev centre of `H N λ ≥ g − H G⁺(−w)`) and any other small LP.
//!
//! Problem form (inequality form, free variables):
//!
//! ```text
//!     maximise cᵀx   subject to   A x ≤ b,   x ∈ Rⁿ
//! ```
//!
//! It is solved exactly (up to rounding) by the two-phase simplex method applied to
//! its dual `minimise bᵀy s.t. Aᵀy = c, y ≥ 0`, whose tableau has only n rows: for
//! the grasp LPs n = dim λ + 1 (4 for three PF contacts) while m, the number of
//! constraints, is 30–60. The primal solution is read from the simplex multipliers
//! of the dual; `y` are the multipliers (shadow prices) of the rows of `A x ≤ b`, and
//! the rows with `y_j > 0` are the active constraints.
//!
//! Other forms map onto it directly: an equality `aᵀx = β` is the two rows
//! `aᵀx ≤ β`, `−aᵀx ≤ −β`; a sign constraint `x_i ≥ 0` is the row `−x_i ≤ 0`;
//! minimising cᵀx is maximising (−c)ᵀx.
//!
//! Where the caller knows a dual-feasible basis — n rows of A with c a
//! nonnegative combination of them, such as the cap `d ≤ d_max` of a Chebyshev
//! LP with any rows that complete a nonsingular basis — [`DenseLp::solve_from`]
//! runs the dual simplex method from it instead: no phase 1 and no tableau,
//! each step an n × n LU of the basis, x = A_B⁻¹ b_B, the row violated most
//! entering and the ratio test on the multipliers choosing the row that leaves.
//!
//! [`DenseLp`] owns a workspace sized at construction (`max_rows × max_vars`, or
//! grown by [`DenseLp::reserve`]) and never allocates in [`DenseLp::solve`]. Pivoting: Dantzig's rule, switching to
//! Bland's rule (which cannot cycle) after `BLAND_AFTER` pivots.
//!
//! An infeasible `A x ≤ b` is found as an unbounded ray of the dual in phase 2:
//! y ≥ 0 with Aᵀy = 0 and bᵀy < 0, a Farkas certificate (0 = yᵀA x ≤ yᵀb < 0
//! for any feasible x), kept for [`DenseLp::farkas`]. It is read off the
//! tableau as the simplex found it, to rounding: a caller that relies on it
//! checks it on its own data.

/// Pivots with Dantzig's rule before switching to Bland's anti-cycling rule.
const BLAND_AFTER: usize = 64;
/// Hard limit on pivots per phase.
const MAX_PIVOTS: usize = 5000;
/// Steps of [`DenseLp::solve_from`] between refactorings of its basis (the
/// inverse is updated in between).
const REFACTOR: usize = 16;
/// Pivot-element tolerance.
const PIVOT_TOL: f64 = 1e-11;
/// Reduced-cost tolerance (relative to the cost scale).
const COST_TOL: f64 = 1e-11;

/// What the simplex method found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpStatus {
    /// An optimal vertex; [`DenseLp::x`], [`DenseLp::duals`] and
    /// [`DenseLp::objective`] hold it.
    Optimal,
    /// `A x ≤ b` has no solution (the dual is unbounded below).
    Infeasible,
    /// The dual is infeasible: the objective is unbounded above on a non-empty
    /// feasible set (or, degenerate case, the primal is also infeasible).
    Unbounded,
    /// The pivot limit was reached (numerical trouble).
    IterationLimit,
}

/// Errors in the LP data itself.
#[derive(Debug, Clone, PartialEq)]
pub enum LpError {
    /// The problem exceeds the workspace capacity.
    Capacity {
        /// Rows and variables asked for.
        rows: usize,
        /// Variables asked for.
        vars: usize,
        /// Rows the workspace holds.
        max_rows: usize,
        /// Variables the workspace holds.
        max_vars: usize,
    },
    /// Slice lengths do not match `rows × vars`.
    Shape {
        /// Which argument is wrong.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The expected length.
        expected: usize,
    },
    /// A NaN or infinite coefficient.
    NotFinite {
        /// Which argument holds it.
        what: &'static str,
        /// Its index.
        index: usize,
    },
}

impl std::fmt::Display for LpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LpError::Capacity {
                rows,
                vars,
                max_rows,
                max_vars,
            } => write!(
                f,
                "LP with {rows} rows × {vars} variables exceeds the workspace ({max_rows} × {max_vars})"
            ),
            LpError::Shape { what, len, expected } => {
                write!(f, "LP argument `{what}` has length {len}, expected {expected}")
            }
            LpError::NotFinite { what, index } => {
                write!(f, "LP argument `{what}` has a non-finite entry at {index}")
            }
        }
    }
}

impl std::error::Error for LpError {}

/// Dense two-phase simplex on the dual, with a preallocated workspace.
#[derive(Debug, Clone)]
pub struct DenseLp {
    max_rows: usize,
    max_vars: usize,
    /// Tableau, row-major: `vars + 2` rows (constraints, phase-2 costs, phase-1
    /// costs) × `rows + vars + 1` columns (y, artificials, right-hand side).
    tab: Vec<f64>,
    /// Basic column of each tableau row.
    basis: Vec<usize>,
    /// Sign flips applied to the dual equality rows (so that c' ≥ 0).
    sign: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    /// The dual ray of the last `Infeasible` solve (m entries), if it is one.
    ray: Vec<f64>,
    has_ray: bool,
    m: usize,
    n: usize,
    /// Tableau rows kept up to date: n + 2 in phase 1, n + 1 in phase 2.
    active_rows: usize,
    objective: f64,
    pivots: usize,
}

impl DenseLp {
    /// A workspace for LPs with up to `max_rows` constraints and `max_vars` variables.
    pub fn new(max_rows: usize, max_vars: usize) -> Self {
        let cols = max_rows + max_vars + 1;
        Self {
            max_rows,
            max_vars,
            tab: vec![0.0; (max_vars + 2) * cols],
            basis: vec![0; max_vars],
            sign: vec![1.0; max_vars],
            x: vec![0.0; max_vars],
            y: vec![0.0; max_rows],
            ray: vec![0.0; max_rows],
            has_ray: false,
            m: 0,
            n: 0,
            active_rows: 0,
            objective: f64::NAN,
            pivots: 0,
        }
    }

    /// Grows the workspace (allocating) to hold at least `rows × vars`.
    pub fn reserve(&mut self, rows: usize, vars: usize) {
        if rows > self.max_rows || vars > self.max_vars {
            *self = Self::new(rows.max(self.max_rows), vars.max(self.max_vars));
        }
    }

    /// Capacity `(max_rows, max_vars)`.
    pub fn capacity(&self) -> (usize, usize) {
        (self.max_rows, self.max_vars)
    }

    /// Solves `max cᵀx s.t. A x ≤ b` with `a` row-major (`b.len()` rows ×
    /// `c.len()` columns). Never allocates.
    pub fn solve(&mut self, a: &[f64], b: &[f64], c: &[f64]) -> Result<LpStatus, LpError> {
        let (m, n) = (b.len(), c.len());
        self.check(a, b, c)?;
        self.m = m;
        self.n = n;
        self.pivots = 0;
        self.objective = f64::NAN;
        self.has_ray = false;
        self.x[..n].fill(0.0);
        self.y[..m].fill(0.0);
        let cols = m + n + 1;
        let rhs = m + n;
        let tab = &mut self.tab[..(n + 2) * cols];
        tab.fill(0.0);
        // Dual equality rows: Σ_j A[j][i] y_j + art_i = c_i, flipped so c_i ≥ 0.
        for i in 0..n {
            let s = if c[i] < 0.0 { -1.0 } else { 1.0 };
            self.sign[i] = s;
            let row = &mut tab[i * cols..(i + 1) * cols];
            for j in 0..m {
                row[j] = s * a[j * n + i];
            }
            row[m + i] = 1.0;
            row[rhs] = s * c[i];
            self.basis[i] = m + i;
        }
        // Phase-2 cost row: bᵀy (artificials cost 0, already canonical).
        let p2 = n * cols;
        tab[p2..p2 + m].copy_from_slice(b);
        // Phase-1 cost row: Σ art, made canonical by subtracting every row.
        let p1 = (n + 1) * cols;
        for i in 0..n {
            for j in 0..m {
                tab[p1 + j] -= tab[i * cols + j];
            }
            tab[p1 + rhs] -= tab[i * cols + rhs];
        }
        let cost_scale = 1.0 + b.iter().fold(0.0_f64, |s, v| s.max(v.abs()));

        // Phase 1: minimise the artificials over all columns.
        self.active_rows = n + 2;
        match self.run(n + 1, m + n, 1.0) {
            Phase::Optimal => {}
            Phase::Unbounded(_) => return Ok(LpStatus::IterationLimit),
            Phase::Limit => return Ok(LpStatus::IterationLimit),
        }
        let c_scale = 1.0 + c.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        if -self.tab[p1 + rhs] > 1e-9 * c_scale {
            return Ok(LpStatus::Unbounded);
        }
        // The phase-1 cost row is not needed any more.
        self.active_rows = n + 1;
        // Drive basic artificials (at zero) out of the basis where possible.
        for i in 0..n {
            if self.basis[i] >= m {
                let row = i * cols;
                let mut best = (0, 0.0);
                for j in 0..m {
                    let v = self.tab[row + j].abs();
                    if v > best.1 {
                        best = (j, v);
                    }
                }
                if best.1 > 1e-9 {
                    self.pivot(i, best.0);
                }
            }
        }
        // Phase 2: minimise bᵀy over the y columns only.
        match self.run(n, m, cost_scale) {
            Phase::Optimal => {}
            Phase::Unbounded(enter) => {
                self.fill_ray(enter);
                return Ok(LpStatus::Infeasible);
            }
            Phase::Limit => return Ok(LpStatus::IterationLimit),
        }
        let cols = self.m + self.n + 1;
        let rhs = self.m + self.n;
        for i in 0..n {
            // x = D π, π_i = −(reduced cost of artificial column i).
            self.x[i] = -self.sign[i] * self.tab[n * cols + m + i];
            let bj = self.basis[i];
            if bj < m {
                self.y[bj] = self.tab[i * cols + rhs];
            }
        }
        self.objective = c.iter().zip(&self.x[..n]).map(|(c, x)| c * x).sum();
        Ok(LpStatus::Optimal)
    }

    /// The argument checks of [`DenseLp::solve`] and [`DenseLp::solve_from`].
    fn check(&self, a: &[f64], b: &[f64], c: &[f64]) -> Result<(), LpError> {
        let (m, n) = (b.len(), c.len());
        if m > self.max_rows || n > self.max_vars {
            return Err(LpError::Capacity {
                rows: m,
                vars: n,
                max_rows: self.max_rows,
                max_vars: self.max_vars,
            });
        }
        if a.len() != m * n {
            return Err(LpError::Shape {
                what: "a",
                len: a.len(),
                expected: m * n,
            });
        }
        for (what, v) in [("a", a), ("b", b), ("c", c)] {
            // x · 0 is 0 for every finite x and NaN otherwise: one product
            // and one sum per entry, the index looked for only on a miss.
            if v.iter().fold(0.0, |s, x| s + x * 0.0) != 0.0 {
                let index = v.iter().position(|x| !x.is_finite()).unwrap_or(0);
                return Err(LpError::NotFinite { what, index });
            }
        }
        Ok(())
    }

    /// Solves `max cᵀx s.t. A x ≤ b` like [`DenseLp::solve`], by the dual
    /// simplex method from the basis `start`: n rows of A whose matrix A_B is
    /// nonsingular and dual feasible (c = A_Bᵀ y_B with y_B ≥ 0; a row of A
    /// equal to c, such as the cap `d ≤ d_max` of a Chebyshev LP, with any
    /// n − 1 rows that make A_B nonsingular, is one). No phase 1 and no
    /// tableau: each step factors the n × n basis (LU with partial pivoting),
    /// takes x = A_B⁻¹ b_B, lets the row violated most at x enter (Bland's
    /// rule, the first violated row, after `BLAND_AFTER` steps), and the
    /// ratio test y_i / α_i (α = A_B⁻ᵀ a_r) picks the row that leaves, so the
    /// dual objective bᵀy falls by θ times the violation. Optimal once no row
    /// is violated beyond rounding; a row with no α_i > 0 is a dual ray
    /// (Infeasible, with [`DenseLp::farkas`]). Where `start` is not such a
    /// basis (wrong length, repeated rows, singular, y_B < 0), the two-phase
    /// method solves it instead. Never allocates.
    pub fn solve_from(
        &mut self,
        a: &[f64],
        b: &[f64],
        c: &[f64],
        start: &[usize],
    ) -> Result<LpStatus, LpError> {
        self.check(a, b, c)?;
        let (m, n) = (b.len(), c.len());
        if start.len() != n
            || start
                .iter()
                .enumerate()
                .any(|(i, &j)| j >= m || start[..i].contains(&j))
        {
            return self.solve(a, b, c);
        }
        self.m = m;
        self.n = n;
        self.pivots = 0;
        self.objective = f64::NAN;
        self.has_ray = false;
        // The iteration with n a constant up to eight (its loops unrolled,
        // the basis on the stack); beyond, the two-phase method.
        let r = match n {
            1 => self.dual_simplex::<1>(a, b, c, start),
            2 => self.dual_simplex::<2>(a, b, c, start),
            3 => self.dual_simplex::<3>(a, b, c, start),
            4 => self.dual_simplex::<4>(a, b, c, start),
            5 => self.dual_simplex::<5>(a, b, c, start),
            6 => self.dual_simplex::<6>(a, b, c, start),
            7 => self.dual_simplex::<7>(a, b, c, start),
            8 => self.dual_simplex::<8>(a, b, c, start),
            _ => None,
        };
        match r {
            Some(status) => Ok(status),
            None => self.solve(a, b, c),
        }
    }

    /// [`DenseLp::solve_from`] for n = N (checked by the caller); `None`
    /// where `start` is not a nonsingular dual-feasible basis.
    fn dual_simplex<const N: usize>(
        &mut self,
        a: &[f64],
        b: &[f64],
        c: &[f64],
        start: &[usize],
    ) -> Option<LpStatus> {
        let m = b.len();
        let row = |j: usize| -> &[f64; N] { a[j * N..(j + 1) * N].try_into().expect("N columns") };
        let c: &[f64; N] = c.try_into().ok()?;
        let mut basis = [0usize; N];
        basis.copy_from_slice(start);
        // M = A_B⁻¹, from LU factors, updated by each exchange and
        // refactored every `REFACTOR` steps.
        let mut inv = Lu::<N>::of(&basis, row)?.inverse();
        // y_B from A_Bᵀ y = c: y = Mᵀ c.
        let mut y = mul_t(&inv, c);
        let c_scale = 1.0 + c.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        if y.iter().any(|&v| v < -1e-12 * c_scale) {
            return None;
        }
        for v in &mut y {
            *v = v.max(0.0);
        }
        let scale = 1.0 + b.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let tol = 1e-12 * scale;
        for it in 0..MAX_PIVOTS {
            // x = M b_B.
            let mut x = [0.0; N];
            for (mi, xi) in inv.iter().zip(x.iter_mut()) {
                for (mk, &j) in mi.iter().zip(&basis) {
                    *xi += mk * b[j];
                }
            }
            // The entering row: violated most (Bland: the first violated).
            let enter = if it >= BLAND_AFTER {
                first_violated::<N>(a, b, &x, &basis, tol)
            } else {
                match most_violated::<N>(a, b, &x, tol, None) {
                    // A basic row (slack 0 but for rounding) came out violated
                    // beyond the tolerance: the scan again, basic rows left out.
                    j if j != usize::MAX && basis.contains(&j) => {
                        most_violated::<N>(a, b, &x, tol, Some(&basis))
                    }
                    j => j,
                }
            };
            if enter == usize::MAX {
                self.x[..N].copy_from_slice(&x);
                self.basis[..N].copy_from_slice(&basis);
                self.y[..m].fill(0.0);
                for (&j, &yj) in basis.iter().zip(&y) {
                    self.y[j] = yj;
                }
                self.objective = c.iter().zip(&x).map(|(c, x)| c * x).sum();
                return Some(LpStatus::Optimal);
            }
            // α = Mᵀ a_r: a_r = Σ α_i a_{B_i}.
            let alpha = mul_t(&inv, row(enter));
            let mut leave = usize::MAX;
            let mut theta = f64::INFINITY;
            // Ties by the smallest row index (Bland); with selects, not
            // branches, as in the scan for the entering row.
            for i in 0..N {
                let t = if alpha[i] > PIVOT_TOL {
                    y[i] / alpha[i]
                } else {
                    f64::INFINITY
                };
                // (`leave.min(N - 1)`: every term is evaluated, also before
                // a row is chosen.)
                let tie = (t <= theta + 1e-14)
                    & (leave != usize::MAX)
                    & (basis[i] < basis[leave.min(N - 1)]);
                let better = (t < theta - 1e-14) | tie;
                theta = if better { t } else { theta };
                leave = if better { i } else { leave };
            }
            if leave == usize::MAX {
                // y_r = 1, y_B = −α ≥ 0: Aᵀy = 0, bᵀy = the violation < 0.
                self.ray[..m].fill(0.0);
                self.ray[enter] = 1.0;
                for (&j, &al) in basis.iter().zip(&alpha) {
                    self.ray[j] = (-al).max(0.0);
                }
                self.has_ray = true;
                return Some(LpStatus::Infeasible);
            }
            for (yi, &al) in y.iter_mut().zip(&alpha) {
                *yi = (*yi - theta * al).max(0.0);
            }
            y[leave] = theta;
            basis[leave] = enter;
            self.pivots += 1;
            if self.pivots % REFACTOR == 0 {
                match Lu::<N>::of(&basis, row) {
                    Some(f) => inv = f.inverse(),
                    None => return Some(LpStatus::IterationLimit),
                }
            } else {
                // Row `leave` of A_B exchanged for a_r (Sherman–Morrison, the
                // simplex pivot on the inverse): column `leave` of M divided
                // by α_leave, α_j/α_leave of it taken from every other one.
                let p = 1.0 / alpha[leave];
                for mi in inv.iter_mut() {
                    let ml = mi[leave] * p;
                    for (mij, &aj) in mi.iter_mut().zip(&alpha) {
                        *mij -= ml * aj;
                    }
                    mi[leave] = ml;
                }
            }
        }
        Some(LpStatus::IterationLimit)
    }

    /// The dual ray along the unbounded column `enter` of phase 2: y_enter = 1,
    /// each basic y column decreases at the rate of its tableau entry (so
    /// Aᵀy = 0 and bᵀy = the column's reduced cost < 0), every other y stays 0.
    /// Entries the ratio test treated as zero (≤ `PIVOT_TOL`) are clamped to 0.
    /// No ray of y alone if a basic artificial (left at zero after phase 1)
    /// moves along it.
    fn fill_ray(&mut self, enter: usize) {
        let (m, n) = (self.m, self.n);
        let cols = m + n + 1;
        let ray = &mut self.ray[..m];
        ray.fill(0.0);
        ray[enter] = 1.0;
        for i in 0..n {
            let t = self.tab[i * cols + enter];
            let bj = self.basis[i];
            if bj < m {
                ray[bj] = (-t).max(0.0);
            } else if t != 0.0 {
                return;
            }
        }
        self.has_ray = true;
    }

    /// Runs simplex pivots minimising the cost row `cost_row` over columns
    /// `0..ncols`.
    fn run(&mut self, cost_row: usize, ncols: usize, scale: f64) -> Phase {
        let (m, n) = (self.m, self.n);
        let cols = m + n + 1;
        let rhs = m + n;
        let tol = COST_TOL * scale;
        for it in 0..MAX_PIVOTS {
            let cr = cost_row * cols;
            // Entering column.
            let mut enter = usize::MAX;
            let mut best = -tol;
            for j in 0..ncols {
                let r = self.tab[cr + j];
                if r < best {
                    enter = j;
                    if it >= BLAND_AFTER {
                        break;
                    }
                    best = r;
                }
            }
            if enter == usize::MAX {
                return Phase::Optimal;
            }
            // Ratio test; ties broken by the smallest basic index (Bland).
            let mut leave = usize::MAX;
            let mut ratio = f64::INFINITY;
            for i in 0..n {
                let p = self.tab[i * cols + enter];
                if p > PIVOT_TOL {
                    let r = self.tab[i * cols + rhs] / p;
                    if r < ratio - 1e-14
                        || (r <= ratio + 1e-14
                            && leave != usize::MAX
                            && self.basis[i] < self.basis[leave])
                    {
                        ratio = r;
                        leave = i;
                    }
                }
            }
            if leave == usize::MAX {
                return Phase::Unbounded(enter);
            }
            self.pivot(leave, enter);
            self.pivots += 1;
        }
        Phase::Limit
    }

    /// Gauss–Jordan pivot on (row, col) over all n + 2 rows.
    fn pivot(&mut self, row: usize, col: usize) {
        let cols = self.m + self.n + 1;
        let rows = self.active_rows;
        let tab = &mut self.tab[..rows * cols];
        let (before, rest) = tab.split_at_mut(row * cols);
        let (prow, after) = rest.split_at_mut(cols);
        let inv = 1.0 / prow[col];
        for v in prow.iter_mut() {
            *v *= inv;
        }
        prow[col] = 1.0;
        for other in before
            .chunks_exact_mut(cols)
            .chain(after.chunks_exact_mut(cols))
        {
            let f = other[col];
            if f != 0.0 {
                for (o, p) in other.iter_mut().zip(prow.iter()) {
                    *o -= f * p;
                }
                other[col] = 0.0;
            }
        }
        self.basis[row] = col;
    }

    /// The primal solution x of the last optimal solve.
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// The multipliers y ≥ 0 of the rows of `A x ≤ b` (non-zero on active rows).
    pub fn duals(&self) -> &[f64] {
        &self.y[..self.m]
    }

    /// After an `Optimal` solve, the rows of `A x ≤ b` in its final basis:
    /// the only ones whose multiplier in [`DenseLp::duals`] can be non-zero
    /// (at most n of them, in the basis's order).
    pub fn basic_rows(&self) -> impl Iterator<Item = usize> + '_ {
        let m = self.m;
        self.basis[..self.n].iter().copied().filter(move |&j| j < m)
    }

    /// After an `Infeasible` solve, the Farkas ray y ≥ 0 (one entry per row of
    /// `A x ≤ b`) with Aᵀy = 0 and bᵀy < 0 up to rounding, as the simplex found
    /// it; `None` after any other status, or when the unbounded column moved
    /// a basic artificial as well (then no ray of y alone was read off).
    /// Unchecked: verify it on the problem's own data before relying on it.
    pub fn farkas(&self) -> Option<&[f64]> {
        self.has_ray.then(|| &self.ray[..self.m])
    }

    /// The optimal objective cᵀx (NaN unless the last status was `Optimal`).
    pub fn objective(&self) -> f64 {
        self.objective
    }

    /// Simplex pivots of the last solve (both phases).
    pub fn pivots(&self) -> usize {
        self.pivots
    }
}

/// b_j − a_j·x, the slack of row j of `A x ≤ b` at x.
#[inline(always)]
fn slack<const N: usize>(aj: &[f64], bj: f64, x: &[f64; N]) -> f64 {
    let aj: &[f64; N] = aj.try_into().expect("N columns");
    let mut s = bj;
    for q in 0..N {
        s -= aj[q] * x[q];
    }
    s
}

/// The row of `A x ≤ b` violated most at x by more than `tol` (the first of
/// equals), leaving out the rows of `skip`; `usize::MAX` if none. Without
/// `skip` the scan is branch-free, a compare-and-select per row (whether a
/// row beats the worst so far is what a branch predictor guesses worst): the
/// dual simplex leaves its basis, whose rows have slack 0 to rounding, to
/// the rare rescan.
#[inline(always)]
fn most_violated<const N: usize>(
    a: &[f64],
    b: &[f64],
    x: &[f64; N],
    tol: f64,
    skip: Option<&[usize; N]>,
) -> usize {
    let (mut enter, mut worst) = (usize::MAX, -tol);
    for (j, (aj, &bj)) in a.chunks_exact(N).zip(b).enumerate() {
        let s = slack(aj, bj, x);
        let less = s < worst && skip.is_none_or(|basis| !basis.contains(&j));
        worst = if less { s } else { worst };
        enter = if less { j } else { enter };
    }
    enter
}

/// The first row of `A x ≤ b` outside `basis` violated at x by more than
/// `tol` (Bland's rule), `usize::MAX` if none.
fn first_violated<const N: usize>(
    a: &[f64],
    b: &[f64],
    x: &[f64; N],
    basis: &[usize; N],
    tol: f64,
) -> usize {
    a.chunks_exact(N)
        .zip(b)
        .enumerate()
        .find(|&(j, (aj, &bj))| slack(aj, bj, x) < -tol && !basis.contains(&j))
        .map_or(usize::MAX, |(j, _)| j)
}

/// Mᵀ v for an N × N matrix M (row-major).
fn mul_t<const N: usize>(m: &[[f64; N]; N], v: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for (mi, &vi) in m.iter().zip(v) {
        for (o, &mij) in out.iter_mut().zip(mi) {
            *o += mij * vi;
        }
    }
    out
}

/// LU factors with partial pivoting of an N × N basis matrix A_B (its rows
/// rows of A): P A_B = L U, L unit lower triangular (below the diagonal of
/// `lu`), U upper (on and above it), `perm[i]` the row of A_B in row i.
struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// The factors of the matrix whose row i is `row(basis[i])`; `None` if a
    /// pivot is below 1e-12 of its largest entry (singular to rounding).
    fn of<'a>(basis: &[usize; N], row: impl Fn(usize) -> &'a [f64; N]) -> Option<Self> {
        let mut lu = [[0.0; N]; N];
        let mut scale = 0.0_f64;
        for (r, &j) in lu.iter_mut().zip(basis) {
            *r = *row(j);
            scale = r.iter().fold(scale, |s, v| s.max(v.abs()));
        }
        let mut perm = [0usize; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..N {
            let mut piv = k;
            for r in k + 1..N {
                piv = if lu[r][k].abs() > lu[piv][k].abs() {
                    r
                } else {
                    piv
                };
            }
            // (Also false for NaN.)
            if lu[piv][k].abs().partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            lu.swap(k, piv);
            perm.swap(k, piv);
            let inv = 1.0 / lu[k][k];
            let (top, below) = lu.split_at_mut(k + 1);
            let pivot_row = &top[k];
            for r in below.iter_mut() {
                let f = r[k] * inv;
                r[k] = f;
                for (x, p) in r[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *x -= f * p;
                }
            }
        }
        Some(Self { lu, perm })
    }

    /// A_B⁻¹, column by column.
    fn inverse(&self) -> [[f64; N]; N] {
        let mut m = [[0.0; N]; N];
        for j in 0..N {
            let mut e = [0.0; N];
            e[j] = 1.0;
            let col = self.solve(&e);
            for (mi, ci) in m.iter_mut().zip(col) {
                mi[j] = ci;
            }
        }
        m
    }

    /// A_B⁻¹ v.
    fn solve(&self, v: &[f64; N]) -> [f64; N] {
        let mut x = [0.0; N];
        for (xi, &p) in x.iter_mut().zip(&self.perm) {
            *xi = v[p];
        }
        for i in 0..N {
            for k in 0..i {
                x[i] -= self.lu[i][k] * x[k];
            }
        }
        for i in (0..N).rev() {
            for k in i + 1..N {
                x[i] -= self.lu[i][k] * x[k];
            }
            x[i] /= self.lu[i][i];
        }
        x
    }
}

enum Phase {
    Optimal,
    /// No leaving row for this entering column.
    Unbounded(usize),
    Limit,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::conic;

    /// A textbook LP: max 3x + 5y s.t. x ≤ 4, 2y ≤ 12, 3x + 2y ≤ 18, x, y ≥ 0
    /// (Hillier & Lieberman's Wyndor example): optimum (2, 6), value 36.
    #[test]
    fn wyndor_glass() {
        let a = [
            1.0, 0.0, //
            0.0, 2.0, //
            3.0, 2.0, //
            -1.0, 0.0, //
            0.0, -1.0,
        ];
        let b = [4.0, 12.0, 18.0, 0.0, 0.0];
        let c = [3.0, 5.0];
        let mut lp = DenseLp::new(8, 3);
        assert_eq!(lp.solve(&a, &b, &c), Ok(LpStatus::Optimal));
        assert!((lp.objective() - 36.0).abs() < 1e-12);
        assert!((lp.x()[0] - 2.0).abs() < 1e-12 && (lp.x()[1] - 6.0).abs() < 1e-12);
        // Shadow prices of the Wyndor example: (0, 1.5, 1).
        let y = lp.duals();
        assert!(y[0].abs() < 1e-12 && (y[1] - 1.5).abs() < 1e-12 && (y[2] - 1.0).abs() < 1e-12);
    }

    /// The degenerate LP on which Dantzig's rule with smallest-index ties cycles
    /// (Chvátal, Linear Programming, 1983, ch. 3): max 10x₁ − 57x₂ − 9x₃ − 24x₄
    /// s.t. ½x₁ − 5½x₂ − 2½x₃ + 9x₄ ≤ 0, ½x₁ − 1½x₂ − ½x₃ + x₄ ≤ 0, x₁ ≤ 1,
    /// x ≥ 0. Optimum 1 at x = (1, 0, 1, 0).
    #[test]
    fn chvatal_cycling_lp() {
        #[rustfmt::skip]
        let a = [
            0.5, -5.5, -2.5, 9.0,
            0.5, -1.5, -0.5, 1.0,
            1.0, 0.0, 0.0, 0.0,
            -1.0, 0.0, 0.0, 0.0,
            0.0, -1.0, 0.0, 0.0,
            0.0, 0.0, -1.0, 0.0,
            0.0, 0.0, 0.0, -1.0,
        ];
        let b = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let c = [10.0, -57.0, -9.0, -24.0];
        let mut lp = DenseLp::new(7, 4);
        assert_eq!(lp.solve(&a, &b, &c), Ok(LpStatus::Optimal));
        assert!((lp.objective() - 1.0).abs() < 1e-12, "{}", lp.objective());
        let x = lp.x();
        assert!((x[0] - 1.0).abs() < 1e-12 && x[1].abs() < 1e-12);
        assert!((x[2] - 1.0).abs() < 1e-12 && x[3].abs() < 1e-12, "{x:?}");
    }

    #[test]
    fn chebyshev_centre_of_a_triangle() {
        // Triangle x ≥ 0, y ≥ 0, x + y ≤ 1: incircle radius 1/(2 + √2) at (r, r).
        let s = 1.0 / 2f64.sqrt();
        let a = [
            -1.0, 0.0, 1.0, //
            0.0, -1.0, 1.0, //
            s, s, 1.0,
        ];
        let b = [0.0, 0.0, s];
        let mut lp = DenseLp::new(3, 3);
        assert_eq!(lp.solve(&a, &b, &[0.0, 0.0, 1.0]), Ok(LpStatus::Optimal));
        let r = 1.0 / (2.0 + 2f64.sqrt());
        assert!((lp.objective() - r).abs() < 1e-14);
        assert!((lp.x()[0] - r).abs() < 1e-14 && (lp.x()[1] - r).abs() < 1e-14);
    }

    #[test]
    fn infeasible_and_unbounded_are_told_apart() {
        let mut lp = DenseLp::new(4, 2);
        // x ≤ −1 and −x ≤ −1 (x ≥ 1): infeasible.
        assert_eq!(
            lp.solve(&[1.0, -1.0], &[-1.0, -1.0], &[1.0]),
            Ok(LpStatus::Infeasible)
        );
        // Its Farkas ray: y = (1, 1) up to scale (y₁ − y₂ = 0, −y₁ − y₂ < 0).
        let y = lp.farkas().expect("a ray");
        assert!(y[0] > 0.0 && (y[0] - y[1]).abs() < 1e-15, "{y:?}");
        // max x s.t. −x ≤ 0: unbounded.
        assert_eq!(lp.solve(&[-1.0], &[0.0], &[1.0]), Ok(LpStatus::Unbounded));
        assert!(lp.farkas().is_none());
    }

    #[test]
    fn bad_data_is_an_error() {
        let mut lp = DenseLp::new(2, 2);
        assert!(matches!(
            lp.solve(&[1.0; 9], &[1.0; 3], &[1.0; 3]),
            Err(LpError::Capacity { .. })
        ));
        assert!(matches!(
            lp.solve(&[1.0; 3], &[1.0; 2], &[1.0; 2]),
            Err(LpError::Shape { .. })
        ));
        assert!(matches!(
            lp.solve(&[f64::NAN; 4], &[1.0; 2], &[1.0; 2]),
            Err(LpError::NotFinite {
                what: "a",
                index: 0
            })
        ));
    }

    /// max cᵀx, A x ≤ b by clarabel (reference); None if not solved.
    fn clarabel_lp(a: &[f64], b: &[f64], c: &[f64]) -> Option<(conic::Status, f64)> {
        let (m, n) = (b.len(), c.len());
        let am = conic::dense(m, n, |i, j| a[i * n + j]);
        let q: Vec<f64> = c.iter().map(|v| -v).collect();
        let s = conic::Program::linear(&q, &am, b, &[conic::nonneg(m)])
            .solve(conic::Profile::Default)
            .ok()?;
        Some((s.status, -s.objective))
    }

    /// The dual simplex from a dual-feasible basis ([`DenseLp::solve_from`])
    /// on random capped Chebyshev LPs (rows (−â_j, 1) with unit â_j in R^L,
    /// L = 1…5, and the cap d ≤ 1 as the start's first row, with the first L
    /// rows whose â are independent): the two-phase method's objective to
    /// 1e-9, x meets every row, and the multipliers are an optimal dual
    /// (y ≥ 0, Aᵀy = c, bᵀy = cᵀx). A start of the first n rows, dual
    /// feasible or not (then the two-phase method answers), gives the same
    /// optimum.
    #[test]
    fn the_dual_simplex_from_the_cap_agrees_with_the_two_phase_method() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, RngSeed, TestRunner};
        let mut runner = TestRunner::new(Config {
            cases: 200,
            rng_seed: RngSeed::Fixed(0x2c),
            failure_persistence: None,
            ..Config::default()
        });
        let strategy = (1usize..6, 2usize..30).prop_flat_map(|(l, m)| {
            (
                prop::collection::vec(-1.0..1.0f64, m * l),
                prop::collection::vec(-2.0..2.0f64, m),
                Just(l),
            )
        });
        runner
            .run(&strategy, |(dirs, b0, l)| {
                let n = l + 1;
                let mut a = Vec::new();
                let mut b = Vec::new();
                for (d, bj) in dirs.chunks(l).zip(&b0) {
                    let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if norm < 1e-3 {
                        continue;
                    }
                    a.extend(d.iter().map(|v| -v / norm));
                    a.push(1.0);
                    b.push(*bj);
                }
                let rows = b.len();
                a.extend(std::iter::repeat_n(0.0, l));
                a.push(1.0);
                b.push(1.0);
                let mut c = vec![0.0; n];
                c[l] = 1.0;
                // The cap and the first L rows with independent â.
                let mut start = vec![rows];
                let mut span: Vec<Vec<f64>> = Vec::new();
                for j in 0..rows {
                    let mut v = a[j * n..j * n + l].to_vec();
                    for q in &span {
                        let d: f64 = v.iter().zip(q).map(|(x, y)| x * y).sum();
                        v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
                    }
                    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if norm > 0.1 && span.len() < l {
                        v.iter_mut().for_each(|x| *x /= norm);
                        span.push(v);
                        start.push(j);
                    }
                }
                let mut two = DenseLp::new(rows + 1, n);
                let s2 = two.solve(&a, &b, &c).unwrap();
                let mut lp = DenseLp::new(rows + 1, n);
                let s1 = lp.solve_from(&a, &b, &c, &start).unwrap();
                prop_assert_eq!(s1, s2);
                if s1 != LpStatus::Optimal {
                    return Ok(());
                }
                let obj = lp.objective();
                prop_assert!((obj - two.objective()).abs() <= 1e-9 * (1.0 + obj.abs()));
                for (row, bi) in a.chunks(n).zip(&b) {
                    let ax: f64 = row.iter().zip(lp.x()).map(|(r, x)| r * x).sum();
                    prop_assert!(ax <= bi + 1e-9);
                }
                let y = lp.duals();
                prop_assert!(y.iter().all(|v| *v >= 0.0));
                for i in 0..n {
                    let aty: f64 = (0..b.len()).map(|j| a[j * n + i] * y[j]).sum();
                    prop_assert!((aty - c[i]).abs() <= 1e-9, "{aty}");
                }
                let by: f64 = b.iter().zip(y).map(|(b, y)| b * y).sum();
                prop_assert!((by - obj).abs() <= 1e-9 * (1.0 + obj.abs()));
                // Only basic rows carry a multiplier, in both methods.
                for solver in [&lp, &two] {
                    let basic: Vec<usize> = solver.basic_rows().collect();
                    prop_assert!(basic.len() <= n);
                    for (j, yj) in solver.duals().iter().enumerate() {
                        prop_assert!(*yj == 0.0 || basic.contains(&j), "row {j}: {yj}");
                    }
                }
                // The first n rows as the start: the dual simplex where they
                // are a nonsingular dual-feasible basis, else the two-phase
                // method.
                if rows > l {
                    let other: Vec<usize> = (0..n).collect();
                    let mut fb = DenseLp::new(rows + 1, n);
                    prop_assert_eq!(fb.solve_from(&a, &b, &c, &other).unwrap(), s2);
                    prop_assert!(
                        (fb.objective() - two.objective()).abs() <= 1e-9 * (1.0 + obj.abs())
                    );
                }
                Ok(())
            })
            .unwrap();
    }

    /// `max x s.t. x ≤ 1, −x ≤ −2` from the dual-feasible basis {x ≤ 1}: the
    /// second row enters with no positive α, a dual ray: infeasible, with the
    /// Farkas ray y = (1, 1) (Aᵀy = 0, bᵀy = −1); a repeated or out-of-range
    /// start row is the two-phase method's.
    #[test]
    fn the_dual_simplex_finds_an_infeasible_lp() {
        let (a, b, c) = ([1.0, -1.0], [1.0, -2.0], [1.0]);
        let mut lp = DenseLp::new(2, 1);
        assert_eq!(lp.solve_from(&a, &b, &c, &[0]), Ok(LpStatus::Infeasible));
        assert_eq!(lp.farkas(), Some(&[1.0, 1.0][..]));
        assert_eq!(lp.solve_from(&a, &b, &c, &[5]), Ok(LpStatus::Infeasible));
        let (a2, b2, c2) = ([1.0, 0.0, 0.0, 1.0], [1.0, 2.0], [1.0, 1.0]);
        let mut lp2 = DenseLp::new(2, 2);
        assert_eq!(
            lp2.solve_from(&a2, &b2, &c2, &[0, 0]),
            Ok(LpStatus::Optimal)
        );
        assert!((lp2.objective() - 3.0).abs() < 1e-12);
    }

    /// The dense simplex against clarabel on random LPs: max cᵀx over random
    /// half-spaces plus the box |x_i| ≤ 5 (bounded; feasible or not by the random
    /// offsets). Same status, optimum to 1e-6 (1 + |opt|), x feasible to 1e-9.
    #[test]
    fn agrees_with_clarabel_on_random_lps() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, RngSeed, TestRunner};
        let mut runner = TestRunner::new(Config {
            cases: 150,
            rng_seed: RngSeed::Fixed(0x1b),
            failure_persistence: None,
            ..Config::default()
        });
        let strategy = (1usize..5, 1usize..12).prop_flat_map(|(n, m)| {
            (
                prop::collection::vec(-1.0..1.0f64, m * n),
                prop::collection::vec(-0.6..1.0f64, m),
                prop::collection::vec(-1.0..1.0f64, n),
                Just(n),
            )
        });
        runner
            .run(&strategy, |(a0, b0, c, n)| {
                let m0 = b0.len();
                let mut a = a0.clone();
                let mut b = b0.clone();
                for i in 0..n {
                    for s in [1.0, -1.0] {
                        let mut row = vec![0.0; n];
                        row[i] = s;
                        a.extend(row);
                        b.push(5.0);
                    }
                }
                let mut lp = DenseLp::new(m0 + 2 * n, n);
                let status = lp.solve(&a, &b, &c).unwrap();
                let Some((cs, copt)) = clarabel_lp(&a, &b, &c) else {
                    return Ok(());
                };
                use conic::Status as S;
                match status {
                    LpStatus::Optimal => {
                        prop_assert!(cs == S::Solved, "{cs:?}");
                        prop_assert!((lp.objective() - copt).abs() <= 1e-6 * (1.0 + copt.abs()));
                        let x = lp.x();
                        for (row, bi) in a.chunks(n).zip(&b) {
                            let ax: f64 = row.iter().zip(x).map(|(r, x)| r * x).sum();
                            prop_assert!(ax <= bi + 1e-9);
                        }
                    }
                    LpStatus::Infeasible => {
                        prop_assert!(cs == S::Infeasible, "{cs:?}");
                        // The ray: y ≥ 0, Aᵀy = 0 and bᵀy < 0 (to rounding).
                        let y = lp.farkas().expect("a Farkas ray");
                        prop_assert!(y.iter().all(|v| *v >= 0.0));
                        let ysum: f64 = y.iter().sum();
                        for i in 0..n {
                            let aty: f64 = (0..b.len()).map(|j| a[j * n + i] * y[j]).sum();
                            prop_assert!(aty.abs() <= 1e-9 * ysum, "{aty}");
                        }
                        let by: f64 = b.iter().zip(y).map(|(b, y)| b * y).sum();
                        prop_assert!(by < -1e-9 * ysum, "{by}");
                    }
                    other => prop_assert!(false, "{other:?} (clarabel {cs:?})"),
                }
                Ok(())
            })
            .unwrap();
    }
}
