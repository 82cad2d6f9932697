//! The monitor feed over Zenoh: `feed publish` (the bridge, beside the loop) puts a
//! session's monitor-side services on Zenoh; `feed mirror` (beside a remote monitor)
//! re-publishes them into a local session where the ordinary monitor reads them.
//! docs/monitor.md, "Remote monitors over Zenoh".

pub mod error;
pub mod frame;
pub mod keys;
pub mod mirror;
pub mod process;
pub mod publish;

pub use error::FeedError;

#[derive(clap::Subcommand, Debug, Clone)]
pub enum FeedCmd {
    /// Publish a session's monitor feed and latched samples on Zenoh (`hilo bridge zenoh`).
    Publish(publish::PublishArgs),
    /// Re-publish a bridge's feed into a local session (started by `hilo monitor --zenoh`).
    Mirror(mirror::MirrorArgs),
}

pub fn run(cmd: &FeedCmd) -> Result<(), FeedError> {
    match cmd {
        FeedCmd::Publish(a) => publish::run(a),
        FeedCmd::Mirror(a) => mirror::run(a),
    }
}
