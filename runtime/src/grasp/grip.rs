//! The grip matrix `G = [Ad*_1 Q_1 … Ad*_m Q_m]` (the Karlsruhe paper §4.2; Murray's grasp map,
//! Murray 1989 §2), its null matrix N spanning ker G (the internal forces), and the
//! decomposition `f = G⁺(−w) + N λ` of every equilibrium contact force.
//!
//! `w` is the external wrench on the object (gravity and load) about the object
//! origin, in object coordinates; equilibrium is `G f + w = 0`.

use crate::contact::Contact;
use crate::math::{wrench_matrix, Wrench};
use nalgebra::{DMatrix, DVector};

/// Relative singular-value threshold below which a direction counts as null. The
/// singular values come from the eigenvalues of GᵀG, whose rounding error is about
/// ε·σ_max², so σ is resolved to about √ε·σ_max ≈ 1.5e-8·σ_max.
const RANK_TOL: f64 = 1e-7;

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
    /// Builds G, N and G⁺ for `contacts` (frames in object coordinates).
    pub fn new(contacts: &[Contact]) -> Self {
        let (g, offsets) = grip_map(contacts);
        // Full SVD of Gᵀ (n × 6) gives V (n × n) whose trailing columns span ker G.
        let (null, pinv, rank) = null_and_pinv(&g);
        Self {
            g,
            null,
            pinv,
            rank,
            offsets,
        }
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
    let mut offsets = Vec::with_capacity(contacts.len());
    let n: usize = contacts.iter().map(|c| c.model.dof()).sum();
    let mut g = DMatrix::zeros(6, n);
    let mut col = 0;
    for c in contacts {
        offsets.push(col);
        let w = wrench_matrix(&c.frame);
        let w = DMatrix::from_fn(6, 6, |i, j| w[(i, j)]);
        let block = w * c.model.wrench_basis();
        g.view_mut((0, col), (6, c.model.dof())).copy_from(&block);
        col += c.model.dof();
    }
    (g, offsets)
}

/// The minimum-norm equilibrium force `G⁺(−w) = Gᵀ (G Gᵀ)⁻¹ (−w)` when G has full
/// row rank (a Cholesky factorisation of the 6 × 6 G Gᵀ); `None` when it has not,
/// and [`GripMatrix::particular`] must be used.
pub fn min_norm_force(g: &DMatrix<f64>, w: &Wrench) -> Option<DVector<f64>> {
    let a = g * g.transpose();
    let scale = a.diagonal().max().max(f64::MIN_POSITIVE);
    let chol = nalgebra::Cholesky::new(a)?;
    // A tiny pivot means a rank-deficient G: leave it to the eigen-decomposition.
    if chol.l().diagonal().iter().any(|d| d * d < 1e-12 * scale) {
        return None;
    }
    let y = chol.solve(&-DVector::from_column_slice(w.to_vector().as_slice()));
    Some(g.transpose() * y)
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
    let mut offsets = Vec::with_capacity(m);
    let mut n = 0;
    for c in contacts {
        offsets.push(n);
        n += c.model.dof();
    }
    let mut e = DMatrix::zeros(n, pairs.len());
    for (k, &(a, b)) in pairs.iter().enumerate() {
        let d = contacts[b].point() - contacts[a].point();
        let u = d / d.norm().max(f64::MIN_POSITIVE);
        for (i, dir) in [(a, u), (b, -u)] {
            let local = contacts[i].frame.rotation.inverse() * dir;
            match contacts[i].model {
                crate::contact::ContactModel::P => e[(offsets[i], k)] = local.z,
                _ => {
                    for r in 0..3 {
                        e[(offsets[i] + r, k)] = local[r];
                    }
                }
            }
        }
    }
    (pairs, e)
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
        let gm = GripMatrix::new(&c);
        assert!((&fast - gm.particular(&w)).norm() < 1e-12 * (1.0 + fast.norm()));
        // Rank-deficient grasps are left to the eigen-decomposition.
        let (g2, _) = grip_map(&frictionless_pair());
        assert!(min_norm_force(&g2, &w).is_none());
    }
}
