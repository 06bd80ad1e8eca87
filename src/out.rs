//! Writing to stdout and stderr without panicking: a write that fails (a full disk,
//! `2>/dev/full`, a closed pipe) ends the process with exit 2; a closed pipe
//! (`dexl run … | head`) ends it quietly, any other failure says why where it can.

use std::io::{ErrorKind, Write};

/// Exit status of a failed write (as for every I/O error of the command line).
pub const WRITE_FAILED: i32 = 2;

fn write_or_exit(out: &mut dyn Write, text: &str, what: &str) {
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() != ErrorKind::BrokenPipe {
            // Stderr may be the stream that failed: this is a last try.
            let _ = writeln!(std::io::stderr(), "dexl: cannot write to {what}: {e}");
        }
        std::process::exit(WRITE_FAILED);
    }
}

/// Writes `text` to stdout, or ends the process (see the module).
pub fn stdout(text: &str) {
    write_or_exit(&mut std::io::stdout().lock(), text, "stdout");
}

/// Writes `text` to stderr, or ends the process (see the module).
pub fn stderr(text: &str) {
    write_or_exit(&mut std::io::stderr().lock(), text, "stderr");
}

/// Writes `v` as pretty JSON and a newline to stdout as it is serialised (no
/// document is built first), or ends the process (see the module).
pub fn json<T: serde::Serialize + ?Sized>(v: &T) {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    let written = serde_json::to_writer_pretty(&mut w, v)
        .map_err(std::io::Error::from)
        .and_then(|()| w.write_all(b"\n"))
        .and_then(|()| w.flush());
    if let Err(e) = written {
        if e.kind() != ErrorKind::BrokenPipe {
            let _ = writeln!(std::io::stderr(), "dexl: cannot write to stdout: {e}");
        }
        std::process::exit(WRITE_FAILED);
    }
}

/// `eprint!` that ends the process with exit 2 when stderr cannot be written.
macro_rules! err {
    ($($t:tt)*) => { $crate::out::stderr(&format!($($t)*)) };
}

/// `eprintln!` that ends the process with exit 2 when stderr cannot be written.
macro_rules! errln {
    ($($t:tt)*) => { $crate::out::stderr(&(format!($($t)*) + "\n")) };
}

pub(crate) use {err, errln};
