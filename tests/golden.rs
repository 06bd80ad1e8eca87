//! Golden script tests: one test per file.
//!
//! - `tests/scripts/ok/*.dex` must check clean; `NAME.json` holds the checked
//!   program and `NAME.fmt` the formatted text (formatting it again is a no-op).
//! - `tests/scripts/err/*.dex` must fail; `NAME.err` holds the rendered
//!   diagnostics (unicode, no colour, width 80).
//! - `examples/*.dex`, `stdlib/**/*.dex` and every ```dex block of
//!   `docs/language.md` must check clean and be formatted.
//! - every diagnostic code of `dexl_lang::diag::CODES` appears in some `.err` file.
//! - `tests/scripts/run/*.dex` and every `examples/*.dex` are run on the backend
//!   they name; `NAME.out` (for examples `tests/scripts/run/examples/NAME.out`)
//!   holds the run summary (`RunReport::to_text`) followed, when the run failed,
//!   by the rendered run error.
//!
//! - `docs/tutorial.md`: its ```dex blocks are fed in order to one session, and
//!   the ```text block after each holds what the block printed (none when it
//!   printed nothing).
//! - `tests/scripts/repl/*.in` are fed to `dexl repl` on a pipe (no prompt, no
//!   colour, run from the repository's root); `NAME.out` holds what it printed.
//!
//! `DEXL_BLESS=1 cargo test --test golden` rewrites the expectations.

mod common;

use libtest_mimic::{Arguments, Failed, Trial};
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bless() -> bool {
    std::env::var_os("DEXL_BLESS").is_some_and(|v| v == "1")
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root())
        .unwrap_or(p)
        .to_string_lossy()
        .replace('\\', "/")
}

fn dex_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "dex"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Compares `actual` with the file `path`, or rewrites it when blessing.
fn expect_file(path: &Path, actual: &str) -> Result<(), Failed> {
    if bless() {
        fs::write(path, actual).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        return Ok(());
    }
    let expected = fs::read_to_string(path).map_err(|e| {
        format!(
            "missing expectation {} ({e}); run with DEXL_BLESS=1",
            rel(path)
        )
    })?;
    if expected != actual {
        return Err(format!(
            "{} differs (DEXL_BLESS=1 to accept)\n--- expected\n{expected}\n--- actual\n{actual}",
            rel(path)
        )
        .into());
    }
    Ok(())
}

fn ok_script(path: PathBuf) -> Result<(), Failed> {
    let name = rel(&path);
    let text = fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let program = dexl_lang::check_source(&name, &text).map_err(|d| d.render())?;
    let json = serde_json::to_string_pretty(&program).map_err(|e| e.to_string())? + "\n";
    expect_file(&path.with_extension("json"), &json)?;
    // The dump reads back (the runtime may load programs from JSON).
    let back: dexl_lang::Program =
        serde_json::from_str(&json).map_err(|e| format!("{name}: JSON does not read back: {e}"))?;
    if back.statements.len() != program.statements.len() || back.hands.len() != program.hands.len()
    {
        return Err(format!("{name}: JSON round trip lost statements or hands").into());
    }
    let formatted = dexl_lang::format_source(&text).map_err(|d| d.render())?;
    expect_file(&path.with_extension("fmt"), &formatted)?;
    let again = dexl_lang::format_source(&formatted).map_err(|d| d.render())?;
    if again != formatted {
        return Err(format!("formatting {name} twice changes it:\n{again}").into());
    }
    // The formatted script means the same program.
    let p2 = dexl_lang::check_source(&name, &formatted).map_err(|d| d.render())?;
    if strip_spans(serde_json::to_value(&p2).map_err(|e| e.to_string())?)
        != strip_spans(serde_json::to_value(&program).map_err(|e| e.to_string())?)
    {
        return Err(format!("formatting {name} changed its meaning").into());
    }
    Ok(())
}

/// The program without its source positions (formatting moves them).
fn strip_spans(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(
            m.into_iter()
                .filter(|(k, _)| k != "span")
                .map(|(k, v)| (k, strip_spans(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(strip_spans).collect()),
        other => other,
    }
}

fn err_script(path: PathBuf) -> Result<(), Failed> {
    let name = rel(&path);
    let bytes = fs::read(&path).map_err(|e| e.to_string())?;
    match dexl_lang::check_bytes(&name, &bytes) {
        Ok(_) => Err(format!("{name} checked clean, but it is an error script").into()),
        Err(d) => expect_file(&path.with_extension("err"), &d.render()),
    }
}

/// The text `dexl run` prints for a script: the summary, then the rendered error.
fn run_output(path: &Path) -> Result<String, Failed> {
    use dexl_runtime::interp::trace::NullSink;
    use dexl_runtime::interp::{RunOptions, Session};
    let name = rel(path);
    let text = fs::read_to_string(path).map_err(|e| e.to_string())?;
    // As `dexl run` does: a session fed the whole file.
    let mut session = Session::new(RunOptions::default());
    let report = session
        .eval(&name, &text, &mut NullSink)
        .map_err(|d| d.render())?
        .report;
    for r in &report.reports {
        forces_balance(r).map_err(|e| format!("{name}: {e}"))?;
    }
    let mut out = report.to_text();
    if let Some(e) = &report.error {
        out.push_str(&session.render_run_error(e));
    }
    Ok(out)
}

/// Every `report forces` with contacts balances its external wrench: the residual
/// |Σ f_i + F| + |Σ (p_i × f_i + m_i) + M| is at most 1e-9 (1 + |w|), computed here
/// from the printed forces, points and wrench, not taken from the report.
fn forces_balance(r: &serde_json::Value) -> Result<(), String> {
    if r["kind"] != "forces" || r["contacts"].as_array().is_none_or(|c| c.is_empty()) {
        return Ok(());
    }
    let (res, wn) = common::wrench_residual(r)?;
    if res > 1e-9 * (1.0 + wn) {
        return Err(format!(
            "`report forces` by {} leaves {res:.3e} of its wrench ({wn:.3e}) unbalanced",
            r["method"]
        ));
    }
    Ok(())
}

fn run_script(path: PathBuf, expected: PathBuf) -> Result<(), Failed> {
    expect_file(&expected, &run_output(&path)?)
}

/// A run script of the suite is also formatted.
fn own_run_script(path: PathBuf, expected: PathBuf) -> Result<(), Failed> {
    let text = fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let f = dexl_lang::format_source(&text).map_err(|d| d.render())?;
    if f != text {
        let name = rel(&path);
        return Err(format!("{name} is not formatted; run `dexl fmt {name}`").into());
    }
    run_script(path, expected)
}

/// A REPL transcript: the input on `dexl repl`'s stdin, its output beside it.
fn repl_script(path: PathBuf) -> Result<(), Failed> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let input = fs::read(&path).map_err(|e| e.to_string())?;
    let mut child = Command::new(env!("CARGO_BIN_EXE_dexl"))
        .arg("repl")
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start dexl: {e}"))?;
    child
        .stdin
        .take()
        .ok_or("no stdin")?
        .write_all(&input)
        .map_err(|e| e.to_string())?;
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let mut text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.stderr.is_empty() {
        text.push_str("--- stderr\n");
        text.push_str(&String::from_utf8_lossy(&out.stderr));
    }
    if !out.status.success() {
        text.push_str(&format!("--- exit {}\n", out.status));
    }
    expect_file(&path.with_extension("out"), &text)
}

fn clean_script(path: PathBuf) -> Result<(), Failed> {
    let name = rel(&path);
    let text = fs::read_to_string(&path).map_err(|e| e.to_string())?;
    dexl_lang::check_source(&name, &text).map_err(|d| d.render())?;
    let f = dexl_lang::format_source(&text).map_err(|d| d.render())?;
    if f != text {
        return Err(format!("{name} is not formatted; run `dexl fmt {name}`").into());
    }
    Ok(())
}

/// The ```dex blocks of the language reference.
fn doc_blocks() -> Vec<(usize, String)> {
    let text = fs::read_to_string(root().join("docs/language.md")).unwrap_or_default();
    let mut out = Vec::new();
    let mut cur: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match &mut cur {
            None if line.trim_start() == "```dex" => cur = Some((i + 1, String::new())),
            Some((start, body)) => {
                if line.trim_start() == "```" {
                    out.push((*start, std::mem::take(body)));
                    cur = None;
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
            None => {}
        }
    }
    out
}

/// The tutorial's blocks: (line of the fence, language, body).
fn md_blocks(text: &str) -> Vec<(usize, String, String)> {
    let mut out = Vec::new();
    let mut cur: Option<(usize, String, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match &mut cur {
            None => {
                if let Some(lang) = line.strip_prefix("```") {
                    cur = Some((i + 1, lang.trim().to_string(), String::new()));
                }
            }
            Some((start, lang, body)) => {
                if line == "```" {
                    out.push((*start, std::mem::take(lang), std::mem::take(body)));
                    cur = None;
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
        }
    }
    out
}

/// Runs the tutorial's ```dex blocks in one session; with `DEXL_BLESS=1` rewrites
/// the ```text block after each with what it printed.
fn tutorial() -> Result<(), Failed> {
    use dexl_runtime::interp::trace::NullSink;
    use dexl_runtime::interp::{RunOptions, Session};
    let path = root().join("docs/tutorial.md");
    let text = fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let blocks = md_blocks(&text);
    let mut session = Session::new(RunOptions::default());
    let mut outputs: Vec<(usize, String)> = Vec::new();
    let mut failures = Vec::new();
    for (i, (line, lang, body)) in blocks.iter().enumerate() {
        if lang != "dex" {
            continue;
        }
        let name = format!("docs/tutorial.md:{line}");
        let out = match session.eval(&name, body, &mut NullSink) {
            Ok(o) => {
                let mut s = o.report.entries_text();
                if let Some(e) = &o.report.error {
                    s.push_str(&session.render_run_error(e));
                }
                s
            }
            Err(d) => d.render(),
        };
        let shown = match blocks.get(i + 1) {
            Some((_, l, b)) if l == "text" => Some(b.as_str()),
            _ => None,
        };
        if shown.unwrap_or("") != out {
            failures.push(format!(
                "the block at line {line} prints\n{out}\nbut the tutorial shows\n{}",
                shown.unwrap_or("(nothing)\n")
            ));
        }
        outputs.push((*line, out));
    }
    if bless() {
        // Rebuild the file: after each ```dex block, the old output block (and
        // the blank line before it) gives way to the new one.
        let src: Vec<&str> = text.lines().collect();
        let mut lines: Vec<String> = Vec::new();
        let mut i = 0;
        while i < src.len() {
            lines.push(src[i].to_string());
            if src[i] != "```dex" {
                i += 1;
                continue;
            }
            let start = i + 1;
            i += 1;
            while i < src.len() && src[i] != "```" {
                lines.push(src[i].to_string());
                i += 1;
            }
            lines.push("```".into());
            i += 1;
            let mut j = i;
            while j < src.len() && src[j].trim().is_empty() {
                j += 1;
            }
            if j < src.len() && src[j] == "```text" {
                j += 1;
                while j < src.len() && src[j] != "```" {
                    j += 1;
                }
                i = j + 1;
            }
            let out = outputs
                .iter()
                .find(|(ln, _)| *ln == start)
                .map_or("", |(_, o)| o.as_str());
            if !out.is_empty() {
                lines.push(String::new());
                lines.push("```text".into());
                lines.extend(out.lines().map(str::to_string));
                lines.push("```".into());
            }
        }
        let new = lines.join("\n") + "\n";
        fs::write(&path, new).map_err(|e| e.to_string())?;
        return Ok(());
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("\n").into())
    }
}

fn codes_covered() -> Result<(), Failed> {
    let mut all = String::new();
    let dir = root().join("tests/scripts/err");
    for e in fs::read_dir(&dir).map_err(|e| e.to_string())? {
        let p = e.map_err(|e| e.to_string())?.path();
        if p.extension().is_some_and(|x| x == "err") {
            all.push_str(&fs::read_to_string(&p).map_err(|e| e.to_string())?);
        }
    }
    let missing: Vec<&str> = dexl_lang::diag::CODES
        .iter()
        .map(|(c, _)| *c)
        .filter(|c| !all.lines().any(|l| l.trim() == *c))
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!("no error script shows {}", missing.join(", ")).into())
    }
}

fn main() {
    let args = Arguments::from_args();
    let r = root();
    let mut trials = Vec::new();
    for p in dex_files(&r.join("tests/scripts/ok")) {
        let n = format!(
            "ok::{}",
            p.file_stem().unwrap_or_default().to_string_lossy()
        );
        trials.push(Trial::test(n, move || ok_script(p)));
    }
    for p in dex_files(&r.join("tests/scripts/err")) {
        let n = format!(
            "err::{}",
            p.file_stem().unwrap_or_default().to_string_lossy()
        );
        trials.push(Trial::test(n, move || err_script(p)));
    }
    for p in dex_files(&r.join("tests/scripts/run")) {
        let n = format!(
            "run::{}",
            p.file_stem().unwrap_or_default().to_string_lossy()
        );
        let out = p.with_extension("out");
        trials.push(Trial::test(n, move || own_run_script(p, out)));
    }
    let mut repl_inputs: Vec<PathBuf> = fs::read_dir(r.join("tests/scripts/repl"))
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "in"))
                .collect()
        })
        .unwrap_or_default();
    repl_inputs.sort();
    for p in repl_inputs {
        let n = format!(
            "repl::{}",
            p.file_stem().unwrap_or_default().to_string_lossy()
        );
        trials.push(Trial::test(n, move || repl_script(p)));
    }
    for p in dex_files(&r.join("examples")) {
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let out = r.join(format!("tests/scripts/run/examples/{stem}.out"));
        trials.push(Trial::test(format!("run::examples::{stem}"), move || {
            run_script(p, out)
        }));
    }
    for dir in ["examples", "stdlib/hands", "stdlib/shapes"] {
        for p in dex_files(&r.join(dir)) {
            let n = format!(
                "{}::{}",
                dir.replace('/', "::"),
                p.file_stem().unwrap_or_default().to_string_lossy()
            );
            trials.push(Trial::test(n, move || clean_script(p)));
        }
    }
    for (line, block) in doc_blocks() {
        trials.push(Trial::test(
            format!("docs::language_md_line_{line}"),
            move || {
                let name = format!("docs/language.md:{line}");
                dexl_lang::check_source(&name, &block)
                    .map(|_| ())
                    .map_err(|d| Failed::from(d.render()))
            },
        ));
    }
    trials.push(Trial::test("err::every_code_has_a_script", codes_covered));
    trials.push(Trial::test("docs::tutorial", tutorial));
    trials.push(Trial::test("docs::every_code_is_documented", || {
        let doc = fs::read_to_string(root().join("docs/language.md")).map_err(|e| e.to_string())?;
        let missing: Vec<&str> = dexl_lang::diag::CODES
            .iter()
            .map(|(c, _)| *c)
            .filter(|c| !doc.contains(&format!("`{c}`")))
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(format!("docs/language.md does not list {}", missing.join(", ")).into())
        }
    }));
    libtest_mimic::run(&args, trials).exit();
}
