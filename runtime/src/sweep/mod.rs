//! Task force areas from physics (the Karlsruhe paper §5, §7): a `forces A from
//! sweep …` area is the box of the fixtures' wrench on the object measured over
//! physics runs of a task whose initial body pose is offset inside a tolerance box.
//!
//! The samples are numbered and depend on the sweep alone ([`samples`]): the 2^d
//! corners of the box, then its centre, then the Halton sequence (bases 2, 3, 5, 7,
//! 11, 13 from index 1, no randomisation). Each run is independent and
//! deterministic (`run.rs`: one interpreter per sample, on any thread), and the
//! box is reduced in sample order ([`reduce`]), so the area is bit for bit the
//! same whatever the number of threads and however the samples are cut into
//! shards ([`Shard`], [`merge`]). A failed run is listed with its coded error; its
//! steps count toward the box only when the sweep says `failed = include` (by
//! default a failed run — a jammed peg, a dropped object — is a tolerance the task
//! does not meet, and the area is what the successful runs met).

mod run;

pub use run::{run_samples, sample_program};

use crate::interp::physics::EnvExtremes;
use dexl_lang::program::{ForceAreaId, Program, Sweep};
use dexl_lang::run_error::{RunCode, RunError};
use serde::{Deserialize, Serialize};

/// The wrench components in the order of every `[f64; 6]` here.
pub const COMPONENTS: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// Halton bases, one per axis.
const BASES: [u32; 6] = [2, 3, 5, 7, 11, 13];

/// The radical inverse of `i` in base `b`: the Halton coordinate in [0, 1).
fn radical_inverse(mut i: u64, b: u32) -> f64 {
    let b = u64::from(b);
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The offsets `[x, y, z, rx, ry, rz]` (m, rad) of every run of `sw`, numbered:
/// corners first (axis k at its upper end when bit k of the number is set), then
/// the centre of the box, then Halton points. Axes not swept stay at 0.
pub fn samples(sw: &Sweep) -> Vec<[f64; 6]> {
    let d = sw.axes.len();
    let corners = 1usize << d;
    let point = |u: &dyn Fn(usize) -> f64| {
        let mut o = [0.0; 6];
        for (k, a) in sw.axes.iter().enumerate() {
            o[a.axis.index()] = a.lo + u(k) * (a.hi - a.lo);
        }
        o
    };
    (0..sw.samples)
        .map(|i| {
            if i < corners {
                point(&|k| if i >> k & 1 == 1 { 1.0 } else { 0.0 })
            } else if i == corners {
                point(&|_| 0.5)
            } else {
                let h = (i - corners) as u64;
                point(&|k| radical_inverse(h, BASES[k]))
            }
        })
        .collect()
}

/// A coded error a run ended with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    /// The code (`dexl::run::off_plan`, …).
    pub code: String,
    /// What went wrong.
    pub message: String,
    /// Simulated time (s), when known.
    pub t: Option<f64>,
}

impl From<&RunError> for RunFailure {
    fn from(e: &RunError) -> Self {
        Self {
            code: e.code.as_str().to_string(),
            message: e.message.clone(),
            t: e.t,
        }
    }
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    /// The sample's number.
    pub index: usize,
    /// Its offset `[x, y, z, rx, ry, rz]` (m, rad).
    pub offset: [f64; 6],
    /// The fixtures' wrench over its steps; `None` when it measured no step.
    pub extremes: Option<EnvExtremes>,
    /// The error that ended it, if any.
    pub failure: Option<RunFailure>,
}

/// Which share of the samples a run takes: sample `i` belongs to shard `k` of `n`
/// (1-based) when `i mod n = k − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1 … n.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// The sample numbers of this shard among `total`.
    pub fn indices(self, total: usize) -> Vec<usize> {
        (0..total).filter(|i| i % self.n == self.k - 1).collect()
    }
}

/// The runs of one area's sweep (all of them, or one shard's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaRuns {
    /// The area's name.
    pub area: String,
    /// The sweep's number of samples.
    pub samples: usize,
    /// The sweep's margin.
    pub margin: f64,
    /// Whether failed runs' steps count toward the box (`failed = include`).
    #[serde(default)]
    pub count_failed: bool,
    /// The runs, in sample order.
    pub results: Vec<SampleResult>,
}

/// A sweep result file: the runs of every derived area of one script, or of one
/// shard of them (`dexl sweep --shard K/N`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRuns {
    /// The dexl version that ran them.
    pub dexl: String,
    /// The script's cache key ([`cache_key`]).
    pub key: String,
    /// The script's name as given.
    pub script: String,
    /// The share of the samples.
    pub shard: Shard,
    /// Per derived area, in the script's order.
    pub areas: Vec<AreaRuns>,
}

/// One bound of a derived area: its value and the run that set it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// The value with the margin (N or N·m).
    pub value: f64,
    /// The measured extreme before the margin.
    pub measured: f64,
    /// The sample that measured it.
    pub sample: usize,
    /// The time of its step (s).
    pub t: f64,
}

/// A derived force area: per component its bounds and the samples that set them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivedArea {
    /// The area's name.
    pub area: String,
    /// Per component (fx … mz) the lower and upper bound.
    pub bounds: [[Bound; 2]; 6],
    /// Runs.
    pub runs: usize,
    /// Steps measured over all runs.
    pub steps: usize,
    /// The runs that failed: their sample, offset and coded error.
    pub failed: Vec<(usize, [f64; 6], RunFailure)>,
}

impl DerivedArea {
    /// The bounds as a program's force area holds them: forces (N), moments (N·m).
    pub fn as_area(&self) -> ([[f64; 2]; 3], [[f64; 2]; 3]) {
        let b = |k: usize| [self.bounds[k][0].value, self.bounds[k][1].value];
        ([b(0), b(1), b(2)], [b(3), b(4), b(5)])
    }
}

/// Reduces the runs of one area to its box, in sample order: each bound is the
/// first run's extreme that no later run passes, widened by `margin` × the
/// component's range; failed runs are listed and count only with `count_failed`.
/// `Err` when no counted run measured a step.
pub fn reduce(runs: &AreaRuns) -> Result<DerivedArea, RunError> {
    let mut lo: [Option<Bound>; 6] = [None; 6];
    let mut hi: [Option<Bound>; 6] = [None; 6];
    let mut steps = 0;
    let mut failed = Vec::new();
    for r in &runs.results {
        if let Some(f) = &r.failure {
            failed.push((r.index, r.offset, f.clone()));
            if !runs.count_failed {
                continue;
            }
        }
        let Some(ex) = &r.extremes else { continue };
        steps += ex.steps;
        for k in 0..6 {
            let b = |v: f64, t: f64| Bound {
                value: v,
                measured: v,
                sample: r.index,
                t,
            };
            if lo[k].is_none_or(|l| ex.lo[k] < l.measured) {
                lo[k] = Some(b(ex.lo[k], ex.lo_t[k]));
            }
            if hi[k].is_none_or(|h| ex.hi[k] > h.measured) {
                hi[k] = Some(b(ex.hi[k], ex.hi_t[k]));
            }
        }
    }
    let mut bounds = [[Bound {
        value: 0.0,
        measured: 0.0,
        sample: 0,
        t: 0.0,
    }; 2]; 6];
    for k in 0..6 {
        let (Some(mut l), Some(mut h)) = (lo[k], hi[k]) else {
            return Err(RunError::new(
                RunCode::SweepEmpty,
                format!(
                    "no counted run of the sweep of `{}` measured a step ({} runs, {} failed)",
                    runs.area,
                    runs.results.len(),
                    failed.len()
                ),
                "see the failed runs (`failed = include` counts their steps)",
            ));
        };
        let w = runs.margin * (h.measured - l.measured);
        l.value = l.measured - w;
        h.value = h.measured + w;
        bounds[k] = [l, h];
    }
    Ok(DerivedArea {
        area: runs.area.clone(),
        bounds,
        runs: runs.results.len(),
        steps,
        failed,
    })
}

/// Combines shards into the runs of the whole sweep: the same script and dexl, the
/// same shard count, every shard once, every sample once.
pub fn merge(parts: &[SweepRuns]) -> Result<SweepRuns, RunError> {
    let err = |m: String, h: &str| Err(RunError::new(RunCode::SweepMerge, m, h));
    let Some(first) = parts.first() else {
        return err(
            "no parts to merge".into(),
            "name the files `dexl sweep --shard K/N` wrote",
        );
    };
    let n = first.shard.n;
    let mut seen = vec![false; n];
    for p in parts {
        if p.key != first.key || p.dexl != first.dexl {
            return err(
                format!(
                    "the parts come from different scripts or dexl versions ({} and {})",
                    first.script, p.script
                ),
                "merge the shards of one sweep of one script",
            );
        }
        if p.shard.n != n || p.shard.k == 0 || p.shard.k > n {
            return err(
                format!(
                    "a part is shard {}/{}, the first is of {n}",
                    p.shard.k, p.shard.n
                ),
                "merge the shards of one `--shard K/N` run, all with the same N",
            );
        }
        if std::mem::replace(&mut seen[p.shard.k - 1], true) {
            return err(
                format!("shard {}/{n} is given twice", p.shard.k),
                "name each shard's file once",
            );
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return err(
            format!("shard {}/{n} is missing", k + 1),
            "run every shard K of 1 … N before merging",
        );
    }
    let mut areas = Vec::new();
    for (ai, a) in first.areas.iter().enumerate() {
        let mut results: Vec<SampleResult> = Vec::with_capacity(a.samples);
        for p in parts {
            match p.areas.get(ai) {
                Some(pa) if pa.area == a.area && pa.samples == a.samples => {
                    results.extend(pa.results.iter().cloned())
                }
                _ => {
                    return err(
                        format!(
                            "shard {}/{n} lacks the runs of area `{}`",
                            p.shard.k, a.area
                        ),
                        "merge the shards of one sweep of one script",
                    )
                }
            }
        }
        results.sort_by_key(|r| r.index);
        if results.len() != a.samples || results.iter().enumerate().any(|(i, r)| r.index != i) {
            return err(
                format!(
                    "the shards hold {} runs of area `{}`, not its samples 0 … {}",
                    results.len(),
                    a.area,
                    a.samples.saturating_sub(1)
                ),
                "merge the shards of one sweep of one script",
            );
        }
        areas.push(AreaRuns {
            area: a.area.clone(),
            samples: a.samples,
            margin: a.margin,
            count_failed: a.count_failed,
            results,
        });
    }
    Ok(SweepRuns {
        dexl: first.dexl.clone(),
        key: first.key.clone(),
        script: first.script.clone(),
        shard: Shard::ALL,
        areas,
    })
}

/// The areas of `program` that sweeps derive, in the script's order.
pub fn swept_areas(program: &Program) -> Vec<ForceAreaId> {
    (0..program.force_areas.len())
        .filter(|i| program.force_areas[*i].sweep.is_some())
        .map(ForceAreaId::of)
        .collect()
}

/// The cache key of a script: FNV-1a (128 bit, as two 64-bit halves) of the dexl
/// version, the script's text and the names of the files it loads (the stdlib's
/// text is part of the version).
pub fn cache_key(program: &Program, text: &[u8], version: &str) -> String {
    let mut h = [0xcbf2_9ce4_8422_2325_u64, 0x6c62_272e_07bb_0142_u64];
    let mut feed = |bytes: &[u8]| {
        for b in bytes.iter().chain([&0u8]) {
            h[0] = (h[0] ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
            h[1] = (h[1] ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
            h[1] = h[1].rotate_left(5);
        }
    };
    feed(version.as_bytes());
    feed(text);
    for f in program.files.iter().skip(1) {
        feed(f.as_bytes());
    }
    format!("{:016x}{:016x}", h[0], h[1])
}

#[cfg(test)]
mod tests;

/// `program` for a pass that cannot run sweeps (`dexl check`'s feasibility pass):
/// moves and reports that plan `optimal over` an area still waiting for its sweep
/// plan with the minimal normal forces instead. Returns the names of those areas.
/// A program without such areas is shared, not copied.
pub fn without_pending(
    program: &std::sync::Arc<Program>,
) -> (std::sync::Arc<Program>, Vec<String>) {
    use dexl_lang::program::{ForceSpec, ReportKind, Statement};
    let pending: Vec<usize> = (0..program.force_areas.len())
        .filter(|i| program.force_areas[*i].pending())
        .collect();
    if pending.is_empty() {
        return (std::sync::Arc::clone(program), Vec::new());
    }
    let mut p = Program::clone(program);
    let is_pending = |f: &Option<ForceSpec>| matches!(f, Some(ForceSpec::OptimalOver { area, .. }) if pending.contains(&area.index()));
    for st in &mut p.statements {
        match st {
            Statement::Move(m) if is_pending(&m.force) => m.force = None,
            Statement::Report(r) => {
                if let ReportKind::Forces { method } = &mut r.kind {
                    if is_pending(method) {
                        *method = None;
                    }
                }
            }
            _ => {}
        }
    }
    let names = pending
        .iter()
        .map(|i| p.force_areas[*i].name.clone())
        .collect();
    (std::sync::Arc::new(p), names)
}
