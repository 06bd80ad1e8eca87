//! The stdlib hands (`stdlib/hands/*.dex`) describe exactly the runtime's presets
//! (`HandModel::karlsruhe()`, the Karlsruhe paper §7): forward kinematics of the checked
//! script's hand equals the preset's at random joint angles.

use dexl_runtime::hand::{forward_kinematics, HandModel};
use dexl_runtime::interp::world::hand_model;
use nalgebra::DVector;

fn stdlib_hand(name: &str) -> HandModel {
    let src = format!("use hand {name}\n");
    let program = dexl_lang::check_source("<test>", &src).expect("the stdlib hand checks clean");
    let hand = program.hand(name).expect("the hand is defined");
    hand_model(hand).expect("the stdlib hand is a valid chain")
}

/// A reproducible sequence in [0, 1).
fn halton(i: usize, base: usize) -> f64 {
    let (mut f, mut r, mut i) = (1.0, 0.0, i + 1);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

#[test]
fn karlsruhe_script_equals_the_preset() {
    let script = stdlib_hand("karlsruhe");
    let preset = HandModel::karlsruhe();
    assert_eq!(script.fingers().len(), preset.fingers().len());
    for (fs, fp) in script.fingers().iter().zip(preset.fingers()) {
        assert_eq!(fs.name, fp.name);
        assert_eq!(fs.dof(), fp.dof());
        assert!(
            (fs.tip.radius - fp.tip.radius).abs() < 1e-15,
            "tip radius of {}",
            fs.name
        );
        for k in 0..50 {
            let q = DVector::from_fn(fs.dof(), |j, _| (halton(k, [2, 3, 5][j]) - 0.5) * 2.0);
            let ks = forward_kinematics(fs, &q).expect("script FK");
            let kp = forward_kinematics(fp, &q).expect("preset FK");
            let dp = (ks.tip.translation.vector - kp.tip.translation.vector).norm();
            assert!(
                dp < 1e-9,
                "{}: tip centre differs by {dp} m at q = {q}",
                fs.name
            );
        }
    }
}
