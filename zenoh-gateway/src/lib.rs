//! hilo over Zenoh. The loop's processes keep speaking iceoryx2 on their own machine;
//! this crate carries their messages between machines:
//!
//! - `endpoint`: the Zenoh session of one side (`--listen` or `--connect`, loopback
//!   by default, no multicast scouting: a session reaches exactly the peer it names).
//! - `pod`: messages as bytes (both framings below send them so).
//! - `gateway`: `hilo-zenoh loop`, one side of a loop across machines.
//! - `feed`: the monitor feed over Zenoh (`feed publish`, the bridge; `feed mirror`,
//!   its remote end).

pub mod endpoint;
pub mod feed;
pub mod gateway;
pub mod pod;
