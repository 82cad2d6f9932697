//! `hilo-zenoh`: carries a hilo session's messages over Zenoh.

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "hilo-zenoh",
    version,
    about = "hilo over Zenoh: the monitor feed (`feed`) and the loop (`loop`) between machines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The monitor feed: `feed publish` beside the loop, `feed mirror` beside a remote monitor.
    #[command(subcommand)]
    Feed(hilo_zenoh::feed::FeedCmd),
    /// The loop over Zenoh (plant and controller on different machines).
    Loop,
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Feed(f) => hilo_zenoh::feed::run(f).map_err(|e| e.to_string()),
        Command::Loop => Err("`loop` is not built in this branch".to_string()),
    };
    if let Err(e) = result {
        eprintln!("hilo-zenoh: {e}");
        std::process::exit(1);
    }
}
