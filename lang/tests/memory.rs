//! The memory a long script needs to check (docs/running.md, "Memory"): the
//! checker holds one parser batch's syntax tree at a time, so the peak heap is
//! the checked program and the name table plus a bounded amount, not the tree
//! of the whole script. Measured with a counting allocator (no timing).

mod common;
use common::peak::peak_of;

/// Peak heap (bytes) above what was live before, while checking `text`.
fn peak_of_check(text: &str) -> (usize, dexl_lang::Program) {
    peak_of(|| dexl_lang::check_source("long.dex", text).expect("checks"))
}

#[test]
fn a_long_script_checks_in_memory_bounded_by_its_program() {
    // One test in this binary, so that no other thread allocates meanwhile.
    let mut lets = String::new();
    for i in 0..100_000 {
        lets.push_str(&format!("let a{i} = {i} mm\n"));
    }
    let (peak, _) = peak_of_check(&lets);
    let per_let = peak / 100_000;
    eprintln!(
        "100,000 lets ({} bytes): peak {peak} bytes, {per_let} per let",
        lets.len()
    );
    // The name table keeps a name and a value per `let`; the syntax tree of a
    // `let` alone was about 250 bytes, its source 19 bytes.
    assert!(per_let <= 260, "{per_let} bytes a let");

    let mut moves = String::from(
        "object ball = sphere(radius = 20 mm) {\n    mass = 100 g\n}\n\
         grasp ball {\n    f1: PF at point (20, 0, 0) mm normal (-1, 0, 0) mu = 0.5\n\
         \x20   f2: PF at point (-10, 17.3205, 0) mm normal (0.5, -0.866025, 0) mu = 0.5\n\
         \x20   f3: PF at point (-10, -17.3205, 0) mm normal (0.5, 0.866025, 0) mu = 0.5\n}\n",
    );
    for _ in 0..50_000 {
        moves.push_str("FREE_MOVE translate (0, 0, 0.01) mm in 1 ms\n");
    }
    let (peak, program) = peak_of_check(&moves);
    let per_move = peak / 50_000;
    eprintln!(
        "50,000 moves ({} bytes): peak {peak} bytes, {per_move} per move",
        moves.len()
    );
    assert_eq!(program.statements.len(), 50_001, "a grasp and the moves");
    // What stays is the checked move (a boxed `Move`, 320 bytes, and its
    // statement); the source, its blanked copy and mask (44 bytes each a
    // move) and one batch's tree and pest queue (about 5 MB) come on top.
    // Holding the whole tree took about 1,800 bytes a move.
    assert!(per_move <= 750, "{per_move} bytes a move");

    // `dexl check --json` writes the program as it serialises it: a bounded
    // amount of heap, where a tree of values took about 8 kB a move.
    let (streamed, ()) = peak_of(|| {
        let mut json = std::io::BufWriter::new(std::io::sink());
        serde_json::to_writer_pretty(&mut json, &program).expect("serialises");
    });
    eprintln!("the program as JSON: peak {streamed} bytes");
    assert!(streamed < 64 * 1024, "streaming took {streamed} bytes");
}
