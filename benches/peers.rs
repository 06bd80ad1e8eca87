//! dexl's side of the peer comparison (docs/performance.md, `benches/peers/run.sh`):
//! solves every problem of the GFO problem set with dexl's `min_normal` (the
//! λ-space barrier, whose start proves most infeasible problems infeasible,
//! with its primal–dual and clarabel fallbacks) and with dexl's clarabel kept and
//! updated, `PASSES` times in order (never the same problem twice in a row),
//! and writes each problem's median time and answer to `target/peers/dexl.json`
//! for `benches/peers/peers.py`. It checks the answers against the set's
//! verdicts first: a bench asserts correctness, never a time.

use dexl_runtime::grasp::{GfoSolution, MinNormalMethod, MinNormalSolver};
use std::hint::black_box;
use std::time::Instant;

#[path = "common/problem_set.rs"]
#[allow(dead_code)]
mod problem_set;

const PASSES: usize = 5;

/// Per problem: the median time (s) and Σ f_n (`None`: no solution).
fn timed(method: MinNormalMethod, set: &[problem_set::Gfo]) -> (Vec<f64>, Vec<Option<f64>>) {
    let mut solver = MinNormalSolver::new(method);
    // One answer buffer for all problems, as a caller in a step loop keeps it
    // (`solve_into` reuses its vectors; `solve` would allocate a new answer).
    let mut out = GfoSolution::empty();
    let mut times = vec![Vec::with_capacity(PASSES); set.len()];
    let mut answers = vec![None; set.len()];
    for _ in 0..PASSES {
        for (i, g) in set.iter().enumerate() {
            let p = g.problem();
            let t0 = Instant::now();
            let r = black_box(solver.solve_into(black_box(&p), &mut out));
            times[i].push(t0.elapsed().as_secs_f64());
            answers[i] = r.ok().map(|()| out.objective);
        }
    }
    let medians = times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect();
    (medians, answers)
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs it too, once.
    let set = problem_set::load();
    let gfo: Vec<problem_set::Gfo> = set.problems.iter().map(problem_set::Gfo::of).collect();
    let mut methods = serde_json::Map::new();
    for (name, method) in [
        ("min_normal", MinNormalMethod::Auto),
        ("clarabel kept and updated", MinNormalMethod::Clarabel),
    ] {
        let (times, answers) = timed(method, &gfo);
        for (k, (a, p)) in answers.iter().zip(&set.problems).enumerate() {
            assert_eq!(a.is_some(), p.feasible, "{name}: verdict of problem {k}");
            if let (Some(a), Some(r)) = (a, p.sum_normal_n) {
                assert!(
                    (a - r).abs() <= 1e-6 * r.abs().max(1e-9),
                    "{name}: problem {k}"
                );
            }
        }
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        eprintln!(
            "dexl {name}: median {:.1} µs over {} problems",
            sorted[sorted.len() / 2] * 1e6,
            sorted.len()
        );
        methods.insert(
            name.to_string(),
            serde_json::json!({ "times_s": times, "objective": answers }),
        );
    }
    // With joint-torque limits (`problem_set::torque_limits`, the gfo bench's
    // fixture): Auto's medians, over the problems it solves and over all; not a
    // peer comparison (the peers' script has no torque limits).
    let torque = problem_set::torque_set(&set);
    let (t_times, t_answers) = timed(MinNormalMethod::Auto, &torque);
    let mut reference = MinNormalSolver::new(MinNormalMethod::Clarabel);
    for (k, (g, a)) in torque.iter().zip(&t_answers).enumerate() {
        let r = reference.solve(&g.problem()).ok().map(|s| s.objective);
        assert_eq!(
            a.is_some(),
            r.is_some(),
            "torque limits: verdict of problem {k}"
        );
        if let (Some(a), Some(r)) = (a, r) {
            assert!(
                (a - r).abs() <= 1e-6 * r.abs().max(1e-9),
                "torque limits: problem {k}: {a} against clarabel's {r}"
            );
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let solved: Vec<f64> = t_times
        .iter()
        .zip(&t_answers)
        .filter(|(_, a)| a.is_some())
        .map(|(t, _)| *t)
        .collect();
    eprintln!(
        "dexl min_normal + torque limits: median {:.1} µs over the {} problems it solves, {:.1} µs over all {}",
        median(solved.clone()) * 1e6,
        solved.len(),
        median(t_times.clone()) * 1e6,
        t_times.len()
    );
    // How many problems the primal–dual path alone gives no verified answer
    // for (`Auto` then falls back to clarabel): a feasible problem it does not
    // solve, or an infeasible one it does not prove infeasible.
    let mut pd = MinNormalSolver::new(MinNormalMethod::PrimalDual);
    let fallbacks = gfo
        .iter()
        .filter(|g| {
            !matches!(
                pd.solve(&g.problem()),
                Ok(_) | Err(dexl_runtime::grasp::GfoError::Infeasible { .. })
            )
        })
        .count();
    eprintln!(
        "min_normal: {fallbacks} of {} problems fall back to clarabel",
        gfo.len()
    );
    // How many infeasible problems the barrier's start proves infeasible by
    // the circumscribed pyramids' certificate (the rest go to the primal–dual
    // path's).
    let mut barrier = dexl_runtime::grasp::BarrierMinNormal::new();
    let infeasible = set.problems.iter().filter(|p| !p.feasible).count();
    let certified = gfo
        .iter()
        .filter(|g| {
            barrier.solve(&g.problem())
                == Err(dexl_runtime::grasp::barrier::BarrierFailure::Infeasible)
        })
        .count();
    eprintln!(
        "min_normal: {certified} of the {infeasible} infeasible problems certified by the circumscribed pyramids' LP"
    );
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/peers");
    std::fs::create_dir_all(&out).expect("target/peers");
    let doc = serde_json::json!({
        "passes": PASSES,
        "fallbacks": fallbacks,
        "certified": certified,
        "methods": methods
    });
    std::fs::write(out.join("dexl.json"), doc.to_string()).expect("writes dexl.json");
}
