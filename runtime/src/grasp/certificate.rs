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
//! λ-space (f = f₀ + N λ): if they have no common solution, neither has the
//! exact problem.
//!
//! The weights z ≥ 0 come from the Chebyshev LP over those rows
//! ([`MaxMarginSolver::circumscribed`]): where its optimum has d* < 0, its
//! multipliers y (Σ y_j â_j = 0, Σ y_j = 1, Σ y_j ĉ_j = d* on the normalised
//! rows) give z_k = y_j / ‖a'_k‖ with Σ z_k a'_k = 0 and Σ z_k c'_k = d* < 0,
//! and the LP's Chebyshev point is the diagnosis (the row violated most
//! there). One LP both proves the problem infeasible and names the finger.
//!
//! No source is trusted: [`verify`] recomputes r = Σ z_k a'_k and
//! v = Σ z_k c'_k on the rows themselves, scales to v = −1, and accepts only if
//! ‖r‖ B < 1/2 with B a finite bound on ‖λ‖ over the feasible set
//! ([`lambda_bound`]): any feasible λ would give 0 ≤ r·λ − 1 ≤ ‖r‖ B − 1 < 0.
//! A certificate so cancelling that rounding could matter is refused as well.
//! Symbols: N, λ, f₀, μ, a'_k, c'_k, z, B.

use crate::grasp::gfo::{lambda_bound, GfoProblem, Row};
use crate::grasp::max_margin::MaxMarginSolver;

/// Largest Σ z_k E_k (E_k the size of row k's terms, see [`verify`]) per unit of
/// |v| a certificate may have: the rows and the sums are computed to a few ulps
/// of their terms, so below this their rounding stays under 1e-3 of the
/// normalised inequality, far inside the margin 1/2.
const MAX_CANCELLATION: f64 = 1e12;

/// The certificate check's buffers: after the first call of a given size
/// nothing is allocated.
#[derive(Debug, Clone, Default)]
pub(crate) struct Certificate {
    /// The rows with positive weight (at most L + 1 from the LP's basis).
    rows: Vec<usize>,
    /// Their weights z_k > 0 (every other row's weight is 0).
    z: Vec<f64>,
    /// Their λ-parts a_k (row-major), constants c_k and sizes E_k
    /// ([`row_size`]), copied from the solver's rows.
    a: Vec<f64>,
    c: Vec<f64>,
    size: Vec<f64>,
}

impl Certificate {
    /// Whether `p` is proved infeasible by the last Chebyshev LP of `mm`,
    /// which must be a [`MaxMarginSolver::circumscribed`] solver built for
    /// `p`: the LP ended with d* < 0 (or a row independent of λ violated) and
    /// the weights from its multipliers pass [`verify`] on its rows (on those
    /// of positive weight: a row of weight 0 adds exactly nothing to the
    /// sums `verify` forms). False, never an error, whenever it is not so
    /// proved.
    pub(crate) fn certify(&mut self, p: &GfoProblem<'_>, mm: &MaxMarginSolver) -> bool {
        let l = p.grip.internal_dim();
        if l == 0 || !mm.is_circumscribed() || !mm.infeasible_weights(&mut self.rows, &mut self.z) {
            return false;
        }
        let bound = lambda_bound(p, &mm.f0);
        if !bound.is_finite() {
            return false;
        }
        let f0_norm = norm(&mm.f0);
        self.a.clear();
        self.c.clear();
        self.size.clear();
        for &k in &self.rows {
            self.a.extend_from_slice(&mm.a[k * l..(k + 1) * l]);
            self.c.push(mm.c[k]);
            self.size.push(row_size(&mm.rows[k], bound, f0_norm));
        }
        verify(&self.a, &self.c, &self.size, l, &self.z, bound)
    }

    /// The certificate's weights z on all of `mm`'s rows and the rows' sizes
    /// E_k (after a successful [`Certificate::certify`] on `mm`).
    #[cfg(test)]
    pub(crate) fn weights(&self, mm: &MaxMarginSolver, bound: f64) -> (Vec<f64>, Vec<f64>) {
        let mut z = vec![0.0; mm.rows.len()];
        for (&k, &zk) in self.rows.iter().zip(&self.z) {
            z[k] = zk;
        }
        let f0_norm = norm(&mm.f0);
        let size = mm
            .rows
            .iter()
            .map(|r| row_size(r, bound, f0_norm))
            .collect();
        (z, size)
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// E_k = ‖h_k‖₁ (B + ‖f₀‖) + |g_k| of row k: a bound on the size of its terms
/// at any λ with ‖λ‖ ≤ B (N's rows have norm ≤ 1), for [`verify`].
fn row_size(r: &Row, bound: f64, f0_norm: f64) -> f64 {
    r.h.iter().map(|v| v.abs()).sum::<f64>() * (bound + f0_norm) + r.g.abs()
}

/// Checks weights z on valid rows `a_k·λ + c_k ≥ 0` (a row-major, L = `l`
/// columns) as a certificate that no λ with ‖λ‖ ≤ `bound` satisfies them all:
/// every z_k finite and ≥ 0, v = Σ z_k c_k < 0, and with r = Σ z_k a_k scaled by
/// 1/(−v), ‖r‖ B < 1/2 (then any such λ would give 0 ≤ r·λ − 1 ≤ ‖r‖ B − 1 < 0),
/// B finite. `size` bounds each row's terms (E_k, see [`row_size`]):
/// Σ z_k E_k / (−v) > `MAX_CANCELLATION` is refused, as a certificate whose
/// inequality rounding could overturn.
pub(crate) fn verify(a: &[f64], c: &[f64], size: &[f64], l: usize, z: &[f64], bound: f64) -> bool {
    if !bound.is_finite() || l == 0 || z.len() != c.len() || size.len() != c.len() {
        return false;
    }
    if a.len() != c.len() * l {
        return false;
    }
    // Every z_k in [0, ∞) (NaN is not): one compare pair per entry, no branch.
    if !z
        .iter()
        .fold(true, |ok, v| ok & (*v >= 0.0) & (*v < f64::INFINITY))
    {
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

    /// A certificate and the rows it was checked on.
    struct Cert {
        z: Vec<f64>,
        a: Vec<f64>,
        c: Vec<f64>,
        size: Vec<f64>,
        bound: f64,
    }

    /// The circumscribed 8-facet pyramids' rows for `p`, and their Chebyshev
    /// LP's outcome (d capped at 1 N).
    fn circumscribed(p: &GfoProblem<'_>) -> (MaxMarginSolver, Result<f64, (usize, f64)>) {
        let mut mm = MaxMarginSolver::circumscribed(8);
        mm.build(p).unwrap();
        let r = mm.chebyshev_built(p, Some(1.0)).unwrap();
        (mm, r)
    }

    /// The certificate of `p` if the circumscribed pyramids' LP proves it
    /// infeasible.
    fn certificate(p: &GfoProblem<'_>) -> Option<Cert> {
        let (mm, _) = circumscribed(p);
        let mut cert = Certificate::default();
        if !cert.certify(p, &mm) {
            return None;
        }
        let bound = lambda_bound(p, &mm.f0);
        let (z, size) = cert.weights(&mm, bound);
        Some(Cert {
            z,
            a: mm.a.clone(),
            c: mm.c.clone(),
            size,
            bound,
        })
    }

    /// 40 N along the axis of the tripod needs f_n ≥ 40/(3 μ) = 26.7 N per
    /// finger, f_max is 10 N: far outside even the circumscribed pyramids, so the
    /// LP gives a certificate, and it checks: z ≥ 0, Σ z c' < 0 and Σ z a' = 0 to
    /// rounding on the rows themselves, with weight on at most L + 1 rows (the
    /// LP's active ones).
    #[test]
    fn an_infeasible_grasp_is_certified() {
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
        assert_farkas(&z, &a, &c, l, b);
        assert!(z.iter().filter(|v| **v > 0.0).count() <= l + 1, "{z:?}");
        // The barrier says so, and names what the circumscribed pyramids'
        // Chebyshev point names (the diagnosis of a fresh solver).
        let mut fast = crate::grasp::BarrierMinNormal::new();
        assert_eq!(
            fast.solve(&p),
            Err(super::super::barrier::BarrierFailure::Infeasible)
        );
        let fresh = MaxMarginSolver::circumscribed(8)
            .solve_lambda(&p, Some(1.0))
            .unwrap_err();
        for method in [MinNormalMethod::Auto, MinNormalMethod::Barrier] {
            let e = MinNormalSolver::new(method).solve(&p).unwrap_err();
            assert_eq!(e, fresh, "{method:?}");
        }
        assert!(matches!(fresh, GfoError::Infeasible { .. }));
    }

    /// The circumscribed pyramids contain the inscribed ones and the cones:
    /// on the infeasible tripod their LP's best margin is above the inscribed
    /// one's, and on the feasible one (1 N) their Chebyshev LP has an interior
    /// point and nothing is certified.
    #[test]
    fn the_circumscribed_pyramids_contain_the_inscribed_ones() {
        let tri = tripod(40.0, 10.0);
        let p = tri.problem();
        let mut inner = MaxMarginSolver::new(8);
        inner.build(&p).unwrap();
        assert!(matches!(inner.chebyshev_built(&p, Some(1.0)), Ok(Err(_))));
        let (outer, r) = circumscribed(&p);
        assert!(r.is_err());
        assert!(
            outer.margin() > inner.margin(),
            "{} {}",
            outer.margin(),
            inner.margin()
        );
        assert!(outer.margin() < 0.0);
        let tri1 = tripod(1.0, 10.0);
        let p1 = tri1.problem();
        let (outer1, r1) = circumscribed(&p1);
        assert!(matches!(r1, Ok(d) if d > 0.0), "{r1:?}");
        assert!(!Certificate::default().certify(&p1, &outer1));
        // The inscribed solver is never taken for a certificate's rows.
        assert!(!Certificate::default().certify(&p, &inner));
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
        // The rows that take part (rounding-level weights, if any, change
        // nothing).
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
        let (mm1, _) = circumscribed(&p1);
        let (b1, f0_norm1) = (lambda_bound(&p1, &mm1.f0), norm(&mm1.f0));
        let size1: Vec<f64> = mm1.rows.iter().map(|r| row_size(r, b1, f0_norm1)).collect();
        let (a1, c1) = (&mm1.a, &mm1.c);
        assert!(!verify(a1, c1, &size1, l, &z, b), "another problem's rows");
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
