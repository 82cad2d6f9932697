//! `hilo replay RUN.mcap`: open-loop replay. Plays the plant's role over a private
//! session: publishes each recorded state, in order and in lockstep (the plant's own
//! handshake, hilo-wire's `PlantCycle`), to a controller started as a child process
//! in its own process group, and compares each torque (and Θ̂ of adaptive laws) with
//! the recorded one.

pub mod compare;
pub mod golden;
pub mod input;
mod peer;
pub mod resim;

use std::path::PathBuf;
use std::time::Instant;

use shared::scenario::Scenario;

use compare::ReplayReport;
use input::ReplayScenario;
pub use input::{Input, ReplayError};

/// Exit code of a replay whose torques (or estimates) differ beyond `--tol`.
pub const EXIT_DIVERGED: i32 = 3;

#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// A recording made by `hilo run --record` or `hilo monitor --record`.
    #[arg(value_name = "RUN.mcap")]
    pub recording: PathBuf,
    /// Run this scenario's law instead of the recorded one (the same robot).
    #[arg(long, value_name = "FILE.toml", conflicts_with = "controller_cmd")]
    pub scenario: Option<PathBuf>,
    /// Any process playing the controller role, run by `sh -c`: `{session}` in it is
    /// replaced by the replay's private session (also in $HILO_SESSION).
    #[arg(long, value_name = "CMD")]
    pub controller_cmd: Option<String>,
    /// Largest |Δτ| (N·m) and |ΔΘ̂| that count as equal.
    #[arg(long, default_value_t = 1e-9)]
    pub tol: f64,
    /// Write the comparison as JSON here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
    /// Write recorded and replayed torques side by side to this MCAP file.
    #[arg(long, value_name = "DIFF.mcap")]
    pub out: Option<PathBuf>,
    /// Session name for the replay (default: a private one per process).
    #[arg(long)]
    pub session: Option<String>,
}

pub fn run(args: &ReplayArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => {
            shared::say!("hilo replay: error: {e}");
            e.exit_code()
        }
    }
}

fn run_inner(args: &ReplayArgs) -> Result<i32, ReplayError> {
    if !(args.tol.is_finite() && args.tol >= 0.0) {
        return Err(ReplayError::Scenario(shared::HiloError::Usage(format!(
            "--tol {}: must be a number ≥ 0",
            args.tol
        ))));
    }
    let input = Input::load(&args.recording)?;
    if let Some(ReplayError::NoStart { .. }) = &input.gap {
        return Err(input.gap.expect("checked"));
    }
    let session = args
        .session
        .clone()
        .unwrap_or_else(|| format!("replay-{}", std::process::id()));
    let dir = std::env::temp_dir().join(format!("hilo-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| ReplayError::Runtime(format!("{}: {e}", dir.display())))?;
    let result = replay_in(args, &input, &session, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let (report, sc, fed) = result?;
    report.print(&sc);
    if let Some(p) = &args.report {
        shared::report::write_json(p, &report)
            .map_err(|e| ReplayError::Runtime(format!("{}: cannot write: {e}", p.display())))?;
    }
    if let Some(p) = &args.out {
        compare::write_diff(p, &input, &fed, &report)
            .map_err(|e| ReplayError::Runtime(format!("{}: {e}", p.display())))?;
        shared::say!("hilo replay: wrote {}", p.display());
    }
    if let Some(gap) = input.gap {
        return Err(gap);
    }
    Ok(if report.pass { 0 } else { EXIT_DIVERGED })
}

fn replay_in(
    args: &ReplayArgs,
    input: &Input,
    session: &str,
    dir: &std::path::Path,
) -> Result<(ReplayReport, Scenario, peer::Fed), ReplayError> {
    let (sc, controller) = match &args.controller_cmd {
        Some(cmd) => {
            // The recorded scenario still names the robot; the command is the law.
            let rs = ReplayScenario::resolve(input, None, dir)?;
            (rs.scenario, peer::ControllerCmd::Shell(cmd.clone()))
        }
        None => {
            let rs = ReplayScenario::resolve(input, args.scenario.as_deref(), dir)?;
            let cmd = built_in(&rs.path, input);
            (rs.scenario, cmd)
        }
    };
    let t0 = Instant::now();
    let fed = peer::feed(session, &controller, input, args.session.is_none(), false)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let report = compare::compare(args.tol, input, &sc, &controller, &fed, wall_s);
    Ok((report, sc, fed))
}

/// This build's law of the scenario file `path`, with the recording's overrides (its
/// duration, rate), in lockstep.
fn built_in(path: &std::path::Path, input: &Input) -> peer::ControllerCmd {
    let mut a = vec![path.display().to_string()];
    a.extend(input.overrides().into_iter().filter(|o| o != "--lockstep"));
    a.push("--lockstep".into());
    peer::ControllerCmd::BuiltIn(a)
}

/// Replay `input` into this build's law of the scenario file `scenario` (the golden
/// suite's open-loop half), in the private session `session`, the controller quiet.
pub fn replay_scenario(
    input: &Input,
    scenario: &std::path::Path,
    tol: f64,
    session: &str,
    dir: &std::path::Path,
) -> Result<ReplayReport, ReplayError> {
    let rs = ReplayScenario::resolve(input, Some(scenario), dir)?;
    let controller = built_in(&rs.path, input);
    let t0 = Instant::now();
    let fed = peer::feed(session, &controller, input, true, true)?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(compare::compare(
        tol,
        input,
        &rs.scenario,
        &controller,
        &fed,
        wall_s,
    ))
}
