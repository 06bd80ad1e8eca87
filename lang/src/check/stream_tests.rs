//! A long fragment checked batch by batch ([`Input::Text`]) gives what the
//! check of its whole tree gives: the program, or the diagnostics.

use super::{check_fragments, Input};
use crate::parse::{parse_whole, BATCH_BYTES};
use std::sync::Arc;

const HEAD: &str = "object ball = sphere(radius = 20 mm) {
    mass = 100 g
}
grasp ball {
    f1: PF at point (20, 0, 0) mm normal (-1, 0, 0) mu = 0.5
    f2: PF at point (-10, 17.3205, 0) mm normal (0.5, -0.866025, 0) mu = 0.5
    f3: PF at point (-10, -17.3205, 0) mm normal (0.5, 0.866025, 0) mu = 0.5
}
set timestep = 1 ms
// A task called before its definition, which comes batches later.
lift(h = 1 mm)
";

const TASK: &str = "task lift(h = 1 mm) {
    FREE_MOVE translate (0, 0, 1) * h in 10 ms
}
";

/// `let` lines from `a{from}` until `text` is at least `len` bytes long.
fn fill(text: &mut String, from: usize, len: usize) -> usize {
    let mut i = from;
    while text.len() < len {
        text.push_str(&format!("let a{i} = {i} mm\n"));
        i += 1;
    }
    i
}

/// The program or the diagnostics of `text` checked streamed and as a whole tree.
fn both(text: &str) -> (String, String) {
    assert!(text.len() > 3 * BATCH_BYTES, "several batches");
    let sources = vec![("long.dex".to_string(), Arc::<str>::from(text))];
    let show = |(p, d, _): (crate::Program, Vec<crate::Diagnostic>, _)| format!("{p:?}\n{d:?}");
    let streamed = show(check_fragments(sources.clone(), &[Input::Text]));
    let whole = match parse_whole(text, 0) {
        Ok(script) => show(check_fragments(sources, &[Input::Tree(&script)])),
        Err(d) => format!("{:?}\n{d:?}", crate::Program::default()),
    };
    (streamed, whole)
}

#[test]
fn a_long_script_checks_streamed_as_it_does_whole() {
    let mut text = HEAD.to_string();
    fill(&mut text, 0, 4 * BATCH_BYTES);
    text.push_str("FREE_MOVE translate (0, 0, 1) mm in 10 ms\n");
    text.push_str(TASK);
    let (streamed, whole) = both(&text);
    assert!(
        streamed.contains("Move("),
        "the task's move is in the program"
    );
    assert_eq!(streamed, whole);
}

#[test]
fn errors_in_a_late_batch_are_reported_as_they_are_whole() {
    let mut text = HEAD.to_string();
    let n = fill(&mut text, 0, 2 * BATCH_BYTES);
    // A name error, a unit error, and a call of an undefined task.
    text.push_str("let b = nowhere + 1 mm\nlet c = 1 mm + 1 s\nfly()\n");
    fill(&mut text, n, 4 * BATCH_BYTES);
    text.push_str(TASK);
    let (streamed, whole) = both(&text);
    assert!(streamed.contains("dexl::name::unknown"), "{streamed}");
    assert_eq!(streamed, whole);
}

#[test]
fn a_syntax_error_in_a_late_batch_gives_the_syntax_errors_only() {
    let mut text = HEAD.to_string();
    let n = fill(&mut text, 0, 3 * BATCH_BYTES);
    text.push_str("let broken = (1, 2 mm\nlet d = nowhere\n");
    fill(&mut text, n, 4 * BATCH_BYTES);
    let (streamed, whole) = both(&text);
    assert!(streamed.contains("dexl::syntax"), "{streamed}");
    assert!(
        !streamed.contains("dexl::name::unknown"),
        "no check after a syntax error"
    );
    assert_eq!(streamed, whole);
}

#[test]
fn a_batch_cut_inside_a_move_is_parsed_again_whole() {
    // The move starts just before a batch's size is reached; its `load`
    // clause, on a line of its own, is the first place after it where a batch
    // may end: the cut falls inside the move and the fragment is parsed whole.
    let mv = "FREE_MOVE translate (0, 0, 1) mm in 10 ms\n    force min_normal\n";
    let mut text = HEAD.to_string();
    let n = fill(&mut text, 0, BATCH_BYTES - mv.len());
    text.push_str(mv);
    assert!(text.len() > BATCH_BYTES);
    text.push_str("    load force (0, 0, -1) N\n");
    fill(&mut text, n, 4 * BATCH_BYTES);
    text.push_str(TASK);
    let mut stream = crate::parse::Stream::new(&text, 0).expect("nesting");
    let cut_inside = std::iter::from_fn(|| stream.next_batch()).any(|b| b.is_none());
    assert!(cut_inside, "a batch ends inside the move");
    let (streamed, whole) = both(&text);
    assert!(streamed.contains("Move("), "{}", &streamed[..200]);
    assert_eq!(streamed, whole);
}
