//! Local iceoryx2 service → Zenoh key: one per message the remote side needs. Latched
//! samples (`plant_info`, `estimate`) are put again now and then, so a remote gateway
//! that connects late still gets them (Zenoh keeps no history here).

use std::time::Duration;

use hilo_wire::messages::TelemetryMsg;
use hilo_wire::session::{self, Sub, TelemetrySub};
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use super::frame::{self, Pod};
use super::GatewayError;

/// Latched samples are put again this often.
pub const REPUT_NS: u64 = 500_000_000;

/// One outbound channel, type-erased so a gateway holds a list of them.
pub trait Outbound {
    /// Put everything the local subscriber queued; how many were put.
    fn drain(&mut self) -> Result<usize, GatewayError>;
    /// Put the last latched sample again if it is time (`now`: ns).
    fn reput(&mut self, now: u64) -> Result<(), GatewayError>;
}

/// A local subscriber whose messages the gateway forwards, one value at a time.
pub trait Source<T> {
    /// The next message, if one is queued (iceoryx2's error as text).
    fn next_msg(&self) -> Result<Option<T>, String>;
}

impl<T: Pod> Source<T> for Sub<T> {
    fn next_msg(&self) -> Result<Option<T>, String> {
        match self.receive() {
            Ok(s) => Ok(s.map(|s| *s)),
            Err(e) => Err(format!("{e:?}")),
        }
    }
}

/// Telemetry is packed to the law's counts locally; Zenoh carries the whole message
/// (the frame the monitors' feed uses too).
impl Source<TelemetryMsg> for TelemetrySub {
    fn next_msg(&self) -> Result<Option<TelemetryMsg>, String> {
        let mut t = TelemetryMsg::zeroed();
        // A sample that does not hold together is not forwarded.
        let mut refused = session::Refused::default();
        match session::next_telemetry(self, &mut t, &mut refused) {
            Ok(got) => Ok(got.then_some(t)),
            Err(e) => Err(e.to_string()),
        }
    }
}

/// What to forward of a local service.
pub struct Channel<T: Pod, S: Source<T> = Sub<T>> {
    pub leaf: &'static str,
    pub sub: S,
    pub zpub: Publisher<'static>,
    /// Forward only samples this accepts (stats: only the local role's own).
    pub keep: fn(&T) -> bool,
    /// Latched service: the last frame put and when.
    pub latched: Option<(Vec<u8>, u64)>,
}

/// A Zenoh publisher for the loop. State and torque are the critical path: `Drop`
/// (a full transmit queue loses the sample; the plant's protocol re-sends or falls
/// back) rather than `Block` (a stalled network would block the gateway and queue
/// stale cycles behind it), `express` (sent at once, not batched) and the real-time
/// priority. The rest shares the link at a lower priority and may wait (`Block`).
pub fn publisher(
    z: &zenoh::Session,
    key: String,
    hot: bool,
) -> Result<Publisher<'static>, GatewayError> {
    let (cc, prio) = if hot {
        (CongestionControl::Drop, Priority::RealTime)
    } else {
        (CongestionControl::Block, Priority::Data)
    };
    z.declare_publisher(key.clone())
        .congestion_control(cc)
        .priority(prio)
        .express(hot)
        .wait()
        .map_err(|e| GatewayError::Zenoh {
            what: format!("publisher on `{key}`"),
            reason: e.to_string(),
        })
}

impl<T: Pod, S: Source<T>> Channel<T, S> {
    fn put(&self, bytes: &[u8]) -> Result<(), GatewayError> {
        self.zpub
            .put(bytes)
            .wait()
            .map_err(|e| GatewayError::Zenoh {
                what: format!("put on `{}`", self.zpub.key_expr()),
                reason: e.to_string(),
            })
    }
}

impl<T: Pod, S: Source<T>> Outbound for Channel<T, S> {
    fn drain(&mut self) -> Result<usize, GatewayError> {
        let mut n = 0;
        while let Some(msg) = self.sub.next_msg().map_err(|reason| GatewayError::Local {
            what: self.leaf,
            reason,
        })? {
            if !(self.keep)(&msg) {
                continue;
            }
            let bytes = frame::encode(&msg);
            self.put(&bytes)?;
            if let Some(l) = &mut self.latched {
                *l = (bytes, hilo_wire::now_ns());
            }
            n += 1;
        }
        Ok(n)
    }

    fn reput(&mut self, now: u64) -> Result<(), GatewayError> {
        let due = match &self.latched {
            Some((bytes, at)) => !bytes.is_empty() && now.saturating_sub(*at) >= REPUT_NS,
            None => false,
        };
        if due {
            let bytes = self
                .latched
                .as_ref()
                .map(|l| l.0.clone())
                .unwrap_or_default();
            self.put(&bytes)?;
            self.latched = Some((bytes, now));
        }
        Ok(())
    }
}

/// The wait between drains when no event wakes the gateway.
pub const IDLE_WAIT: Duration = Duration::from_millis(10);
