//! Parser tests: diagnostics, and the agreement of the fast grammar with the
//! reference grammar on the corpus, snippets, glued keywords and mutations.

use super::*;

#[test]
fn design_sketch_parses() {
    let src = include_str!("../../../examples/peg_in_hole.dex");
    let s = parse(src, 0).unwrap_or_else(|e| panic!("{:?}", e));
    assert!(s.items.len() > 5);
}

#[test]
fn deep_nesting_is_a_diagnostic() {
    let src = format!("let x = {}1{}", "(".repeat(1000), ")".repeat(1000));
    let e = parse(&src, 0).expect_err("too deep");
    assert_eq!(e[0].code, "dexl::syntax::nesting");
}

#[test]
fn missing_equals_says_what_was_expected() {
    let e = parse("set timestep 1 ms", 0).expect_err("syntax");
    assert_eq!(e[0].code, "dexl::syntax");
    assert!(e[0].message.contains("`=`"), "{}", e[0].message);
}

/// Every visible pair of a parse, as (rule name, start, end): the shape the
/// builder reads. `None` when the text does not parse.
fn shape<R: pest::RuleType>(
    r: Result<pest::iterators::Pairs<'_, R>, pest::error::Error<R>>,
) -> Option<Vec<(String, usize, usize)>> {
    r.ok().map(|pairs| {
        pairs
            .flatten()
            .map(|p| {
                (
                    format!("{:?}", p.as_rule()),
                    p.as_span().start(),
                    p.as_span().end(),
                )
            })
            .collect()
    })
}

/// The fast grammar's items of `text` built in batches of at least `batch` bytes
/// (in one batch when a batch does not parse, as [`parse`] does), and the
/// builder's errors.
fn batched(text: &str, batch: usize) -> Option<(Vec<Item>, Vec<Diagnostic>)> {
    let mut stream = Stream::new(text, 0).ok()?;
    stream.batch = batch;
    let mut items = Vec::new();
    while let Some(b) = stream.next_batch() {
        match b {
            Some(mut b) => items.append(&mut b),
            None if batch != usize::MAX => return batched(text, usize::MAX),
            None => return None,
        }
    }
    Some((items, stream.into_errors()))
}

/// The `task` items of `text` as a checker streaming it registers them (each
/// parsed alone), when they parse alone.
fn tasks_alone(text: &str) -> Option<Vec<Item>> {
    Stream::new(text, 0).ok()?.tasks()
}

/// The fast grammar and the reference grammar agree on `text`: both reject it,
/// or both accept it with the same pairs.
fn agree(text: &str) -> Result<(), String> {
    let blanked = ignorable_mask(text).1;
    let a = shape(FastParser::parse(Rule::file, &blanked));
    let b = shape(DexlParser::parse(grammar::Rule::file, text));
    if a != b {
        return Err(format!(
            "grammars disagree on {text:?}: fast {:?}, reference {:?}",
            a.is_some(),
            b.is_some()
        ));
    }
    // Parsed in batches cut before every item that may end one, the text gives
    // the items (and builder errors) of the parse in one batch, or fails as it does.
    let whole = format!("{:?}", batched(text, usize::MAX));
    let cut = format!("{:?}", batched(text, 0));
    if whole != cut {
        return Err(format!(
            "batches disagree with one parse on {text:?}: {cut} != {whole}"
        ));
    }
    // The tasks parsed alone (for a streaming checker) are the parse's tasks.
    if let (Some(alone), Some((items, _))) = (tasks_alone(text), batched(text, usize::MAX)) {
        let tasks: Vec<&Item> = items
            .iter()
            .filter(|i| matches!(i, Item::Task(_)))
            .collect();
        if alone.iter().collect::<Vec<_>>() != tasks {
            return Err(format!("tasks parsed alone differ on {text:?}"));
        }
    }
    Ok(())
}

/// All `.dex` files of the repository's examples, golden scripts and stdlib.
fn corpus() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out = Vec::new();
    let mut dirs = vec![
        root.join("examples"),
        root.join("tests/scripts"),
        root.join("stdlib"),
    ];
    while let Some(d) = dirs.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let path = e.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|x| x == "dex") {
                if let Ok(t) = std::fs::read_to_string(&path) {
                    out.push(t);
                }
            }
        }
    }
    out
}

#[test]
fn fast_grammar_agrees_on_the_corpus() {
    let c = corpus();
    assert!(c.len() > 20, "corpus has {} scripts", c.len());
    for t in &c {
        agree(t).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// One or more lines for every rule of the grammar, and the odd corners
/// (keyword prefixes, signs, comments and U+FEFF between tokens).
const SNIPPETS: &[&str] = &[
    "use hand karlsruhe\nuse backend rapier\nuse shapes sphere",
    "set timestep = 1 ms\nset gravity = (0, 0, -9.81) m/s^2",
    "let a = 1 m*s^-2\nlet b = - - 3 mm + 2 * x / y - -z\nlet c = .5e-3 kg + 1.e2 g + 2E+1 g",
    "let e = at (0, 0, 1) mm rot z 90 deg rpy (0, 0, 10) deg\nlet f = at p rot (0, 0, 1) -30 deg rot x -q",
    "let g = attach\nlet h = (1, 2, 3,) N\nlet i = ((1)) mm\nlet j = (1, 2) / (3, 4) cm^2 * um^-1",
    "object peg = cylinder(radius = 6 mm, height = 60 mm) { mass = 40 g pose = at (0, 0, 1) mm }",
    "fixture block = box(size = (1, 2, 3) mm)\nobject o = sphere(r = 1 GPa * Pa / Hz * rad)",
    "hand h { palm = 1 mm finger f1 { joint q1 revolute axis (0, 0, 1) limits [-90, 90] deg torque <= 1 N*m home = 0 deg link 40 mm tip point } }",
    "hand h { finger f2 { joint q prismatic effort <= 2 N force <= 1 N tip sphere(radius = 10 mm) width = 2 mm } }",
    "grasp peg with karlsruhe { f1: PF at surface(angle = 30 deg, z = 10 mm) mu = 0.5 mu_torsion = 0.1 rolls f2: P at point (0, 0, 1) mm normal (0, 0, -1) slips fixed normal_force in [0.1, 2] N normal_force <= 3 N f3: SF at surface() }",
    "forces insertion { fx in [-1, 1] N mz in [0, 2] N*m fy in [0, 1] }",
    "task t(a = 1 mm, b) { FREE_MOVE translate (0, 0, 1) * a in 1 s }\nt(a = 2 mm, b = 3)\nt(1, 2,)\nt()",
    "GUARDED_MOVE to at (0, 0, 0) mm at 10 mm/s profile = trapezoid force internal 2 N load force (0, 0, -1) N moment (0, 0, 0) N*m until contact(a, b) and (fz > 1 N or slip(any)) or timeout 5 s",
    "COMPLIANT_MOVE circle(center = (0, 0, 0) mm, angle = 90 deg) in 2 s stiffness full (1, 2, 3, 4, 5, 6,) damping ratio 0.7",
    "FREE_MOVE path [(0, 0, 0) mm, (1, 1, 1) mm,] in 1 s stiffness angular (1, 1, 1) N*mm/rad damping linear (1, 1, 1) N*s/m angular (1, 1, 1) N*mm*s/rad",
    "FREE_MOVE rotate(axis = (0, 0, 1), angle = 10 deg) at 30 deg/s force min_normal force stable(min_security = 0.3) load moment (0, 0, 1) N*m",
    "FREE_MOVE screw(axis = (0, 0, 1), distance = 1 mm, angle = 1 deg) in 1 s force max_margin force max_margin(method = x) force secure(s = 0.1) force barkat force barkat(k = 1) force optimal over area(w = 1) force optimal over area",
    "GUARDED_MOVE translate x in 1 s until distance(a, b) <= 1 mm or depth(a, b) >= 2 mm or joint(f1.q1) > 1 deg or pose(peg).z < 1 mm or f2.normal > 2 N or fx >= 1 N and mz < 0",
    "repeat 3 { report grasp let k = 1 load peg force (0, 0, -1) N repeat 2 { } }\nreport forces with stable(min_security = 0.3)\nreport forces\nreport pose(peg)\nreport joints",
    "expect final force_closure\nexpect feasible\nexpect prehensile\nexpect pose(peg).z within 50 mm of -200 mm\nexpect final fz <= 3 N",
    "settle(3)\nletx(3)\ntaskfoo(a)\nsetup(1)\nrepeated(2)\nreporter(x)\nFREE_MOVEX(1)\nexpected(1)",
    "let objective = internal_x + atlas * order - android\nlet inside = attach + atx * rotor - rpyx\nobject objectxyz = sphere(r = tox)\nFREE_MOVE translate intox in inx at atx until orx.f > 1 N or andx.f < 1 and timeoutx.normal > 2 N",
    "x // comment\n(1)\n\u{FEFF}let a = 1\r\nlet b=1//c\nlet c = 2 //\n* 3\nlet d = 1 m//x\n/s\nlet e = 1 m\t/\u{FEFF}s // end",
    "let a = 3 inch\nlet b = 1 mm^10\nlet c = 1e999\nlet d = 1 mm ^2\nlet e = 1 m^ 2\nlet f = at rot z 1 deg\nexpectpose(peg).z > 1 mm\nrepeatx (1) {}",
];

/// Every word of the grammar that a name may follow, glued to that name at
/// `|`: with a space there the line parses, without it neither grammar
/// accepts it (`letx = 1` is not `let x = 1`).
const GLUED: &[&str] = &[
    "use|hand karlsruhe",
    "use hand|karlsruhe",
    "set|x = 1",
    "let|x = 1",
    "object|o = sphere(r = 1)",
    "fixture|o = sphere(r = 1)",
    "hand|h { }",
    "hand h { finger|f { } }",
    "hand h { finger f { joint|q revolute } }",
    "hand h { finger f { joint q revolute|axis (0, 0, 1) } }",
    "hand h { finger f { joint q prismatic axis|x } }",
    "hand h { finger f { link|x } }",
    "hand h { finger f { tip|s(r = 1) } }",
    "hand h { finger f { tip point|x = 1 } }",
    "grasp|g { }",
    "grasp g with|h { }",
    "grasp g { c: PF at|surface() }",
    "grasp g { c: PF at point|x normal y }",
    "grasp g { c: PF at point x normal|y }",
    "grasp g { c: PF at surface() fixed|mu = 1 }",
    "grasp g { c: PF at surface() rolls|mu = 1 }",
    "grasp g { normal_force|in [0, 1] N }",
    "forces|a { }",
    "task|t() { }",
    "repeat|x { }",
    "FREE_MOVE translate|x in 1 s",
    "FREE_MOVE to|x in 1 s",
    "FREE_MOVE translate x in|y",
    "FREE_MOVE translate x at|y",
    "FREE_MOVE translate x in 1 s force|min_normal",
    "FREE_MOVE translate x in 1 s force internal|x",
    "FREE_MOVE translate x in 1 s force max_margin|x(1)",
    "FREE_MOVE translate x in 1 s force optimal|over a",
    "FREE_MOVE translate x in 1 s force optimal over|a",
    "FREE_MOVE translate x in 1 s force barkat|x(1)",
    "FREE_MOVE translate x in 1 s force min_normal load|force x",
    "load|p force (0, 0, 1) N",
    "load p force|x",
    "load p moment|x",
    "GUARDED_MOVE translate x in 1 s until|a.b > 1",
    "GUARDED_MOVE translate x in 1 s until a.b > 1 or|c.d > 1",
    "GUARDED_MOVE translate x in 1 s until a.b > 1 and|c.d > 1",
    "GUARDED_MOVE translate x in 1 s until timeout|x",
    "COMPLIANT_MOVE translate x in 1 s stiffness|linear x",
    "COMPLIANT_MOVE translate x in 1 s stiffness linear|x",
    "COMPLIANT_MOVE translate x in 1 s stiffness angular|x",
    "COMPLIANT_MOVE translate x in 1 s stiffness linear x damping|ratio x",
    "COMPLIANT_MOVE translate x in 1 s stiffness linear x damping ratio|x",
    "report|grasp",
    "report grasp|x(1)",
    "report forces|x(1)",
    "report forces with|min_normal",
    "report forces with min_normal|x(1)",
    "report joints|x(1)",
    "expect|feasible",
    "expect final|fz > 1 N",
    "expect fz within|x of y",
    "expect fz within x of|y",
    "let a = at|p rot z 1 deg",
    "let a = at p rot|z 1 deg",
    "let a = at p rpy|q",
];

#[test]
fn keywords_end_at_a_word_boundary() {
    for g in GLUED {
        let spaced = g.replace('|', " ");
        let glued = g.replace('|', "");
        assert!(
            DexlParser::parse(grammar::Rule::file, &spaced).is_ok(),
            "{spaced:?} parses"
        );
        assert!(
            DexlParser::parse(grammar::Rule::file, &glued).is_err(),
            "{glued:?} is a syntax error"
        );
        for t in [&spaced, &glued] {
            agree(t).unwrap_or_else(|e| panic!("{e}"));
            for ws in ["\t", "\n", " // c\n", "\u{FEFF}", "("] {
                agree(&t.replace(' ', ws)).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
}

#[test]
fn a_glued_keyword_is_named_in_the_help() {
    let e = parse("letx = 1 mm", 0).expect_err("syntax");
    let help = e[0].help.as_deref().unwrap_or("");
    assert!(help.contains("write `let x`"), "{help}");
    // A name that only starts with a keyword is not split in the help.
    let e = parse("objective = 3", 0).expect_err("syntax");
    let help = e[0].help.as_deref().unwrap_or("");
    assert!(!help.contains("write `object ive`"), "{help}");
}

#[test]
fn fast_grammar_agrees_on_snippets_and_their_variants() {
    for (k, s) in SNIPPETS.iter().enumerate() {
        // All but the last (syntax errors on purpose) are valid syntax.
        let parses = DexlParser::parse(grammar::Rule::file, s).is_ok();
        assert_eq!(parses, k + 1 < SNIPPETS.len(), "snippet {k}: {s:?}");
        agree(s).unwrap_or_else(|e| panic!("{e}"));
        for ws in ["\t", "\n", "  ", " // c\n", "\u{FEFF}", "\r\n", "", "//"] {
            agree(&s.replace(' ', ws)).unwrap_or_else(|e| panic!("{e}"));
        }
        // Every prefix, and the text with any one character left out.
        for (i, c) in s.char_indices() {
            agree(&s[..i]).unwrap_or_else(|e| panic!("{e}"));
            agree(&format!("{}{}", &s[..i], &s[i + c.len_utf8()..]))
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }
}

/// Words and symbols of the grammar, near misses of keywords and units,
/// whitespace, comments and signs.
const PIECES: &[&str] = &[
    " ",
    "\n",
    "\t",
    "\r",
    "\u{FEFF}",
    "// c\n",
    "//",
    "/",
    "-",
    "+",
    "*",
    "^",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ".",
    "=",
    ":",
    "<",
    "<=",
    ">",
    ">=",
    "0",
    "1.5",
    ".5",
    "2e3",
    "1e",
    "mm",
    "m",
    "ms",
    "mN",
    "s",
    "N",
    "deg",
    "rad",
    "g",
    "kg",
    "cm",
    "um",
    "Hz",
    "GPa",
    "Pa",
    "inch",
    "x",
    "y",
    "z",
    "a",
    "an",
    "and",
    "at",
    "att",
    "in",
    "ins",
    "into",
    "or",
    "of",
    "over",
    "set",
    "settle",
    "let",
    "letx",
    "use",
    "task",
    "taskx",
    "repeat",
    "report",
    "expect",
    "final",
    "load",
    "object",
    "fixture",
    "hand",
    "finger",
    "joint",
    "link",
    "tip",
    "grasp",
    "with",
    "within",
    "forces",
    "force",
    "fx",
    "fz",
    "mz",
    "moment",
    "normal",
    "normal_force",
    "point",
    "surface",
    "P",
    "PF",
    "SF",
    "mu",
    "mu_torsion",
    "rolls",
    "slips",
    "fixed",
    "FREE_MOVE",
    "GUARDED_MOVE",
    "COMPLIANT_MOVE",
    "FREE_MOVEX",
    "translate",
    "rotate",
    "screw",
    "to",
    "circle",
    "path",
    "profile",
    "until",
    "contact",
    "slip",
    "timeout",
    "distance",
    "depth",
    "pose",
    "stiffness",
    "linear",
    "angular",
    "full",
    "damping",
    "ratio",
    "rot",
    "rpy",
    "internal",
    "min_normal",
    "max_margin",
    "stable",
    "secure",
    "optimal",
    "barkat",
    "revolute",
    "prismatic",
    "axis",
    "limits",
    "home",
    "torque",
    "effort",
    "joints",
    "feasible",
    "force_closure",
    "prehensile",
    "peg",
    "f2",
    "_q",
    "step1",
    "shapes",
    "backend",
    "objective",
    "internal_x",
    "atlas",
    "order",
    "android",
    "orx",
    "inx",
    "tox",
    "rotz",
    "rpyx",
    "untilx",
    "forcex",
    "withx",
    "pointy",
    "graspx",
];

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 400, .. proptest::prelude::ProptestConfig::default() })]

    #[test]
    fn fast_grammar_agrees_on_token_soup(idx in proptest::collection::vec(0..PIECES.len(), 0..60), sep in 0usize..3) {
        let glue = [" ", "", "\n"][sep];
        let s: Vec<&str> = idx.iter().map(|i| PIECES[*i]).collect();
        agree(&s.join(glue)).map_err(proptest::test_runner::TestCaseError::fail)?;
    }

    #[test]
    fn fast_grammar_agrees_on_mutated_scripts(which in 0usize..1000, cut in 0usize..100_000, len in 0usize..12, ins in proptest::option::of(0..PIECES.len())) {
        let c = corpus();
        let t = &c[which % c.len()];
        let cut = cut % (t.len() + 1);
        let cut = (0..=cut).rev().find(|i| t.is_char_boundary(*i)).unwrap_or(0);
        let end = (cut + len).min(t.len());
        let end = (end..=t.len()).find(|i| t.is_char_boundary(*i)).unwrap_or(t.len());
        let s = format!("{}{}{}", &t[..cut], ins.map(|i| PIECES[i]).unwrap_or(""), &t[end..]);
        agree(&s).map_err(proptest::test_runner::TestCaseError::fail)?;
    }
}

#[test]
fn unknown_unit_after_number() {
    let e = parse("let x = 3 inch", 0).expect_err("unit");
    assert_eq!(e[0].code, "dexl::unit::unknown");
}

#[test]
fn a_line_ending_in_a_word_after_a_multibyte_character_recovers() {
    // Found by the `run` fuzz target: error recovery cut the line's last word
    // one byte after the `§` (two bytes) before it.
    let src = "object peg = sphere(radius = 6 mm) {\n    pthe five control laws of §3\n}\n";
    let e = parse(src, 0).expect_err("syntax");
    assert!(e.iter().all(|d| d.code.starts_with("dexl::")), "{e:?}");
}

#[test]
fn every_unknown_unit_of_many_lines_is_reported() {
    // 2,000 typos, 2,000 errors (not "1 error").
    let src: String = (0..2000).map(|i| format!("let x{i} = {i} mmm\n")).collect();
    let e = parse(&src, 0).expect_err("unknown units");
    assert_eq!(e.len(), 2000);
    assert!(e.iter().all(|d| d.code == "dexl::unit::unknown"));
    let starts: Vec<usize> = e.iter().map(|d| d.span.unwrap().start).collect();
    assert!(starts.windows(2).all(|w| w[0] < w[1]), "in source order");
}

#[test]
fn an_unclosed_brace_is_reported_where_it_opens() {
    let src = "object a = sphere(radius = 1 mm) {\n    mass = 1 g\n\nobject b = sphere(radius = 1 mm) { mass = 1 g }\n";
    let e = parse(src, 0).expect_err("unclosed");
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].message, "unclosed `{`");
    assert_eq!(e[0].label, "unclosed `{` opened here");
    assert_eq!(e[0].span.unwrap().start, src.find('{').unwrap());
    // The note points at the item that ended the block.
    assert_eq!(e[0].notes[0].0.start, src.find("object b").unwrap());
}

#[test]
fn an_incomplete_statement_does_not_hide_the_next_one() {
    // The first `let` is incomplete; the second is fine, the third is broken.
    let src = "let a =\nlet b = 2 mm\nlet c = 3 mm +\n";
    let e = parse(src, 0).expect_err("two errors");
    assert_eq!(e.len(), 2, "{e:?}");
    let line = |d: &Diagnostic| src[..d.span.unwrap().start].lines().count();
    assert!(e[0].message.contains("found `let`"), "{}", e[0].message);
    assert!(line(&e[1]) >= 3, "{e:?}");
}

#[test]
fn recovery_knows_with_backend_blocks_and_with_reports() {
    // Two broken moves in a `with backend` block, a report continued by `with
    // barkat` on its own line, a broken `let` after: one error each, and no
    // "unclosed block" for the `with` block or the report.
    let src =
        "with backend styx(controller = joint) {\n    FREE_MOVE translate (0, 0, 1) mm in\n    \
               FREE_MOVE translate (0, 0, 1) mm in 1 s\n    FREE_MOVE rotate in 1 s\n}\n\
               report forces\n    with barkat\nlet a = 1 mm +\n";
    let e = parse(src, 0).expect_err("errors");
    let line = |d: &Diagnostic| src[..d.span.unwrap().start].lines().count();
    let lines: Vec<usize> = e.iter().map(line).collect();
    assert_eq!(lines, vec![3, 4, 8], "{e:?}");
    assert!(e.iter().all(|d| !d.message.contains("unclosed")), "{e:?}");
    // `with` at the start of a line: a block, or a report's continuation.
    assert!(recover::with_backend("with backend styx {"));
    assert!(recover::with_backend("with  backend\tstyx"));
    assert!(!recover::with_backend("with barkat"));
    assert!(!recover::with_backend("with backends"));
}

#[test]
fn recovery_keeps_the_builder_errors_of_the_rest() {
    // A syntax error and a number too large elsewhere: both are reported.
    let src = format!("let a = 1 mmm\nlet b = 1{} mm\n", "0".repeat(400));
    let e = parse(&src, 0).expect_err("errors");
    let codes: Vec<&str> = e.iter().map(|d| d.code).collect();
    assert_eq!(codes, vec!["dexl::unit::unknown", "dexl::syntax::number"]);
}

#[test]
fn recovery_never_panics_on_cut_scripts() {
    // Every prefix of a real script (cut mid-token, mid-block): diagnostics only.
    let src = include_str!("../../../examples/peg_in_hole.dex");
    let mut cuts = 0;
    for (i, _) in src.char_indices().step_by(7) {
        if let Err(e) = parse(&src[..i], 0) {
            assert!(!e.is_empty());
            assert!(e.iter().all(|d| d.span.is_none_or(|s| s.end <= i)));
            cuts += 1;
        }
    }
    assert!(cuts > 10);
}
/// The AST of a script lives while it is checked (and, in a session, while it
/// runs): a node's size is memory per statement (docs/running.md, "Memory").
#[test]
fn ast_nodes_stay_small() {
    use std::mem::size_of;
    assert!(size_of::<Expr>() <= 56, "Expr {}", size_of::<Expr>());
    assert!(size_of::<Stmt>() <= 112, "Stmt {}", size_of::<Stmt>());
    assert!(size_of::<Item>() <= 144, "Item {}", size_of::<Item>());
    assert!(size_of::<Clause>() <= 200, "Clause {}", size_of::<Clause>());
    assert!(
        size_of::<crate::program::Move>() <= 320,
        "Move {}",
        size_of::<crate::program::Move>()
    );
    // A checked statement: a long script holds one per move or expectation.
    let st = size_of::<crate::program::Statement>();
    assert!(st <= 40, "Statement {st}");
}
