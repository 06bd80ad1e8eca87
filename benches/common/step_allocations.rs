//! The heap allocations of the kinematic peg-in-hole's step loop, counted between
//! consecutive trace records with the counting allocator: shared by the end-to-end
//! bench and the test that keeps the loop allocation-free after each move's first
//! step (issue 13).

use super::counting_alloc::allocated;
use dexl_runtime::interp::trace::{TraceRecord, TraceSink};
use dexl_runtime::interp::{Interpreter, RunOptions};

/// Counts the heap allocations between consecutive step records of one move: the
/// step loop's, each move's first step (its buffers sized there) and the run's
/// record at t = 0 left out. Allocates nothing itself.
#[derive(Default)]
struct StepAllocations {
    /// The move of the last record and the allocation count when it came.
    last: Option<(usize, usize)>,
    /// Records seen: the first is the run's start record at t = 0.
    records: usize,
    allocations: usize,
    steps: usize,
    /// The most allocations of one step, and that step's move and time.
    worst: (usize, usize, f64),
    /// Allocations and steps counted per move (the first eight moves).
    per_move: [(usize, usize); 8],
    debug: bool,
}

impl TraceSink for StepAllocations {
    fn record(&mut self, r: &TraceRecord) -> std::io::Result<()> {
        let now = allocated();
        self.records += 1;
        // The start record (t = 0) comes before the first move's first step.
        let step = self.records > 2 || r.t > 0.0;
        if let (true, Some((mv, before))) = (step, self.last) {
            if mv == r.step_move {
                let n = now - before;
                if n > 0 && self.debug {
                    eprintln!("alloc {n} move {} t {:.4}", r.step_move, r.t);
                }
                self.allocations += n;
                self.steps += 1;
                if let Some(pm) = self.per_move.get_mut(mv) {
                    pm.0 += n;
                    pm.1 += 1;
                }
                if n > self.worst.0 {
                    self.worst = (n, r.step_move, r.t);
                }
            }
        }
        self.last = step.then_some((r.step_move, now));
        Ok(())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Runs the kinematic peg-in-hole with the counting allocator and asserts that its
/// step loop allocates nothing after each move's first step (printing the count
/// per move; with `DEXL_ALLOC_DEBUG` set, every step that allocates).
pub fn assert_none() {
    let path = format!("{}/examples/peg_in_hole.dex", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the example exists");
    let program = dexl_lang::check_source(&path, &text).expect("the example checks");
    let mut sink = StepAllocations {
        debug: std::env::var_os("DEXL_ALLOC_DEBUG").is_some(),
        ..Default::default()
    };
    let report = Interpreter::new(program, RunOptions::default()).run(&mut sink);
    assert!(report.ok(), "peg_in_hole must run: {:?}", report.error);
    assert!(sink.steps > 1000, "too few steps counted: {}", sink.steps);
    let (worst, mv, t) = sink.worst;
    eprintln!(
        "peg_in_hole (kinematic) step loop: {:.1} heap allocations per step ({} over {} steps after each move's first; at most {worst}, move {mv} at t = {t:.4} s)",
        sink.allocations as f64 / sink.steps as f64,
        sink.allocations,
        sink.steps,
    );
    for (mv, (n, steps)) in sink.per_move.iter().enumerate().filter(|(_, m)| m.1 > 0) {
        eprintln!(
            "  move {mv}: {:.1} per step ({n} over {steps} steps)",
            *n as f64 / *steps as f64
        );
    }
    // Issue 13: the step loop allocates nothing after the first step.
    assert_eq!(
        sink.allocations, 0,
        "the step loop allocated (at most {worst} in one step, move {mv} at t = {t:.4} s; DEXL_ALLOC_DEBUG=1 lists the steps)"
    );
}
