//! The simulated Styx: both fingers (App. A.2 Lagrangian dynamics) and the disc
//! (eq. 2.35), coupled by rolling contacts of the fingertip discs (radius r_f) on
//! the object (radius r) — the contact model §4 approximates by point contacts.
//!
//! Coordinates `q = (θ_11, θ_12, θ_21, θ_22, x, y, φ)`. Per finger i, with
//! `d_i = p_i(θ_i) − c`, `ρ_i = |d_i|`, `n_i = d_i/ρ_i`, `t_i = k × n_i`, `β_i` the
//! direction of `d_i` and `ψ_i = −(θ_i1 + θ_i2)` the fingertip's rotation, two
//! holonomic constraints: contact `h_n = ρ_i − (r + r_f) = 0` and rolling
//! `h_r = r (β_i − φ) + r_f (β_i − ψ_i) − k_i = 0` (equal arc lengths; its
//! derivative is "no relative tangential velocity at the contact point").
//! The constrained Lagrange equations `M q̈ = Q + Aᵀ λ`, `A q̈ + Ȧ q̇ = 0` are
//! solved for λ through the 4×4 Schur complement `A M⁻¹ Aᵀ` (Cholesky);
//! λ gives the normal and tangential contact forces. RK4 with a projection back
//! onto the constraints (positions and velocities, in the M⁻¹ metric) after every
//! step keeps the fingertips on the disc to round-off.

// Small dense matrix arithmetic on fixed arrays reads best with index loops.
#![allow(clippy::needless_range_loop)]

use super::model::{Disc, PlanarPose, PlanarTwist, StyxFinger};
use super::StyxError;
use crate::contact::ContactModel;

/// Number of generalised coordinates.
pub const NQ: usize = 7;

/// Positions and velocities of the hand and object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// q = (θ_11, θ_12, θ_21, θ_22, x, y, φ).
    pub q: [f64; NQ],
    /// q̇.
    pub v: [f64; NQ],
}

/// The contact force of one finger on the object, from the constraint multipliers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Force on the object in the hand plane (N).
    pub force: [f64; 2],
    /// Normal component, positive when pushing into the object (N).
    pub normal: f64,
    /// Tangential component along k × n (N).
    pub tangential: f64,
    /// Contact point on the object (m).
    pub point: [f64; 2],
}

impl ContactForce {
    /// Whether the force is outside the friction cone |f_t| ≤ μ f_n (or pulls): a
    /// planar PF contact, its components `(f_t, 0, f_n)` in the contact frame.
    pub fn slips(&self, mu: f64) -> bool {
        self.normal <= 0.0
            || ContactModel::PF.friction_margin(&[self.tangential, 0.0, self.normal], mu) < 0.0
    }
}

/// The constrained two-finger + disc system.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    /// The fingers (left, right).
    pub fingers: [StyxFinger; 2],
    /// The object.
    pub disc: Disc,
    /// Fingertip radius r_f (m).
    pub tip_radius: f64,
    /// Rolling constants k_i and reference directions β_i0 (from the initial grasp).
    roll: [(f64, [f64; 2], f64); 2],
    /// The state.
    pub state: PlantState,
}

struct Rows {
    a: [[f64; NQ]; 4],
    h: [f64; 4],
    bias: [f64; 4],
    minv: [[[f64; 2]; 2]; 2],
    coriolis: [f64; 4],
}

/// Solves S x = b for a symmetric positive definite 4×4 S (Cholesky).
fn chol4(s: &[[f64; 4]; 4], b: &[f64; 4]) -> Option<[f64; 4]> {
    let mut l = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..=i {
            let mut sum = s[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum.is_nan() || sum <= 0.0 {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0; 4];
    for i in 0..4 {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0; 4];
    for i in (0..4).rev() {
        let mut sum = y[i];
        for k in i + 1..4 {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

impl Plant {
    /// A grasp of `disc` at `pose` (at rest), the fingertips touching it at
    /// `c ∓ (r + r_f)(cos φ, sin φ)`, fingers in the working configuration.
    pub fn new(
        fingers: [StyxFinger; 2],
        disc: Disc,
        tip_radius: f64,
        pose: PlanarPose,
    ) -> Result<Plant, StyxError> {
        disc.check()?;
        let q = initial_joints(&fingers, disc.radius + tip_radius, &pose)?;
        let mut plant = Plant {
            fingers,
            disc,
            tip_radius,
            roll: [(0.0, [1.0, 0.0], 0.0); 2],
            state: PlantState {
                q: [q[0], q[1], q[2], q[3], pose.x, pose.y, pose.phi],
                v: [0.0; NQ],
            },
        };
        for i in 0..2 {
            let p = fingers[i].tip([q[2 * i], q[2 * i + 1]]);
            let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
            let rho = dx.hypot(dy);
            let n0 = [dx / rho, dy / rho];
            let beta0 = dy.atan2(dx);
            let psi = -(q[2 * i] + q[2 * i + 1]);
            let k = disc.radius * (beta0 - pose.phi) + tip_radius * (beta0 - psi);
            plant.roll[i] = (k, n0, beta0);
        }
        Ok(plant)
    }

    /// Sets the velocities to the admissible q̇ closest to `v` (M-norm projection
    /// onto A q̇ = 0).
    pub fn set_velocity(&mut self, v: [f64; NQ]) -> Result<(), StyxError> {
        self.state.v = v;
        self.project().ok_or(StyxError::Singular {
            what: "contact constraints (A M⁻¹ Aᵀ)",
        })
    }

    /// Joint positions θ.
    pub fn joints(&self) -> [f64; 4] {
        let q = &self.state.q;
        [q[0], q[1], q[2], q[3]]
    }

    /// Joint velocities θ̇.
    pub fn joint_velocities(&self) -> [f64; 4] {
        let v = &self.state.v;
        [v[0], v[1], v[2], v[3]]
    }

    /// The object pose (true centre and rotation of the disc).
    pub fn object_pose(&self) -> PlanarPose {
        let q = &self.state.q;
        PlanarPose {
            x: q[4],
            y: q[5],
            phi: q[6],
        }
    }

    /// The object velocity.
    pub fn object_twist(&self) -> PlanarTwist {
        let v = &self.state.v;
        PlanarTwist {
            vx: v[4],
            vy: v[5],
            omega: v[6],
        }
    }

    /// Constraint rows, their velocity-product terms, M⁻¹ blocks and C θ̇ at (q, q̇),
    /// with every sine and cosine evaluated once; `with_h` also evaluates h(q).
    fn rows(&self, q: &[f64; NQ], v: &[f64; NQ], with_h: bool) -> Rows {
        let (r, rf) = (self.disc.radius, self.tip_radius);
        let big_r = r + rf;
        let mut out = Rows {
            a: [[0.0; NQ]; 4],
            h: [0.0; 4],
            bias: [0.0; 4],
            minv: [[[0.0; 2]; 2]; 2],
            coriolis: [0.0; 4],
        };
        for i in 0..2 {
            let f = &self.fingers[i];
            let (q1, q2) = (q[2 * i], q[2 * i + 1]);
            let (v1, v2) = (v[2 * i], v[2 * i + 1]);
            let (s1, c1) = q1.sin_cos();
            let (s12, c12) = (q1 + q2).sin_cos();
            let (s2, c2) = q2.sin_cos();
            let p = [f.base_x + f.l1 * s1 + f.l2 * s12, f.l1 * c1 + f.l2 * c12];
            let j = [
                [f.l1 * c1 + f.l2 * c12, f.l2 * c12],
                [-f.l1 * s1 - f.l2 * s12, -f.l2 * s12],
            ];
            let w12 = v1 + v2;
            let jd = [
                -f.l1 * s1 * v1 * v1 - f.l2 * s12 * w12 * w12,
                -f.l1 * c1 * v1 * v1 - f.l2 * c12 * w12 * w12,
            ];
            // App. A.2: M and C θ̇.
            let m12 = f.b1 + 0.5 * f.b2 * c2;
            let (m11, m22) = (f.a1 + f.b1 + f.b2 * c2, f.a2 + f.b1);
            let det = m11 * m22 - m12 * m12;
            out.minv[i] = [[m22 / det, -m12 / det], [-m12 / det, m11 / det]];
            out.coriolis[2 * i] = f.b2 * s2 * (-0.5 * v2 * v2 - v1 * v2);
            out.coriolis[2 * i + 1] = 0.5 * f.b2 * s2 * v1 * v1;
            let (dx, dy) = (p[0] - q[4], p[1] - q[5]);
            let rho = dx.hypot(dy);
            let n = [dx / rho, dy / rho];
            let t = [-n[1], n[0]];
            let pv = [j[0][0] * v1 + j[0][1] * v2, j[1][0] * v1 + j[1][1] * v2];
            let u = [pv[0] - v[4], pv[1] - v[5]];
            let (un, ut) = (n[0] * u[0] + n[1] * u[1], t[0] * u[0] + t[1] * u[1]);
            let (rn, rr) = (2 * i, 2 * i + 1);
            if with_h {
                let (k, n0, beta0) = self.roll[i];
                let beta = beta0 + (n0[0] * dy - n0[1] * dx).atan2(n0[0] * dx + n0[1] * dy);
                let psi = -(q1 + q2);
                out.h[rn] = rho - big_r;
                out.h[rr] = r * (beta - q[6]) + rf * (beta - psi) - k;
            }
            let s = big_r / rho;
            for c in 0..2 {
                out.a[rn][2 * i + c] = n[0] * j[0][c] + n[1] * j[1][c];
                out.a[rr][2 * i + c] = s * (t[0] * j[0][c] + t[1] * j[1][c]) + rf;
            }
            out.a[rn][4] = -n[0];
            out.a[rn][5] = -n[1];
            out.a[rr][4] = -s * t[0];
            out.a[rr][5] = -s * t[1];
            out.a[rr][6] = -r;
            out.bias[rn] = n[0] * jd[0] + n[1] * jd[1] + ut * ut / rho;
            out.bias[rr] = s * (t[0] * jd[0] + t[1] * jd[1] - 2.0 * un * ut / rho);
        }
        out
    }

    /// M⁻¹ applied to a generalised vector, with the finger blocks of `rows`.
    fn minv(&self, rows: &Rows, x: &[f64; NQ]) -> [f64; NQ] {
        let mut y = [0.0; NQ];
        for (i, mi) in rows.minv.iter().enumerate() {
            y[2 * i] = mi[0][0] * x[2 * i] + mi[0][1] * x[2 * i + 1];
            y[2 * i + 1] = mi[1][0] * x[2 * i] + mi[1][1] * x[2 * i + 1];
        }
        y[4] = x[4] / self.disc.mass;
        y[5] = x[5] / self.disc.mass;
        y[6] = x[6] / self.disc.inertia;
        y
    }

    /// Y = M⁻¹ Aᵀ (columns) and S = A M⁻¹ Aᵀ.
    fn schur(&self, rows: &Rows) -> ([[f64; NQ]; 4], [[f64; 4]; 4]) {
        let a = &rows.a;
        let mut y = [[0.0; NQ]; 4];
        for k in 0..4 {
            y[k] = self.minv(rows, &a[k]);
        }
        let mut s = [[0.0; 4]; 4];
        for r in 0..4 {
            for c in r..4 {
                let v: f64 = (0..NQ).map(|m| a[r][m] * y[c][m]).sum();
                s[r][c] = v;
                s[c][r] = v;
            }
        }
        (y, s)
    }

    /// Accelerations and multipliers under joint torques τ.
    fn accel(&self, q: &[f64; NQ], v: &[f64; NQ], tau: &[f64; 4]) -> Option<([f64; NQ], [f64; 4])> {
        let rows = self.rows(q, v, false);
        let mut force = [0.0; NQ];
        for k in 0..4 {
            force[k] = tau[k] - rows.coriolis[k];
        }
        let free = self.minv(&rows, &force);
        let (y, s) = self.schur(&rows);
        let mut rhs = [0.0; 4];
        for k in 0..4 {
            rhs[k] = -rows.bias[k] - (0..NQ).map(|m| rows.a[k][m] * free[m]).sum::<f64>();
        }
        let lambda = chol4(&s, &rhs)?;
        let mut acc = free;
        for k in 0..4 {
            for m in 0..NQ {
                acc[m] += y[k][m] * lambda[k];
            }
        }
        Some((acc, lambda))
    }

    /// The contact forces of both fingers on the object under torques τ in the
    /// current state.
    pub fn contact_forces(&self, tau: &[f64; 4]) -> Result<[ContactForce; 2], StyxError> {
        let (q, v) = (&self.state.q, &self.state.v);
        let (_, lambda) = self.accel(q, v, tau).ok_or(StyxError::Singular {
            what: "contact constraints (A M⁻¹ Aᵀ)",
        })?;
        let big_r = self.disc.radius + self.tip_radius;
        let mut out = [ContactForce::default(); 2];
        for i in 0..2 {
            let p = self.fingers[i].tip([q[2 * i], q[2 * i + 1]]);
            let (dx, dy) = (p[0] - q[4], p[1] - q[5]);
            let rho = dx.hypot(dy);
            let n = [dx / rho, dy / rho];
            let t = [-n[1], n[0]];
            let (ln, lr) = (lambda[2 * i], lambda[2 * i + 1] * big_r / rho);
            out[i] = ContactForce {
                force: [-ln * n[0] - lr * t[0], -ln * n[1] - lr * t[1]],
                normal: ln,
                tangential: -lr,
                point: [
                    q[4] + self.disc.radius * n[0],
                    q[5] + self.disc.radius * n[1],
                ],
            };
        }
        Ok(out)
    }

    /// Kinetic energy ½ q̇ᵀ M q̇ (J).
    pub fn kinetic_energy(&self) -> f64 {
        let (q, v) = (&self.state.q, &self.state.v);
        let mut e = 0.5 * self.disc.mass * (v[4] * v[4] + v[5] * v[5])
            + 0.5 * self.disc.inertia * v[6] * v[6];
        for i in 0..2 {
            let m = self.fingers[i].mass([q[2 * i], q[2 * i + 1]]);
            let (a, b) = (v[2 * i], v[2 * i + 1]);
            e += 0.5 * (m[0][0] * a * a + 2.0 * m[0][1] * a * b + m[1][1] * b * b);
        }
        e
    }

    /// The largest constraint violation: (contact distance, rolling arc) in m.
    pub fn constraint_error(&self) -> f64 {
        let rows = self.rows(&self.state.q, &self.state.v, true);
        rows.h.iter().fold(0.0f64, |m, h| m.max(h.abs()))
    }

    /// The constraint velocity A q̇ (m/s), largest magnitude.
    pub fn constraint_velocity_error(&self) -> f64 {
        let rows = self.rows(&self.state.q, &self.state.v, false);
        rows.a
            .iter()
            .map(|row| {
                row.iter()
                    .zip(&self.state.v)
                    .map(|(a, v)| a * v)
                    .sum::<f64>()
            })
            .fold(0.0f64, |m, x| m.max(x.abs()))
    }

    fn deriv(&self, x: &PlantState, tau: &[f64; 4]) -> Option<PlantState> {
        let (acc, _) = self.accel(&x.q, &x.v, tau)?;
        Some(PlantState { q: x.v, v: acc })
    }

    /// One RK4 step of length `h` under constant torques τ, then projection onto
    /// the constraints.
    pub fn step(&mut self, tau: &[f64; 4], h: f64) -> Result<(), StyxError> {
        let x0 = self.state;
        let add = |a: &PlantState, k: &PlantState, s: f64| {
            let mut o = *a;
            for m in 0..NQ {
                o.q[m] += s * k.q[m];
                o.v[m] += s * k.v[m];
            }
            o
        };
        let fail = StyxError::Singular {
            what: "contact constraints (A M⁻¹ Aᵀ)",
        };
        let k1 = self.deriv(&x0, tau).ok_or(fail.clone())?;
        let k2 = self
            .deriv(&add(&x0, &k1, 0.5 * h), tau)
            .ok_or(fail.clone())?;
        let k3 = self
            .deriv(&add(&x0, &k2, 0.5 * h), tau)
            .ok_or(fail.clone())?;
        let k4 = self.deriv(&add(&x0, &k3, h), tau).ok_or(fail.clone())?;
        let mut x = x0;
        for m in 0..NQ {
            x.q[m] += h / 6.0 * (k1.q[m] + 2.0 * k2.q[m] + 2.0 * k3.q[m] + k4.q[m]);
            x.v[m] += h / 6.0 * (k1.v[m] + 2.0 * k2.v[m] + 2.0 * k3.v[m] + k4.v[m]);
        }
        if !x.q.iter().chain(&x.v).all(|z| z.is_finite()) {
            return Err(StyxError::Diverged);
        }
        self.state = x;
        self.project().ok_or(fail)
    }

    /// Projects the state onto h = 0 and A q̇ = 0 (minimum M-norm corrections; one
    /// Gauss–Newton step for the positions, whose drift per step is tiny).
    fn project(&mut self) -> Option<()> {
        let rows = self.rows(&self.state.q, &self.state.v, true);
        let (y, s) = self.schur(&rows);
        let mu = chol4(&s, &rows.h)?;
        for k in 0..4 {
            for m in 0..NQ {
                self.state.q[m] -= y[k][m] * mu[k];
            }
        }
        let rows = self.rows(&self.state.q, &self.state.v, false);
        let (y, s) = self.schur(&rows);
        let mut av = [0.0; 4];
        for k in 0..4 {
            av[k] = (0..NQ).map(|m| rows.a[k][m] * self.state.v[m]).sum();
        }
        let mu = chol4(&s, &av)?;
        for k in 0..4 {
            for m in 0..NQ {
                self.state.v[m] -= y[k][m] * mu[k];
            }
        }
        Some(())
    }
}

/// Joint angles placing the fingertip centres at `c ∓ ρ (cos φ, sin φ)`.
pub fn initial_joints(
    fingers: &[StyxFinger; 2],
    rho: f64,
    pose: &PlanarPose,
) -> Result<[f64; 4], StyxError> {
    let (s, c) = pose.phi.sin_cos();
    let l = fingers[0].inverse(0, [pose.x - rho * c, pose.y - rho * s])?;
    let r = fingers[1].inverse(1, [pose.x + rho * c, pose.y + rho * s])?;
    Ok([l[0], l[1], r[0], r[1]])
}
