//! Typed IPC errors: each wraps the iceoryx2 error it came from (`#[source]`) and
//! names the service, node or session, so its one-line rendering says where and why.

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::ListenerCreateError;
use iceoryx2::port::notifier::NotifierCreateError;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;

use crate::messages::MsgError;

#[derive(Debug, thiserror::Error)]
pub enum WireError {
    #[error("invalid session name `{name}`: use 1-32 characters from A-Z a-z 0-9 _ -")]
    SessionName { name: String },
    /// A name iceoryx2 refuses (prefix, node or service name).
    #[error("session `{session}`: `{value}` is not usable as a {what} ({reason})")]
    Name {
        session: String,
        what: &'static str,
        value: String,
        reason: String,
    },
    #[error("node `{node}`: cannot create it: {source}")]
    Node {
        node: String,
        #[source]
        source: NodeCreationFailure,
    },
    #[error(
        "service `{service}`: incompatible message type: this binary speaks `{type_name}` ({size} bytes) \
         but the session's service was created with another type or layout (a different hilo version?)"
    )]
    IncompatibleType {
        service: String,
        type_name: &'static str,
        size: usize,
    },
    #[error("service `{service}`: cannot open or create it: {source}")]
    PubSub {
        service: String,
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    #[error("service `{service}`: cannot open or create it: {source}")]
    Event {
        service: String,
        #[source]
        source: EventOpenOrCreateError,
    },
    #[error("service `{service}`: cannot create publisher: {source}")]
    Publisher {
        service: String,
        #[source]
        source: PublisherCreateError,
    },
    /// Every subscriber place of a service is taken (`hint`: what gives more room).
    #[error("service `{service}`: all its {max} subscriber places are taken{hint}")]
    SubscribersFull {
        service: String,
        max: usize,
        hint: String,
    },
    /// The service exists with room for fewer subscribers than this process asks for.
    #[error(
        "service `{service}`: the session created it with room for fewer than the {asked} \
         subscribers this process asks for: start every process of the session with the same \
         {env} (or none)",
        env = crate::session::LOOP_SUBSCRIBERS_ENV
    )]
    SubscriberRoom { service: String, asked: usize },
    /// An environment variable hilo reads holds a value it cannot use.
    #[error("environment variable {var}=`{value}`: {reason}")]
    Env {
        var: &'static str,
        value: String,
        reason: String,
    },
    #[error("service `{service}`: cannot create subscriber: {source}")]
    Subscriber {
        service: String,
        #[source]
        source: SubscriberCreateError,
    },
    #[error("service `{service}`: cannot create notifier: {source}")]
    Notifier {
        service: String,
        #[source]
        source: NotifierCreateError,
    },
    #[error("service `{service}`: cannot create listener: {source}")]
    Listener {
        service: String,
        #[source]
        source: ListenerCreateError,
    },
    #[error("publish failed: {source}")]
    Send {
        #[source]
        source: SendError,
    },
    #[error("service `{service}`: receive failed: {source}")]
    Receive {
        service: &'static str,
        #[source]
        source: ReceiveError,
    },
    /// The peer stopped answering and its node is no longer alive in the session.
    #[error("session `{session}`: the {role} went away (silent, and no live {role} node)")]
    PeerGone { session: String, role: &'static str },
    /// A message carries another joint count than this process's robot.
    #[error("service `{service}`: the message has {got} joints, this {role}'s robot {expected}")]
    JointCount {
        service: &'static str,
        role: &'static str,
        expected: usize,
        got: usize,
    },
    /// The parameter service failed to open, or a port on it (reason: iceoryx2's).
    #[error("service `{service}`: {reason}")]
    Params { service: String, reason: String },
    #[error("session `{session}`: no controller serves parameters (none is running, or it does not support tuning, as a Python controller does not)")]
    NoController { session: String },
    #[error("service `{service}`: {source}")]
    Message {
        service: &'static str,
        #[source]
        source: MsgError,
    },
}

impl WireError {
    /// True for errors in what the user gave (names), as opposed to the system refusing.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            WireError::SessionName { .. } | WireError::Name { .. } | WireError::Env { .. }
        )
    }
    /// Process exit code: 2 for bad input, 1 for runtime failures.
    pub fn exit_code(&self) -> i32 {
        if self.is_usage() {
            2
        } else {
            1
        }
    }
}

pub type WireResult<T> = std::result::Result<T, WireError>;
