//! What the monitor knows about the loop: the latest messages, liveness, losses,
//! the convergence histories for the charts, and its own latency histograms (last
//! second and cumulative since start or the last reset). The terminal view and the
//! status lines both render from this; it has no I/O, so tests build it by hand.

use hilo_wire::messages::{flags, role, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg};
use shared::histogram::LatencyHistogram;

use crate::seq_gap::SeqGap;

/// A time series for a chart, bounded: when full, every other point is dropped and
/// only every 2nd, 4th, … new sample is kept, so memory stays fixed however long a run is.
#[derive(Clone, Debug)]
pub struct Series {
    pub points: Vec<(f64, f64)>,
    cap: usize,
    stride: usize,
    seen: usize,
}

impl Series {
    pub fn new(cap: usize) -> Series {
        Series {
            points: Vec::with_capacity(cap),
            cap: cap.max(4),
            stride: 1,
            seen: 0,
        }
    }
    pub fn push(&mut self, x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        self.seen += 1;
        if !(self.seen - 1).is_multiple_of(self.stride) {
            return;
        }
        if self.points.len() == self.cap {
            let kept: Vec<_> = self.points.iter().copied().step_by(2).collect();
            self.points = kept;
            self.stride *= 2;
        }
        self.points.push((x, y));
    }
    pub fn clear(&mut self) {
        self.points.clear();
        self.stride = 1;
        self.seen = 0;
    }
    pub fn last(&self) -> Option<(f64, f64)> {
        self.points.last().copied()
    }
    /// (min, max) of y, or None when empty.
    pub fn y_range(&self) -> Option<(f64, f64)> {
        self.points.iter().fold(None, |acc, &(_, y)| match acc {
            None => Some((y, y)),
            Some((lo, hi)) => Some((lo.min(y), hi.max(y))),
        })
    }
}

/// Latency histograms: the current interval, the last complete one, and cumulative.
#[derive(Clone, Debug, Default)]
pub struct Latency {
    pub cur: LatencyHistogram,
    pub last: LatencyHistogram,
    pub cum: LatencyHistogram,
}

impl Latency {
    pub fn record(&mut self, ns: u64) {
        self.cur.record(ns);
        self.cum.record(ns);
    }
    /// Close the current interval.
    pub fn rotate(&mut self) {
        std::mem::swap(&mut self.last, &mut self.cur);
        self.cur.reset();
    }
    pub fn reset(&mut self) {
        self.cur.reset();
        self.last.reset();
        self.cum.reset();
    }
}

/// Liveness of a role from the age of its last message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Liveness {
    NotSeen,
    Alive(u64),
    Stale(u64),
    Finished,
}

/// A role counts as alive if it spoke within this long.
pub const ALIVE_NS: u64 = 500_000_000;

impl Liveness {
    pub fn of(last_rx: u64, now: u64, finished: bool) -> Liveness {
        if finished {
            Liveness::Finished
        } else if last_rx == 0 {
            Liveness::NotSeen
        } else {
            let age = now.saturating_sub(last_rx);
            if age <= ALIVE_NS {
                Liveness::Alive(age)
            } else {
                Liveness::Stale(age)
            }
        }
    }
}

const SERIES_CAP: usize = 2048;

#[derive(Clone, Debug)]
pub struct Model {
    pub info: Option<PlantInfoMsg>,
    pub state: Option<StateMsg>,
    pub tel: Option<TelemetryMsg>,
    pub plant_stats: Option<StatsMsg>,
    pub ctrl_stats: Option<StatsMsg>,
    /// Monitor clock of the last state / torque / telemetry received (0: never).
    pub last_state_rx: u64,
    pub last_torque_rx: u64,
    pub last_tel_rx: u64,
    pub states: SeqGap,
    pub torques: SeqGap,
    pub telemetry: SeqGap,
    /// The plant sent its final state.
    pub finished: bool,
    /// ‖Θ̂ − Θ‖/‖Θ‖, ‖Θ̂̇‖, ‖q_d − q‖, ‖x_d − x‖ over simulated time.
    pub rel_err: Series,
    pub theta_dot: Series,
    pub joint_err: Series,
    pub task_err: Series,
    pub round_trip: Latency,
    pub compute: Latency,
    /// Counter values at the last reset (`r`).
    pub base_lost: u64,
    pub base_misses: u64,
    pub base_fallback: u64,
    pub paused: bool,
    pub help: bool,
}

impl Default for Model {
    fn default() -> Self {
        Model {
            info: None,
            state: None,
            tel: None,
            plant_stats: None,
            ctrl_stats: None,
            last_state_rx: 0,
            last_torque_rx: 0,
            last_tel_rx: 0,
            states: SeqGap::default(),
            torques: SeqGap::default(),
            telemetry: SeqGap::default(),
            finished: false,
            rel_err: Series::new(SERIES_CAP),
            theta_dot: Series::new(SERIES_CAP),
            joint_err: Series::new(SERIES_CAP),
            task_err: Series::new(SERIES_CAP),
            round_trip: Latency::default(),
            compute: Latency::default(),
            base_lost: 0,
            base_misses: 0,
            base_fallback: 0,
            paused: false,
            help: false,
        }
    }
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// ‖Θ̂ − Θ‖/‖Θ‖ over the entries both have (`None`: no estimate, or Θ = 0).
pub fn relative_error(theta_hat: &[f64], theta: &[f64]) -> Option<f64> {
    let m = theta.len().min(theta_hat.len());
    let truth = norm(&theta[..m]);
    if m == 0 || truth <= 0.0 {
        return None;
    }
    let diff: Vec<f64> = (0..m).map(|i| theta_hat[i] - theta[i]).collect();
    Some(norm(&diff) / truth)
}

impl Model {
    pub fn on_info(&mut self, p: &PlantInfoMsg) {
        self.info = Some(*p);
    }

    /// Returns the number of states missing just before this one.
    pub fn on_state(&mut self, s: &StateMsg, now: u64) -> u64 {
        let new = self.states.is_new(s.run_id, s.seq);
        let missing = self.states.observe(s.run_id, s.seq);
        self.last_state_rx = now;
        if new && s.prev_round_trip_ns > 0 {
            self.round_trip.record(s.prev_round_trip_ns);
        }
        if s.flags & flags::FINAL != 0 {
            self.finished = true;
        } else if self.finished && new {
            // A new plant run after the final state of an earlier one.
            self.finished = false;
        }
        self.state = Some(*s);
        missing
    }

    /// Returns the number of torques missing just before this one.
    pub fn on_torque(&mut self, t: &TorqueMsg, now: u64) -> u64 {
        let new = self.torques.is_new(t.run_id, t.seq);
        let missing = self.torques.observe(t.run_id, t.seq);
        self.last_torque_rx = now;
        if new {
            self.compute
                .record(t.t_compute_end_ns.saturating_sub(t.t_compute_start_ns));
        }
        missing
    }

    /// Returns the number of telemetry samples missing just before this one.
    pub fn on_telemetry(&mut self, t: &TelemetryMsg, now: u64) -> u64 {
        let missing = self.telemetry.observe(0, t.seq);
        self.last_tel_rx = now;
        let n = t.theta_hat().len();
        if let Some(e) = self
            .info
            .as_ref()
            .and_then(|info| relative_error(t.theta_hat(), info.theta()))
        {
            self.rel_err.push(t.t_sim, e);
        }
        if n > 0 {
            self.theta_dot.push(t.t_sim, t.theta_hat_dot_norm);
        }
        // NaN: the law has no joint reference; an absent point, not a 0.
        let je = norm(t.joint_err());
        if !je.is_nan() {
            self.joint_err.push(t.t_sim, je);
        }
        let td = (t.task_dim as usize).min(3);
        if td > 0 {
            self.task_err.push(t.t_sim, norm(&t.task_err[..td]));
        }
        self.tel = Some(*t);
        missing
    }

    pub fn on_stats(&mut self, s: &StatsMsg) {
        match s.role {
            role::PLANT => self.plant_stats = Some(*s),
            role::CONTROLLER => self.ctrl_stats = Some(*s),
            _ => {}
        }
    }

    /// Samples lost since the last reset.
    pub fn lost(&self) -> u64 {
        self.states.lost.saturating_sub(self.base_lost)
    }
    pub fn misses(&self) -> u64 {
        self.plant_stats
            .map_or(0, |p| p.deadline_misses)
            .saturating_sub(self.base_misses)
    }
    pub fn fallback_cycles(&self) -> u64 {
        self.plant_stats
            .map_or(0, |p| p.fallback_cycles)
            .saturating_sub(self.base_fallback)
    }

    /// `r`: start the statistics and charts afresh (counters keep counting underneath).
    pub fn reset(&mut self) {
        self.round_trip.reset();
        self.compute.reset();
        self.rel_err.clear();
        self.theta_dot.clear();
        self.joint_err.clear();
        self.task_err.clear();
        self.base_lost = self.states.lost;
        self.base_misses = self.plant_stats.map_or(0, |p| p.deadline_misses);
        self.base_fallback = self.plant_stats.map_or(0, |p| p.fallback_cycles);
    }

    pub fn plant_liveness(&self, now: u64) -> Liveness {
        Liveness::of(self.last_state_rx, now, self.finished)
    }
    pub fn controller_liveness(&self, now: u64) -> Liveness {
        Liveness::of(
            self.last_torque_rx.max(self.last_tel_rx),
            now,
            self.finished,
        )
    }

    /// Fallback state from the last state's flags.
    pub fn fallback_state(&self) -> &'static str {
        match self.state {
            Some(s) if s.flags & flags::SAFE_MODE != 0 => "SAFE MODE",
            Some(s) if s.flags & flags::FALLBACK != 0 => "FALLBACK",
            Some(_) => "normal",
            None => "-",
        }
    }

    /// (cycles done, planned) of the plant run (planned 0 = open-ended).
    pub fn progress(&self) -> (u64, u64) {
        let planned = self.info.map_or(0, |i| i.planned_cycles);
        let done = self.state.map_or(0, |s| s.seq);
        (done, planned)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_stays_bounded_and_keeps_the_span() {
        let mut s = Series::new(100);
        for i in 0..10_000 {
            s.push(i as f64, (i * 2) as f64);
        }
        assert!(s.points.len() <= 100, "{}", s.points.len());
        assert!(s.points.len() >= 50);
        assert_eq!(s.points[0], (0.0, 0.0));
        assert!(s.last().unwrap().0 > 9_000.0);
        s.push(f64::NAN, 1.0); // ignored
        assert!(s.last().unwrap().0.is_finite());
    }

    #[test]
    fn round_trip_comes_from_new_states_only_and_reset_rebases() {
        let mut m = Model::default();
        let mut s = StateMsg::zeroed();
        s.run_id = 7;
        s.seq = 1;
        s.prev_round_trip_ns = 5_000;
        assert_eq!(m.on_state(&s, 10), 0);
        m.on_state(&s, 11); // a re-sent state: not a second sample
        s.seq = 4; // 2 and 3 lost
        assert_eq!(m.on_state(&s, 12), 2);
        assert_eq!(m.round_trip.cum.count(), 2);
        assert_eq!(m.lost(), 2);
        m.reset();
        assert_eq!(m.lost(), 0);
        assert_eq!(m.round_trip.cum.count(), 0);
        assert_eq!(
            m.plant_liveness(12 + ALIVE_NS + 1),
            Liveness::Stale(ALIVE_NS + 1)
        );
        assert_eq!(m.controller_liveness(12), Liveness::NotSeen);
    }
}
