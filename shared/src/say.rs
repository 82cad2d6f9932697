//! One line to stderr in one `write`: the roles of a `hilo run`, their gateways and
//! the launcher share one stderr pipe, and `eprintln!` writes a formatted line piece
//! by piece (stderr is unbuffered), so two processes could cut into each other's
//! lines — a test waiting for "link up" once read "hilo-zenoh loop (plant side)plant:
//! session …". A write of one line (< 4 KiB, PIPE_BUF) to a pipe is atomic.

/// `eprintln!`, written at once. Use it for every line a role prints; not in unit tests,
/// whose `eprintln!` the test harness captures (this write goes past it).
#[macro_export]
macro_rules! say {
    () => {
        $crate::say!("")
    };
    ($($arg:tt)*) => {{
        use ::std::io::Write as _;
        let mut line = ::std::format!($($arg)*);
        line.push('\n');
        let _ = ::std::io::stderr().lock().write_all(line.as_bytes());
    }};
}
