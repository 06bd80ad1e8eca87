//! The command line under hostile conditions: output that cannot be written
//! (`/dev/full`, a closed pipe), Ctrl-C during a run, and the warning before a
//! long run. Each runs the `dexl` binary.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn dexl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dexl"))
}

/// A scratch file under the target directory.
fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("scratch file");
    p
}

/// A script with a thousand errors: more than 64 KiB of diagnostics.
fn many_errors() -> PathBuf {
    let mut s = String::new();
    for i in 0..1000 {
        s.push_str(&format!("let v{i} = 1 qq\n"));
    }
    scratch("many_errors.dex", &s)
}

/// A held peg and one free move of `seconds` at 1 ms.
fn long_move(seconds: u64) -> String {
    format!(
        "use hand karlsruhe\nset timestep = 1 ms\n\
         object peg = cylinder(radius = 6 mm, height = 60 mm) {{\n    mass = 40 g\n    pose = at (0, 0, -150) mm\n}}\n\
         grasp peg with karlsruhe {{\n\
         \x20   f1: PF at surface(angle = 270 deg, z = 10 mm) mu = 0.5\n\
         \x20   f2: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5\n\
         \x20   f3: PF at surface(angle = 150 deg, z = 10 mm) mu = 0.5\n}}\n\
         FREE_MOVE translate (0, 0, 1) mm in {seconds} s\n"
    )
}

fn dev_full() -> Option<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .ok()
}

#[test]
fn a_full_stderr_is_exit_2_without_a_panic() {
    let Some(full) = dev_full() else { return };
    let out = dexl()
        .arg("check")
        .arg(many_errors())
        .stderr(full)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2), "{out:?}");
}

#[test]
fn a_full_stdout_is_exit_2_not_0() {
    let Some(full) = dev_full() else { return };
    let script = scratch("short.dex", &long_move(0).replace("in 0 s", "in 0.01 s"));
    let out = dexl()
        .args(["run", "--json"])
        .arg(&script)
        .stdout(full)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("cannot write to stdout"), "{err}");
}

#[test]
fn a_closed_pipe_ends_quietly_with_exit_2() {
    // The checked program of 2,000 objects is megabytes of JSON: far more than a
    // pipe holds, so the writer meets the closed pipe.
    let mut src = String::new();
    for i in 0..2000 {
        src.push_str(&format!(
            "object b{i} = sphere(radius = 10 mm) {{ mass = 10 g }}\n"
        ));
    }
    let p = scratch("many_objects.dex", &src);
    let mut child = dexl()
        .arg("check")
        .arg("--json")
        .arg(&p)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    // Read a little, then close the pipe.
    let mut pipe = child.stdout.take().expect("piped");
    let mut buf = [0u8; 16];
    let _ = pipe.read(&mut buf);
    drop(pipe);
    let out = child.wait_with_output().expect("ends");
    assert_eq!(out.status.code(), Some(2), "{:?}", out.status);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn ctrl_c_finishes_the_step_flushes_the_trace_and_exits_130() {
    let script = scratch("long.dex", &long_move(3600));
    let trace = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli/long.jsonl");
    let _ = std::fs::remove_file(&trace);
    let child = dexl()
        .arg("run")
        .arg(&script)
        .arg("--trace")
        .arg(&trace)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    // Wait until steps are being traced, then interrupt.
    let mut waited = 0;
    while std::fs::metadata(&trace).map_or(0, |m| m.len()) < 10_000 && waited < 600 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        waited += 1;
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let out = child.wait_with_output().expect("ends");
    assert_eq!(out.status.code(), Some(130), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("failed after"), "{stdout}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("dexl::run::interrupted"), "{stderr}");
    assert!(
        stderr.contains("warning"),
        "a 3.6e6-step run is announced: {stderr}"
    );
    let text = std::fs::read_to_string(&trace).expect("trace");
    assert!(text.ends_with('\n'), "torn last line");
    for l in text.lines() {
        serde_json::from_str::<serde_json::Value>(l).expect("every trace line is JSON");
    }
}

#[test]
fn check_refuses_what_run_refuses() {
    for (src, code) in [
        ("expect f1.normal < 1 N\n", "dexl::move::no_grasp"),
        (
            "expect final joint(f1.q2) < 120 deg\n",
            "dexl::grasp::finger",
        ),
        // A contact in the air, 3 mm above a cone's peak (issue 10).
        (
            "object c = cone(radius = 30 mm, height = 40 mm) { mass = 50 g }\n\
             grasp c {\n  top: PF at point (0, 0, 43) mm normal (0, 0, -1) mu = 0.5\n  \
             base: PF at point (0, 0, 0) mm normal (0, 0, 1) mu = 0.5\n}\nreport grasp\n",
            "dexl::range::surface",
        ),
        // Barkat's model asked of another hand (issue 10).
        (
            "use hand karlsruhe\nobject peg = cylinder(radius = 6 mm, height = 60 mm) { mass = 40 g }\n\
             grasp peg with karlsruhe {\n  f1: PF at surface(angle = 270 deg, z = 10 mm) mu = 0.5\n  \
             f2: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5\n  \
             f3: PF at surface(angle = 150 deg, z = 10 mm) mu = 0.5\n}\n\
             report forces with barkat(s_max = 10 N)\n",
            "dexl::force::barkat_hand",
        ),
    ] {
        let p = scratch("refused.dex", src);
        let check = dexl().arg("check").arg(&p).output().expect("runs");
        let run = dexl().arg("run").arg(&p).output().expect("runs");
        assert_eq!(check.status.code(), Some(1), "{src}");
        assert_eq!(run.status.code(), Some(1), "{src}");
        let (c, r) = (
            String::from_utf8_lossy(&check.stderr),
            String::from_utf8_lossy(&run.stderr),
        );
        assert!(c.contains(code) && r.contains(code), "{src}: {c}\n{r}");
    }
}

/// A sliding contact on a backend chosen on the command line, which the checker
/// cannot see: the run refuses it with the checker's code, `dexl::run::sliding`,
/// before any step (issue 10, sliding contacts).
#[test]
fn run_refuses_a_slide_on_rapier_chosen_by_flag() {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scripts/run/sliding_contact.dex");
    let out = dexl()
        .args(["run", "--backend", "rapier"])
        .arg(&p)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("dexl::run::sliding") && err.contains("rapier backend"),
        "{err}"
    );
}
