//! `hilo`: the launcher. `hilo run` starts the plant, the controller and the monitor
//! as three OS processes (re-executing this binary as `hilo plant|controller|monitor`),
//! supervises them, and writes the run summary. `cargo run --release` = `hilo run`.

mod bridge;
mod clean;
mod hil_test;
mod launcher;
mod model_cmd;
mod param_cmd;
mod replay;
mod soak;
mod zenoh_run;

use clap::{Parser, Subcommand};
use hilo_bench as bench;
use std::ffi::OsString;

#[derive(Parser, Debug)]
#[command(
    name = "hilo",
    version,
    about = "Robot control loop as three processes over iceoryx2, measuring its own latency and jitter",
    long_about = "hilo runs a robot control loop as three processes — plant simulator, controller, monitor — \
        talking through iceoryx2 shared memory, and measures the loop's round trip, jitter and the cost of \
        the torque computation cycle by cycle.\n\nWith no subcommand, `hilo` runs the default scenario \
        (scenarios/fl-pd.toml, built in) like `hilo run`.\n\nThe roles can also be started by hand, in any \
        order, in three terminals: `hilo plant --session S`, `hilo controller --session S`, \
        `hilo monitor --session S`."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario: plant, controller and monitor as three processes.
    Run(launcher::RunArgs),
    /// List a session's processes and remove resources left by dead ones.
    Clean(clean::CleanArgs),
    /// Run scenarios as HIL-style tests: check their [expect] tables, write JUnit XML.
    Test(hil_test::TestArgs),
    /// Long lockstep run: nothing lost or duplicated, no process grows (not in `cargo test`).
    Soak(soak::SoakArgs),
    /// Latency benchmark: same-run baselines, the loop matrix, Markdown + JSON + HdrHistogram logs.
    Bench(bench::BenchArgs),
    /// A running session's tunable parameters: `hilo param list|set --session S [kp=120 …]`.
    Param(param_cmd::ParamArgs),
    /// Carry a session to other machines: `hilo bridge zenoh --session S [--listen E]`
    /// publishes its monitor feed for `hilo monitor --zenoh tcp/HOST:7447`.
    Bridge(bridge::BridgeArgs),
    /// Robot model tools: `hilo model urdf --robot planar4|quanser4 --params P [--out F]`.
    Model(model_cmd::ModelArgs),
    /// One side of a `hilo bench` baseline (started by `hilo bench`).
    #[command(hide = true)]
    BenchPeer(bench::baselines::PeerArgs),
    /// Open-loop replay: feed a recording's states to a controller, compare its torques.
    Replay(replay::ReplayArgs),
    /// Closed-loop re-simulation: re-run a recording's configuration, compare states and torques.
    Resim(replay::resim::ResimArgs),
    /// The plant role (simulator) and its offline tools: see `hilo plant --help`.
    #[command(disable_help_flag = true)]
    Plant {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
    /// The controller role: see `hilo controller --help`.
    #[command(disable_help_flag = true)]
    Controller {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
    /// The monitor role: see `hilo monitor --help`.
    #[command(disable_help_flag = true)]
    Monitor {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
}

fn main() {
    let argv: Vec<OsString> = std::env::args_os().collect();
    // Roles get their arguments untouched, so `hilo plant …` is exactly `plant …`.
    if let Some(first) = argv.get(1).and_then(|a| a.to_str()) {
        let rest = argv[2..].to_vec();
        match first {
            "plant" => std::process::exit(plant::cli::main_from_args(rest)),
            "controller" => std::process::exit(controller::cli::main_from_args(rest)),
            "monitor" => std::process::exit(monitor::cli::main_from_args(rest)),
            _ => {}
        }
    }
    let cli = match Cli::try_parse_from(&argv) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    let code = match cli.command {
        None => launcher::run(&launcher::RunArgs::default()),
        Some(Command::Run(a)) => launcher::run(&a),
        Some(Command::Clean(a)) => clean::run(&a),
        Some(Command::Test(a)) => hil_test::run(&a),
        Some(Command::Soak(a)) => soak::run(&a),
        Some(Command::Bench(a)) => bench::run(&a),
        Some(Command::Model(a)) => model_cmd::run(&a),
        Some(Command::Param(a)) => param_cmd::run(&a),
        Some(Command::Bridge(a)) => bridge::run(&a),
        Some(Command::Replay(a)) => replay::run(&a),
        Some(Command::Resim(a)) => replay::resim::run(&a),
        Some(Command::BenchPeer(a)) => bench::baselines::peer_main(&a),
        Some(Command::Plant { .. })
        | Some(Command::Controller { .. })
        | Some(Command::Monitor { .. }) => {
            unreachable!("roles are dispatched before parsing")
        }
    };
    std::process::exit(code);
}
