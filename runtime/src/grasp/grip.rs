//! The grip matrix `G = [Ad*_1 Q_1 … Ad*_m Q_m]` (the Karlsruhe paper §4.2; Murray's grasp map,
//! Murray 1989 §2), its null matrix N spanning ker G (the internal forces), and the
//! decomposition `f = G⁺(−w) + N λ` of every equilibrium contact force.
//!
//! `w` is the external wrench on the object (gravity and load) about the object
//! origin, in object coordinates; equilibrium is `G f + w = 0`.
//!
//! Three exact paths compute N, G⁺ and the rank.
//!
//! [`GripMatrix::new`] (and [`GripMatrix::update_squeeze`], in place, allocating
//! nothing) takes the squeeze path for 3 to [`MAX_SQUEEZE_CONTACTS`] PF contacts,
//! on the stack and without SVD, eigen-decomposition or factorisation. N is the
//! Gram–Schmidt orthonormalisation of the pairwise squeezes, the Karlsruhe paper §4's
//! "internal grip forces (forces acting crosswise between the contact points)":
//! equal and opposite unit forces along `p_b − p_a`, pairs in lexicographic
//! order, which lie in ker G and span it when n − 6 of them are independent
//! (three non-collinear contacts; four or more not in one plane). Its first
//! column is the squeeze of contacts 1 and 2. For PF contacts G Gᵀ depends on the
//! contact points alone, and about their centroid it is block diagonal, so
//! `(G Gᵀ)⁻¹` and `G⁺ = Gᵀ (G Gᵀ)⁻¹` are written out with one 3 × 3 inverse, that
//! of the points' inertia J = Σ (|q_i|² I − q_i q_iᵀ) (see `squeezes`); the rank
//! is certified 6 when `tr(G Gᵀ) · tr (G Gᵀ)⁻¹ < 1 / (FAST_MARGIN · RANK_TOL)²`
//! (then `σ_min > FAST_MARGIN · RANK_TOL · σ_max`, far from where the eigen path
//! would count another rank). For three contacts the Gram–Schmidt is written
//! out with the squeezes' inner products (`tripod_null`), the general loop
//! serving a nearly collinear triangle.
//!
//! What the squeeze path cannot do falls back to the eigen-decomposition of GᵀG
//! ([`GripMatrix::new_eigen`]), whose singular values decide the rank against
//! RANK_TOL: P and SF contacts (whose ker G the squeezes do not span: SF adds the
//! torsions, P forces are normal only), two contacts, three in a line or four or
//! more in a plane (the squeezes span too little), more than
//! [`MAX_SQUEEZE_CONTACTS`] contacts, and G of rank < 6 or nearly so (the
//! certificate fails). Where both apply they agree on the rank, G⁺ and N Nᵀ to
//! rounding; their N are different orthonormal bases of ker G.
//!
//! No solver's answer depends on which orthonormal N is stored: the LP, barrier,
//! primal–dual and clarabel optimise over f = G⁺(−w) + N λ, which does not depend
//! on it where the optimum is unique, and the Hooke–Jeeves search
//! ([`crate::grasp::hooke_jeeves`]) runs in the paper's squeeze coordinates, not in
//! N's. What still moves with N is rounding: which finger is named among equal
//! margins, and where a flat optimum stops.
//!
//! [`GripMatrix::update`], which the step loop calls, gives `new`'s result bit for
//! bit and keeps it, allocating nothing, while G does not change (contacts fixed
//! on the object).
//!
//! [`GripMatrix::new_qr`] (and [`GripMatrix::update_qr`], which reuses its buffers)
//! is the stack Householder path for up to [`MAX_FAST_COLS`] force components (8
//! contacts of any model): `Gᵀ = Q R` in fixed-size arrays. When `‖R⁻¹‖_F ‖G‖_F`
//! certifies `σ_min(G) > 10 · RANK_TOL · σ_max(G)` the rank is 6 whatever rounding
//! does, N is the trailing n − 6 columns of Q and `G⁺ = Q₁ R⁻ᵀ`; anything else
//! falls back to the eigen path. Rank, G⁺ and N Nᵀ agree with `new` to rounding,
//! but N is a different orthonormal basis of ker G; it serves the reports' rank
//! and internal-force dimension, for any contact model.

use crate::contact::{Contact, ContactModel};
use crate::math::buffers::{shaped, sized, zeroed};
use crate::math::Wrench;
use nalgebra::{DMatrix, DVector};

/// Relative singular-value threshold below which a direction counts as null. The
/// singular values come from the eigenvalues of GᵀG, whose rounding error is about
/// ε·σ_max², so σ is resolved to about √ε·σ_max ≈ 1.5e-8·σ_max.
const RANK_TOL: f64 = 1e-7;

/// Largest number of force components n the stack QR handles (8 SF contacts).
pub const MAX_FAST_COLS: usize = 32;

/// The fast path's certificate asks `σ_min > FAST_MARGIN · RANK_TOL · σ_max`: far
/// enough from the threshold that the eigenvalue path, which resolves σ to about
/// 1.5e-8 σ_max, would count rank 6 too.
const FAST_MARGIN: f64 = 10.0;

/// Most contacts the squeeze path of [`GripMatrix::new`] takes (all PF).
pub const MAX_SQUEEZE_CONTACTS: usize = 8;

/// A squeeze joins N only if Gram–Schmidt leaves this fraction of its length: far
/// from dependent, so that the normalised remainder is in ker G to rounding (its
/// residual is G's rounding divided by this fraction at worst).
const SQUEEZE_INDEPENDENCE: f64 = 1e-4;

/// G, N and G⁺ of one set of contacts.
#[derive(Debug, Clone)]
pub struct GripMatrix {
    /// The grip matrix (6 × n), n = Σ dof_i; columns in contact order.
    pub g: DMatrix<f64>,
    /// Orthonormal basis of ker G (n × (n − rank)): the internal forces.
    pub null: DMatrix<f64>,
    /// Moore–Penrose pseudo-inverse G⁺ (n × 6).
    pub pinv: DMatrix<f64>,
    /// Rank of G.
    pub rank: usize,
    /// First column of each contact's block in G.
    pub offsets: Vec<usize>,
}

impl GripMatrix {
    /// Builds G, N and G⁺ for `contacts` (frames in object coordinates): the squeeze
    /// path for 3 to [`MAX_SQUEEZE_CONTACTS`] PF contacts where it is certified (on
    /// the stack, no SVD; it allocates only its four results), else the
    /// eigen-decomposition of [`GripMatrix::new_eigen`] (see the module doc).
    pub fn new(contacts: &[Contact]) -> Self {
        let mut gm = Self {
            g: DMatrix::zeros(6, 0),
            null: DMatrix::zeros(0, 0),
            pinv: DMatrix::zeros(0, 6),
            rank: 0,
            offsets: Vec::with_capacity(contacts.len()),
        };
        gm.update_squeeze(contacts);
        gm
    }

    /// Builds G, N and G⁺ by the eigen-decomposition of GᵀG whatever the contacts:
    /// the fallback of [`GripMatrix::new`] and the reference its tests compare with.
    pub fn new_eigen(contacts: &[Contact]) -> Self {
        let (g, offsets) = grip_map(contacts);
        // The eigenvectors of GᵀG (n × n) give all of V: its trailing columns span ker G.
        let (null, pinv, rank) = null_and_pinv(&g);
        Self {
            g,
            null,
            pinv,
            rank,
            offsets,
        }
    }

    /// [`GripMatrix::new`] for `contacts` in place, with the same result bit for bit.
    /// When the new G is the one it holds (a grasp whose contacts have not moved
    /// on the object), N, G⁺ and the rank are kept, being functions of G alone, and
    /// nothing is allocated; otherwise it is [`GripMatrix::update_squeeze`].
    pub fn update(&mut self, contacts: &[Contact]) {
        let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
        if n == self.g.ncols() && n <= MAX_FAST_COLS && self.null.nrows() == n {
            let mut next = [0.0_f64; 6 * MAX_FAST_COLS];
            let mut col = 0;
            let mut same_blocks = contacts.len() == self.offsets.len();
            for (i, c) in contacts.iter().enumerate() {
                same_blocks &= self.offsets.get(i) == Some(&col);
                let d = c.model.dof();
                grip_block(c, &mut next[6 * col..6 * (col + d)]);
                col += d;
            }
            let held = self.g.as_slice();
            if same_blocks
                && next[..6 * n]
                    .iter()
                    .zip(held)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            {
                return;
            }
        }
        self.update_squeeze(contacts);
    }

    /// [`GripMatrix::new`] for `contacts` in place, reusing the buffers: on the
    /// squeeze path with the shapes unchanged it allocates nothing.
    pub fn update_squeeze(&mut self, contacts: &[Contact]) {
        let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
        shaped(&mut self.g, 6, n);
        self.offsets.clear();
        fill_grip_map(contacts, &mut self.g, &mut self.offsets);
        if squeeze_null_and_pinv(contacts, &self.g, &mut self.null, &mut self.pinv) {
            self.rank = 6;
        } else {
            self.set_eigen();
        }
    }

    /// Builds G, N and G⁺ by the stack QR where it is certified (see the module
    /// doc), else as [`GripMatrix::new`]. The rank, G⁺ and the space ker G are those
    /// of `new` to rounding, but N is another orthonormal basis of ker G: use it
    /// where no result depends on the basis.
    pub fn new_qr(contacts: &[Contact]) -> Self {
        let mut gm = Self {
            g: DMatrix::zeros(6, 0),
            null: DMatrix::zeros(0, 0),
            pinv: DMatrix::zeros(0, 6),
            rank: 0,
            offsets: Vec::new(),
        };
        gm.update_qr(contacts);
        gm
    }

    /// [`GripMatrix::new_qr`] for `contacts` in place, reusing the buffers: with up
    /// to [`MAX_FAST_COLS`] components, G certified of full rank and the same shapes
    /// as before, it allocates nothing.
    pub fn update_qr(&mut self, contacts: &[Contact]) {
        let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
        shaped(&mut self.g, 6, n);
        self.offsets.clear();
        fill_grip_map(contacts, &mut self.g, &mut self.offsets);
        if fast_null_and_pinv(&self.g, &mut self.null, &mut self.pinv) {
            self.rank = 6;
        } else {
            self.set_eigen();
        }
    }

    /// N, G⁺ and the rank of the G held, by the eigen path (the fast paths'
    /// fallback where they cannot certify G).
    fn set_eigen(&mut self) {
        let (null, pinv, rank) = null_and_pinv(&self.g);
        self.null = null;
        self.pinv = pinv;
        self.rank = rank;
    }

    /// Number of force components n.
    pub fn ncols(&self) -> usize {
        self.g.ncols()
    }

    /// Dimension of the internal-force space (n − rank G).
    pub fn internal_dim(&self) -> usize {
        self.null.ncols()
    }

    /// The minimum-norm equilibrium force `G⁺(−w)`.
    pub fn particular(&self, w: &Wrench) -> DVector<f64> {
        -(&self.pinv * DVector::from_column_slice(w.to_vector().as_slice()))
    }

    /// `f = G⁺(−w) + N λ`.
    pub fn force(&self, w: &Wrench, lambda: &DVector<f64>) -> DVector<f64> {
        self.particular(w) + &self.null * lambda
    }

    /// The residual `G f + w`; zero at equilibrium.
    pub fn residual(&self, f: &DVector<f64>, w: &Wrench) -> Wrench {
        let r = &self.g * f;
        Wrench::from_vector(&nalgebra::Vector6::from_column_slice(r.as_slice())) + *w
    }
}

/// The grip matrix G alone (6 × n) and the first column of each contact's block.
pub fn grip_map(contacts: &[Contact]) -> (DMatrix<f64>, Vec<usize>) {
    let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
    let mut g = DMatrix::zeros(6, n);
    let mut offsets = Vec::with_capacity(contacts.len());
    fill_grip_map(contacts, &mut g, &mut offsets);
    (g, offsets)
}

/// The columns of the wrench matrix that Q_i selects ([`ContactModel::wrench_basis`]).
fn model_columns(model: ContactModel) -> &'static [usize] {
    match model {
        ContactModel::P => &[2],
        ContactModel::PF => &[0, 1, 2],
        ContactModel::SF => &[0, 1, 2, 5],
    }
}

/// Writes G into `g` (6 × n, already sized) and pushes each block's first column:
/// block i is `Ad*_i Q_i`, the columns of the wrench matrix that Q_i selects
/// ([`ContactModel::wrench_basis`]: the force columns, and the normal moment for SF).
pub fn fill_grip_map(contacts: &[Contact], g: &mut DMatrix<f64>, offsets: &mut Vec<usize>) {
    let gs = g.as_mut_slice();
    let mut col = 0;
    for c in contacts {
        offsets.push(col);
        let d = c.model.dof();
        grip_block(c, &mut gs[6 * col..6 * (col + d)]);
        col += d;
    }
}

/// Contact `c`'s block of G, `dof` columns of 6 (column-major) into `out`: the
/// columns j of [`crate::math::wrench_matrix`] that Q_i selects, `[r_j; p × r_j]`
/// for a force direction r_j (column j of R) and `[0; r_z]` for the normal
/// moment. [`GripMatrix::update`] compares with these same operations.
#[inline]
fn grip_block(c: &Contact, out: &mut [f64]) {
    let r = c.frame.rotation.to_rotation_matrix().into_inner();
    let p = c.frame.translation.vector;
    for (col, &j) in out.chunks_exact_mut(6).zip(model_columns(c.model)) {
        if j < 3 {
            let rj = r.column(j);
            let m = [
                p.y * rj.z - p.z * rj.y,
                p.z * rj.x - p.x * rj.z,
                p.x * rj.y - p.y * rj.x,
            ];
            col[..3].copy_from_slice(rj.as_slice());
            col[3..].copy_from_slice(&m);
        } else {
            col[..3].fill(0.0);
            col[3..].copy_from_slice(r.column(j - 3).as_slice());
        }
    }
}

/// The minimum-norm equilibrium force `G⁺(−w) = Gᵀ (G Gᵀ)⁻¹ (−w)` when G has full
/// row rank (a Cholesky factorisation of the 6 × 6 G Gᵀ); `None` when it has not,
/// and [`GripMatrix::particular`] must be used.
pub fn min_norm_force(g: &DMatrix<f64>, w: &Wrench) -> Option<DVector<f64>> {
    let mut f = DVector::zeros(0);
    min_norm_force_into(g, w, &mut MinNormBuffers::default(), &mut f).then_some(f)
}

/// The buffers of [`min_norm_force_into`], kept from one call to the next.
#[derive(Debug, Default)]
pub struct MinNormBuffers {
    gt: DMatrix<f64>,
    ggt: Option<DMatrix<f64>>,
    y: DVector<f64>,
}

/// [`min_norm_force`] into `out` in the buffers `buf`: false where it gives `None`.
/// Nothing is allocated once the buffers have G's size (the step loop's form).
pub fn min_norm_force_into(
    g: &DMatrix<f64>,
    w: &Wrench,
    buf: &mut MinNormBuffers,
    out: &mut DVector<f64>,
) -> bool {
    let (rows, n) = g.shape();
    shaped(&mut buf.gt, n, rows);
    g.transpose_to(&mut buf.gt);
    if rows == 6 {
        return min_norm_force_6(g, w, buf, out);
    }
    let mut a = match buf.ggt.take() {
        Some(a) if a.shape() == (rows, rows) => a,
        _ => DMatrix::zeros(rows, rows),
    };
    g.mul_to(&buf.gt, &mut a);
    let scale = pivot_scale((0..rows).map(|i| a[(i, i)]));
    let Some(chol) = nalgebra::Cholesky::new(a) else {
        return false;
    };
    let l = chol.l_dirty();
    if !full_rank_pivots((0..rows).map(|i| l[(i, i)]), scale) {
        buf.ggt = Some(chol.unpack_dirty());
        return false;
    }
    sized(&mut buf.y, rows);
    let wv = w.to_vector();
    for i in 0..rows {
        buf.y[i] = -wv[i];
    }
    chol.solve_mut(&mut buf.y);
    buf.ggt = Some(chol.unpack_dirty());
    sized(out, n);
    buf.gt.mul_to(&buf.y, out);
    true
}

/// The scale of G Gᵀ's Cholesky pivots: its largest diagonal entry (`diag`).
fn pivot_scale(diag: impl Iterator<Item = f64>) -> f64 {
    diag.fold(f64::NEG_INFINITY, f64::max)
        .max(f64::MIN_POSITIVE)
}

/// Whether the pivots `l_ii` of G Gᵀ's Cholesky factor certify a G of full row
/// rank: none squared below 1e-12 of `scale`. A tiny pivot means a rank-deficient G,
/// left to the eigen-decomposition.
fn full_rank_pivots(mut l_diag: impl Iterator<Item = f64>, scale: f64) -> bool {
    !l_diag.any(|l| l * l < 1e-12 * scale)
}

/// [`min_norm_force_into`] for the 6 rows of a grip matrix, G Gᵀ and its Cholesky
/// factor on the stack (G Gᵀ's entries are the dot products of G's rows, in column
/// order, mirrored so that the matrix is exactly symmetric); `buf.gt` holds Gᵀ.
fn min_norm_force_6(
    g: &DMatrix<f64>,
    w: &Wrench,
    buf: &mut MinNormBuffers,
    out: &mut DVector<f64>,
) -> bool {
    let mut a = nalgebra::Matrix6::<f64>::zeros();
    for r in 0..6 {
        for s in 0..=r {
            let x = g.row(r).dot(&g.row(s));
            a[(r, s)] = x;
            a[(s, r)] = x;
        }
    }
    let scale = pivot_scale((0..6).map(|i| a[(i, i)]));
    let Some(chol) = nalgebra::Cholesky::new(a) else {
        return false;
    };
    let l = chol.l_dirty();
    if !full_rank_pivots((0..6).map(|i| l[(i, i)]), scale) {
        return false;
    }
    let y = chol.solve(&(-w.to_vector()));
    sized(out, g.ncols());
    sized(&mut buf.y, 6);
    buf.y.copy_from_slice(y.as_slice());
    buf.gt.mul_to(&buf.y, out);
    true
}

/// The pairwise squeeze basis E (n × m(m−1)/2): column k holds unit forces along
/// the line between the contacts of pair k, each pushing towards the other, in
/// contact-frame components (pairs (1,2), (1,3), …, (2,3), … in lexicographic
/// order; the SF torsion component is zero). G E = 0 for PF and SF contacts: these
/// are the "internal forces acting crosswise between the contact points" of the Karlsruhe paper
/// §4.3, the basis in which §7 reports λ. Returns the pairs with the matrix.
pub fn squeeze_basis(contacts: &[Contact]) -> (Vec<(usize, usize)>, DMatrix<f64>) {
    let m = contacts.len();
    let pairs: Vec<(usize, usize)> = (0..m)
        .flat_map(|a| (a + 1..m).map(move |b| (a, b)))
        .collect();
    let mut e = DMatrix::zeros(0, 0);
    fill_squeeze_basis(contacts, &mut e);
    (pairs, e)
}

/// [`squeeze_basis`]'s E written into `e` (reallocated only when its shape
/// changes), for the step loop that rebuilds it every step.
pub fn fill_squeeze_basis(contacts: &[Contact], e: &mut DMatrix<f64>) {
    let m = contacts.len();
    let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
    let np = m * m.saturating_sub(1) / 2;
    zeroed(e, n, np);
    // The first row of contact i's block.
    let offset = |i: usize| -> usize { contacts[..i].iter().map(|c| c.model.dof()).sum() };
    let mut k = 0;
    for a in 0..m {
        for b in a + 1..m {
            let d = contacts[b].point() - contacts[a].point();
            let u = d / d.norm().max(f64::MIN_POSITIVE);
            for (i, dir) in [(a, u), (b, -u)] {
                let local = contacts[i].frame.rotation.inverse() * dir;
                let o = offset(i);
                match contacts[i].model {
                    crate::contact::ContactModel::P => e[(o, k)] = local.z,
                    _ => {
                        for r in 0..3 {
                            e[(o + r, k)] = local[r];
                        }
                    }
                }
            }
            k += 1;
        }
    }
}

/// The squeeze path of [`GripMatrix::new`] (see the module doc) for G of
/// `contacts`: when they are 3 to [`MAX_SQUEEZE_CONTACTS`] PF contacts, G Gᵀ
/// certifies rank 6 and n − 6 of the pairwise squeezes are independent, writes
/// N (n × (n − 6), orthonormal) and `G⁺ = Gᵀ (G Gᵀ)⁻¹` into `null` and `pinv`
/// (resized only if their shapes differ) and returns true; otherwise leaves them
/// alone and returns false. Everything else is on the stack.
fn squeeze_null_and_pinv(
    contacts: &[Contact],
    g: &DMatrix<f64>,
    null: &mut DMatrix<f64>,
    pinv: &mut DMatrix<f64>,
) -> bool {
    let m = contacts.len();
    if !(3..=MAX_SQUEEZE_CONTACTS).contains(&m)
        || !contacts.iter().all(|c| c.model == ContactModel::PF)
        || g.shape() != (6, 3 * m)
    {
        return false;
    }
    // One copy per contact count (n = 3m force components, n − 6 internal forces),
    // so that every loop has a constant length.
    macro_rules! by_contacts {
        ($(($m:literal, $n:literal, $l:literal))*) => {
            match m {
                $($m => squeezes::<$m, $n, $l>(contacts, g.as_slice(), null, pinv),)*
                _ => false,
            }
        };
    }
    by_contacts!((3, 9, 3)(4, 12, 6)(5, 15, 9)(6, 18, 12)(7, 21, 15)(
        8, 24, 18
    ))
}

/// `[a]× b = a × b`.
#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// [`squeeze_null_and_pinv`] for `M` PF contacts, G's columns in `gs` (6 × N,
/// column-major, N = 3M, L = N − 6).
///
/// G Gᵀ is not factorised: with R_i R_iᵀ = I, block i of G (`[R_i; [p_i]× R_i]`)
/// adds `[[I, [p_i]×ᵀ], [[p_i]×, |p_i|² I − p_i p_iᵀ]]`, and about the centroid
/// c = Σ p_i / M (q_i = p_i − c, Σ q_i = 0) this is
/// `G Gᵀ = T diag(M I, J) Tᵀ` with `T = [[I, 0], [[c]×, I]]` and the points' inertia
/// J = Σ (|q_i|² I − q_i q_iᵀ), positive definite unless the points are collinear.
/// So `(G Gᵀ)⁻¹ = [[I/M − C K C, C K], [−K C, K]]` (C = [c]×, K = J⁻¹, a 3 × 3
/// adjugate) and block i of `G⁺ = Gᵀ (G Gᵀ)⁻¹` is
/// `R_iᵀ [I/M + Q_i K C, −Q_i K]` (Q_i = [q_i]×): the load split evenly, and the
/// moment about the centroid as a rigid rotation ω = K (τ − c × F), f_i = F/M − q_i × ω.
// The formulas read best with their indices.
#[allow(clippy::needless_range_loop)]
fn squeezes<const M: usize, const N: usize, const L: usize>(
    contacts: &[Contact],
    gs: &[f64],
    null: &mut DMatrix<f64>,
    pinv: &mut DMatrix<f64>,
) -> bool {
    // r[i][k]: column k of R_i (the force rows of G's column 3i + k); the points.
    let mut r = [[[0.0_f64; 3]; 3]; M];
    let mut p = [[0.0_f64; 3]; M];
    let mut c = [0.0_f64; 3];
    let mut pp_sum = 0.0;
    for (ri, cols) in r.iter_mut().zip(gs.chunks_exact(18)) {
        for (rk, col) in ri.iter_mut().zip(cols.chunks_exact(6)) {
            *rk = [col[0], col[1], col[2]];
        }
    }
    for i in 0..M {
        let v = contacts[i].point();
        p[i] = [v.x, v.y, v.z];
        pp_sum += v.x * v.x + v.y * v.y + v.z * v.z;
        for t in 0..3 {
            c[t] += p[i][t];
        }
    }
    let inv_m = 1.0 / M as f64;
    c = [c[0] * inv_m, c[1] * inv_m, c[2] * inv_m];
    // J = Σ (|q|² I − q qᵀ), upper triangle.
    let mut q = [[0.0_f64; 3]; M];
    let (mut j00, mut j11, mut j22, mut j01, mut j02, mut j12) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..M {
        let qi = [p[i][0] - c[0], p[i][1] - c[1], p[i][2] - c[2]];
        let (x2, y2, z2) = (qi[0] * qi[0], qi[1] * qi[1], qi[2] * qi[2]);
        j00 += y2 + z2;
        j11 += x2 + z2;
        j22 += x2 + y2;
        j01 -= qi[0] * qi[1];
        j02 -= qi[0] * qi[2];
        j12 -= qi[1] * qi[2];
        q[i] = qi;
    }
    // K = adj(J) / det J; Sylvester's criterion (leading minors positive) says J
    // is positive definite. Zero, negative or not a number: not for this path.
    let a00 = j11 * j22 - j12 * j12;
    let a11 = j00 * j22 - j02 * j02;
    let a22 = j00 * j11 - j01 * j01;
    let a01 = j02 * j12 - j01 * j22;
    let a02 = j01 * j12 - j02 * j11;
    let a12 = j01 * j02 - j00 * j12;
    let det = j00 * a00 + j01 * a01 + j02 * a02;
    let positive = |x: f64| x.partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
    if !(positive(j00) && positive(a22) && positive(det)) {
        return false;
    }
    let id = 1.0 / det;
    let k = [
        [a00 * id, a01 * id, a02 * id],
        [a01 * id, a11 * id, a12 * id],
        [a02 * id, a12 * id, a22 * id],
    ];
    // The certificate: ‖(G Gᵀ)⁻¹‖₂ ≤ tr (G Gᵀ)⁻¹ bounds 1/σ_min², tr(G Gᵀ) = ‖G‖_F²
    // bounds σ_max². tr (G Gᵀ)⁻¹ = 3/M + (1 + |c|²) tr K − cᵀ K c and
    // tr(G Gᵀ) = 3M + 2 Σ |p_i|². NaN fails.
    let tr_k = k[0][0] + k[1][1] + k[2][2];
    let kc = [
        k[0][0] * c[0] + k[0][1] * c[1] + k[0][2] * c[2],
        k[1][0] * c[0] + k[1][1] * c[1] + k[1][2] * c[2],
        k[2][0] * c[0] + k[2][1] * c[1] + k[2][2] * c[2],
    ];
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let ckc = c[0] * kc[0] + c[1] * kc[1] + c[2] * kc[2];
    let tr_inv = 3.0 * inv_m + (1.0 + cc) * tr_k - ckc;
    let trace = 3.0 * M as f64 + 2.0 * pp_sum;
    let bound = 1.0 / (FAST_MARGIN * RANK_TOL);
    if (tr_inv * trace).partial_cmp(&(bound * bound)) != Some(std::cmp::Ordering::Less) {
        return false;
    }
    if M == 3 && tripod_null(&p, &r, null) {
        pinv_blocks::<M, N>(&q, &r, &k, &c, inv_m, pinv);
        return true;
    }
    // N: the squeezes of pairs (a, b) in lexicographic order, Gram–Schmidt against
    // the accepted ones (a second pass where the first cancelled much of the
    // vector, "twice is enough"), until L are in.
    let mut nq = [[0.0_f64; N]; L];
    let mut found = 0;
    'pairs: for a in 0..M {
        for b in a + 1..M {
            let d = [p[b][0] - p[a][0], p[b][1] - p[a][1], p[b][2] - p[a][2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if !positive(len) {
                continue;
            }
            let il = 1.0 / len;
            let u = [d[0] * il, d[1] * il, d[2] * il];
            // Contact-frame components: Rᵀ u at a (towards b), −Rᵀ u at b.
            let mut v = [0.0_f64; N];
            for t in 0..3 {
                let (ca, cb) = (&r[a][t], &r[b][t]);
                v[3 * a + t] = ca[0] * u[0] + ca[1] * u[1] + ca[2] * u[2];
                v[3 * b + t] = -(cb[0] * u[0] + cb[1] * u[1] + cb[2] * u[2]);
            }
            let norm0 = dot(&v, &v).sqrt();
            let mut before = norm0;
            let mut norm = before;
            for _ in 0..2 {
                for qk in &nq[..found] {
                    let s = dot(qk, &v);
                    for (vi, qi) in v.iter_mut().zip(qk) {
                        *vi -= s * qi;
                    }
                }
                norm = dot(&v, &v).sqrt();
                if norm > 0.5 * before {
                    break;
                }
                before = norm;
            }
            if norm > SQUEEZE_INDEPENDENCE * norm0 {
                let inorm = 1.0 / norm;
                for (qi, vi) in nq[found].iter_mut().zip(&v) {
                    *qi = vi * inorm;
                }
                found += 1;
                if found == L {
                    break 'pairs;
                }
            }
        }
    }
    if found < L {
        return false;
    }
    shaped(null, N, L);
    for (col, qk) in null.as_mut_slice().chunks_exact_mut(N).zip(&nq) {
        col.copy_from_slice(qk);
    }
    pinv_blocks::<M, N>(&q, &r, &k, &c, inv_m, pinv);
    true
}

/// `G⁺ = Gᵀ (G Gᵀ)⁻¹` of [`squeezes`] into `pinv` (n × 6), block i (rows 3i..3i+3)
/// `R_iᵀ [I/M + Q_i K C, −Q_i K]` from the centred points `q`, the columns `r` of
/// the R_i, K = J⁻¹ and the centroid `c`.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn pinv_blocks<const M: usize, const N: usize>(
    q: &[[f64; 3]; M],
    r: &[[[f64; 3]; 3]; M],
    k: &[[f64; 3]; 3],
    c: &[f64; 3],
    inv_m: f64,
    pinv: &mut DMatrix<f64>,
) {
    let mut out = [[0.0_f64; N]; 6];
    for (i, (qi, ri)) in q.iter().zip(r).enumerate() {
        // W = [q_i]× K column by column: q_i × (column s of K; K is symmetric).
        let w = [cross(qi, &k[0]), cross(qi, &k[1]), cross(qi, &k[2])];
        for t in 0..3 {
            let rt = &ri[t];
            // Row t of Y = R_iᵀ W, and of Y C: yᵀ [c]× = (y × c)ᵀ.
            let y = [
                rt[0] * w[0][0] + rt[1] * w[0][1] + rt[2] * w[0][2],
                rt[0] * w[1][0] + rt[1] * w[1][1] + rt[2] * w[1][2],
                rt[0] * w[2][0] + rt[1] * w[2][1] + rt[2] * w[2][2],
            ];
            let yc = cross(&y, c);
            // Row t of R_iᵀ [I/M + W C, −W] = [r_tᵀ/M + (y × c)ᵀ, −yᵀ].
            let row = 3 * i + t;
            for s in 0..3 {
                out[s][row] = rt[s] * inv_m + yc[s];
                out[3 + s][row] = -y[s];
            }
        }
    }
    shaped(pinv, N, 6);
    for (dst, src) in pinv.as_mut_slice().chunks_exact_mut(N).zip(&out) {
        dst.copy_from_slice(src);
    }
}

/// N of three PF contacts (points `p`, the columns `r` of the R_i) by classical
/// Gram–Schmidt of the three squeezes e_12, e_13, e_23 with their inner products
/// written out (|e|² = 2, e_12·e_13 = u_12·u_13, e_12·e_23 = −u_12·u_23,
/// e_13·e_23 = u_13·u_23 for the unit directions u_ab from a to b), in world
/// components, then turned into each contact's frame: mathematically the modified
/// Gram–Schmidt of [`squeezes`], without its chain of dependent square roots.
/// e_13 keeps at least √¾ of its length whatever the triangle; the third squeeze
/// must keep half of its own (else false, and the general loop decides), so that
/// classical Gram–Schmidt loses no orthogonality worth the name.
#[inline(always)]
fn tripod_null(p: &[[f64; 3]], r: &[[[f64; 3]; 3]], null: &mut DMatrix<f64>) -> bool {
    let sub = |a: &[f64; 3], b: &[f64; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let dot3 = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let d = [sub(&p[0], &p[1]), sub(&p[0], &p[2]), sub(&p[1], &p[2])];
    let mut u = [[0.0_f64; 3]; 3];
    for (uk, dk) in u.iter_mut().zip(&d) {
        let len = dot3(dk, dk).sqrt();
        if len.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let il = 1.0 / len;
        *uk = [dk[0] * il, dk[1] * il, dk[2] * il];
    }
    let s00 = 2.0 * dot3(&u[0], &u[0]);
    let s11 = 2.0 * dot3(&u[1], &u[1]);
    let s22 = 2.0 * dot3(&u[2], &u[2]);
    let s01 = dot3(&u[0], &u[1]);
    let s02 = -dot3(&u[0], &u[2]);
    let s12 = dot3(&u[1], &u[2]);
    let r00 = s00.sqrt();
    let (r01, r02) = (s01 / r00, s02 / r00);
    let t11 = s11 - r01 * r01;
    let r11 = t11.sqrt();
    let r12 = (s12 - r01 * r02) / r11;
    let t22 = s22 - r02 * r02 - r12 * r12;
    // Not a number fails too.
    if t22.partial_cmp(&(0.25 * s22)) != Some(std::cmp::Ordering::Greater) {
        return false;
    }
    let r22 = t22.sqrt();
    // World blocks (contact 1, 2, 3) of e_12 = (u, −u, 0), e_13 = (u', 0, −u'),
    // e_23 = (0, u'', −u''); n_1 = e_12/r00, n_2 = (e_13 − r01 n_1)/r11,
    // n_3 = (e_23 − r02 n_1 − r12 n_2)/r22.
    let e = [
        [u[0], u[0].map(|x| -x), [0.0; 3]],
        [u[1], [0.0; 3], u[1].map(|x| -x)],
        [[0.0; 3], u[2], u[2].map(|x| -x)],
    ];
    let mut n = [[[0.0_f64; 3]; 3]; 3];
    let (i0, i1, i2) = (1.0 / r00, 1.0 / r11, 1.0 / r22);
    for b in 0..3 {
        for t in 0..3 {
            let n0 = e[0][b][t] * i0;
            let n1 = (e[1][b][t] - r01 * n0) * i1;
            let n2 = (e[2][b][t] - r02 * n0 - r12 * n1) * i2;
            n[0][b][t] = n0;
            n[1][b][t] = n1;
            n[2][b][t] = n2;
        }
    }
    let mut out = [[0.0_f64; 9]; 3];
    for (oj, nj) in out.iter_mut().zip(&n) {
        for (b, blk) in nj.iter().enumerate() {
            for t in 0..3 {
                oj[3 * b + t] = dot3(&r[b][t], blk);
            }
        }
    }
    shaped(null, 9, 3);
    for (dst, src) in null.as_mut_slice().chunks_exact_mut(9).zip(&out) {
        dst.copy_from_slice(src);
    }
    true
}

/// The stack QR path: `Gᵀ = Q R` by six Householder reflections H_k = I − β_k v_k v_kᵀ
/// (Q = H_0 ⋯ H_5). When the certificate `‖R⁻¹‖_F ‖G‖_F < 1 / (FAST_MARGIN · RANK_TOL)`
/// holds (σ_min ≥ 1/‖R⁻¹‖_F and σ_max ≤ ‖G‖_F, so σ_min/σ_max > FAST_MARGIN · RANK_TOL),
/// writes N = Q[:, 6..n] and `G⁺ = Gᵀ (G Gᵀ)⁻¹ = Q₁ R⁻ᵀ` into `null` and `pinv`
/// (resized only if their shapes differ) and returns true; otherwise leaves them
/// alone and returns false.
fn fast_null_and_pinv(g: &DMatrix<f64>, null: &mut DMatrix<f64>, pinv: &mut DMatrix<f64>) -> bool {
    // One copy per column count, so that every loop has a constant length.
    macro_rules! by_cols {
        ($($n:literal)*) => {
            match g.ncols() {
                $($n => stack_qr::<$n>(g, null, pinv),)*
                _ => false,
            }
        };
    }
    by_cols!(6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32)
}

/// [`fast_null_and_pinv`] for G of `N` columns (6 ≤ N ≤ [`MAX_FAST_COLS`]).
fn stack_qr<const N: usize>(
    g: &DMatrix<f64>,
    null: &mut DMatrix<f64>,
    pinv: &mut DMatrix<f64>,
) -> bool {
    // a[k] is column k of Gᵀ (row k of G); it becomes R above the diagonal. The
    // reflectors v[k] are stored at full length with zeros above row k, so that
    // every loop runs over all N entries (adding zeros is exact).
    let mut a = [[0.0_f64; N]; 6];
    let mut g_fro2 = 0.0;
    for (j, col) in g.column_iter().enumerate() {
        for (k, &x) in col.iter().enumerate() {
            a[k][j] = x;
            g_fro2 += x * x;
        }
    }
    let mut v = [[0.0_f64; N]; 6];
    let mut beta = [0.0_f64; 6];
    let mut r = [[0.0_f64; 6]; 6];
    for k in 0..6 {
        let mut vk = [0.0_f64; N];
        vk[k..].copy_from_slice(&a[k][k..]);
        let norm = dot(&vk, &vk).sqrt();
        // Zero or not a number: not of full rank, or not for this path.
        if norm.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let alpha = if vk[k] > 0.0 { -norm } else { norm };
        vk[k] -= alpha;
        beta[k] = 2.0 / dot(&vk, &vk);
        r[k][k] = alpha;
        for j in k + 1..6 {
            reflect(&vk, beta[k], &mut a[j]);
            r[k][j] = a[j][k];
        }
        v[k] = vk;
    }
    // Rows of R⁻¹ = columns of R⁻ᵀ: solve Rᵀ y = e_j by forward substitution.
    let mut rinv_t = [[0.0_f64; 6]; 6];
    let mut rinv_fro2 = 0.0;
    for (j, y) in rinv_t.iter_mut().enumerate() {
        for i in j..6 {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for l in j..i {
                s -= r[l][i] * y[l];
            }
            y[i] = s / r[i][i];
            rinv_fro2 += y[i] * y[i];
        }
    }
    let bound = 1.0 / (FAST_MARGIN * RANK_TOL);
    // NaN fails the certificate too.
    if (rinv_fro2 * g_fro2).partial_cmp(&(bound * bound)) != Some(std::cmp::Ordering::Less) {
        return false;
    }
    // Q x = H_0 (H_1 ⋯ (H_5 x)), on the n − 6 unit vectors e_6… (N) and the six
    // columns [R⁻ᵀ e_j; 0] (G⁺ = Q₁ R⁻ᵀ), all at once.
    let mut x = [[0.0_f64; N]; N];
    for (q, xq) in x[..N - 6].iter_mut().enumerate() {
        xq[6 + q] = 1.0;
    }
    for (xj, y) in x[N - 6..].iter_mut().zip(&rinv_t) {
        xj[..6].copy_from_slice(y);
    }
    for k in (0..6).rev() {
        for xj in x.iter_mut() {
            reflect(&v[k], beta[k], xj);
        }
    }
    shaped(null, N, N - 6);
    for (mut col, xq) in null.column_iter_mut().zip(&x[..N - 6]) {
        col.as_mut_slice().copy_from_slice(xq);
    }
    shaped(pinv, N, 6);
    for (mut col, xj) in pinv.column_iter_mut().zip(&x[N - 6..]) {
        col.as_mut_slice().copy_from_slice(xj);
    }
    true
}

/// `x ← (I − β v vᵀ) x`.
#[inline(always)]
fn reflect<const N: usize>(v: &[f64; N], beta: f64, x: &mut [f64; N]) {
    let s = beta * dot(v, x);
    for (xi, vi) in x.iter_mut().zip(v) {
        *xi -= s * vi;
    }
}

/// `xᵀ y` in four interleaved partial sums, so that the additions do not wait
/// on one another.
#[inline(always)]
fn dot<const N: usize>(x: &[f64; N], y: &[f64; N]) -> f64 {
    let mut acc = [0.0_f64; 4];
    for (i, (a, b)) in x.iter().zip(y).enumerate() {
        acc[i % 4] += a * b;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// Null-space basis, pseudo-inverse and rank of a 6 × n matrix.
fn null_and_pinv(g: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>, usize) {
    let n = g.ncols();
    // Eigen-decomposition of the symmetric n × n matrix GᵀG gives the right singular
    // vectors completely (nalgebra's thin SVD would drop the null directions when n > 6).
    let gtg = g.transpose() * g;
    let eig = nalgebra::SymmetricEigen::new(gtg);
    let smax = eig
        .eigenvalues
        .iter()
        .cloned()
        .fold(0.0_f64, f64::max)
        .sqrt();
    let tol = RANK_TOL * smax.max(1e-300);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let rank = idx
        .iter()
        .filter(|&&i| eig.eigenvalues[i].max(0.0).sqrt() > tol)
        .count()
        .min(g.nrows());
    let mut null = DMatrix::zeros(n, n - rank);
    for (k, &i) in idx[rank..].iter().enumerate() {
        null.set_column(k, &eig.eigenvectors.column(i));
    }
    // G⁺ = V_r Σ_r⁻² V_rᵀ Gᵀ.
    let mut pinv = DMatrix::zeros(n, 6);
    for &i in &idx[..rank] {
        let v = eig.eigenvectors.column(i);
        let gv = g * v;
        pinv += (v * gv.transpose()) / eig.eigenvalues[i];
    }
    (null, pinv, rank)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    use crate::grasp::testutil::{frictionless_pair, tripod};

    #[test]
    fn tripod_has_full_rank_and_three_internal_forces() {
        let gm = GripMatrix::new(&tripod());
        assert_eq!(gm.rank, 6);
        assert_eq!(gm.internal_dim(), 3);
        assert!((&gm.g * &gm.null).norm() < 1e-12);
        let nn = gm.null.transpose() * &gm.null;
        assert!((nn - DMatrix::identity(3, 3)).norm() < 1e-12);
    }

    #[test]
    fn decomposition_is_in_equilibrium() {
        let gm = GripMatrix::new(&tripod());
        let w = Wrench::new(Vector3::new(0.0, 0.0, -0.4), Vector3::new(0.0, 0.0, 0.004));
        let lambda = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let f = gm.force(&w, &lambda);
        assert!(gm.residual(&f, &w).norm() < 1e-12);
    }

    #[test]
    fn two_frictionless_points_leave_g_rank_deficient() {
        let c = frictionless_pair();
        let gm = GripMatrix::new(&c);
        assert_eq!(gm.rank, 1);
        assert_eq!(gm.internal_dim(), 1);
        // The internal force squeezes: both components equal.
        assert!((gm.null[(0, 0)] - gm.null[(1, 0)]).abs() < 1e-12);
    }

    #[test]
    fn min_norm_force_equals_the_pseudo_inverse_solution() {
        let w = Wrench::new(
            Vector3::new(0.1, 0.0, -0.4),
            Vector3::new(0.0, 0.002, 0.004),
        );
        let c = tripod();
        let (g, _) = grip_map(&c);
        let fast = min_norm_force(&g, &w).expect("a tripod has full rank");
        let gm = GripMatrix::new_eigen(&c);
        assert!((&fast - gm.particular(&w)).norm() < 1e-12 * (1.0 + fast.norm()));
        // Rank-deficient grasps are left to the eigen-decomposition.
        let (g2, _) = grip_map(&frictionless_pair());
        assert!(min_norm_force(&g2, &w).is_none());
    }

    #[test]
    fn a_tripod_takes_the_stack_path_and_collinear_contacts_do_not() {
        let (g, _) = grip_map(&tripod());
        let (mut null, mut pinv) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
        assert!(fast_null_and_pinv(&g, &mut null, &mut pinv));
        assert_eq!((null.shape(), pinv.shape()), ((9, 3), (9, 6)));
        let line: Vec<Contact> = (0..3)
            .map(|i| {
                let p = Vector3::x() * (0.01 * i as f64);
                Contact::new(format!("c{i}"), p, Vector3::y(), ContactModel::PF, 0.5)
            })
            .collect();
        let (g, _) = grip_map(&line);
        assert!(!fast_null_and_pinv(&g, &mut null, &mut pinv));
        let gm = GripMatrix::new_qr(&line);
        assert_eq!(gm.rank, 5);
        assert_eq!(gm.internal_dim(), 4);
    }

    /// Random grasps of 2–8 contacts of any model: points on a sphere, or close to
    /// a line (`squash` > 0 pulls them towards the x axis, down to 1e-9 of the
    /// radius, and exactly onto it at 1), normals tilted from the inward radial.
    fn random_contacts() -> impl Strategy<Value = Vec<Contact>> {
        let contact = (
            prop::sample::select(vec![ContactModel::P, ContactModel::PF, ContactModel::SF]),
            prop::collection::vec(-1.0..1.0f64, 3),
            prop::collection::vec(-0.4..0.4f64, 3),
        );
        (
            prop::collection::vec(contact, 2..=8),
            0.01..0.1f64,
            prop::sample::select(vec![0.0, 0.0, 0.0, 1e-3, 1e-5, 1e-7, 1e-9, 1.0]),
        )
            .prop_map(|(cs, r, squash)| {
                cs.into_iter()
                    .enumerate()
                    .map(|(i, (model, d, t))| {
                        let d = Vector3::new(d[0], d[1], d[2]);
                        let d = if d.norm() < 1e-3 {
                            Vector3::x()
                        } else {
                            d.normalize()
                        };
                        let mut p = d * r;
                        if squash > 0.0 {
                            let off = if squash == 1.0 { 0.0 } else { squash };
                            p = Vector3::new(p.x, p.y * off, p.z * off);
                        }
                        let normal = -d + Vector3::new(t[0], t[1], t[2]);
                        let mut c = Contact::new(format!("c{i}"), p, normal, model, 0.5);
                        c.mu_torsion = 0.002;
                        c
                    })
                    .collect()
            })
    }

    /// 2-norm condition number of G's non-zero part (σ_max / σ_rank), and the SVD's
    /// orthogonal projector onto ker G and pseudo-inverse at the same rank.
    fn svd_reference(g: &DMatrix<f64>, rank: usize) -> (f64, DMatrix<f64>, DMatrix<f64>) {
        let n = g.ncols();
        let svd = g.transpose().svd(true, true);
        let u = svd.u.as_ref().expect("U was asked for");
        let vt = svd.v_t.as_ref().expect("Vᵀ was asked for");
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
        let s = |k: usize| svd.singular_values[order[k]];
        let kappa = if rank == 0 { 1.0 } else { s(0) / s(rank - 1) };
        let mut range = DMatrix::zeros(n, n);
        let mut pinv = DMatrix::zeros(n, 6);
        for &k in &order[..rank] {
            let uk = u.column(k);
            range += uk * uk.transpose();
            // Gᵀ = U Σ Vᵀ, so G⁺ = (Gᵀ)⁺ᵀ = U Σ⁻¹ Vᵀ.
            pinv += uk * vt.row(k) / svd.singular_values[k];
        }
        (kappa, DMatrix::identity(n, n) - range, pinv)
    }

    fn grip_config() -> Config {
        Config {
            cases: 256,
            rng_seed: RngSeed::Fixed(0x6219_0001),
            failure_persistence: None,
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(grip_config())]
        /// The fast G, N, G⁺ and rank agree with the SVD (to 1e-12 relative times the
        /// condition number κ of G, the SVD's own accuracy) and with the
        /// eigen-decomposition path (to 1e-12 κ², its accuracy: it squares G); N is
        /// orthonormal with G N = 0, and G G⁺ G = G. Where the fast path declines,
        /// the result is the eigen path's, bit for bit.
        #[test]
        fn the_fast_grip_matrix_agrees_with_the_svd(contacts in random_contacts()) {
            let fast = GripMatrix::new_qr(&contacts);
            let eig = GripMatrix::new_eigen(&contacts);
            prop_assert_eq!(&fast.g, &eig.g);
            prop_assert_eq!(&fast.offsets, &eig.offsets);
            prop_assert_eq!(fast.rank, eig.rank);
            let g = &fast.g;
            let gn = g.norm().max(f64::MIN_POSITIVE);
            let n = g.ncols();
            let l = fast.internal_dim();
            prop_assert_eq!(l, n - fast.rank);
            let (kappa, proj, pinv) = svd_reference(g, fast.rank);
            let (mut scratch_n, mut scratch_p) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
            let took_fast = fast_null_and_pinv(g, &mut scratch_n, &mut scratch_p);
            if !took_fast {
                prop_assert_eq!(&fast.null, &eig.null);
                prop_assert_eq!(&fast.pinv, &eig.pinv);
                return Ok(());
            }
            prop_assert_eq!(fast.rank, 6);
            prop_assert!(kappa < 1.0 / (FAST_MARGIN * RANK_TOL));
            let nt_n = fast.null.transpose() * &fast.null;
            prop_assert!((nt_n - DMatrix::identity(l, l)).norm() <= 1e-12 * (l as f64).max(1.0));
            prop_assert!((g * &fast.null).norm() <= 1e-12 * gn);
            let ggg = g * &fast.pinv * g;
            prop_assert!((ggg - g).norm() <= 1e-12 * kappa * gn, "G G⁺ G ≠ G");
            let p_fast = &fast.null * fast.null.transpose();
            let pn = pinv.norm();
            let d_svd = ((&p_fast - &proj).norm(), (&fast.pinv - &pinv).norm() / pn);
            prop_assert!(d_svd.0 <= 1e-12 * kappa, "N Nᵀ off the SVD's by {:e}, κ {kappa:e}", d_svd.0);
            prop_assert!(d_svd.1 <= 1e-12 * kappa, "G⁺ off the SVD's by {:e}, κ {kappa:e}", d_svd.1);
            let p_eig = &eig.null * eig.null.transpose();
            let d_eig = ((&p_fast - &p_eig).norm(), (&fast.pinv - &eig.pinv).norm() / pn);
            let k2 = kappa * kappa;
            prop_assert!(d_eig.0 <= 1e-12 * k2, "N Nᵀ off the eigen path's by {:e}, κ {kappa:e}", d_eig.0);
            prop_assert!(d_eig.1 <= 1e-12 * k2, "G⁺ off the eigen path's by {:e}, κ {kappa:e}", d_eig.1);
        }
    }

    /// Largest distance from 1 of the singular values of `aᵀ b`: zero when the
    /// orthonormal columns of `a` and `b` span the same space.
    fn span_gap(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        assert_eq!(a.shape(), b.shape());
        if a.ncols() == 0 {
            return 0.0;
        }
        let s = (a.transpose() * b).singular_values();
        s.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max)
    }

    /// Whether `new` takes the squeeze path for these contacts.
    fn took_squeezes(contacts: &[Contact]) -> bool {
        let (g, _) = grip_map(contacts);
        let (mut null, mut pinv) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
        squeeze_null_and_pinv(contacts, &g, &mut null, &mut pinv)
    }

    /// The squeeze path's N and G⁺ against the eigen path's, and the algebra they
    /// satisfy without any reference: NᵀN = I, G N = 0, G G⁺ = I, G⁺ G + N Nᵀ = I (the
    /// row space of G and ker G complete each other), N's first column the squeeze of
    /// the first pair. `tol` scales with the accuracy of the eigen path (1e-12 κ²).
    pub(crate) fn check_squeeze_path(contacts: &[Contact], tol: f64) {
        let sq = GripMatrix::new(contacts);
        let eig = GripMatrix::new_eigen(contacts);
        assert_eq!(sq.g, eig.g);
        assert_eq!((sq.rank, eig.rank), (6, 6));
        let n = sq.ncols();
        let l = n - 6;
        assert_eq!(sq.null.shape(), (n, l));
        let gn = sq.g.norm();
        let id = |k| DMatrix::<f64>::identity(k, k);
        assert!(
            (sq.null.transpose() * &sq.null - id(l)).norm() < 1e-12,
            "NᵀN ≠ I"
        );
        assert!((&sq.g * &sq.null).norm() < 1e-12 * gn, "G N ≠ 0");
        let ggp = &sq.g * &sq.pinv;
        assert!((ggp - id(6)).norm() < tol, "G G⁺ ≠ I");
        let complete = &sq.pinv * &sq.g + &sq.null * sq.null.transpose();
        assert!((complete - id(n)).norm() < tol, "G⁺ G + N Nᵀ ≠ I");
        let gap = span_gap(&sq.null, &eig.null);
        assert!(
            gap < tol,
            "N_newᵀ N_eig has a singular value {gap:e} from 1"
        );
        let dp = (&sq.pinv - &eig.pinv).norm() / eig.pinv.norm();
        assert!(dp < tol, "G⁺ off the eigen path's by {dp:e}");
        // The first column is the squeeze of contacts 1 and 2, normalised.
        let (_, e) = squeeze_basis(contacts);
        let e0 = e.column(0) / e.column(0).norm();
        assert!((sq.null.column(0) - e0).norm() < 1e-12);
    }

    #[test]
    fn a_tripod_takes_the_squeeze_path() {
        assert!(took_squeezes(&tripod()));
        check_squeeze_path(&tripod(), 1e-12);
    }

    /// Four and eight PF contacts not in one plane take the squeeze path (n − 6 of
    /// the 6 or 28 squeezes independent).
    #[test]
    fn more_contacts_in_general_position_take_the_squeeze_path() {
        let on_sphere = |m: usize| -> Vec<Contact> {
            (0..m)
                .map(|i| {
                    let z = -0.8 + 1.6 * i as f64 / (m - 1) as f64;
                    let a = 2.4 * i as f64;
                    let r = (1.0 - z * z).sqrt();
                    let p = Vector3::new(r * a.cos(), r * a.sin(), z) * 0.03;
                    Contact::new(format!("c{i}"), p, -p, ContactModel::PF, 0.5)
                })
                .collect()
        };
        for m in [4, 5, 8] {
            let c = on_sphere(m);
            assert!(took_squeezes(&c), "{m} contacts");
            check_squeeze_path(&c, 1e-11);
        }
        // Nine contacts are beyond the stack buffers: the eigen path.
        assert!(!took_squeezes(&on_sphere(9)));
    }

    /// Grasps whose ker G the squeezes do not span, or whose G is not of full rank,
    /// take the eigen path: `new` is `new_eigen` bit for bit.
    #[test]
    fn degenerate_grasps_take_the_eigen_path() {
        let pf =
            |p: Vector3<f64>, nrm: Vector3<f64>| Contact::new("c", p, nrm, ContactModel::PF, 0.5);
        let collinear: Vec<Contact> = (0..3)
            .map(|i| pf(Vector3::x() * (0.01 * i as f64), Vector3::y()))
            .collect();
        let two = tripod()[..2].to_vec();
        let mut sf = tripod();
        sf.iter_mut().for_each(|c| c.model = ContactModel::SF);
        let mut p = tripod();
        p.iter_mut().for_each(|c| c.model = ContactModel::P);
        let mut mixed = tripod();
        mixed[0].model = ContactModel::SF;
        // Four contacts in one plane: the squeezes span 5 of ker G's 6 dimensions
        // (the plane's out-of-plane flex), G has full rank.
        let square: Vec<Contact> = (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
                let q = Vector3::new(a.cos(), a.sin(), 0.0) * 0.03;
                pf(q, -q + Vector3::z() * 0.2)
            })
            .collect();
        assert_eq!(GripMatrix::new_eigen(&square).rank, 6);
        for (name, c) in [
            ("collinear", collinear),
            ("two contacts", two),
            ("SF", sf),
            ("P", p),
            ("mixed SF and PF", mixed),
            ("coplanar four", square),
            ("frictionless pair", frictionless_pair()),
        ] {
            assert!(!took_squeezes(&c), "{name}");
            let (a, b) = (GripMatrix::new(&c), GripMatrix::new_eigen(&c));
            assert_eq!((&a.g, &a.null, &a.pinv), (&b.g, &b.null, &b.pinv), "{name}");
            assert_eq!((a.rank, &a.offsets), (b.rank, &b.offsets), "{name}");
        }
    }

    /// Three contacts close to a line: the squeeze path while G is well enough
    /// conditioned and its squeezes independent, the eigen path beyond.
    #[test]
    fn nearly_collinear_tripods_hand_over_to_the_eigen_path() {
        let mut taken = Vec::new();
        for off in [1e-1, 1e-2, 1e-3, 1e-5, 1e-7, 1e-9] {
            let c: Vec<Contact> = (0..3)
                .map(|i| {
                    let p =
                        Vector3::new(0.01 * i as f64, if i == 1 { off * 0.01 } else { 0.0 }, 0.0);
                    Contact::new(
                        "c",
                        p,
                        Vector3::y() + Vector3::z() * 0.1 * i as f64,
                        ContactModel::PF,
                        0.5,
                    )
                })
                .collect();
            if took_squeezes(&c) {
                let (kappa, _, _) = svd_reference(&grip_map(&c).0, 6);
                check_squeeze_path(&c, 1e-12 * kappa * kappa);
            } else {
                let (a, b) = (GripMatrix::new(&c), GripMatrix::new_eigen(&c));
                assert_eq!((&a.null, &a.pinv, a.rank), (&b.null, &b.pinv, b.rank));
            }
            taken.push(took_squeezes(&c));
        }
        eprintln!("squeeze path taken: {taken:?}");
        assert!(taken[0] && !taken[5], "{taken:?}");
    }

    proptest! {
        #![proptest_config(grip_config())]
        /// `new` on random grasps: where it takes the squeeze path, the checks of
        /// `check_squeeze_path` to the eigen path's accuracy (1e-12 κ²) and N Nᵀ and
        /// G⁺ against the SVD's; elsewhere it is `new_eigen` bit for bit.
        #[test]
        fn new_agrees_with_the_eigen_path(contacts in random_contacts()) {
            let eig = GripMatrix::new_eigen(&contacts);
            if took_squeezes(&contacts) {
                let (kappa, proj, pinv) = svd_reference(&eig.g, 6);
                check_squeeze_path(&contacts, 1e-12 * kappa * kappa);
                // Against the SVD: N Nᵀ (N from exact kernel vectors) to 1e-12 κ,
                // G⁺ (from G Gᵀ, which squares G) to 1e-12 κ² relative.
                let new = GripMatrix::new(&contacts);
                let d_proj = (&new.null * new.null.transpose() - &proj).norm();
                let d_pinv = (&new.pinv - &pinv).norm() / pinv.norm();
                prop_assert!(d_proj <= 1e-12 * kappa, "N Nᵀ off the SVD's by {d_proj:e}, κ {kappa:e}");
                prop_assert!(d_pinv <= 1e-12 * kappa * kappa, "G⁺ off the SVD's by {d_pinv:e}, κ {kappa:e}");
            } else {
                let new = GripMatrix::new(&contacts);
                prop_assert_eq!(&new.null, &eig.null);
                prop_assert_eq!(&new.pinv, &eig.pinv);
                prop_assert_eq!(new.rank, eig.rank);
            }
        }
    }

    /// `update_squeeze` through contacts that change every call and shapes that
    /// change, bit for bit `new`.
    #[test]
    fn update_squeeze_through_changing_contacts_is_new() {
        let mut gm = GripMatrix::new(&tripod());
        let mut sf = tripod();
        sf[0].model = ContactModel::SF;
        for k in 0..6 {
            let mut c = if k == 3 { sf.clone() } else { tripod() };
            c[k % 3].frame.translation.vector.z += 1e-3 * k as f64;
            gm.update_squeeze(&c);
            let fresh = GripMatrix::new(&c);
            assert_eq!(
                (&gm.g, &gm.null, &gm.pinv),
                (&fresh.g, &fresh.null, &fresh.pinv)
            );
            assert_eq!((gm.rank, &gm.offsets), (fresh.rank, &fresh.offsets));
        }
    }

    /// The random grasps exercise both paths: most take the stack QR, the
    /// collinear, two-contact and frictionless ones the eigen path.
    #[test]
    fn random_grasps_take_both_paths() {
        use proptest::strategy::ValueTree;
        let mut runner = proptest::test_runner::TestRunner::new(grip_config());
        let strategy = random_contacts();
        let (mut fast, mut slow) = (0, 0);
        let (mut null, mut pinv) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
        for _ in 0..256 {
            let contacts = strategy.new_tree(&mut runner).expect("a grasp").current();
            let (g, _) = grip_map(&contacts);
            if fast_null_and_pinv(&g, &mut null, &mut pinv) {
                fast += 1;
            } else {
                slow += 1;
            }
        }
        assert!(
            fast >= 64 && slow >= 16,
            "stack QR {fast}, eigen {slow} of 256"
        );
    }

    /// `update` gives `new`'s result bit for bit, kept or rebuilt.
    #[test]
    fn update_is_new_bit_for_bit() {
        let mut gm = GripMatrix::new(&tripod());
        let mut moved = tripod();
        moved[1].frame.translation.vector.z += 1e-3;
        for c in [
            tripod(),
            moved,
            frictionless_pair(),
            frictionless_pair(),
            tripod(),
        ] {
            gm.update(&c);
            let fresh = GripMatrix::new(&c);
            assert_eq!(gm.g, fresh.g);
            assert_eq!(gm.null, fresh.null);
            assert_eq!(gm.pinv, fresh.pinv);
            assert_eq!((gm.rank, &gm.offsets), (fresh.rank, &fresh.offsets));
        }
    }

    /// `update_qr` rebuilds what `new_qr` builds, whatever the previous contacts were.
    #[test]
    fn update_qr_matches_new_qr_across_shapes() {
        let mut gm = GripMatrix::new_qr(&tripod());
        for c in [
            frictionless_pair(),
            tripod(),
            tripod()[..2].to_vec(),
            tripod(),
        ] {
            gm.update_qr(&c);
            let fresh = GripMatrix::new_qr(&c);
            assert_eq!(gm.g, fresh.g);
            assert_eq!(gm.null, fresh.null);
            assert_eq!(gm.pinv, fresh.pinv);
            assert_eq!((gm.rank, &gm.offsets), (fresh.rank, &fresh.offsets));
        }
    }
}
