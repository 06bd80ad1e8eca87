//! The session API: a script fed statement by statement ends where `dexl run` of
//! the whole file ends, a fragment's diagnostics point into the fragment, and a
//! fragment that does not check leaves the live world as it was.

use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{RunOptions, RunReport, Session};

/// The top-level items of a script: each starts at column 0 (a block's inner lines
/// are indented and its closing brace stands alone); comments go with the next item.
fn items(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    for line in text.lines() {
        let starts = line
            .chars()
            .next()
            .is_some_and(|c| !c.is_whitespace() && c != '}')
            && !line.starts_with("//");
        if starts && !cur.trim().is_empty() && !only_comments(&cur) {
            out.push(std::mem::take(&mut cur));
        }
        cur.push_str(line);
        cur.push('\n');
    }
    if !cur.trim().is_empty() {
        out.push(cur);
    }
    out
}

fn only_comments(s: &str) -> bool {
    s.lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with("//"))
}

fn whole(text: &str) -> RunReport {
    let mut s = Session::new(RunOptions::default());
    s.eval("peg_in_hole.dex", text, &mut NullSink)
        .expect("the example checks")
        .report
}

#[test]
fn peg_in_hole_statement_by_statement_ends_as_the_whole_file() {
    let text = include_str!("../examples/peg_in_hole.dex");
    let all = whole(text);
    assert!(all.ok(), "{:?}", all.error);

    let mut s = Session::new(RunOptions::default());
    let pieces = items(text);
    assert!(pieces.len() >= 10, "split into {} items", pieces.len());
    let mut reports = Vec::new();
    let mut moves = 0;
    let mut last = None;
    for (i, piece) in pieces.iter().enumerate() {
        let out = s
            .eval(&format!("<input:{i}>"), piece, &mut NullSink)
            .unwrap_or_else(|d| panic!("fragment {i} does not check:\n{piece}\n{}", d.render()));
        assert!(out.ok(), "fragment {i} failed: {:?}", out.report.error);
        moves += out.report.moves.len();
        reports.extend(out.report.reports.clone());
        last = Some(out.report);
    }
    let last = last.expect("fragments");
    assert_eq!(moves, all.moves.len());
    // The same arithmetic in the same order: equal to the last bit.
    assert_eq!(last.final_poses, all.final_poses);
    assert_eq!(last.t_end_s, all.t_end_s);
    assert_eq!(reports, all.reports, "reports (grasp, forces) differ");
    let forces = reports
        .iter()
        .find(|r| r["kind"] == "forces")
        .expect("a forces report");
    assert!(forces["contacts"].as_array().is_some_and(|c| c.len() == 3));

    let seen = s.sensors().expect("a live world");
    assert_eq!(seen.contacts.len(), 3);
    assert!(seen
        .contacts
        .iter()
        .all(|c| c.normal_n > 0.0 && !c.slipping));
}

/// The analysis examples (no motion) report the same, fed item by item.
#[test]
fn analysis_examples_statement_by_statement_report_as_the_whole_file() {
    for (name, text) in [
        (
            "barkat_symmetric.dex",
            include_str!("../examples/barkat_symmetric.dex"),
        ),
        (
            "montana_ellipsoid.dex",
            include_str!("../examples/montana_ellipsoid.dex"),
        ),
    ] {
        let mut all = Session::new(RunOptions::default());
        let all = all.eval(name, text, &mut NullSink).expect("checks").report;
        assert!(all.ok(), "{name}: {:?}", all.error);
        let mut s = Session::new(RunOptions::default());
        let mut reports = Vec::new();
        for (i, piece) in items(text).iter().enumerate() {
            let out = s
                .eval(&format!("<{name}:{i}>"), piece, &mut NullSink)
                .unwrap_or_else(|d| panic!("{name} fragment {i}:\n{piece}\n{}", d.render()));
            assert!(out.ok(), "{name} fragment {i}: {:?}", out.report.error);
            reports.extend(out.report.reports);
        }
        assert!(!reports.is_empty(), "{name} reports something");
        assert_eq!(reports, all.reports, "{name}: reports differ");
    }
}

#[test]
fn a_bad_fragment_points_into_itself_and_changes_nothing() {
    let text = include_str!("../examples/peg_in_hole.dex");
    let mut s = Session::new(RunOptions::default());
    let pieces = items(text);
    // Everything up to and including the grasp.
    let upto = pieces
        .iter()
        .position(|p| p.contains("grasp peg with"))
        .expect("the example has a grasp");
    for (i, piece) in pieces[..=upto].iter().enumerate() {
        s.eval(&format!("<input:{i}>"), piece, &mut NullSink)
            .expect("the example checks");
    }
    let before = s.program().expect("a program").clone();
    let d = s
        .eval(
            "<typo>",
            "FREE_MOVE translate (0, 0, -10) mmm in 1 s\n",
            &mut NullSink,
        )
        .expect_err("`mmm` is no unit");
    let shown = d.render();
    assert!(shown.contains("dexl::unit::unknown"), "{shown}");
    assert!(
        shown.contains("<typo>:1:"),
        "the diagnostic points into the fragment:\n{shown}"
    );
    assert_eq!(
        s.program(),
        Some(&before),
        "a rejected fragment is not kept"
    );
    // The names defined before are still known, and the world still moves.
    let out = s
        .eval(
            "<next>",
            "FREE_MOVE translate (0, 0, -10) mm in 1 s\nexpect final pose(peg).z within 0.01 mm of -160 mm\n",
            &mut NullSink,
        )
        .expect("checks in the context of the earlier fragments");
    assert!(out.ok(), "{:?}", out.report.error);
    s.reset();
    assert!(s.program().is_none() && s.world().is_none());
}

/// A trace sink that keeps every record (the test compares them).
#[derive(Default)]
struct Keep(Vec<dexl_runtime::interp::trace::TraceRecord>);

impl dexl_runtime::interp::trace::TraceSink for Keep {
    fn record(&mut self, r: &dexl_runtime::interp::trace::TraceRecord) -> std::io::Result<()> {
        self.0.push(r.clone());
        Ok(())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn peg_in_hole_stepped_97_steps_at_a_time_ends_as_in_one_go() {
    let text = include_str!("../examples/peg_in_hole.dex");
    let mut one = Keep::default();
    let mut s = Session::new(RunOptions::default());
    let all = s
        .eval("peg_in_hole.dex", text, &mut one)
        .expect("checks")
        .report;
    assert!(all.ok(), "{:?}", all.error);

    let mut stepped = Keep::default();
    let mut s = Session::new(RunOptions::default());
    s.check("peg_in_hole.dex", text).expect("checks");
    let (mut moves, mut reports, mut expects, mut pauses) = (Vec::new(), Vec::new(), 0, 0);
    loop {
        let out = s.step(97, &mut stepped).report;
        assert!(out.ok(), "{:?}", out.error);
        moves.extend(out.moves);
        reports.extend(out.reports);
        expects += out.expects.len();
        match s.paused() {
            Some(p) => {
                pauses += 1;
                assert!(p.steps < p.planned, "{p:?}");
                assert_eq!(stepped.0.last().map(|r| r.t), Some(p.t));
            }
            None => {
                assert_eq!(out.final_poses, all.final_poses);
                break;
            }
        }
    }
    // 3492 steps in chunks of 97: a pause after every chunk but the last (no
    // move ends on a chunk's boundary).
    assert_eq!(pauses, all.steps.div_ceil(97) - 1);
    assert_eq!(moves, all.moves, "the moves' summaries differ");
    assert_eq!(reports, all.reports);
    assert_eq!(expects, all.expects.len());
    assert_eq!(stepped.0, one.0, "the traces differ");
}

#[test]
fn undo_goes_back_to_the_state_before_the_last_fragment_and_cancel_keeps_the_last_step() {
    let text = include_str!("../examples/peg_in_hole.dex");
    let pieces = items(text);
    let upto = pieces
        .iter()
        .position(|p| p.contains("grasp peg with"))
        .expect("the example has a grasp");
    let mut s = Session::new(RunOptions::default());
    for (i, piece) in pieces[..=upto].iter().enumerate() {
        s.eval(&format!("<input:{i}>"), piece, &mut NullSink)
            .expect("the example checks");
    }
    let z = |s: &Session| s.world().expect("a world").poses()[0].translation.vector.z;
    let z0 = z(&s);
    let out = s
        .eval(
            "<down>",
            "FREE_MOVE translate (0, 0, -10) mm in 100 ms\n",
            &mut NullSink,
        )
        .expect("checks");
    assert!(out.ok(), "{:?}", out.report.error);
    assert!((z(&s) - (z0 - 0.010)).abs() < 1e-12);
    assert_eq!(s.undo().as_deref(), Some("<down>"));
    assert_eq!(z(&s), z0, "undo replays the fragments before it");

    // Ten steps of a hundred, then the move is abandoned where it is.
    s.check("<part>", "FREE_MOVE translate (0, 0, -10) mm in 100 ms\n")
        .expect("checks");
    let out = s.step(10, &mut NullSink);
    assert!(out.ok() && out.report.moves.is_empty());
    let p = s.paused().expect("paused after 10 steps");
    assert_eq!((p.steps, p.planned), (10, 100));
    let z10 = z(&s);
    assert!(
        z10 < z0 && z10 > z0 - 0.010,
        "{z10} between {z0} and {}",
        z0 - 0.01
    );
    assert_eq!(s.cancel().map(|p| p.steps), Some(10));
    assert!(s.paused().is_none());
    assert_eq!(s.execute(&mut NullSink).report.moves.len(), 0);
    assert_eq!(z(&s), z10, "cancel keeps the last completed step");
}

/// `contacts` is an array of per-contact objects in every report (grasp and forces).
#[test]
fn every_report_lists_its_contacts_as_an_array() {
    let text = include_str!("scripts/run/analysis_reports.dex");
    let mut s = Session::new(RunOptions::default());
    let report = s
        .eval("analysis_reports.dex", text, &mut NullSink)
        .expect("the script checks")
        .report;
    let kinds: Vec<&str> = report
        .reports
        .iter()
        .filter_map(|r| r["kind"].as_str())
        .collect();
    assert!(
        kinds.contains(&"grasp") && kinds.contains(&"forces"),
        "{kinds:?}"
    );
    for r in &report.reports {
        if let Some(c) = r.get("contacts") {
            let arr = c
                .as_array()
                .unwrap_or_else(|| panic!("contacts is not an array: {r}"));
            assert!(arr.iter().all(|x| x.is_object()), "{r}");
        }
    }
}
