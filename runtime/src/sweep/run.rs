//! The runs of a sweep: one program per sample (the swept task's statements on the
//! sweep's backend, the body's initial pose offset), each run by its own
//! interpreter, in parallel on a rayon pool; results come back in sample order.

use super::{samples, AreaRuns, RunFailure, SampleResult};
use crate::interp::trace::NullSink;
use crate::interp::{Interpreter, RunOptions, StopFlag};
use dexl_lang::program::{BodyRef, ForceAreaId, Placement, Program};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::sync::Arc;

/// `p` offset by `o = [x, y, z, rx, ry, rz]`: translated along the world axes and
/// turned about world axes through its origin (R = Rz Ry Rx, then the pose).
fn offset(p: &Placement, o: &[f64; 6]) -> Placement {
    let pose = p.to_pose();
    let r = UnitQuaternion::from_euler_angles(o[3], o[4], o[5]);
    let t = pose.translation.vector + Vector3::new(o[0], o[1], o[2]);
    Placement::from_pose(&nalgebra::Isometry3::from_parts(
        Translation3::from(t),
        r * pose.rotation,
    ))
}

/// The program one run of area `area`'s sweep executes at offset `o`: the sweep's
/// statements on its backend, the sweep's body moved by `o`. `None` when the area
/// has no sweep.
pub fn sample_program(program: &Program, area: ForceAreaId, o: &[f64; 6]) -> Option<Program> {
    let sw = program.force_areas.get(area.index())?.sweep.as_ref()?;
    let mut p = program.clone();
    p.settings.backend = sw.backend;
    p.statements = sw.statements.clone();
    match sw.offset {
        BodyRef::Object(id) => {
            let b = &mut p.objects[id.index()];
            b.pose = offset(&b.pose, o);
        }
        BodyRef::Fixture(id) => {
            let b = &mut p.fixtures[id.index()];
            b.pose = offset(&b.pose, o);
        }
        BodyRef::Contact(_) => {}
    }
    Some(p)
}

/// Runs samples `indices` of area `area`'s sweep on `threads` threads (0: one per
/// core), calling `done` after each run; the results are in sample order and do not
/// depend on the number of threads. `stop` (Ctrl-C) ends each run under way after
/// its step, as a failure coded `dexl::run::interrupted`.
pub fn run_samples(
    program: &Program,
    area: ForceAreaId,
    indices: &[usize],
    threads: usize,
    stop: Option<StopFlag>,
    done: &(dyn Fn(usize) + Sync),
) -> AreaRuns {
    let a = &program.force_areas[area.index()];
    let Some(sw) = a.sweep.as_ref() else {
        return AreaRuns {
            area: a.name.clone(),
            samples: 0,
            margin: 0.0,
            count_failed: false,
            results: Vec::new(),
        };
    };
    let offsets = samples(sw);
    let shared = Arc::new(program.clone());
    let one = |i: &usize| -> SampleResult {
        let o = offsets[*i];
        let p = sample_program(&shared, area, &o).expect("the area has a sweep");
        let mut interp = Interpreter::new(
            p,
            RunOptions {
                backend: Some(sw.backend),
                stop: stop.clone(),
                ..RunOptions::default()
            },
        );
        interp.track_env();
        let report = interp.run(&mut NullSink);
        let r = SampleResult {
            index: *i,
            offset: o,
            extremes: interp.env_extremes().filter(|e| e.steps > 0).cloned(),
            failure: report.error.as_ref().map(RunFailure::from),
        };
        done(*i);
        r
    };
    let results: Vec<SampleResult> =
        match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(pool) => pool.install(|| indices.par_iter().map(one).collect()),
            // No pool (the system refused threads): the same runs, one after the other.
            Err(_) => indices.iter().map(one).collect(),
        };
    AreaRuns {
        area: a.name.clone(),
        samples: sw.samples,
        margin: sw.margin,
        count_failed: sw.count_failed,
        results,
    }
}
