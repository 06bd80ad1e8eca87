//! The sampled Styx loop of Murray 1989 §4 and App. B: a control loop (120 Hz) that
//! reads the quantised encoders, estimates X and Ẋ from them (backward
//! differences, as the `K (e − K_z e_last)` PD of App. B), evaluates the chosen
//! law with model terms held from the update loop (25 Hz: J_h, G⁺, M, M_h, C_h,
//! the squeeze line — §4 assumption 2), adds J_hᵀ f_N, and writes PWM torques
//! (quantised duty cycle, saturated at τ_max); the plant between samples is
//! integrated by RK4 at `substeps` internal steps per control period. The §4
//! experiment: a 5 cm circle at 0.5 Hz with K_p = ω_n², K_v = 2ζω_n, ω_n = 2.5 Hz,
//! ζ = 0.5.
//!
//! The update loop fires at the first control tick at or after each multiple of
//! its period (so every 4 or 5 ticks for 25 Hz / 120 Hz); the setpoint is read at
//! every control tick (`input_update(1)` in every control routine of App. B).

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3, Vector4};

use super::computed_torque::ComputedTorque;
use super::force_transform::ForceTransform;
use super::internal::{squeeze, InternalForce};
use super::joint::JointControl;
use super::model::{object_mass, Disc, PlanarPose, PlanarTwist, StyxFinger, TIP_RADIUS_M};
use super::natural::Natural;
use super::object::{grasp_pose, HandInObject};
use super::plant::{initial_joints, ContactForce, Plant};
use super::stiffness::Stiffness;
use super::StyxError;

/// The five controllers of Murray 1989 §3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// Individual joint control (eq. 3.4).
    Joint,
    /// Force transformation (eq. 3.6).
    ForceTransform,
    /// Generalised computed torque (eq. 3.7).
    ComputedTorque,
    /// Natural control (eq. 3.10).
    Natural,
    /// Stiffness control (eq. 3.11).
    Stiffness,
}

impl ControllerKind {
    /// All five, in the paper's order.
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::Joint,
        ControllerKind::ForceTransform,
        ControllerKind::ComputedTorque,
        ControllerKind::Natural,
        ControllerKind::Stiffness,
    ];

    /// The name used in scripts.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerKind::Joint => "joint",
            ControllerKind::ForceTransform => "force_transform",
            ControllerKind::ComputedTorque => "computed_torque",
            ControllerKind::Natural => "natural",
            ControllerKind::Stiffness => "stiffness",
        }
    }

    /// Parses a script name (`joint`, `force_transform`, `computed_torque`,
    /// `natural`, `stiffness`).
    pub fn parse(name: &str) -> Option<ControllerKind> {
        ControllerKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// How K_p, K_v enter the natural and stiffness laws (§4.1 / §4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainScaling {
    /// "Fixed gain": K_p = ω_n² I, K_v = 2ζω_n I used as forces per metre.
    Fixed,
    /// "Equivalent gain": scaled by the diagonal of M_h at the initial grasp.
    Equivalent,
}

/// Controller gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StyxGains {
    /// Closed-loop natural frequency ω_n (Hz).
    pub omega_n_hz: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// λ of the stiffness law (1/s).
    pub lambda: f64,
    /// Gain scaling of the natural and stiffness laws.
    pub scaling: GainScaling,
}

impl Default for StyxGains {
    /// §4.1: ω_n = 2.5 Hz, ζ = 0.5; λ = ζω_n (assumed); equivalent gains for the
    /// natural and stiffness laws (§4.2; fixed SI gains make their orientation
    /// loop unstable at 120 Hz, docs/math/styx.md).
    fn default() -> Self {
        StyxGains {
            omega_n_hz: 2.5,
            zeta: 0.5,
            lambda: 0.5 * 2.0 * PI * 2.5,
            scaling: GainScaling::Equivalent,
        }
    }
}

impl StyxGains {
    /// K_p = ω_n² (1/s²).
    pub fn kp(&self) -> f64 {
        (2.0 * PI * self.omega_n_hz).powi(2)
    }

    /// K_v = 2ζω_n (1/s).
    pub fn kv(&self) -> f64 {
        2.0 * self.zeta * 2.0 * PI * self.omega_n_hz
    }
}

/// Everything a Styx run needs: a plain struct the interpreter fills from a script.
#[derive(Debug, Clone, PartialEq)]
pub struct StyxConfig {
    /// The controller.
    pub controller: ControllerKind,
    /// The true object.
    pub object: Disc,
    /// The object radius the controller's model assumes (m): used by the joint
    /// controller's inverse kinematics.
    pub model_radius: f64,
    /// Gains.
    pub gains: StyxGains,
    /// Internal force choice (§3.6).
    pub internal: InternalForce,
    /// Friction coefficient of the fingertips on the object (slip detection).
    pub mu: f64,
    /// The initial object pose (the grasp starts at rest there).
    pub initial: PlanarPose,
    /// Control loop rate (Hz).
    pub control_hz: f64,
    /// Update loop rate (Hz).
    pub update_hz: f64,
    /// RK4 steps per control period.
    pub substeps: usize,
    /// Encoder counts per revolution (0 = no quantisation).
    pub encoder_counts: u32,
    /// PWM duty-cycle levels per direction (0 = continuous).
    pub pwm_levels: u32,
    /// Whether the laws cancel the velocity terms C θ̇, C_h (§4.3.3 drops them to
    /// run computed torque faster).
    pub nonlinear_terms: bool,
}

impl Default for StyxConfig {
    /// The §4 set-up as reconstructed (docs/math/styx.md): computed torque, the
    /// 2.5 cm, 50 g disc at (2.5, 18) cm, 120 Hz / 25 Hz, 2000 counts/rev, 100 PWM
    /// levels, μ = 0.8, 0.3 N squeeze, 4 RK4 steps per control period (converged:
    /// 4 and 10 steps agree to 1e-6 m on the §4 errors).
    fn default() -> Self {
        let object = Disc::experiment();
        StyxConfig {
            controller: ControllerKind::ComputedTorque,
            object,
            model_radius: object.radius,
            gains: StyxGains::default(),
            internal: InternalForce::default(),
            mu: 0.8,
            initial: CircleTrajectory::experiment().start(),
            control_hz: 120.0,
            update_hz: 25.0,
            substeps: 4,
            encoder_counts: 2000,
            pwm_levels: 100,
            nonlinear_terms: true,
        }
    }
}

impl StyxConfig {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), StyxError> {
        self.object.check()?;
        self.internal.check()?;
        let positive = [
            ("model object radius", self.model_radius),
            ("friction coefficient", self.mu),
            ("control rate", self.control_hz),
            ("update rate", self.update_hz),
            ("natural frequency", self.gains.omega_n_hz),
            ("damping ratio", self.gains.zeta),
            ("stiffness lambda", self.gains.lambda),
        ];
        for (what, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(StyxError::BadParameter { what, value });
            }
        }
        if self.substeps == 0 {
            return Err(StyxError::BadParameter {
                what: "RK4 substeps",
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// What the controller knows about the hand at a control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Encoder joint angles θ̂ (rad).
    pub q: [f64; 4],
    /// Backward-difference joint velocities (rad/s).
    pub qd: [f64; 4],
    /// Object pose from the fingertips.
    pub pose: PlanarPose,
    /// Backward-difference object velocity.
    pub twist: PlanarTwist,
}

/// The desired object motion X_d, Ẋ_d, Ẍ_d.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Desired {
    /// X_d.
    pub pose: PlanarPose,
    /// Ẋ_d.
    pub twist: PlanarTwist,
    /// Ẍ_d (as a twist of accelerations).
    pub accel: PlanarTwist,
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// e = X_d − X̂ (angle wrapped to (−π, π]) and ė = Ẋ_d − Ẋ̂.
pub fn tracking_errors(est: &Estimate, des: &Desired) -> (Vector3<f64>, Vector3<f64>) {
    let e = Vector3::new(
        des.pose.x - est.pose.x,
        des.pose.y - est.pose.y,
        wrap(des.pose.phi - est.pose.phi),
    );
    (e, des.twist.vector() - est.twist.vector())
}

/// The §4 trajectory: the object centre on a circle, started from rest with the
/// angular rate blended in over `ramp_s` (smoothstep), orientation held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleTrajectory {
    /// Centre of the circle (m).
    pub centre: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Ramp-in time (s); 0 starts at full speed.
    pub ramp_s: f64,
    /// The held orientation φ_d (rad).
    pub phi: f64,
}

impl CircleTrajectory {
    /// §4: diameter 5 cm, 0.5 Hz; centre (0, 18) cm and a 1 s ramp-in assumed.
    pub fn experiment() -> CircleTrajectory {
        CircleTrajectory {
            centre: [0.0, 0.18],
            radius: 0.025,
            freq_hz: 0.5,
            ramp_s: 1.0,
            phi: 0.0,
        }
    }

    /// The start of the circle, X_d(0).
    pub fn start(&self) -> PlanarPose {
        self.at(0.0).pose
    }

    /// X_d, Ẋ_d, Ẍ_d at time t.
    pub fn at(&self, t: f64) -> Desired {
        let w = 2.0 * PI * self.freq_hz;
        let (alpha, rate, acc) = if self.ramp_s > 0.0 && t < self.ramp_s {
            let u = t.max(0.0) / self.ramp_s;
            (
                w * self.ramp_s * (u.powi(3) - 0.5 * u.powi(4)),
                w * (3.0 * u * u - 2.0 * u.powi(3)),
                w * (6.0 * u - 6.0 * u * u) / self.ramp_s,
            )
        } else {
            let t0 = if self.ramp_s > 0.0 {
                0.5 * self.ramp_s
            } else {
                0.0
            };
            (w * (t - self.ramp_s.max(0.0) + t0), w, 0.0)
        };
        let (s, c) = alpha.sin_cos();
        let r = self.radius;
        Desired {
            pose: PlanarPose {
                x: self.centre[0] + r * c,
                y: self.centre[1] + r * s,
                phi: self.phi,
            },
            twist: PlanarTwist {
                vx: -r * rate * s,
                vy: r * rate * c,
                omega: 0.0,
            },
            accel: PlanarTwist {
                vx: -r * acc * s - r * rate * rate * c,
                vy: r * acc * c - r * rate * rate * s,
                omega: 0.0,
            },
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Law {
    Joint(JointControl),
    ForceTransform(ForceTransform),
    ComputedTorque(ComputedTorque),
    Natural(Natural),
    Stiffness(Stiffness),
}

/// One control tick's record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Time of the tick (s).
    pub t: f64,
    /// The desired motion at t.
    pub desired: Desired,
    /// The true object pose at t.
    pub object: PlanarPose,
    /// Angle of the true line from the left to the right fingertip (rad).
    pub line_angle: f64,
    /// The controller's estimate.
    pub estimate: Estimate,
    /// The applied joint torques (N m).
    pub tau: [f64; 4],
    /// Contact forces on the object (left, right) under those torques.
    pub forces: [ContactForce; 2],
    /// The contact forces the controller plans on the object (left, right): the
    /// forces the desired motion needs, G⁺ M_o Ẍ_d (eq. 2.30), plus the squeeze
    /// f_N (N).
    pub planned: [[f64; 2]; 2],
    /// Commanded squeeze s (N).
    pub squeeze_cmd: f64,
    /// Measured squeeze: half the difference of the contact forces along the
    /// true left-to-right line (N).
    pub squeeze: f64,
    /// Per contact: force outside the friction cone.
    pub slipping: [bool; 2],
    /// Whether any PWM output saturated.
    pub saturated: bool,
}

/// The Styx hand, its object and one controller, sampled as on the hardware.
#[derive(Debug, Clone)]
pub struct StyxSim {
    config: StyxConfig,
    plant: Plant,
    fingers: [StyxFinger; 2],
    model_object: Disc,
    law: Law,
    held: Option<HandInObject>,
    prev: Option<([f64; 4], PlanarPose)>,
    tau: [f64; 4],
    t: f64,
    next_update: f64,
}

impl StyxSim {
    /// A grasp of `config.object` at `config.initial`, at rest, with the controller
    /// of `config.controller`.
    pub fn new(config: StyxConfig) -> Result<StyxSim, StyxError> {
        config.check()?;
        let fingers = [StyxFinger::seed001(0), StyxFinger::seed001(1)];
        let plant = Plant::new(fingers, config.object, TIP_RADIUS_M, config.initial)?;
        let model_object = Disc {
            radius: config.model_radius,
            ..config.object
        };
        let (kp, kv) = (config.gains.kp(), config.gains.kv());
        let kp3 = Vector3::repeat(kp);
        let kv3 = Vector3::repeat(kv);
        let scaled = |k: Vector3<f64>| -> Result<Vector3<f64>, StyxError> {
            Ok(match config.gains.scaling {
                GainScaling::Fixed => k,
                GainScaling::Equivalent => {
                    let h = HandInObject::new(&fingers, &model_object, &plant.joints(), &[0.0; 4])?;
                    k.component_mul(&h.mh.diagonal())
                }
            })
        };
        let law = match config.controller {
            ControllerKind::Joint => Law::Joint(JointControl {
                fingers,
                model_radius: config.model_radius,
                tip_radius: TIP_RADIUS_M,
                kp,
                kv,
            }),
            ControllerKind::ForceTransform => Law::ForceTransform(ForceTransform {
                object: model_object,
                kp: kp3,
                kv: kv3,
            }),
            ControllerKind::ComputedTorque => {
                Law::ComputedTorque(ComputedTorque { kp: kp3, kv: kv3 })
            }
            ControllerKind::Natural => Law::Natural(Natural {
                kp: scaled(kp3)?,
                kv: scaled(kv3)?,
            }),
            ControllerKind::Stiffness => Law::Stiffness(Stiffness {
                kp: scaled(kp3)?,
                kv: scaled(kv3)?,
                lambda: config.gains.lambda,
            }),
        };
        Ok(StyxSim {
            config,
            plant,
            fingers,
            model_object,
            law,
            held: None,
            prev: None,
            tau: [0.0; 4],
            t: 0.0,
            next_update: 0.0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &StyxConfig {
        &self.config
    }

    /// The simulated plant (true state).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The control period (s).
    pub fn control_period(&self) -> f64 {
        1.0 / self.config.control_hz
    }

    /// The joint angles the encoders read now (rad).
    pub fn encoder_joints(&self) -> [f64; 4] {
        self.quantise(self.plant.joints())
    }

    /// The torques applied over the last control period.
    pub fn applied_torques(&self) -> [f64; 4] {
        self.tau
    }

    fn quantise(&self, q: [f64; 4]) -> [f64; 4] {
        if self.config.encoder_counts == 0 {
            return q;
        }
        let step = 2.0 * PI / f64::from(self.config.encoder_counts);
        q.map(|x| (x / step).round() * step)
    }

    fn estimate(&mut self) -> Estimate {
        let q = self.quantise(self.plant.joints());
        let pose = grasp_pose(&self.fingers, &q);
        let rate = self.config.control_hz;
        let (qd, twist) = match self.prev {
            Some((q0, p0)) => (
                [0, 1, 2, 3].map(|k| (q[k] - q0[k]) * rate),
                PlanarTwist {
                    vx: (pose.x - p0.x) * rate,
                    vy: (pose.y - p0.y) * rate,
                    omega: wrap(pose.phi - p0.phi) * rate,
                },
            ),
            None => ([0.0; 4], PlanarTwist::default()),
        };
        self.prev = Some((q, pose));
        Estimate { q, qd, pose, twist }
    }

    fn pwm(&self, tau: &Vector4<f64>) -> ([f64; 4], bool) {
        let mut out = [0.0; 4];
        let mut saturated = false;
        for k in 0..4 {
            let max = self.fingers[k / 2].tau_max;
            let mut duty = tau[k] / max;
            if duty.abs() > 1.0 {
                saturated = true;
                duty = duty.signum();
            }
            if self.config.pwm_levels > 0 {
                let n = f64::from(self.config.pwm_levels);
                duty = (duty * n).round() / n;
            }
            out[k] = duty * max;
        }
        (out, saturated)
    }

    /// One control period: estimate, (update,) control law, f_N, PWM, then the plant
    /// is integrated to the next tick. `desired` gives X_d, Ẋ_d, Ẍ_d at this tick.
    pub fn tick(&mut self, desired: &Desired) -> Result<TickRecord, StyxError> {
        let est = self.estimate();
        let period = self.control_period();
        if self.held.is_none() || self.t >= self.next_update - 1e-9 {
            let mut held = HandInObject::new(&self.fingers, &self.model_object, &est.q, &est.qd)?;
            if !self.config.nonlinear_terms {
                held.ch = Matrix3::zeros();
                held.c_qdot = Vector4::zeros();
            }
            self.held = Some(held);
            self.next_update += 1.0 / self.config.update_hz;
        }
        // Set just above (or on the first tick).
        let held = self.held.as_ref().ok_or(StyxError::Singular {
            what: "no model terms",
        })?;
        let tau_track = match &self.law {
            Law::Joint(l) => l.torque(held, &est, desired)?,
            Law::ForceTransform(l) => l.torque(held, &est, desired),
            Law::ComputedTorque(l) => l.torque(held, &est, desired),
            Law::Natural(l) => l.torque(held, &est, desired),
            Law::Stiffness(l) => l.torque(held, &est, desired),
        };
        // The contact forces the motion needs (eq. 2.30 with f_N = 0): G⁺ M_o Ẍ_d.
        let fc = held.g_pinv * (object_mass(&self.model_object) * desired.accel.vector());
        let s = self.config.internal.magnitude(&fc, held.line);
        let f_n = squeeze(s, held.line);
        let planned = fc + f_n;
        let tau_total = tau_track + held.jh.transpose() * f_n;
        let (tau, saturated) = self.pwm(&tau_total);
        self.tau = tau;
        let forces = self.plant.contact_forces(&tau)?;
        let q = self.plant.joints();
        let pl = self.fingers[0].tip([q[0], q[1]]);
        let pr = self.fingers[1].tip([q[2], q[3]]);
        let (dx, dy) = (pr[0] - pl[0], pr[1] - pl[1]);
        let d = dx.hypot(dy);
        let e = [dx / d, dy / d];
        let along = |f: &ContactForce| f.force[0] * e[0] + f.force[1] * e[1];
        let record = TickRecord {
            t: self.t,
            desired: *desired,
            object: self.plant.object_pose(),
            line_angle: dy.atan2(dx),
            estimate: est,
            tau,
            forces,
            planned: [[planned[0], planned[1]], [planned[2], planned[3]]],
            squeeze_cmd: s,
            squeeze: 0.5 * (along(&forces[0]) - along(&forces[1])),
            slipping: [
                forces[0].slips(self.config.mu),
                forces[1].slips(self.config.mu),
            ],
            saturated,
        };
        let h = period / self.config.substeps as f64;
        for _ in 0..self.config.substeps {
            self.plant.step(&tau, h)?;
        }
        self.t += period;
        Ok(record)
    }

    /// The contact forces in the current state under the last applied torques.
    pub fn contact_forces(&self) -> Result<[ContactForce; 2], StyxError> {
        self.plant.contact_forces(&self.tau)
    }

    /// The joint angles a grasp of radius `radius` at `pose` would have (the
    /// working configuration).
    pub fn grasp_joints(radius: f64, pose: &PlanarPose) -> Result<[f64; 4], StyxError> {
        let fingers = [StyxFinger::seed001(0), StyxFinger::seed001(1)];
        initial_joints(&fingers, radius + TIP_RADIUS_M, pose)
    }
}

/// Errors of one run of the §4 experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResult {
    /// The controller.
    pub controller: ControllerKind,
    /// Control ticks measured.
    pub ticks: usize,
    /// RMS distance of the true object centre from X_d (m).
    pub rms_position_m: f64,
    /// Largest such distance (m).
    pub max_position_m: f64,
    /// RMS distance of the controllers' estimate (fingertip midpoint, from the
    /// encoders) from X_d (m): what the paper's encoder plots show.
    pub rms_estimate_m: f64,
    /// Largest such distance (m).
    pub max_estimate_m: f64,
    /// RMS error of the grasp line angle from φ_d (rad).
    pub rms_orientation_rad: f64,
    /// Largest such error (rad).
    pub max_orientation_rad: f64,
    /// RMS of (measured − commanded) squeeze (N).
    pub rms_internal_n: f64,
    /// Largest |measured − commanded| squeeze (N).
    pub max_internal_n: f64,
    /// Ticks with a contact force outside its friction cone.
    pub slip_ticks: usize,
    /// Ticks with a saturated PWM output.
    pub saturated_ticks: usize,
    /// Largest violation of the contact constraints over the run (m).
    pub max_constraint_error_m: f64,
}

/// Runs the §4 circle with `config` (its `initial` pose is replaced by the start
/// of the circle) for `duration` s and measures the errors over
/// `[measure_from, duration]`.
pub fn circle_experiment(
    config: &StyxConfig,
    circle: &CircleTrajectory,
    duration: f64,
    measure_from: f64,
) -> Result<ExperimentResult, StyxError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(StyxError::BadParameter {
            what: "experiment duration",
            value: duration,
        });
    }
    if !(measure_from.is_finite() && measure_from >= 0.0 && measure_from < duration) {
        return Err(StyxError::BadParameter {
            what: "start of the measured window",
            value: measure_from,
        });
    }
    for (what, value) in [
        ("circle radius", circle.radius),
        ("circle frequency", circle.freq_hz),
        ("circle ramp time", circle.ramp_s),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(StyxError::BadParameter { what, value });
        }
    }
    let mut cfg = config.clone();
    cfg.initial = circle.start();
    let mut sim = StyxSim::new(cfg)?;
    let mut out = ExperimentResult {
        controller: config.controller,
        ticks: 0,
        rms_position_m: 0.0,
        max_position_m: 0.0,
        rms_estimate_m: 0.0,
        max_estimate_m: 0.0,
        rms_orientation_rad: 0.0,
        max_orientation_rad: 0.0,
        rms_internal_n: 0.0,
        max_internal_n: 0.0,
        slip_ticks: 0,
        saturated_ticks: 0,
        max_constraint_error_m: 0.0,
    };
    let (mut sp, mut so, mut si, mut se) = (0.0, 0.0, 0.0, 0.0);
    while sim.time() < duration - 1e-9 {
        let des = circle.at(sim.time());
        let rec = sim.tick(&des)?;
        out.max_constraint_error_m = out
            .max_constraint_error_m
            .max(sim.plant().constraint_error());
        if rec.t < measure_from - 1e-9 {
            continue;
        }
        let ep = (rec.object.x - des.pose.x).hypot(rec.object.y - des.pose.y);
        let ee = (rec.estimate.pose.x - des.pose.x).hypot(rec.estimate.pose.y - des.pose.y);
        se += ee * ee;
        out.max_estimate_m = out.max_estimate_m.max(ee);
        let eo = wrap(rec.line_angle - des.pose.phi).abs();
        let ei = (rec.squeeze - rec.squeeze_cmd).abs();
        sp += ep * ep;
        so += eo * eo;
        si += ei * ei;
        out.max_position_m = out.max_position_m.max(ep);
        out.max_orientation_rad = out.max_orientation_rad.max(eo);
        out.max_internal_n = out.max_internal_n.max(ei);
        out.slip_ticks += usize::from(rec.slipping.iter().any(|&s| s));
        out.saturated_ticks += usize::from(rec.saturated);
        out.ticks += 1;
    }
    let n = out.ticks.max(1) as f64;
    out.rms_position_m = (sp / n).sqrt();
    out.rms_orientation_rad = (so / n).sqrt();
    out.rms_estimate_m = (se / n).sqrt();
    out.rms_internal_n = (si / n).sqrt();
    Ok(out)
}
