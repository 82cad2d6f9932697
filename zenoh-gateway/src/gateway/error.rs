//! What stops a gateway.

use crate::endpoint::EndpointError;

#[derive(Debug, thiserror::Error)]
pub enum GatewayError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Endpoint(#[from] EndpointError),
    #[error("zenoh {what}: {reason}")]
    Zenoh { what: String, reason: String },
    #[error("local iceoryx2 `{what}`: {reason}")]
    Local { what: &'static str, reason: String },
    #[error("local iceoryx2 session: {0}")]
    Wire(String),
    #[error("a gateway thread ({0}) panicked")]
    Thread(&'static str),
}

impl GatewayError {
    /// The process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            GatewayError::Usage(_) | GatewayError::Endpoint(EndpointError::Endpoint { .. }) => 2,
            _ => 1,
        }
    }
}
