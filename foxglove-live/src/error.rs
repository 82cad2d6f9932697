//! Errors of the live view: a bad address or a server that cannot start.

/// Why the live Foxglove view could not start.
#[derive(Debug, thiserror::Error)]
pub enum FoxgloveError {
    /// `--foxglove ADDR` is not `HOST:PORT` or `PORT`.
    #[error("--foxglove {addr}: {reason}")]
    Addr { addr: String, reason: String },
    /// The WebSocket server did not start (port taken, address not local, …).
    #[error("--foxglove {addr}: cannot start the WebSocket server: {reason}")]
    Start { addr: String, reason: String },
    /// A channel could not be created (a topic used twice).
    #[error("foxglove channel {topic}: {reason}")]
    Channel { topic: String, reason: String },
}
