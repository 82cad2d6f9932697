//! The WebSocket server and its channels: JSON channels named and described by the
//! caller (the monitor's recording channels), `/tf` and `/scene` for the arm.

use std::net::SocketAddr;
use std::sync::Arc;

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use foxglove::{ChannelBuilder, WebSocketServerHandle};
use serde::Serialize;

use crate::arm::ArmScene;
use crate::decimate::Decimator;
use crate::error::FoxgloveError;
use crate::path::{PathTrace, PATH_POINTS};
use crate::{TOPIC_SCENE, TOPIC_TF};

/// Poses (transforms) and path samples per second: what a 3-D panel redraws smoothly.
pub const POSE_HZ: f64 = 50.0;
/// The path lines are re-sent this often (each carries the whole trace).
pub const PATH_HZ: f64 = 10.0;
/// The arm's bodies are re-sent this often, for viewers that connect later.
pub const BODY_HZ: f64 = 1.0;
/// Messages queued per client before the oldest are dropped: ≈ 4 s of every channel
/// at its decimated rate, so only a stalled viewer loses anything.
pub const CLIENT_BACKLOG: usize = 1024;

/// A JSON channel: its topic, JSON Schema and the most messages per second it carries
/// (0: every message).
#[derive(Clone, Debug)]
pub struct JsonTopic {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: serde_json::Value,
    pub max_hz: f64,
}

struct JsonChannel {
    topic: &'static str,
    channel: Arc<RawChannel>,
    every: Decimator,
}

struct Arm {
    scene: ArmScene,
    tf: Channel<FrameTransforms>,
    objects: Channel<SceneUpdate>,
    pose_every: Decimator,
    body_every: Decimator,
    sample_every: Decimator,
    path_every: Decimator,
    trace: PathTrace,
}

pub struct LiveServer {
    handle: Option<WebSocketServerHandle>,
    json: Vec<JsonChannel>,
    arm: Option<Arm>,
    buf: Vec<u8>,
    _context: Arc<Context>,
}

fn channel_error(topic: &str, e: impl std::fmt::Display) -> FoxgloveError {
    FoxgloveError::Channel {
        topic: topic.to_string(),
        reason: e.to_string(),
    }
}

impl LiveServer {
    /// Listen on `addr` (port 0: any free port, see [`Self::port`]) and advertise the
    /// JSON channels `topics`, plus `/tf` and `/scene` when there is an arm to draw.
    /// The server runs on its own threads (a tokio runtime); they inherit the calling
    /// thread's niceness.
    pub fn start(
        addr: SocketAddr,
        name: &str,
        topics: Vec<JsonTopic>,
        arm: Option<ArmScene>,
    ) -> Result<LiveServer, FoxgloveError> {
        let context = Context::new();
        let mut json = Vec::with_capacity(topics.len());
        for t in topics {
            let data = serde_json::to_vec(&t.schema).map_err(|e| channel_error(t.topic, e))?;
            let channel = ChannelBuilder::new(t.topic)
                .context(&context)
                .message_encoding("json")
                .schema(Schema::new(t.schema_name, "jsonschema", data))
                .build_raw()
                .map_err(|e| channel_error(t.topic, e))?;
            json.push(JsonChannel {
                topic: t.topic,
                channel,
                every: Decimator::at_hz(t.max_hz),
            });
        }
        let arm = arm.map(|scene| Arm {
            scene,
            tf: ChannelBuilder::new(TOPIC_TF).context(&context).build(),
            objects: ChannelBuilder::new(TOPIC_SCENE).context(&context).build(),
            pose_every: Decimator::at_hz(POSE_HZ),
            body_every: Decimator::at_hz(BODY_HZ),
            sample_every: Decimator::at_hz(POSE_HZ),
            path_every: Decimator::at_hz(PATH_HZ),
            trace: PathTrace::new(PATH_POINTS),
        });
        let handle = WebSocketServer::new()
            .name(name)
            .context(&context)
            .bind(addr.ip().to_string(), addr.port())
            .message_backlog_size(CLIENT_BACKLOG)
            .start_blocking()
            .map_err(|e| FoxgloveError::Start {
                addr: addr.to_string(),
                reason: e.to_string(),
            })?;
        Ok(LiveServer {
            handle: Some(handle),
            json,
            arm,
            buf: Vec::with_capacity(4096),
            _context: context,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.handle.as_ref().map_or(0, |h| h.port())
    }

    /// Publish on a JSON channel the record `make` builds, stamped `t_ns`, if the
    /// channel's rate allows it and someone subscribed (otherwise `make` never runs).
    pub fn publish_with<T: Serialize>(&mut self, topic: &str, t_ns: u64, make: impl FnOnce() -> T) {
        let Some(ch) = self.json.iter_mut().find(|c| c.topic == topic) else {
            return;
        };
        if !ch.every.due(t_ns) || !ch.channel.has_sinks() {
            return;
        }
        self.buf.clear();
        if serde_json::to_writer(&mut self.buf, &make()).is_ok() {
            ch.channel
                .log_with_meta(&self.buf, PartialMetadata::with_log_time(t_ns));
        }
    }

    /// The arm at joint angles `q` (a state of the loop, published at `t_ns`): its link
    /// transforms at [`POSE_HZ`], and its bodies again every second.
    pub fn pose(&mut self, q: &[f64], t_ns: u64) {
        let Some(arm) = &mut self.arm else { return };
        if arm.body_every.due(t_ns) && arm.objects.has_sinks() {
            arm.objects.log_with_time(&arm.scene.body(t_ns), t_ns);
        }
        if !arm.pose_every.due(t_ns) || !arm.tf.has_sinks() {
            return;
        }
        if let Some(tf) = arm.scene.transforms(q, t_ns) {
            arm.tf.log_with_time(&tf, t_ns);
        }
    }

    /// The end effector's actual and desired position (telemetry `x`, `x_des`):
    /// sampled at [`POSE_HZ`] into the paths, which go out at [`PATH_HZ`].
    pub fn path(&mut self, x: &[f64], x_des: &[f64], t_ns: u64) {
        let Some(arm) = &mut self.arm else { return };
        if arm.sample_every.due(t_ns) {
            let task = arm.scene.task;
            arm.trace.push(task.point(x), task.point(x_des));
        }
        if arm.path_every.due(t_ns) && arm.objects.has_sinks() {
            let root = arm.scene.model().root.clone();
            arm.objects
                .log_with_time(&arm.trace.scene(&root, t_ns), t_ns);
        }
    }

    /// A new plant run: its paths start afresh.
    pub fn new_run(&mut self) {
        if let Some(arm) = &mut self.arm {
            arm.trace.clear();
        }
    }

    /// Close every client connection and stop the server's tasks.
    pub fn stop(&mut self) {
        if let Some(h) = self.handle.take() {
            h.stop().detach_all();
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stop();
    }
}
