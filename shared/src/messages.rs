//! The payloads that cross process boundaries (DESIGN.md §4).
//!
//! All are `#[repr(C)]`, fixed size, `ZeroCopySend`, with a pinned, versioned type
//! name. iceoryx2 compares only type name, size and alignment, so **bump the `/vN`
//! suffix whenever a layout changes** — otherwise an old binary would silently
//! misread the fields.

use iceoryx2::prelude::ZeroCopySend;

use crate::histogram::Summary;

/// Capacity for Θ̂ and Θ on the wire (planar4 has 14 entries; room to grow).
pub const MAX_PARAMS: usize = 16;

/// State flags (`StateMsg::flags`).
pub mod flags {
    /// The applied torque this cycle was not the controller's (fallback policy active).
    pub const FALLBACK: u32 = 1 << 0;
    /// The plant is applying its safe torque (fallback held too long).
    pub const SAFE_MODE: u32 = 1 << 1;
    /// The plant runs in lockstep (no pacing).
    pub const LOCKSTEP: u32 = 1 << 2;
    /// Last state of the run: the plant is stopping; peers may exit.
    pub const FINAL: u32 = 1 << 3;
}

/// Plant → controller, monitor: the measured state at tick `seq`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::State/v2")]
#[repr(C)]
pub struct StateMsg {
    pub seq: u64,
    /// Identifies one plant run (its start time); a restarted plant gets a new one.
    pub run_id: u64,
    /// Simulated time of this state, s.
    pub t_sim: f64,
    /// Scheduled tick time t_k (CLOCK_MONOTONIC ns; 0 in lockstep).
    pub t_tick_ns: u64,
    /// When the plant published this sample (CLOCK_MONOTONIC ns).
    pub t_pub_ns: u64,
    pub q: [f64; 4],
    pub qd: [f64; 4],
    /// Torque the plant integrated over the previous interval (what reached the robot).
    pub tau_applied: [f64; 4],
    /// External end-effector force as a force sensor measures it (x, y, z; N).
    pub f_ext: [f64; 3],
    pub flags: u32,
    pub _reserved: u32,
    /// Round trip (`a − p`, ns) of the previous cycle `seq − 1` as the plant measured it;
    /// 0 when there is none (first cycle, or no valid answer). v2: lets a monitor log
    /// the loop's round trip cycle by cycle (HdrHistogram interval logs) without raw
    /// access to the plant.
    pub prev_round_trip_ns: u64,
}

/// Controller → plant, monitor: the torque answering state `seq`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::Torque/v1")]
#[repr(C)]
pub struct TorqueMsg {
    /// Echo of the state seq this torque answers.
    pub seq: u64,
    /// Echo of the state's run id.
    pub run_id: u64,
    /// Echo of the state's `t_pub_ns` (p_k).
    pub t_state_pub_ns: u64,
    /// When the controller received the state (r_k).
    pub t_recv_ns: u64,
    /// Torque computation start and end (c0_k, c1_k).
    pub t_compute_start_ns: u64,
    pub t_compute_end_ns: u64,
    pub tau: [f64; 4],
    /// Identifies one controller process run (its start time).
    pub controller_id: u64,
}

/// Controller → monitor: estimates and errors of one cycle.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::Telemetry/v1")]
#[repr(C)]
pub struct TelemetryMsg {
    pub seq: u64,
    pub t_sim: f64,
    pub theta_hat: [f64; MAX_PARAMS],
    pub n_theta: u32,
    /// Task-space dimension of `x`, `x_des`, `task_err` (2 planar, 3 Quanser).
    pub task_dim: u32,
    /// ‖dΘ̂/dt‖ (0 for non-adaptive controllers).
    pub theta_hat_dot_norm: f64,
    /// NaN in `q_des` and `joint_err` means "absent": the law has no joint reference
    /// (task-space laws). Readers show "–"/null, never 0.
    pub q_des: [f64; 4],
    pub joint_err: [f64; 4],
    pub x: [f64; 3],
    pub x_des: [f64; 3],
    pub task_err: [f64; 3],
    /// √det(J Jᵀ).
    pub manipulability: f64,
    pub compute_ns: u64,
}

/// Cycles per [`MonitorBatch`]: at 300 k cycles/s (lockstep, spinning) that is ~5 k
/// batches/s, so fanning out to 16 monitors costs the plant's tap thread a few % of a
/// core instead of costing the loop ~70 ns per monitor per message.
pub const MONITOR_BATCH: usize = 64;

/// Plant (tap thread) → monitors: the loop's messages in the order the plant took them,
/// copied off the hot path (`hilo/<session>/monitor`, see plant/src/tap.rs). The state
/// of a cycle is in the batch once the cycle is over (the one the controller answered,
/// not its re-sends); torques are those the plant received, minus identical re-answers
/// to a re-sent state; telemetry is every sample the controller published.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::MonitorBatch/v1")]
#[repr(C)]
pub struct MonitorBatch {
    pub n_state: u32,
    pub n_torque: u32,
    pub n_telemetry: u32,
    pub _reserved: u32,
    pub state: [StateMsg; MONITOR_BATCH],
    pub torque: [TorqueMsg; MONITOR_BATCH],
    pub telemetry: [TelemetryMsg; MONITOR_BATCH],
}

impl MonitorBatch {
    pub fn empty() -> Self {
        MonitorBatch {
            n_state: 0,
            n_torque: 0,
            n_telemetry: 0,
            _reserved: 0,
            state: [StateMsg::zeroed(); MONITOR_BATCH],
            torque: [TorqueMsg::zeroed(); MONITOR_BATCH],
            telemetry: [TelemetryMsg::zeroed(); MONITOR_BATCH],
        }
    }
    pub fn is_empty(&self) -> bool {
        self.n_state == 0 && self.n_torque == 0 && self.n_telemetry == 0
    }
    pub fn states(&self) -> &[StateMsg] {
        &self.state[..(self.n_state as usize).min(MONITOR_BATCH)]
    }
    pub fn torques(&self) -> &[TorqueMsg] {
        &self.torque[..(self.n_torque as usize).min(MONITOR_BATCH)]
    }
    pub fn telemetry(&self) -> &[TelemetryMsg] {
        &self.telemetry[..(self.n_telemetry as usize).min(MONITOR_BATCH)]
    }
}

/// Plant → everyone, latched (history 1): what is being simulated.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::PlantInfo/v1")]
#[repr(C)]
pub struct PlantInfoMsg {
    pub run_id: u64,
    pub start_ns: u64,
    pub robot: [u8; 16],
    pub scenario: [u8; 64],
    pub theta: [f64; MAX_PARAMS],
    pub n_theta: u32,
    pub task_dim: u32,
    pub rate_hz: f64,
    /// Integration step per cycle (1/rate), s.
    pub dt: f64,
    pub substeps: u32,
    pub lockstep: u32,
    /// Planned number of cycles (0 = until stopped).
    pub planned_cycles: u64,
}

/// Which process a `StatsMsg` comes from.
pub mod role {
    pub const PLANT: u32 = 1;
    pub const CONTROLLER: u32 = 2;
}

/// A `Summary` as it travels (same fields, `repr(C)`).
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("hilo::SummaryWire/v1")]
#[repr(C)]
pub struct SummaryWire {
    pub p50: u64,
    pub p90: u64,
    pub p99: u64,
    pub p999: u64,
    pub p9999: u64,
    pub max: u64,
    pub count: u64,
}

impl From<Summary> for SummaryWire {
    fn from(s: Summary) -> Self {
        SummaryWire {
            p50: s.p50,
            p90: s.p90,
            p99: s.p99,
            p999: s.p999,
            p9999: s.p9999,
            max: s.max,
            count: s.count,
        }
    }
}
impl From<SummaryWire> for Summary {
    fn from(s: SummaryWire) -> Self {
        Summary {
            p50: s.p50,
            p90: s.p90,
            p99: s.p99,
            p999: s.p999,
            p9999: s.p9999,
            max: s.max,
            count: s.count,
        }
    }
}

/// Index of each histogram in `StatsMsg::hist`.
pub mod stat {
    pub const ROUND_TRIP: usize = 0;
    pub const TRANSPORT_OUT: usize = 1;
    pub const TRANSPORT_BACK: usize = 2;
    pub const WAKE_LATENCY: usize = 3;
    pub const PERIOD_JITTER: usize = 4;
    pub const COMPUTE: usize = 5;
    pub const COUNT: usize = 6;
}

/// Plant, controller → monitor, about once a second: cumulative histogram summaries
/// and counters (the authoritative numbers live in the process that measures them).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::Stats/v1")]
#[repr(C)]
pub struct StatsMsg {
    pub role: u32,
    pub _reserved: u32,
    pub t_ns: u64,
    pub cycles: u64,
    pub deadline_misses: u64,
    pub fallback_cycles: u64,
    pub rejected_torques: u64,
    /// Cumulative summaries, indexed by [`stat`].
    pub hist: [SummaryWire; stat::COUNT],
}

/// Copy a str into a fixed, NUL-padded byte field (truncating at a char boundary).
pub fn put_str(dst: &mut [u8], s: &str) {
    dst.fill(0);
    let mut n = s.len().min(dst.len());
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    dst[..n].copy_from_slice(&s.as_bytes()[..n]);
}

/// Read a NUL-padded byte field back as a str (lossy on invalid UTF-8).
pub fn get_str(src: &[u8]) -> String {
    let end = src.iter().position(|&b| b == 0).unwrap_or(src.len());
    String::from_utf8_lossy(&src[..end]).into_owned()
}

impl StateMsg {
    pub fn zeroed() -> Self {
        StateMsg {
            seq: 0,
            run_id: 0,
            t_sim: 0.0,
            t_tick_ns: 0,
            t_pub_ns: 0,
            q: [0.0; 4],
            qd: [0.0; 4],
            tau_applied: [0.0; 4],
            f_ext: [0.0; 3],
            flags: 0,
            _reserved: 0,
            prev_round_trip_ns: 0,
        }
    }
}

impl TorqueMsg {
    pub fn zeroed() -> Self {
        TorqueMsg {
            seq: 0,
            run_id: 0,
            t_state_pub_ns: 0,
            t_recv_ns: 0,
            t_compute_start_ns: 0,
            t_compute_end_ns: 0,
            tau: [0.0; 4],
            controller_id: 0,
        }
    }
    /// True if every torque entry is a finite number (NaN/Inf never reach the integrator).
    pub fn is_finite(&self) -> bool {
        self.tau.iter().all(|t| t.is_finite())
    }
}

impl TelemetryMsg {
    pub fn zeroed() -> Self {
        TelemetryMsg {
            seq: 0,
            t_sim: 0.0,
            theta_hat: [0.0; MAX_PARAMS],
            n_theta: 0,
            task_dim: 0,
            theta_hat_dot_norm: 0.0,
            q_des: [0.0; 4],
            joint_err: [0.0; 4],
            x: [0.0; 3],
            x_des: [0.0; 3],
            task_err: [0.0; 3],
            manipulability: 0.0,
            compute_ns: 0,
        }
    }
}

impl PlantInfoMsg {
    pub fn zeroed() -> Self {
        PlantInfoMsg {
            run_id: 0,
            start_ns: 0,
            robot: [0; 16],
            scenario: [0; 64],
            theta: [0.0; MAX_PARAMS],
            n_theta: 0,
            task_dim: 0,
            rate_hz: 0.0,
            dt: 0.0,
            substeps: 0,
            lockstep: 0,
            planned_cycles: 0,
        }
    }
}

impl StatsMsg {
    pub fn zeroed(role: u32) -> Self {
        StatsMsg {
            role,
            _reserved: 0,
            t_ns: 0,
            cycles: 0,
            deadline_misses: 0,
            fallback_cycles: 0,
            rejected_torques: 0,
            hist: [SummaryWire::default(); stat::COUNT],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::prelude::ZeroCopySend;

    #[test]
    fn type_names_are_pinned_and_versioned() {
        // SAFETY: type_name only returns a static string.
        unsafe {
            assert_eq!(StateMsg::type_name(), "hilo::State/v2");
            assert_eq!(TorqueMsg::type_name(), "hilo::Torque/v1");
            assert_eq!(TelemetryMsg::type_name(), "hilo::Telemetry/v1");
            assert_eq!(PlantInfoMsg::type_name(), "hilo::PlantInfo/v1");
            assert_eq!(StatsMsg::type_name(), "hilo::Stats/v1");
            assert_eq!(MonitorBatch::type_name(), "hilo::MonitorBatch/v1");
        }
    }

    #[test]
    fn layouts_are_what_the_version_promises() {
        // If one of these fails you changed a layout: bump the type name's /vN.
        assert_eq!(std::mem::size_of::<StateMsg>(), 176);
        assert_eq!(std::mem::size_of::<TorqueMsg>(), 88);
        assert_eq!(std::mem::size_of::<PlantInfoMsg>(), 264);
        assert_eq!(std::mem::size_of::<StatsMsg>(), 48 + 6 * 56);
        assert_eq!(std::mem::size_of::<TelemetryMsg>(), 312);
        assert_eq!(
            std::mem::size_of::<MonitorBatch>(),
            16 + MONITOR_BATCH * (176 + 88 + 312)
        );
        assert_eq!(MONITOR_BATCH, 64, "MonitorBatch/v1 holds 64 cycles");
    }

    #[test]
    fn fixed_strings_round_trip_and_truncate() {
        let mut b = [0u8; 8];
        put_str(&mut b, "planar4");
        assert_eq!(get_str(&b), "planar4");
        put_str(&mut b, "much-too-long-name");
        assert_eq!(get_str(&b), "much-too");
        put_str(&mut b, "ééééé"); // 10 bytes: cut on a char boundary
        assert_eq!(get_str(&b), "éééé");
    }

    #[test]
    fn non_finite_torque_is_detected() {
        let mut t = TorqueMsg {
            seq: 0,
            run_id: 0,
            t_state_pub_ns: 0,
            t_recv_ns: 0,
            t_compute_start_ns: 0,
            t_compute_end_ns: 0,
            tau: [0.0; 4],
            controller_id: 0,
        };
        assert!(t.is_finite());
        t.tau[2] = f64::NAN;
        assert!(!t.is_finite());
        t.tau[2] = f64::NEG_INFINITY;
        assert!(!t.is_finite());
    }
}
