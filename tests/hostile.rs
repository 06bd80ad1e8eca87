//! Hostile input in the normal suite: the example and golden scripts mutated —
//! byte flips, token deletion and duplication, extreme numbers, unit swaps,
//! truncation, deep nesting, long lines — through `check` (with its feasibility
//! pass) and `run`, each under a step budget. Every mutant must end without a
//! panic, and every refusal must carry a registered `dexl::` code. The mutants
//! come from a fixed seed, so a failure reproduces; the test prints the mutant.

use dexl_lang::diag::is_known;
use dexl_lang::program::Backend;
use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{Interpreter, RunOptions, Session};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// Steps one mutant may take in each of the feasibility pass and the run.
const STEP_BUDGET: usize = 60;
/// Mutants per corpus script.
const MUTANTS_PER_SCRIPT: usize = 3;

/// xorshift64*: a small reproducible generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn corpus() -> Vec<(PathBuf, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in [
        "examples",
        "tests/scripts/ok",
        "tests/scripts/err",
        "tests/scripts/run",
    ] {
        let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = rd
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "dex"))
            .collect();
        files.sort();
        for f in files {
            if let Ok(b) = std::fs::read(&f) {
                out.push((f, b));
            }
        }
    }
    out
}

const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1e-320",
    "2147483648",
    "1e160",
    "9999999999999999999999",
    "0.0000000001",
    "-1",
];
const UNITS: &[&str] = &[
    "mm", "m", "N", "mN", "deg", "rad", "s", "ms", "kg", "g", "N/mm",
];

fn tokens(s: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut i = 0;
    while i < s.len() {
        if s[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        while i < s.len() && !s[i].is_ascii_whitespace() {
            i += 1;
        }
        v.push((start, i));
    }
    v
}

/// One mutation of `src`, and its name.
fn mutate(src: &[u8], rng: &mut Rng) -> (&'static str, Vec<u8>) {
    let mut s = src.to_vec();
    let toks = tokens(&s);
    let pick = |rng: &mut Rng| toks[rng.below(toks.len())];
    match rng.below(9) {
        0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(s.len());
                if let Some(b) = s.get_mut(i) {
                    *b = (rng.next() & 0xff) as u8;
                }
            }
            ("byte flips", s)
        }
        1 if !toks.is_empty() => {
            let (a, b) = pick(rng);
            s.drain(a..b);
            ("token deletion", s)
        }
        2 if !toks.is_empty() => {
            let (a, b) = pick(rng);
            let t = s[a..b].to_vec();
            let mut ins = vec![b' '];
            ins.extend(t);
            s.splice(b..b, ins);
            ("token duplication", s)
        }
        3 => {
            let nums: Vec<_> = toks
                .iter()
                .filter(|(a, _)| s[*a].is_ascii_digit() || s[*a] == b'(' || s[*a] == b'-')
                .copied()
                .collect();
            let Some(&(a, b)) = nums.get(rng.below(nums.len().max(1))) else {
                return ("unchanged", s);
            };
            let text = String::from_utf8_lossy(&s[a..b]).to_string();
            let lead = text.find(|c: char| c.is_ascii_digit()).unwrap_or(0);
            let end = text[lead..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                .map_or(text.len(), |i| lead + i);
            let x = EXTREMES[rng.below(EXTREMES.len())];
            s.splice(a + lead..a + end, x.bytes());
            ("extreme number", s)
        }
        4 => {
            let us: Vec<_> = toks
                .iter()
                .filter(|(a, b)| {
                    let t = String::from_utf8_lossy(&s[*a..*b]);
                    let t = t.trim_end_matches([',', ')', '}']);
                    UNITS.contains(&t)
                })
                .copied()
                .collect();
            let Some(&(a, _)) = us.get(rng.below(us.len().max(1))) else {
                return ("unchanged", s);
            };
            let len = s[a..]
                .iter()
                .position(|c| !(c.is_ascii_alphabetic() || *c == b'/'))
                .unwrap_or(s.len() - a);
            let u = UNITS[rng.below(UNITS.len())];
            s.splice(a..a + len, u.bytes());
            ("unit swap", s)
        }
        5 => {
            s.truncate(rng.below(s.len() + 1));
            ("truncation", s)
        }
        6 => {
            // Brackets and repeats nested past the limits, and a chain of calls.
            let mut out = Vec::new();
            let depth = 20 + rng.below(30);
            match rng.below(3) {
                0 => {
                    out.extend(b"let x = ");
                    out.extend(std::iter::repeat_n(b'(', depth));
                    out.extend(b"1 mm");
                    out.extend(std::iter::repeat_n(b')', depth));
                    out.push(b'\n');
                }
                1 => {
                    for _ in 0..depth {
                        out.extend(b"repeat 2 {\n");
                    }
                    out.extend(b"let y = 1 mm\n");
                    out.extend(std::iter::repeat_n(b'}', depth));
                    out.push(b'\n');
                }
                _ => {
                    out.extend(b"task c0() {\n    let z = 1 mm\n}\n");
                    for i in 1..depth {
                        out.extend(
                            format!("task c{i}() {{\n    c{}()\n    c{}()\n}}\n", i - 1, i - 1)
                                .bytes(),
                        );
                    }
                    out.extend(format!("c{}()\n", depth - 1).bytes());
                }
            }
            s.extend(out);
            ("deep nesting", s)
        }
        7 => {
            // The whole script on one line, or one line of 70,000 bytes.
            if rng.below(2) == 0 {
                for b in s.iter_mut() {
                    if *b == b'\n' {
                        *b = b' ';
                    }
                }
                ("one long line", s)
            } else {
                let at = toks.get(rng.below(toks.len().max(1))).map_or(0, |t| t.1);
                let filler: Vec<u8> = std::iter::repeat_n(b"x1 ".iter().copied(), 23_400)
                    .flatten()
                    .collect();
                s.splice(at..at, filler);
                ("long line", s)
            }
        }
        _ => {
            // Two mutations.
            let (_, once) = mutate(src, rng);
            let (_, twice) = mutate(&once, rng);
            ("two mutations", twice)
        }
    }
}

/// Checks and runs one mutant; `Err` says what was wrong.
fn exercise(bytes: &[u8]) -> Result<(), String> {
    let checked = catch_unwind(AssertUnwindSafe(|| {
        dexl_lang::check_bytes("mutant.dex", bytes)
    }))
    .map_err(|_| "check panicked".to_string())?;
    let program = match checked {
        Err(d) => {
            if d.is_empty() {
                return Err("check refused with no diagnostic".into());
            }
            if let Some(c) = d.codes().into_iter().find(|c| !is_known(c)) {
                return Err(format!("unregistered code {c}"));
            }
            let text = catch_unwind(AssertUnwindSafe(|| d.render()))
                .map_err(|_| "rendering the diagnostics panicked".to_string())?;
            if !text.contains("dexl::") {
                return Err(format!("diagnostics without a code:\n{text}"));
            }
            return Ok(());
        }
        Ok(p) => p,
    };
    // `dexl check`'s feasibility pass, then `dexl run`, each under the budget.
    let feasible = catch_unwind(AssertUnwindSafe(|| {
        Interpreter::new(
            program,
            RunOptions {
                backend: Some(Backend::Kinematic),
                feasibility_only: true,
                max_steps: Some(STEP_BUDGET),
                ..RunOptions::default()
            },
        )
        .run(&mut NullSink)
    }))
    .map_err(|_| "the feasibility pass panicked".to_string())?;
    if let Some(e) = &feasible.error {
        if !is_known(e.code.as_str()) {
            return Err(format!("feasibility: unregistered code {}", e.code));
        }
    }
    let text = String::from_utf8_lossy(bytes).to_string();
    let out = catch_unwind(AssertUnwindSafe(|| {
        let mut s = Session::new(RunOptions {
            max_steps: Some(STEP_BUDGET),
            ..RunOptions::default()
        });
        let r = s.eval("mutant.dex", &text, &mut NullSink);
        let rendered = match &r {
            Ok(o) => o.report.error.as_ref().map(|e| s.render_run_error(e)),
            Err(d) => Some(d.render()),
        };
        (r.map(|o| o.report), rendered)
    }))
    .map_err(|_| "run panicked".to_string())?;
    match out {
        (Ok(report), rendered) => {
            if let Some(e) = &report.error {
                if !is_known(e.code.as_str()) {
                    return Err(format!("run: unregistered code {}", e.code));
                }
                let r = rendered.unwrap_or_default();
                if !r.contains("dexl::") {
                    return Err(format!("run error rendered without its code:\n{r}"));
                }
            }
            let _ = report.to_text();
            serde_json::to_string(&report.json())
                .map_err(|e| format!("run: the report does not serialise: {e}"))?;
            Ok(())
        }
        (Err(d), _) if text.as_bytes() != bytes => {
            // Lossy text of invalid UTF-8 may check differently; it must still be coded.
            d.codes()
                .iter()
                .all(|c| is_known(c))
                .then_some(())
                .ok_or_else(|| "run: unregistered code".to_string())
        }
        (Err(d), _) => Err(format!(
            "check accepted the script but the session refused it:\n{}",
            d.render()
        )),
    }
}

#[test]
fn mutated_scripts_never_panic_and_every_refusal_is_coded() {
    let corpus = corpus();
    assert!(corpus.len() > 20, "corpus of only {} scripts", corpus.len());
    let mut rng = Rng(0x5eed_d0e5_1234_5678);
    let mut failures = Vec::new();
    let mut kinds = std::collections::BTreeMap::new();
    for (path, src) in &corpus {
        for _ in 0..MUTANTS_PER_SCRIPT {
            let (kind, m) = mutate(src, &mut rng);
            *kinds.entry(kind).or_insert(0usize) += 1;
            if let Err(why) = exercise(&m) {
                failures.push(format!(
                    "{} ({kind}): {why}\n--- mutant (first 2,000 bytes)\n{}",
                    path.display(),
                    String::from_utf8_lossy(&m[..m.len().min(2000)])
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of the mutants failed (kinds {kinds:?}):\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

/// The regressions of the issue "Never crash, never lie", one input each.
#[test]
fn the_reported_crashes_are_coded_errors() {
    let mut deep_calls = String::from("task t0() {\n    let x = 1 mm\n}\n");
    for i in 1..2000 {
        deep_calls.push_str(&format!("task t{i}() {{\n    t{}()\n}}\n", i - 1));
    }
    deep_calls.push_str("t1999()\n");
    let long_line = format!(
        "object o = sphere({}radius = 1 mm) {{ mass = 1 g }}\n",
        "radius = 1 mm, ".repeat(5_000)
    );
    let far_column = format!("{}let x = 1 mm + 1 N\n", " ".repeat(70_000));
    let cases: &[(&str, &str)] = &[
        (&deep_calls, "dexl::task::depth"),
        (&long_line, "dexl::arg::duplicate"),
        (&far_column, "dexl::unit::arithmetic"),
        (
            "object b = sphere(radius = 1e160 mm) { mass = 1 kg }\n",
            "dexl::range::physical",
        ),
        ("expect f1.normal < 1 N\n", "dexl::move::no_grasp"),
        (
            "expect final joint(f1.q2) < 120 deg\n",
            "dexl::grasp::finger",
        ),
    ];
    for (src, code) in cases {
        let d = dexl_lang::check_source("case.dex", src).expect_err(code);
        assert!(d.codes().contains(code), "{code}: got {:?}", d.codes());
        let text = d.render();
        assert!(text.contains(code), "{code} not rendered");
        // Rendering is bounded: a window around the span, at most 50 in full.
        assert!(
            text.len() < 60_000,
            "{code}: {} bytes of diagnostics",
            text.len()
        );
    }
}

/// 5,000 duplicate arguments on one line: 50 rendered, the rest counted.
#[test]
fn many_errors_on_one_long_line_render_in_bounded_size() {
    let src = format!(
        "object o = sphere(radius = 1 mm{}) {{ mass = 1 g }}\n",
        ", radius = 1 mm".repeat(5_000)
    );
    let d = dexl_lang::check_source("dup.dex", &src).expect_err("duplicates");
    assert_eq!(d.len(), 5_000);
    let text = d.render();
    assert!(
        text.ends_with("… and 4950 more errors not shown\n"),
        "{}",
        &text[text.len() - 200..]
    );
    assert!(text.len() < 50 * 1_200, "{} bytes", text.len());
}

/// A screw axis of absurd length (the issue's `(2147483648, 0, -1)`) reaches the
/// runtime as a unit vector: the checker normalises every axis.
#[test]
fn screw_axes_are_normalised_by_the_checker() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("examples/peg_in_hole.dex")).expect("example");
    let text = text.replace(
        "screw(axis = (0, 0, -1)",
        "screw(axis = (2147483648, 0, -1)",
    );
    let p = dexl_lang::check_source("screw.dex", &text).expect("checks");
    let axes: Vec<[f64; 3]> = p
        .statements
        .iter()
        .filter_map(|s| match s {
            dexl_lang::program::Statement::Move(m) => match &m.motion {
                dexl_lang::program::Motion::Screw { axis, .. } => Some(*axis),
                _ => None,
            },
            _ => None,
        })
        .collect();
    assert_eq!(axes.len(), 1);
    let a = axes[0];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    assert!((n - 1.0).abs() <= 1e-15, "|axis| = {n}");
    assert!((a[0] - 1.0).abs() <= 1e-15 && (a[2] + 1.0 / 2147483648.0).abs() <= 1e-24);
}
