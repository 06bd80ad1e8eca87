//! `dexl repl` on a real pseudo-terminal: input that continues while a brace is
//! open, tab completion of a name defined in the session and of a keyword, the
//! history written to the user's data directory, Ctrl-C cancelling a line, and
//! Ctrl-D leaving.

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
    p.expect("dexl> ").expect("a prompt");

    // A definition over three lines: the first leaves its brace open.
    p.send("object ball = sphere(radius = 10 mm) {\r").unwrap();
    p.send("    mass = 10 g\r").unwrap();
    p.send("    pose = at (0, 0, 5) mm\r").unwrap();
    p.send("}\r").unwrap();
    p.expect("dexl> ").expect("a prompt after the definition");
    p.send(":pose\r").unwrap();
    p.expect("ball: at (0.000, 0.000, 5.000) mm")
        .expect("the object defined over three lines");

    // Completion of a name defined so far: `ba` + Tab is `ball`.
    p.send(":pose ba\t").unwrap();
    p.send("\r").unwrap();
    p.expect("ball").expect("the completed name");
    p.expect("5.000").expect("its pose");

    // Completion of a keyword, then Ctrl-C cancels the line unrun.
    p.send("GUARD\t").unwrap();
    p.expect("GUARDED_MOVE").expect("the completed keyword");
    p.send(ControlCode::EndOfText).unwrap();
    p.expect("dexl> ").expect("a fresh prompt after Ctrl-C");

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
