//! Unit tests of the sweep's samples, reduction and merge.

use super::*;
use dexl_lang::program::{Backend, BodyRef, ObjectId, OffsetAxis, Span, SweepAxis};

fn sweep(axes: &[(OffsetAxis, f64, f64)], n: usize) -> Sweep {
    Sweep {
        task: "t".into(),
        backend: Backend::Rapier,
        offset: BodyRef::Object(ObjectId(0)),
        axes: axes
            .iter()
            .map(|(a, lo, hi)| SweepAxis {
                axis: *a,
                lo: *lo,
                hi: *hi,
                span: Span::default(),
            })
            .collect(),
        samples: n,
        margin: 0.0,
        count_failed: false,
        statements: Vec::new(),
        call_span: Span::default(),
        span: Span::default(),
        derived: false,
    }
}

#[test]
fn samples_are_corners_then_centre_then_halton() {
    let s = samples(&sweep(
        &[(OffsetAxis::X, -5e-3, 5e-3), (OffsetAxis::Ry, -0.1, 0.1)],
        7,
    ));
    assert_eq!(s.len(), 7);
    // Corners: bit 0 = x at its upper end, bit 1 = ry.
    assert_eq!(s[0], [-5e-3, 0.0, 0.0, 0.0, -0.1, 0.0]);
    assert_eq!(s[1], [5e-3, 0.0, 0.0, 0.0, -0.1, 0.0]);
    assert_eq!(s[2], [-5e-3, 0.0, 0.0, 0.0, 0.1, 0.0]);
    assert_eq!(s[3], [5e-3, 0.0, 0.0, 0.0, 0.1, 0.0]);
    assert_eq!(s[4], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // Halton index 1: 1/2 in base 2, 1/3 in base 3; index 2: 1/4, 2/3.
    assert!((s[5][0] - 0.0).abs() < 1e-15 && (s[5][4] - (-0.1 + 0.2 / 3.0)).abs() < 1e-15);
    assert!((s[6][0] - (-2.5e-3)).abs() < 1e-15 && (s[6][4] - (-0.1 + 0.4 / 3.0)).abs() < 1e-15);
    // Every sample lies in the box.
    let many = samples(&sweep(
        &[(OffsetAxis::X, -5e-3, 5e-3), (OffsetAxis::Ry, -0.1, 0.1)],
        500,
    ));
    assert!(many
        .iter()
        .all(|o| o[0].abs() <= 5e-3 && o[4].abs() <= 0.1 + 1e-15));
}

fn result(i: usize, fz: (f64, f64), failed: bool) -> SampleResult {
    let mut ex = EnvExtremes::default();
    ex.add(0.1 * i as f64, &[0.0, 0.0, fz.0, 0.0, 0.0, 0.0]);
    ex.add(0.1 * i as f64 + 0.05, &[0.0, 0.0, fz.1, 0.0, 0.0, 0.0]);
    SampleResult {
        index: i,
        offset: [0.0; 6],
        extremes: Some(ex),
        failure: failed.then(|| RunFailure {
            code: dexl_lang::run_error::RunCode::OffPlan.as_str().into(),
            message: "dropped".into(),
            t: Some(0.3),
        }),
    }
}

#[test]
fn reduce_keeps_the_first_run_to_reach_a_bound_and_widens_by_the_margin() {
    let mut runs = AreaRuns {
        area: "a".into(),
        samples: 3,
        margin: 0.1,
        count_failed: true,
        results: vec![
            result(0, (0.0, 0.2), false),
            result(1, (-0.1, 0.4), true),
            result(2, (-0.1, 0.4), false),
        ],
    };
    // Without its failed run: sample 2 sets both bounds; the failure is listed.
    runs.count_failed = false;
    let d = reduce(&runs).unwrap();
    assert_eq!((d.bounds[2][0].sample, d.bounds[2][1].sample), (2, 2));
    assert_eq!(d.failed.len(), 1);
    assert_eq!(d.steps, 4);
    runs.count_failed = true;
    let d = reduce(&runs).unwrap();
    let [lo, hi] = d.bounds[2];
    // Range [-0.1, 0.4] N widened by 10 % of 0.5 N on each side.
    assert!((lo.value - (-0.15)).abs() < 1e-12 && (hi.value - 0.45).abs() < 1e-12);
    assert_eq!((lo.sample, hi.sample), (1, 1));
    assert!((lo.t - 0.1).abs() < 1e-15 && (hi.t - 0.15).abs() < 1e-15);
    assert_eq!(d.failed.len(), 1);
    assert_eq!(d.failed[0].0, 1);
    assert_eq!(d.steps, 6);
}

#[test]
fn merge_refuses_missing_and_doubled_shards_and_rebuilds_the_whole() {
    let all: Vec<SampleResult> = (0..5).map(|i| result(i, (0.0, i as f64), false)).collect();
    let part = |k: usize| SweepRuns {
        dexl: "0".into(),
        key: "k".into(),
        script: "s.dex".into(),
        shard: Shard { k, n: 2 },
        areas: vec![AreaRuns {
            area: "a".into(),
            samples: 5,
            margin: 0.0,
            count_failed: false,
            results: Shard { k, n: 2 }
                .indices(5)
                .into_iter()
                .map(|i| all[i].clone())
                .collect(),
        }],
    };
    let m = merge(&[part(2), part(1)]).unwrap();
    assert_eq!(m.areas[0].results, all);
    assert_eq!(merge(&[part(1)]).unwrap_err().code, RunCode::SweepMerge);
    assert_eq!(
        merge(&[part(1), part(1)]).unwrap_err().code,
        RunCode::SweepMerge
    );
    let mut other = part(2);
    other.key = "x".into();
    assert_eq!(
        merge(&[part(1), other]).unwrap_err().code,
        RunCode::SweepMerge
    );
}
