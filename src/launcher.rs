//! `hilo run`: start the three roles as separate processes, supervise them, forward
//! SIGINT/SIGTERM, stop everyone when one dies (saying which and why), and write the
//! run summary from the roles' reports.

use std::io::IsTerminal;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use hilo_cli::supervise::{describe, poll_all, read_json, stop_all, wait_all, Proc, Sink, Spec};
use hilo_cli::{CommonArgs, WaitMode};
use hilo_wire::session::{cleanup_dead_nodes, session_config};
use shared::error::{HiloError, Result};
use shared::histogram::fmt_ns;
use shared::report::{write_json, ControllerReport, MonitorReport, PlantReport, RunSummary};
use shared::scenario::Scenario;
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
    #[arg(long, value_enum, default_value_t = WaitMode::Hybrid)]
    pub wait: WaitMode,
    /// Hybrid wait: spin at most this long before blocking, µs (adapts below it).
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    pub spin_budget_us: Option<f64>,
    /// Hybrid wait, paced: mean spin before each tick or state the wake-up margin may
    /// cost, µs (default: 2.5 % of the period).
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    pub wake_budget_us: Option<f64>,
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
    /// Serve a live Foxglove view at ADDR (`HOST:PORT` or `PORT`; default
    /// 127.0.0.1:8765): the monitor does; connect with the Foxglove app.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    pub foxglove: Option<String>,
    #[command(flatten)]
    pub zenoh: crate::zenoh_run::ZenohRunArgs,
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
            spin_budget_us: self.spin_budget_us,
            wake_budget_us: self.wake_budget_us,
            cpu: None,
            fifo: self.fifo,
            mlock: self.mlock,
            report: None,
        }
    }
}

/// The roles of one run, in the order the supervisor reads them: the plant first,
/// then the controller, then the monitor if there is one.
struct Roles {
    procs: Vec<Proc>,
}

impl Roles {
    fn plant(&self) -> &Proc {
        &self.procs[0]
    }
    fn controller(&self) -> &Proc {
        &self.procs[1]
    }
    fn monitor(&self) -> Option<&Proc> {
        self.procs.get(2)
    }
}

/// Where a run keeps its roles' reports and logs (removed at the end of the run).
struct RunDir {
    path: PathBuf,
}

impl RunDir {
    fn create(session: &str) -> Result<RunDir> {
        remove_stale_run_dirs(session);
        let path = std::env::temp_dir().join(format!("hilo-{session}-{}", std::process::id()));
        std::fs::create_dir_all(&path).map_err(|e| HiloError::file(&path, "cannot create", e))?;
        Ok(RunDir { path })
    }
    fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }
    fn log_of(&self, role: &str) -> PathBuf {
        self.join(&format!("{role}.log"))
    }
}

/// A launcher killed by SIGKILL never drops its [`RunDir`]: the next run of the same
/// session removes `hilo-<session>-<pid>` folders whose launcher is no longer alive.
fn remove_stale_run_dirs(session: &str) {
    let prefix = format!("hilo-{session}-");
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let is_pid = !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit());
        if is_pid && !std::path::Path::new("/proc").join(pid).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// How one role is started: `hilo <role> <args> --report=<dir>/<role>.json`.
/// The roles stay in the launcher's process group: the monitor's live view must own
/// the terminal's foreground group, and a Ctrl-C (or a test killing the group of
/// `hilo run`) reaches every role at once.
fn role_spec(
    exe: &Path,
    role: &str,
    args: Vec<String>,
    dir: &RunDir,
    stderr: Option<PathBuf>,
) -> Spec {
    let report = dir.join(&format!("{role}.json"));
    let mut all = vec![role.to_string()];
    all.extend(args);
    all.push(format!("--report={}", report.display()));
    let mut spec = Spec::new(role, exe, all);
    spec.own_group = false;
    spec.report = Some(report);
    if let Some(p) = stderr {
        // The live terminal view owns the screen: the other roles' messages go to a
        // file that is printed after the run.
        spec.stderr = Sink::File(p);
    }
    spec
}

/// A scenario's `[controller] command`, started in the controller role with the
/// documented arguments `--session S --wait W [--lockstep] [--duration D] [--rate R]
/// SCENARIO` and the same in `HILO_SESSION`, `HILO_WAIT`, `HILO_LOCKSTEP` (docs/sdk.md);
/// `HILO_REPORT` names the report file a hilo SDK controller writes.
fn command_spec(
    command: &[String],
    common: &CommonArgs,
    scenario_file: &str,
    pin: bool,
    dir: &RunDir,
    stderr: Option<PathBuf>,
) -> Result<Spec> {
    let base = Path::new(scenario_file).parent().unwrap_or(Path::new("."));
    let program = resolve_program(&command[0], base);
    let mut all: Vec<String> = command[1..].to_vec();
    all.push(format!("--session={}", common.session));
    all.push(format!("--wait={}", common.wait.as_str()));
    if common.lockstep {
        all.push("--lockstep".into());
    }
    if let Some(d) = common.duration {
        all.push(format!("--duration={d}"));
    }
    if let Some(r) = common.rate {
        all.push(format!("--rate={r}"));
    }
    let scenario = common
        .scenario
        .as_ref()
        .map_or_else(|| scenario_file.to_string(), |p| p.display().to_string());
    all.push(scenario);
    let report = dir.join("controller.json");
    let mut spec = Spec::new("controller", &program, all);
    // As the built-in role: in hilo's group, so stopping hilo's group stops it too.
    spec.own_group = false;
    spec.report = Some(report.clone());
    spec.env = vec![
        ("HILO_SESSION".into(), common.session.clone()),
        ("HILO_WAIT".into(), common.wait.as_str().into()),
        (
            "HILO_LOCKSTEP".into(),
            if common.lockstep { "1" } else { "0" }.into(),
        ),
        ("HILO_REPORT".into(), report.display().to_string()),
    ];
    if pin {
        spec.env.push(("HILO_CPU".into(), "0".into()));
    }
    if let Some(p) = stderr {
        spec.stderr = Sink::File(p);
    }
    Ok(spec)
}

/// `python`/`python3` → `$HILO_PYTHON` when set; a path with a `/` relative to the
/// scenario's directory; a bare name is left to PATH.
fn resolve_program(word: &str, scenario_dir: &Path) -> PathBuf {
    if word == "python" || word == "python3" {
        if let Some(py) = std::env::var_os("HILO_PYTHON").filter(|v| !v.is_empty()) {
            return PathBuf::from(py);
        }
    }
    let p = Path::new(word);
    if p.is_absolute() || !word.contains('/') {
        p.to_path_buf()
    } else {
        scenario_dir.join(p)
    }
}

/// Clean what dead processes of the session left, and refuse a session in use.
fn claim_session(session: &str) -> Result<iceoryx2::config::Config> {
    let cfg = session_config(session)?;
    let cleaned = cleanup_dead_nodes(&cfg);
    if cleaned.dead_removed > 0 {
        shared::say!(
            "hilo: session `{session}`: removed stale resources of {} dead node(s)",
            cleaned.dead_removed
        );
    }
    if cleaned.alive > 0 {
        return Err(HiloError::Usage(format!(
            "session `{session}` is in use by {} live hilo process(es); stop them or pick another --session",
            cleaned.alive
        )));
    }
    Ok(cfg)
}

/// The monitor's arguments beyond the common ones.
fn monitor_args(args: &RunArgs, base: &[String], ready: &Path) -> Vec<String> {
    let mut margs = base.to_vec();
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
    if let Some(a) = &args.foxglove {
        margs.push(format!("--foxglove={a}"));
    }
    margs
}

/// Start the monitor and wait until it has subscribed, so a recording holds every
/// cycle from 0. A slow monitor only delays the loop by 15 s at most.
fn start_monitor(args: &RunArgs, base: &[String], exe: &Path, dir: &RunDir) -> Result<Proc> {
    let ready = dir.join("monitor.ready");
    let spec = role_spec(exe, "monitor", monitor_args(args, base, &ready), dir, None);
    let mut m = Proc::start(&spec)?;
    let until = Instant::now() + Duration::from_secs(15);
    while !ready.exists() {
        if let Some(s) = m.poll() {
            return Err(HiloError::peer_died(
                "monitor",
                format!("{} before it was ready", describe(&s)),
            ));
        }
        if Instant::now() > until || signals::stop_requested() {
            shared::say!("hilo: the monitor is slow to subscribe; starting the loop anyway");
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(m)
}

/// Start the monitor (first, see [`start_monitor`]), the plant and the controller.
fn start_roles(
    args: &RunArgs,
    sc: &Scenario,
    common: &CommonArgs,
    exe: &Path,
    dir: &RunDir,
    tui: bool,
) -> Result<Roles> {
    let base = common.to_args();
    let monitor = if args.no_monitor {
        None
    } else {
        Some(start_monitor(args, &base, exe, dir)?)
    };
    let with = |extra: &[&str]| -> Vec<String> {
        let mut v = base.clone();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let mut plant_args = with(if args.pin { &["--cpu=1"] } else { &[] });
    let mut controller_args = with(match (args.pin, args.no_subtask) {
        (false, false) => &[],
        (true, false) => &["--cpu=0"],
        (false, true) => &["--no-subtask"],
        (true, true) => &["--cpu=0", "--no-subtask"],
    });
    args.zenoh
        .apply(&common.session, &mut plant_args, &mut controller_args);
    let log = |role: &str| tui.then(|| dir.log_of(role));
    let mut procs = vec![Proc::start(&role_spec(
        exe,
        "plant",
        plant_args,
        dir,
        log("plant"),
    ))?];
    let ctrl_spec = match &sc.controller {
        shared::scenario::ControllerConfig::Command(c) => command_spec(
            &c.command,
            common,
            &sc.file,
            args.pin,
            dir,
            log("controller"),
        )?,
        _ => role_spec(exe, "controller", controller_args, dir, log("controller")),
    };
    procs.push(Proc::start(&ctrl_spec)?);
    procs.extend(monitor);
    Ok(Roles { procs })
}

/// How supervision ended: a failure naming the role and why, or a stop request.
struct Ending {
    failure: Option<String>,
    interrupted: bool,
}

/// Watch the roles until the plant finishes, one of them dies, or a signal asks us
/// to stop; every role has ended when this returns.
fn supervise_roles(roles: &mut Roles) -> Ending {
    let mut clean_exit_since: Option<Instant> = None;
    loop {
        std::thread::sleep(Duration::from_millis(10));
        poll_all(&mut roles.procs);
        if signals::stop_requested() {
            shared::say!("hilo: stopping (signal {})", signals::last_signal());
            stop_all(&mut roles.procs, Duration::from_secs(5));
            return Ending {
                failure: None,
                interrupted: true,
            };
        }
        if let Some(s) = roles.plant().status {
            return plant_finished(roles, s);
        }
        if let Some(failure) = early_exit(roles, &mut clean_exit_since) {
            shared::say!("hilo: {failure}: stopping the others");
            stop_all(&mut roles.procs, Duration::from_secs(3));
            return Ending {
                failure: Some(failure),
                interrupted: false,
            };
        }
    }
}

/// The plant ended. If it finished its run, the others see its final state and exit
/// on their own; a role that then fails (other than by our SIGTERM) fails the run.
fn plant_finished(roles: &mut Roles, status: ExitStatus) -> Ending {
    let failure = if !status.success() {
        stop_all(&mut roles.procs, Duration::from_secs(3));
        Some(format!("plant {}", describe(&status)))
    } else {
        wait_all(&mut roles.procs, Instant::now() + Duration::from_secs(3));
        stop_all(&mut roles.procs, Duration::from_secs(2));
        roles.procs[1..].iter().find_map(|r| {
            let s = r.status?;
            (!s.success() && s.signal() != Some(libc::SIGTERM))
                .then(|| format!("{} {}", r.name, describe(&s)))
        })
    };
    Ending {
        failure,
        interrupted: false,
    }
}

/// A role that exits cleanly has seen the plant's final state, and the plant is about
/// to exit too; one that fails, or whose plant does not follow within 5 s, died.
fn early_exit(roles: &Roles, clean_exit_since: &mut Option<Instant>) -> Option<String> {
    let others = &roles.procs[1..];
    if clean_exit_since.is_none() && others.iter().any(|r| !r.running()) {
        *clean_exit_since = Some(Instant::now());
    }
    let waited_too_long = clean_exit_since.is_some_and(|t| t.elapsed() > Duration::from_secs(5));
    let r = others.iter().find(|r| match r.status {
        Some(s) => !s.success() || waited_too_long,
        None => false,
    })?;
    let s = r.status.expect("checked");
    Some(format!(
        "{} {} before the plant finished",
        r.name,
        describe(&s)
    ))
}

/// A role's report the summary cannot do without; if it is missing or unreadable the
/// run fails (unless it was interrupted, or failed already) and its figures stay zero.
fn required_report<T: serde::de::DeserializeOwned + Default>(
    role: &Proc,
    ending: &mut Ending,
) -> T {
    match role.read_report() {
        Ok(r) => r,
        Err(e) => {
            if ending.failure.is_none() && !ending.interrupted {
                ending.failure = Some(format!(
                    "no usable {} report ({e}): its figures are unknown, so [expect] cannot pass \
                     (an external controller writes one to $HILO_REPORT, docs/sdk.md)",
                    role.name
                ));
            }
            T::default()
        }
    }
}

/// The controller's report. A command controller need not write one (`HILO_REPORT`
/// is an offer): then the figures only it knows are absent, and the run's figures are
/// the plant's (round trip, torque classification, final state).
fn controller_report(role: &Proc, sc: &Scenario, ending: &mut Ending) -> ControllerReport {
    if !matches!(
        sc.controller,
        shared::scenario::ControllerConfig::Command(_)
    ) {
        return required_report(role, ending);
    }
    role.read_report().unwrap_or_else(|e| {
        shared::say!(
            "hilo: the command controller wrote no report ({e}): its figures (tracking, estimates, \
             compute time unless its torques carry the stamps) are absent; the plant's are complete"
        );
        ControllerReport::absent()
    })
}

/// What the roles wrote at exit.
struct Reports {
    plant: PlantReport,
    ctrl: ControllerReport,
    mon: MonitorReport,
}

/// The figures come from the roles' reports: a run whose plant or controller report
/// cannot be read has no figures, and must not pass its [expect] table on zeros.
fn read_reports(roles: &Roles, sc: &Scenario, ending: &mut Ending) -> Reports {
    Reports {
        plant: required_report(roles.plant(), ending),
        ctrl: controller_report(roles.controller(), sc, ending),
        // A monitor that was quit or killed leaves no report: its counts are only missing.
        mon: roles
            .monitor()
            .and_then(|r| r.read_report().ok())
            .unwrap_or_default(),
    }
}

pub fn run(args: &RunArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => {
            shared::say!("hilo: error: {e}");
            e.exit_code()
        }
    }
}

fn run_inner(args: &RunArgs) -> Result<i32> {
    let common = args.common();
    // Validate everything before any process starts (the roles read the environment too).
    hilo_wire::session::loop_subscribers()?;
    let sc = common.load_scenario()?;
    sc.notes.iter().for_each(|n| shared::say!("{n}"));
    if args.no_monitor && (args.record.is_some() || args.hlog.is_some() || args.foxglove.is_some())
    {
        return Err(HiloError::Usage(
            "--record, --hlog and --foxglove need the monitor (drop --no-monitor)".into(),
        ));
    }
    if let Some(a) = &args.foxglove {
        monitor::foxglove::parse_addr(a).map_err(|e| HiloError::Usage(e.to_string()))?;
    }
    let builtin = !matches!(
        sc.controller,
        shared::scenario::ControllerConfig::Command(_)
    );
    args.zenoh.validate(&common.session, builtin)?;
    let cfg = claim_session(&common.session)?;
    let zc = crate::zenoh_run::controller_session(&common.session);
    if args.zenoh.zenoh() {
        claim_session(&zc)?;
    }
    let code = run_claimed(args, &sc, &common, &cfg);
    // Nothing of a finished session stays behind, not even iceoryx2's management
    // file: also when the run failed after its roles had started (an early `?`).
    shared::leftovers::remove_if_unused(&common.session);
    if args.zenoh.zenoh() {
        shared::leftovers::remove_if_unused(&zc);
    }
    code
}

/// The run proper, in a claimed session: roles, supervision, reports, summary.
fn run_claimed(
    args: &RunArgs,
    sc: &Scenario,
    common: &CommonArgs,
    cfg: &iceoryx2::config::Config,
) -> Result<i32> {
    signals::install();
    let exe = std::env::current_exe()
        .map_err(|e| HiloError::file("/proc/self/exe", "cannot find own executable", e))?;
    let dir = RunDir::create(&common.session)?;
    // Without --headless the monitor shows the live view on this terminal (it falls
    // back to status lines itself when there is no TTY).
    let tui = !args.headless && !args.no_monitor && std::io::stdout().is_terminal();
    let mut roles = start_roles(args, sc, common, &exe, &dir, tui)?;
    let t_start = Instant::now();
    let mut ending = supervise_roles(&mut roles);
    // Whatever happened, leave the session clean for the next run.
    let _ = cleanup_dead_nodes(cfg);
    let reports = read_reports(&roles, sc, &mut ending);
    if tui {
        for name in ["plant", "controller"] {
            if let Ok(text) = std::fs::read_to_string(dir.log_of(name)) {
                eprint!("{text}");
            }
        }
    }
    drop(dir);
    let wall_s = t_start.elapsed().as_secs_f64();
    finish_run(args, sc, common, reports, wall_s, ending)
}

/// From the reports to the exit code: summary, comparison run, expectations, output.
fn finish_run(
    args: &RunArgs,
    sc: &Scenario,
    common: &CommonArgs,
    reports: Reports,
    wall_s: f64,
    ending: Ending,
) -> Result<i32> {
    let Ending {
        mut failure,
        interrupted,
    } = ending;
    let mut summary = build_summary(args, sc, common, reports, wall_s, interrupted, &failure);
    // The eq. 4 objective aᵀq at the end (from the plant's final q).
    let objective = |q: &[f64]| match &sc.controller {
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
        check_expectations(sc, &mut summary)
    };
    if let Some(p) = &args.summary {
        write_json(p, &summary).map_err(|e| HiloError::file(p, "cannot write summary", e))?;
    }
    if let Some(f) = failure {
        shared::say!("hilo: run failed: {f}");
        return Ok(1);
    }
    if failed_expectations > 0 {
        shared::say!("hilo: {failed_expectations} expectation(s) failed");
        return Ok(EXIT_EXPECTATION_FAILED);
    }
    Ok(0)
}

/// The run summary from the roles' reports.
fn build_summary(
    args: &RunArgs,
    sc: &Scenario,
    common: &CommonArgs,
    reports: Reports,
    wall_s: f64,
    interrupted: bool,
    failure: &Option<String>,
) -> RunSummary {
    let Reports { plant, ctrl, mon } = reports;
    let cpu = shared::report::CpuCost {
        plant_pct: plant.cpu_pct,
        controller_pct: ctrl.cpu_pct,
        monitor_pct: mon.cpu_pct,
    };
    let mut plant = plant.for_summary(wall_s, interrupted, ctrl.compute_ns);
    // The run's settings, also when the plant left no report.
    plant.mode = if sc.run.lockstep { "lockstep" } else { "paced" }.into();
    plant.rate_hz = sc.run.rate_hz;
    RunSummary {
        scenario: sc.name.clone(),
        robot: sc.robot_name(),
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
        cpu,
        expectations: Vec::new(),
        redundancy: Default::default(),
    }
}

/// Exit code of a run that completed but missed one of its `[expect]` bounds.
pub const EXIT_EXPECTATION_FAILED: i32 = 3;

/// Evaluate the scenario's expectations against the summary; returns how many failed.
fn check_expectations(sc: &Scenario, summary: &mut RunSummary) -> usize {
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
fn compare_without_subtask(args: &RunArgs, session: &str) -> Result<(f64, Vec<f64>)> {
    // Not the run's own folder name pattern (hilo-<session>-<pid>): that one is removed
    // by the run itself.
    let dir = std::env::temp_dir().join(format!("hilo-compare-{session}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| HiloError::file(&dir, "cannot create", e))?;
    let path = dir.join("summary.json");
    let second = RunArgs {
        // Session names have at most 32 characters.
        session: shared::leftovers::comparison_session(session),
        no_subtask: true,
        summary: Some(path.clone()),
        record: None,
        hlog: None,
        ..args.clone()
    };
    shared::say!(
        "hilo: comparison run with the sub-task off (Ψ = 0), session `{}`",
        second.session
    );
    let code = run_inner(&second)?;
    let s: Option<RunSummary> = read_json(&path).ok();
    let _ = std::fs::remove_dir_all(&dir);
    match s {
        Some(s) if code == 0 => Ok((s.manipulability.mean, s.plant.final_q)),
        Some(s) => Err(HiloError::SubRun {
            reason: s.failure.unwrap_or_else(|| format!("exit code {code}")),
        }),
        None => Err(HiloError::SubRun {
            reason: "wrote no summary".into(),
        }),
    }
}

fn print_summary(s: &RunSummary) {
    let p = &s.plant;
    let row = |name: &str, h: &shared::histogram::Summary| {
        if h.count == 0 {
            return println!("  {name:<16} –  (not measured)");
        }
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
        "hilo: {} ({} on {}, {} {}, {} Hz): {} cycles in {:.2} s, {} deadline misses, {} fallback cycles, {} lost samples, {} stalls, steal {}, cpu plant {:.1} % controller {:.1} % monitor {:.1} % of a core",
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
        fmt_ns(p.steal_ns),
        s.cpu.plant_pct,
        s.cpu.controller_pct,
        s.cpu.monitor_pct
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
    if let Some(m) = s.tracking.rms_model_m {
        println!("  reference model: RMS of X − X_m {m:.3e} m over the run");
    }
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
