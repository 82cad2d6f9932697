//! The one way every hilo binary turns arguments into an exit code: parse with clap
//! (usage errors exit 2, `--help` exits 0), run, and print a failure as one line
//! `ROLE: error: …` with the error's exit code (2 for bad input, 1 otherwise).

use std::ffi::OsString;

use clap::Parser;

use crate::error::Result;

/// Parse `args` (without the program name) as `P`, run `body`, return the exit code.
pub fn run_cli<P, I, T>(role: &str, args: I, body: impl FnOnce(P) -> Result<()>) -> i32
where
    P: Parser,
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let argv = std::iter::once(OsString::from(role)).chain(args.into_iter().map(Into::into));
    let cli = match P::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match body(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("{role}: error: {e}");
            e.exit_code()
        }
    }
}
