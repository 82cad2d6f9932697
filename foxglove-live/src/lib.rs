//! hilo's live Foxglove view: a Foxglove WebSocket server (the `foxglove` crate's) that
//! a monitor feeds with what it receives from the loop.
//!
//! The monitor owns the records and their JSON Schemas (the same channels as its MCAP
//! recordings); this crate serves them, decimated per channel to what a viewer can
//! draw, and adds the arm in 3-D: one `foxglove.FrameTransforms` per pose (forward
//! kinematics of every link of the chain) and `foxglove.SceneUpdate`s with the links
//! as primitives and the desired and actual end-effector paths as lines.
//!
//! Nothing here waits for a client: the server queues each client's messages and drops
//! the oldest when a queue is full (a slow viewer loses frames, the monitor never
//! blocks), and a channel nobody subscribes to costs no serialization.

pub mod addr;
pub mod arm;
pub mod decimate;
pub mod error;
pub mod geometry;
pub mod path;
pub mod server;

pub use addr::{parse_addr, DEFAULT_ADDR};
pub use arm::{ArmScene, TaskFrame};
pub use error::FoxgloveError;
pub use server::{JsonTopic, LiveServer};

/// Topic of the link transforms (`foxglove.FrameTransforms`).
pub const TOPIC_TF: &str = "/tf";
/// Topic of the 3-D scene (`foxglove.SceneUpdate`: the arm's links and the paths).
pub const TOPIC_SCENE: &str = "/scene";
