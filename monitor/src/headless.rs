//! Headless monitor: status lines on stderr, summary at exit.

use std::time::Duration;

use shared::args::CommonArgs;
use shared::clock::now_ns;
use shared::error::{HiloError, Result};
use shared::histogram::{fmt_ns, Summary};
use shared::messages::{
    flags, get_str, role, stat, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg,
};
use shared::report::{write_json, MonitorReport};
use shared::session::{self, Session, Sub, MONITOR_BUFFER};
use shared::signals;

use crate::seq_gap::SeqGap;

#[derive(clap::Args, Debug, Clone, Default)]
pub struct MonitorArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Status line interval, s.
    #[arg(long, default_value_t = 1.0)]
    pub interval: f64,
    /// Keep running after the plant's final state.
    #[arg(long)]
    pub stay: bool,
    /// Print no status lines (only the final summary).
    #[arg(long)]
    pub quiet: bool,
}

struct Ports {
    state: Sub<StateMsg>,
    torque: Sub<TorqueMsg>,
    telemetry: Sub<TelemetryMsg>,
    stats: Sub<StatsMsg>,
    info: Sub<PlantInfoMsg>,
}

pub fn run(args: &MonitorArgs) -> Result<()> {
    let common = &args.common;
    // The scenario is only used to validate the options the launcher forwards.
    let _ = common.load_scenario()?;
    if !(args.interval.is_finite() && args.interval > 0.0) {
        return Err(HiloError::Usage(format!(
            "--interval {}: must be > 0",
            args.interval
        )));
    }
    signals::install();
    let sess = Session::join(&common.session, "monitor")?;
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    let ports = Ports {
        state: session::subscriber(&sess.state()?, &n("state"), MONITOR_BUFFER)?,
        torque: session::subscriber(&sess.torque()?, &n("torque"), MONITOR_BUFFER)?,
        telemetry: session::subscriber(&sess.telemetry()?, &n("telemetry"), MONITOR_BUFFER)?,
        stats: session::subscriber(&sess.stats()?, &n("stats"), 16)?,
        info: session::subscriber(&sess.plant_info()?, &n("plant_info"), 1)?,
    };

    let mut states = SeqGap::default();
    let mut telem = SeqGap::default();
    let mut torques: u64 = 0;
    let mut info: Option<PlantInfoMsg> = None;
    let mut plant_stats: Option<StatsMsg> = None;
    let mut ctrl_stats: Option<StatsMsg> = None;
    let mut last_state: Option<StateMsg> = None;
    let mut last_tel: Option<TelemetryMsg> = None;
    let mut last_state_rx = 0u64;
    let mut last_torque_rx = 0u64;
    let interval_ns = (args.interval * 1e9) as u64;
    let mut next_line = now_ns() + interval_ns;
    let mut finished = false;

    while !signals::stop_requested() && !finished {
        let now = now_ns();
        while let Ok(Some(s)) = ports.info.receive() {
            info = Some(*s);
        }
        while let Ok(Some(s)) = ports.state.receive() {
            states.observe(s.run_id, s.seq);
            last_state_rx = now;
            if s.flags & flags::FINAL != 0 && !args.stay {
                finished = true;
            }
            last_state = Some(*s);
        }
        while let Ok(Some(_)) = ports.torque.receive() {
            torques += 1;
            last_torque_rx = now;
        }
        while let Ok(Some(t)) = ports.telemetry.receive() {
            telem.observe(0, t.seq);
            last_tel = Some(*t);
        }
        while let Ok(Some(s)) = ports.stats.receive() {
            match s.role {
                role::PLANT => plant_stats = Some(*s),
                role::CONTROLLER => ctrl_stats = Some(*s),
                _ => {}
            }
        }
        if now >= next_line {
            next_line = now + interval_ns;
            if !args.quiet {
                eprintln!(
                    "{}",
                    status_line(
                        &info,
                        &last_state,
                        &last_tel,
                        &plant_stats,
                        &ctrl_stats,
                        states.lost,
                        now,
                        last_state_rx,
                        last_torque_rx
                    )
                );
            }
        }
        // Poll often enough that the queues (1024 deep) never overflow at loop rates
        // of up to ~500 kHz (2 ms × 500 kHz = 1000); sleeping keeps the monitor off the loop's cores.
        std::thread::sleep(Duration::from_millis(2));
    }

    let report = MonitorReport {
        states_received: states.received,
        torques_received: torques,
        telemetry_received: telem.received,
        // Telemetry seq gaps are states the controller skipped, not samples we lost.
        lost_samples: states.lost,
    };
    eprintln!(
        "monitor: done: {} states, {} torques, {} telemetry received, {} lost",
        report.states_received,
        report.torques_received,
        report.telemetry_received,
        report.lost_samples
    );
    if let Some(path) = &common.report {
        write_json(path, &report)
            .map_err(|e| HiloError::Io(format!("{}: cannot write report: {e}", path.display())))?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn status_line(
    info: &Option<PlantInfoMsg>,
    state: &Option<StateMsg>,
    tel: &Option<TelemetryMsg>,
    plant: &Option<StatsMsg>,
    ctrl: &Option<StatsMsg>,
    lost: u64,
    now: u64,
    last_state_rx: u64,
    last_torque_rx: u64,
) -> String {
    let Some(s) = state else {
        return "monitor: waiting for the plant …".into();
    };
    let planned = info.map(|i| i.planned_cycles).unwrap_or(0);
    let robot = info.map(|i| get_str(&i.robot)).unwrap_or_default();
    let (cycles, misses, fb, rtt) = match plant {
        Some(p) => (
            p.cycles,
            p.deadline_misses,
            p.fallback_cycles,
            Summary::from(p.hist[stat::ROUND_TRIP]),
        ),
        None => (s.seq, 0, 0, Summary::default()),
    };
    let comp = ctrl
        .map(|c| Summary::from(c.hist[stat::COMPUTE]))
        .unwrap_or_default();
    let err = tel
        .map(|t| t.joint_err.iter().map(|e| e * e).sum::<f64>().sqrt())
        .unwrap_or(f64::NAN);
    let age = |t: u64| {
        if t == 0 {
            "never".to_string()
        } else {
            format!("{}", fmt_ns(now.saturating_sub(t)))
        }
    };
    format!(
        "{robot} t={:.2}s cycles={cycles}{} misses={misses} fallback={fb}{} rtt p50/p99={}/{} compute p50/p99={}/{} |e|={err:.2e} rad lost={lost} (plant seen {} ago, controller {} ago)",
        s.t_sim,
        if planned > 0 { format!("/{planned}") } else { String::new() },
        if s.flags & flags::FALLBACK != 0 { " [FALLBACK]" } else { "" },
        fmt_ns(rtt.p50),
        fmt_ns(rtt.p99),
        fmt_ns(comp.p50),
        fmt_ns(comp.p99),
        age(last_state_rx),
        age(last_torque_rx),
    )
}
