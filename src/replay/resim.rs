//! `hilo resim RUN.mcap`: closed-loop re-simulation. Re-runs the recorded
//! configuration (scenario text and overrides) in lockstep with this build — plant,
//! controller and a recording monitor, as `hilo run` starts them — and compares the new
//! recording's states (q, q̇) and torques with the old one, cycle by cycle.

use std::path::PathBuf;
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

#[derive(Debug, serde::Serialize)]
struct ResimReport {
    recording: String,
    resimulated: String,
    tol: f64,
    cycles_recorded: u64,
    cycles_resimulated: u64,
    q: Comparison,
    qd: Comparison,
    tau: Comparison,
    pass: bool,
}

pub fn run(args: &ResimArgs) -> i32 {
    match run_inner(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hilo resim: error: {e}");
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
    println!(
        "hilo resim: {} ({} cycles) re-run as {} ({} cycles), tol {:e}",
        report.recording,
        report.cycles_recorded,
        report.resimulated,
        report.cycles_resimulated,
        report.tol
    );
    for (name, c) in [("q", &report.q), ("q̇", &report.qd), ("τ", &report.tau)] {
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
        if report.pass {
            "PASS: identical within tolerance"
        } else {
            "FAIL: diverged"
        }
    );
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
    let exe = std::env::current_exe()
        .map_err(|e| ReplayError::Runtime(format!("cannot find own executable: {e}")))?;
    let session = format!("resim-{}", std::process::id());
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg(&rs.path)
        .args(old.overrides().into_iter().filter(|o| o != "--lockstep"))
        .arg("--lockstep")
        .arg("--headless")
        .arg(format!("--session={session}"))
        .arg(format!("--record={}", new_path.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    let status = cmd.status();
    super::peer::remove_session_files(&session);
    let status = status.map_err(|e| ReplayError::Runtime(format!("cannot start hilo run: {e}")))?;
    // Exit 3 is a missed [expect] bound: the run itself is complete.
    if !matches!(status.code(), Some(0) | Some(3)) {
        return Err(ReplayError::Runtime(format!(
            "the re-run (hilo run) failed: {status}"
        )));
    }
    let new = Input::load(&new_path)?;
    let (mut q, mut qd, mut tau) = (
        Comparison::default(),
        Comparison::default(),
        Comparison::default(),
    );
    for (k, (a, b)) in old.cycles.iter().zip(&new.cycles).enumerate() {
        let k = k as u64;
        let t = a.state.t_sim;
        q.push(k, t, &a.state.q, &b.state.q, args.tol);
        qd.push(k, t, &a.state.qd, &b.state.qd, args.tol);
        tau.push(k, t, &a.torque.tau, &b.torque.tau, args.tol);
    }
    let same_length = old.cycles.len() == new.cycles.len();
    Ok(ResimReport {
        recording: old.file.clone(),
        resimulated: new_path.display().to_string(),
        tol: args.tol,
        cycles_recorded: old.cycles.len() as u64,
        cycles_resimulated: new.cycles.len() as u64,
        pass: same_length
            && q.cycles_beyond == 0
            && qd.cycles_beyond == 0
            && tau.cycles_beyond == 0,
        q,
        qd,
        tau,
    })
}
