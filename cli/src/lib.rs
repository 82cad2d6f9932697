//! What every hilo binary shares on its command line and around its processes: the
//! options each role takes (and the launcher forwards), the one way arguments become
//! an exit code, and the supervision of child processes (`hilo run`, `hilo test`,
//! `hilo soak`, `hilo bench`). Kept out of the libraries below it, so that nothing a
//! hardware bridge links pulls in clap.

pub mod args;
pub mod cli_main;
pub mod supervise;
pub mod transport;

pub use args::{CommonArgs, WaitMode};
pub use cli_main::run_cli;
