//! `dexl repl` on a real pseudo-terminal: input that continues while a brace is
//! open, tab completion of a name defined in the session and of a keyword, the
//! history written to the user's data directory, Ctrl-C cancelling a line, and
//! Ctrl-D leaving; Ctrl-C during `:run` stopping the move between two steps with
//! the world kept as of the last completed one.

use expectrl::{ControlCode, Expect, Session};
use std::process::Command;
use std::time::Duration;

#[test]
fn multi_line_input_completion_and_history_on_a_terminal() {
    let data = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("repl_pty_data");
    let _ = std::fs::remove_dir_all(&data);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dexl"));
    cmd.arg("repl")
        .env("XDG_DATA_HOME", &data)
        .env("NO_COLOR", "1")
        .env("TERM", "xterm");
    let mut p = Session::spawn(cmd).expect("spawn dexl repl on a pty");
    p.set_expect_timeout(Some(Duration::from_secs(60)));
    // Each line is sent once the editor reads again (see `ready`): input typed
    // ahead of it is dropped.
    ready(&mut p);

    // A definition over three lines: the first leaves its brace open.
    p.send("object ball = sphere(radius = 10 mm) {\r").unwrap();
    p.send("    mass = 10 g\r").unwrap();
    p.send("    pose = at (0, 0, 5) mm\r").unwrap();
    p.send("}\r").unwrap();
    ready(&mut p);
    p.send(":pose\r").unwrap();
    p.expect("ball: at (0.000, 0.000, 5.000) mm")
        .expect("the object defined over three lines");

    // Completion of a name defined so far: `ba` + Tab is `ball`.
    ready(&mut p);
    p.send(":pose ba\t").unwrap();
    p.send("\r").unwrap();
    p.expect("ball").expect("the completed name");
    p.expect("5.000").expect("its pose");

    // Completion of a keyword, then Ctrl-C cancels the line unrun.
    ready(&mut p);
    p.send("GUARD\t").unwrap();
    p.expect("GUARDED_MOVE").expect("the completed keyword");
    p.send(ControlCode::EndOfText).unwrap();
    ready(&mut p);

    // Ctrl-D leaves; the history is in the data directory.
    p.send(ControlCode::EndOfTransmission).unwrap();
    p.expect(expectrl::Eof).expect("dexl leaves on Ctrl-D");
    let history = std::fs::read_to_string(data.join("dexl/history")).expect("a history file");
    assert!(history.contains(":pose"), "{history}");
    assert!(history.contains("mass = 10 g"), "{history}");
    assert!(
        !history.contains("GUARD"),
        "a cancelled line is not history: {history}"
    );
}

/// Waits until the line editor reads again: it turns bracketed paste on
/// (`ESC [?2004h`) each time it starts reading a line, in raw mode, after the
/// input before has run. Whatever is sent before that is dropped as typeahead,
/// and the prompt alone does not tell: it is redrawn while a line is typed.
fn ready<S: Expect>(p: &mut S) {
    p.expect("\u{1b}[?2004h")
        .expect("the line editor reads again");
}

/// A number captured by `expect`.
fn captured(c: &expectrl::Captures, i: usize) -> f64 {
    let text = String::from_utf8_lossy(c.get(i).expect("a capture")).into_owned();
    text.parse()
        .unwrap_or_else(|_| panic!("not a number: {text}"))
}

/// `:pose peg` of a peg on the z axis: its z (mm).
fn peg_z<S: Expect>(p: &mut S, what: &str) -> f64 {
    p.send(":pose peg\r").unwrap();
    let c = p
        .expect(expectrl::Regex(
            r"pose of peg: \(0\.000, 0\.000, (-[0-9.]+)\) mm",
        ))
        .expect(what);
    captured(&c, 1)
}

#[test]
fn ctrl_c_during_run_cancels_the_move_and_keeps_the_last_completed_step() {
    let data = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("repl_pty_run");
    let _ = std::fs::remove_dir_all(&data);
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dexl"));
    cmd.arg("repl")
        .env("XDG_DATA_HOME", &data)
        .env("NO_COLOR", "1")
        .env("TERM", "xterm");
    let mut p = Session::spawn(cmd).expect("spawn dexl repl on a pty");
    p.set_expect_timeout(Some(Duration::from_secs(90)));
    p.expect("dexl> ").expect("a prompt");
    // One input at a time: the line editor drops what is typed ahead of its prompt.
    for input in [
        &["use hand karlsruhe"][..],
        &["set timestep = 1 ms"],
        &[
            "object peg = cylinder(radius = 6 mm, height = 60 mm) {",
            "    mass = 40 g",
            "    pose = at (0, 0, -150) mm",
            "}",
        ],
        &[
            "grasp peg with karlsruhe {",
            "    f1: PF at surface(angle = 270 deg, z = 10 mm) mu = 0.5",
            "    f2: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5",
            "    f3: PF at surface(angle = 150 deg, z = 10 mm) mu = 0.5",
            "    normal_force <= 10 N",
            "}",
        ],
    ] {
        for line in input {
            p.send(format!("{line}\r")).unwrap();
        }
        ready(&mut p);
    }
    p.send(":pose peg\r").unwrap();
    p.expect("pose of peg: (0.000, 0.000, -150.000) mm")
        .expect("the grasped peg where it was defined");
    ready(&mut p);

    // A move of 60 000 steps at constant speed, paused after one, then run and
    // stopped by Ctrl-C.
    p.send(":step 1 FREE_MOVE translate (0, 0, -10) mm in 60 s profile = linear\r")
        .unwrap();
    p.expect("move 1 paused at t = 0.001 s after 1 of 60000 steps")
        .expect("the move paused after its first step");
    ready(&mut p);
    p.send(":run\r").unwrap();
    std::thread::sleep(Duration::from_millis(2000));
    p.send(ControlCode::EndOfText).unwrap();
    let c = p
        .expect(expectrl::Regex(
            r"move 1 interrupted at t = ([0-9.]+) s after ([0-9]+) of 60000 steps: the world stays as it was then",
        ))
        .expect("Ctrl-C stops the running move");
    let (t, steps) = (captured(&c, 1), captured(&c, 2));
    assert!((10.0..60_000.0).contains(&steps), "{steps} steps");
    assert!(
        (t - steps * 1e-3).abs() < 1e-3,
        "t = {t} s after {steps} steps of 1 ms"
    );
    ready(&mut p);

    // The world is as the last completed step left it: the peg where the constant
    // speed of 10 mm in 60 s puts it at t (within the 1 µm the pose is printed to),
    // no move paused, and the next move starts from there.
    let z = peg_z(&mut p, "the peg's pose");
    let planned = -150.0 - 10.0 * t / 60.0;
    assert!(
        (z - planned).abs() <= 1.1e-3 && z < -150.0,
        "the peg at z = {z} mm, at t = {t} s it is planned at {planned} mm"
    );
    ready(&mut p);
    p.send(":step\r").unwrap();
    p.expect("no move is paused")
        .expect("the move was cancelled");
    ready(&mut p);
    p.send("FREE_MOVE translate (0, 0, 1) mm in 10 ms\r")
        .unwrap();
    p.expect("completed").expect("the next move runs");
    ready(&mut p);
    let after = peg_z(&mut p, "the peg's pose after the next move");
    assert!(
        (after - (z + 1.0)).abs() < 2e-3,
        "the next move started at {z} mm and ended at {after} mm"
    );
    ready(&mut p);
    p.send(ControlCode::EndOfTransmission).unwrap();
    p.expect(expectrl::Eof).expect("dexl leaves on Ctrl-D");
}
