//! What can go wrong in a feed process, each naming its flag, file or peer.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum FeedError {
    #[error(transparent)]
    Endpoint(#[from] crate::endpoint::EndpointError),
    #[error(transparent)]
    Wire(#[from] hilo_wire::WireError),
    #[error("zenoh: cannot declare the {what} on `{key}`: {reason}")]
    Declare {
        what: &'static str,
        key: String,
        reason: String,
    },
    #[error("--ready-file {path}: {source}")]
    ReadyFile {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("the bridge at {endpoint} did not answer within {secs} s (is `hilo bridge zenoh` running there?)")]
    NoBridge { endpoint: String, secs: u64 },
    #[error("the bridge at {endpoint} is gone (killed, or the link broke)")]
    BridgeGone { endpoint: String },
}

impl FeedError {
    pub fn declare(what: &'static str, key: &str, reason: impl std::fmt::Display) -> FeedError {
        FeedError::Declare {
            what,
            key: key.to_string(),
            reason: reason.to_string(),
        }
    }
}
