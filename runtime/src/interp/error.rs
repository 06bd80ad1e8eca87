//! Run errors of the interpreter: the plain value defined with the language's code
//! registry (`dexl_lang::run_error`), so the front end renders what the runtime reports.

pub use dexl_lang::run_error::RunError;
