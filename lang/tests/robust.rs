//! Robustness: bad input never panics or overflows the stack; it gives diagnostics.
//! Random bytes and random token soups through parse + check + format, and the
//! edge cases of the issue: deep nesting, huge literals, invalid UTF-8, empty
//! files and 1 MB lines.

use proptest::prelude::*;

fn run(bytes: &[u8]) {
    match dexl_lang::check_bytes("fuzz.dex", bytes) {
        Ok(_) => {}
        Err(d) => {
            assert!(!d.is_empty(), "an error without diagnostics");
            let _ = d.render();
        }
    }
    if let Ok(t) = std::str::from_utf8(bytes) {
        if let Ok(f) = dexl_lang::format_source(t) {
            // Formatting is a fixed point and keeps the script parseable.
            let again = dexl_lang::format_source(&f).expect("formatted text parses");
            assert_eq!(again, f);
        }
    }
}

const TOKENS: &[&str] = &[
    "use",
    "hand",
    "karlsruhe",
    "backend",
    "rapier",
    "set",
    "timestep",
    "=",
    "1",
    "ms",
    "object",
    "peg",
    "cylinder",
    "(",
    ")",
    "radius",
    "6",
    "mm",
    ",",
    "height",
    "60",
    "{",
    "}",
    "mass",
    "40",
    "g",
    "pose",
    "at",
    "rot",
    "z",
    "90",
    "deg",
    "fixture",
    "block",
    "plate_with_hole",
    "size",
    "grasp",
    "with",
    "f1",
    "f2",
    ":",
    "PF",
    "SF",
    "P",
    "surface",
    "angle",
    "mu",
    "0.5",
    "normal_force",
    "<=",
    ">=",
    "<",
    ">",
    "10",
    "N",
    "mN",
    "forces",
    "fx",
    "fz",
    "my",
    "in",
    "[",
    "]",
    "-",
    "+",
    "*",
    "/",
    "task",
    "insert",
    "depth",
    "FREE_MOVE",
    "GUARDED_MOVE",
    "COMPLIANT_MOVE",
    "translate",
    "screw",
    "axis",
    "pitch",
    "rotate",
    "circle",
    "path",
    "to",
    "s",
    "force",
    "stable",
    "min_security",
    "optimal",
    "over",
    "until",
    "contact",
    "or",
    "and",
    "slip",
    "any",
    "timeout",
    "stiffness",
    "linear",
    "angular",
    "N/mm",
    "N*mm/rad",
    "damping",
    "ratio",
    "report",
    "expect",
    "final",
    "within",
    "of",
    "load",
    "moment",
    "repeat",
    "let",
    "x",
    ".",
    "normal",
    "\n",
    "// c\n",
    "1e400",
    "finger",
    "joint",
    "revolute",
    "link",
    "tip",
    "point",
];

const VALID: &str = include_str!("../../examples/peg_in_hole.dex");

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        run(&bytes);
    }

    #[test]
    fn token_soup_never_panics(idx in proptest::collection::vec(0..TOKENS.len(), 0..120)) {
        let s: Vec<&str> = idx.iter().map(|i| TOKENS[*i]).collect();
        run(s.join(" ").as_bytes());
    }

    #[test]
    fn mutated_valid_script_never_panics(cut in 0..VALID.len(), len in 0usize..40, ins in 0..TOKENS.len()) {
        let mut s = String::new();
        let cut = (0..=cut).rev().find(|c| VALID.is_char_boundary(*c)).unwrap_or(0);
        let end = (cut + len).min(VALID.len());
        let end = (end..=VALID.len()).find(|c| VALID.is_char_boundary(*c)).unwrap_or(VALID.len());
        s.push_str(&VALID[..cut]);
        s.push_str(TOKENS[ins]);
        s.push_str(&VALID[end..]);
        run(s.as_bytes());
    }
}

#[test]
fn empty_file_is_valid() {
    let p = dexl_lang::check_source("empty.dex", "").expect("empty is valid");
    assert!(p.statements.is_empty());
}

#[test]
fn deep_nesting_gives_a_diagnostic() {
    for open in ["(", "[", "{"] {
        let src = format!("let x = {}1", open.repeat(100_000));
        let d = dexl_lang::check_source("deep.dex", &src).expect_err("too deep");
        assert_eq!(d.codes(), vec!["dexl::syntax::nesting"]);
    }
    // Just under the limit still parses (and runs on a test thread's stack).
    let n = dexl_lang::parse::MAX_NESTING;
    let src = format!("let x = {}1 mm{}", "(".repeat(n), ")".repeat(n));
    dexl_lang::check_source("deep.dex", &src).expect("at the limit");
    let src = format!(
        "object b = sphere(radius = 1 mm) {{ mass = 1 g }}\ngrasp b {{ c: P at point (1, 0, 0) mm normal (-1, 0, 0) }}\nGUARDED_MOVE translate (0, 0, 1) mm in 1 s until {}timeout 1 s{}",
        "(".repeat(n - 1),
        ")".repeat(n - 1)
    );
    dexl_lang::check_source("deep.dex", &src).expect("conditions at the limit");
}

#[test]
fn long_chains_do_not_overflow() {
    // 200 000 operators on one line, and 200 000 unary minus signs.
    let src = format!("let x = 1 mm{}", " + 1 mm".repeat(200_000));
    dexl_lang::check_source("chain.dex", &src).expect("a long sum is fine");
    let src = format!("let x = {}1 mm", "-".repeat(200_000));
    dexl_lang::check_source("neg.dex", &src).expect("many minus signs are fine");
    let src = format!("let x = {}", "at ".repeat(50_000));
    assert!(dexl_lang::check_source("at.dex", &src).is_err());
}

#[test]
fn huge_literals_are_diagnostics() {
    let src = format!("let x = 1{} mm", "0".repeat(5000));
    let d = dexl_lang::check_source("huge.dex", &src).expect_err("inf");
    assert_eq!(d.codes(), vec!["dexl::syntax::number"]);
    let src = "let x = 1e308 m * 1e308 m\nobject b = sphere(radius = x) { mass = 1 g }\n";
    assert!(dexl_lang::check_source("ovf.dex", src).is_err());
}

#[test]
fn one_megabyte_line() {
    let src = format!("// {}\nlet x = 1 mm", "x".repeat(1 << 20));
    dexl_lang::check_source("long.dex", &src).expect("a long comment is fine");
    let src = format!("let x = {}", "y".repeat(1 << 20));
    let d = dexl_lang::check_source("long.dex", &src).expect_err("unknown name");
    assert!(!d.is_empty());
    let _ = d.render();
    let src = format!("let x = ({}1)", "1, ".repeat(300_000));
    dexl_lang::check_source("wide.dex", &src).expect("a wide vector is fine");
}

#[test]
fn invalid_utf8_is_a_diagnostic() {
    let d = dexl_lang::check_bytes("bad.dex", b"let x = 1 \xff mm").expect_err("utf8");
    assert_eq!(d.codes(), vec!["dexl::syntax::encoding"]);
    assert!(d.render().contains("not valid UTF-8"));
}

#[test]
fn all_errors_are_collected() {
    let src = "object a = sphere(radius = 1) { mass = 1 mm }\nobject b = cone(radius = -1 mm, height = 1 mm) { mass = 0 g }\nset timestep = -1 ms\n";
    let d = dexl_lang::check_source("many.dex", src).expect_err("errors");
    assert_eq!(
        d.codes(),
        vec![
            "dexl::unit::missing",
            "dexl::unit::mismatch",
            "dexl::range::positive",
            "dexl::range::positive",
            "dexl::range::positive"
        ]
    );
}

#[test]
fn precedence_minus_then_times_then_plus() {
    // μ = 1 - 0.25 * 2 = 0.5; -2 * -0.25 = 0.5; 0.1 + 0.2 * 2 = 0.5
    for expr in [
        "1 - 0.25 * 2",
        "-2 * -0.25",
        "0.1 + 0.2 * 2",
        "(1 - 0.5) / 1",
        "3 / 2 / 3",
    ] {
        let src = format!(
            "object b = sphere(radius = 1 mm) {{ mass = 1 g }}\ngrasp b {{ c: PF at point (1, 0, 0) mm normal (-1, 0, 0) mu = {expr} }}\n"
        );
        let p = dexl_lang::check_source("prec.dex", &src).expect("valid");
        let mu = p.grasps[0].contacts[0].mu;
        assert!((mu - 0.5).abs() < 1e-12, "{expr} gave {mu}");
    }
}
