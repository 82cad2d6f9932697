//! `hilo resim RUN.mcap`: closed-loop re-simulation. Re-runs the recorded
//! configuration (scenario text and overrides) in lockstep with this build — plant,
//! controller and a recording monitor, as `hilo run` starts them — and compares the new
//! recording's states (q, q̇) and torques with the old one, cycle by cycle.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use super::compare::Comparison;
use super::input::{Input, ReplayError, ReplayScenario};

#[derive(clap::Args, Debug, Clone)]
pub struct ResimArgs {
    #[arg(value_name = "RUN.mcap")]
    pub recording: PathBuf,
    /// Largest |Δ| that counts as equal (0: bit-identical).
    #[arg(long, default_value_t = 0.0)]
    pub tol: f64,
    /// Write the comparison as JSON here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
    /// Keep the new recording here (default: a temporary file, removed).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
}

/// Largest differences that count as equal in a re-simulation.
#[derive(Clone, Copy, Debug)]
pub struct Tolerances {
    /// |Δq| (rad) and |Δq̇| (rad/s).
    pub state: f64,
    /// |Δτ| (N·m).
    pub tau: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct ResimReport {
    pub recording: String,
    pub resimulated: String,
    /// The torque tolerance (N·m).
    pub tol: f64,
    /// The state tolerance (rad, rad/s).
    pub state_tol: f64,
    pub cycles_recorded: u64,
    pub cycles_resimulated: u64,
    pub q: Comparison,
    pub qd: Comparison,
    pub tau: Comparison,
    /// Every compared value equal to the bit (and as many cycles).
    pub bit_identical: bool,
    pub pass: bool,
}

impl ResimReport {
    /// The comparisons by name, in the order they are printed.
    pub fn parts(&self) -> [(&'static str, &Comparison); 3] {
        [("q", &self.q), ("q̇", &self.qd), ("τ", &self.tau)]
    }

    fn print(&self) {
        println!(
            "hilo resim: {} ({} cycles) re-run as {} ({} cycles), tol {:e} (states {:e})",
            self.recording,
            self.cycles_recorded,
            self.resimulated,
            self.cycles_resimulated,
            self.tol,
            self.state_tol
        );
        for (name, c) in self.parts() {
            let max: Vec<String> = c.max_abs_diff.iter().map(|x| format!("{x:.3e}")).collect();
            println!(
                "  {name}: {} cycles compared, {} beyond tol; max |Δ| [{}]{}",
                c.cycles_compared,
                c.cycles_beyond,
                max.join(", "),
                c.first_beyond
                    .as_ref()
                    .map(|d| format!(
                        "; first beyond tol: cycle {} entries {:?}",
                        d.cycle, d.indices
                    ))
                    .unwrap_or_default()
            );
        }
        println!(
            "  {}",
            if self.pass {
                "PASS: identical within tolerance"
            } else {
                "FAIL: diverged"
            }
        );
    }
}

pub fn run(args: &ResimArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => {
            shared::say!("hilo resim: error: {e}");
            e.exit_code()
        }
    }
}

fn run_inner(args: &ResimArgs) -> Result<i32, ReplayError> {
    if !(args.tol.is_finite() && args.tol >= 0.0) {
        return Err(ReplayError::Scenario(shared::HiloError::Usage(format!(
            "--tol {}: must be a number ≥ 0",
            args.tol
        ))));
    }
    let old = Input::load(&args.recording)?;
    if let Some(g) = old.gap {
        return Err(g);
    }
    let dir = std::env::temp_dir().join(format!("hilo-resim-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| ReplayError::Runtime(format!("{}: {e}", dir.display())))?;
    let result = resim_in(args, &old, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let report = result?;
    report.print();
    if let Some(p) = &args.report {
        shared::report::write_json(p, &report)
            .map_err(|e| ReplayError::Runtime(format!("{}: cannot write: {e}", p.display())))?;
    }
    Ok(if report.pass { 0 } else { super::EXIT_DIVERGED })
}

fn resim_in(
    args: &ResimArgs,
    old: &Input,
    dir: &std::path::Path,
) -> Result<ResimReport, ReplayError> {
    let rs = ReplayScenario::resolve(old, None, dir)?;
    let new_path = args.out.clone().unwrap_or_else(|| dir.join("resim.mcap"));
    let session = format!("resim-{}", std::process::id());
    let tol = Tolerances {
        state: args.tol,
        tau: args.tol,
    };
    let how = Rerun {
        session,
        extra: Vec::new(),
        quiet: false,
    };
    resimulate(old, &rs.path, tol, &new_path, &how)
}

/// How a re-run is started.
pub struct Rerun {
    pub session: String,
    /// More `hilo run` flags (`--wait=event`).
    pub extra: Vec<String>,
    /// Keep the run's stderr (its roles' progress lines) unless it fails; then its
    /// last line is in the error.
    pub quiet: bool,
}

/// Re-run `old`'s configuration — the scenario file `scenario` with the recorded
/// overrides, in lockstep — recording to `new_path`, and compare states and torques
/// cycle by cycle.
pub fn resimulate(
    old: &Input,
    scenario: &Path,
    tol: Tolerances,
    new_path: &Path,
    how: &Rerun,
) -> Result<ResimReport, ReplayError> {
    let session = how.session.as_str();
    let exe = std::env::current_exe()
        .map_err(|e| ReplayError::Runtime(format!("cannot find own executable: {e}")))?;
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg(scenario)
        .args(old.overrides().into_iter().filter(|o| o != "--lockstep"))
        .arg("--lockstep")
        .arg("--headless")
        .arg(format!("--session={session}"))
        .arg(format!("--record={}", new_path.display()))
        .args(&how.extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    if how.quiet {
        cmd.stderr(Stdio::piped());
    }
    // `output` drains the piped stderr while waiting (an unread pipe could block the run).
    let out = cmd.output();
    super::peer::remove_session_files(session);
    let out = out.map_err(|e| ReplayError::Runtime(format!("cannot start hilo run: {e}")))?;
    // Exit 3 is a missed [expect] bound: the run itself is complete.
    if !matches!(out.status.code(), Some(0) | Some(3)) {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().rev().find(|l| !l.trim().is_empty());
        return Err(ReplayError::Runtime(format!(
            "the re-run (hilo run) failed: {}{}",
            out.status,
            last.map(|l| format!(": {l}")).unwrap_or_default()
        )));
    }
    let new = Input::load(new_path)?;
    Ok(compare_runs(old, &new, tol))
}

/// `old` against `new`, cycle by cycle (no I/O).
fn compare_runs(old: &Input, new: &Input, tol: Tolerances) -> ResimReport {
    let (mut q, mut qd, mut tau) = (
        Comparison::default(),
        Comparison::default(),
        Comparison::default(),
    );
    for (k, (a, b)) in old.cycles.iter().zip(&new.cycles).enumerate() {
        let k = k as u64;
        let t = a.state.t_sim;
        q.push(k, t, &a.state.q, &b.state.q, tol.state);
        qd.push(k, t, &a.state.qd, &b.state.qd, tol.state);
        tau.push(k, t, &a.torque.tau, &b.torque.tau, tol.tau);
    }
    let same_length = old.cycles.len() == new.cycles.len();
    let zero = |c: &Comparison| c.max_abs_diff.iter().all(|d| *d == 0.0);
    ResimReport {
        recording: old.file.clone(),
        resimulated: new.file.clone(),
        tol: tol.tau,
        state_tol: tol.state,
        cycles_recorded: old.cycles.len() as u64,
        cycles_resimulated: new.cycles.len() as u64,
        bit_identical: same_length && zero(&q) && zero(&qd) && zero(&tau),
        pass: same_length
            && q.cycles_beyond == 0
            && qd.cycles_beyond == 0
            && tau.cycles_beyond == 0,
        q,
        qd,
        tau,
    }
}
