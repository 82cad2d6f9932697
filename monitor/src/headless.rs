//! Headless monitor: one status line per interval on stderr.

use hilo_wire::messages::{get_str, stat};
use shared::clock::now_ns;
use shared::error::Result;
use shared::histogram::{fmt_ns, Summary};
use shared::signals;

use crate::app::MonitorArgs;
use crate::live::Live;
use crate::model::{Liveness, Model};

/// Poll and print until the plant's final state (unless `--stay`) or a signal.
pub fn watch(live: &mut Live, args: &MonitorArgs) -> Result<()> {
    let interval_ns = (args.interval * 1e9) as u64;
    let mut next_line = now_ns() + interval_ns;
    let cfg = hilo_wire::session::session_config(&args.common.session)?;
    let mut peers = PeerWatch::default();
    while !signals::stop_requested() {
        live.poll()?;
        if live.model.finished && !args.stay {
            break;
        }
        let now = now_ns();
        if peers.plant_gone(&live.model, now, &cfg) && !(args.wait_for_plant || args.stay) {
            return Err(hilo_wire::WireError::PeerGone {
                session: args.common.session.clone(),
                role: "plant",
            }
            .into());
        }
        peers.controller_silence(&live.model, now);
        if now >= next_line {
            next_line = now + interval_ns;
            if !args.quiet {
                shared::say!("{}", status_line(&live.model, now));
            }
        }
        std::thread::sleep(live.poll_period());
    }
    Ok(())
}

/// Silence this long from a peer that spoke before means it is gone or stuck.
const SILENT_NS: u64 = 2_000_000_000;

/// Notices dead peers (iceoryx2 tells nobody: silence and the node list do) and says
/// so once per episode.
#[derive(Default)]
struct PeerWatch {
    plant_reported: bool,
    controller_reported: bool,
}

impl PeerWatch {
    /// True (once per episode) when the plant has been silent and its node is gone.
    fn plant_gone(&mut self, m: &Model, now: u64, cfg: &iceoryx2::config::Config) -> bool {
        let silent =
            m.last_state_rx != 0 && !m.finished && now.saturating_sub(m.last_state_rx) > SILENT_NS;
        if !silent {
            self.plant_reported = false;
            return false;
        }
        if self.plant_reported || hilo_wire::session::role_alive(cfg, "plant") {
            return false;
        }
        self.plant_reported = true;
        shared::say!(
            "monitor: the plant is gone (no state for {} s, no live plant node)",
            SILENT_NS / 1_000_000_000
        );
        true
    }

    fn controller_silence(&mut self, m: &Model, now: u64) {
        let silent = m.last_torque_rx != 0
            && !m.finished
            && now.saturating_sub(m.last_torque_rx) > SILENT_NS;
        if silent && !self.controller_reported {
            shared::say!(
                "monitor: no torque from a controller for {} s (controller gone or stuck)",
                SILENT_NS / 1_000_000_000
            );
        } else if !silent && self.controller_reported {
            shared::say!("monitor: a controller answers again");
        }
        self.controller_reported = silent;
    }
}

pub fn age(l: Liveness) -> String {
    match l {
        Liveness::NotSeen => "never".into(),
        Liveness::Alive(a) | Liveness::Stale(a) => fmt_ns(a),
        Liveness::Finished => "finished".into(),
    }
}

pub fn status_line(m: &Model, now: u64) -> String {
    let Some(s) = &m.state else {
        return "monitor: waiting for the plant …".into();
    };
    let robot = m.info.map(|i| get_str(&i.robot)).unwrap_or_default();
    let (done, planned) = m.progress();
    let rtt = match m.plant_stats {
        Some(p) => Summary::from(p.hist[stat::ROUND_TRIP]),
        None => m.round_trip.cum.summary(),
    };
    let comp = m
        .ctrl_stats
        .map(|c| Summary::from(c.hist[stat::COMPUTE]))
        .unwrap_or_else(|| m.compute.cum.summary());
    // No telemetry yet, or NaN (the law has no joint reference): "–".
    let err = m
        .tel
        .map(|t| t.joint_err().iter().map(|e| e * e).sum::<f64>().sqrt())
        .filter(|e| !e.is_nan())
        .map_or_else(|| "–".to_string(), |e| format!("{e:.2e}"));
    format!(
        "{robot} t={:.2}s cycles={done}{} misses={} fallback={}{} rtt p50/p99={}/{} compute p50/p99={}/{} |e|={err} rad lost={} (plant seen {} ago, controller {} ago)",
        s.t_sim,
        if planned > 0 { format!("/{planned}") } else { String::new() },
        m.misses(),
        m.fallback_cycles(),
        match m.fallback_state() {
            "normal" | "-" => String::new(),
            f => format!(" [{f}]"),
        },
        fmt_ns(rtt.p50),
        fmt_ns(rtt.p99),
        fmt_ns(comp.p50),
        fmt_ns(comp.p99),
        m.lost(),
        age(m.plant_liveness(now)),
        age(m.controller_liveness(now)),
    )
}
