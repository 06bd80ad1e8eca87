//! Contact stability of two-fingered grasps (Montana §3–§6): the linearised
//! rolling dynamics `d/dt g = A g` of the two points of contact (eq. 12–14), the
//! stability measure `max Re λ(A)` (eq. 15), the borderline condition (eq. 27) and the
//! contact manipulability (§6.1, Definition 3).
//!
//! Symbols kept from the paper: curvatures `K_1` (object, here `K_o`) and `K_2`
//! (fingertip, `K_f`), the relative curvature `K_r = K_o + K_f`, `J = [[0, 1], [−1, 0]]`,
//! the finger force `F = (F_x, F_y, F_z)` and the vector `r` from the centre of mass to
//! the contact, both in Montana's local frame `C_i` (z = **outward** object normal),
//! the coefficient of rolling resistance `κ_f`, the inertia `M`, `R_0`, `R_22`, `M_22`,
//! the state `g = [Δθ_1, Δθ_2, Δθ̇_1, Δθ̇_2]` and the 8×8 matrix `A`.
//!
//! `A` is built from the derivation of §4 written for a rigid object: both contacts see
//! the same angular acceleration `Θ̈ = M⁻¹ Bᵀ τ`, with `Δθ_i = I_23 R_iᵀ Θ` (so
//! `Δθ = B Θ`). For antipodal grasps this is exactly eq. 13; for other grasps eq. 10
//! (`R_22` for the remote acceleration) is an approximation and dexl keeps the
//! rigid-body form (see `docs/math/montana.md`).
//!
//! The accelerations `Δθ̈ = B M⁻¹ Bᵀ τ` lie in the range of `B` (4×3), so every left
//! null vector `w` of `B` gives `d²/dt² (wᵀ Δθ) = 0`: a structural, defective pair of
//! zero eigenvalues (two pairs when the contact normals are parallel, the paper's
//! λ_1…λ_4 = 0). They are removed exactly by passing to the reduced coordinates
//! `Θ = E φ`; the remaining 2r eigenvalues are those of the mechanical system
//! `φ̈ = G_e (S_e φ + D_e φ̇)` and are classified from the inertia of its stiffness,
//! not from the sign of eigenvalue noise.

use crate::contact::Contact;
use crate::math::Pose;
use dexl_lang::run_error::RunCode;
use nalgebra::{
    Cholesky, Complex, DMatrix, Matrix2, Matrix3, Matrix4, Point3, SMatrix, Schur, SymmetricEigen,
    Vector3,
};
use std::fmt;

/// Relative tolerance of the rounding error in the rotational stiffness `S`: its entries
/// are sums of a few products of inputs, each carrying a relative error of a few ε; on
/// the boundary of eq. 27 they cancel to that rounding level (e.g. `1/(1/ρ) − ρ`).
const STIFFNESS_RTOL: f64 = 1e-12;
/// Two contact normals count as parallel (antipodal grasp) when `|n_1 × n_2|` is below
/// this: a geometric tolerance on the input frames, not on eigenvalues.
const PARALLEL_TOL: f64 = 1e-9;
/// Relative asymmetry allowed in an input curvature form.
const SYMMETRY_RTOL: f64 = 1e-9;
/// Relative tolerance on the real part of eigenvalues of a circulatory (non-symmetric)
/// system, the only case decided numerically: √ε-level, because the eigenvalues of a
/// double imaginary pair move by √ε under rounding.
const CIRCULATORY_RTOL: f64 = 1e-7;

/// One finger's contact with the object, at the equilibrium grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct MontanaContact {
    /// The contact frame in object coordinates, dexl convention: origin at the contact
    /// point, z along the **inward** object normal (the direction the finger pushes).
    pub frame: Pose,
    /// Curvature form `K_o` of the object at the contact, in the frame's x, y axes,
    /// positive for convex surfaces (`I/ρ` for a sphere of radius ρ), 1/m. A vertex or
    /// sharp tip is `f64::INFINITY` on the diagonal.
    pub k_object: Matrix2<f64>,
    /// Curvature form `K_f` of the fingertip at the contact, in the same x, y axes,
    /// positive for convex fingertips (`I/R` for a ball tip, 0 for a flat pad), 1/m.
    pub k_finger: Matrix2<f64>,
    /// Force of the finger on the object in the contact frame `(f_x, f_y, f_n)`, N;
    /// `f_n > 0` pushes. Constant relative to the fingertip (Montana §4.1 (5)).
    pub force: Vector3<f64>,
    /// Coefficient of rolling resistance `κ_f` of the fingertip (its viscoelasticity,
    /// eq. 7: `τ_d = −κ_f F_n ω`), m·s; 0 for rigid or purely elastic tips.
    pub rolling_resistance: f64,
}

impl MontanaContact {
    /// The contact of a dexl [`Contact`] (its frame, z = inward normal) with the
    /// curvature forms in that frame's x, y axes and the force `(f_x, f_y, f_n)` a grasp
    /// force solver returns for a PF contact.
    pub fn from_contact(
        contact: &Contact,
        k_object: Matrix2<f64>,
        k_finger: Matrix2<f64>,
        force: Vector3<f64>,
        rolling_resistance: f64,
    ) -> Self {
        Self {
            frame: contact.frame,
            k_object,
            k_finger,
            force,
            rolling_resistance,
        }
    }

    /// A contact pushing with normal force `f_n` only (no tangential force).
    pub fn normal(
        frame: Pose,
        k_object: Matrix2<f64>,
        k_finger: Matrix2<f64>,
        f_n: f64,
        rolling_resistance: f64,
    ) -> Self {
        Self {
            frame,
            k_object,
            k_finger,
            force: Vector3::new(0.0, 0.0, f_n),
            rolling_resistance,
        }
    }
}

/// A two-fingered grasp: the two contacts, the centre of mass and the inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct MontanaGrasp {
    /// The contacts `C_1`, `C_2`.
    pub contacts: [MontanaContact; 2],
    /// Centre of mass in object coordinates, m.
    pub center_of_mass: Point3<f64>,
    /// Inertia tensor about the centre of mass, object axes, kg·m² (symmetric positive
    /// definite).
    pub inertia: Matrix3<f64>,
}

/// Contact stability class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stability {
    /// Every eigenvalue has a negative real part: disturbances decay. The full 8×8
    /// model never reaches this (structural zero modes); the reduced rigid-body
    /// dynamics do when the stiffness is negative definite and the tips damp.
    Stable,
    /// No eigenvalue has a positive real part, some lie on the imaginary axis: the
    /// paper's "borderline stable", eq. 27 holds.
    Borderline,
    /// Some eigenvalue has a positive real part.
    Unstable,
}

/// How the non-structural eigenvalues were classified.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EigenMethod {
    /// Symmetric stiffness whose modes the damping shares: closed-form modal roots
    /// `λ = (δ ± √(δ² + 4σ))/2`, exact classification.
    Modal,
    /// Symmetric stiffness, non-proportional damping: classified exactly by the inertia
    /// of the stiffness (Thomson–Tait), eigenvalues from a Schur decomposition.
    Symmetric,
    /// Non-symmetric (circulatory) stiffness from tangential forces or an off-axis
    /// centre of mass: classified from Schur eigenvalues with a √ε tolerance.
    Circulatory,
}

/// The result of [`analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct MontanaReport {
    /// Stability of the paper's 8×8 system (eq. 12): `Borderline` or `Unstable`.
    pub stability: Stability,
    /// The measure of eq. 15, `max Re λ(A)` in 1/s: exactly 0 when borderline, the
    /// growth rate of the worst contact disturbance when unstable.
    pub measure: f64,
    /// Stability of the reduced rigid-body dynamics (structural modes removed).
    pub reduced: Stability,
    /// `max Re λ` of the reduced dynamics, 1/s (negative when `reduced` is `Stable`).
    pub reduced_measure: f64,
    /// Contact manipulability (Definition 3): the smallest principal relative
    /// curvature over both contacts, 1/m.
    pub manipulability: f64,
    /// Principal relative curvatures `(k_min, k_max)` of `K_r` at each contact, 1/m.
    pub principal_relative_curvatures: [[f64; 2]; 2],
    /// The 8 eigenvalues of `A`: the structural zeros first (exactly 0), then the
    /// reduced ones by decreasing real part.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Number of structural zero eigenvalues (4 when the normals are parallel, else 2).
    pub structural_zeros: usize,
    /// Which path classified the reduced eigenvalues.
    pub method: EigenMethod,
}

/// Which surface an input curvature belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Surface {
    /// The grasped object, `K_o`.
    Object,
    /// The fingertip, `K_f`.
    Finger,
}

/// Why a grasp cannot be analysed. `contact` is 1 or 2, as `C_1`, `C_2` in the paper.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MontanaError {
    /// An input is NaN, −∞, or +∞ where only a curvature diagonal may be.
    NonFinite {
        /// The contact, or `None` for the centre of mass and inertia.
        contact: Option<usize>,
        /// Which input.
        quantity: &'static str,
    },
    /// A curvature form is not symmetric.
    AsymmetricCurvature {
        /// The contact.
        contact: usize,
        /// Object or fingertip.
        surface: Surface,
        /// `|K_xy − K_yx|`, 1/m.
        asymmetry: f64,
    },
    /// `K_r = K_o + K_f` is singular or indefinite: the contact equations (eq. 2–3)
    /// do not determine the rolling (e.g. a flat pad on a flat face).
    RelativeCurvature {
        /// The contact.
        contact: usize,
        /// Smallest principal relative curvature, 1/m.
        min_principal: f64,
        /// Largest principal relative curvature, 1/m.
        max_principal: f64,
    },
    /// The finger does not push (`f_n ≤ 0`): the contact would separate.
    NotPushing {
        /// The contact.
        contact: usize,
        /// The normal force, N.
        normal_force: f64,
    },
    /// Negative coefficient of rolling resistance.
    RollingResistance {
        /// The contact.
        contact: usize,
        /// The coefficient, m·s.
        kappa: f64,
    },
    /// The inertia tensor is not symmetric positive definite.
    Inertia {
        /// Smallest eigenvalue of its symmetric part, kg·m².
        min_eigenvalue: f64,
        /// Largest asymmetry `|M_ij − M_ji|`, kg·m².
        asymmetry: f64,
    },
    /// The two contact points coincide.
    CoincidentContacts {
        /// Their distance, m.
        distance: f64,
    },
    /// The Schur decomposition of the reduced system did not converge.
    Eigen {
        /// Size of the matrix.
        size: usize,
    },
}

impl MontanaError {
    /// The diagnostic code.
    pub fn code(&self) -> RunCode {
        match self {
            MontanaError::NonFinite { .. } => RunCode::GraspMontanaNonFinite,
            MontanaError::AsymmetricCurvature { .. } => RunCode::GraspMontanaAsymmetricCurvature,
            MontanaError::RelativeCurvature { .. } => RunCode::GraspMontanaRelativeCurvature,
            MontanaError::NotPushing { .. } => RunCode::GraspMontanaNotPushing,
            MontanaError::RollingResistance { .. } => RunCode::GraspMontanaRollingResistance,
            MontanaError::Inertia { .. } => RunCode::GraspMontanaInertia,
            MontanaError::CoincidentContacts { .. } => RunCode::GraspMontanaCoincidentContacts,
            MontanaError::Eigen { .. } => RunCode::GraspMontanaEigen,
        }
    }
}

impl fmt::Display for MontanaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MontanaError::NonFinite { contact: Some(c), quantity } => {
                write!(f, "contact {c}: {quantity} is not finite")
            }
            MontanaError::NonFinite { contact: None, quantity } => {
                write!(f, "{quantity} is not finite")
            }
            MontanaError::AsymmetricCurvature { contact, surface, asymmetry } => write!(
                f,
                "contact {contact}: {surface:?} curvature form is not symmetric (|K_xy − K_yx| = {asymmetry:e} 1/m)"
            ),
            MontanaError::RelativeCurvature { contact, min_principal, max_principal } => write!(
                f,
                "contact {contact}: relative curvature K_o + K_f is not positive definite \
                 (principal curvatures {min_principal:e}, {max_principal:e} 1/m)"
            ),
            MontanaError::NotPushing { contact, normal_force } => write!(
                f,
                "contact {contact}: the finger does not push (f_n = {normal_force:e} N)"
            ),
            MontanaError::RollingResistance { contact, kappa } => write!(
                f,
                "contact {contact}: negative coefficient of rolling resistance κ_f = {kappa:e} m·s"
            ),
            MontanaError::Inertia { min_eigenvalue, asymmetry } => write!(
                f,
                "inertia is not symmetric positive definite (smallest eigenvalue {min_eigenvalue:e} kg·m², asymmetry {asymmetry:e})"
            ),
            MontanaError::CoincidentContacts { distance } => {
                write!(f, "the two contact points coincide (distance {distance:e} m)")
            }
            MontanaError::Eigen { size } => {
                write!(f, "the {size}×{size} Schur decomposition did not converge")
            }
        }
    }
}

impl std::error::Error for MontanaError {}

/// `J = [[0, 1], [−1, 0]]` of eq. 5.
fn j() -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, -1.0, 0.0)
}

/// The model of one grasp in Montana's frames, ready for `A` and its reduction.
struct Model {
    /// `B` (4×3): `Δθ = B Θ`, rows `x_1ᵀ, y_1ᵀ, x_2ᵀ, y_2ᵀ` of the Montana frames.
    b: SMatrix<f64, 4, 3>,
    /// `M⁻¹` in object axes.
    m_inv: Matrix3<f64>,
    /// `blockdiag(S_1, S_2)`: torque per unit angular displacement at each contact.
    s: Matrix4<f64>,
    /// `blockdiag(κ_1 F_z1 I, κ_2 F_z2 I)`: torque per unit angular velocity.
    d: Matrix4<f64>,
    /// Basis `E` (3×r) of the object rotations the contacts see.
    e: DMatrix<f64>,
    /// Scale of the terms of `S`, N·m, for the rounding tolerance.
    scale: f64,
    /// `κ_i F_ni` per contact, N·m·s.
    damping: [f64; 2],
    /// Principal relative curvatures per contact.
    principal: [[f64; 2]; 2],
}

/// Validates a curvature form and returns it in Montana's axes `(x, −y)`.
fn montana_curvature(
    k: &Matrix2<f64>,
    contact: usize,
    surface: Surface,
) -> Result<Matrix2<f64>, MontanaError> {
    let quantity = match surface {
        Surface::Object => "object curvature K_o",
        Surface::Finger => "fingertip curvature K_f",
    };
    let non_finite = MontanaError::NonFinite {
        contact: Some(contact),
        quantity,
    };
    if !k[(0, 1)].is_finite() || !k[(1, 0)].is_finite() {
        return Err(non_finite);
    }
    for i in 0..2 {
        let v = k[(i, i)];
        if v.is_nan() || v == f64::NEG_INFINITY {
            return Err(non_finite);
        }
    }
    let largest = k
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let asymmetry = (k[(0, 1)] - k[(1, 0)]).abs();
    if asymmetry > SYMMETRY_RTOL * largest {
        return Err(MontanaError::AsymmetricCurvature {
            contact,
            surface,
            asymmetry,
        });
    }
    let off = 0.5 * (k[(0, 1)] + k[(1, 0)]);
    // The frame (x, y, z) becomes Montana's (x, −y, −z): the off-diagonal changes sign.
    Ok(Matrix2::new(k[(0, 0)], -off, -off, k[(1, 1)]))
}

/// The compliance `K_r⁻¹` and the principal curvatures `(k_min, k_max)` of a symmetric
/// relative curvature, which may be +∞ on its diagonal (a vertex: zero compliance).
fn compliance(k: &Matrix2<f64>, contact: usize) -> Result<(Matrix2<f64>, [f64; 2]), MontanaError> {
    let (a, b, d) = (k[(0, 0)], k[(0, 1)], k[(1, 1)]);
    let bad = |lo: f64, hi: f64| MontanaError::RelativeCurvature {
        contact,
        min_principal: lo,
        max_principal: hi,
    };
    match (a.is_infinite(), d.is_infinite()) {
        (true, true) => Ok((Matrix2::zeros(), [f64::INFINITY, f64::INFINITY])),
        (true, false) if d > 0.0 => Ok((Matrix2::new(0.0, 0.0, 0.0, 1.0 / d), [d, f64::INFINITY])),
        (false, true) if a > 0.0 => Ok((Matrix2::new(1.0 / a, 0.0, 0.0, 0.0), [a, f64::INFINITY])),
        (true, false) => Err(bad(d, f64::INFINITY)),
        (false, true) => Err(bad(a, f64::INFINITY)),
        (false, false) => {
            let mean = 0.5 * (a + d);
            let half = (0.5 * (a - d)).hypot(b);
            let (k_min, k_max) = (mean - half, mean + half);
            if k_min.is_nan() || k_min <= 0.0 || k_min <= 1e-12 * k_max {
                return Err(bad(k_min, k_max));
            }
            // Principal axis of k_max at angle φ = ½ atan2(2b, a − d).
            let phi = 0.5 * (2.0 * b).atan2(a - d);
            let (s, c) = phi.sin_cos();
            let v_max = nalgebra::Vector2::new(c, s);
            let v_min = nalgebra::Vector2::new(-s, c);
            let comp = v_max * v_max.transpose() / k_max + v_min * v_min.transpose() / k_min;
            Ok((comp, [k_min, k_max]))
        }
    }
}

impl Model {
    fn new(grasp: &MontanaGrasp) -> Result<Self, MontanaError> {
        let com = grasp.center_of_mass.coords;
        if !com.iter().all(|v| v.is_finite()) {
            return Err(MontanaError::NonFinite {
                contact: None,
                quantity: "centre of mass",
            });
        }
        if !grasp.inertia.iter().all(|v| v.is_finite()) {
            return Err(MontanaError::NonFinite {
                contact: None,
                quantity: "inertia",
            });
        }
        let m = grasp.inertia;
        let asymmetry = (m - m.transpose()).amax();
        let m_sym = 0.5 * (m + m.transpose());
        let min_eig = SymmetricEigen::new(m_sym).eigenvalues.min();
        if asymmetry > SYMMETRY_RTOL * m.amax() || min_eig <= 0.0 {
            return Err(MontanaError::Inertia {
                min_eigenvalue: min_eig,
                asymmetry,
            });
        }
        // Invariant: m_sym is symmetric positive definite (checked just above).
        let m_inv = Cholesky::new(m_sym)
            .map(|c| c.inverse())
            .ok_or(MontanaError::Inertia {
                min_eigenvalue: min_eig,
                asymmetry,
            })?;

        let mut b = SMatrix::<f64, 4, 3>::zeros();
        let mut s = Matrix4::zeros();
        let mut d = Matrix4::zeros();
        let mut normals = [Vector3::zeros(); 2];
        let mut points = [Vector3::zeros(); 2];
        let mut principal = [[0.0; 2]; 2];
        let mut damping = [0.0; 2];
        let mut scale = 0.0;
        for (i, c) in grasp.contacts.iter().enumerate() {
            let id = i + 1;
            let p = c.frame.translation.vector;
            if !p.iter().all(|v| v.is_finite())
                || !c.frame.rotation.coords.iter().all(|v| v.is_finite())
            {
                return Err(MontanaError::NonFinite {
                    contact: Some(id),
                    quantity: "frame",
                });
            }
            if !c.force.iter().all(|v| v.is_finite()) {
                return Err(MontanaError::NonFinite {
                    contact: Some(id),
                    quantity: "force",
                });
            }
            if !c.rolling_resistance.is_finite() {
                return Err(MontanaError::NonFinite {
                    contact: Some(id),
                    quantity: "rolling resistance",
                });
            }
            if c.force.z <= 0.0 {
                return Err(MontanaError::NotPushing {
                    contact: id,
                    normal_force: c.force.z,
                });
            }
            if c.rolling_resistance < 0.0 {
                return Err(MontanaError::RollingResistance {
                    contact: id,
                    kappa: c.rolling_resistance,
                });
            }
            let k_o = montana_curvature(&c.k_object, id, Surface::Object)?;
            let k_f = montana_curvature(&c.k_finger, id, Surface::Finger)?;
            let k_r = k_o + k_f;
            if k_r.iter().any(|v| v.is_nan()) {
                return Err(MontanaError::NonFinite {
                    contact: Some(id),
                    quantity: "relative curvature K_o + K_f (∞ − ∞)",
                });
            }
            let (comp, pr) = compliance(&k_r, id)?;
            principal[i] = pr;

            // Montana's frame C_i: (x, −y, −z) of the dexl frame; z is the outward normal.
            let rot = c.frame.rotation.to_rotation_matrix().into_inner();
            let (x, y, z) = (rot.column(0).into_owned(), -rot.column(1), -rot.column(2));
            let rot_m = Matrix3::from_columns(&[x, y, z]);
            let r = rot_m.transpose() * (p - com);
            let f = Vector3::new(c.force.x, -c.force.y, -c.force.z);

            // S_i = F_z Jᵀ K_r⁻¹ J − r_z F_z I + [r_y, −r_x]ᵀ [−F_y, F_x]   (eq. 14).
            let attractive = f.z * (j().transpose() * comp * j());
            let repulsive = -r.z * f.z * Matrix2::identity()
                + nalgebra::Vector2::new(r.y, -r.x) * nalgebra::RowVector2::new(-f.y, f.x);
            s.fixed_view_mut::<2, 2>(2 * i, 2 * i)
                .copy_from(&(attractive + repulsive));
            let kd = c.rolling_resistance * f.z;
            d[(2 * i, 2 * i)] = kd;
            d[(2 * i + 1, 2 * i + 1)] = kd;
            damping[i] = -kd;
            scale += f.norm() * (r.norm() + comp.amax());

            b.set_row(2 * i, &x.transpose());
            b.set_row(2 * i + 1, &y.transpose());
            normals[i] = z;
            points[i] = p;
        }
        let distance = (points[0] - points[1]).norm();
        if distance <= 1e-12 * (1.0 + points[0].norm()) {
            return Err(MontanaError::CoincidentContacts { distance });
        }
        let e = if normals[0].cross(&normals[1]).norm() <= PARALLEL_TOL {
            // Parallel normals: the spin about the common normal is seen by neither
            // contact; the rotations that matter are those about C_1's x and y axes.
            DMatrix::from_fn(3, 2, |row, col| b[(col, row)])
        } else {
            DMatrix::identity(3, 3)
        };
        Ok(Self {
            b,
            m_inv,
            s,
            d,
            e,
            scale,
            damping,
            principal,
        })
    }

    /// `H = B M⁻¹ Bᵀ`, the map from contact torques to contact angular accelerations.
    fn h(&self) -> Matrix4<f64> {
        self.b * self.m_inv * self.b.transpose()
    }

    /// The full 8×8 `A` of eq. 12.
    fn a(&self) -> SMatrix<f64, 8, 8> {
        let h = self.h();
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        a.fixed_view_mut::<4, 4>(0, 4)
            .copy_from(&Matrix4::identity());
        a.fixed_view_mut::<4, 4>(4, 0).copy_from(&(h * self.s));
        a.fixed_view_mut::<4, 4>(4, 4).copy_from(&(h * self.d));
        a
    }
}

/// The 8×8 system matrix `A` of eq. 12 (state `g = [Δθ_1, Δθ_2, Δθ̇_1, Δθ̇_2]`, each
/// angle in Montana's frame `C_i` = dexl frame turned by π about its x axis).
pub fn system_matrix(grasp: &MontanaGrasp) -> Result<SMatrix<f64, 8, 8>, MontanaError> {
    Ok(Model::new(grasp)?.a())
}

/// Schur eigenvalues of a small dense matrix.
fn schur_eigenvalues(m: DMatrix<f64>) -> Result<Vec<Complex<f64>>, MontanaError> {
    let size = m.nrows();
    let schur = Schur::try_new(m, f64::EPSILON, 10_000).ok_or(MontanaError::Eigen { size })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

fn max_re(values: &[Complex<f64>]) -> f64 {
    values
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn worst(a: Stability, b: Stability) -> Stability {
    use Stability::*;
    match (a, b) {
        (Unstable, _) | (_, Unstable) => Unstable,
        (Borderline, _) | (_, Borderline) => Borderline,
        _ => Stable,
    }
}

/// Snaps `v` to exactly 0 when within `tol`.
fn snap(v: f64, tol: f64) -> f64 {
    if v.abs() <= tol {
        0.0
    } else {
        v
    }
}

/// The modal roots of `λ² − δλ − σ = 0` and the mode's class.
fn modal_roots(sigma: f64, delta: f64) -> ([Complex<f64>; 2], Stability) {
    let disc = delta * delta + 4.0 * sigma;
    let roots = if disc >= 0.0 {
        let s = disc.sqrt();
        [
            Complex::new(0.5 * (delta + s), 0.0),
            Complex::new(0.5 * (delta - s), 0.0),
        ]
    } else {
        let w = 0.5 * (-disc).sqrt();
        [Complex::new(0.5 * delta, w), Complex::new(0.5 * delta, -w)]
    };
    let class = if sigma > 0.0 {
        Stability::Unstable
    } else if sigma == 0.0 || delta == 0.0 {
        Stability::Borderline
    } else {
        Stability::Stable
    };
    (roots, class)
}

/// Analyses the contact stability of a two-fingered grasp (Montana §4–§6).
pub fn analyze(grasp: &MontanaGrasp) -> Result<MontanaReport, MontanaError> {
    let model = Model::new(grasp)?;
    let r = model.e.ncols();
    let b = DMatrix::from_fn(4, 3, |i, k| model.b[(i, k)]);
    let be = &b * &model.e;
    let m_inv = DMatrix::from_fn(3, 3, |i, k| model.m_inv[(i, k)]);
    let g_e = model.e.transpose() * m_inv * &model.e;
    let s4 = DMatrix::from_fn(4, 4, |i, k| model.s[(i, k)]);
    let d4 = DMatrix::from_fn(4, 4, |i, k| model.d[(i, k)]);
    let s_e = be.transpose() * s4 * &be;
    let d_e = be.transpose() * d4 * &be;
    // Invariant: g_e = Eᵀ M⁻¹ E with M⁻¹ SPD and E of full column rank is SPD.
    let l = Cholesky::new(g_e.clone())
        .ok_or(MontanaError::Inertia {
            min_eigenvalue: 0.0,
            asymmetry: 0.0,
        })?
        .l();
    // Mass-normalised coordinates φ = L ψ: ψ̈ = Σ ψ + Δ ψ̇.
    let sigma = l.transpose() * &s_e * &l;
    let delta = l.transpose() * &d_e * &l;
    let sigma_sym = 0.5 * (&sigma + sigma.transpose());
    let delta_sym = 0.5 * (&delta + delta.transpose());
    let tol_s = STIFFNESS_RTOL * model.scale * g_e.norm();
    let tol_d = STIFFNESS_RTOL * delta_sym.norm();
    let undamped = model.damping.iter().all(|&c| c == 0.0);
    // Δ is negative definite when every direction is damped: both contacts for r = 3
    // (each damps only its tangent rotations), either contact for parallel normals.
    let damped = if r == 2 {
        model.damping.iter().any(|&c| c > 0.0)
    } else {
        model.damping.iter().all(|&c| c > 0.0)
    };

    let companion = || {
        let mut c = DMatrix::zeros(2 * r, 2 * r);
        c.view_mut((0, r), (r, r)).fill_with_identity();
        c.view_mut((r, 0), (r, r)).copy_from(&sigma);
        c.view_mut((r, r), (r, r)).copy_from(&delta);
        c
    };

    let symmetric = (&sigma - sigma.transpose()).amax() <= tol_s;
    let mut result: Option<(Vec<Complex<f64>>, Stability, EigenMethod)> = None;
    if symmetric {
        let commutator = (&sigma_sym * &delta_sym - &delta_sym * &sigma_sym).amax();
        let commute = undamped
            || commutator
                <= STIFFNESS_RTOL * sigma_sym.norm() * delta_sym.norm() + tol_s * delta_sym.norm();
        if commute {
            let mix = if undamped || sigma_sym.norm() <= tol_s {
                if undamped {
                    sigma_sym.clone()
                } else {
                    delta_sym.clone()
                }
            } else {
                // An irrational weight so that Σ + ξΔ has the common eigenvectors with
                // distinct eigenvalues unless the modes are truly degenerate.
                &sigma_sym
                    + &delta_sym * (0.618_033_988_749_894_9 * sigma_sym.norm() / delta_sym.norm())
            };
            let v = SymmetricEigen::new(mix).eigenvectors;
            let mut roots = Vec::with_capacity(2 * r);
            let mut class = Stability::Stable;
            let mut ok = true;
            for k in 0..r {
                let vk = v.column(k);
                let sk = (vk.transpose() * &sigma_sym * vk)[(0, 0)];
                let dk = (vk.transpose() * &delta_sym * vk)[(0, 0)];
                let res_s = (&sigma_sym * vk - vk * sk).amax();
                let res_d = (&delta_sym * vk - vk * dk).amax();
                if res_s > 1e-9 * sigma_sym.norm() + tol_s
                    || res_d > 1e-9 * delta_sym.norm() + tol_d
                {
                    ok = false;
                    break;
                }
                let (pair, c) = modal_roots(snap(sk, tol_s), snap(dk.min(0.0), tol_d));
                roots.extend_from_slice(&pair);
                class = worst(class, c);
            }
            if ok {
                result = Some((roots, class, EigenMethod::Modal));
            }
        }
        if result.is_none() {
            // Thomson–Tait: with Δ ≤ 0 symmetric, a positive stiffness eigenvalue gives a
            // real positive λ, and Σ ≤ 0 gives Re λ ≤ 0 for every λ.
            let mu = SymmetricEigen::new(sigma_sym.clone())
                .eigenvalues
                .map(|m| snap(m, tol_s));
            let mut roots = schur_eigenvalues(companion())?;
            let class = if mu.iter().any(|&m| m > 0.0) {
                Stability::Unstable
            } else if mu.iter().any(|&m| m == 0.0) || undamped {
                Stability::Borderline
            } else if damped {
                Stability::Stable
            } else {
                let tol = CIRCULATORY_RTOL * (sigma.norm().sqrt() + delta.norm());
                if max_re(&roots) < -tol {
                    Stability::Stable
                } else {
                    Stability::Borderline
                }
            };
            if class != Stability::Unstable {
                // Rounding only: the theorem bounds every real part by 0.
                for z in roots.iter_mut() {
                    z.re = z.re.min(0.0);
                }
            }
            result = Some((roots, class, EigenMethod::Symmetric));
        }
    }
    let (mut roots, reduced, method) = match result {
        Some(x) => x,
        None => {
            let mut roots = schur_eigenvalues(companion())?;
            let tol = CIRCULATORY_RTOL * (sigma.norm().sqrt() + delta.norm());
            let m = max_re(&roots);
            let class = if m > tol {
                Stability::Unstable
            } else if m < -tol {
                Stability::Stable
            } else {
                Stability::Borderline
            };
            if class == Stability::Borderline {
                for z in roots.iter_mut() {
                    if z.re.abs() <= tol {
                        z.re = 0.0;
                    }
                }
            }
            (roots, class, EigenMethod::Circulatory)
        }
    };
    roots.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    let reduced_measure = max_re(&roots);
    let structural_zeros = 8 - 2 * r;
    let mut eigenvalues = vec![Complex::new(0.0, 0.0); structural_zeros];
    eigenvalues.extend(roots);
    let (stability, measure) = if reduced == Stability::Unstable {
        (Stability::Unstable, reduced_measure)
    } else {
        (Stability::Borderline, 0.0)
    };
    let manipulability = model
        .principal
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    Ok(MontanaReport {
        stability,
        measure,
        reduced,
        reduced_measure,
        manipulability,
        principal_relative_curvatures: model.principal,
        eigenvalues,
        structural_zeros,
        method,
    })
}

#[cfg(test)]
#[path = "montana_tests.rs"]
mod tests;
