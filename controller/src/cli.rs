//! The controller's command line.

use clap::Parser;
use std::ffi::OsString;

#[derive(Parser, Debug)]
#[command(
    name = "controller",
    about = "hilo controller: answers each plant state with a torque",
    long_about = "hilo controller: subscribes to the plant's state in --session, computes the torque with \
        the scenario's control law, and publishes it with its timestamps (receive, compute start/end). \
        It waits for a plant and exits when the plant's run ends (unless --stay)."
)]
pub struct ControllerCli {
    #[command(flatten)]
    pub live: crate::live::LiveArgs,
}

pub fn main_from_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    hilo_cli::run_cli("controller", args, |cli: ControllerCli| {
        crate::live::run(&cli.live)
    })
}
