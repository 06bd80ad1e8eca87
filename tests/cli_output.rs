//! The command line as a user meets it: exit codes stated in `--help`, colour only
//! when asked for (or on a terminal without NO_COLOR), JSON diagnostics with
//! line:column spans, the file name in `fmt` errors, singular counts, and CSV
//! traces with a header even when no step ran.

use std::path::PathBuf;
use std::process::{Command, Output};

fn dexl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dexl"))
        .args(args)
        .env_remove("NO_COLOR")
        .output()
        .expect("dexl runs")
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dexl-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write script");
    p
}

const ONE_ERROR: &str = "object ball = sphere(radius = 20 mm) { mass = 50 gg }\n";

#[test]
fn help_states_the_exit_codes_and_the_color_flag() {
    let out = dexl(&["--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for needle in ["Exit codes:", "  0  ", "  1  ", "  2  ", "--color"] {
        assert!(help.contains(needle), "--help lacks {needle:?}:\n{help}");
    }
}

#[test]
fn one_error_is_counted_in_the_singular_and_never_coloured_in_a_pipe() {
    let p = scratch("one_error.dex", ONE_ERROR);
    let out = dexl(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(": 1 error\n"), "{err}");
    assert!(!err.contains("error(s)"), "{err}");
    // stderr is a pipe here: `auto` means no colour.
    assert!(!err.contains('\x1b'), "escape codes in a pipe:\n{err}");
    let never = dexl(&["check", "--color", "never", p.to_str().unwrap()]);
    assert!(!String::from_utf8_lossy(&never.stderr).contains('\x1b'));
    let always = dexl(&["check", "--color", "always", p.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&always.stderr).contains('\x1b'));
}

#[test]
fn check_json_prints_the_diagnostics_with_line_and_column() {
    let p = scratch("json_error.dex", &format!("// a comment\n{ONE_ERROR}"));
    let out = dexl(&["check", "--json", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("the diagnostics are JSON on stdout");
    assert_eq!(v["status"], "error");
    assert_eq!(v["errors"], 1);
    let d = &v["diagnostics"][0];
    assert_eq!(d["code"], "dexl::unit::unknown");
    let span = &d["span"];
    // `gg` on line 2, after the 13 bytes of the comment line.
    let col = ONE_ERROR.find("gg").unwrap();
    assert_eq!(span["line"], 2);
    assert_eq!(span["column"], col + 1);
    assert_eq!(span["start"], 13 + col);
    assert_eq!(span["end"], 13 + col + 2);
    assert_eq!(span["end_column"], col + 3);
    assert!(span["file"].as_str().unwrap().ends_with("json_error.dex"));
}

#[test]
fn fmt_errors_name_the_file() {
    let p = scratch("fmt_error.dex", ONE_ERROR);
    let out = dexl(&["fmt", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fmt_error.dex"), "{err}");
    assert!(!err.contains("<input>"), "{err}");
}

#[test]
fn a_run_without_steps_writes_a_csv_header() {
    let p = scratch("no_steps.dex", "let x = 1 mm\n");
    let csv = p.with_extension("csv");
    let out = dexl(&["run", p.to_str().unwrap(), "--trace", csv.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("the trace is written");
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(text.starts_with("t,move,x,y,z,"), "{text}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("(0 steps,"));
}

#[test]
fn a_trace_starts_at_t_0_and_writes_plain_decimals() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("tests/scripts/run/translate_profiles.dex");
    let csv = scratch("profiles.csv", "");
    let out = dexl(&[
        "run",
        script.to_str().unwrap(),
        "--trace",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("the trace is written");
    let first = text.lines().nth(1).expect("a first record");
    assert!(first.starts_with("0,0,"), "first record: {first}");
    for cell in text.lines().skip(1).flat_map(|l| l.split(',')) {
        let exp = cell.contains('e') && cell.parse::<f64>().is_ok();
        assert!(!exp, "a number with an exponent: {cell}");
    }
}

#[test]
fn run_json_of_a_script_that_does_not_check_prints_its_diagnostics() {
    let p = scratch("run_json_error.dex", ONE_ERROR);
    let out = dexl(&["run", "--json", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(v["diagnostics"][0]["span"]["line"], 1);
}
