//! `hilo monitor [--session S]`: join the session, then show the live terminal view
//! (on a terminal) or print status lines (`--headless`, or no TTY), record and log
//! while doing so, and write the report at exit.

use std::io::IsTerminal;
use std::path::PathBuf;

use hilo_cli::args::CommonArgs;
use shared::error::{HiloError, Result};
use shared::report::write_json;
use shared::signals;

use crate::live::{Feed, Live, Outputs};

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
    /// When the plant dies or goes silent, keep waiting for a new one instead of exiting.
    #[arg(long)]
    pub wait_for_plant: bool,
    /// Status lines instead of the live terminal view (also the case without a TTY).
    #[arg(long)]
    pub headless: bool,
    /// Record every message to this MCAP file (JSON channels; gaps on `/gap`).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Write HdrHistogram interval logs (round trip, compute; one interval a second).
    #[arg(long, value_name = "FILE")]
    pub hlog: Option<PathBuf>,
    /// Where the loop's messages come from: `tap` (the plant's monitor feed, batched off
    /// the hot path: any number of monitors leave the loop alone) or `direct` (subscribe
    /// to the loop's own services: each monitor costs every send ~70 ns; for comparisons;
    /// they have room for 8 subscribers, more with HILO_LOOP_SUBSCRIBERS=N set for every
    /// process of the session).
    #[arg(long, value_enum, default_value_t = Feed::Tap)]
    pub feed: Feed,
    /// Niceness (0–19). A monitor is an observer: when it competes with the loop's
    /// processes for a CPU (spinning loops, 2 cores) it should wait, not preempt them.
    /// It loses samples instead (counted); on an idle CPU it runs as fast as ever.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(0..=19))]
    pub nice: i32,
    /// Serve a live Foxglove view (WebSocket) at ADDR: `HOST:PORT` or `PORT` (default
    /// 127.0.0.1:8765; loopback unless ADDR says otherwise). The recording's channels
    /// (decimated to 50 Hz), latency percentiles, estimates and the arm in 3-D.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    pub foxglove: Option<String>,
    /// Watch a loop on another machine through its bridge (`hilo bridge zenoh` there):
    /// `tcp/HOST:PORT`. Everything else works as for a local session (--session is
    /// then not used: a private local session carries the bridge's feed).
    #[arg(long, value_name = "ENDPOINT")]
    pub zenoh: Option<String>,
    /// Create this file once subscribed (used by `hilo run`).
    #[arg(long, value_name = "PATH", hide = true)]
    pub ready_file: Option<PathBuf>,
    /// How the controller of the recorded run was started, for the recording's
    /// metadata (`hilo.run` key `controller`). Default: the scenario's built-in law.
    #[arg(long, value_name = "TEXT")]
    pub controller_desc: Option<String>,
    /// On `q`, ask the parent process (the `hilo run` that started us) to stop the run.
    #[arg(long, hide = true)]
    pub stop_parent_on_quit: bool,
}

impl MonitorArgs {
    fn outputs(&self, sc: &shared::scenario::Scenario) -> Result<Outputs> {
        let run_metadata = match &self.record {
            Some(_) => Some(crate::meta::run_metadata(
                &self.common,
                sc,
                self.controller_desc.as_deref(),
            )?),
            None => None,
        };
        let foxglove = match &self.foxglove {
            Some(a) => Some((
                hilo_foxglove::parse_addr(a).map_err(|e| HiloError::Usage(e.to_string()))?,
                Box::new(sc.clone()),
            )),
            None => None,
        };
        Ok(Outputs {
            foxglove,
            record: self.record.clone(),
            hlog: self.hlog.clone(),
            ready_file: self.ready_file.clone(),
            feed: self.feed,
            run_metadata,
        })
    }
}

pub fn run(args: &MonitorArgs) -> Result<()> {
    let Some(endpoint) = &args.zenoh else {
        return run_session(args);
    };
    crate::remote::check_endpoint(endpoint)?;
    signals::install();
    // Dropped after the monitor below has left its session: the mirror stops, and the
    // private session's files go.
    let mirror = crate::remote::Mirror::start(endpoint)?;
    let mut local = args.clone();
    local.common.session = mirror.session.clone();
    local.zenoh = None;
    run_session(&local)
}

/// The monitor proper, on a session of this machine.
fn run_session(args: &MonitorArgs) -> Result<()> {
    let common = &args.common;
    let cpu = shared::cpu::CpuMeter::start();
    // The scenario validates the options the launcher forwards and describes the run
    // in a recording's metadata.
    let sc = common.load_scenario()?;
    if !(args.interval.is_finite() && args.interval > 0.0) {
        return Err(HiloError::Usage(format!(
            "--interval {}: must be > 0",
            args.interval
        )));
    }
    signals::install();
    // Before any other thread starts, so they all inherit it.
    if let Err(e) = shared::realtime::set_nice(args.nice) {
        shared::say!("monitor: warning: {e}");
    }
    let comment = format!(
        "hilo monitor, session `{}`, scenario `{}`",
        common.session, sc.name
    );
    let mut live = Live::open(&common.session, &args.outputs(&sc)?, &comment)?;
    let tty = std::io::stdout().is_terminal() && std::io::stdin().is_terminal();
    if args.headless || !tty {
        crate::headless::watch(&mut live, args)?;
    } else {
        let quit = crate::tui::watch(&mut live, args)?;
        if quit && args.stop_parent_on_quit {
            // SAFETY: kill on our parent's pid (the launcher), which stops the run as Ctrl-C would.
            unsafe { libc::kill(libc::getppid(), libc::SIGTERM) };
        }
    }
    let gaps = live.gaps;
    let recording = live.recording();
    let mut report = live.finish()?;
    report.cpu_pct = cpu.pct();
    shared::say!(
        "monitor: done: {} states, {} torques, {} telemetry received, {} lost{}",
        report.states_received,
        report.torques_received,
        report.telemetry_received,
        report.lost_samples,
        if recording {
            format!(
                "; recorded to {} with {gaps} gap(s)",
                args.record
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default()
            )
        } else {
            String::new()
        }
    );
    if let Some(path) = &common.report {
        write_json(path, &report).map_err(|e| HiloError::file(path, "cannot write report", e))?;
    }
    Ok(())
}
