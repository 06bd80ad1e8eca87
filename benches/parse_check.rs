//! Parse + check of a generated 10 000-line script (docs/design.md §7 target: ≤ 50 ms).
//!
//! `cargo bench --bench parse_check`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// A 10 000-line script: the Karlsruhe peg-in-hole header, then tasks, moves,
/// reports and expectations cycling through the constructs of docs/design.md §3.
pub fn generated_script(lines: usize) -> String {
    let mut s = String::from(include_str!("../examples/peg_in_hole.dex"));
    let mut k = 0usize;
    while s.lines().count() < lines {
        let d = (k % 7) as f64 + 1.0;
        s.push_str(&format!(
            "task step{k}(depth = {d} mm, turn = {t} deg) {{\n    let lift = (0, 0, 1) * depth\n    FREE_MOVE translate lift in 1 s\n        force stable(min_security = 0.3)\n    GUARDED_MOVE translate (0, 0, -{d}) mm at 10 mm/s\n        force optimal over insertion\n        until contact(peg, block) or fz > 300 mN or f2.normal > 2 N or slip(any) or timeout 5 s\n    COMPLIANT_MOVE screw(axis = (0, 0, -1), distance = depth, angle = turn) in 3 s\n        stiffness linear (0.2, 0.2, 2) N/mm angular (50, 50, 50) N*mm/rad\n        until depth(peg, block) >= depth\n}}\nstep{k}(depth = {d} mm)\nFREE_MOVE rotate(axis = (0, 0, 1), angle = {t} deg) at 30 deg/s profile = trapezoid\nreport forces\nexpect pose(peg).z within 50 mm of -200 mm\n",
            t = 5 + k % 11
        ));
        k += 1;
    }
    s
}

fn bench(c: &mut Criterion) {
    let src = generated_script(10_000);
    // Checked once outside the timing: the script must be valid.
    let p = dexl_lang::check_source("bench.dex", &src).expect("generated script checks");
    assert!(p.statements.len() > 1000);
    c.bench_function("parse_check_10k_lines", |b| {
        b.iter(|| dexl_lang::check_source("bench.dex", black_box(&src)))
    });
}

fn bench_parse(c: &mut Criterion) {
    let src = generated_script(10_000);
    c.bench_function("parse_only_10k_lines", |b| {
        b.iter(|| dexl_lang::parse::parse(black_box(&src), 0))
    });
}

criterion_group!(benches, bench, bench_parse);
criterion_main!(benches);
