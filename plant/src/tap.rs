//! The monitor tap: the plant's hot loop hands each cycle's state and torque to a
//! thread of its own through a wait-free ring (rtrb) and goes on; that thread fans them
//! out to every monitor in batches on `hilo/<session>/monitor`, together with the
//! controller's telemetry, and keeps the latched samples (plant description, last Θ̂)
//! fresh for late joiners.
//!
//! Why a tap: every subscriber of a service costs each send on it ~70 ns (measured:
//! 16 monitors on `state` and `torque` took a spinning lockstep round trip from p50
//! 2.2 µs to 4.4 µs, docs/monitor.md). With the tap, `state` and `torque` have one
//! subscriber each (controller, plant) and `telemetry` one (this thread) however many
//! monitors attach; the hot loop pays one ring push per message (tens of ns), and the
//! fan-out is paid once per batch of `MONITOR_BATCH` cycles, on another thread. The tap
//! thread copies only what a message holds (its valid part) into the batches, whatever
//! the room for 16 joints; the ring itself takes whole messages.
//!
//! The loop never waits for the tap: when the ring is full (the tap thread stalled for
//! longer than the ring lasts) the message is dropped and counted, and the monitors see
//! the hole as a sequence gap, as they would for their own queue overflowing. The tap
//! thread is an ordinary (SCHED_OTHER, unpinned) thread on purpose: it must never
//! preempt the loop. So when plant and controller both spin under SCHED_FIFO on a
//! 2-core machine, nothing else runs — the tap and the monitors included — and the
//! monitors lose most samples (counted: `monitor_feed_dropped` in the plant's report).

use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use hilo_wire::messages::{
    flags, MonitorBatch, PlantInfoMsg, StateMsg, TelemetryMsg, TorqueMsg, ValidPart, MONITOR_BATCH,
};
use hilo_wire::now_ns;
use hilo_wire::session::{self, Pub, Refused, Session, TelemetrySub, TAP_TELEMETRY_BUFFER};
use iceoryx2::port::update_connections::UpdateConnections;
use rtrb::{Consumer, Producer, RingBuffer};
use shared::error::{HiloError, Result};

/// Ring slots: 32 Ki messages ≈ 55 ms of a spinning lockstep loop (300 k cycles/s, two
/// messages a cycle), 16 s at 1 kHz; longer than the VM's ~100 ms stalls only at low rates.
/// A slot holds a whole 16-joint state (~470 B), so the ring is ~15 MB, allocated once.
pub const RING_CAPACITY: usize = 1 << 15;
/// How often the tap thread drains the ring: bounds what a live view lags behind, and
/// is how often it takes a CPU from the loop on a 2-core machine.
pub const DRAIN_PERIOD: Duration = Duration::from_millis(2);
/// How often late joiners' latched samples are refreshed (connections updated).
const LATCH_PERIOD_NS: u64 = 10_000_000;
/// Niceness of the tap thread: it serves the monitors, so it waits when the CPU is
/// contended (spinning loops without SCHED_FIFO), like they do.
const TAP_NICE: i32 = 10;
/// At the end of a run, wait at most this long for the last cycle's telemetry.
const FINAL_TELEMETRY_WAIT_NS: u64 = 200_000_000;

/// One message taken by the hot loop.
/// Not boxed: the hot path allocates nothing; a torque's slot wastes the difference.
#[allow(clippy::large_enum_variant)]
pub enum Tapped {
    State(StateMsg),
    Torque(TorqueMsg),
}

/// What the tap did over a run (for the plant's report).
#[derive(Debug, Default, Clone, Copy)]
pub struct TapStats {
    /// Batches published on `hilo/<session>/monitor`.
    pub batches: u64,
    /// Messages the hot loop could not hand over (ring full): monitors see them as gaps.
    pub dropped: u64,
    /// CPU time the tap thread used over its life, ns (part of the plant's CPU).
    pub cpu_ns: u64,
}

/// The hot loop's end of the tap.
pub struct Tap {
    ring: Producer<Tapped>,
    dropped: u64,
    thread: JoinHandle<TapStats>,
}

impl Tap {
    /// Start the tap thread (before the caller pins itself or takes SCHED_FIFO, so the
    /// thread stays an ordinary, unpinned one), open its ports and publish `info`.
    pub fn start(session_name: &str, info: PlantInfoMsg) -> Result<Tap> {
        let (ring, rx) = RingBuffer::new(RING_CAPACITY);
        let (ready_tx, ready_rx) = mpsc::channel::<Result<()>>();
        let name = session_name.to_string();
        let thread = std::thread::Builder::new()
            .name("plant-tap".into())
            .spawn(move || {
                // Like a monitor (`monitor --nice`), the tap yields a contended CPU to
                // the loop; a failure only leaves it at the plant's niceness.
                let _ = shared::realtime::set_nice(TAP_NICE);
                match Relay::open(&name, info) {
                    Ok(relay) => {
                        let _ = ready_tx.send(Ok(()));
                        relay.run(rx)
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        TapStats::default()
                    }
                }
            })
            .map_err(|source| HiloError::Spawn {
                role: "the monitor tap thread".into(),
                source,
            })?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Tap {
                ring,
                dropped: 0,
                thread,
            }),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(HiloError::ThreadDied {
                thread: "monitor tap thread",
            }),
        }
    }

    #[inline]
    pub fn state(&mut self, s: &StateMsg) {
        if self.ring.push(Tapped::State(*s)).is_err() {
            self.dropped += 1;
        }
    }

    #[inline]
    pub fn torque(&mut self, t: &TorqueMsg) {
        if self.ring.push(Tapped::Torque(*t)).is_err() {
            self.dropped += 1;
        }
    }

    /// Hand over the run's final state, close the ring and wait for the tap thread to
    /// publish what is left (at most [`FINAL_TELEMETRY_WAIT_NS`] plus a drain).
    ///
    /// The final state is what ends a monitor's run, so it is never dropped: the loop
    /// is over, and this thread may wait for room in the ring (up to a second; a tap
    /// thread starved by two SCHED_FIFO spinners gets the CPU back once we sleep).
    pub fn finish(self, final_state: &StateMsg) -> TapStats {
        let Tap {
            mut ring,
            dropped,
            thread,
        } = self;
        let until = now_ns() + 1_000_000_000;
        let mut lost_final = 0;
        while ring.push(Tapped::State(*final_state)).is_err() {
            if now_ns() > until {
                lost_final = 1;
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        drop(ring);
        let mut stats = thread.join().unwrap_or_default();
        stats.dropped += dropped + lost_final;
        stats
    }
}

/// The tap thread's ports and the batch being filled.
struct Relay {
    feed: Pub<MonitorBatch>,
    telemetry: TelemetrySub,
    /// Telemetry samples refused (counts that do not hold together).
    refused: Refused,
    estimate: Pub<TelemetryMsg>,
    info: Pub<PlantInfoMsg>,
    batch: MonitorBatch,
    stats: TapStats,
    /// Newest telemetry with Θ̂, not yet latched on `estimate`.
    unlatched: Option<TelemetryMsg>,
    last_torque_seq: Option<u64>,
    last_telemetry_seq: Option<u64>,
    _sess: Session,
}

impl Relay {
    fn open(session_name: &str, info: PlantInfoMsg) -> Result<Relay> {
        let sess = Session::join(session_name, "plant-tap")?;
        let n = |leaf: &str| session::service_name(&sess.name, leaf);
        let relay = Relay {
            feed: session::publisher(&sess.monitor_feed()?, &n("monitor"))?,
            telemetry: session::subscriber(
                &sess.telemetry()?,
                &n("telemetry"),
                TAP_TELEMETRY_BUFFER,
            )?,
            estimate: session::publisher(&sess.estimate()?, &n("estimate"))?,
            info: session::publisher(&sess.plant_info()?, &n("plant_info"))?,
            batch: MonitorBatch::empty(),
            stats: TapStats::default(),
            unlatched: None,
            last_torque_seq: None,
            last_telemetry_seq: None,
            refused: Refused::default(),
            _sess: sess,
        };
        session::send(&relay.info, info)?;
        Ok(relay)
    }

    fn run(mut self, mut ring: Consumer<Tapped>) -> TapStats {
        let mut last_latch = 0u64;
        let mut final_state = None;
        loop {
            // Checked before draining: everything pushed before the hot loop let go of
            // the ring is drained below.
            let closed = ring.is_abandoned();
            while let Ok(m) = ring.pop() {
                match m {
                    Tapped::State(s) if s.flags & flags::FINAL != 0 => final_state = Some(s),
                    Tapped::State(s) => self.push_state(&s),
                    Tapped::Torque(t) => self.push_torque(&t),
                }
            }
            self.take_telemetry();
            self.flush();
            let now = now_ns();
            if now.saturating_sub(last_latch) >= LATCH_PERIOD_NS {
                last_latch = now;
                self.latch();
            }
            if closed {
                break;
            }
            std::thread::sleep(DRAIN_PERIOD);
        }
        if let Some(f) = final_state {
            // The final state ends a monitor's run: let the last answered cycle's
            // telemetry (published after its torque) go out before it.
            let answered_last = self.last_torque_seq.is_some_and(|s| s + 1 >= f.seq);
            let until = now_ns() + FINAL_TELEMETRY_WAIT_NS;
            while answered_last
                && self.last_telemetry_seq.is_none_or(|s| s + 1 < f.seq)
                && now_ns() < until
            {
                std::thread::sleep(DRAIN_PERIOD);
                self.take_telemetry();
            }
            self.push_state(&f);
            self.flush();
        }
        self.latch();
        self.stats.cpu_ns = shared::cpu::thread_cpu_ns();
        self.stats
    }

    /// Telemetry straight from its sample (packed to the law's counts) into the batch,
    /// valid part only. A sample whose counts do not hold together is skipped (said once).
    fn take_telemetry(&mut self) {
        loop {
            if self.batch.n_telemetry as usize == MONITOR_BATCH {
                self.flush();
            }
            let k = self.batch.n_telemetry as usize;
            let before = self.refused.count;
            let got = session::next_telemetry(
                &self.telemetry,
                &mut self.batch.telemetry[k],
                &mut self.refused,
            );
            if let (0, Some(e)) = (before, self.refused.first) {
                shared::say!("plant: telemetry sample refused: {e} (further ones silently)");
            }
            if !matches!(got, Ok(true)) {
                break;
            }
            let t = &self.batch.telemetry[k];
            if t.n_theta > 0 {
                self.unlatched
                    .get_or_insert_with(TelemetryMsg::zeroed)
                    .copy_valid_from(t);
            }
            self.last_telemetry_seq = Some(t.seq);
            self.batch.n_telemetry += 1;
        }
    }

    fn push_state(&mut self, s: &StateMsg) {
        if self.batch.n_state as usize == MONITOR_BATCH {
            self.flush();
        }
        self.batch.state[self.batch.n_state as usize].copy_valid_from(s);
        self.batch.n_state += 1;
    }

    fn push_torque(&mut self, t: &TorqueMsg) {
        self.last_torque_seq = Some(t.seq);
        if self.batch.n_torque as usize == MONITOR_BATCH {
            self.flush();
        }
        self.batch.torque[self.batch.n_torque as usize].copy_valid_from(t);
        self.batch.n_torque += 1;
    }

    /// Publish the batch being filled, if it holds anything: its counts and the valid
    /// part of each entry, written into the loaned sample (not the whole 148 KB batch
    /// by value). With no monitor attached this is a copy into shared memory and
    /// nothing else.
    fn flush(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        if session::send_valid(&self.feed, &self.batch).is_ok() {
            self.stats.batches += 1;
        }
        self.batch.n_state = 0;
        self.batch.n_torque = 0;
        self.batch.n_telemetry = 0;
    }

    /// Re-publish the newest Θ̂ (a restarted controller `--resume`s from it) and let
    /// late subscribers of the latched services get their history.
    fn latch(&mut self) {
        if let Some(t) = self.unlatched.take() {
            let _ = session::send(&self.estimate, t);
        }
        let _ = self.estimate.update_connections();
        let _ = self.info.update_connections();
    }
}
