//! Sweeps (`forces A from sweep …`): a known answer on the kinematic world's
//! stiffness model, the same area bit for bit from 1 and 2 threads and from 2
//! merged shards on rapier, and the cache of `dexl sweep` / `dexl run` (in a
//! temporary `DEXL_CACHE_DIR`, never the user's).

use dexl_lang::program::{Backend, ForceAreaId};
use dexl_runtime::sweep::{self, Shard};
use std::path::PathBuf;
use std::process::Command;

fn script() -> (PathBuf, String) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/sweep/press_ball.dex");
    let text = std::fs::read_to_string(&p).unwrap();
    (p, text)
}

fn program() -> dexl_lang::Program {
    let (p, text) = script();
    dexl_lang::check_source(&p.display().to_string(), &text).unwrap()
}

/// Known answer: on the kinematic world the table pushes back through the object
/// stiffness k = 0.2 N/mm in series with the fixture's 1e6 N/m. The ball's
/// bottom is 0.5 mm above the table's top; the task commands 0.8 mm down, so at
/// the highest table (z offset +0.5 mm, sample 1) the commanded pose lies 0.8 mm
/// under the top: fz = 0.8 mm · k_s with 1/k_s = 1/k + 1/k_env, 159.97 mN. At the
/// lowest (offset 0) it lies 0.3 mm under: 59.99 mN. The lower bound is the free
/// steps before contact, 0. Tolerance 1 mN (the compliance solve's residual).
#[test]
fn swept_bound_is_the_hand_computed_stiffness_force() {
    let mut p = program();
    let id = ForceAreaId::of(0);
    p.force_areas[0].sweep.as_mut().unwrap().backend = Backend::Kinematic;
    let runs = sweep::run_samples(&p, id, &Shard::ALL.indices(8), 1, None, &|_| {});
    assert!(runs.results.iter().all(|r| r.failure.is_none()), "{runs:?}");
    let d = sweep::reduce(&runs).unwrap();
    let k_s = 1.0 / (1.0 / 200.0 + 1.0 / 1e6);
    let [lo, hi] = d.bounds[2];
    assert!(
        (hi.value - 0.8e-3 * k_s).abs() < 1e-3,
        "fz high {}",
        hi.value
    );
    assert_eq!(hi.sample, 1, "the highest table sets the upper bound");
    assert!(lo.value.abs() < 1e-9, "fz low {}", lo.value);
    // Sample 0 (offset 0): its own largest fz is the smaller hand-computed force.
    let s0 = runs.results[0].extremes.as_ref().unwrap();
    assert!(
        (s0.hi[2] - 0.3e-3 * k_s).abs() < 1e-3,
        "sample 0 fz {}",
        s0.hi[2]
    );
    // A vertical push on a centred ball: no lateral force, no moment.
    for k in [0, 1, 3, 4, 5] {
        assert!(d.bounds[k][0].value.abs() < 1e-6 && d.bounds[k][1].value.abs() < 1e-6);
    }
}

/// Known answer on rapier: the table is rigid, so in equilibrium it pushes back
/// with the compliant move's stiffness alone, k = 0.2 N/mm times the depth of the
/// commanded pose under its top: 0.8 mm at the higher table (sample 1), 160 mN;
/// 0.55 mm at the lower (sample 0), 110 mN. Tolerance 5 mN (3 %); measured
/// 157.6 and 109.5 mN (the 1.5 % and 0.4 % short are not explained). No run
/// fails, nothing pushes sideways (|fx|, |fy| < 5 mN). Before the interpreter kept
/// the contacts where the tip model's balls hold the ball (they rolled in the plan
/// and the forces planned at the rolled points pushed up), the bound was 21 mN.
#[test]
fn on_rapier_the_swept_bound_is_the_stiffness_force() {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/sweep/press_ball_rapier.dex");
    let text = std::fs::read_to_string(&p).unwrap();
    let program = dexl_lang::check_source(&p.display().to_string(), &text).unwrap();
    let id = ForceAreaId::of(0);
    assert_eq!(
        program.force_areas[0].sweep.as_ref().unwrap().backend,
        Backend::Rapier
    );
    let runs = sweep::run_samples(&program, id, &Shard::ALL.indices(2), 1, None, &|_| {});
    assert!(runs.results.iter().all(|r| r.failure.is_none()), "{runs:?}");
    let d = sweep::reduce(&runs).unwrap();
    let [lo, hi] = d.bounds[2];
    assert!((hi.value - 0.160).abs() < 5e-3, "fz high {}", hi.value);
    assert_eq!(hi.sample, 1, "the higher table sets the upper bound");
    assert!(lo.value.abs() < 1e-9, "fz low {}", lo.value);
    let s0 = runs.results[0].extremes.as_ref().unwrap();
    assert!((s0.hi[2] - 0.110).abs() < 5e-3, "sample 0 fz {}", s0.hi[2]);
    for k in [0, 1] {
        assert!(
            d.bounds[k][0].value.abs() < 5e-3 && d.bounds[k][1].value.abs() < 5e-3,
            "sideways {:?}",
            d.bounds[k]
        );
    }
}

/// 8 samples on rapier: one thread, two threads, and shards 1/2 + 2/2 merged after
/// a round trip through their JSON files give the same runs and area, bit for bit.
#[test]
fn one_thread_two_threads_and_two_shards_agree_bit_for_bit() {
    let p = program();
    let id = ForceAreaId::of(0);
    let all = Shard::ALL.indices(8);
    let one = sweep::run_samples(&p, id, &all, 1, None, &|_| {});
    let two = sweep::run_samples(&p, id, &all, 2, None, &|_| {});
    let part = |k: usize| {
        let s = Shard { k, n: 2 };
        let runs = sweep::SweepRuns {
            dexl: "test".into(),
            key: "k".into(),
            script: "press_ball.dex".into(),
            shard: s,
            areas: vec![sweep::run_samples(&p, id, &s.indices(8), 2, None, &|_| {})],
        };
        serde_json::from_str::<sweep::SweepRuns>(&serde_json::to_string(&runs).unwrap()).unwrap()
    };
    let merged = sweep::merge(&[part(2), part(1)]).unwrap();
    let bits = |r: &sweep::AreaRuns| -> Vec<u64> {
        r.results
            .iter()
            .flat_map(|s| {
                let e = s.extremes.as_ref().expect("every run measures steps");
                e.lo.iter()
                    .chain(&e.hi)
                    .chain(&e.lo_t)
                    .chain(&e.hi_t)
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(bits(&one), bits(&merged.areas[0]));
    assert_eq!(one, two);
    assert_eq!(one, merged.areas[0]);
    let (a, b, c) = (
        sweep::reduce(&one).unwrap(),
        sweep::reduce(&two).unwrap(),
        sweep::reduce(&merged.areas[0]).unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(a, c);
    // The rapier runs touch the table: a positive push upwards.
    assert!(
        a.bounds[2][1].value > 0.05,
        "fz high {}",
        a.bounds[2][1].value
    );
}

fn dexl(args: &[&str], cache: &std::path::Path, cwd: &std::path::Path) -> (String, String, i32) {
    let out = Command::new(env!("CARGO_BIN_EXE_dexl"))
        .args(args)
        .env("DEXL_CACHE_DIR", cache)
        .env("NO_COLOR", "1")
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        out.status.code().unwrap_or(-1),
    )
}

/// The area lines of `dexl sweep`'s text (everything but the line saying where
/// the area came from).
fn area_lines(s: &str) -> Vec<String> {
    s.lines()
        .filter(|l| !l.contains("force area `"))
        .map(str::to_string)
        .collect()
}

/// `dexl sweep` runs and caches; `dexl run` then takes the area from the cache
/// and plans over it; `--resweep` runs again; shards merged give the same text.
#[test]
fn cli_caches_the_area_and_merges_shards() {
    let tmp = std::env::temp_dir().join(format!("dexl-sweep-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    let (path, text) = script();
    // A short sweep: 2 samples (the corners).
    let short = text.replace("samples = 8", "samples = 2");
    let file = tmp.join("press.dex");
    std::fs::write(&file, short).unwrap();
    let cache = tmp.join("cache");
    let f = file.to_str().unwrap();
    // Before the sweep, `check` plans the moves over the area with min_normal
    // and says so; once cached, it checks them over the cached area.
    let (_, err, code) = dexl(&["check", f], &cache, &tmp);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("checked with min_normal forces"), "{err}");
    let (full, err, code) = dexl(&["sweep", f], &cache, &tmp);
    assert_eq!(code, 0, "{err}");
    assert!(full.contains("swept now (2 runs"), "{full}");
    assert!(full.contains("fz in ["), "{full}");
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        1,
        "one cache entry"
    );
    let (_, err, code) = dexl(&["check", f], &cache, &tmp);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("min_normal"), "{err}");
    let (run, err, code) = dexl(&["run", f], &cache, &tmp);
    assert_eq!(code, 0, "{run}{err}");
    assert!(
        run.starts_with("force area `pressing` from the sweep cache (2 runs"),
        "{run}"
    );
    assert!(run.contains("ok after"), "{run}");
    let (again, _, code) = dexl(&["run", f, "--resweep", "--json"], &cache, &tmp);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&again).unwrap();
    assert_eq!(v["sweeps"][0]["source"], "swept");
    // The picture, from the cache: per component and swept axis (here z) each run
    // is a red and a blue point.
    let svg = tmp.join("press.svg");
    let (again, err, code) = dexl(&["sweep", f, "--plot", svg.to_str().unwrap()], &cache, &tmp);
    assert_eq!(code, 0, "{err}");
    assert!(again.contains("from the sweep cache"), "{again}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let circles = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .count();
    assert_eq!(circles, 6 * 2 * 2, "6 components, 2 runs, 2 points each");
    // Shards, merged: the same area.
    for k in ["1/2", "2/2"] {
        let (_, err, code) = dexl(&["sweep", f, "--shard", k], &cache, &tmp);
        assert_eq!(code, 0, "{err}");
    }
    let (merged, err, code) = dexl(
        &[
            "sweep",
            "merge",
            "press.sweep-1-of-2.json",
            "press.sweep-2-of-2.json",
        ],
        &cache,
        &tmp,
    );
    assert_eq!(code, 0, "{err}");
    assert!(merged.contains("merged from 2 shards"), "{merged}");
    assert_eq!(area_lines(&merged), area_lines(&full));
    // A shard missing: refused with its code.
    let (_, err, code) = dexl(&["sweep", "merge", "press.sweep-1-of-2.json"], &cache, &tmp);
    assert_eq!(code, 1);
    assert!(
        err.contains("dexl::sweep::merge") && err.contains("shard 2/2 is missing"),
        "{err}"
    );
    let _ = path;
    let _ = std::fs::remove_dir_all(&tmp);
}
