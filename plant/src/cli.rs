//! The plant's command line: the live plant (default) and the offline tools.

use clap::{Parser, Subcommand};
use std::ffi::OsString;

use crate::offline::{dynamics, simulate};

#[derive(Parser, Debug)]
#[command(
    name = "plant",
    about = "hilo plant: robot simulator and offline model tools",
    long_about = "hilo plant: the simulator that stands in for the robot.\n\n\
        Without a subcommand it runs live: it publishes the state at each tick, waits for the \
        controller's torque, validates it (fallback on late/invalid torques) and integrates with RK4. \
        It waits for a controller in the same --session before its clock starts.",
    args_conflicts_with_subcommands = true
)]
pub struct PlantCli {
    #[command(flatten)]
    pub live: crate::live::LiveArgs,
    #[command(subcommand)]
    pub command: Option<PlantCommand>,
}

#[derive(Subcommand, Debug)]
pub enum PlantCommand {
    /// Evaluate the robot model on JSON lines from stdin (tau, M, C q̇, G, FK, J, Y, Θ).
    Dynamics(dynamics::DynamicsArgs),
    /// Integrate the robot offline (RK4, no IPC) and write a CSV trajectory.
    Simulate(simulate::SimulateArgs),
}

/// Parse `args` (without the program name), run, and return the process exit code.
pub fn main_from_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    hilo_cli::run_cli("plant", args, |cli: PlantCli| match &cli.command {
        Some(PlantCommand::Dynamics(a)) => dynamics::run(a),
        Some(PlantCommand::Simulate(a)) => simulate::run(a),
        None => crate::live::run(&cli.live),
    })
}
