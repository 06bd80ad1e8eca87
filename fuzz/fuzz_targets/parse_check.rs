//! Fuzz target: arbitrary bytes through parse + check + render, and the
//! formatter's fixed point. Any panic or stack overflow is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(d) = dexl_lang::check_bytes("fuzz.dex", data) {
        let _ = d.render();
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(f) = dexl_lang::format_source(text) {
            let again = dexl_lang::format_source(&f).expect("formatted output parses");
            assert_eq!(again, f, "fmt is not idempotent");
        }
    }
});
