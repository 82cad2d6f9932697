//! The one way every hilo binary turns arguments into an exit code: parse with clap
//! (usage errors exit 2, `--help` exits 0), run, and print a failure as one line
//! `ROLE: error: …` with the error's exit code (2 for bad input, 1 otherwise). At exit
//! the session's last process removes what iceoryx2 keeps of it.

use std::ffi::OsString;

use clap::Parser;

use shared::error::Result;

/// Parse `args` (without the program name) as `P`, run `body`, return the exit code.
pub fn run_cli<P, I, T>(role: &str, args: I, body: impl FnOnce(P) -> Result<()>) -> i32
where
    P: Parser,
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let argv: Vec<OsString> = std::iter::once(OsString::from(role))
        .chain(args.into_iter().map(Into::into))
        .collect();
    let session = session_in_args(&argv);
    let cli = match P::try_parse_from(&argv) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let code = match body(cli) {
        Ok(()) => 0,
        Err(e) => {
            shared::say!("{role}: error: {e}");
            e.exit_code()
        }
    };
    // The body's session (and its node) is gone by now; if this process was the last
    // of the session, nothing of it stays in /dev/shm.
    shared::leftovers::remove_if_unused(&session);
    code
}

/// The session named on the command line (see `shared::leftovers::session_in_args`).
fn session_in_args(argv: &[OsString]) -> String {
    let args: Vec<String> = argv
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    shared::leftovers::session_in_args(&args)
}
