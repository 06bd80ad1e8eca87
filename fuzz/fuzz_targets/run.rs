//! Fuzz target: arbitrary bytes through `dexl check` (with its feasibility pass)
//! and `dexl run` on the kinematic backend, each under a step budget. Any panic,
//! stack overflow or uncoded error is a bug.
#![no_main]

use dexl_lang::diag::is_known;
use dexl_lang::program::Backend;
use dexl_runtime::interp::trace::NullSink;
use dexl_runtime::interp::{Interpreter, RunOptions, Session};
use libfuzzer_sys::fuzz_target;

/// Steps one input may take in each pass: keeps an execution under a second.
const STEP_BUDGET: usize = 50;

fuzz_target!(|data: &[u8]| {
    let program = match dexl_lang::check_bytes("fuzz.dex", data) {
        Ok(p) => p,
        Err(d) => {
            assert!(d.codes().iter().all(|c| is_known(c)), "unregistered code");
            assert!(d.render().contains("dexl::"), "diagnostics without a code");
            return;
        }
    };
    let feasible = Interpreter::new(
        program,
        RunOptions {
            backend: Some(Backend::Kinematic),
            feasibility_only: true,
            max_steps: Some(STEP_BUDGET),
            ..RunOptions::default()
        },
    )
    .run(&mut NullSink);
    if let Some(e) = &feasible.error {
        assert!(is_known(e.code.as_str()), "unregistered run code {}", e.code);
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut session = Session::new(RunOptions {
        backend: Some(Backend::Kinematic),
        max_steps: Some(STEP_BUDGET),
        ..RunOptions::default()
    });
    let out = session
        .eval("fuzz.dex", text, &mut NullSink)
        .expect("a script that checks is accepted by the session");
    if let Some(e) = &out.report.error {
        assert!(is_known(e.code.as_str()), "unregistered run code {}", e.code);
        assert!(session.render_run_error(e).contains(e.code.as_str()));
    }
    let _ = out.report.to_text();
    let _ = out.report.to_json();
});
