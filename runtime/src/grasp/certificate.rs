//! A checked certificate that a `min_normal` problem is infeasible, over the
//! circumscribed friction pyramids (the Karlsruhe paper §6.1; derivation in
//! docs/math/grasp_forces.md, "Infeasible by the circumscribed pyramids").
//!
//! The inscribed n-facet pyramid's faces are `(cos θ_k, sin θ_k)·f_t ≤ μ cos(π/n) f_n`;
//! the supporting half-spaces `(cos θ_k, sin θ_k)·f_t ≤ μ f_n` of the same
//! directions hold for every force in the exact Coulomb cone (`(cos θ_k, sin θ_k)·f_t
//! ≤ ‖f_t‖ ≤ μ f_n`), so their intersection, the circumscribed pyramid, contains
//! the cone. With the problem's other rows (normal bounds, SF torsion, joint
//! torques, exact already) they are valid inequalities `a'_k·λ + c'_k ≥ 0` in
//! λ-space (f = f₀ + N λ): if that LP is infeasible, so is the exact problem.
//!
//! Weights z ≥ 0 on the rows are tried from three sources, cheapest first.
//! Where the inscribed pyramids' Chebyshev LP (the barrier's start) ended with
//! d* < 0, its multipliers y prove the inscribed rows infeasible; its active
//! rows are most often those of the circumscribed LP's Farkas certificate, so
//! the weights refitted to the circumscribed rows on them (least squares of
//! Σ z_k a'_k = 0, Σ z_k = 1, exact where they are L + 1 rows) come first,
//! then y/‖a_k‖ as it is. Only where neither passes does the circumscribed LP
//! run, whose Farkas ray ([`DenseLp::farkas`]) gives the weights. (On the
//! issue-13 problem set the first two prove 316 of the 416 infeasible problems.)
//!
//! No source is trusted: [`verify`] recomputes r = Σ z_k a'_k and
//! v = Σ z_k c'_k on the rows themselves, scales to v = −1, and accepts only if
//! ‖r‖ B < 1/2 with B a finite bound on ‖λ‖ over the feasible set
//! ([`lambda_bound`]): any feasible λ would give 0 ≤ r·λ − 1 ≤ ‖r‖ B − 1 < 0.
//! A certificate so cancelling that rounding could matter is refused as well.
//! Symbols: N, λ, f₀, μ, a'_k, c'_k, z, B.

use crate::contact::ContactModel;
use crate::grasp::gfo::{lambda_bound, ConstraintKind, GfoProblem};
use crate::grasp::lp::{DenseLp, LpStatus};
use crate::grasp::max_margin::MaxMarginSolver;
use crate::math::dense::{chol, chol_solve};

/// Largest Σ z_k E_k (E_k the size of row k's terms, see [`verify`]) per unit of
/// |v| a certificate may have: the rows and the sums are computed to a few ulps
/// of their terms, so below this their rounding stays under 1e-3 of the
/// normalised inequality, far inside the margin 1/2.
const MAX_CANCELLATION: f64 = 1e12;

/// The circumscribed-pyramid LP and its certificate check, with reusable
/// buffers: after the first solve of a given size nothing is allocated.
#[derive(Debug, Clone)]
pub(crate) struct OuterPyramids {
    /// The valid rows a'_k (rows × L, row-major) and c'_k.
    a: Vec<f64>,
    c: Vec<f64>,
    /// E_k = ‖h'_k‖₁ (B + ‖f₀‖) + |g_k|: a bound on the size of the terms of
    /// row k at any feasible λ (N's rows have norm ≤ 1).
    size: Vec<f64>,
    /// The LP `−a'_k/‖a'_k‖ · λ ≤ c'_k/‖a'_k‖` over the rows with a'_k ≠ 0.
    lp_a: Vec<f64>,
    lp_b: Vec<f64>,
    lp_c: Vec<f64>,
    /// Row k and 1/‖a'_k‖ of each LP row.
    lp_row: Vec<(usize, f64)>,
    /// The certificate's weights z on the rows.
    z: Vec<f64>,
    /// [`OuterPyramids::vertex_weights`]'s rows, matrix and right-hand side.
    support: Vec<usize>,
    m: Vec<f64>,
    rhs: Vec<f64>,
    lp: DenseLp,
}

impl Default for OuterPyramids {
    fn default() -> Self {
        Self::new()
    }
}

impl OuterPyramids {
    /// An empty workspace.
    pub(crate) fn new() -> Self {
        Self {
            a: Vec::new(),
            c: Vec::new(),
            size: Vec::new(),
            lp_a: Vec::new(),
            lp_b: Vec::new(),
            lp_c: Vec::new(),
            lp_row: Vec::new(),
            z: Vec::new(),
            support: Vec::new(),
            m: Vec::new(),
            rhs: Vec::new(),
            lp: DenseLp::new(0, 0),
        }
    }

    /// Whether `p` is proved infeasible: the LP over the circumscribed
    /// pyramids of `mm`'s last [`MaxMarginSolver::build`] (which must be for
    /// `p`, with pyramids), minimising `objective`·λ (Σ f_n, any bounded
    /// direction would do), is infeasible and its Farkas ray passes [`verify`].
    /// False, never an error, whenever it is not so proved.
    pub(crate) fn certify(
        &mut self,
        p: &GfoProblem<'_>,
        mm: &MaxMarginSolver,
        objective: &[f64],
    ) -> bool {
        let l = p.grip.internal_dim();
        let bound = lambda_bound(p, &mm.f0);
        if l == 0 || !bound.is_finite() {
            return false;
        }
        self.rows(p, mm, bound);
        let m = self.c.len();
        // The inscribed pyramids' LP first, where it proved them infeasible:
        // its multipliers refitted to these rows (its active rows, most often
        // still the circumscribed LP's), then as they are. Only where neither
        // passes does the circumscribed LP run.
        self.z.resize(m, 0.0);
        if mm.inner_weights(&mut self.z) {
            if self.vertex_weights(l) && verify(&self.a, &self.c, &self.size, l, &self.z, bound) {
                return true;
            }
            if mm.inner_weights(&mut self.z)
                && verify(&self.a, &self.c, &self.size, l, &self.z, bound)
            {
                return true;
            }
        }
        self.lp_a.clear();
        self.lp_b.clear();
        self.lp_row.clear();
        self.z.clear();
        self.z.resize(m, 0.0);
        for k in 0..m {
            let ak = &self.a[k * l..(k + 1) * l];
            let norm = ak.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm == 0.0 {
                // A row independent of λ: violated, it is a certificate alone.
                if self.c[k] < 0.0 {
                    self.z[k] = 1.0;
                    return verify(&self.a, &self.c, &self.size, l, &self.z, bound);
                }
                continue;
            }
            let inv = 1.0 / norm;
            self.lp_a.extend(ak.iter().map(|v| -v * inv));
            self.lp_b.push(self.c[k] * inv);
            self.lp_row.push((k, inv));
        }
        self.lp_c.clear();
        self.lp_c.extend(objective.iter().map(|v| -v));
        if self.lp.capacity().0 < self.lp_b.len() || self.lp.capacity().1 < l {
            self.lp = DenseLp::new(self.lp_b.len(), l);
        }
        if !matches!(
            self.lp.solve(&self.lp_a, &self.lp_b, &self.lp_c),
            Ok(LpStatus::Infeasible)
        ) {
            return false;
        }
        let Some(y) = self.lp.farkas() else {
            return false;
        };
        for (&yj, &(k, inv)) in y.iter().zip(&self.lp_row) {
            self.z[k] = yj * inv;
        }
        verify(&self.a, &self.c, &self.size, l, &self.z, bound)
    }

    /// The weights on the rows where `self.z` is non-zero (the Chebyshev
    /// LP's active rows, at most L + 1), refitted to the circumscribed rows:
    /// the least-squares solution of Σ z_k a'_k = 0, Σ z_k = 1 on them (exact
    /// where they are L + 1 independent rows), if it is ≥ 0. False (z
    /// unspecified) otherwise.
    fn vertex_weights(&mut self, l: usize) -> bool {
        self.support.clear();
        self.support.extend(
            self.z
                .iter()
                .enumerate()
                .filter(|(_, z)| **z > 0.0)
                .map(|(k, _)| k),
        );
        let w = self.support.len();
        if w == 0 || w > l + 1 {
            return false;
        }
        // Normal equations: (MᵀM) z = Mᵀ e_L = 1, M's columns (a'_k, 1).
        self.m.clear();
        self.m.resize(w * w, 0.0);
        for (i, &ki) in self.support.iter().enumerate() {
            for (j, &kj) in self.support.iter().enumerate().take(i + 1) {
                let ai = &self.a[ki * l..(ki + 1) * l];
                let aj = &self.a[kj * l..(kj + 1) * l];
                self.m[i * w + j] = 1.0 + ai.iter().zip(aj).map(|(x, y)| x * y).sum::<f64>();
            }
        }
        self.rhs.clear();
        self.rhs.resize(w, 1.0);
        if !chol(&mut self.m, w) {
            return false;
        }
        chol_solve(&self.m, w, &mut self.rhs);
        if self.rhs.iter().any(|v| v.is_nan() || *v < 0.0) {
            return false;
        }
        self.z.fill(0.0);
        for (&k, &zk) in self.support.iter().zip(&self.rhs) {
            self.z[k] = zk;
        }
        true
    }

    /// The valid rows of the circumscribed pyramids from `mm`'s built rows: a
    /// friction face of contact i, inscribed coefficient μ cos(π/n) on f_n,
    /// gets μ ‖(cos θ_k, sin θ_k)‖ instead (μ to rounding, so that the row
    /// holds on the exact cone however the directions were rounded), i.e.
    /// a'_k = a_k + s N_n and c'_k = c_k + s f₀,n with s the difference; every
    /// other row is copied.
    fn rows(&mut self, p: &GfoProblem<'_>, mm: &MaxMarginSolver, bound: f64) {
        let l = p.grip.internal_dim();
        let f0_norm = mm.f0.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.a.clear();
        self.a.extend_from_slice(&mm.a[..mm.rows.len() * l]);
        self.c.clear();
        self.c.extend_from_slice(&mm.c[..mm.rows.len()]);
        self.size.clear();
        for (k, r) in mm.rows.iter().enumerate() {
            let ct = &p.contacts[r.contact];
            let mut h1: f64 = r.h.iter().map(|v| v.abs()).sum();
            if let ConstraintKind::FrictionFace(_) = r.kind {
                if ct.model != ContactModel::P {
                    let ni = ct.model.normal_index();
                    // ‖u_k‖ as a plain square root: the directions have
                    // unit length to rounding, where `hypot`'s guard against
                    // overflow buys nothing and costs a library call.
                    let outer = ct.mu * (r.h[0] * r.h[0] + r.h[1] * r.h[1]).sqrt();
                    let s = outer - r.h[ni];
                    let row = p.grip.offsets[r.contact] + ni;
                    let nrow = &mm.null_rm[row * l..(row + 1) * l];
                    for (x, y) in self.a[k * l..(k + 1) * l].iter_mut().zip(nrow) {
                        *x += s * y;
                    }
                    self.c[k] += s * mm.f0[row];
                    h1 += s.abs();
                }
            }
            self.size.push(h1 * (bound + f0_norm) + r.g.abs());
        }
    }

    /// The certificate's weights z on the rows (after a successful
    /// [`OuterPyramids::certify`] through the LP).
    #[cfg(test)]
    pub(crate) fn weights(&self) -> &[f64] {
        &self.z
    }

    /// The rows a'_k (row-major), c'_k and their sizes E_k of the last
    /// [`OuterPyramids::certify`].
    #[cfg(test)]
    pub(crate) fn valid_rows(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.a, &self.c, &self.size)
    }
}

/// Checks weights z on valid rows `a_k·λ + c_k ≥ 0` (a row-major, L = `l`
/// columns) as a certificate that no λ with ‖λ‖ ≤ `bound` satisfies them all:
/// every z_k finite and ≥ 0, v = Σ z_k c_k < 0, and with r = Σ z_k a_k scaled by
/// 1/(−v), ‖r‖ B < 1/2 (then any such λ would give 0 ≤ r·λ − 1 ≤ ‖r‖ B − 1 < 0),
/// B finite. `size` bounds each row's terms (E_k, see [`OuterPyramids`]):
/// Σ z_k E_k / (−v) > `MAX_CANCELLATION` is refused, as a certificate whose
/// inequality rounding could overturn.
pub(crate) fn verify(a: &[f64], c: &[f64], size: &[f64], l: usize, z: &[f64], bound: f64) -> bool {
    if !bound.is_finite() || l == 0 || z.len() != c.len() || size.len() != c.len() {
        return false;
    }
    if a.len() != c.len() * l {
        return false;
    }
    if !z.iter().all(|v| v.is_finite() && *v >= 0.0) {
        return false;
    }
    let (mut v, mut e) = (0.0, 0.0);
    for ((&zk, ck), ek) in z.iter().zip(c).zip(size) {
        v += zk * ck;
        e += zk * ek;
    }
    if v.is_nan() || v >= 0.0 || e.is_nan() || e > MAX_CANCELLATION * -v {
        return false;
    }
    let mut r2 = 0.0;
    for q in 0..l {
        let rq: f64 = z.iter().enumerate().map(|(k, zk)| zk * a[k * l + q]).sum();
        r2 += rq * rq;
    }
    let r_norm = r2.sqrt() / -v;
    r_norm * bound < 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Contact;
    use crate::grasp::gfo::ContactLimits;
    use crate::grasp::{GfoError, GripMatrix, MinNormalMethod, MinNormalSolver};
    use crate::math::Wrench;
    use nalgebra::Vector3;

    /// Three PF fingers 120° apart in the equator of a 30 mm sphere, μ = 0.5,
    /// 0 ≤ f_n ≤ `f_max`, holding `load` N along the axis.
    struct Tripod {
        contacts: Vec<Contact>,
        grip: GripMatrix,
        limits: Vec<ContactLimits>,
        wrench: Wrench,
    }

    impl Tripod {
        fn problem(&self) -> GfoProblem<'_> {
            GfoProblem {
                contacts: &self.contacts,
                grip: &self.grip,
                limits: &self.limits,
                wrench: self.wrench,
            }
        }
    }

    fn tripod(load: f64, f_max: f64) -> Tripod {
        let contacts = crate::grasp::testutil::tripod();
        let grip = GripMatrix::new(&contacts);
        let limits = vec![
            ContactLimits {
                f_min: 0.0,
                f_max,
                torque: None,
            };
            3
        ];
        let wrench = Wrench::new(Vector3::new(0.0, 0.0, -load), Vector3::zeros());
        Tripod {
            contacts,
            grip,
            limits,
            wrench,
        }
    }

    /// ∂(Σ f_n)/∂λ: the sum of N's normal rows.
    fn objective(p: &GfoProblem<'_>) -> Vec<f64> {
        let l = p.grip.internal_dim();
        (0..l)
            .map(|q| {
                p.contacts
                    .iter()
                    .enumerate()
                    .map(|(i, c)| p.grip.null[(p.grip.offsets[i] + c.model.normal_index(), q)])
                    .sum()
            })
            .collect()
    }

    /// A certificate and the rows it was checked on.
    struct Cert {
        z: Vec<f64>,
        a: Vec<f64>,
        c: Vec<f64>,
        size: Vec<f64>,
        bound: f64,
    }

    /// The certificate of `p` if the circumscribed pyramids' LP proves it
    /// infeasible.
    fn certificate(p: &GfoProblem<'_>) -> Option<Cert> {
        let mut mm = MaxMarginSolver::new(8);
        mm.build(p).unwrap();
        let mut outer = OuterPyramids::new();
        if !outer.certify(p, &mm, &objective(p)) {
            return None;
        }
        let (a, c, size) = outer.valid_rows();
        Some(Cert {
            z: outer.weights().to_vec(),
            a: a.to_vec(),
            c: c.to_vec(),
            size: size.to_vec(),
            bound: lambda_bound(p, &mm.f0),
        })
    }

    /// 40 N along the axis of the tripod needs f_n ≥ 40/(3 μ) = 26.7 N per
    /// finger, f_max is 10 N: far outside even the circumscribed pyramids, so the
    /// LP gives a certificate, and it checks: z ≥ 0, Σ z c' < 0 and Σ z a' = 0 to
    /// rounding on the rows themselves.
    #[test]
    fn an_infeasible_grasp_is_certified() {
        let tri = tripod(40.0, 10.0);
        let p = tri.problem();
        let Cert {
            z,
            a,
            c,
            size,
            bound: b,
        } = certificate(&p).expect("certified");
        assert!(verify(&a, &c, &size, p.grip.internal_dim(), &z, b));
        assert_farkas(&z, &a, &c, p.grip.internal_dim(), b);
        // The barrier says so, and names what the pyramid LP's Chebyshev point
        // names (the diagnosis of a fresh solver, as before the certificate).
        let mut fast = crate::grasp::BarrierMinNormal::new();
        assert_eq!(
            fast.solve(&p),
            Err(super::super::barrier::BarrierFailure::Infeasible)
        );
        let fresh = MaxMarginSolver::new(8)
            .solve_lambda(&p, Some(1.0))
            .unwrap_err();
        for method in [MinNormalMethod::Auto, MinNormalMethod::Barrier] {
            let e = MinNormalSolver::new(method).solve(&p).unwrap_err();
            assert_eq!(e, fresh, "{method:?}");
        }
        assert!(matches!(fresh, GfoError::Infeasible { .. }));
    }

    /// Where the inscribed pyramids' Chebyshev LP has already proved them
    /// infeasible (as the barrier's start does), its multipliers refitted to
    /// the circumscribed rows prove the problem without the second LP: the
    /// same verdict, weights on the LP's L + 1 active rows only, Σ z a' = 0 to
    /// rounding, and the weights check.
    #[test]
    fn the_inscribed_lps_multipliers_refitted_are_a_certificate() {
        let tri = tripod(40.0, 10.0);
        let p = tri.problem();
        let l = p.grip.internal_dim();
        let mut mm = MaxMarginSolver::new(8);
        mm.build(&p).unwrap();
        assert!(matches!(mm.chebyshev_built(&p, Some(1.0)), Ok(Err(_))));
        let mut y = vec![0.0; mm.rows.len()];
        assert!(mm.inner_weights(&mut y));
        let mut outer = OuterPyramids::new();
        assert!(outer.certify(&p, &mm, &objective(&p)));
        // No LP ran (its workspace was never sized): the weights sit on the
        // inner LP's active rows.
        assert_eq!(outer.lp.capacity(), (0, 0));
        let z = outer.weights();
        let active = y.iter().filter(|v| **v > 0.0).count();
        assert_eq!(active, l + 1);
        assert!(z.iter().zip(&y).all(|(z, y)| (*z > 0.0) == (*y > 0.0)));
        let (a, c, size) = outer.valid_rows();
        let bound = lambda_bound(&p, &mm.f0);
        assert!(verify(a, c, size, l, z, bound));
        assert_farkas(z, a, c, l, bound);
    }

    /// Σ z c' < 0 and Σ z a' = 0 to rounding (‖·‖ B below 1e-9 |Σ z c'|).
    fn assert_farkas(z: &[f64], a: &[f64], c: &[f64], l: usize, bound: f64) {
        let v: f64 = z.iter().zip(c).map(|(z, c)| z * c).sum();
        assert!(v < 0.0, "{v}");
        for q in 0..l {
            let rq: f64 = z.iter().enumerate().map(|(k, z)| z * a[k * l + q]).sum();
            assert!(rq.abs() * bound < 1e-9 * -v, "{rq}");
        }
    }

    /// A certificate altered in any of these ways fails the check: a weight
    /// made negative, the weight of a row that takes part doubled or removed,
    /// a bound B that is not finite, or rows of another (feasible) problem.
    #[test]
    fn a_tampered_certificate_is_rejected() {
        let tri = tripod(40.0, 10.0);
        let p = tri.problem();
        let l = p.grip.internal_dim();
        let Cert {
            z,
            a,
            c,
            size,
            bound: b,
        } = certificate(&p).expect("certified");
        assert!(verify(&a, &c, &size, l, &z, b));
        // The rows that take part (the LP's ray also has rounding-level
        // weights, 1e-16 of the others, which change nothing).
        let v: f64 = z.iter().zip(&c).map(|(z, c)| z * c).sum();
        let used: Vec<usize> = (0..z.len())
            .filter(|&k| {
                let norm = a[k * l..(k + 1) * l]
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt();
                z[k] * norm * b > 1e-6 * -v
            })
            .collect();
        assert!(used.len() >= 2, "{z:?}");
        for &k in &used {
            let mut t = z.clone();
            t[k] = -t[k];
            assert!(!verify(&a, &c, &size, l, &t, b), "row {k} negated");
            let mut t = z.clone();
            t[k] *= 2.0;
            assert!(!verify(&a, &c, &size, l, &t, b), "row {k} doubled");
            let mut t = z.clone();
            t[k] = 0.0;
            assert!(!verify(&a, &c, &size, l, &t, b), "row {k} removed");
        }
        let mut t = z.clone();
        t[used[0]] = f64::NAN;
        assert!(!verify(&a, &c, &size, l, &t, b), "NaN weight");
        assert!(!verify(&a, &c, &size, l, &z, f64::INFINITY), "B = ∞");
        assert!(!verify(&a, &c, &size, l, &vec![0.0; z.len()], b), "z = 0");
        // The same weights on the rows of the tripod holding 1 N (feasible).
        let tri1 = tripod(1.0, 10.0);
        let p1 = tri1.problem();
        let mut mm = MaxMarginSolver::new(8);
        mm.build(&p1).unwrap();
        let mut outer = OuterPyramids::new();
        outer.rows(&p1, &mm, lambda_bound(&p1, &mm.f0));
        let (a1, c1, size1) = outer.valid_rows();
        assert!(!verify(a1, c1, size1, l, &z, b), "another problem's rows");
    }

    /// Seeded random 3-contact PF grasps like the problem set's (and a wider
    /// load range): a feasible one (clarabel solves it) is never certified,
    /// and every certified one is one clarabel finds infeasible. Most of the
    /// infeasible ones are certified.
    #[test]
    fn feasible_grasps_are_never_certified() {
        use proptest::prelude::*;
        use proptest::strategy::ValueTree;
        use proptest::test_runner::{Config, RngSeed, TestRunner};
        let mut runner = TestRunner::new(Config {
            rng_seed: RngSeed::Fixed(0x1f),
            failure_persistence: None,
            ..Config::default()
        });
        let contact = (-0.5..0.5f64, 0.0..std::f64::consts::TAU, 0.3..1.0f64);
        let strategy = (
            [contact.clone(), contact.clone(), contact],
            prop::array::uniform3(-2.0..2.0f64),
            prop::array::uniform3(-0.01..0.01f64),
            0.5..20.0f64,
        );
        let (mut feasible, mut infeasible, mut certified) = (0, 0, 0);
        for _ in 0..300 {
            let (cs, force, moment, f_max) = strategy.new_tree(&mut runner).unwrap().current();
            let contacts: Vec<Contact> = cs
                .iter()
                .enumerate()
                .map(|(i, &(lat, lon, mu)): (usize, &(f64, f64, f64))| {
                    let out = Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
                    Contact::new(
                        format!("f{i}"),
                        out * 0.03,
                        -out,
                        crate::contact::ContactModel::PF,
                        mu,
                    )
                })
                .collect();
            let grip = GripMatrix::new(&contacts);
            if grip.rank < 6 {
                continue;
            }
            let limits = vec![
                ContactLimits {
                    f_min: 0.0,
                    f_max,
                    torque: None,
                };
                3
            ];
            let p = GfoProblem {
                contacts: &contacts,
                grip: &grip,
                limits: &limits,
                wrench: Wrench::new(Vector3::from(force), Vector3::from(moment)),
            };
            let exact = MinNormalSolver::new(MinNormalMethod::Clarabel).solve(&p);
            let cert = certificate(&p).is_some();
            match exact {
                Ok(_) => {
                    feasible += 1;
                    assert!(!cert, "a feasible grasp certified: {p:?}");
                }
                Err(GfoError::Infeasible { .. }) => {
                    infeasible += 1;
                    certified += usize::from(cert);
                }
                Err(e) => panic!("clarabel: {e}"),
            }
        }
        assert!(feasible > 50 && infeasible > 50, "{feasible} {infeasible}");
        assert!(2 * certified > infeasible, "{certified} of {infeasible}");
    }
}
