//! The monitor's command line.

use clap::Parser;
use std::ffi::OsString;

#[derive(Parser, Debug)]
#[command(
    name = "monitor",
    about = "hilo monitor: watches a running loop (read only)",
    long_about = "hilo monitor: subscribes to the state, torque, telemetry, plant_info and stats of --session, \
        prints a status line per interval and a summary at exit. It never slows the loop: its queues \
        overflow safely and it counts what it missed. Monitors may attach and detach at any time."
)]
pub struct MonitorCli {
    #[command(flatten)]
    pub args: crate::headless::MonitorArgs,
}

pub fn main_from_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let argv = std::iter::once(OsString::from("monitor")).chain(args.into_iter().map(Into::into));
    let cli = match MonitorCli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match crate::headless::run(&cli.args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("monitor: error: {e}");
            e.exit_code()
        }
    }
}
