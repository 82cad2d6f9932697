//! `hilo-zenoh`: carries a hilo session's messages over Zenoh.

fn main() {
    eprintln!("hilo-zenoh: no subcommand is built yet");
    std::process::exit(2);
}
