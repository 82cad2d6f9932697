//! `hilo run`: start the three roles as separate processes, supervise them, forward
//! SIGINT/SIGTERM, stop everyone when one dies (saying which and why), and write the
//! run summary from the roles' reports.

use std::io::IsTerminal;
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
    /// Run a task-space law with its sub-task off (Ψ = 0). The manipulability
    /// experiment (`compare_without_subtask`) does this itself for its second run.
    #[arg(long)]
    pub no_subtask: bool,
    /// Record every message to this MCAP file (the monitor does; lossless in lockstep).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Write HdrHistogram interval logs of round trip and compute here (the monitor does).
    #[arg(long, value_name = "FILE")]
    pub hlog: Option<PathBuf>,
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

fn spawn(
    exe: &Path,
    name: &'static str,
    args: &[String],
    report: PathBuf,
    stderr_to: Option<&Path>,
) -> Result<Role> {
    let mut cmd = Command::new(exe);
    cmd.arg(name)
        .args(args)
        .arg(format!("--report={}", report.display()));
    if let Some(p) = stderr_to {
        // The live terminal view owns the screen: the other roles' messages go to a
        // file that is printed after the run.
        let f =
            std::fs::File::create(p).map_err(|e| HiloError::Io(format!("{}: {e}", p.display())))?;
        cmd.stderr(f);
    }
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

fn read_report<T: serde::de::DeserializeOwned>(p: &Path) -> std::result::Result<T, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// A role's report the summary cannot do without; if it is missing or unreadable the
/// run fails (unless it was interrupted, or failed already) and its figures stay zero.
fn required_report<T: serde::de::DeserializeOwned + Default>(
    role: &Role,
    failure: &mut Option<String>,
    interrupted: bool,
) -> T {
    match read_report(&role.report) {
        Ok(r) => r,
        Err(e) => {
            if failure.is_none() && !interrupted {
                *failure = Some(format!("no usable {} report ({e})", role.name));
            }
            T::default()
        }
    }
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
    sc.notes.iter().for_each(|n| eprintln!("{n}"));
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
    if args.no_monitor && (args.record.is_some() || args.hlog.is_some()) {
        return Err(HiloError::Usage(
            "--record and --hlog need the monitor (drop --no-monitor)".into(),
        ));
    }
    // Without --headless the monitor shows the live view on this terminal (it falls
    // back to status lines itself when there is no TTY).
    let tui = !args.headless && !args.no_monitor && std::io::stdout().is_terminal();
    let log_of = |name: &str| dir.join(format!("{name}.log"));
    // The monitor starts first and subscribes before the plant publishes anything, so
    // a recording holds every cycle from 0.
    let monitor = if args.no_monitor {
        None
    } else {
        let ready = dir.join("monitor.ready");
        let mut margs = base.clone();
        margs.push(format!("--ready-file={}", ready.display()));
        if args.headless {
            margs.push("--headless".into());
        } else {
            margs.push("--stop-parent-on-quit".into());
        }
        if let Some(p) = &args.record {
            margs.push(format!("--record={}", p.display()));
        }
        if let Some(p) = &args.hlog {
            margs.push(format!("--hlog={}", p.display()));
        }
        let mut m = spawn(&exe, "monitor", &margs, dir.join("monitor.json"), None)?;
        let until = Instant::now() + Duration::from_secs(15);
        while !ready.exists() {
            if let Ok(Some(s)) = m.child.try_wait() {
                let _ = std::fs::remove_dir_all(&dir);
                return Err(HiloError::Io(format!(
                    "monitor {} before it was ready",
                    describe(&s)
                )));
            }
            if Instant::now() > until || signals::stop_requested() {
                eprintln!("hilo: the monitor is slow to subscribe; starting the loop anyway");
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Some(m)
    };
    let mut roles = Vec::new();
    roles.push(spawn(
        &exe,
        "plant",
        &with(if args.pin { &["--cpu=1"] } else { &[] }),
        dir.join("plant.json"),
        tui.then(|| log_of("plant")).as_deref(),
    )?);
    roles.push(spawn(
        &exe,
        "controller",
        &with(match (args.pin, args.no_subtask) {
            (false, false) => &[],
            (true, false) => &["--cpu=0"],
            (false, true) => &["--no-subtask"],
            (true, true) => &["--cpu=0", "--no-subtask"],
        }),
        dir.join("controller.json"),
        tui.then(|| log_of("controller")).as_deref(),
    )?);
    roles.extend(monitor);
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

    // The figures come from the roles' reports: a run whose plant or controller report
    // cannot be read has no figures, and must not pass its [expect] table on zeros.
    let plant: PlantReport = required_report(&roles[0], &mut failure, interrupted);
    let ctrl: ControllerReport = required_report(&roles[1], &mut failure, interrupted);
    // A monitor that was quit or killed leaves no report: its counts are only missing.
    let mon: MonitorReport = roles
        .get(2)
        .and_then(|r| read_report(&r.report).ok())
        .unwrap_or_default();
    if tui {
        for name in ["plant", "controller"] {
            if let Ok(text) = std::fs::read_to_string(log_of(name)) {
                eprint!("{text}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);

    let mut plant = plant.for_summary(
        t_start.elapsed().as_secs_f64(),
        interrupted,
        ctrl.compute_ns,
    );
    // The run's settings, also when the plant left no report.
    plant.mode = if sc.run.lockstep { "lockstep" } else { "paced" }.into();
    plant.rate_hz = sc.run.rate_hz;
    let mut summary = RunSummary {
        scenario: sc.name.clone(),
        robot: sc.robot.kind().as_str().to_string(),
        controller: sc.controller.kind().as_str().to_string(),
        wait: args.wait.as_str().into(),
        session: common.session.clone(),
        duration_s: sc.run.duration_s,
        plant,
        lost_samples: mon.lost_samples,
        tracking: ctrl.tracking,
        estimates: ctrl.estimates,
        failure: failure.clone(),
        manipulability: shared::report::Manipulability {
            mean: ctrl.manipulability_mean,
            ..Default::default()
        },
        update_errors: ctrl.update_errors,
        expectations: Vec::new(),
        redundancy: Default::default(),
    };
    // The eq. 4 objective aᵀq at the end (from the plant's final q).
    let objective = |q: &[f64; 4]| match &sc.controller {
        shared::scenario::ControllerConfig::AdaptiveTask(a) => match a.subtask() {
            shared::scenario::SubTask::Linear { a, .. } => {
                Some(a.iter().zip(q).map(|(a, q)| a * q).sum::<f64>())
            }
            _ => None,
        },
        _ => None,
    };
    if !args.no_subtask {
        summary.redundancy.subtask_objective_with = objective(&summary.plant.final_q);
    }
    if sc.run.compare_without_subtask && !args.no_subtask && failure.is_none() {
        match compare_without_subtask(args, &common.session) {
            Ok((mean, q_end)) => {
                summary.redundancy.subtask_objective_without = objective(&q_end);
                summary.manipulability.mean_with_subtask = Some(summary.manipulability.mean);
                summary.manipulability.mean_without_subtask = Some(mean);
            }
            Err(e) => {
                failure = Some(format!("the comparison run without the sub-task: {e}"));
                summary.failure = failure.clone();
            }
        }
    }
    print_summary(&summary);
    // The scenario's [expect] table: each check printed with its measured value.
    // The Ψ = 0 comparison run of the manipulability experiment is judged by its parent.
    // The bounds describe the scenario as written: a run shortened or re-rated on the
    // command line is not judged by them.
    let failed_expectations = if args.no_subtask {
        0
    } else if args.duration.is_some() || args.rate.is_some() {
        if !sc.expect.is_empty() {
            println!("  expectations: not checked (--duration/--rate override the scenario)");
        }
        0
    } else {
        check_expectations(&sc, &mut summary)
    };
    if let Some(p) = &args.summary {
        write_json(p, &summary)
            .map_err(|e| HiloError::Io(format!("{}: cannot write summary: {e}", p.display())))?;
    }
    if let Some(f) = failure {
        eprintln!("hilo: run failed: {f}");
        return Ok(1);
    }
    if failed_expectations > 0 {
        eprintln!("hilo: {failed_expectations} expectation(s) failed");
        return Ok(EXIT_EXPECTATION_FAILED);
    }
    Ok(0)
}

/// Exit code of a run that completed but missed one of its `[expect]` bounds.
pub const EXIT_EXPECTATION_FAILED: i32 = 3;

/// Evaluate the scenario's expectations against the summary; returns how many failed.
fn check_expectations(sc: &shared::scenario::Scenario, summary: &mut RunSummary) -> usize {
    if sc.expect.is_empty() {
        return 0;
    }
    if summary.plant.interrupted {
        // A stopped run did not do what the scenario describes: nothing to judge.
        println!("  expectations: not checked (the run was interrupted)");
        return 0;
    }
    let value = serde_json::to_value(&*summary).unwrap_or_default();
    let outcomes: Vec<_> = sc.expect.iter().map(|e| e.check(&value)).collect();
    println!("  expectations:");
    for o in &outcomes {
        let measured = o
            .measured
            .map(|m| format!("{m:.6e}"))
            .unwrap_or_else(|| "n/a".into());
        let why = o
            .error
            .as_deref()
            .map(|e| format!(" ({e})"))
            .unwrap_or_default();
        println!(
            "    {} {}   measured {measured}{why}",
            if o.pass { "PASS" } else { "FAIL" },
            o.expectation
        );
    }
    let failed = outcomes.iter().filter(|o| !o.pass).count();
    summary.expectations = outcomes;
    failed
}

/// The manipulability experiment's second run: the same scenario with Ψ = 0, in its
/// own session; returns its mean manipulability and final q.
fn compare_without_subtask(args: &RunArgs, session: &str) -> Result<(f64, [f64; 4])> {
    // Not the run's own folder name pattern (hilo-<session>-<pid>): that one is removed
    // by the run itself.
    let dir = std::env::temp_dir().join(format!("hilo-compare-{session}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| HiloError::Io(format!("{}: {e}", dir.display())))?;
    let path = dir.join("summary.json");
    let second = RunArgs {
        // Session names have at most 32 characters.
        session: format!("{}-nosub", &session[..session.len().min(26)]),
        no_subtask: true,
        summary: Some(path.clone()),
        record: None,
        hlog: None,
        ..args.clone()
    };
    eprintln!(
        "hilo: comparison run with the sub-task off (Ψ = 0), session `{}`",
        second.session
    );
    let code = run_inner(&second)?;
    let s: Option<RunSummary> = read_report(&path).ok();
    let _ = std::fs::remove_dir_all(&dir);
    match s {
        Some(s) if code == 0 => Ok((s.manipulability.mean, s.plant.final_q)),
        Some(s) => Err(HiloError::Io(
            s.failure.unwrap_or_else(|| format!("exit code {code}")),
        )),
        None => Err(HiloError::Io("wrote no summary".into())),
    }
}

fn print_summary(s: &RunSummary) {
    let p = &s.plant;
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
        p.mode,
        s.wait,
        p.rate_hz,
        p.cycles,
        p.wall_s,
        p.deadline_misses,
        p.fallback_cycles,
        s.lost_samples,
        p.stalls,
        fmt_ns(p.steal_ns)
    );
    row("round trip", &p.round_trip_ns);
    row("transport out", &p.transport_out_ns);
    row("compute", &p.compute_ns);
    row("transport back", &p.transport_back_ns);
    if p.mode == "paced" {
        row("wake latency", &p.wake_latency_ns);
        row("period jitter", &p.period_jitter_ns);
    }
    // NaN: the law has no joint reference (task-space laws): "–", not a number.
    let absent = |v: f64| {
        if v.is_nan() {
            "–".to_string()
        } else {
            format!("{v:.3e}")
        }
    };
    println!(
        "  tracking (last {:.1} s): joint RMS {} rad, max {} rad; task RMS {:.3e} m, final {:.3e} m",
        s.tracking.window_s, absent(s.tracking.rms_joint_rad), absent(s.tracking.max_joint_rad), s.tracking.rms_task_m, s.tracking.final_task_m
    );
    if !s.estimates.theta_hat_final.is_empty() {
        println!(
            "  estimates: mean ‖dΘ̂/dt‖ {:.3e} (first s) → {:.3e} (last s); ‖Θ̂ − Θ‖/‖Θ‖ {:.3} at the end",
            s.estimates.theta_hat_dot_norm_first_s,
            s.estimates.theta_hat_dot_norm_last_s,
            s.estimates.rel_err_final
        );
        if let (Some(rise), Some(v0)) =
            (s.estimates.lyapunov_max_rise, s.estimates.lyapunov_initial)
        {
            println!("  Lyapunov: V(0) {v0:.4e}, largest relative rise {rise:.3e}");
        }
    }
    if let (Some(w), Some(w0)) = (
        s.manipulability.mean_with_subtask,
        s.manipulability.mean_without_subtask,
    ) {
        println!(
            "  manipulability: mean {w:.3} with the sub-task, {w0:.3} without (×{:.2})",
            w / w0
        );
    }
    if s.update_errors > 0 {
        println!(
            "  controller refused {} state(s) (non-finite or singular); the plant's fallback covered them",
            s.update_errors
        );
    }
}
