//! Force closure and prehensility (seed 001 §2.2, eqs. 2.9–2.11; DESIGN §4), for
//! spatial grasps (G: 6 × n, [`Contact`]) and planar ones (G: 3 × n,
//! [`PlanarContact`], the Styx hand of seed 001 App. A.1).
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

use crate::contact::{Contact, ContactModel};
use crate::grasp::gfo::GfoError;
use crate::grasp::GripMatrix;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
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
    /// in the plane (seed 001 §2.1).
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
            if !(len > 0.0 && len.is_finite()) || !(c.mu >= 0.0 && c.mu.is_finite()) {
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

    /// The grasp map in Murray's form (seed 001 eq. 2.7 / A.1): forces measured in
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
    /// ‖(f_x, f_y)‖ ≤ μ f_n, optionally with |m_n| ≤ γ f_n at column `m`.
    Friction2 {
        x: usize,
        n: usize,
        mu: f64,
        torsion: Option<(usize, f64)>,
    },
}

/// Force closure and prehensility of a spatial grasp.
pub fn force_closure(contacts: &[Contact]) -> Result<ClosureReport, GfoError> {
    for c in contacts {
        if !(c.mu >= 0.0 && c.mu.is_finite()) || !(c.mu_torsion >= 0.0 && c.mu_torsion.is_finite())
        {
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
            ContactModel::PF => Cone::Friction2 {
                x: off,
                n: off + 2,
                mu: c.mu,
                torsion: None,
            },
            ContactModel::SF => Cone::Friction2 {
                x: off,
                n: off + 2,
                mu: c.mu,
                torsion: Some((off + 3, c.mu_torsion)),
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
            Cone::Normal { n } | Cone::Friction1 { n, .. } | Cone::Friction2 { n, .. } => n,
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
            Cone::Friction2 {
                x,
                n,
                mu,
                torsion,
            } => {
                nonneg.push(vec![(n, 1.0)]);
                if let Some((m, gamma)) = torsion {
                    nonneg.push(vec![(n, gamma), (m, -1.0), (sv, -1.0)]);
                    nonneg.push(vec![(n, gamma), (m, 1.0), (sv, -1.0)]);
                }
                socs.push([vec![(n, mu), (sv, -1.0)], vec![(x, 1.0)], vec![(x + 1, 1.0)]]);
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
    let m = row;
    trip.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0usize; nv + 1];
    for &(_, c, _) in &trip {
        colptr[c + 1] += 1;
    }
    for j in 0..nv {
        colptr[j + 1] += colptr[j];
    }
    let rowval: Vec<usize> = trip.iter().map(|t| t.0).collect();
    let nzval: Vec<f64> = trip.iter().map(|t| t.2).collect();
    let a = CscMatrix::new(m, nv, colptr, rowval, nzval);
    let mut q = vec![0.0; nv];
    q[sv] = -1.0;
    let pm = CscMatrix::zeros((nv, nv));
    let mut cone_list = vec![SupportedConeT::ZeroConeT(zero.len())];
    if !nonneg.is_empty() {
        cone_list.push(SupportedConeT::NonnegativeConeT(nonneg.len()));
    }
    cone_list.extend(socs.iter().map(|_| SupportedConeT::SecondOrderConeT(3)));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .map_err(|e| GfoError::Solver {
            status: format!("{e:?}"),
        })?;
    let mut solver =
        DefaultSolver::new(&pm, &q, &a, &b, &cone_list, settings).map_err(|e| {
            GfoError::Solver {
                status: format!("clarabel setup: {e:?}"),
            }
        })?;
    solver.solve();
    let (margin, internal_force) = match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            (Some(x[sv]), Some(DVector::from_column_slice(&x[..n])))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => (None, None),
        other => {
            return Err(GfoError::Solver {
                status: format!("clarabel: {other:?}"),
            })
        }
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
