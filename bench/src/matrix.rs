//! The loop matrix: wait mode × mode (lockstep; paced 1, 5, 10, 20 kHz) × controller
//! (each scenario file) × monitors attached (0, 1, 4, 16) × pinning/SCHED_FIFO on or
//! off. Each cell starts the real roles as processes (`hilo plant|controller|monitor`,
//! like `hilo run`, plus N headless monitors), and collects the plant's figures, its
//! HdrHistogram log, the steal time and the gap detector's count during the cell.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hilo_cli::supervise::Spec;
use hilo_cli::WaitMode;
use serde::{Deserialize, Serialize};
use shared::histogram::Summary;
use shared::report::{ControllerReport, MonitorReport};

use super::gap::GapCounter;

/// SCHED_FIFO priority of plant and controller in `rt` cells (the gap detector runs at 99).
pub const RT_PRIO: i32 = 80;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    Lockstep,
    /// Paced at this rate, Hz.
    Paced(u32),
}

impl Mode {
    pub fn parse(s: &str) -> Option<Mode> {
        let s = s.trim();
        if s == "lockstep" {
            return Some(Mode::Lockstep);
        }
        let hz = if let Some(k) = s.strip_suffix('k') {
            k.parse::<f64>().ok()? * 1000.0
        } else {
            s.parse::<f64>().ok()?
        };
        (1.0..=100_000.0)
            .contains(&hz)
            .then_some(Mode::Paced(hz as u32))
    }
}

/// A controller under test: one scenario file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Controller {
    pub scenario: PathBuf,
    /// The scenario's name.
    pub name: String,
    /// The control law (`fl-pd`, …).
    pub kind: String,
    /// The scenario's own rate (lockstep cells keep its dt).
    pub rate_hz: f64,
    /// The robot's joints (4 for the seed robots, n for a URDF chain): the compute
    /// target is for the 4-DOF laws.
    #[serde(default)]
    pub joints: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CellSpec {
    pub wait: WaitMode,
    pub mode: Mode,
    pub controller: Controller,
    pub monitors: u32,
    /// Pinned (plant CPU 1, controller CPU 0), SCHED_FIFO 80, mlockall.
    pub rt: bool,
    /// Paced: run length, s. Lockstep: ignored (see `cycles`).
    pub seconds: f64,
    /// Lockstep: cycles to run.
    pub cycles: u64,
    /// The long soak cell (its own id).
    pub soak: bool,
    /// Monitors subscribe to the loop's services themselves (`monitor --feed direct`)
    /// instead of the plant's tap: the same-run baseline of what the tap saves.
    pub direct_feed: bool,
    /// The interleaved pair (round) of the headline ratios this cell belongs to.
    pub pair: Option<u32>,
    /// Plant and controller across loopback Zenoh through their gateways
    /// (bench/src/zenoh_cells.rs).
    pub zenoh: bool,
}

impl CellSpec {
    pub fn id(&self) -> String {
        let mode = match self.mode {
            Mode::Lockstep => "lockstep".to_string(),
            Mode::Paced(hz) => format!("paced{hz}"),
        };
        format!(
            "{}-{}-{}-mon{}{}-{}{}",
            self.wait.as_str(),
            mode,
            self.controller.name,
            self.monitors,
            if self.direct_feed { "direct" } else { "" },
            if self.rt { "rt" } else { "nort" },
            if self.soak { "-soak" } else { "" }
        ) + &self.pair.map_or(String::new(), |k| format!("-pair{k}"))
            + if self.zenoh { "-zenoh" } else { "" }
    }
    /// Expected wall time (for the ETA and the timeout), s.
    pub fn expected_s(&self) -> f64 {
        let run = match self.mode {
            Mode::Lockstep => {
                let per = match self.wait {
                    // Four more processes' wake-ups and TCP per cycle (ms on a busy VM).
                    _ if self.zenoh => 5e-3,
                    WaitMode::Spin => 3e-6,
                    WaitMode::Hybrid => 10e-6,
                    WaitMode::Event => 120e-6,
                };
                self.cycles as f64 * per
            }
            Mode::Paced(_) => self.seconds,
        };
        run + 0.6 + 0.02 * self.monitors as f64
    }
    fn duration_arg(&self) -> (f64, f64) {
        match self.mode {
            Mode::Lockstep => {
                let r = self.controller.rate_hz;
                (r, self.cycles as f64 / r)
            }
            Mode::Paced(hz) => (hz as f64, self.seconds),
        }
    }
}

/// What one cell measured. Summaries are the plant's (ns); compute is the controller's.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CellResult {
    pub id: String,
    pub wait: String,
    pub mode: String,
    /// 0 for lockstep.
    pub rate_hz: u32,
    pub controller: String,
    pub scenario: String,
    /// The robot's joints (0 in a report from before this field).
    #[serde(default)]
    pub joints: usize,
    pub monitors: u32,
    pub rt: bool,
    pub cycles: u64,
    pub cycles_per_s: f64,
    pub deadline_misses: u64,
    pub fallback_cycles: u64,
    /// Torques the plant refused (NaN/Inf or over the limit): the controller diverged.
    pub rejected_torques: u64,
    /// The plant was stopped before its last cycle (timeout or signal): partial figures.
    pub interrupted: bool,
    /// Plant wake-ups ≥ 10 ms late (paced cells).
    pub stalls: u64,
    /// Gap detector (one thread per CPU): wake-ups ≥ 10 ms late during the cell.
    pub gaps: GapCounter,
    /// Machine steal time during the cell (/proc/stat, all CPUs), ns.
    pub steal_ns: u64,
    /// Samples the monitors missed (summed over monitors): the loop never waits for them.
    pub monitor_lost_samples: u64,
    /// `tap` (the plant's monitor feed) or `direct` (monitors on the loop's services).
    #[serde(default)]
    pub monitor_feed: String,
    /// Messages the plant's tap could not take (its thread starved): the monitors' loss.
    #[serde(default)]
    pub monitor_feed_dropped: u64,
    /// 1-minute load average at the start of the cell.
    pub load1: f64,
    /// CPU time per second of run, % of one core: plant, controller, monitors (summed).
    #[serde(default)]
    pub cpu: shared::report::CpuCost,
    pub round_trip_ns: Summary,
    pub transport_out_ns: Summary,
    pub compute_ns: Summary,
    pub transport_back_ns: Summary,
    pub wake_latency_ns: Summary,
    pub period_jitter_ns: Summary,
    /// Path of the cell's HdrHistogram interval log, relative to the output directory.
    pub hist_log: String,
    pub wall_s: f64,
    /// Set when a role failed or timed out.
    pub failure: Option<String>,
    /// The interleaved pair (round) of the headline ratios; `None`: a matrix cell.
    #[serde(default)]
    pub pair: Option<u32>,
    /// `iceoryx2` or `zenoh-tcp` (the loop across loopback Zenoh).
    #[serde(default = "default_transport")]
    pub transport: String,
    /// Why a cell did not run without having failed (`not built`).
    #[serde(default)]
    pub note: Option<String>,
}

fn default_transport() -> String {
    "iceoryx2".into()
}

impl CellResult {
    pub fn is_lockstep(&self) -> bool {
        self.mode == "lockstep"
    }
}

/// The 1-minute load average.
pub fn load1() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0.0)
}

pub(crate) use hilo_cli::supervise::{supervise, Proc};

/// Start one bench process: stdout and stderr into `log`, in a process group of its
/// own (stopping it stops all of it), dying with the bench.
pub(crate) fn start(exe: &Path, args: &[String], log: &Path, name: &str) -> Result<Proc, String> {
    start_env(exe, args, log, name, &[])
}

/// [`start`] with environment variables set for the child.
fn start_env(
    exe: &Path,
    args: &[String],
    log: &Path,
    name: &str,
    env: &[(String, String)],
) -> Result<Proc, String> {
    let mut spec = Spec::new(name, exe, args.to_vec()).log_to(log);
    spec.env = env.to_vec();
    Proc::start(&spec).map_err(|e| e.to_string())
}

/// Subscriber room of the loop's services for a cell's processes: the loop's default,
/// or room for the controller, the cell's monitors and a spare when the monitors
/// subscribe to the loop's services themselves (all processes of a session need the
/// same value).
fn loop_room_env(spec: &CellSpec) -> Vec<(String, String)> {
    let room = spec.monitors as usize + 2;
    if !spec.direct_feed || room <= hilo_wire::session::LOOP_SUBSCRIBERS {
        return Vec::new();
    }
    vec![(
        hilo_wire::session::LOOP_SUBSCRIBERS_ENV.to_string(),
        room.to_string(),
    )]
}

/// The plant report's figures the bench uses. Read leniently: a diverged simulation
/// writes NaN positions as `null`, which the full `PlantReport` refuses.
#[derive(Deserialize, Default)]
#[serde(default)]
struct PlantFigures {
    cycles: u64,
    deadline_misses: u64,
    fallback_cycles: u64,
    rejected_torques: u64,
    stalls: u64,
    wall_s: f64,
    loop_s: f64,
    round_trip_ns: Summary,
    transport_out_ns: Summary,
    compute_ns: Summary,
    transport_back_ns: Summary,
    wake_latency_ns: Summary,
    period_jitter_ns: Summary,
    interrupted: bool,
    #[serde(default)]
    monitor_feed_dropped: u64,
    #[serde(default)]
    cpu_pct: f64,
}

fn read_json<T: serde::de::DeserializeOwned>(p: &Path) -> Option<T> {
    hilo_cli::supervise::read_json(p).ok()
}

/// Session name of cell `idx` of this bench process (≤ 32 characters).
fn session_name(idx: usize) -> String {
    format!("bench{}c{idx}", std::process::id())
}

/// Run one cell. `dir` is the bench's output directory; logs go to `dir/logs/`.
pub fn run_cell(
    exe: &Path,
    spec: &CellSpec,
    dir: &Path,
    idx: usize,
    gaps: &super::GapConfig,
) -> CellResult {
    let id = spec.id();
    let session = session_name(idx);
    let logs = dir.join("logs");
    let hlog_rel = format!("hlog/{id}.hlog");
    let tmp = dir.join("tmp").join(&id);
    let _ = std::fs::create_dir_all(&logs);
    let _ = std::fs::create_dir_all(dir.join("hlog"));
    let _ = std::fs::create_dir_all(&tmp);
    let (rate, duration) = spec.duration_arg();
    let mut common = vec![
        spec.controller.scenario.display().to_string(),
        format!("--session={session}"),
        format!("--rate={rate}"),
        format!("--duration={duration}"),
        format!("--wait={}", spec.wait.as_str()),
    ];
    if spec.mode == Mode::Lockstep {
        common.push("--lockstep".into());
    }
    let rt_args = |cpu: usize| -> Vec<String> {
        let mut v = common.clone();
        if spec.rt {
            v.push(format!("--cpu={cpu}"));
            v.push(format!("--fifo={RT_PRIO}"));
            v.push("--mlock".into());
        }
        v
    };
    let mut result = CellResult {
        id: id.clone(),
        wait: spec.wait.as_str().into(),
        mode: match spec.mode {
            Mode::Lockstep => "lockstep".into(),
            Mode::Paced(_) => "paced".into(),
        },
        rate_hz: match spec.mode {
            Mode::Lockstep => 0,
            Mode::Paced(hz) => hz,
        },
        controller: spec.controller.kind.clone(),
        scenario: spec.controller.name.clone(),
        joints: spec.controller.joints,
        monitors: spec.monitors,
        monitor_feed: if spec.direct_feed { "direct" } else { "tap" }.into(),
        rt: spec.rt,
        load1: load1(),
        hist_log: hlog_rel.clone(),
        pair: spec.pair,
        transport: if spec.zenoh {
            super::zenoh_cells::TRANSPORT
        } else {
            "iceoryx2"
        }
        .into(),
        ..CellResult::default()
    };
    let (mut plant_extra, mut ctl_extra) = (Vec::new(), Vec::new());
    if spec.zenoh {
        if !super::zenoh_cells::gateway_built(exe) {
            result.note = Some(super::zenoh_cells::NOT_BUILT.into());
            return result;
        }
        match super::zenoh_cells::free_endpoint() {
            Ok(ep) => (plant_extra, ctl_extra) = super::zenoh_cells::role_args(&session, &ep),
            Err(e) => {
                result.failure = Some(e);
                return result;
            }
        }
    }

    let det = gaps.start();
    let steal0 = shared::clock::steal_ns().unwrap_or(0);
    let t0 = Instant::now();
    let mut procs: Vec<Proc> = Vec::new();
    let mut start_err = None;
    let env = loop_room_env(spec);
    // Monitors first (they wait for the plant), then the controller, then the plant,
    // so the plant's handshake is short and every monitor sees the whole run.
    for m in 0..spec.monitors {
        let mut a = vec!["monitor".to_string()];
        a.extend(common.iter().cloned());
        a.push("--quiet".into());
        if spec.direct_feed {
            a.push("--feed=direct".into());
        }
        a.push(format!(
            "--report={}",
            tmp.join(format!("monitor{m}.json")).display()
        ));
        match start_env(
            exe,
            &a,
            &logs.join(format!("{id}.monitor{m}.log")),
            &format!("monitor {m}"),
            &env,
        ) {
            Ok(p) => procs.push(p),
            Err(e) => start_err = Some(e),
        }
    }
    if spec.monitors > 0 {
        // Let them create their subscribers before the loop starts.
        std::thread::sleep(Duration::from_millis(100 + 10 * spec.monitors as u64));
    }
    let mut ctl = vec!["controller".to_string()];
    ctl.extend(rt_args(0));
    if spec.zenoh {
        // Across Zenoh the controller has a local session of its own.
        let own = format!("--session={session}");
        let theirs = format!(
            "--session={}",
            super::zenoh_cells::controller_session(&session)
        );
        ctl.iter_mut()
            .filter(|a| **a == own)
            .for_each(|a| *a = theirs.clone());
    }
    ctl.extend(ctl_extra);
    ctl.push(format!(
        "--report={}",
        tmp.join("controller.json").display()
    ));
    let mut plant = vec!["plant".to_string()];
    plant.extend(rt_args(1));
    plant.extend(plant_extra);
    plant.push(format!("--report={}", tmp.join("plant.json").display()));
    plant.push(format!("--hist-log={}", dir.join(&hlog_rel).display()));
    for (name, args, log) in [
        (
            "controller",
            &ctl,
            logs.join(format!("{id}.controller.log")),
        ),
        ("plant", &plant, logs.join(format!("{id}.plant.log"))),
    ] {
        match start_env(exe, args, &log, name, &env) {
            Ok(p) => procs.push(p),
            Err(e) => start_err = Some(e),
        }
    }
    let main = procs.len() - 1;
    // On timeout the plant is sent SIGTERM and still writes its (partial) report.
    let timeout = Duration::from_secs_f64(spec.expected_s() * 3.0 + 8.0);
    let failure = match start_err {
        Some(e) => {
            supervise(&mut procs, main, Duration::ZERO, Duration::ZERO);
            Some(e)
        }
        None => supervise(&mut procs, main, timeout, Duration::from_secs(3)),
    };
    result.wall_s = t0.elapsed().as_secs_f64();
    result.steal_ns = shared::clock::steal_ns()
        .unwrap_or(0)
        .saturating_sub(steal0);
    if let Some(d) = det {
        result.gaps = d.stop().0;
    }
    // The session's resources (a killed role leaves some behind).
    for s in [
        session.clone(),
        super::zenoh_cells::controller_session(&session),
    ] {
        if let Ok(cfg) = hilo_wire::session::session_config(&s) {
            let _ = hilo_wire::session::cleanup_dead_nodes(&cfg);
        }
    }

    let p: Option<PlantFigures> = read_json(&tmp.join("plant.json"));
    let c: Option<ControllerReport> = read_json(&tmp.join("controller.json"));
    for m in 0..spec.monitors {
        if let Some(r) = read_json::<MonitorReport>(&tmp.join(format!("monitor{m}.json"))) {
            result.monitor_lost_samples += r.lost_samples;
            result.cpu.monitor_pct += r.cpu_pct;
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    match p {
        Some(p) => {
            result.cycles = p.cycles;
            let secs = if p.loop_s > 0.0 { p.loop_s } else { p.wall_s };
            result.cycles_per_s = if secs > 0.0 {
                p.cycles as f64 / secs
            } else {
                0.0
            };
            result.deadline_misses = p.deadline_misses;
            result.monitor_feed_dropped = p.monitor_feed_dropped;
            result.cpu.plant_pct = p.cpu_pct;
            result.fallback_cycles = p.fallback_cycles;
            result.rejected_torques = p.rejected_torques;
            result.interrupted = p.interrupted;
            result.stalls = p.stalls;
            result.round_trip_ns = p.round_trip_ns;
            result.transport_out_ns = p.transport_out_ns;
            result.compute_ns = p.compute_ns;
            result.transport_back_ns = p.transport_back_ns;
            result.wake_latency_ns = p.wake_latency_ns;
            result.period_jitter_ns = p.period_jitter_ns;
        }
        None => {
            result.failure = Some("the plant wrote no report".into());
        }
    }
    if let Some(c) = c {
        result.cpu.controller_pct = c.cpu_pct;
        if c.compute_ns.count > 0 {
            result.compute_ns = c.compute_ns;
        }
    }
    if failure.is_some() {
        result.failure = failure;
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_parse_and_label() {
        assert_eq!(Mode::parse("lockstep"), Some(Mode::Lockstep));
        assert_eq!(Mode::parse("10k"), Some(Mode::Paced(10_000)));
        assert_eq!(Mode::parse("1000"), Some(Mode::Paced(1000)));
        assert_eq!(Mode::parse("0"), None);
        assert_eq!(Mode::parse("fast"), None);
    }

    #[test]
    fn direct_monitor_cells_give_the_loop_room_for_their_monitors_tap_cells_the_default() {
        let cell = |monitors, direct_feed| CellSpec {
            wait: WaitMode::Spin,
            mode: Mode::Lockstep,
            controller: Controller {
                scenario: "scenarios/fl-pd.toml".into(),
                name: "fl-pd".into(),
                kind: "fl-pd".into(),
                rate_hz: 1000.0,
                joints: 4,
            },
            monitors,
            rt: true,
            seconds: 1.0,
            cycles: 1000,
            soak: false,
            direct_feed,
            pair: None,
            zenoh: false,
        };
        let env = hilo_wire::session::LOOP_SUBSCRIBERS_ENV.to_string();
        assert_eq!(
            loop_room_env(&cell(16, true)),
            vec![(env, "18".to_string())]
        );
        assert!(loop_room_env(&cell(16, false)).is_empty());
        assert!(loop_room_env(&cell(1, true)).is_empty());
    }
}
