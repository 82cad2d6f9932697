//! Zenoh key → local iceoryx2 service: decode the frame, refuse what does not check
//! (counted, and named once on stderr), publish, and wake the local peer where it
//! waits on an event (`state` for a controller, `torque` for a plant).

use hilo_wire::messages::TelemetryMsg;
use hilo_wire::session::{self, Notif, Pub, TelemetryPub};
use hilo_wire::WireResult;

use super::frame::{self, Pod};
use super::GatewayError;

/// One inbound channel, type-erased so a gateway holds a list of them.
pub trait Inbound {
    /// The key's last chunk this channel takes (`torque`, …).
    fn leaf(&self) -> &'static str;
    /// Publish one received frame locally; false if it was refused.
    fn deliver(&mut self, frame: &[u8]) -> Result<bool, GatewayError>;
    /// Frames refused so far.
    fn refused(&self) -> u64;
}

/// A local publisher the gateway puts received messages on.
pub trait Sink {
    type Msg: Pod;
    fn publish(&self, msg: Self::Msg) -> WireResult<usize>;
}

impl<T: Pod> Sink for Pub<T> {
    type Msg = T;
    fn publish(&self, msg: T) -> WireResult<usize> {
        session::send(self, msg)
    }
}

/// Telemetry from Zenoh (whole messages) is packed to its counts for the local service.
impl Sink for TelemetryPub {
    type Msg = TelemetryMsg;
    fn publish(&self, msg: TelemetryMsg) -> WireResult<usize> {
        session::send_telemetry(self, &msg)
    }
}

/// What to publish of a Zenoh key.
pub struct Channel<P: Sink> {
    pub leaf: &'static str,
    pub publ: P,
    /// Wakes the local peer after each sample (hot channels only).
    pub notify: Option<Notif>,
    /// Latched service: publish a sample only when it differs from the last one (the
    /// remote side re-puts it every half second).
    pub latched: Option<Vec<u8>>,
    pub refused: u64,
    pub logged: bool,
    /// The gateway's name in messages (`hilo-zenoh loop (plant side)`).
    pub who: &'static str,
}

impl<P: Sink> Channel<P> {
    fn refuse(&mut self, e: frame::FrameError) {
        self.refused += 1;
        if !self.logged {
            shared::say!(
                "{}: `{}` from Zenoh refused: {e} (counted; further ones silently)",
                self.who,
                self.leaf
            );
            self.logged = true;
        }
    }
}

impl<P: Sink> Inbound for Channel<P> {
    fn leaf(&self) -> &'static str {
        self.leaf
    }

    fn deliver(&mut self, bytes: &[u8]) -> Result<bool, GatewayError> {
        let msg = match frame::decode::<P::Msg>(bytes) {
            Ok(m) => m,
            Err(e) => {
                self.refuse(e);
                return Ok(false);
            }
        };
        if let Some(last) = &mut self.latched {
            if last.as_slice() == bytes {
                return Ok(true);
            }
            *last = bytes.to_vec();
        }
        self.publ.publish(msg).map_err(|e| GatewayError::Local {
            what: self.leaf,
            reason: e.to_string(),
        })?;
        if let Some(n) = &self.notify {
            let _ = n.notify();
        }
        Ok(true)
    }

    fn refused(&self) -> u64 {
        self.refused
    }
}
