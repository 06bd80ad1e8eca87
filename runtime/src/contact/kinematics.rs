//! Montana's contact equations (Montana §3 eqs. (2)–(3) in their global form with
//! metric and torsion, Montana 1988 [13]; the Karlsruhe paper §3.3): how the contact
//! coordinates (η_f, η_o, ψ) of a fingertip on an object move under a relative twist.
//!
//! Symbols kept from the paper: η_f, η_o the chart coordinates of the contact on the
//! fingertip and on the object, ψ the contact angle between their x-axes, K_f, K_o
//! curvature forms, T_f, T_o torsion forms, M_f, M_o metrics, R_ψ, K̃_o = R_ψ K_o R_ψ,
//! the relative curvature K_f + K̃_o, (v, ω) the relative twist in the contact frame.
//!
//! Frames. L_f is the fingertip's Gauss frame at η_f (z = outward normal of the
//! fingertip = Montana's local reference frame, Montana Definition 1). The object's
//! Gauss frame at η_o has x_o = cos ψ x_f − sin ψ y_f, y_o = −sin ψ x_f − cos ψ y_f,
//! n_o = −n_f, i.e. its axes in L_f are the columns of R_ψ (3×3: diag block R_ψ, −1).
//!
//! Equations, with (v, ω) = **the fingertip's twist relative to the object** in L_f
//! (Montana's "obj1 relative to obj2", obj1 = fingertip), v_z = 0:
//!
//! ```text
//! M_f η̇_f = (K_f + K̃_o)⁻¹ ([−ω_y, ω_x]ᵀ − K̃_o [v_x, v_y]ᵀ)
//! M_o η̇_o = R_ψ (K_f + K̃_o)⁻¹ ([−ω_y, ω_x]ᵀ + K_f [v_x, v_y]ᵀ)
//! ψ̇      = ω_z + T_f M_f η̇_f + T_o M_o η̇_o
//! ```
//!
//! docs/design.md §4 states the same formula with (v, ω) = the *object's* twist relative to
//! the fingertip; derived from the constraint (docs/math/contact_kinematics.md) that
//! is the negative of Montana's twist, so [`contact_rates`] takes the object's
//! relative twist (the quantity the interpreter has) and negates it before
//! [`montana_rates`]. The finite-difference tests differentiate the constraint itself.
//!
//! Also here: the contact frames as poses, the contact angle from two frames, and
//! [`project`], which puts (η_f, η_o, ψ) back onto the contact constraint (tip point =
//! object point, normals opposite) for a given relative pose.

use nalgebra::{Matrix2, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector2};
use nalgebra::{Vector3, Vector4};
use std::f64::consts::PI;
use std::fmt;

use crate::geometry::{Coords, GeometryError, LocalGeometry, Surface};
use crate::math::{Pose, Twist};

/// Contact coordinates of one finger: (η_f, η_o, ψ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactState {
    /// Chart coordinates on the fingertip surface.
    pub eta_f: Coords,
    /// Chart coordinates on the object surface.
    pub eta_o: Coords,
    /// Contact angle ψ (rad) between the x-axes of the two Gauss frames.
    pub psi: f64,
}

/// Time derivatives (η̇_f, η̇_o, ψ̇).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactRates {
    /// η̇_f.
    pub eta_f: Vector2<f64>,
    /// η̇_o.
    pub eta_o: Vector2<f64>,
    /// ψ̇ (rad/s).
    pub psi: f64,
}

impl ContactState {
    /// `self + h · rate`.
    pub fn advanced(&self, rate: &ContactRates, h: f64) -> Self {
        Self {
            eta_f: self.eta_f + rate.eta_f * h,
            eta_o: self.eta_o + rate.eta_o * h,
            psi: self.psi + rate.psi * h,
        }
    }
}

/// Errors of the contact kinematics; `finger` is the finger's index in the step.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ContactError {
    /// A surface chart failed (singular point, contact left its patch).
    Geometry {
        /// Finger index.
        finger: usize,
        /// What the chart reported.
        source: GeometryError,
    },
    /// K_f + K̃_o is singular (e.g. flat on flat): rolling is undetermined.
    RelativeCurvatureSingular {
        /// Finger index.
        finger: usize,
        /// det(K_f + K̃_o) (1/m²).
        det: f64,
    },
    /// The projection onto the contact constraint did not converge.
    ProjectionFailed {
        /// Finger index.
        finger: usize,
        /// Remaining tangential residual (m).
        residual: f64,
    },
    /// The fingertip coupling (I + [r]× A) of [`crate::contact::TipConstraint::Coupled`] is singular.
    CouplingSingular {
        /// Finger index.
        finger: usize,
        /// Its determinant.
        det: f64,
    },
    /// The slices of fingers, states and outputs differ in length.
    LengthMismatch {
        /// Number of fingers.
        fingers: usize,
        /// Number of states.
        states: usize,
        /// Number of output slots.
        outputs: usize,
    },
}

impl ContactError {
    /// The index of the finger the error is about, if any.
    pub fn finger(&self) -> Option<usize> {
        match self {
            Self::Geometry { finger, .. }
            | Self::RelativeCurvatureSingular { finger, .. }
            | Self::ProjectionFailed { finger, .. }
            | Self::CouplingSingular { finger, .. } => Some(*finger),
            Self::LengthMismatch { .. } => None,
        }
    }

    /// The same error attributed to finger `i`.
    pub fn at_finger(self, i: usize) -> Self {
        match self {
            Self::Geometry { source, .. } => Self::Geometry { finger: i, source },
            Self::RelativeCurvatureSingular { det, .. } => {
                Self::RelativeCurvatureSingular { finger: i, det }
            }
            Self::ProjectionFailed { residual, .. } => Self::ProjectionFailed {
                finger: i,
                residual,
            },
            Self::CouplingSingular { det, .. } => Self::CouplingSingular { finger: i, det },
            e @ Self::LengthMismatch { .. } => e,
        }
    }
}

impl fmt::Display for ContactError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Geometry { finger, source } => write!(f, "finger {finger}: {source}"),
            Self::RelativeCurvatureSingular { finger, det } => write!(
                f,
                "finger {finger}: relative curvature K_f + K̃_o is singular (det {det:.3e} 1/m²); rolling is undetermined"
            ),
            Self::ProjectionFailed { finger, residual } => write!(
                f,
                "finger {finger}: projection onto the contact did not converge (residual {residual:.3e} m)"
            ),
            Self::CouplingSingular { finger, det } => write!(
                f,
                "finger {finger}: fingertip velocity coupling is singular (det {det:.3e})"
            ),
            Self::LengthMismatch {
                fingers,
                states,
                outputs,
            } => write!(
                f,
                "{fingers} fingers but {states} contact states and {outputs} output slots"
            ),
        }
    }
}

impl std::error::Error for ContactError {}

pub(crate) fn geo(source: GeometryError) -> ContactError {
    ContactError::Geometry { finger: 0, source }
}

/// R_ψ = [[cos ψ, −sin ψ], [−sin ψ, −cos ψ]] (symmetric, R_ψ² = I).
pub fn r_psi(psi: f64) -> Matrix2<f64> {
    let (s, c) = psi.sin_cos();
    Matrix2::new(c, -s, -s, -c)
}

/// The object's Gauss-frame axes expressed in L_f: diag(R_ψ, −1) (symmetric, involutive).
pub fn r_psi3(psi: f64) -> Matrix3<f64> {
    r_psi3_sc(psi.sin_cos())
}

/// [`r_psi3`] from `(sin ψ, cos ψ)`.
pub(crate) fn r_psi3_sc((s, c): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, -s, -c, 0.0, 0.0, 0.0, -1.0)
}

/// Solves `M x = b` for an upper-triangular metric M.
fn solve_metric(m: &Matrix2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let y = b.y / m[(1, 1)];
    Vector2::new((b.x - m[(0, 1)] * y) / m[(0, 0)], y)
}

/// Montana's contact equations with his sign convention: (v_xy, ω) is the
/// **fingertip's** twist relative to the object in L_f (see the module doc).
pub fn montana_rates(
    gf: &LocalGeometry,
    go: &LocalGeometry,
    psi: f64,
    v: &Vector2<f64>,
    w: &Vector3<f64>,
) -> Result<ContactRates, ContactError> {
    montana_rates_r(gf, go, &r_psi(psi), v, w)
}

/// [`montana_rates`] with R_ψ already evaluated.
pub(crate) fn montana_rates_r(
    gf: &LocalGeometry,
    go: &LocalGeometry,
    r: &Matrix2<f64>,
    v: &Vector2<f64>,
    w: &Vector3<f64>,
) -> Result<ContactRates, ContactError> {
    let r = *r;
    let ko = r * go.curvature * r;
    let kr = gf.curvature + ko;
    let det = kr.determinant();
    let scale = kr.norm_squared();
    // NaN curvatures fail here too.
    if det.abs() <= 1e-12 * scale || det.is_nan() {
        return Err(ContactError::RelativeCurvatureSingular { finger: 0, det });
    }
    let kinv = Matrix2::new(kr[(1, 1)], -kr[(0, 1)], -kr[(1, 0)], kr[(0, 0)]) * (1.0 / det);
    let wv = Vector2::new(-w.y, w.x);
    let sf = kinv * (wv - ko * v); // M_f η̇_f
    let so = r * kinv * (wv + gf.curvature * v); // M_o η̇_o
    Ok(ContactRates {
        eta_f: solve_metric(&gf.metric, &sf),
        eta_o: solve_metric(&go.metric, &so),
        psi: w.z + (gf.torsion * sf)[0] + (go.torsion * so)[0],
    })
}

/// Contact rates for the **object's** twist relative to the fingertip, `rel`, in L_f
/// axes: `rel.angular` = ω_object − ω_tip, `rel.linear` = velocity of the object's
/// material point at the contact minus the fingertip's (its z part, v_z, must be 0
/// for the bodies to stay in contact and is ignored here; its x, y parts are the
/// sliding velocity).
pub fn contact_rates<F: Surface + ?Sized, O: Surface + ?Sized>(
    tip: &F,
    object: &O,
    state: &ContactState,
    rel: &Twist,
) -> Result<ContactRates, ContactError> {
    let gf = tip.geometry(&state.eta_f).map_err(geo)?;
    let go = object.geometry(&state.eta_o).map_err(geo)?;
    montana_rates(
        &gf,
        &go,
        state.psi,
        &Vector2::new(-rel.linear.x, -rel.linear.y),
        &(-rel.angular),
    )
}

/// `frame_from_lf`: the pose of L_f (fingertip Gauss frame at η_f) in fingertip coordinates.
pub fn tip_contact_frame(gf: &LocalGeometry) -> Pose {
    pose_from(gf.point, gf.frame)
}

/// The pose of L_f in object coordinates, built from the object side: origin c_o(η_o),
/// axes [x_o y_o n_o] diag(R_ψ, −1).
pub fn object_contact_frame(go: &LocalGeometry, psi: f64) -> Pose {
    pose_from(go.point, go.frame * r_psi3(psi))
}

/// A pose from a point and a rotation matrix whose columns are orthonormal.
pub fn pose_from(p: Vector3<f64>, r: Matrix3<f64>) -> Pose {
    Pose::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = crate::math::rem_euclid(a + PI, 2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

/// The contact angle ψ from the fingertip's frame axes `rf` and the object's `ro`
/// (both as columns in one common frame): cos ψ = x_f·x_o, sin ψ = −y_f·x_o.
pub fn contact_angle(rf: &Matrix3<f64>, ro: &Matrix3<f64>) -> f64 {
    let xo = ro.column(0);
    (-rf.column(1).dot(&xo)).atan2(rf.column(0).dot(&xo))
}

/// The result of [`project`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Contact coordinates on the constraint.
    pub state: ContactState,
    /// Signed separation along the fingertip normal (m): > 0 apart, < 0 overlapping.
    /// The relative pose alone decides it; 0 for consistent poses.
    pub gap: f64,
    /// |tip point − object point| after projection (m) = |gap| up to rounding.
    pub residual: f64,
}

/// Projects contact coordinates onto the contact constraint for the relative pose
/// `tip_from_object`: solves for (η_f, η_o) with the normals opposite and the points
/// on one normal line (Newton from `guess`), then recomputes ψ from the frames.
pub fn project<F: Surface + ?Sized, O: Surface + ?Sized>(
    tip: &F,
    object: &O,
    tip_from_object: &Pose,
    guess: &ContactState,
) -> Result<Projection, ContactError> {
    let rot = tip_from_object.rotation.to_rotation_matrix().into_inner();
    let p = tip_from_object.translation.vector;
    let eval =
        |z: &Vector4<f64>| -> Result<(Vector4<f64>, LocalGeometry, LocalGeometry), ContactError> {
            let gf = tip.geometry(&Coords::new(z[0], z[1])).map_err(geo)?;
            let go = object.geometry(&Coords::new(z[2], z[3])).map_err(geo)?;
            let m = rot * go.normal();
            let d = p + rot * go.point - gf.point;
            let (x, y) = (gf.x(), gf.y());
            Ok((
                Vector4::new(x.dot(&m), y.dot(&m), x.dot(&d), y.dot(&d)),
                gf,
                go,
            ))
        };
    let mut z = Vector4::new(guess.eta_f.x, guess.eta_f.y, guess.eta_o.x, guess.eta_o.y);
    let scale = {
        let gf = tip.geometry(&guess.eta_f).map_err(geo)?;
        gf.metric.norm().max(1e-9)
    };
    let mut last = f64::INFINITY;
    for _ in 0..30 {
        let (f, _, _) = eval(&z)?;
        // Unit-consistent residual: normal mismatch × size + tangential offset.
        let res = (f[0].hypot(f[1])) * scale + f[2].hypot(f[3]);
        if res < 1e-15 * scale.max(1.0) || (res >= last && res < 1e-12) {
            break;
        }
        last = res;
        let mut jac = Matrix4::zeros();
        for k in 0..4 {
            let h = 1e-7 * (1.0 + z[k].abs());
            let mut zp = z;
            let mut zm = z;
            zp[k] += h;
            zm[k] -= h;
            let col = (eval(&zp)?.0 - eval(&zm)?.0) / (2.0 * h);
            jac.set_column(k, &col);
        }
        let Some(step) = jac.lu().solve(&f) else {
            return Err(ContactError::ProjectionFailed {
                finger: 0,
                residual: res,
            });
        };
        z -= step;
    }
    let (f, gf, go) = eval(&z)?;
    let tangential = f[2].hypot(f[3]);
    let normal_mis = f[0].hypot(f[1]);
    if tangential > 1e-10 || normal_mis > 1e-9 {
        return Err(ContactError::ProjectionFailed {
            finger: 0,
            residual: tangential.max(normal_mis * scale),
        });
    }
    let d = p + rot * go.point - gf.point;
    let psi = contact_angle(&gf.frame, &(rot * go.frame));
    Ok(Projection {
        state: ContactState {
            eta_f: tip.domain().wrap(&Coords::new(z[0], z[1])),
            eta_o: object.domain().wrap(&Coords::new(z[2], z[3])),
            psi,
        },
        gap: gf.normal().dot(&d),
        residual: d.norm(),
    })
}

/// The contact state of a fingertip touching an object at the given poses (world):
/// a guess from the inverse charts (object point nearest the tip origin, tip point
/// nearest that), then [`project`]. For setting up a grasp before the first step.
pub fn initial_contact<F: Surface + ?Sized, O: Surface + ?Sized>(
    tip: &F,
    object: &O,
    tip_pose: &Pose,
    object_pose: &Pose,
) -> Result<Projection, ContactError> {
    let tip_from_object = tip_pose.inverse() * object_pose;
    let origin_in_obj = tip_from_object.inverse_transform_point(&nalgebra::Point3::origin());
    let eta_o = object.coordinates(&origin_in_obj.coords).map_err(geo)?;
    let po = tip_from_object * nalgebra::Point3::from(object.point(&eta_o));
    let eta_f = tip.coordinates(&po.coords).map_err(geo)?;
    project(
        tip,
        object,
        &tip_from_object,
        &ContactState {
            eta_f,
            eta_o,
            psi: 0.0,
        },
    )
}
