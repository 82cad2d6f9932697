//! `hilo-zenoh`: carries a hilo session's messages over Zenoh. One subcommand per
//! concern, each in a module of its own.

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "hilo-zenoh",
    version,
    about = "hilo over Zenoh: the loop (`loop`) and the monitor feed (`feed`) between machines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The loop's gateway beside a plant or a controller (started by `--transport zenoh`).
    Loop(hilo_zenoh::gateway::LoopArgs),
    /// The monitor feed: `feed publish` beside the loop, `feed mirror` beside a remote monitor.
    #[command(subcommand)]
    Feed(hilo_zenoh::feed::FeedCmd),
}

fn main() {
    let cli = Cli::parse();
    let code = match &cli.command {
        Command::Loop(a) => match hilo_zenoh::gateway::run::run(a) {
            Ok(()) => 0,
            Err(e) => {
                shared::say!("hilo-zenoh loop: {e}");
                e.exit_code()
            }
        },
        Command::Feed(f) => match hilo_zenoh::feed::run(f) {
            Ok(()) => 0,
            Err(e) => {
                shared::say!("hilo-zenoh feed: {e}");
                1
            }
        },
    };
    std::process::exit(code);
}
