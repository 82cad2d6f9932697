//! `hilo-zenoh`: carries a hilo session's messages over Zenoh. One subcommand per
//! concern, each in a module of its own.

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "hilo-zenoh",
    about = "hilo over Zenoh: the loop across machines, the monitor feed"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The loop's gateway beside a plant or a controller (started by `--transport zenoh`).
    Loop(hilo_zenoh::gateway::LoopArgs),
    // The monitor-feed bridge (`Feed`, src/feed/) goes here.
}

fn main() {
    let cli = Cli::parse();
    let code = match &cli.command {
        Command::Loop(a) => match hilo_zenoh::gateway::run::run(a) {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("hilo-zenoh loop: {e}");
                e.exit_code()
            }
        },
    };
    std::process::exit(code);
}
