//! Contact models of the Karlsruhe paper §4.1: frictionless point (P), point with friction (PF)
//! and soft finger (SF), each a wrench basis Q_i that maps the transmitted contact
//! force components `f_i` (in the contact frame) to a wrench at the contact point.
//!
//! Contact frame convention used throughout dexl: origin at the contact point, the
//! z-axis along the **inward** object normal (the direction a finger pushes), x and y
//! spanning the tangent plane. PF forces are `(f_x, f_y, f_n)`; SF adds the moment
//! `m_n` about the normal.

use crate::math::Pose;
use nalgebra::{DMatrix, Vector3};

/// Which wrenches a contact transmits (the Karlsruhe paper §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactModel {
    /// Frictionless point contact: the normal force only (1 component).
    P,
    /// Point contact with Coulomb friction: force in a cone (3 components).
    PF,
    /// Soft finger: PF plus a torsional moment about the normal (4 components).
    SF,
}

impl ContactModel {
    /// Number of transmitted force components, the column count of Q_i.
    pub fn dof(self) -> usize {
        match self {
            ContactModel::P => 1,
            ContactModel::PF => 3,
            ContactModel::SF => 4,
        }
    }

    /// Index of the normal component within this contact's force vector.
    pub fn normal_index(self) -> usize {
        match self {
            ContactModel::P => 0,
            ContactModel::PF | ContactModel::SF => 2,
        }
    }

    /// The wrench basis Q_i (6 × dof): wrench `[f; m]` at the contact point, in the
    /// contact frame, produced by the force components.
    pub fn wrench_basis(self) -> DMatrix<f64> {
        let mut q = DMatrix::zeros(6, self.dof());
        match self {
            ContactModel::P => q[(2, 0)] = 1.0,
            ContactModel::PF => {
                for i in 0..3 {
                    q[(i, i)] = 1.0;
                }
            }
            ContactModel::SF => {
                for i in 0..3 {
                    q[(i, i)] = 1.0;
                }
                q[(5, 3)] = 1.0;
            }
        }
        q
    }

    /// The components `f` of one contact force split as its cone measures them:
    /// `(f_n, |f_t|, m_n)`, with `|f_t| = 0` for P and `m_n = 0` unless SF.
    pub fn split(self, f: &[f64]) -> (f64, f64, f64) {
        match self {
            ContactModel::P => (f[0], 0.0, 0.0),
            ContactModel::PF => (f[2], f[0].hypot(f[1]), 0.0),
            ContactModel::SF => (f[2], f[0].hypot(f[1]), f[3]),
        }
    }

    /// Reserve to the Coulomb cone alone (the Karlsruhe paper §4.1, Murray 1989 eq. 2.9):
    /// `μ f_n − |f_t|` for PF and SF, `f_n` for P (N). Negative = outside. The
    /// torsional friction of SF is left out (see [`ContactModel::cone_margin`]).
    pub fn friction_margin(self, f: &[f64], mu: f64) -> f64 {
        let (normal, tangential, _) = self.split(f);
        match self {
            ContactModel::P => normal,
            ContactModel::PF | ContactModel::SF => mu * normal - tangential,
        }
    }

    /// Reserve to the whole contact cone FC_i (Murray 1989 eq. 2.9): the friction
    /// margin, and for SF `min(μ f_n − |f_t|, γ f_n − |m_n|)` (N). Negative = outside.
    pub fn cone_margin(self, f: &[f64], mu: f64, mu_torsion: f64) -> f64 {
        let (normal, tangential, torsion) = self.split(f);
        self.cone_margin_of(normal, tangential, torsion, mu, mu_torsion)
    }

    /// [`ContactModel::cone_margin`] from the parts [`ContactModel::split`]
    /// gives (normal, |f_t|, m_n), for a caller that has them already.
    pub fn cone_margin_of(
        self,
        normal: f64,
        tangential: f64,
        torsion: f64,
        mu: f64,
        mu_torsion: f64,
    ) -> f64 {
        match self {
            ContactModel::P => normal,
            ContactModel::PF => mu * normal - tangential,
            ContactModel::SF => (mu * normal - tangential).min(mu_torsion * normal - torsion.abs()),
        }
    }

    /// The torsional limit `γ f_n` on |m_n| (N·m) of an SF contact pressed with
    /// `normal`; `None` for P and PF, which transmit no moment.
    pub fn torsion_limit(self, normal: f64, mu_torsion: f64) -> Option<f64> {
        (self == ContactModel::SF).then_some(mu_torsion * normal)
    }

    /// The exact Coulomb cone as a second-order cone on the contact's components:
    /// rows `(r₀, r₁, r₂)` with `(r₀·f, r₁·f, r₂·f) = (μ f_n, f_x, f_y) ∈ SOC₃`;
    /// `None` for P.
    pub fn friction_cone_rows(self, mu: f64) -> Option<[ConeRow; 3]> {
        match self {
            ContactModel::P => None,
            ContactModel::PF | ContactModel::SF => Some([
                ConeRow::new(&[(2, mu)]),
                ConeRow::new(&[(0, 1.0)]),
                ConeRow::new(&[(1, 1.0)]),
            ]),
        }
    }

    /// The `facets`-sided friction pyramid inscribed in the Coulomb cone (the Karlsruhe paper
    /// §6.1): rows `h_k` with `h_k · f ≥ 0`, i.e. `cos θ_k f_x + sin θ_k f_y ≤
    /// μ cos(π/n) f_n`, θ_k = 2πk/n (n = 4 gives the paper's μ/√2). Empty for P.
    pub fn friction_pyramid_rows(self, mu: f64, facets: usize) -> PyramidRows {
        let n = if self == ContactModel::P { 0 } else { facets };
        let (step_s, step_c) = (2.0 * std::f64::consts::PI / facets as f64).sin_cos();
        PyramidRows {
            mu_face: Self::pyramid_mu(mu, facets),
            step: (step_c, step_s),
            dir: (1.0, 0.0),
            left: n,
        }
    }

    /// The coefficient `μ cos(π/n)` of the side faces of the `facets`-sided pyramid
    /// inscribed in the cone of coefficient μ (its edges lie on the cone).
    pub fn pyramid_mu(mu: f64, facets: usize) -> f64 {
        mu * (std::f64::consts::PI / facets as f64).cos()
    }

    /// The torsional friction rows of SF, `γ f_n − m_n ≥ 0` then `γ f_n + m_n ≥ 0`
    /// (the Karlsruhe paper §6.1); `None` for P and PF.
    pub fn torsion_rows(self, mu_torsion: f64) -> Option<[ConeRow; 2]> {
        (self == ContactModel::SF).then(|| {
            [
                ConeRow::new(&[(2, mu_torsion), (3, -1.0)]),
                ConeRow::new(&[(2, mu_torsion), (3, 1.0)]),
            ]
        })
    }
}

/// One linear form `Σ coef · f[index]` on a contact's force components, by its
/// structural entries (an entry whose coefficient happens to be 0, μ = 0 say, is
/// kept, so conic programs keep one sparsity pattern).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeRow {
    entries: [(usize, f64); 3],
    len: usize,
}

impl ConeRow {
    fn new(entries: &[(usize, f64)]) -> Self {
        let mut e = [(0, 0.0); 3];
        e[..entries.len()].copy_from_slice(entries);
        Self {
            entries: e,
            len: entries.len(),
        }
    }

    /// The entries `(component index, coefficient)`, in component order.
    pub fn entries(&self) -> &[(usize, f64)] {
        &self.entries[..self.len]
    }

    /// The row as a dense 4-vector over `(f_x, f_y, f_n, m_n)`-style components.
    pub fn dense(&self) -> [f64; 4] {
        let mut h = [0.0; 4];
        for &(j, v) in self.entries() {
            h[j] = v;
        }
        h
    }
}

/// The rows of an inscribed friction pyramid, facet by facet (see
/// [`ContactModel::friction_pyramid_rows`]); `(cos θ_k, sin θ_k)` by rotation.
#[derive(Debug, Clone)]
pub struct PyramidRows {
    mu_face: f64,
    step: (f64, f64),
    dir: (f64, f64),
    left: usize,
}

impl Iterator for PyramidRows {
    type Item = ConeRow;

    fn next(&mut self) -> Option<ConeRow> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let ((ck, sk), (sc, ss)) = (self.dir, self.step);
        self.dir = (ck * sc - sk * ss, sk * sc + ck * ss);
        Some(ConeRow::new(&[(0, -ck), (1, -sk), (2, self.mu_face)]))
    }
}

/// One contact of a grasp, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Name for reports (the finger or contact label of the script).
    pub name: String,
    /// `object_from_contact`: contact point and frame (z = inward normal) in object coordinates.
    pub frame: Pose,
    /// Transmitted wrenches.
    pub model: ContactModel,
    /// Coulomb friction coefficient μ ≥ 0 (ignored for P).
    pub mu: f64,
    /// Torsional friction coefficient γ (m) for SF: |m_n| ≤ γ f_n.
    pub mu_torsion: f64,
    /// A sliding contact: the unit direction ŝ (contact-frame x, y) in which the
    /// object slides relative to the finger at the contact. Its force is kinetic
    /// friction on the cone's boundary, f_t = −μ f_n ŝ (and no torsion); `None`: a
    /// sticking contact anywhere in its cone.
    pub sliding: Option<nalgebra::Vector2<f64>>,
}

impl Contact {
    /// A contact at `point` (object frame, m) with inward normal `normal`.
    /// The tangent axes are chosen deterministically from the normal.
    pub fn new(
        name: impl Into<String>,
        point: Vector3<f64>,
        normal: Vector3<f64>,
        model: ContactModel,
        mu: f64,
    ) -> Self {
        Self {
            name: name.into(),
            frame: frame_from_normal(point, normal),
            model,
            mu,
            mu_torsion: 0.0,
            sliding: None,
        }
    }

    /// Contact point in object coordinates.
    pub fn point(&self) -> Vector3<f64> {
        self.frame.translation.vector
    }

    /// Inward unit normal in object coordinates.
    pub fn normal(&self) -> Vector3<f64> {
        self.frame.rotation * Vector3::z()
    }

    /// [`ContactModel::friction_margin`] of the components `f` with this contact's μ.
    pub fn friction_margin(&self, f: &[f64]) -> f64 {
        self.model.friction_margin(f, self.mu)
    }

    /// [`ContactModel::cone_margin`] of the components `f` with this contact's μ, γ.
    pub fn cone_margin(&self, f: &[f64]) -> f64 {
        self.model.cone_margin(f, self.mu, self.mu_torsion)
    }

    /// [`ContactModel::torsion_limit`] at normal force `normal` with this contact's γ.
    pub fn torsion_limit(&self, normal: f64) -> Option<f64> {
        self.model.torsion_limit(normal, self.mu_torsion)
    }

    /// The contact force `f_i` (its components in the contact frame) as a force
    /// vector in object coordinates (the torsional SF component is left out).
    pub fn force_vector(&self, f: &[f64]) -> Vector3<f64> {
        let local = match self.model {
            ContactModel::P => Vector3::new(0.0, 0.0, f[0]),
            ContactModel::PF | ContactModel::SF => Vector3::new(f[0], f[1], f[2]),
        };
        self.frame.rotation * local
    }
}

/// A contact frame at `point` whose z-axis is `normal` (normalised); x is the
/// projection of the object axis least aligned with the normal, so the choice is
/// continuous almost everywhere and reproducible.
pub fn frame_from_normal(point: Vector3<f64>, normal: Vector3<f64>) -> Pose {
    let z = normal.normalize();
    let seed = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = (seed - z * z.dot(&seed)).normalize();
    let y = z.cross(&x);
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
    Pose::from_parts(
        nalgebra::Translation3::from(point),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_by_hand() {
        // PF: μ f_n − |f_t| = 0.5·2 − 0.5 (f_t = (0.3, 0.4)).
        let pf = [0.3, 0.4, 2.0];
        assert_eq!(ContactModel::PF.friction_margin(&pf, 0.5), 0.5);
        assert_eq!(ContactModel::PF.cone_margin(&pf, 0.5, 1.0), 0.5);
        // P: f_n.
        assert_eq!(ContactModel::P.cone_margin(&[1.5], 0.5, 0.0), 1.5);
        // SF: the torsional reserve γ f_n − |m_n| = 0.01·2 − 0.015 binds.
        let sf = [0.3, 0.4, 2.0, -0.015];
        assert_eq!(ContactModel::SF.friction_margin(&sf, 0.5), 0.5);
        let m = ContactModel::SF.cone_margin(&sf, 0.5, 0.01);
        assert!((m - 0.005).abs() < 1e-15, "{m}");
        assert_eq!(ContactModel::SF.torsion_limit(2.0, 0.01), Some(0.02));
        assert_eq!(ContactModel::PF.torsion_limit(2.0, 0.01), None);
    }

    #[test]
    fn cone_rows_by_hand() {
        let f = [0.3, 0.4, 2.0, 0.1];
        let rows = ContactModel::SF.friction_cone_rows(0.5).unwrap();
        let s: Vec<f64> = rows
            .iter()
            .map(|r| r.dense().iter().zip(&f).map(|(h, x)| h * x).sum())
            .collect();
        assert_eq!(s, vec![1.0, 0.3, 0.4]);
        assert!(ContactModel::P.friction_cone_rows(0.5).is_none());
        let t = ContactModel::SF.torsion_rows(0.01).unwrap();
        assert_eq!(t[0].dense(), [0.0, 0.0, 0.01, -1.0]);
        assert_eq!(t[1].entries(), &[(2, 0.01), (3, 1.0)]);
        assert!(ContactModel::PF.torsion_rows(0.01).is_none());
    }

    /// Four facets are the paper's μ/√2 pyramid (the Karlsruhe paper §6.1); its edges lie on
    /// the cone, so a force on an edge is on every adjacent face and on the cone.
    #[test]
    fn inscribed_pyramid() {
        let rows: Vec<[f64; 4]> = ContactModel::PF
            .friction_pyramid_rows(0.5, 4)
            .map(|r| r.dense())
            .collect();
        assert_eq!(rows.len(), 4);
        let k = 0.5 / 2f64.sqrt();
        assert!((rows[0][0] + 1.0).abs() < 1e-15 && (rows[0][2] - k).abs() < 1e-15);
        assert!((rows[1][1] + 1.0).abs() < 1e-15 && rows[1][0].abs() < 1e-15);
        // The edge between faces 0 and 1, at 45°, on the cone of μ = 0.5.
        let a = std::f64::consts::FRAC_PI_4;
        let edge = [0.5 * a.cos(), 0.5 * a.sin(), 1.0];
        for r in &rows[..2] {
            let v: f64 = r.iter().zip(&edge).map(|(h, x)| h * x).sum();
            assert!(v.abs() < 1e-15, "{v}");
        }
        assert!(ContactModel::PF.friction_margin(&edge, 0.5).abs() < 1e-15);
        assert_eq!(ContactModel::P.friction_pyramid_rows(0.5, 4).count(), 0);
        assert_eq!(ContactModel::pyramid_mu(0.5, 4), rows[0][2]);
    }

    #[test]
    fn contact_force_reports_the_cone_margin() {
        let mut c = Contact::new(
            "tip",
            Vector3::new(0.03, 0.0, 0.0),
            -Vector3::x(),
            ContactModel::SF,
            0.5,
        );
        c.mu_torsion = 0.01;
        let f = [0.3, 0.4, 2.0, -0.015];
        let cf = crate::contact::ContactForce::new(&c, &f);
        assert_eq!(cf.cone_margin, c.cone_margin(&f));
        assert_eq!(
            (cf.normal, cf.tangential_norm, cf.torsion),
            (2.0, 0.5, -0.015)
        );
        assert_eq!(cf.tangential, [0.3, 0.4]);
        assert!((cf.cone_angle() - 0.25f64.atan()).abs() < 1e-15);
        assert!((cf.vector - c.force_vector(&f)).norm() < 1e-15);
    }
}
