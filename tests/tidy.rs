//! House rules checked on the source tree (rust-analyzer's tidy test): every Rust
//! module opens with a `//!` line saying its role; imports follow the layers of
//! ARCHITECTURE.md; every error code the runtime reports is in the registry.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_module_states_its_role() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for d in [
        "src",
        "lang/src",
        "runtime/src",
        "benches",
        "tests",
        "fuzz/fuzz_targets",
    ] {
        rust_files(&root.join(d), &mut files);
    }
    assert!(files.len() > 10, "found only {} files", files.len());
    let missing: Vec<_> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            !first.starts_with("//!")
        })
        .map(|f| f.strip_prefix(root).unwrap_or(f).display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "modules without a `//!` role line: {missing:#?}"
    );
}

/// The import rules of ARCHITECTURE.md as (files the rule covers, forbidden text, why).
/// A file is covered when its path (relative to the workspace root) starts with
/// one of the prefixes.
const LAYERS: &[(&[&str], &str, &str)] = &[
    (
        &["lang/"],
        "dexl_runtime",
        "the language crate imports no runtime",
    ),
    (
        COMPUTATION,
        "dexl_lang::program",
        "only the interpreter and the backends know the program",
    ),
    (
        COMPUTATION,
        "crate::interp",
        "computation modules do not know the interpreter",
    ),
    (
        COMPUTATION,
        "crate::backend",
        "computation modules do not know the backends",
    ),
    (
        &["runtime/src/backend/"],
        "crate::interp",
        "backends are built from the world, not from the interpreter",
    ),
];

/// The runtime's pure computation modules.
const COMPUTATION: &[&str] = &[
    "runtime/src/math/",
    "runtime/src/geometry/",
    "runtime/src/hand/",
    "runtime/src/contact/",
    "runtime/src/grasp/",
    "runtime/src/control/",
];

/// Every violation of [`LAYERS`] in `files` (path relative to the root, text), as
/// `path:line: why (`text`)`. Comments are not imports and are skipped.
fn layer_violations(files: &[(String, String)]) -> Vec<String> {
    let mut out = Vec::new();
    for (path, text) in files {
        let path = path.replace('\\', "/");
        for (prefixes, forbidden, why) in LAYERS {
            if !prefixes.iter().any(|p| path.starts_with(p)) {
                continue;
            }
            for (n, line) in text.lines().enumerate() {
                let code = line.trim_start();
                if code.starts_with("//") {
                    continue;
                }
                if code.contains(forbidden) {
                    out.push(format!("{path}:{}: {why} (`{}`)", n + 1, code.trim()));
                }
            }
        }
    }
    out
}

fn tree(dirs: &[&str]) -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for d in dirs {
        rust_files(&root.join(d), &mut files);
    }
    files
        .into_iter()
        .map(|f| {
            let rel = f.strip_prefix(root).unwrap_or(&f).display().to_string();
            (rel, std::fs::read_to_string(&f).unwrap_or_default())
        })
        .collect()
}

#[test]
fn imports_follow_the_layers() {
    let files = tree(&["lang", "runtime/src"]);
    assert!(files.len() > 10, "found only {} files", files.len());
    let v = layer_violations(&files);
    assert!(
        v.is_empty(),
        "imports against ARCHITECTURE.md:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_layer_rules_catch_a_wrong_import() {
    let files = vec![
        (
            "lang/src/check/mod.rs".to_string(),
            "//! role\nuse dexl_runtime::interp::RunError;\n".to_string(),
        ),
        (
            "runtime/src/grasp/gfo.rs".to_string(),
            "//! role\n// dexl_lang::program in a comment is fine\nuse dexl_lang::program::Grasp;\n"
                .to_string(),
        ),
        (
            "runtime/src/interp/run.rs".to_string(),
            "use dexl_lang::program::Program;\n".to_string(),
        ),
    ];
    let v = layer_violations(&files);
    assert_eq!(v.len(), 2, "{v:#?}");
    assert!(v[0].starts_with("lang/src/check/mod.rs:2:"), "{}", v[0]);
    assert!(v[1].starts_with("runtime/src/grasp/gfo.rs:3:"), "{}", v[1]);
}

#[test]
fn run_errors_name_their_code_by_enum() {
    // A run error's code is a `RunCode` variant, so it cannot drift from the
    // registry; a code written as a string literal in the runtime or the binary is
    // one that bypassed it.
    let mut literal = Vec::new();
    for (path, text) in tree(&["runtime/src", "src"]) {
        for (n, line) in text.lines().enumerate() {
            let code_part = line.split("//").next().unwrap_or("");
            if code_part.contains("\"dexl::") {
                literal.push(format!("{path}:{}: {}", n + 1, line.trim()));
            }
        }
    }
    assert!(
        literal.is_empty(),
        "write these codes as `RunCode` variants (lang/src/run_error.rs):\n{}",
        literal.join("\n")
    );
}

#[test]
fn run_codes_are_unique_and_documented() {
    use dexl_lang::run_error::RunCode;
    let mut seen = std::collections::HashSet::new();
    for c in RunCode::ALL {
        assert!(seen.insert(c.as_str()), "{} twice", c.as_str());
        assert!(c.as_str().starts_with("dexl::"), "{}", c.as_str());
        assert!(!c.meaning().is_empty(), "{} has no meaning", c.as_str());
    }
    let running =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/running.md"))
            .expect("docs/running.md");
    let missing: Vec<&str> = RunCode::ALL
        .iter()
        .map(|c| c.as_str())
        .filter(|c| !running.contains(c))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/running.md does not list {missing:?}"
    );
}
