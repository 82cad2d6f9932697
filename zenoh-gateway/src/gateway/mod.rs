//! `hilo-zenoh loop`: the gateway that carries one side of a loop across machines.
//! The plant and the controller keep speaking iceoryx2 on their own machine; a
//! gateway beside each moves their messages over Zenoh (framed, checked on receipt)
//! and stands in locally for the role across the link.

pub mod args;
pub mod error;
pub mod frame;
pub mod inbound;
pub mod keys;
pub mod outbound;
pub mod presence;
pub mod role;
pub mod routes;
pub mod run;

pub use args::LoopArgs;
pub use error::GatewayError;
pub use role::Role;
