//! The 3-D replay as a user meets it: `dexl run --replay` and `dexl replay` write a
//! page, refuse a malformed trace or a missing or wrong script with a coded
//! diagnostic, and the page works in a real headless Chromium: it loads with no
//! error, its own self-test (`#selftest`) steps the slider and finds every picture
//! painted and the pictures different, a run without a move shows its bodies, and a
//! screenshot is taken. Without Chromium
//! the browser test fails when `CI` is set and says it was skipped otherwise.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = root()
        .join("target")
        .join("replay-tests")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a scratch folder");
    d
}

fn dexl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dexl"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .expect("dexl runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The peg-in-hole run with its trace, report and page, written once per test.
fn peg_run(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let trace = dir.join("peg.jsonl");
    let page = dir.join("peg.html");
    let o = dexl(&[
        "run",
        "examples/peg_in_hole.dex",
        "--trace",
        trace.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = dir.join("peg.json");
    std::fs::write(&report, &o.stdout).expect("the report written");
    (trace, report, page)
}

#[test]
fn run_and_replay_write_pages_with_the_moves_and_their_stop_reasons() {
    let dir = scratch("pages");
    let (trace, report, page) = peg_run(&dir);
    let text = std::fs::read_to_string(&page).expect("the page");
    assert!(text.starts_with("<!doctype html>"));
    assert!(!text.contains("@@"), "a template marker is left");
    assert!(
        text.contains("contact(peg, table)"),
        "the guarded move's stop reason"
    );
    assert!(text.contains("COMPLIANT_MOVE"));
    // No network at view time: nothing is fetched from elsewhere.
    for remote in ["src=\"http", "href=\"http", "import(\"http", "from\"http"] {
        assert!(!text.contains(remote), "the page loads {remote}…");
    }

    // The same run from its trace, with and without the report.
    let again = dir.join("again.html");
    let o = dexl(&[
        "replay",
        trace.to_str().unwrap(),
        "--script",
        "examples/peg_in_hole.dex",
        "--report",
        report.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("frames"), "{}", stderr(&o));
    let from_trace = std::fs::read_to_string(&again).expect("the page");
    assert!(from_trace.contains("contact(peg, table)"));
    let bare = dir.join("bare.html");
    let o = dexl(&[
        "replay",
        trace.to_str().unwrap(),
        "-s",
        "examples/peg_in_hole.dex",
        "-o",
        bare.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bare = std::fs::read_to_string(&bare).expect("the page");
    assert!(
        bare.contains("not in the trace"),
        "a trace alone has no stop reasons"
    );
    assert!(!bare.contains("contact(peg, table)"));
}

#[test]
fn a_malformed_trace_or_a_missing_or_wrong_script_is_a_coded_diagnostic() {
    let dir = scratch("errors");
    let (trace, _, _) = peg_run(&dir);
    let page = dir.join("p.html");
    let p = page.to_str().unwrap();
    let refuse = |args: &[&str], code: &str, exit: i32, says: &str| {
        let o = dexl(args);
        // The diagnostic's text as one line (miette wraps long messages).
        let e = stderr(&o)
            .replace('│', " ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert_eq!(o.status.code(), Some(exit), "{args:?}: {e}");
        assert!(e.contains(code), "{args:?}: no {code} in\n{e}");
        assert!(e.contains(says), "{args:?}: no `{says}` in\n{e}");
        assert!(!e.contains("panicked"), "{e}");
    };
    let peg = "examples/peg_in_hole.dex";
    refuse(
        &["replay", "no/such.jsonl", "--script", peg, "-o", p],
        "dexl::replay::trace",
        2,
        "cannot read the trace",
    );
    let bad = dir.join("bad.jsonl");
    std::fs::write(&bad, "{\"t\": 0}\nnot json\n").unwrap();
    refuse(
        &["replay", bad.to_str().unwrap(), "--script", peg, "-o", p],
        "dexl::replay::trace",
        2,
        "bad.jsonl:1: not a trace record: `fingers` is missing",
    );
    let empty = dir.join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    refuse(
        &["replay", empty.to_str().unwrap(), "--script", peg, "-o", p],
        "dexl::replay::trace",
        2,
        "holds no record",
    );
    let t = trace.to_str().unwrap();
    refuse(
        &["replay", t, "--script", "no/such.dex", "-o", p],
        "dexl::replay::script",
        2,
        "cannot read the script",
    );
    refuse(
        &["replay", t, "-o", p],
        "dexl::replay::script",
        2,
        "no --script given",
    );
    // A script that does not check, and one that did not write this trace.
    let broken = dir.join("broken.dex");
    std::fs::write(&broken, "object peg = cylinder(radius = 6 mm\n").unwrap();
    refuse(
        &["replay", t, "--script", broken.to_str().unwrap(), "-o", p],
        "dexl::replay::script",
        1,
        "does not check",
    );
    refuse(
        &["replay", t, "--script", "examples/styx_circle.dex", "-o", p],
        "dexl::replay::script",
        2,
        "is no contact of the script's grasps",
    );
    // A finger with the wrong number of joint values.
    let first = std::fs::read_to_string(&trace).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    v["fingers"][0]["q"] = serde_json::json!([0.1, 0.2]);
    let wrong = dir.join("wrong.jsonl");
    std::fs::write(&wrong, format!("{v}\n")).unwrap();
    refuse(
        &["replay", wrong.to_str().unwrap(), "--script", peg, "-o", p],
        "dexl::replay::script",
        2,
        "does not fit the script's hand",
    );
    refuse(
        &["replay", t, "--script", peg, "-o", "no/such/dir/p.html"],
        "dexl::replay::write",
        2,
        "cannot write",
    );
    assert!(!page.exists(), "a refused replay wrote a page");
}

/// Chromium, if this machine has it.
fn chromium() -> Option<PathBuf> {
    let fixed = PathBuf::from("/usr/bin/chromium");
    if fixed.exists() {
        return Some(fixed);
    }
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("chromium"))
            .find(|p| p.exists())
    })
}

/// Headless Chromium on `url` with `extra` flags, a fresh profile and no network;
/// stopped after two minutes. Its stdout and stderr go to files beside the profile
/// (a dumped DOM is larger than a pipe holds).
fn headless(chromium: &Path, profile: &Path, url: &str, extra: &[&str]) -> Output {
    let out_path = profile.with_extension("stdout");
    let err_path = profile.with_extension("stderr");
    let file = |p: &Path| std::fs::File::create(p).expect("an output file");
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            // WebGL on the CPU (SwiftShader): there is no GPU here.
            "--enable-unsafe-swiftshader",
            "--window-size=900,600",
            "--virtual-time-budget=30000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(file(&out_path))
        .stderr(file(&err_path))
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > Duration::from_secs(120) => {
                let _ = child.kill();
                panic!("chromium did not finish in two minutes");
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(100)),
            Err(e) => panic!("chromium: {e}"),
        }
    };
    Output {
        status,
        stdout: std::fs::read(&out_path).unwrap_or_default(),
        stderr: std::fs::read(&err_path).unwrap_or_default(),
    }
}

/// The text of `<pre id="selftest">` in a dumped DOM, unescaped.
fn selftest_text(dom: &str) -> Option<String> {
    let start = dom.find("<pre id=\"selftest\"")?;
    let body = &dom[start..];
    let open = body.find('>')? + 1;
    let close = body.find("</pre>")?;
    Some(
        body[open..close]
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&#39;", "'")
            .replace("&amp;", "&"),
    )
}

#[test]
fn the_page_runs_in_headless_chromium_steps_its_slider_and_paints() {
    let Some(chromium) = chromium() else {
        if std::env::var_os("CI").is_some() {
            panic!("chromium is missing (`.ci/run` installs the Debian package `chromium`)");
        }
        eprintln!("skipped: no chromium on this machine (apt-get install chromium runs this test)");
        return;
    };
    let dir = scratch("browser");
    let (_, _, page) = peg_run(&dir);
    let url = format!("file://{}#selftest", page.display());

    let o = headless(&chromium, &dir.join("profile-dom"), &url, &["--dump-dom"]);
    let dom = String::from_utf8_lossy(&o.stdout);
    assert!(
        dom.contains("<title>dexl-selftest: ok</title>"),
        "the self-test did not pass:\n{}\n--- stderr\n{}",
        selftest_text(&dom).unwrap_or_else(|| dom.chars().take(2000).collect()),
        stderr(&o)
    );
    let verdict: serde_json::Value =
        serde_json::from_str(&selftest_text(&dom).expect("the verdict")).expect("JSON");
    assert_eq!(verdict["ok"], true);
    assert_eq!(
        verdict["errors"].as_array().map(Vec::len),
        Some(0),
        "{verdict}"
    );
    assert_eq!(verdict["fingers"], 3);
    let frames = verdict["frames"].as_u64().unwrap_or(0);
    assert!(frames > 100, "{frames} frames");
    let steps = verdict["steps"].as_array().expect("the slider's steps");
    assert_eq!(steps.len(), 4, "{verdict}");
    for s in steps {
        // The slider showed the frame it was set to, and the picture is painted.
        assert_eq!(s["frame"], s["shown"], "{s}");
        let painted = s["painted"].as_f64().unwrap_or(0.0);
        assert!(painted > 0.02, "only {painted} of the canvas painted: {s}");
    }
    assert!(verdict["distinct"].as_u64().unwrap_or(0) >= 3, "{verdict}");
    let text = |i: usize, k: &str| steps[i][k].as_str().unwrap_or("").to_string();
    assert!(
        text(0, "move").contains("move 1 of 3: FREE_MOVE peg"),
        "{}",
        text(0, "move")
    );
    assert!(
        text(3, "move").contains("COMPLIANT_MOVE"),
        "{}",
        text(3, "move")
    );
    assert!(
        steps.iter().any(|s| s["stop"]
            .as_str()
            .unwrap_or("")
            .contains("contact(peg, table)")),
        "no step shows the guarded move's stop reason: {verdict}"
    );

    // A run without a move: the page shows the bodies where the script put them.
    let still = dir.join("still.html");
    let o = dexl(&[
        "run",
        "examples/montana_ellipsoid.dex",
        "--quiet",
        "--replay",
        still.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let url_still = format!("file://{}#selftest", still.display());
    let o = headless(
        &chromium,
        &dir.join("profile-still"),
        &url_still,
        &["--dump-dom"],
    );
    let dom = String::from_utf8_lossy(&o.stdout);
    let still: serde_json::Value =
        serde_json::from_str(&selftest_text(&dom).expect("the verdict")).expect("JSON");
    assert_eq!(still["ok"], true, "{still}");
    assert_eq!(still["frames"], 0, "{still}");
    assert!(still["painted"].as_f64().unwrap_or(0.0) > 0.02, "{still}");

    // A screenshot of the page after its slider steps: a 900 × 600 PNG.
    let shot = dir.join("shot.png");
    let o = headless(
        &chromium,
        &dir.join("profile-shot"),
        &url,
        &[&format!("--screenshot={}", shot.display())],
    );
    let png =
        std::fs::read(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}): {}", stderr(&o)));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let be32 = |i: usize| u32::from_be_bytes([png[i], png[i + 1], png[i + 2], png[i + 3]]);
    assert_eq!(&png[12..16], b"IHDR");
    assert_eq!((be32(16), be32(20)), (900, 600));
    let _ = std::fs::remove_dir_all(&dir);
}
