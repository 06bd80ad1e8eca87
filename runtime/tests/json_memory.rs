//! The memory `dexl run --json` needs for its document (docs/running.md,
//! "Memory"): [`RunReport::json`] is serialised as it is written, so writing the
//! document of a long run costs a bounded amount of heap, not a tree of values
//! per move. Measured with a counting allocator (no timing).

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{Interpreter, RunOptions};
#[path = "../../lang/tests/common/mod.rs"]
mod common;
use common::peak::peak_of;

/// Counts the bytes written, so that the document is known to be whole.
struct Count(usize);

impl std::io::Write for Count {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0 += b.len();
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn the_json_document_of_a_long_run_is_written_in_bounded_memory() {
    // One test in this binary, so that no other thread allocates meanwhile.
    let moves = 2_000;
    let mut text = String::from(
        "object ball = sphere(radius = 20 mm) {\n    mass = 100 g\n}\n\
         grasp ball {\n    f1: PF at point (20, 0, 0) mm normal (-1, 0, 0) mu = 0.5\n\
         \x20   f2: PF at point (-10, 17.3205, 0) mm normal (0.5, -0.866025, 0) mu = 0.5\n\
         \x20   f3: PF at point (-10, -17.3205, 0) mm normal (0.5, 0.866025, 0) mu = 0.5\n}\n",
    );
    for _ in 0..moves {
        text.push_str("FREE_MOVE translate (0, 0, 0.01) mm in 1 ms\n");
    }
    let program = dexl_lang::check_source("long.dex", &text).expect("checks");
    let report = Interpreter::new(program, RunOptions::default()).run(&mut NullSink);
    assert!(report.ok(), "{:?}", report.error);
    assert_eq!(report.moves.len(), moves);

    let (streamed, written) = peak_of(|| {
        let mut w = Count(0);
        serde_json::to_writer_pretty(&mut w, &report.json()).expect("serialises");
        w.0
    });
    let (tree, value) = peak_of(|| serde_json::to_value(report.json()).expect("a value"));
    eprintln!(
        "{moves} moves, {written} bytes of JSON: peak {streamed} bytes streamed, {tree} as a tree"
    );
    // The document holds every move, and reads back as the tree it streams.
    assert_eq!(value["moves"].as_array().map(Vec::len), Some(moves));
    let mut again = Vec::new();
    serde_json::to_writer(&mut again, &report.json()).expect("serialises");
    let back: serde_json::Value = serde_json::from_slice(&again).expect("reads back");
    assert_eq!(back, value);
    assert!(written > moves * 300, "{written} bytes for {moves} moves");
    // A tree of values costs kilobytes per move; the stream, the formatter's
    // state and the small per-report values only.
    assert!(tree > moves * 1_000, "the tree took {tree} bytes");
    assert!(streamed < 64 * 1024, "streaming took {streamed} bytes");
}
