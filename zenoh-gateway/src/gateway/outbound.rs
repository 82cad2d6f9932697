//! Local iceoryx2 service → Zenoh key: one per message the remote side needs. Latched
//! samples (`plant_info`, `estimate`) are put again now and then, so a remote gateway
//! that connects late still gets them (Zenoh keeps no history here).

use std::time::Duration;

use hilo_wire::session::Sub;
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

/// What to forward of a local service.
pub struct Channel<T: Pod> {
    pub leaf: &'static str,
    pub sub: Sub<T>,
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

impl<T: Pod> Channel<T> {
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

impl<T: Pod> Outbound for Channel<T> {
    fn drain(&mut self) -> Result<usize, GatewayError> {
        let mut n = 0;
        while let Some(sample) = self.sub.receive().map_err(|e| GatewayError::Local {
            what: self.leaf,
            reason: format!("{e:?}"),
        })? {
            let msg: T = *sample;
            drop(sample);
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
