//! The grasp-force problem set every GFO benchmark (and the peers' script under
//! `benches/peers/`) runs on: 1,000 seeded random 3-contact PF grasps, written
//! once to `benches/data/gfo_problems.json` (docs/performance.md states the
//! distribution). `tests/problem_set.rs` regenerates it and checks that the file
//! is what this generator gives (`DEXL_BLESS=1` rewrites it).

use dexl_runtime::contact::{Contact, ContactModel};
use dexl_runtime::grasp::{
    ContactLimits, GfoProblem, GripMatrix, MinNormalMethod, MinNormalSolver, TorqueLimit,
};
use dexl_runtime::math::Wrench;
use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

/// The file, relative to the repository.
pub const PATH: &str = "benches/data/gfo_problems.json";
/// Problems in the set.
pub const COUNT: usize = 1000;
/// The generator's seed.
pub const SEED: u64 = 2026;
/// Radius of the sphere the contacts lie on (m).
pub const RADIUS_M: f64 = 0.03;
/// The normal force bound of every contact (N).
pub const F_MAX_N: f64 = 10.0;

/// One contact: its point on the sphere (m), inward unit normal, friction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PfContact {
    pub point_m: [f64; 3],
    pub normal: [f64; 3],
    pub mu: f64,
}

/// One problem and the verdict dexl's reference solver (clarabel, exact cones) gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    pub contacts: Vec<PfContact>,
    /// External force on the object (N), object frame.
    pub force_n: [f64; 3],
    /// External moment about the sphere's centre (N·m).
    pub moment_n_m: [f64; 3],
    /// Whether `min_normal` has a solution (exact cones, 0 ≤ f_n ≤ [`F_MAX_N`]).
    pub feasible: bool,
    /// Σ f_n at the optimum (N), for a feasible problem.
    pub sum_normal_n: Option<f64>,
}

/// The set's file format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProblemSet {
    pub about: String,
    pub seed: u64,
    pub problems: Vec<Problem>,
}

/// SplitMix64 (Steele, Lea and Flood 2014): written out here so that the set
/// does not change with a random-number crate's version.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi): the top 53 bits.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// A uniformly random unit vector (z uniform in [-1, 1], azimuth uniform).
    pub fn direction(&mut self) -> Vector3<f64> {
        let z = self.uniform(-1.0, 1.0);
        let a = self.uniform(0.0, std::f64::consts::TAU);
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * a.cos(), r * a.sin(), z)
    }
}

/// The set, generated: per problem three contacts at latitude uniform in
/// [−30°, 30°] and longitude uniform in [0, 2π) on the sphere, normals pointing
/// to its centre, μ uniform in [0.3, 1]; the external force of magnitude uniform
/// in [0.2, 2] N and the moment of magnitude uniform in [0, 0.01] N·m, each
/// in a uniformly random direction. Feasible and infeasible problems are both
/// kept, with their verdict and optimum from clarabel solved afresh on each.
pub fn generate() -> ProblemSet {
    let mut rng = SplitMix64(SEED);
    let problems = (0..COUNT)
        .map(|_| {
            let contacts: Vec<PfContact> = (0..3)
                .map(|_| {
                    let lat = rng.uniform(-30f64.to_radians(), 30f64.to_radians());
                    let lon = rng.uniform(0.0, std::f64::consts::TAU);
                    let out = Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
                    PfContact {
                        point_m: (out * RADIUS_M).into(),
                        normal: (-out).into(),
                        mu: rng.uniform(0.3, 1.0),
                    }
                })
                .collect();
            let force: [f64; 3] = (rng.direction() * rng.uniform(0.2, 2.0)).into();
            let moment: [f64; 3] = (rng.direction() * rng.uniform(0.0, 0.01)).into();
            let mut p = Problem {
                contacts,
                force_n: force,
                moment_n_m: moment,
                feasible: false,
                sum_normal_n: None,
            };
            let g = Gfo::of(&p);
            // A fresh solver per problem: one kept through the set would make a
            // problem's stored answer depend on the problems before it.
            if let Ok(s) = MinNormalSolver::new(MinNormalMethod::Clarabel).solve(&g.problem()) {
                p.feasible = true;
                p.sum_normal_n = Some(s.objective);
            }
            p
        })
        .collect();
    ProblemSet {
        about: "dexl's GFO problem set: 1000 random 3-contact PF grasps on a 30 mm \
                sphere (docs/performance.md); generated by benches/common/problem_set.rs"
            .into(),
        seed: SEED,
        problems,
    }
}

impl ProblemSet {
    /// The file's text: JSON with one problem a line (diffs stay readable).
    pub fn to_text(&self) -> String {
        let head = serde_json::json!({ "about": self.about, "seed": self.seed });
        let head = serde_json::to_string(&head).expect("serialises");
        let lines: Vec<String> = self
            .problems
            .iter()
            .map(|p| serde_json::to_string(p).expect("serialises"))
            .collect();
        format!(
            "{},\n\"problems\": [\n{}\n]}}\n",
            head.trim_end_matches('}'),
            lines.join(",\n")
        )
    }
}

/// The set as stored.
pub fn load() -> ProblemSet {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(PATH);
    let text = std::fs::read_to_string(&path).expect("benches/data/gfo_problems.json");
    serde_json::from_str(&text).expect("the problem set parses")
}

/// A problem as dexl's solvers take it.
pub struct Gfo {
    pub contacts: Vec<Contact>,
    pub grip: GripMatrix,
    pub limits: Vec<ContactLimits>,
    pub wrench: Wrench,
}

impl Gfo {
    pub fn of(p: &Problem) -> Self {
        let contacts: Vec<Contact> = p
            .contacts
            .iter()
            .enumerate()
            .map(|(i, c)| {
                Contact::new(
                    format!("f{}", i + 1),
                    Vector3::from(c.point_m),
                    Vector3::from(c.normal),
                    ContactModel::PF,
                    c.mu,
                )
            })
            .collect();
        let grip = GripMatrix::new(&contacts);
        let limits = vec![
            ContactLimits {
                f_min: 0.0,
                f_max: F_MAX_N,
                torque: None,
            };
            contacts.len()
        ];
        let wrench = Wrench::new(Vector3::from(p.force_n), Vector3::from(p.moment_n_m));
        Self {
            contacts,
            grip,
            limits,
            wrench,
        }
    }

    pub fn problem(&self) -> GfoProblem<'_> {
        GfoProblem {
            contacts: &self.contacts,
            grip: &self.grip,
            limits: &self.limits,
            wrench: self.wrench,
        }
    }
}

/// Every problem of `set` with the joint-torque limits of [`torque_limits`].
pub fn torque_set(set: &ProblemSet) -> Vec<Gfo> {
    set.problems
        .iter()
        .map(|p| {
            let mut g = Gfo::of(p);
            g.limits = torque_limits(g.contacts.len());
            g
        })
        .collect()
}

/// The joint-torque variant of the set's limits: every finger gets a 3-joint
/// `J_iᵀ` (entries 0.05 sin(1.3 (3r + c + i)) + 0.03 δ_rc m, the fixture of
/// `benches/gfo.rs`) and |τ_j| ≤ [`TAU_MAX_N_M`], on top of 0 ≤ f_n ≤ [`F_MAX_N`].
pub fn torque_limits(contacts: usize) -> Vec<ContactLimits> {
    (0..contacts)
        .map(|i| ContactLimits {
            f_min: 0.0,
            f_max: F_MAX_N,
            torque: Some(TorqueLimit {
                jt: DMatrix::from_fn(3, 3, |r, c| {
                    0.05 * ((r * 3 + c + i) as f64 * 1.3).sin() + if r == c { 0.03 } else { 0.0 }
                }),
                tau_max: DVector::from_element(3, TAU_MAX_N_M),
            }),
        })
        .collect()
}

/// The joint torque bound of [`torque_limits`] (N·m).
pub const TAU_MAX_N_M: f64 = 0.08;
