//! The monitor's side of the session: its subscriptions and one poll that drains every
//! queue into the model, the recording and the histogram log.
//!
//! By default the loop's messages come from the plant's monitor tap
//! (`hilo/<session>/monitor`, batches of 32 cycles, plant/src/tap.rs), so attaching a
//! monitor adds no subscriber to the loop's own services. `--feed direct` subscribes to
//! `state`, `torque` and `telemetry` themselves instead (what the tap saves is measured
//! against it: scripts/bench-monitors.sh).
//!
//! The loop never waits for a monitor: its queues overflow safely, oldest first. A
//! monitor that lags therefore loses samples; each hole shows as a sequence gap, is
//! counted, and (when recording) is written to the recording's `/gap` channel.

use std::path::PathBuf;
use std::time::Duration;

use hilo_wire::messages::{
    MonitorBatch, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg,
};
use hilo_wire::session::{self, Session, Sub, TelemetrySub, MONITOR_BUFFER, MONITOR_FEED_BUFFER};
use shared::clock::now_ns;
use shared::error::{HiloError, Result};
use shared::report::MonitorReport;

use crate::foxglove::{FoxgloveView, LatencyRec};
use crate::hlog::{HlogWriter, TAG_COMPUTE, TAG_ROUND_TRIP};
use crate::model::Model;
use crate::record::Recorder;
use crate::wire::GapRec;

/// Where the monitor writes, besides the screen.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    pub record: Option<PathBuf>,
    pub hlog: Option<PathBuf>,
    /// Created once the subscriptions exist (the launcher waits for it before it
    /// starts the plant, so a recording starts at cycle 0).
    pub ready_file: Option<PathBuf>,
    pub feed: Feed,
    /// The run's description for the recording (`hilo.run`, see [`crate::meta`]).
    pub run_metadata: Option<std::collections::BTreeMap<String, String>>,
    /// `--foxglove`: serve a live Foxglove view here, of this scenario's robot.
    pub foxglove: Option<(std::net::SocketAddr, Box<shared::scenario::Scenario>)>,
}

/// Where the loop's state, torque and telemetry messages come from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Feed {
    /// The plant's monitor tap: batches off the hot path; the loop's services keep one
    /// subscriber each however many monitors attach.
    #[default]
    Tap,
    /// Subscribe to the loop's `state`, `torque` and `telemetry` services themselves:
    /// each such monitor costs every send of the loop ~70 ns (for comparisons). They
    /// have room for 8 subscribers, more if every process of the session sets
    /// HILO_LOOP_SUBSCRIBERS.
    Direct,
}

enum LoopPorts {
    Tap(Sub<MonitorBatch>),
    Direct {
        state: Sub<StateMsg>,
        torque: Sub<TorqueMsg>,
        telemetry: TelemetrySub,
    },
}

struct Ports {
    feed: LoopPorts,
    stats: Sub<StatsMsg>,
    info: Sub<PlantInfoMsg>,
}

/// Sequence holes met while draining, written to `/gap` after the drain.
#[derive(Default)]
struct Holes {
    state: Vec<(u64, u64, u64)>,
    torque: Vec<(u64, u64, u64)>,
    telemetry: Vec<(u64, u64, u64)>,
    drained: [u64; 3],
}

pub struct Live {
    ports: Ports,
    pub model: Model,
    rec: Option<Recorder>,
    fox: Option<FoxgloveView>,
    hlog: Option<HlogWriter>,
    interval_start: u64,
    period: Duration,
    poll_max: Duration,
    /// Gaps seen in any stream (state, torque, telemetry), and samples missing in them.
    pub gaps: u64,
    pub gap_samples: u64,
    _sess: Session,
}

/// The poll period after a poll that took `drained` of a queue of `capacity`.
fn next_period(period: Duration, drained: usize, capacity: usize, max: Duration) -> Duration {
    if drained * 2 > capacity {
        (period / 2).max(POLL_MIN)
    } else if drained * 8 < capacity {
        (period * 2).min(max)
    } else {
        period
    }
}

/// Interval of the latency histograms ("last second" and `--hlog`).
const INTERVAL_NS: u64 = 1_000_000_000;
/// Bounds of the poll period: 10 ms keeps a live view fluid; while recording, 5 ms
/// (the queue then lasts 5× longer than the wait even in a spinning lockstep loop).
pub const POLL_MIN: Duration = Duration::from_micros(250);
pub const POLL_MAX: Duration = Duration::from_millis(10);
pub const POLL_MAX_RECORDING: Duration = Duration::from_millis(5);

impl Live {
    pub fn open(session_name: &str, out: &Outputs, comment: &str) -> Result<Live> {
        let sess = Session::join(session_name, "monitor")?;
        let n = |leaf: &str| session::service_name(&sess.name, leaf);
        let feed = match out.feed {
            Feed::Tap => LoopPorts::Tap(session::subscriber(
                &sess.monitor_feed()?,
                &n("monitor"),
                MONITOR_FEED_BUFFER,
            )?),
            Feed::Direct => LoopPorts::Direct {
                state: session::subscriber(&sess.state()?, &n("state"), MONITOR_BUFFER)?,
                torque: session::subscriber(&sess.torque()?, &n("torque"), MONITOR_BUFFER)?,
                telemetry: session::subscriber(
                    &sess.telemetry()?,
                    &n("telemetry"),
                    MONITOR_BUFFER,
                )?,
            },
        };
        let ports = Ports {
            feed,
            stats: session::subscriber(&sess.stats()?, &n("stats"), 64)?,
            info: session::subscriber(&sess.plant_info()?, &n("plant_info"), 1)?,
        };
        let rec = match &out.record {
            Some(p) => {
                let mut r = Recorder::create(p)?;
                if let Some(run) = &out.run_metadata {
                    r.describe(run)?;
                }
                Some(r)
            }
            None => None,
        };
        let fox = match &out.foxglove {
            Some((addr, sc)) => {
                let view = FoxgloveView::start(*addr, sc)?;
                shared::say!(
                    "monitor: Foxglove live view on ws://{}:{} (Foxglove app → Open connection)",
                    addr.ip(),
                    view.port()
                );
                Some(view)
            }
            None => None,
        };
        let now = now_ns();
        let hlog = match &out.hlog {
            Some(p) => Some(HlogWriter::create(p, now, comment)?),
            None => None,
        };
        if let Some(p) = &out.ready_file {
            std::fs::write(p, b"ready\n").map_err(|source| HiloError::File {
                path: p.clone(),
                action: "cannot write the ready file",
                source,
            })?;
        }
        let recording = out.record.is_some() || out.hlog.is_some();
        Ok(Live {
            period: POLL_MIN * 4,
            poll_max: if recording {
                POLL_MAX_RECORDING
            } else {
                POLL_MAX
            },
            ports,
            model: Model::default(),
            rec,
            fox,
            hlog,
            interval_start: now,
            gaps: 0,
            gap_samples: 0,
            _sess: sess,
        })
    }

    /// How long to sleep before the next poll (adapted by `poll` to the loop's rate).
    pub fn poll_period(&self) -> Duration {
        self.period
    }

    /// Poll as seldom as the queue allows: each wake-up of a monitor takes a CPU from
    /// the loop for a moment on a 2-core machine, and 16 monitors waking every 2 ms
    /// were measurable in the loop's p99. Aim at draining the queue a quarter full:
    /// sooner when a poll found it more than half full, later below an eighth.
    fn adapt_period(&mut self, drained: usize) {
        let capacity = match self.ports.feed {
            LoopPorts::Tap(_) => MONITOR_FEED_BUFFER,
            LoopPorts::Direct { .. } => MONITOR_BUFFER,
        };
        self.period = next_period(self.period, drained, capacity, self.poll_max);
    }

    pub fn recording(&self) -> bool {
        self.rec.is_some()
    }

    fn gap(
        &mut self,
        stream: &str,
        run_id: u64,
        next_seq: u64,
        missing: u64,
        drained: u64,
        now: u64,
    ) -> Result<()> {
        self.gaps += 1;
        self.gap_samples += missing;
        let g = GapRec {
            stream: stream.into(),
            run_id,
            after_seq: next_seq.saturating_sub(missing + 1),
            next_seq,
            missing,
            drained,
            t_ns: now,
        };
        if let Some(f) = &mut self.fox {
            f.gap(&g);
        }
        if let Some(r) = &mut self.rec {
            r.gap(&g)?;
        }
        Ok(())
    }

    /// Drain every queue once. Returns the number of messages taken.
    pub fn poll(&mut self) -> Result<usize> {
        let now = now_ns();
        let mut taken = 0usize;
        while let Ok(Some(s)) = self.ports.info.receive() {
            let p = *s;
            drop(s);
            self.model.on_info(&p);
            if let Some(f) = &mut self.fox {
                f.plant_info(&p, now);
            }
            if let Some(r) = &mut self.rec {
                r.plant_info(&p, now)?;
            }
            taken += 1;
        }
        // Order matters for stamping: a cycle's torque is published before its telemetry.
        let mut holes = Holes::default();
        // Entries taken from the fullest queue: batches (tap) or messages (direct).
        let mut queued = 0usize;
        match &self.ports.feed {
            LoopPorts::Tap(feed) => {
                while let Ok(Some(b)) = feed.receive() {
                    queued += 1;
                    for m in b.states() {
                        Self::take_state(
                            &mut self.model,
                            &mut self.rec,
                            &mut self.fox,
                            &mut holes,
                            m,
                            now,
                        )?;
                    }
                    for m in b.torques() {
                        Self::take_torque(
                            &mut self.model,
                            &mut self.rec,
                            &mut self.fox,
                            &mut holes,
                            m,
                            now,
                        )?;
                    }
                    for m in b.telemetry() {
                        Self::take_telemetry(
                            &mut self.model,
                            &mut self.rec,
                            &mut self.fox,
                            &mut holes,
                            m,
                            now,
                        )?;
                    }
                }
            }
            LoopPorts::Direct {
                state,
                torque,
                telemetry,
            } => {
                while let Ok(Some(s)) = state.receive() {
                    Self::take_state(
                        &mut self.model,
                        &mut self.rec,
                        &mut self.fox,
                        &mut holes,
                        &s,
                        now,
                    )?;
                }
                while let Ok(Some(s)) = torque.receive() {
                    Self::take_torque(
                        &mut self.model,
                        &mut self.rec,
                        &mut self.fox,
                        &mut holes,
                        &s,
                        now,
                    )?;
                }
                let mut s = TelemetryMsg::zeroed();
                // Samples that do not hold together are skipped.
                let mut refused = session::Refused::default();
                while let Ok(true) = session::next_telemetry(telemetry, &mut s, &mut refused) {
                    Self::take_telemetry(
                        &mut self.model,
                        &mut self.rec,
                        &mut self.fox,
                        &mut holes,
                        &s,
                        now,
                    )?;
                }
                queued = *holes.drained.iter().max().unwrap_or(&0) as usize;
            }
        }
        self.adapt_period(queued);
        let [ds, dt, dm] = holes.drained;
        for (run, seq, missing) in std::mem::take(&mut holes.state) {
            self.gap("state", run, seq, missing, ds, now)?;
        }
        for (run, seq, missing) in std::mem::take(&mut holes.torque) {
            self.gap("torque", run, seq, missing, dt, now)?;
        }
        for (run, seq, missing) in std::mem::take(&mut holes.telemetry) {
            self.gap("telemetry", run, seq, missing, dm, now)?;
        }
        taken += (ds + dt + dm) as usize;
        while let Ok(Some(s)) = self.ports.stats.receive() {
            let m = *s;
            drop(s);
            self.model.on_stats(&m);
            if let Some(f) = &mut self.fox {
                f.stats(&m);
            }
            if let Some(r) = &mut self.rec {
                r.stats(&m)?;
            }
            taken += 1;
        }
        if now.saturating_sub(self.interval_start) >= INTERVAL_NS {
            self.close_interval(now)?;
        }
        Ok(taken)
    }

    fn take_state(
        model: &mut Model,
        rec: &mut Option<Recorder>,
        fox: &mut Option<FoxgloveView>,
        holes: &mut Holes,
        m: &StateMsg,
        now: u64,
    ) -> Result<()> {
        holes.drained[0] += 1;
        let missing = model.on_state(m, now);
        if let Some(f) = fox {
            f.state(m);
        }
        if missing > 0 {
            holes.state.push((m.run_id, m.seq, missing));
        }
        if let Some(r) = rec {
            r.state(m)?;
        }
        Ok(())
    }

    fn take_torque(
        model: &mut Model,
        rec: &mut Option<Recorder>,
        fox: &mut Option<FoxgloveView>,
        holes: &mut Holes,
        m: &TorqueMsg,
        now: u64,
    ) -> Result<()> {
        holes.drained[1] += 1;
        let missing = model.on_torque(m, now);
        if let Some(f) = fox {
            f.torque(m);
        }
        if missing > 0 {
            holes.torque.push((m.run_id, m.seq, missing));
        }
        if let Some(r) = rec {
            r.torque(m)?;
        }
        Ok(())
    }

    fn take_telemetry(
        model: &mut Model,
        rec: &mut Option<Recorder>,
        fox: &mut Option<FoxgloveView>,
        holes: &mut Holes,
        m: &TelemetryMsg,
        now: u64,
    ) -> Result<()> {
        holes.drained[2] += 1;
        let missing = model.on_telemetry(m, now);
        if let Some(f) = fox {
            f.telemetry(m, now);
        }
        if missing > 0 {
            holes.telemetry.push((0, m.seq, missing));
        }
        if let Some(r) = rec {
            r.telemetry(m, now)?;
        }
        Ok(())
    }

    fn close_interval(&mut self, now: u64) -> Result<()> {
        if let Some(f) = &mut self.fox {
            f.latency(LatencyRec {
                t_start_ns: self.interval_start,
                t_ns: now,
                round_trip: self.model.round_trip.cur.summary(),
                compute: self.model.compute.cur.summary(),
            });
        }
        if let Some(h) = &mut self.hlog {
            h.interval(
                self.interval_start,
                now,
                &[
                    (TAG_ROUND_TRIP, self.model.round_trip.cur.inner()),
                    (TAG_COMPUTE, self.model.compute.cur.inner()),
                ],
            )?;
        }
        self.model.round_trip.rotate();
        self.model.compute.rotate();
        self.interval_start = now;
        Ok(())
    }

    /// Take what is still queued, close the last interval and the recording.
    pub fn finish(mut self) -> Result<MonitorReport> {
        self.poll()?;
        // After the final state, the last cycle's torque and telemetry may still be on
        // their way: wait for them briefly (a dead controller costs this grace only).
        let until = now_ns() + 300_000_000;
        while self.model.finished && now_ns() < until {
            let final_seq = self.model.state.map_or(0, |s| s.seq);
            let caught_up =
                |g: &crate::seq_gap::SeqGap| g.last().is_some_and(|l| l + 1 >= final_seq);
            if caught_up(&self.model.telemetry) && caught_up(&self.model.torques) {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
            self.poll()?;
        }
        let now = now_ns();
        self.close_interval(now)?;
        let report = MonitorReport {
            states_received: self.model.states.received,
            torques_received: self.model.torques.received,
            telemetry_received: self.model.telemetry.received,
            // Telemetry seq gaps may be states the controller skipped; state gaps are ours.
            lost_samples: self.model.states.lost,
            cpu_pct: 0.0,
        };
        if let Some(r) = self.rec.take() {
            r.finish(&[
                ("lost_states", self.model.states.lost.to_string()),
                ("lost_torques", self.model.torques.lost.to_string()),
                ("lost_telemetry", self.model.telemetry.lost.to_string()),
            ])?;
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_poll_period_follows_the_queue_fill() {
        let ms = Duration::from_millis;
        // A nearly empty queue: wait longer, up to the bound.
        assert_eq!(next_period(ms(2), 3, 128, POLL_MAX), ms(4));
        assert_eq!(next_period(ms(8), 0, 128, POLL_MAX), POLL_MAX);
        assert_eq!(
            next_period(ms(4), 0, 128, POLL_MAX_RECORDING),
            POLL_MAX_RECORDING
        );
        // More than half full: poll twice as often, down to the bound.
        assert_eq!(next_period(ms(4), 65, 128, POLL_MAX), ms(2));
        assert_eq!(next_period(POLL_MIN, 128, 128, POLL_MAX), POLL_MIN);
        // In between: keep the period.
        assert_eq!(next_period(ms(4), 32, 128, POLL_MAX), ms(4));
        // A steady stream settles where a poll takes an eighth to a half of the queue:
        // 300 k cycles/s in batches of 64 = 4.7 k batches/s.
        let mut p = ms(1);
        for _ in 0..20 {
            let drained = (4_700.0 * p.as_secs_f64()) as usize;
            p = next_period(p, drained, 128, POLL_MAX);
        }
        let drained = (4_700.0 * p.as_secs_f64()) as usize;
        assert!((16..=64).contains(&drained), "{p:?} drains {drained}");
    }
}
