//! `hilo run`: start the three roles as separate processes, supervise them, forward
//! SIGINT/SIGTERM, stop everyone when one dies (saying which and why), and write the
//! run summary from the roles' reports.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

use shared::args::{CommonArgs, WaitMode};
use shared::error::{HiloError, Result};
use shared::histogram::fmt_ns;
use shared::report::{write_json, ControllerReport, MonitorReport, PlantReport, RunSummary};
use shared::session::{cleanup_dead_nodes, session_config};
use shared::signals;

#[derive(clap::Args, Debug, Clone, Default)]
pub struct RunArgs {
    /// Scenario file (TOML). Default: the built-in `fl-pd` scenario (scenarios/fl-pd.toml).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    /// Override the scenario's run length, s.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Status lines instead of the live terminal view.
    #[arg(long)]
    pub headless: bool,
    /// No pacing: the plant waits for each torque (deterministic; cycles/s is the throughput).
    #[arg(long)]
    pub lockstep: bool,
    /// Override the scenario's loop rate, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Session name (separate iceoryx2 prefix): loops in different sessions never meet.
    #[arg(long, default_value = "default")]
    pub session: String,
    /// Write the run summary JSON here.
    #[arg(long, value_name = "PATH")]
    pub summary: Option<PathBuf>,
    /// How plant and controller wait for each other's message.
    #[arg(long, value_enum, default_value_t = WaitMode::Event)]
    pub wait: WaitMode,
    /// Pin the plant to CPU 1 and the controller to CPU 0.
    #[arg(long)]
    pub pin: bool,
    /// SCHED_FIFO priority for plant and controller (where permitted).
    #[arg(long, value_name = "PRIO")]
    pub fifo: Option<i32>,
    /// mlockall in plant and controller.
    #[arg(long)]
    pub mlock: bool,
    /// Do not start a monitor.
    #[arg(long)]
    pub no_monitor: bool,
}

impl RunArgs {
    fn common(&self) -> CommonArgs {
        CommonArgs {
            scenario: self.scenario.clone(),
            session: if self.session.is_empty() {
                "default".into()
            } else {
                self.session.clone()
            },
            duration: self.duration,
            rate: self.rate,
            lockstep: self.lockstep,
            wait: self.wait,
            cpu: None,
            fifo: self.fifo,
            mlock: self.mlock,
            report: None,
        }
    }
}

struct Role {
    name: &'static str,
    child: Child,
    report: PathBuf,
    status: Option<ExitStatus>,
}

fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("was killed by signal {s} ({})", signal_name(s)),
        _ => "ended".into(),
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        _ => "signal",
    }
}

fn spawn(exe: &Path, name: &'static str, args: &[String], report: PathBuf) -> Result<Role> {
    let mut cmd = Command::new(exe);
    cmd.arg(name)
        .args(args)
        .arg(format!("--report={}", report.display()));
    // SAFETY: prctl is async-signal-safe; it only asks the kernel to SIGTERM the child
    // if the launcher dies, so no role outlives a killed launcher.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let child = cmd
        .spawn()
        .map_err(|e| HiloError::Io(format!("cannot start {name}: {e}")))?;
    Ok(Role {
        name,
        child,
        report,
        status: None,
    })
}

fn signal_child(r: &Role, sig: i32) {
    if r.status.is_none() {
        // SAFETY: kill on our own child's pid.
        unsafe { libc::kill(r.child.id() as i32, sig) };
    }
}

fn poll(roles: &mut [Role]) {
    for r in roles.iter_mut() {
        if r.status.is_none() {
            if let Ok(Some(s)) = r.child.try_wait() {
                r.status = Some(s);
            }
        }
    }
}

/// SIGTERM the roles still running, wait up to `grace`, then SIGKILL.
fn stop_all(roles: &mut [Role], grace: Duration) {
    for r in roles.iter() {
        signal_child(r, libc::SIGTERM);
    }
    let until = Instant::now() + grace;
    while Instant::now() < until {
        poll(roles);
        if roles.iter().all(|r| r.status.is_some()) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    for r in roles.iter_mut() {
        if r.status.is_none() {
            signal_child(r, libc::SIGKILL);
            r.status = r.child.wait().ok();
        }
    }
}

fn read_report<T: serde::de::DeserializeOwned + Default>(p: &Path) -> Option<T> {
    let text = std::fs::read_to_string(p).ok()?;
    serde_json::from_str(&text).ok()
}

pub fn run(args: &RunArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hilo: error: {e}");
            e.exit_code()
        }
    }
}

fn run_inner(args: &RunArgs) -> Result<i32> {
    let common = args.common();
    // Validate everything before any process starts.
    let sc = common.load_scenario()?;
    let cfg = session_config(&common.session)?;
    let cleaned = cleanup_dead_nodes(&cfg);
    if cleaned.dead_removed > 0 {
        eprintln!(
            "hilo: session `{}`: removed stale resources of {} dead node(s)",
            common.session, cleaned.dead_removed
        );
    }
    if cleaned.alive > 0 {
        return Err(HiloError::Usage(format!(
            "session `{}` is in use by {} live hilo process(es); stop them or pick another --session",
            common.session, cleaned.alive
        )));
    }
    signals::install();

    let exe = std::env::current_exe()
        .map_err(|e| HiloError::Io(format!("cannot find own executable: {e}")))?;
    let dir = std::env::temp_dir().join(format!("hilo-{}-{}", common.session, std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| HiloError::Io(format!("{}: {e}", dir.display())))?;
    let base = common.to_args();
    let with = |extra: &[&str]| -> Vec<String> {
        let mut v = base.clone();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    if !args.headless {
        eprintln!(
            "hilo: the live terminal view is not built yet; showing status lines (as --headless)"
        );
    }
    let mut roles = Vec::new();
    roles.push(spawn(
        &exe,
        "plant",
        &with(if args.pin { &["--cpu=1"] } else { &[] }),
        dir.join("plant.json"),
    )?);
    roles.push(spawn(
        &exe,
        "controller",
        &with(if args.pin { &["--cpu=0"] } else { &[] }),
        dir.join("controller.json"),
    )?);
    if !args.no_monitor {
        roles.push(spawn(&exe, "monitor", &base, dir.join("monitor.json"))?);
    }
    let t_start = Instant::now();

    // Supervise.
    let mut failure: Option<String> = None;
    let mut interrupted = false;
    let mut clean_exit_since: Option<Instant> = None;
    loop {
        std::thread::sleep(Duration::from_millis(10));
        poll(&mut roles);
        if signals::stop_requested() {
            interrupted = true;
            eprintln!("hilo: stopping (signal {})", signals::last_signal());
            stop_all(&mut roles, Duration::from_secs(5));
            break;
        }
        let plant_done = roles[0].status;
        if let Some(s) = plant_done {
            if !s.success() {
                failure = Some(format!("plant {}", describe(&s)));
                stop_all(&mut roles, Duration::from_secs(3));
                break;
            }
            // The plant finished its run: the others see its final state and exit.
            let until = Instant::now() + Duration::from_secs(3);
            while Instant::now() < until && roles.iter().any(|r| r.status.is_none()) {
                std::thread::sleep(Duration::from_millis(10));
                poll(&mut roles);
            }
            stop_all(&mut roles, Duration::from_secs(2));
            for r in &roles[1..] {
                if let Some(s) = r.status {
                    if !s.success() && failure.is_none() && s.signal() != Some(libc::SIGTERM) {
                        failure = Some(format!("{} {}", r.name, describe(&s)));
                    }
                }
            }
            break;
        }
        // A role that exits cleanly has seen the plant's final state; the plant is
        // about to exit too. Any other early exit is a death.
        if clean_exit_since.is_none() && roles[1..].iter().any(|r| r.status.is_some()) {
            clean_exit_since = Some(Instant::now());
        }
        let waited_too_long =
            clean_exit_since.is_some_and(|t| t.elapsed() > Duration::from_secs(5));
        let early = roles[1..].iter().find(|r| match r.status {
            Some(s) => !s.success() || waited_too_long,
            None => false,
        });
        if let Some(r) = early {
            let s = r.status.expect("checked");
            failure = Some(format!(
                "{} {} before the plant finished",
                r.name,
                describe(&s)
            ));
            eprintln!(
                "hilo: {}: stopping the others",
                failure.as_deref().unwrap_or("")
            );
            stop_all(&mut roles, Duration::from_secs(3));
            break;
        }
    }
    // Whatever happened, leave the session clean for the next run.
    let _ = cleanup_dead_nodes(&cfg);

    let plant: PlantReport = read_report(&roles[0].report).unwrap_or_default();
    let ctrl: ControllerReport = read_report(&roles[1].report).unwrap_or_default();
    let mon: MonitorReport = roles
        .get(2)
        .and_then(|r| read_report(&r.report))
        .unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);

    let summary = RunSummary {
        scenario: sc.name.clone(),
        robot: sc.robot.kind().as_str().to_string(),
        controller: sc.controller.kind.as_str().to_string(),
        mode: if sc.run.lockstep {
            "lockstep".into()
        } else {
            "paced".into()
        },
        wait: args.wait.as_str().into(),
        session: common.session.clone(),
        rate_hz: sc.run.rate_hz,
        duration_s: sc.run.duration_s,
        cycles: plant.cycles,
        answered_cycles: plant.answered_cycles,
        deadline_misses: plant.deadline_misses,
        fallback_cycles: plant.fallback_cycles,
        rejected_torques: plant.rejected_torques,
        stale_torques: plant.stale_torques,
        duplicate_torques: plant.duplicate_torques,
        lost_samples: mon.lost_samples,
        stalls: plant.stalls,
        steal_ns: plant.steal_ns,
        wall_s: t_start.elapsed().as_secs_f64(),
        round_trip_ns: plant.round_trip_ns,
        transport_out_ns: plant.transport_out_ns,
        compute_ns: if ctrl.compute_ns.count > 0 {
            ctrl.compute_ns
        } else {
            plant.compute_ns
        },
        transport_back_ns: plant.transport_back_ns,
        wake_latency_ns: plant.wake_latency_ns,
        period_jitter_ns: plant.period_jitter_ns,
        tracking: ctrl.tracking,
        estimates: ctrl.estimates,
        final_q: plant.final_q,
        interrupted,
        failure: failure.clone(),
    };
    print_summary(&summary);
    if let Some(p) = &args.summary {
        write_json(p, &summary)
            .map_err(|e| HiloError::Io(format!("{}: cannot write summary: {e}", p.display())))?;
    }
    if let Some(f) = failure {
        eprintln!("hilo: run failed: {f}");
        return Ok(1);
    }
    Ok(0)
}

fn print_summary(s: &RunSummary) {
    let row = |name: &str, h: &shared::histogram::Summary| {
        println!(
            "  {name:<16} p50 {:>9}  p99 {:>9}  p99.9 {:>9}  max {:>9}  (n={})",
            fmt_ns(h.p50),
            fmt_ns(h.p99),
            fmt_ns(h.p999),
            fmt_ns(h.max),
            h.count
        )
    };
    println!(
        "hilo: {} ({} on {}, {} {}, {} Hz): {} cycles in {:.2} s, {} deadline misses, {} fallback cycles, {} lost samples, {} stalls, steal {}",
        s.scenario,
        s.controller,
        s.robot,
        s.mode,
        s.wait,
        s.rate_hz,
        s.cycles,
        s.wall_s,
        s.deadline_misses,
        s.fallback_cycles,
        s.lost_samples,
        s.stalls,
        fmt_ns(s.steal_ns)
    );
    row("round trip", &s.round_trip_ns);
    row("transport out", &s.transport_out_ns);
    row("compute", &s.compute_ns);
    row("transport back", &s.transport_back_ns);
    if s.mode == "paced" {
        row("wake latency", &s.wake_latency_ns);
        row("period jitter", &s.period_jitter_ns);
    }
    println!(
        "  tracking (last {:.1} s): joint RMS {:.3e} rad, max {:.3e} rad; task RMS {:.3e} m, final {:.3e} m",
        s.tracking.window_s, s.tracking.rms_joint_rad, s.tracking.max_joint_rad, s.tracking.rms_task_m, s.tracking.final_task_m
    );
}
