//! Force closure and prehensility (Murray 1989 §2.2, eqs. 2.9–2.11; docs/design.md §4), for
//! spatial grasps (G: 6 × n, [`Contact`]) and planar ones (G: 3 × n,
//! [`PlanarContact`], the Styx hand of Murray 1989 App. A.1).
//!
//! FC is the product of the contact cones (eq. 2.9): `‖f_t‖ ≤ μ f_n` (PF),
//! plus `|m_n| ≤ γ f_n` (SF), `f_n ≥ 0` (P). Definitions:
//! - *prehensile* (eq. 2.11): N(G) ∩ int FC ≠ ∅;
//! - *force closure* (eq. 2.10): G(FC) = R^k (k = 6, or 3 in the plane).
//!
//! Force closure ⇔ rank G = k and the grasp is prehensile: if f° ∈ N(G) ∩ int FC
//! and G is onto, any w = G f_p is reached by f_p + α f° ∈ FC for α large; the
//! converse holds because G(int FC) = int G(FC) = R^k contains 0.
//! Both are decided exactly by one SOCP (clarabel), the **internal-force margin**
//!
//! ```text
//!     ρ = max_{f ∈ N(G), Σ f_n = 1, f_n ≥ 0}  min_i r_i(f_i),
//!     r_i = μ_i f_n − ‖f_t‖ (PF),  min(μ_i f_n − ‖f_t‖, γ_i f_n − |m_n|) (SF),  f_n (P),
//! ```
//!
//! the largest reserve (N per N of total squeeze) by which some internal force
//! lies inside every cone. Prehensile ⇔ ρ > 0; ρ is `None` when no internal force
//! pushes at all. An SF contact with γ = 0 has an empty cone interior, so it is
//! never prehensile (eq. 2.11 taken literally). Symbols: G, N(G), FC, μ, γ, ρ.

use crate::contact::{ConeRow, Contact, ContactModel};
use crate::grasp::conic::{self, Profile, Status};
use crate::grasp::gfo::GfoError;
use crate::grasp::GripMatrix;
use nalgebra::{DMatrix, DVector, Vector2};

/// Margin below which the cone interior counts as not reached.
const MARGIN_TOL: f64 = 1e-8;
/// Relative singular-value threshold for the rank.
const RANK_TOL: f64 = 1e-9;

/// The result of a force-closure analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureReport {
    /// Dimension k of the wrench space (6, or 3 for planar grasps).
    pub wrench_dim: usize,
    /// Rank of G.
    pub rank: usize,
    /// G(FC) = R^k (eq. 2.10).
    pub force_closure: bool,
    /// The internal-force margin ρ (see the module doc), `None` if no internal
    /// force has a positive total normal component.
    pub margin: Option<f64>,
    /// N(G) ∩ int FC ≠ ∅ (eq. 2.11), i.e. ρ > 0.
    pub prehensile: bool,
    /// The maximising internal force (contact-frame components, Σ f_n = 1).
    pub internal_force: Option<DVector<f64>>,
}

/// A contact of a planar grasp (the plane of the object's x and y axes).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarContact {
    /// Contact (finger) name.
    pub name: String,
    /// Contact point in object coordinates (m).
    pub point: Vector2<f64>,
    /// Inward unit normal (normalised on construction of the grasp).
    pub normal: Vector2<f64>,
    /// `P` (normal force only) or `PF` (tangential and normal); `SF` acts as `PF`
    /// in the plane (Murray 1989 §2.1).
    pub model: ContactModel,
    /// Coulomb friction coefficient.
    pub mu: f64,
}

/// A planar grasp: G (3 × n) on contact-frame components `(f_t, f_n)` (PF) or
/// `f_n` (P), with t = the normal turned by −90°.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarGrasp {
    /// The contacts.
    pub contacts: Vec<PlanarContact>,
    /// Grasp map on contact-frame components (rows f_x, f_y, τ_z).
    pub g: DMatrix<f64>,
    /// First column of each contact's block.
    pub offsets: Vec<usize>,
}

fn planar_dof(m: ContactModel) -> usize {
    if m == ContactModel::P {
        1
    } else {
        2
    }
}

impl PlanarGrasp {
    /// Builds G; errors on a zero normal or a bad μ.
    pub fn new(contacts: &[PlanarContact]) -> Result<Self, GfoError> {
        let n: usize = contacts.iter().map(|c| planar_dof(c.model)).sum();
        let mut g = DMatrix::zeros(3, n);
        let mut offsets = Vec::new();
        let mut out = Vec::new();
        let mut col = 0;
        for c in contacts {
            let len = c.normal.norm();
            if !(len > 0.0 && len.is_finite() && c.mu >= 0.0 && c.mu.is_finite()) {
                return Err(GfoError::BadInput {
                    contact: c.name.clone(),
                    reason: format!("normal {:?}, μ = {}", c.normal, c.mu),
                });
            }
            let nrm = c.normal / len;
            let t = Vector2::new(nrm.y, -nrm.x);
            let p = c.point;
            let mut put = |j: usize, d: Vector2<f64>| {
                g[(0, j)] = d.x;
                g[(1, j)] = d.y;
                g[(2, j)] = p.x * d.y - p.y * d.x;
            };
            offsets.push(col);
            if c.model == ContactModel::P {
                put(col, nrm);
            } else {
                put(col, t);
                put(col + 1, nrm);
            }
            col += planar_dof(c.model);
            out.push(PlanarContact {
                normal: nrm,
                ..c.clone()
            });
        }
        Ok(Self {
            contacts: out,
            g,
            offsets,
        })
    }

    /// The grasp map in Murray's form (Murray 1989 eq. 2.7 / A.1): forces measured in
    /// object x, y coordinates, block `[[1, 0], [0, 1], [−p_y, p_x]]` per contact
    /// (all contacts taken as PF).
    pub fn object_grasp_map(&self) -> DMatrix<f64> {
        let m = self.contacts.len();
        let mut g = DMatrix::zeros(3, 2 * m);
        for (i, c) in self.contacts.iter().enumerate() {
            g[(0, 2 * i)] = 1.0;
            g[(1, 2 * i + 1)] = 1.0;
            g[(2, 2 * i)] = -c.point.y;
            g[(2, 2 * i + 1)] = c.point.x;
        }
        g
    }

    /// Contact `i`'s force components as an object-frame (x, y) force.
    pub fn force_xy(&self, i: usize, f: &[f64]) -> Vector2<f64> {
        let c = &self.contacts[i];
        let t = Vector2::new(c.normal.y, -c.normal.x);
        let off = self.offsets[i];
        if c.model == ContactModel::P {
            c.normal * f[off]
        } else {
            t * f[off] + c.normal * f[off + 1]
        }
    }
}

/// One contact's cone in the closure SOCP.
#[derive(Debug, Clone, Copy)]
enum Cone {
    /// f_n ≥ 0 at column `n`.
    Normal { n: usize },
    /// |f_t| ≤ μ f_n with one tangential column (planar).
    Friction1 { t: usize, n: usize, mu: f64 },
    /// The cone of a PF or SF contact whose components start at column `off`:
    /// ‖(f_x, f_y)‖ ≤ μ f_n, and |m_n| ≤ γ f_n for SF ([`ContactModel`]'s rows).
    Spatial {
        off: usize,
        model: ContactModel,
        mu: f64,
        gamma: f64,
    },
}

/// Force closure and prehensility of a spatial grasp.
pub fn force_closure(contacts: &[Contact]) -> Result<ClosureReport, GfoError> {
    for c in contacts {
        if !(c.mu >= 0.0 && c.mu.is_finite() && c.mu_torsion >= 0.0 && c.mu_torsion.is_finite()) {
            return Err(GfoError::BadInput {
                contact: c.name.clone(),
                reason: format!("μ = {}, γ = {}", c.mu, c.mu_torsion),
            });
        }
    }
    let gm = GripMatrix::new(contacts);
    let cones: Vec<Cone> = contacts
        .iter()
        .zip(&gm.offsets)
        .map(|(c, &off)| match c.model {
            ContactModel::P => Cone::Normal { n: off },
            model => Cone::Spatial {
                off,
                model,
                mu: c.mu,
                gamma: c.mu_torsion,
            },
        })
        .collect();
    analyse(&gm.g, &cones)
}

/// Force closure and prehensility of a planar grasp (k = 3).
pub fn force_closure_planar(grasp: &PlanarGrasp) -> Result<ClosureReport, GfoError> {
    let cones: Vec<Cone> = grasp
        .contacts
        .iter()
        .zip(&grasp.offsets)
        .map(|(c, &off)| {
            if c.model == ContactModel::P {
                Cone::Normal { n: off }
            } else {
                Cone::Friction1 {
                    t: off,
                    n: off + 1,
                    mu: c.mu,
                }
            }
        })
        .collect();
    analyse(&grasp.g, &cones)
}

/// Rank of G and an orthonormal basis of its column space (k × r).
fn rank_and_range(g: &DMatrix<f64>) -> (usize, DMatrix<f64>) {
    let k = g.nrows();
    if g.ncols() == 0 {
        return (0, DMatrix::zeros(k, 0));
    }
    let svd = nalgebra::SVD::new(g.clone(), true, false);
    // `compute_u = true` above, so U is present.
    let u = svd.u.expect("U computed");
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > RANK_TOL * smax.max(1e-300))
        .collect();
    let ur = DMatrix::from_fn(k, keep.len(), |i, j| u[(i, keep[j])]);
    (keep.len(), ur)
}

fn analyse(g: &DMatrix<f64>, cones: &[Cone]) -> Result<ClosureReport, GfoError> {
    let k = g.nrows();
    let n = g.ncols();
    let (rank, ur) = rank_and_range(g);
    let eq = ur.transpose() * g; // rank × n, rows independent
                                 // Variables x = (f, s); minimise −s.
    let nv = n + 1;
    let sv = n;
    // Rows as (coefficients, b, cone).
    let mut zero: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    for i in 0..rank {
        zero.push(((0..n).map(|j| (j, eq[(i, j)])).collect(), 0.0));
    }
    let normals: Vec<usize> = cones
        .iter()
        .map(|c| match *c {
            Cone::Normal { n } | Cone::Friction1 { n, .. } => n,
            Cone::Spatial { off, model, .. } => off + model.normal_index(),
        })
        .collect();
    zero.push((normals.iter().map(|&j| (j, 1.0)).collect(), 1.0));
    // Nonnegative rows: expression e(x) ≥ 0 written as A = −e, b = 0.
    let mut nonneg: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut socs: Vec<[Vec<(usize, f64)>; 3]> = Vec::new();
    for c in cones {
        match *c {
            Cone::Normal { n } => {
                nonneg.push(vec![(n, 1.0), (sv, -1.0)]);
            }
            Cone::Friction1 { t, n, mu } => {
                nonneg.push(vec![(n, 1.0)]);
                nonneg.push(vec![(n, mu), (t, -1.0), (sv, -1.0)]);
                nonneg.push(vec![(n, mu), (t, 1.0), (sv, -1.0)]);
            }
            Cone::Spatial {
                off,
                model,
                mu,
                gamma,
            } => {
                // Row r · f_i on the contact's columns, minus the margin s when `less`.
                let at = |r: &ConeRow, less: bool| {
                    let mut e: Vec<(usize, f64)> =
                        r.entries().iter().map(|&(j, v)| (off + j, v)).collect();
                    if less {
                        e.push((sv, -1.0));
                    }
                    e
                };
                nonneg.push(vec![(off + model.normal_index(), 1.0)]);
                for r in model.torsion_rows(gamma).iter().flatten() {
                    nonneg.push(at(r, true));
                }
                if let Some([r0, r1, r2]) = model.friction_cone_rows(mu) {
                    socs.push([at(&r0, true), at(&r1, false), at(&r2, false)]);
                }
            }
        }
    }
    // Triplets: zero cone A x = b; others A = −e, b = 0.
    let mut trip: Vec<(usize, usize, f64)> = Vec::new();
    let mut b = Vec::new();
    let mut row = 0;
    for (coef, bi) in &zero {
        for &(j, v) in coef {
            trip.push((row, j, v));
        }
        b.push(*bi);
        row += 1;
    }
    for coef in &nonneg {
        for &(j, v) in coef {
            trip.push((row, j, -v));
        }
        b.push(0.0);
        row += 1;
    }
    for soc in &socs {
        for e in soc {
            for &(j, v) in e {
                trip.push((row, j, -v));
            }
            b.push(0.0);
            row += 1;
        }
    }
    let a = conic::from_triplets(row, nv, &trip);
    let mut q = vec![0.0; nv];
    q[sv] = -1.0;
    let mut cone_list = vec![conic::zero(zero.len())];
    if !nonneg.is_empty() {
        cone_list.push(conic::nonneg(nonneg.len()));
    }
    cone_list.extend(socs.iter().map(|_| conic::soc(3)));
    let sol = conic::Program::linear(&q, &a, &b, &cone_list)
        .solve(Profile::NoPresolve)
        .map_err(|status| GfoError::Solver { status })?;
    let (margin, internal_force) = match sol.status {
        Status::Solved => (
            Some(sol.x[sv]),
            Some(DVector::from_column_slice(&sol.x[..n])),
        ),
        Status::Infeasible => (None, None),
        other => return Err(other.gfo_error()),
    };
    let prehensile = margin.is_some_and(|r| r > MARGIN_TOL);
    Ok(ClosureReport {
        wrench_dim: k,
        rank,
        force_closure: rank == k && prehensile,
        margin,
        prehensile,
        internal_force,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// The Styx grasp of Murray 1989 App. A.1 (Fig. A.2): two PF fingers at
    /// ±r (cos φ, sin φ) on a box turned by φ, pushing along the line between them.
    fn styx(r: f64, phi: f64, mu: f64) -> PlanarGrasp {
        let u = Vector2::new(phi.cos(), phi.sin());
        PlanarGrasp::new(&[
            PlanarContact {
                name: "finger1".into(),
                point: u * r,
                normal: -u,
                model: ContactModel::PF,
                mu,
            },
            PlanarContact {
                name: "finger2".into(),
                point: -u * r,
                normal: u,
                model: ContactModel::PF,
                mu,
            },
        ])
        .unwrap()
    }

    /// Orthonormal basis of ker M.
    fn kernel(m: &DMatrix<f64>) -> DMatrix<f64> {
        let eig = nalgebra::SymmetricEigen::new(m.transpose() * m);
        let cols: Vec<usize> = (0..m.ncols())
            .filter(|&i| eig.eigenvalues[i].abs() < 1e-12)
            .collect();
        DMatrix::from_fn(m.ncols(), cols.len(), |i, j| eig.eigenvectors[(i, cols[j])])
    }

    /// Murray 1989 eq. (A.1): G = [G₁ G₂], G₁ = [1 0; 0 1; −r sin φ  r cos φ],
    /// G₂ = [1 0; 0 1; r sin φ  −r cos φ]; eq. (A.2): N(G) is spanned by
    /// [cos φ, sin φ, −cos φ, −sin φ]ᵀ. Tolerance 1e-12 (exact arithmetic up to
    /// rounding). r = 40 mm, several φ.
    #[test]
    fn styx_grasp_map_and_null_space() {
        let r = 0.04;
        for phi in [0.0, 0.3, -0.7, 1.2] {
            let (s, c) = (f64::sin(phi), f64::cos(phi));
            let g = styx(r, phi, 0.5).object_grasp_map();
            #[rustfmt::skip]
            let expected = DMatrix::from_row_slice(3, 4, &[
                1.0, 0.0, 1.0, 0.0,
                0.0, 1.0, 0.0, 1.0,
                -r * s, r * c, r * s, -r * c,
            ]);
            assert!((&g - &expected).norm() < 1e-12, "φ = {phi}");
            let k = kernel(&g);
            assert_eq!(k.ncols(), 1);
            let v = DVector::from_vec(vec![c, s, -c, -s]) / 2f64.sqrt();
            let dotv = (k.column(0).transpose() * &v)[(0, 0)];
            assert!((dotv.abs() - 1.0).abs() < 1e-12, "φ = {phi}: {k}");
        }
    }

    /// Murray 1989 §2.2: the Styx grasp is force closure and prehensile for μ > 0.
    /// The best internal force is the pure squeeze along the line of the
    /// fingertips, f_n = ½ each (Σ f_n = 1), f_t = 0, so ρ = μ/2; in object
    /// coordinates it is −½ [cos φ, sin φ, −cos φ, −sin φ] (eq. A.2, pushing
    /// inwards). Tolerance 1e-6 (interior-point accuracy).
    #[test]
    fn styx_grasp_is_force_closure_and_prehensile() {
        let (r, phi, mu) = (0.04, 0.3, 0.6);
        let grasp = styx(r, phi, mu);
        let rep = force_closure_planar(&grasp).unwrap();
        assert_eq!((rep.wrench_dim, rep.rank), (3, 3));
        assert!(rep.force_closure && rep.prehensile);
        let rho = rep.margin.unwrap();
        assert!((rho - mu / 2.0).abs() < 1e-6, "ρ = {rho}");
        let f = rep.internal_force.unwrap();
        let (f1, f2) = (
            grasp.force_xy(0, f.as_slice()),
            grasp.force_xy(1, f.as_slice()),
        );
        let u = Vector2::new(phi.cos(), phi.sin());
        assert!((f1 + u * 0.5).norm() < 1e-6 && (f2 - u * 0.5).norm() < 1e-6);
        // Without friction the same two fingers are prehensile (they can squeeze)
        // but not force closure: both normals lie on one line through the
        // centre, so rank G = 1 < 3.
        let frictionless = PlanarGrasp::new(
            &grasp
                .contacts
                .iter()
                .map(|c| PlanarContact {
                    model: ContactModel::P,
                    ..c.clone()
                })
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let rep = force_closure_planar(&frictionless).unwrap();
        assert_eq!(rep.rank, 1);
        assert!(!rep.force_closure && rep.prehensile);
        assert!((rep.margin.unwrap() - 0.5).abs() < 1e-6);
    }

    /// Nguyen's two-finger condition: if the line between the contacts leaves a
    /// friction cone the grasp is not prehensile. Normals tilted by 40° with
    /// μ = 0.5 (cone half-angle 26.6°): no squeeze fits; ρ < 0.
    #[test]
    fn tilted_styx_fingers_outside_the_cone_are_not_prehensile() {
        let tilt = 40f64.to_radians();
        let n1 = Vector2::new(-tilt.cos(), tilt.sin());
        let grasp = PlanarGrasp::new(&[
            PlanarContact {
                name: "finger1".into(),
                point: Vector2::new(0.04, 0.0),
                normal: n1,
                model: ContactModel::PF,
                mu: 0.5,
            },
            PlanarContact {
                name: "finger2".into(),
                point: Vector2::new(-0.04, 0.0),
                normal: -n1,
                model: ContactModel::PF,
                mu: 0.5,
            },
        ])
        .unwrap();
        let rep = force_closure_planar(&grasp).unwrap();
        assert_eq!(rep.rank, 3);
        assert!(!rep.prehensile && !rep.force_closure);
        // The only internal force is the squeeze along the x axis, with
        // f_t/f_n = tan 40° per finger; with Σ f_n = 1 the reserve is
        // ½ (μ − tan 40°) = −0.16955 < 0.
        let expected = 0.5 * (0.5 - tilt.tan());
        assert!((rep.margin.unwrap() - expected).abs() < 1e-6, "{rep:?}");
    }

    /// A frictionless two-point grasp is not force closure (Murray 1989 §2.1: each P
    /// contact removes one freedom; rank G = 1 < 6), though it can squeeze.
    #[test]
    fn frictionless_two_point_grasp_is_not_force_closure() {
        let c = crate::grasp::testutil::frictionless_pair();
        let rep = force_closure(&c).unwrap();
        assert_eq!((rep.wrench_dim, rep.rank), (6, 1));
        assert!(!rep.force_closure);
        assert!(rep.prehensile);
        assert!((rep.margin.unwrap() - 0.5).abs() < 1e-6);
    }

    /// Spatial cases: two PF fingers leave the rotation about their axis free
    /// (rank 5, not force closure); two soft fingers (γ > 0) close it (rank 6,
    /// force closure); three PF fingers 120° apart are force closure.
    #[test]
    fn spatial_two_and_three_finger_grasps() {
        let pf = |model| {
            let mut a = Contact::new("a", Vector3::x() * 0.03, -Vector3::x(), model, 0.5);
            let mut b = Contact::new("b", -Vector3::x() * 0.03, Vector3::x(), model, 0.5);
            a.mu_torsion = 0.005;
            b.mu_torsion = 0.005;
            [a, b]
        };
        let rep = force_closure(&pf(ContactModel::PF)).unwrap();
        assert_eq!(rep.rank, 5);
        assert!(!rep.force_closure && rep.prehensile);
        let rep = force_closure(&pf(ContactModel::SF)).unwrap();
        assert_eq!(rep.rank, 6);
        assert!(rep.force_closure && rep.prehensile);
        // ρ = min(μ/2, γ/2): the torsion reserve 0.0025 binds.
        assert!((rep.margin.unwrap() - 0.0025).abs() < 1e-6, "{rep:?}");
        let tripod: Vec<Contact> = (0..3)
            .map(|i| {
                let a = i as f64 * 2.0 * std::f64::consts::PI / 3.0;
                let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.03;
                Contact::new(format!("f{i}"), p, -p, ContactModel::PF, 0.5)
            })
            .collect();
        let rep = force_closure(&tripod).unwrap();
        assert!(rep.force_closure && rep.rank == 6);
        // Radial squeeze, f_n = ⅓ each, no tangential force: ρ = μ/3.
        assert!((rep.margin.unwrap() - 0.5 / 3.0).abs() < 1e-6, "{rep:?}");
        assert!(matches!(
            force_closure(&[Contact::new(
                "x",
                Vector3::x(),
                -Vector3::x(),
                ContactModel::PF,
                -1.0
            )]),
            Err(GfoError::BadInput { .. })
        ));
    }
}
