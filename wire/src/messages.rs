//! The payloads that cross process boundaries.
//!
//! All are `#[repr(C)]`, fixed size, `ZeroCopySend`, with a pinned, versioned type
//! name. iceoryx2 compares only type name, size and alignment, so **bump the `/vN`
//! suffix whenever a layout changes** — otherwise an old binary would silently
//! misread the fields.
//!
//! Joint vectors are fixed arrays of [`MAX_JOINTS`] with the valid count in
//! `n_joints`; read them through the accessors (`q()`, `tau()`, …), which return
//! slices of length n, and write them with the setters (`set_q(..)`, …). Why fixed
//! arrays and not iceoryx2 slices: see the crate documentation.

use iceoryx2::prelude::ZeroCopySend;

use crate::params::MAX_TUNABLES;

/// Most joints a message carries.
pub const MAX_JOINTS: usize = 16;
/// Capacity for Θ̂ and Θ on the wire: 10 inertial parameters per link.
pub const MAX_PARAMS: usize = 10 * MAX_JOINTS;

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

/// Why a message does not hold together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MsgError {
    #[error("n_joints = {n}: at most {max} joints fit a message", max = MAX_JOINTS)]
    TooManyJoints { n: u32 },
    #[error("n_theta = {n}: at most {max} parameters fit a message", max = MAX_PARAMS)]
    TooManyParams { n: u32 },
    #[error("n_params = {n}: at most {max} tunable parameters fit a message", max = MAX_TUNABLES)]
    TooManyTunables { n: u32 },
    #[error("the telemetry slice has {got} values, its header's counts say {expected}")]
    TelemetryLength { expected: usize, got: usize },
    #[error("`{field}[{index}]` is not a finite number")]
    NonFinite { field: &'static str, index: usize },
}

/// The valid prefix of a joint array (n clamped, so a corrupt n never panics).
#[inline]
fn head(a: &[f64], n: u32) -> &[f64] {
    &a[..(n as usize).min(a.len())]
}

/// Copy `src` into the front of `dst` (truncating at its capacity).
#[inline]
fn put(dst: &mut [f64], src: &[f64]) {
    let n = src.len().min(dst.len());
    dst[..n].copy_from_slice(&src[..n]);
}

fn check_finite(field: &'static str, v: &[f64]) -> Result<(), MsgError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(MsgError::NonFinite { field, index }),
        None => Ok(()),
    }
}

fn check_n(n: u32) -> Result<(), MsgError> {
    if n as usize > MAX_JOINTS {
        Err(MsgError::TooManyJoints { n })
    } else {
        Ok(())
    }
}

/// Plant → controller, monitor: the measured state at tick `seq`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::State/v3")]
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
    /// Round trip (`a − p`, ns) of the previous cycle `seq − 1` as the plant measured it;
    /// 0 when there is none (first cycle, or no valid answer): lets a monitor log the
    /// loop's round trip cycle by cycle without raw access to the plant.
    pub prev_round_trip_ns: u64,
    /// Valid entries of `q`, `qd`, `tau_applied`.
    pub n_joints: u32,
    pub flags: u32,
    /// External end-effector force as a force sensor measures it (x, y, z; N).
    pub f_ext: [f64; 3],
    pub q: [f64; MAX_JOINTS],
    pub qd: [f64; MAX_JOINTS],
    /// Torque the plant integrated over the previous interval (what reached the robot).
    pub tau_applied: [f64; MAX_JOINTS],
}

/// Controller → plant, monitor: the torque answering state `seq`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("hilo::Torque/v2")]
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
    /// Identifies one controller process run (its start time).
    pub controller_id: u64,
    /// Valid entries of `tau`.
    pub n_joints: u32,
    pub _reserved: u32,
    pub tau: [f64; MAX_JOINTS],
}

/// Controller → monitor: estimates and errors of one cycle.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::Telemetry/v3")]
#[repr(C)]
pub struct TelemetryMsg {
    pub seq: u64,
    pub t_sim: f64,
    pub n_theta: u32,
    /// Task-space dimension of `x`, `x_des`, `task_err` (2 planar, 3 Quanser).
    pub task_dim: u32,
    /// Valid entries of `q_des`, `joint_err`.
    pub n_joints: u32,
    pub _reserved: u32,
    /// ‖dΘ̂/dt‖ (0 for non-adaptive controllers).
    pub theta_hat_dot_norm: f64,
    /// √det(J Jᵀ).
    pub manipulability: f64,
    pub compute_ns: u64,
    pub x: [f64; 3],
    pub x_des: [f64; 3],
    pub task_err: [f64; 3],
    /// NaN in `q_des` and `joint_err` means "absent": the law has no joint reference
    /// (task-space laws). Readers show "–"/null, never 0.
    pub q_des: [f64; MAX_JOINTS],
    pub joint_err: [f64; MAX_JOINTS],
    pub theta_hat: [f64; MAX_PARAMS],
    /// Position of the law's reference model, X_m (new in v3; the impedance law's
    /// eq. 10 state, the trajectory its tip follows, where `x_des` is the target
    /// X_eq). NaN in every entry: the law has no reference model.
    pub x_m: [f64; 3],
    /// Parameter changes (`hilo param set`) applied so far by this controller process;
    /// 0: none yet.
    pub param_rev: u32,
    /// Entries of `params` in use: the law's tunable parameters in declaration order.
    pub n_params: u32,
    /// The first cycle computed with change `param_rev` (0 while `param_rev` is 0).
    pub param_seq: u64,
    /// The tunable parameters' values this cycle was computed with.
    pub params: [f64; MAX_TUNABLES],
}

/// Cycles per [`MonitorBatch`]: at 300 k cycles/s (lockstep, spinning) that is ~5 k
/// batches/s, so fanning out to 16 monitors costs the plant's tap thread a few % of a
/// core instead of costing the loop ~70 ns per monitor per message. With 16 joints and
/// 160 parameters a cycle is ~2.3 KB of a batch (148 KB); fewer cycles per batch would
/// not save memory, only add sends: what the feed reserves is set by the queue depth in
/// cycles (`session::MONITOR_FEED_BUFFER`).
pub const MONITOR_BATCH: usize = 64;

/// Plant (tap thread) → monitors: the loop's messages in the order the plant took them,
/// copied off the hot path (`hilo/<session>/monitor`). The state of a cycle is in the
/// batch once the cycle is over (the one the controller answered, not its re-sends);
/// torques are those the plant received, minus identical re-answers to a re-sent
/// state; telemetry is every sample the controller published.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::MonitorBatch/v3")]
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
#[type_name("hilo::PlantInfo/v2")]
#[repr(C)]
pub struct PlantInfoMsg {
    pub run_id: u64,
    pub start_ns: u64,
    pub robot: [u8; 16],
    pub scenario: [u8; 64],
    pub n_theta: u32,
    pub task_dim: u32,
    /// Joints of the simulated robot (every state and torque carries this many).
    pub n_joints: u32,
    pub substeps: u32,
    pub lockstep: u32,
    pub _reserved: u32,
    pub rate_hz: f64,
    /// Integration step per cycle (1/rate), s.
    pub dt: f64,
    /// Planned number of cycles (0 = until stopped).
    pub planned_cycles: u64,
    pub theta: [f64; MAX_PARAMS],
}

/// Which process a `StatsMsg` comes from.
pub mod role {
    pub const PLANT: u32 = 1;
    pub const CONTROLLER: u32 = 2;
}

/// A latency summary as it travels (`repr(C)`).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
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

/// Messages whose hot-path copies take only the valid part: the header and the first
/// n entries of each joint array. A 16-joint message of a 4-joint robot is mostly
/// padding; copying it whole moves 8 cache lines between the cores instead of 4, which
/// cost the 4-joint round trip ~10 % (measured, docs/performance.md).
pub trait ValidPart: Sized {
    /// Write `src`'s valid part to `dst`, leaving the entries past n as they are.
    ///
    /// # Safety
    /// `dst` must be valid for writes of `Self` and every byte of it initialised memory
    /// (a sample in iceoryx2 shared memory is: zero-filled at creation, then written).
    unsafe fn write_valid(dst: *mut Self, src: &Self);
    /// Copy `src`'s valid part into `self`.
    fn copy_valid_from(&mut self, src: &Self) {
        // SAFETY: `self` is a valid, initialised `Self`.
        unsafe { Self::write_valid(self, src) }
    }
}

/// Copy the first `n` entries of `src` to the array at `dst`.
///
/// # Safety
/// `dst` must be valid for writes of `MAX_JOINTS` f64.
#[inline]
unsafe fn write_head(dst: *mut [f64; MAX_JOINTS], src: &[f64; MAX_JOINTS], n: usize) {
    // SAFETY: the caller guarantees `dst` is valid for MAX_JOINTS writes; n is capped.
    unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst.cast::<f64>(), n.min(MAX_JOINTS)) }
}

impl ValidPart for StateMsg {
    #[inline]
    unsafe fn write_valid(dst: *mut Self, src: &Self) {
        // SAFETY: `write_valid`'s contract: `dst` is valid for writes of Self.
        unsafe {
            use std::ptr::addr_of_mut;
            addr_of_mut!((*dst).seq).write(src.seq);
            addr_of_mut!((*dst).run_id).write(src.run_id);
            addr_of_mut!((*dst).t_sim).write(src.t_sim);
            addr_of_mut!((*dst).t_tick_ns).write(src.t_tick_ns);
            addr_of_mut!((*dst).t_pub_ns).write(src.t_pub_ns);
            addr_of_mut!((*dst).prev_round_trip_ns).write(src.prev_round_trip_ns);
            addr_of_mut!((*dst).n_joints).write(src.n_joints);
            addr_of_mut!((*dst).flags).write(src.flags);
            addr_of_mut!((*dst).f_ext).write(src.f_ext);
            let n = src.n();
            write_head(addr_of_mut!((*dst).q), &src.q, n);
            write_head(addr_of_mut!((*dst).qd), &src.qd, n);
            write_head(addr_of_mut!((*dst).tau_applied), &src.tau_applied, n);
        }
    }
}

impl ValidPart for TorqueMsg {
    #[inline]
    unsafe fn write_valid(dst: *mut Self, src: &Self) {
        // SAFETY: `write_valid`'s contract: `dst` is valid for writes of Self.
        unsafe {
            use std::ptr::addr_of_mut;
            addr_of_mut!((*dst).seq).write(src.seq);
            addr_of_mut!((*dst).run_id).write(src.run_id);
            addr_of_mut!((*dst).t_state_pub_ns).write(src.t_state_pub_ns);
            addr_of_mut!((*dst).t_recv_ns).write(src.t_recv_ns);
            addr_of_mut!((*dst).t_compute_start_ns).write(src.t_compute_start_ns);
            addr_of_mut!((*dst).t_compute_end_ns).write(src.t_compute_end_ns);
            addr_of_mut!((*dst).controller_id).write(src.controller_id);
            addr_of_mut!((*dst).n_joints).write(src.n_joints);
            addr_of_mut!((*dst)._reserved).write(src._reserved);
            write_head(addr_of_mut!((*dst).tau), &src.tau, src.n());
        }
    }
}

impl ValidPart for TelemetryMsg {
    #[inline]
    unsafe fn write_valid(dst: *mut Self, src: &Self) {
        // SAFETY: `write_valid`'s contract: `dst` is valid for writes of Self.
        unsafe {
            use std::ptr::addr_of_mut;
            addr_of_mut!((*dst).seq).write(src.seq);
            addr_of_mut!((*dst).t_sim).write(src.t_sim);
            addr_of_mut!((*dst).n_theta).write(src.n_theta);
            addr_of_mut!((*dst).task_dim).write(src.task_dim);
            addr_of_mut!((*dst).n_joints).write(src.n_joints);
            addr_of_mut!((*dst)._reserved).write(src._reserved);
            addr_of_mut!((*dst).theta_hat_dot_norm).write(src.theta_hat_dot_norm);
            addr_of_mut!((*dst).manipulability).write(src.manipulability);
            addr_of_mut!((*dst).compute_ns).write(src.compute_ns);
            addr_of_mut!((*dst).x).write(src.x);
            addr_of_mut!((*dst).x_des).write(src.x_des);
            addr_of_mut!((*dst).task_err).write(src.task_err);
            write_head(addr_of_mut!((*dst).q_des), &src.q_des, src.n());
            write_head(addr_of_mut!((*dst).joint_err), &src.joint_err, src.n());
            let n_theta = (src.n_theta as usize).min(MAX_PARAMS);
            std::ptr::copy_nonoverlapping(
                src.theta_hat.as_ptr(),
                addr_of_mut!((*dst).theta_hat).cast::<f64>(),
                n_theta,
            );
            addr_of_mut!((*dst).x_m).write(src.x_m);
            addr_of_mut!((*dst).param_rev).write(src.param_rev);
            addr_of_mut!((*dst).n_params).write(src.n_params);
            addr_of_mut!((*dst).param_seq).write(src.param_seq);
            std::ptr::copy_nonoverlapping(
                src.params.as_ptr(),
                addr_of_mut!((*dst).params).cast::<f64>(),
                src.params().len(),
            );
        }
    }
}

impl ValidPart for MonitorBatch {
    /// The counts and the filled entries' valid parts: a batch of a 4-joint loop
    /// without estimates is then ~40 KB of writes instead of 148 KB, which the tap
    /// thread copied on a core the loop needs, every batch.
    #[inline]
    unsafe fn write_valid(dst: *mut Self, src: &Self) {
        // SAFETY: `write_valid`'s contract: `dst` is valid for writes of Self, so are
        // its entries; every index below is under MONITOR_BATCH (the slices are).
        unsafe {
            use std::ptr::addr_of_mut;
            addr_of_mut!((*dst).n_state).write(src.n_state);
            addr_of_mut!((*dst).n_torque).write(src.n_torque);
            addr_of_mut!((*dst).n_telemetry).write(src.n_telemetry);
            addr_of_mut!((*dst)._reserved).write(src._reserved);
            let state = addr_of_mut!((*dst).state).cast::<StateMsg>();
            for (k, m) in src.states().iter().enumerate() {
                StateMsg::write_valid(state.add(k), m);
            }
            let torque = addr_of_mut!((*dst).torque).cast::<TorqueMsg>();
            for (k, m) in src.torques().iter().enumerate() {
                TorqueMsg::write_valid(torque.add(k), m);
            }
            let telemetry = addr_of_mut!((*dst).telemetry).cast::<TelemetryMsg>();
            for (k, m) in src.telemetry().iter().enumerate() {
                TelemetryMsg::write_valid(telemetry.add(k), m);
            }
        }
    }
}

impl StateMsg {
    pub fn zeroed() -> Self {
        StateMsg {
            seq: 0,
            run_id: 0,
            t_sim: 0.0,
            t_tick_ns: 0,
            t_pub_ns: 0,
            prev_round_trip_ns: 0,
            n_joints: 0,
            flags: 0,
            f_ext: [0.0; 3],
            q: [0.0; MAX_JOINTS],
            qd: [0.0; MAX_JOINTS],
            tau_applied: [0.0; MAX_JOINTS],
        }
    }
    /// A zeroed state of `n` joints.
    pub fn with_joints(n: usize) -> Self {
        let mut s = Self::zeroed();
        s.n_joints = n.min(MAX_JOINTS) as u32;
        s
    }
    pub fn n(&self) -> usize {
        (self.n_joints as usize).min(MAX_JOINTS)
    }
    pub fn q(&self) -> &[f64] {
        head(&self.q, self.n_joints)
    }
    pub fn qd(&self) -> &[f64] {
        head(&self.qd, self.n_joints)
    }
    pub fn tau_applied(&self) -> &[f64] {
        head(&self.tau_applied, self.n_joints)
    }
    /// Set the joint count and the joint vectors at once (each of length n).
    pub fn set_joints(&mut self, q: &[f64], qd: &[f64], tau_applied: &[f64]) {
        self.n_joints = q.len().min(MAX_JOINTS) as u32;
        put(&mut self.q, q);
        put(&mut self.qd, qd);
        put(&mut self.tau_applied, tau_applied);
    }
    /// Copy what a controller feeds back on (header, `f_ext`, n entries of `q` and
    /// `qd`), not `tau_applied`: a 4-joint state then crosses the cores in the 3 cache
    /// lines it took before it had room for 16 joints. `self.tau_applied` is left as is.
    pub fn copy_feedback_from(&mut self, src: &StateMsg) {
        let n = src.n();
        (self.seq, self.run_id, self.t_sim) = (src.seq, src.run_id, src.t_sim);
        (self.t_tick_ns, self.t_pub_ns) = (src.t_tick_ns, src.t_pub_ns);
        self.prev_round_trip_ns = src.prev_round_trip_ns;
        (self.n_joints, self.flags, self.f_ext) = (src.n_joints, src.flags, src.f_ext);
        self.q[..n].copy_from_slice(&src.q[..n]);
        self.qd[..n].copy_from_slice(&src.qd[..n]);
    }

    /// n fits, every value is finite.
    pub fn check(&self) -> Result<(), MsgError> {
        check_n(self.n_joints)?;
        check_finite("q", self.q())?;
        check_finite("qd", self.qd())?;
        check_finite("tau_applied", self.tau_applied())?;
        check_finite("f_ext", &self.f_ext)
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
            controller_id: 0,
            n_joints: 0,
            _reserved: 0,
            tau: [0.0; MAX_JOINTS],
        }
    }
    /// The answer to `s` (seq, run id and p_k echoed), τ still zero.
    pub fn answering(s: &StateMsg, controller_id: u64) -> Self {
        let mut t = Self::zeroed();
        t.seq = s.seq;
        t.run_id = s.run_id;
        t.t_state_pub_ns = s.t_pub_ns;
        t.controller_id = controller_id;
        t.n_joints = s.n_joints;
        t
    }
    pub fn n(&self) -> usize {
        (self.n_joints as usize).min(MAX_JOINTS)
    }
    pub fn tau(&self) -> &[f64] {
        head(&self.tau, self.n_joints)
    }
    /// Set τ and the joint count from it.
    pub fn set_tau(&mut self, tau: &[f64]) {
        self.n_joints = tau.len().min(MAX_JOINTS) as u32;
        put(&mut self.tau, tau);
    }
    /// True if every torque entry is a finite number (NaN/Inf never reach the integrator).
    pub fn is_finite(&self) -> bool {
        self.tau().iter().all(|t| t.is_finite())
    }
    /// Same answer: same seq, run, controller and torque (a re-sent state's re-answer).
    pub fn same_answer(&self, o: &TorqueMsg) -> bool {
        self.seq == o.seq
            && self.run_id == o.run_id
            && self.controller_id == o.controller_id
            && self.tau() == o.tau()
    }
    /// n fits, τ is finite.
    pub fn check(&self) -> Result<(), MsgError> {
        check_n(self.n_joints)?;
        check_finite("tau", self.tau())
    }
}

impl TelemetryMsg {
    pub fn zeroed() -> Self {
        TelemetryMsg {
            seq: 0,
            t_sim: 0.0,
            n_theta: 0,
            task_dim: 0,
            n_joints: 0,
            _reserved: 0,
            theta_hat_dot_norm: 0.0,
            manipulability: 0.0,
            compute_ns: 0,
            x: [0.0; 3],
            x_des: [0.0; 3],
            task_err: [0.0; 3],
            q_des: [0.0; MAX_JOINTS],
            joint_err: [0.0; MAX_JOINTS],
            theta_hat: [0.0; MAX_PARAMS],
            x_m: [0.0; 3],
            param_rev: 0,
            n_params: 0,
            param_seq: 0,
            params: [0.0; MAX_TUNABLES],
        }
    }
    pub fn n(&self) -> usize {
        (self.n_joints as usize).min(MAX_JOINTS)
    }
    /// The tunable parameters' values (declaration order).
    pub fn params(&self) -> &[f64] {
        &self.params[..(self.n_params as usize).min(MAX_TUNABLES)]
    }
    /// Set the tunables' values and their count (truncated at [`MAX_TUNABLES`]).
    pub fn set_params(&mut self, v: &[f64]) {
        self.n_params = v.len().min(MAX_TUNABLES) as u32;
        put(&mut self.params, v);
    }
    pub fn q_des(&self) -> &[f64] {
        head(&self.q_des, self.n_joints)
    }
    pub fn joint_err(&self) -> &[f64] {
        head(&self.joint_err, self.n_joints)
    }
    pub fn theta_hat(&self) -> &[f64] {
        head(&self.theta_hat, self.n_theta)
    }
    /// Set the joint count, q_des and q_des − q (each of length n).
    pub fn set_joints(&mut self, q_des: &[f64], joint_err: &[f64]) {
        self.n_joints = q_des.len().min(MAX_JOINTS) as u32;
        put(&mut self.q_des, q_des);
        put(&mut self.joint_err, joint_err);
    }
    /// Set Θ̂ and its count (truncated at [`MAX_PARAMS`]).
    pub fn set_theta_hat(&mut self, th: &[f64]) {
        self.n_theta = th.len().min(MAX_PARAMS) as u32;
        put(&mut self.theta_hat, th);
    }
    /// n and n_theta fit.
    pub fn check(&self) -> Result<(), MsgError> {
        check_n(self.n_joints)?;
        if self.n_theta as usize > MAX_PARAMS {
            return Err(MsgError::TooManyParams { n: self.n_theta });
        }
        Ok(())
    }
}

impl PlantInfoMsg {
    pub fn zeroed() -> Self {
        PlantInfoMsg {
            run_id: 0,
            start_ns: 0,
            robot: [0; 16],
            scenario: [0; 64],
            n_theta: 0,
            task_dim: 0,
            n_joints: 0,
            substeps: 0,
            lockstep: 0,
            _reserved: 0,
            rate_hz: 0.0,
            dt: 0.0,
            planned_cycles: 0,
            theta: [0.0; MAX_PARAMS],
        }
    }
    pub fn theta(&self) -> &[f64] {
        head(&self.theta, self.n_theta)
    }
    /// Set Θ and its count (truncated at [`MAX_PARAMS`]).
    pub fn set_theta(&mut self, th: &[f64]) {
        self.n_theta = th.len().min(MAX_PARAMS) as u32;
        put(&mut self.theta, th);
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
            assert_eq!(StateMsg::type_name(), "hilo::State/v3");
            assert_eq!(TorqueMsg::type_name(), "hilo::Torque/v2");
            assert_eq!(TelemetryMsg::type_name(), "hilo::Telemetry/v3");
            assert_eq!(PlantInfoMsg::type_name(), "hilo::PlantInfo/v2");
            assert_eq!(StatsMsg::type_name(), "hilo::Stats/v1");
            assert_eq!(MonitorBatch::type_name(), "hilo::MonitorBatch/v3");
        }
    }

    #[test]
    fn layouts_are_what_the_version_promises() {
        // If one of these fails you changed a layout: bump the type name's /vN.
        assert_eq!((MAX_JOINTS, MAX_PARAMS), (16, 160));
        assert_eq!(std::mem::size_of::<StateMsg>(), 80 + 3 * 128);
        assert_eq!(std::mem::size_of::<TorqueMsg>(), 64 + 128);
        assert_eq!(
            std::mem::size_of::<TelemetryMsg>(),
            128 + 2 * 128 + 1280 + 24 + 16 + 128
        );
        assert_eq!(std::mem::size_of::<PlantInfoMsg>(), 144 + 1280);
        assert_eq!(std::mem::size_of::<StatsMsg>(), 48 + 6 * 56);
        assert_eq!(
            std::mem::size_of::<MonitorBatch>(),
            16 + MONITOR_BATCH * (464 + 192 + 1832)
        );
        assert_eq!(MONITOR_BATCH, 64, "MonitorBatch/v3 holds 64 cycles");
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
    fn accessors_see_n_joints() {
        let mut s = StateMsg::zeroed();
        s.set_joints(&[1.0; 7], &[2.0; 7], &[3.0; 7]);
        assert_eq!((s.n(), s.q(), s.qd().len()), (7, &[1.0; 7][..], 7));
        assert_eq!(s.q[7], 0.0, "nothing written past n");
        assert!(s.check().is_ok());
        s.n_joints = 17;
        assert_eq!(s.check(), Err(MsgError::TooManyJoints { n: 17 }));
        assert_eq!(
            s.q().len(),
            MAX_JOINTS,
            "a corrupt n is clamped, never panics"
        );
        s.n_joints = 7;
        s.qd[3] = f64::NAN;
        assert_eq!(
            s.check(),
            Err(MsgError::NonFinite {
                field: "qd",
                index: 3
            })
        );
    }

    #[test]
    fn non_finite_torque_is_detected_within_n_only() {
        let mut t = TorqueMsg::zeroed();
        t.set_tau(&[0.0; 4]);
        assert!(t.is_finite());
        t.tau[2] = f64::NAN;
        assert!(!t.is_finite());
        t.tau[2] = f64::NEG_INFINITY;
        assert!(t.check().is_err());
        t.tau[2] = 0.0;
        t.tau[9] = f64::NAN; // beyond n: not part of the message
        assert!(t.is_finite() && t.check().is_ok());
    }

    #[test]
    fn a_valid_part_copy_takes_header_and_n_entries_only() {
        let mut src = StateMsg::zeroed();
        src.set_joints(&[1.0, 2.0, 3.0, 4.0], &[5.0; 4], &[6.0; 4]);
        (src.seq, src.run_id, src.flags, src.f_ext) = (7, 8, 9, [1.5, 2.5, 3.5]);
        let mut dst = StateMsg::zeroed();
        dst.q[4] = 99.0;
        dst.copy_valid_from(&src);
        assert_eq!((dst.seq, dst.run_id, dst.flags, dst.n()), (7, 8, 9, 4));
        assert_eq!(
            (dst.q(), dst.qd(), dst.tau_applied()),
            (src.q(), src.qd(), src.tau_applied())
        );
        assert_eq!(dst.f_ext, src.f_ext);
        assert_eq!(dst.q[4], 99.0, "past n: left alone");
        let mut fb = StateMsg::zeroed();
        fb.copy_feedback_from(&src);
        assert_eq!((fb.q(), fb.qd(), fb.seq), (src.q(), src.qd(), 7));
        assert_eq!(fb.tau_applied(), &[0.0; 4], "feedback leaves tau_applied");
        let mut t = TorqueMsg::zeroed();
        t.set_tau(&[1.0, -2.0, 3.0]);
        (t.seq, t.controller_id, t.t_compute_end_ns) = (3, 4, 5);
        let mut u = TorqueMsg::zeroed();
        u.copy_valid_from(&t);
        assert!(u.same_answer(&t) && u.t_compute_end_ns == 5);
    }

    #[test]
    fn parameters_hold_ten_per_link() {
        let mut tel = TelemetryMsg::zeroed();
        tel.set_theta_hat(&[0.5; 200]);
        assert_eq!(tel.theta_hat().len(), MAX_PARAMS);
        let mut info = PlantInfoMsg::zeroed();
        info.set_theta(&[1.0, 2.0, 3.0]);
        assert_eq!(info.theta(), &[1.0, 2.0, 3.0]);
    }
}
