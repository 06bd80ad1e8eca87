//! The command line as a user meets it: `dexl plot` and `dexl run --plot` write
//! SVG pictures whose panels, series, legends and move marks are read back from
//! the XML; every flag of every subcommand's `--help` has its line of help;
//! `--quiet` prints nothing on success.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dexl() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dexl"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&d).expect("a temporary folder");
    d.join(name)
}

/// Every `<text>` of an SVG file, in document order.
fn svg_texts(path: &Path) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).expect("the picture");
    let doc = roxmltree::Document::parse(&text).expect("the picture is XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let texts = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    let lines = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .count();
    (texts, lines)
}

#[test]
fn plot_draws_a_panel_per_quantity_a_series_per_finger_and_the_moves() {
    let trace = tmp("guarded.jsonl");
    let st = dexl()
        .args(["run", "tests/scripts/run/guarded_contact.dex", "--trace"])
        .arg(&trace)
        .status()
        .expect("dexl run");
    assert!(st.success());
    let svg = tmp("guarded.svg");
    let out = dexl()
        .arg("plot")
        .arg(&trace)
        .arg("-o")
        .arg(&svg)
        .args(["--what", "forces,margins"])
        .output()
        .expect("dexl plot");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (texts, lines) = svg_texts(&svg);
    for title in [
        "normal force",
        "tangential force",
        "friction-cone margin",
        "t (s)",
    ] {
        assert!(
            texts.iter().any(|t| t == title),
            "no `{title}` in {texts:?}"
        );
    }
    // One legend entry per finger in each of the three panels.
    for f in ["f1", "f2", "f3"] {
        assert_eq!(
            texts.iter().filter(|t| *t == f).count(),
            3,
            "{f} in {texts:?}"
        );
    }
    // Three fingers in three panels, plus one move mark per panel (a path).
    assert!(lines >= 9, "{lines} polylines");
    assert!(
        texts.iter().any(|t| t == "move 1 ends"),
        "the move's end is marked: {texts:?}"
    );
}

#[test]
fn run_plot_marks_each_move_with_its_stop_reason() {
    let svg = tmp("run_plot.svg");
    let out = dexl()
        .args([
            "run",
            "tests/scripts/run/guarded_contact.dex",
            "--quiet",
            "--plot",
        ])
        .arg(&svg)
        .output()
        .expect("dexl run --plot");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "--quiet prints no summary");
    let (texts, _) = svg_texts(&svg);
    assert!(
        texts.iter().any(|t| t == "move 1: contact(peg, table)"),
        "the stop reason is marked: {texts:?}"
    );
    for title in ["normal force", "friction-cone margin", "object position"] {
        assert!(
            texts.iter().any(|t| t == title),
            "no `{title}` in {texts:?}"
        );
    }
    for axis in ["x", "y", "z"] {
        assert!(
            texts.iter().any(|t| t == axis),
            "no series {axis}: {texts:?}"
        );
    }
    assert!(
        !svg.with_extension("trace.jsonl").exists(),
        "the temporary trace is removed"
    );
}

#[test]
fn plot_refuses_a_file_that_is_not_a_trace() {
    let out = dexl()
        .args(["plot", "Cargo.toml", "-o"])
        .arg(tmp("bad.svg"))
        .output()
        .expect("dexl plot");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a JSON-lines trace record"), "{err}");
}

#[test]
fn every_flag_of_every_subcommand_has_a_line_of_help() {
    for sub in [
        None,
        Some("check"),
        Some("run"),
        Some("fmt"),
        Some("repl"),
        Some("plot"),
        Some("sweep"),
        Some("sweep merge"),
    ] {
        let mut c = dexl();
        if let Some(s) = sub {
            c.args(s.split(' '));
        }
        let out = c.arg("-h").output().expect("dexl -h");
        let help = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "{help}");
        let flags: Vec<&str> = help
            .lines()
            .filter(|l| l.trim_start().starts_with('-'))
            .collect();
        assert!(!flags.is_empty(), "{sub:?}: {help}");
        for l in flags {
            // `  -o, --output <FILE>  Picture to write`: the flag, then its help.
            let described = l
                .trim_start()
                .split("  ")
                .filter(|p| !p.trim().is_empty())
                .count()
                >= 2;
            assert!(described, "{sub:?}: a flag without help: `{l}`\n{help}");
        }
    }
}
