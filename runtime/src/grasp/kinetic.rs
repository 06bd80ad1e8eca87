//! `min_normal` with sliding contacts (kinetic friction, the Karlsruhe paper §3.4 and
//! §4.2, Murray 1989 eq. 2.9's cone): a sliding contact's force lies on the boundary
//! of its friction cone opposite the slide, f = f_n (n − μ ŝ) (no torsional moment
//! for SF), so it has one unknown, f_n ≥ 0 (and its bounds); the other contacts keep
//! their exact cones. The problem is solved in the reduced unknowns y, f = S y, as a
//! clarabel SOCP: minimise Σ f_n subject to G S y = −w (its row space), the rows of
//! `H f ≥ g` mapped through S, and the cones of the sticking contacts; the solution
//! is then projected onto G S y = −w exactly.

use crate::contact::ContactModel;
use crate::grasp::conic::{self, Profile, Status};
use crate::grasp::gfo::{
    build_rows, validate, GfoError, GfoMethod, GfoProblem, GfoSolution, Pyramids, Row, SolveStatus,
};
use nalgebra::{DMatrix, DVector};

/// Whether any contact of `p` slides (its force is kinetic friction).
pub fn has_sliding(p: &GfoProblem<'_>) -> bool {
    p.contacts.iter().any(|c| c.sliding.is_some())
}

/// The map f = S y from the reduced unknowns and, for each unknown, whether it is
/// a normal component (the objective's weights).
fn reduction(p: &GfoProblem<'_>) -> (DMatrix<f64>, Vec<bool>) {
    let n = p.grip.ncols();
    let mut cols: Vec<DVector<f64>> = Vec::new();
    let mut normal = Vec::new();
    for (i, c) in p.contacts.iter().enumerate() {
        let off = p.grip.offsets[i];
        match c.sliding {
            Some(s) => {
                let mut col = DVector::zeros(n);
                match c.model {
                    ContactModel::P => col[off] = 1.0,
                    ContactModel::PF | ContactModel::SF => {
                        col[off] = -c.mu * s.x;
                        col[off + 1] = -c.mu * s.y;
                        col[off + 2] = 1.0;
                    }
                }
                cols.push(col);
                normal.push(true);
            }
            None => {
                for k in 0..c.model.dof() {
                    let mut col = DVector::zeros(n);
                    col[off + k] = 1.0;
                    cols.push(col);
                    normal.push(k == c.model.normal_index());
                }
            }
        }
    }
    (DMatrix::from_columns(&cols), normal)
}

/// Least total normal force with the sliding contacts' forces on their cones'
/// boundaries (module doc). Errors as the other solvers do; an infeasible problem
/// names the sliding contacts.
pub fn min_normal_kinetic(p: &GfoProblem<'_>) -> Result<GfoSolution, GfoError> {
    validate(p)?;
    let (s, is_normal) = reduction(p);
    let ny = s.ncols();
    let gr = &p.grip.g * &s;
    let w = DVector::from_column_slice(p.wrench.to_vector().as_slice());
    let svd = gr.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&k| svd.singular_values[k] > 1e-10 * smax.max(1e-300))
        .collect();
    let u = svd.u.as_ref().expect("U computed");
    let ur = DMatrix::from_fn(gr.nrows(), keep.len(), |i, k| u[(i, keep[k])]);
    let eq = ur.transpose() * &gr;
    let weq = ur.transpose() * &w;
    // Rows of H f ≥ g through S, per contact block; f_n ≥ 0 for each sliding contact.
    let mut rows: Vec<Row> = Vec::new();
    build_rows(p, Pyramids::None, &mut rows);
    let mut lin: Vec<(DVector<f64>, f64)> = Vec::with_capacity(rows.len() + p.contacts.len());
    for r in &rows {
        let off = p.grip.offsets[r.contact];
        let dof = p.contacts[r.contact].model.dof();
        let mut a = DVector::zeros(ny);
        for j in 0..ny {
            a[j] = (0..dof).map(|k| r.h[k] * s[(off + k, j)]).sum();
        }
        lin.push((a, r.g));
    }
    let mut col = 0;
    // Per sticking friction contact, its three cone rows as (column, coefficient).
    let mut cone_cols: Vec<[[(usize, f64); 2]; 3]> = Vec::new();
    for c in p.contacts {
        if c.sliding.is_some() {
            let mut a = DVector::zeros(ny);
            a[col] = 1.0;
            lin.push((a, 0.0));
            col += 1;
            continue;
        }
        if let Some(cone) = c.model.friction_cone_rows(c.mu) {
            let mut rows3 = [[(0, 0.0); 2]; 3];
            for (t, row) in cone.iter().enumerate() {
                for (e, &(k, v)) in row.entries().iter().enumerate().take(2) {
                    rows3[t][e] = (col + k, v);
                }
            }
            cone_cols.push(rows3);
        }
        col += c.model.dof();
    }
    let r = eq.nrows();
    let m = r + lin.len() + 3 * cone_cols.len();
    let mut a = DMatrix::zeros(m, ny);
    let mut b = vec![0.0; m];
    for i in 0..r {
        a.row_mut(i).copy_from(&eq.row(i));
        b[i] = -weq[i];
    }
    for (k, (h, g)) in lin.iter().enumerate() {
        a.row_mut(r + k).copy_from(&(-h.transpose()));
        b[r + k] = -g;
    }
    for (q, rows3) in cone_cols.iter().enumerate() {
        for (t, row) in rows3.iter().enumerate() {
            for &(j, v) in row {
                a[(r + lin.len() + 3 * q + t, j)] -= v;
            }
        }
    }
    let q: Vec<f64> = is_normal.iter().map(|&b| f64::from(u8::from(b))).collect();
    let csc = conic::dense(m, ny, |i, j| a[(i, j)]);
    let mut cones = Vec::new();
    if r > 0 {
        cones.push(conic::zero(r));
    }
    if !lin.is_empty() {
        cones.push(conic::nonneg(lin.len()));
    }
    for _ in &cone_cols {
        cones.push(conic::soc(3));
    }
    let sol = conic::Program::linear(&q, &csc, &b, &cones)
        .solve(Profile::Default)
        .map_err(|status| GfoError::Solver { status })?;
    match sol.status {
        Status::Solved => {
            // Exact equilibrium: y − (GS)⁺ (GS y + w), within the reduced space.
            let y = DVector::from_column_slice(&sol.x);
            let res = &gr * &y + &w;
            let dy = svd
                .solve(&res, 1e-10 * smax)
                .map_err(|e| GfoError::Solver {
                    status: format!("projection: {e}"),
                })?;
            let f = &s * (y - dy);
            let obj = p.normal_sum(f.as_slice());
            Ok(GfoSolution::from_force(
                p,
                f,
                obj,
                GfoMethod::MinNormalClarabel,
                SolveStatus::Optimal,
            ))
        }
        Status::Infeasible => {
            let who: Vec<&str> = p
                .contacts
                .iter()
                .filter(|c| c.sliding.is_some())
                .map(|c| c.name.as_str())
                .collect();
            Err(GfoError::Solver {
                status: format!(
                    "infeasible: with the kinetic friction of sliding `{}` fixed on its cone's boundary, no forces of the other contacts within their cones, bounds and torque limits balance the load",
                    who.join("`, `")
                ),
            })
        }
        other => Err(other.gfo_error()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::grasp::gfo::ContactLimits;
    use crate::grasp::testutil::{opposed_pair, tripod};
    use crate::grasp::{GripMatrix, MinNormalMethod, MinNormalSolver};
    use crate::math::Wrench;
    use nalgebra::{Vector2, Vector3};

    /// ŝ of contact `c` for an object sliding along `dir` (object axes) under it.
    fn s_hat(c: &crate::contact::Contact, dir: Vector3<f64>) -> Vector2<f64> {
        let t = c.frame.rotation.inverse() * dir;
        Vector2::new(t.x, t.y).normalize()
    }

    /// Two opposed PF fingers (μ = 0.5, ±30 mm on x) hold a 1 N weight while the
    /// object slides down under `a` (ŝ = −z; the finger slides up over it): a's
    /// kinetic friction f_t = −μ f_n ŝ holds μ f_a up, b's cone the rest, and the
    /// least total normal force is f_a = f_b = W / (2μ) = 1 N, both tangential
    /// forces W/2 up. Closed form, tolerance 1e-7 N (clarabel, then exact
    /// equilibrium).
    #[test]
    fn sliding_force_is_on_the_cone_boundary_opposite_the_slide() {
        let mut cs = opposed_pair(ContactModel::PF, 0.5, ["a", "b"]);
        cs[0].sliding = Some(s_hat(&cs[0], -Vector3::z()));
        let grip = GripMatrix::new(&cs);
        let limits = vec![ContactLimits::default(); 2];
        let w = Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
        let p = GfoProblem {
            contacts: &cs,
            grip: &grip,
            limits: &limits,
            wrench: w,
        };
        let sol = min_normal_kinetic(&p).unwrap();
        let f = &sol.f;
        // Contact a: (f_x, f_y) = −μ f_n ŝ exactly, on the cone's boundary.
        let s = cs[0].sliding.unwrap();
        assert!((f[0] + 0.5 * f[2] * s.x).abs() <= 1e-12);
        assert!((f[1] + 0.5 * f[2] * s.y).abs() <= 1e-12);
        assert!((f[2] - 1.0).abs() <= 1e-7, "{f}");
        assert!((f[5] - 1.0).abs() <= 1e-7, "{f}");
        // Its force on the object, object axes: 0.5 N up, against the slide (−z).
        let fa = cs[0].force_vector(&f.as_slice()[0..3]);
        assert!((fa.z - 0.5).abs() <= 1e-7, "{fa}");
        let fb = cs[1].force_vector(&f.as_slice()[3..6]);
        assert!((fb.z - 0.5).abs() <= 1e-7, "{fb}");
        assert!(cs[1].friction_margin(&f.as_slice()[3..6]) >= -1e-9);
        let r = grip.residual(f, &w);
        assert!(r.force.norm() <= 1e-12 && r.moment.norm() <= 1e-12, "{r:?}");
    }

    /// The same grasp with the object sliding up under `a` (ŝ = +z): a's friction
    /// pulls the weight down, and b's cone cannot hold W + μ f_a with μ f_b = μ f_a:
    /// no forces exist, and the solver says so rather than letting `a` stick.
    #[test]
    fn sliding_against_the_load_is_infeasible() {
        let mut cs = opposed_pair(ContactModel::PF, 0.5, ["a", "b"]);
        cs[0].sliding = Some(s_hat(&cs[0], Vector3::z()));
        let grip = GripMatrix::new(&cs);
        let limits = vec![ContactLimits::default(); 2];
        let w = Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
        let p = GfoProblem {
            contacts: &cs,
            grip: &grip,
            limits: &limits,
            wrench: w,
        };
        let e = min_normal_kinetic(&p).unwrap_err();
        assert!(format!("{e:?}").contains("`a`"), "{e:?}");
    }

    /// Without sliding contacts the reduced problem is min_normal's own: the same
    /// least total normal force on the tripod under a load (tolerance 1e-6 N).
    #[test]
    fn without_sliding_it_is_min_normal() {
        let cs = tripod();
        let grip = GripMatrix::new(&cs);
        let limits = vec![ContactLimits::default(); 3];
        let w = Wrench::new(Vector3::new(0.1, 0.0, -1.0), Vector3::new(0.0, 0.0, 0.004));
        let p = GfoProblem {
            contacts: &cs,
            grip: &grip,
            limits: &limits,
            wrench: w,
        };
        let a = min_normal_kinetic(&p).unwrap();
        let b = MinNormalSolver::new(MinNormalMethod::Clarabel)
            .solve(&p)
            .unwrap();
        assert!(
            (a.objective - b.objective).abs() <= 1e-6,
            "{} vs {}",
            a.objective,
            b.objective
        );
    }
}
