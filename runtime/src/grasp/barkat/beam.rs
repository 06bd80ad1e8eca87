//! Finger compliance of Barkat & Lallemand 1994, Appendix and §4.2.2: each
//! finger, joints locked, is an angled elastic beam (Fig. 11) whose tip deflects by
//! `C F` under the tip load `F`; `C = B C_local Bᵀ` (eq. 27) with B the rotation from
//! the finger's local base to the gripper frame R.
//!
//! Symbols kept from the paper: `l` (clamped segment), `h` (tip segment), `a`, `b`
//! (rectangular section, `S = ab`, `I = ab³/12`, `I₀ = β a b³`), `E`, `G`, `β`, and the
//! compliance coefficients `c_jk`.

use nalgebra::{Matrix3, Vector3};

/// An angled elastic finger beam (Barkat & Lallemand 1994, Fig. 11): a segment of length `l` clamped
/// at the finger's (locked) joint end and running along `l_dir`, then a segment of
/// length `h` along `h_dir` (perpendicular to `l_dir`) ending at the fingertip.
///
/// Local base (paper's R_i): `e₁ = l_dir`, `e₃ = h_dir`, `e₂ = e₃ × e₁`; the load
/// components `F₁, F₂, F₃` are along these axes. All quantities SI (m, N/m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerBeam {
    /// Length of the clamped segment `l` (m).
    pub l: f64,
    /// Length of the tip segment `h` (m).
    pub h: f64,
    /// Section width `a` (m).
    pub a: f64,
    /// Section depth `b` (m); `I = a b³ / 12`.
    pub b: f64,
    /// Young's modulus `E` (Pa).
    pub young: f64,
    /// Shear modulus `G` (Pa).
    pub shear: f64,
    /// Torsion coefficient `β` of `I₀ = β a b³` (depends on a/b; 0.1406 for a square).
    pub beta: f64,
    /// Direction of the clamped segment, clamp → corner, in the gripper frame.
    pub l_dir: Vector3<f64>,
    /// Direction of the tip segment, corner → fingertip, in the gripper frame.
    pub h_dir: Vector3<f64>,
}

impl FingerBeam {
    /// Section area `S = ab`.
    pub fn area(&self) -> f64 {
        self.a * self.b
    }

    /// Quadratic moment `I = ab³/12` (the paper uses one I for both bending planes).
    pub fn inertia(&self) -> f64 {
        self.a * self.b.powi(3) / 12.0
    }

    /// Polar (torsion) moment `I₀ = β a b³`.
    pub fn polar(&self) -> f64 {
        self.beta * self.a * self.b.powi(3)
    }

    /// The local base `B = [e₁ e₂ e₃]` (columns in gripper coordinates), or `None`
    /// when the two directions are not (nearly) orthogonal non-zero vectors.
    pub fn base(&self) -> Option<Matrix3<f64>> {
        let e1 = self.l_dir.try_normalize(1e-12)?;
        let e3 = self.h_dir.try_normalize(1e-12)?;
        if e1.dot(&e3).abs() > 1e-6 {
            return None;
        }
        let e2 = e3.cross(&e1);
        Some(Matrix3::from_columns(&[e1, e2, e3]))
    }

    /// The compliance matrix in the local base (Barkat & Lallemand 1994, Appendix):
    ///
    /// ```text
    /// c11 = l/ES + h²(h/3 + l)/EI + h/GS
    /// c22 = (h³ + l³)/3EI + h² l/GI₀ + (h + l)/GS
    /// c33 = h/ES + l³/3EI + l/GS
    /// c13 = c31 = −h l²/2EI,   c12 = c21 = c23 = c32 = 0
    /// ```
    ///
    /// The scan prints `c13 = +h l²/2EI`: its axis 3 runs from the fingertip towards
    /// the corner. With `e₃` pointing corner → tip (as here) the coupling is negative;
    /// the test `local_compliance_is_the_hessian_of_the_beam_energy` derives it.
    pub fn local_compliance(&self) -> Matrix3<f64> {
        let (l, h) = (self.l, self.h);
        let es = self.young * self.area();
        let ei = self.young * self.inertia();
        let gs = self.shear * self.area();
        let gi0 = self.shear * self.polar();
        let c11 = l / es + h * h * (h / 3.0 + l) / ei + h / gs;
        let c22 = (h.powi(3) + l.powi(3)) / (3.0 * ei) + h * h * l / gi0 + (h + l) / gs;
        let c33 = h / es + l.powi(3) / (3.0 * ei) + l / gs;
        let c13 = -h * l * l / (2.0 * ei);
        Matrix3::new(c11, 0.0, c13, 0.0, c22, 0.0, c13, 0.0, c33)
    }

    /// The compliance in gripper coordinates, `C = B C_local Bᵀ` (eq. 27), or `None`
    /// when the directions do not form a base.
    pub fn compliance(&self) -> Option<Matrix3<f64>> {
        let b = self.base()?;
        Some(b * self.local_compliance() * b.transpose())
    }

    /// True when every length and modulus is finite and positive.
    pub fn is_valid(&self) -> bool {
        [
            self.l, self.h, self.a, self.b, self.young, self.shear, self.beta,
        ]
        .iter()
        .all(|v| v.is_finite() && *v > 0.0)
            && self.base().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> FingerBeam {
        FingerBeam {
            l: 0.04,
            h: 0.025,
            a: 0.004,
            b: 0.006,
            young: 7.0e10,
            shear: 2.6e10,
            beta: 0.2,
            l_dir: Vector3::x(),
            h_dir: Vector3::z(),
        }
    }

    /// Complementary strain energy of the L-beam under tip load `f` (local
    /// components), integrated numerically section by section: axial, shear
    /// (coefficient 1, as the paper), bending about both section axes, torsion.
    fn energy(beam: &FingerBeam, f: &Vector3<f64>) -> f64 {
        let es = beam.young * beam.area();
        let ei = beam.young * beam.inertia();
        let gs = beam.shear * beam.area();
        let gi0 = beam.shear * beam.polar();
        let tip = Vector3::new(beam.l, 0.0, beam.h);
        let steps = 2000;
        let mut u = 0.0;
        // Segment l along e1 (axial e1, torsion about e1), then segment h along e3.
        for (len, axis, start) in [
            (beam.l, 0usize, Vector3::zeros()),
            (beam.h, 2usize, Vector3::new(beam.l, 0.0, 0.0)),
        ] {
            let ds = len / steps as f64;
            for k in 0..steps {
                let s = (k as f64 + 0.5) * ds;
                let mut x = start;
                x[axis] += s;
                let m = (tip - x).cross(f);
                let mut density = 0.0;
                for j in 0..3 {
                    if j == axis {
                        density += f[j] * f[j] / (2.0 * es) + m[j] * m[j] / (2.0 * gi0);
                    } else {
                        density += f[j] * f[j] / (2.0 * gs) + m[j] * m[j] / (2.0 * ei);
                    }
                }
                u += density * ds;
            }
        }
        u
    }

    #[test]
    fn local_compliance_is_the_hessian_of_the_beam_energy() {
        // Castigliano: C_jk = ∂²U/∂F_j∂F_k, by central differences of the energy.
        let beam = sample();
        let c = beam.local_compliance();
        let df = 1.0;
        for j in 0..3 {
            for k in 0..3 {
                let e = |sj: f64, sk: f64| {
                    let mut f = Vector3::zeros();
                    f[j] += sj * df;
                    f[k] += sk * df;
                    energy(&beam, &f)
                };
                let fd =
                    (e(1.0, 1.0) - e(1.0, -1.0) - e(-1.0, 1.0) + e(-1.0, -1.0)) / (4.0 * df * df);
                let scale = c.norm();
                assert!(
                    (fd - c[(j, k)]).abs() < 1e-6 * scale,
                    "c{}{}: formula {:e}, energy {:e}",
                    j + 1,
                    k + 1,
                    c[(j, k)],
                    fd
                );
            }
        }
    }

    #[test]
    fn global_compliance_rotates_with_the_base_and_stays_positive() {
        let mut beam = sample();
        beam.l_dir = Vector3::new(0.0, 1.0, 0.0);
        beam.h_dir = Vector3::new(-1.0, 0.0, 0.0);
        let c = beam.compliance().expect("orthogonal directions");
        assert!((c - c.transpose()).norm() < 1e-18);
        let eig = c.symmetric_eigen();
        assert!(eig.eigenvalues.iter().all(|&v| v > 0.0));
        // Along l_dir the compliance is c11.
        let cl = beam.local_compliance();
        assert!((beam.l_dir.dot(&(c * beam.l_dir)) - cl[(0, 0)]).abs() < 1e-15);
        assert!((beam.h_dir.dot(&(c * beam.h_dir)) - cl[(2, 2)]).abs() < 1e-15);
    }

    #[test]
    fn non_orthogonal_directions_have_no_base() {
        let mut beam = sample();
        beam.h_dir = Vector3::new(1.0, 0.0, 1.0);
        assert!(beam.compliance().is_none());
        assert!(!beam.is_valid());
    }
}
