//! Tests of the replay's export: the page's template and vendored three.js, the
//! frames kept of a long run, trace records read back, cone margins, and the link
//! frames of the peg-in-hole run against its own contact points.

use super::scene::relative_margin;
use super::*;
use dexl_runtime::interp::{RunOptions, Session};

fn rec(t: f64, step_move: usize) -> Rec {
    Rec {
        t,
        step_move,
        position: [0.0; 3],
        quaternion: [1.0, 0.0, 0.0, 0.0],
        fingers: Vec::new(),
    }
}

#[test]
fn the_template_holds_its_markers_in_order_and_three_cannot_end_a_script() {
    let at: Vec<usize> = [
        "@@SCENE@@",
        "@@THREE_CORE@@",
        "@@THREE_MODULE@@",
        "@@SCRIPT@@",
    ]
    .iter()
    .map(|m| {
        assert_eq!(PAGE.matches(m).count(), 1, "{m} once in page.html");
        PAGE.find(m).unwrap_or(0)
    })
    .collect();
    assert!(
        at.windows(2).all(|w| w[0] < w[1]),
        "markers out of order: {at:?}"
    );
    // Embedded as the text of a <script> element: nothing in them may close it or
    // open an HTML comment, which would change how the element ends.
    for (name, src) in [
        ("three.core.min.js", THREE_CORE),
        ("three.module.min.js", THREE_MODULE),
        ("page.js", SCRIPT),
    ] {
        let lower = src.to_ascii_lowercase();
        assert!(!lower.contains("</script"), "{name} closes its script");
        assert!(!lower.contains("<!--"), "{name} opens a comment");
    }
    // The module imports the core by this name, which the page replaces.
    assert!(THREE_MODULE.contains("from\"./three.core.min.js\""));
    assert!(SCRIPT.contains("'./three.core.min.js'"));
}

#[test]
fn a_page_holds_the_scene_and_three_and_no_marker() {
    let scene = serde_json::json!({"title": "a </script> b", "frames": []});
    let page = page(&scene);
    assert!(!page.contains("@@"), "a marker is left");
    assert_eq!(
        page.matches("</script>").count(),
        5,
        "one end per script element"
    );
    assert!(page.contains("a \\u003c/script> b"));
    assert!(page.contains(THREE_CORE) && page.contains(THREE_MODULE) && page.contains(SCRIPT));
}

#[test]
fn a_long_run_is_thinned_evenly_keeping_every_moves_last_step() {
    let mut f = Frames::new();
    // Three moves: 20 000, 7 and 30 000 steps.
    let ends = [20_000usize, 20_007, 50_007];
    let mut t = 0.0;
    for i in 0..ends[2] {
        let m = ends.iter().position(|e| i < *e).unwrap_or(0);
        f.push(rec(t, m));
        t += 1e-3;
    }
    assert_eq!(f.seen(), 50_007);
    let kept = f.into_records();
    assert!(kept.len() <= MAX_FRAMES + 3, "{} frames", kept.len());
    assert!(kept.len() >= MAX_FRAMES / 2, "{} frames", kept.len());
    assert!(kept.windows(2).all(|w| w[0].t < w[1].t), "out of order");
    assert_eq!(kept[0].t, 0.0);
    for (m, end) in ends.iter().enumerate() {
        let last = (*end as f64 - 1.0) * 1e-3;
        let found = kept
            .iter()
            .filter(|r| r.step_move == m)
            .map(|r| r.t)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (found - last).abs() < 1e-9,
            "move {m}: last kept {found}, ran to {last}"
        );
    }
    // Evenly: the gaps between the thinned frames of the first move are one stride.
    let first: Vec<f64> = kept
        .iter()
        .filter(|r| r.step_move == 0)
        .map(|r| r.t)
        .collect();
    let gaps: Vec<f64> = first[..first.len() - 1]
        .windows(2)
        .map(|w| w[1] - w[0])
        .collect();
    let (lo, hi) = gaps
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), g| (a.min(*g), b.max(*g)));
    assert!(hi - lo < 1e-9, "uneven gaps {lo} .. {hi}");
}

#[test]
fn a_record_read_back_names_what_is_wrong() {
    let ok = serde_json::json!({"t": 0.5, "step_move": 1, "position": [0, 0, 0.1],
        "quaternion": [1, 0, 0, 0], "fingers": [{"name": "f1", "q": [0.1, 0.2],
        "object_point": [0, 0, 0], "normal": [1, 0, 0], "force": [-1, 0, 0], "mu": 0.5,
        "margin": 0.5, "mode": "rolling"}]});
    let r = Rec::parse(&ok).expect("a record");
    assert_eq!(
        (r.t, r.step_move, r.fingers[0].q.clone()),
        (0.5, 1, vec![0.1, 0.2])
    );
    for (key, what) in [
        ("t", "`t`"),
        ("position", "`position`"),
        ("step_move", "`step_move`"),
        ("fingers", "`fingers`"),
    ] {
        let mut v = ok.clone();
        v[key] = serde_json::json!("x");
        let e = Rec::parse(&v).expect_err(key);
        assert!(e.contains(what), "{key}: {e}");
    }
    let mut v = ok.clone();
    v["fingers"][0]["force"] = serde_json::json!([1, 2]);
    let e = Rec::parse(&v).expect_err("force");
    assert!(e.contains("finger `f1`") && e.contains("`force`"), "{e}");
    assert!(Rec::parse(&serde_json::json!([1, 2])).is_err());
}

#[test]
fn relative_margins_are_one_on_the_axis_zero_on_the_cone_negative_outside() {
    // Outward normal +x: the finger pushes along −x with 2 N; μ = 0.5, cone 1 N.
    let n = [1.0, 0.0, 0.0];
    let on_axis = relative_margin([-2.0, 0.0, 0.0], n, 0.5, 1.0);
    let on_cone = relative_margin([-2.0, 1.0, 0.0], n, 0.5, 0.0);
    let outside = relative_margin([-2.0, 1.5, 0.0], n, 0.5, -0.5);
    assert!((on_axis - 1.0).abs() < 1e-12);
    assert!(on_cone.abs() < 1e-12);
    assert!((outside + 0.5).abs() < 1e-12);
    assert_eq!(relative_margin([0.0; 3], n, 0.5, -1e-3), -1.0);
}

/// The peg-in-hole run's replay: every finger's last link frame (the fingertip
/// centre, by forward kinematics of the script's hand at the trace's q) lies one
/// fingertip radius from the trace's contact point, within the page's 1 µm rounding.
#[test]
fn peg_in_hole_link_frames_reach_their_contact_points() {
    let text = include_str!("../../examples/peg_in_hole.dex");
    let mut session = Session::new(RunOptions::default());
    let mut sink = ReplaySink::default();
    let out = session
        .eval("peg_in_hole.dex", text, &mut sink)
        .expect("the example checks");
    assert!(out.ok(), "{:?}", out.report.error);
    let program = session.program().expect("a program");
    let moves: Vec<MoveInfo> = out.report.moves.iter().map(MoveInfo::of).collect();
    assert_eq!(moves.len(), 3);
    let steps = sink.0.seen();
    let scene =
        Scene::build("peg", "test", program, moves, &sink.0.into_records()).expect("a scene");
    let json = scene.json();
    let frames = json["frames"].as_array().expect("frames");
    assert!(
        frames.len() > 100 && frames.len() <= MAX_FRAMES + 3,
        "{}",
        frames.len()
    );
    assert!(
        steps > frames.len(),
        "{steps} steps, {} frames",
        frames.len()
    );
    let radius: Vec<f64> = json["fingers"]
        .as_array()
        .expect("fingers")
        .iter()
        .map(|f| f["radius"].as_f64().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(radius.len(), 3);
    assert!(radius.iter().all(|r| *r > 0.0), "{radius:?}");
    let mut checked = 0;
    for fr in frames {
        for e in fr["f"].as_array().expect("fingers of a frame") {
            let links = e["l"].as_array().expect("link frames");
            // Base, three joints, fingertip.
            assert_eq!(links.len(), 5);
            let tip = &links[4];
            let c = &e["c"];
            let d: f64 = (0..3)
                .map(|k| {
                    (tip[k].as_f64().unwrap_or(f64::NAN) - c[k].as_f64().unwrap_or(0.0)).powi(2)
                })
                .sum::<f64>()
                .sqrt();
            let i = e["i"].as_u64().unwrap_or(0) as usize;
            assert!(
                (d - radius[i]).abs() < 3e-6,
                "tip centre {d} m from the contact, radius {}",
                radius[i]
            );
            checked += 1;
        }
    }
    assert!(checked >= 3 * frames.len());
    // The moves carry their stop reasons; the guarded move's is its condition.
    let stops: Vec<&str> = json["moves"]
        .as_array()
        .expect("moves")
        .iter()
        .map(|m| m["stop"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(stops[0], "completed");
    assert!(stops[1].contains("contact(peg, table)"), "{stops:?}");
}
