//! Golden suites. `hilo test --update-golden DIR` records each scenario of the suite
//! in lockstep (short: `--duration`, 0.5 s by default) into `DIR/<stem>.mcap` with
//! zstd-compressed chunks; `hilo test --golden DIR` checks each scenario against its
//! golden twice — open loop (the golden's states replayed into this build's law of the
//! suite's scenario file: τ and Θ̂ within `--tol`) and closed loop (the scenario re-run
//! with the golden's overrides: q, q̇ within `--state-tol`, τ within `--tol`).
//!
//! The suite's scenario file, not the text recorded in the golden, is what runs: the
//! golden is the reference, the files and the build are what is tested.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;
use shared::scenario::{ControllerConfig, Scenario};

use super::compare::{Comparison, ReplayReport};
use super::resim::{self, ResimReport, Tolerances};
use super::{Input, ReplayError, EXIT_DIVERGED};

/// Simulated time of a golden recording unless `--duration` says otherwise: long
/// enough for every law to act (adaptive estimates move, the manipulability sub-task
/// turns the null space), short enough that all seed goldens stay well under 5 MB.
pub const GOLDEN_DURATION_S: f64 = 0.5;

/// What the golden suite does with each scenario.
#[derive(Clone, Debug)]
pub enum Mode {
    /// Compare with `dir/<stem>.mcap`.
    Check { dir: PathBuf, tol: Tolerances },
    /// (Re)write `dir/<stem>.mcap`.
    Update { dir: PathBuf, duration_s: f64 },
}

/// One scenario's golden result.
#[derive(Clone, Debug, Serialize)]
pub struct GoldenCase {
    /// The scenario file's stem: the golden is `<dir>/<scenario>.mcap`.
    pub scenario: String,
    pub file: String,
    pub golden: String,
    /// `pass`, `fail` or `skip`.
    pub result: &'static str,
    /// 0 pass (or skip), 3 diverged, 2 bad input (golden or scenario), 1 run failure.
    pub exit: i32,
    /// One line: the first divergence, the error, or why the scenario was skipped.
    pub reason: Option<String>,
    /// What was compared or written, in one line.
    pub detail: String,
    pub seconds: f64,
    pub replay: Option<ReplayReport>,
    pub resim: Option<ResimReport>,
}

/// The golden file of a scenario file: `dir/<stem>.mcap`.
pub fn golden_path(dir: &Path, file: &Path) -> PathBuf {
    dir.join(format!("{}.mcap", stem(file)))
}

pub fn stem(file: &Path) -> String {
    file.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scenario")
        .to_string()
}

/// Two scenario files with one stem would share a golden: refuse before running.
pub fn check_stems(files: &[PathBuf]) -> Result<(), String> {
    let mut seen = std::collections::BTreeMap::new();
    for f in files {
        if let Some(other) = seen.insert(stem(f), f) {
            return Err(format!(
                "{} and {}: one golden name `{}.mcap` for two scenario files",
                other.display(),
                f.display(),
                stem(f)
            ));
        }
    }
    Ok(())
}

/// Run one scenario of a golden suite. `idx` keeps sessions and temporary files of
/// cases running side by side apart; `wait` is passed to the runs.
pub fn run_case(mode: &Mode, file: &Path, idx: usize, wait: &str, tmp: &Path) -> GoldenCase {
    let t0 = Instant::now();
    let dir = match mode {
        Mode::Check { dir, .. } | Mode::Update { dir, .. } => dir,
    };
    let mut case = GoldenCase {
        scenario: stem(file),
        file: file.display().to_string(),
        golden: golden_path(dir, file).display().to_string(),
        result: "pass",
        exit: 0,
        reason: None,
        detail: String::new(),
        seconds: 0.0,
        replay: None,
        resim: None,
    };
    let case_dir = tmp.join(format!("{idx}-{}", case.scenario));
    let outcome = std::fs::create_dir_all(&case_dir)
        .map_err(|e| GoldenError::Run(format!("{}: {e}", case_dir.display())))
        .and_then(|()| run_mode(mode, file, idx, wait, &case_dir, &mut case));
    let _ = std::fs::remove_dir_all(&case_dir);
    if let Err(e) = outcome {
        case.result = if matches!(e, GoldenError::Skip(_)) {
            "skip"
        } else {
            "fail"
        };
        case.exit = e.exit_code();
        case.reason = Some(e.to_string());
    }
    case.seconds = t0.elapsed().as_secs_f64();
    case
}

/// Why a golden case did not pass.
#[derive(Debug, thiserror::Error)]
enum GoldenError {
    #[error("{0}")]
    Skip(String),
    #[error("{golden}: no golden recording for scenario `{scenario}` (write it with `hilo test --update-golden {dir}`)")]
    Missing {
        golden: String,
        scenario: String,
        dir: String,
    },
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Diverged(String),
    #[error("{0}")]
    Run(String),
}

impl GoldenError {
    fn exit_code(&self) -> i32 {
        match self {
            GoldenError::Skip(_) => 0,
            GoldenError::Missing { .. } | GoldenError::Input(_) => 2,
            GoldenError::Diverged(_) => EXIT_DIVERGED,
            GoldenError::Run(_) => 1,
        }
    }
}

impl From<ReplayError> for GoldenError {
    fn from(e: ReplayError) -> Self {
        match e.exit_code() {
            2 => GoldenError::Input(e.to_string()),
            _ => GoldenError::Run(e.to_string()),
        }
    }
}

fn run_mode(
    mode: &Mode,
    file: &Path,
    idx: usize,
    wait: &str,
    case_dir: &Path,
    case: &mut GoldenCase,
) -> Result<(), GoldenError> {
    let sc = Scenario::load(Some(file)).map_err(|e| GoldenError::Input(e.to_string()))?;
    if let ControllerConfig::Command(c) = &sc.controller {
        // The golden pins hilo's built-in laws; an external process is the user's own,
        // built outside `cargo build` (and not necessarily deterministic).
        return Err(GoldenError::Skip(format!(
            "no golden: the controller is an external command (`{}`), not a built-in law",
            c.command.join(" ")
        )));
    }
    let session = format!("golden-{}-{idx}", std::process::id());
    let wait = format!("--wait={wait}");
    let r = match mode {
        Mode::Update { dir, duration_s } => {
            update(file, *duration_s, dir, &session, &wait, case_dir, case)
        }
        Mode::Check { dir, tol } => check(file, dir, *tol, &session, &wait, case_dir, case),
    };
    // What a killed run may have left of its sessions (the manipulability experiment's
    // Ψ = 0 run has one of its own).
    for s in [
        session.clone(),
        format!("{session}-nosub"),
        format!("{session}r"),
    ] {
        shared::leftovers::remove_if_unused(&s);
    }
    r
}

fn update(
    file: &Path,
    duration_s: f64,
    dir: &Path,
    session: &str,
    wait: &str,
    case_dir: &Path,
    case: &mut GoldenCase,
) -> Result<(), GoldenError> {
    let raw = case_dir.join("raw.mcap");
    let run = vec![
        "run".to_string(),
        file.display().to_string(),
        "--lockstep".into(),
        "--headless".into(),
        format!("--duration={duration_s}"),
        format!("--session={session}"),
        format!("--record={}", raw.display()),
        wait.to_string(),
    ];
    let exe = std::env::current_exe()
        .map_err(|e| GoldenError::Run(format!("cannot find own executable: {e}")))?;
    let timeout = Duration::from_secs_f64(duration_s * 60.0 + 120.0);
    let (code, output) = crate::hil_test::run_once(&exe, run, timeout);
    // Exit 3 is a missed [expect] bound (a short run need not meet them): complete.
    if !matches!(code, Some(0) | Some(3)) {
        return Err(GoldenError::Run(format!(
            "hilo run exited with {}: {}",
            code.map_or("no code".into(), |c| c.to_string()),
            output
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("")
        )));
    }
    let dst = PathBuf::from(&case.golden);
    std::fs::create_dir_all(dir)
        .map_err(|e| GoldenError::Run(format!("{}: cannot create: {e}", dir.display())))?;
    monitor::record::write_compressed(&raw, &dst).map_err(|e| GoldenError::Run(e.to_string()))?;
    // A golden must replay whole: refuse one with a hole.
    let written = Input::load(&dst)?;
    if let Some(g) = written.gap {
        return Err(GoldenError::Run(format!("not written whole: {g}")));
    }
    let bytes = std::fs::metadata(&dst).map(|m| m.len()).unwrap_or(0);
    case.detail = format!(
        "wrote {} ({} cycles, {:.0} kB)",
        dst.display(),
        written.cycles.len(),
        bytes as f64 / 1e3
    );
    Ok(())
}

fn check(
    file: &Path,
    dir: &Path,
    tol: Tolerances,
    session: &str,
    wait: &str,
    case_dir: &Path,
    case: &mut GoldenCase,
) -> Result<(), GoldenError> {
    let golden = PathBuf::from(&case.golden);
    if !golden.exists() {
        return Err(GoldenError::Missing {
            golden: case.golden.clone(),
            scenario: case.scenario.clone(),
            dir: dir.display().to_string(),
        });
    }
    let mut input = Input::load(&golden)?;
    if let Some(g) = input.gap.take() {
        return Err(g.into());
    }
    let replay = super::replay_scenario(&input, file, tol.tau, &format!("{session}r"), case_dir)?;
    let new = case_dir.join("resim.mcap");
    let how = resim::Rerun {
        session: session.to_string(),
        extra: vec![wait.to_string()],
        quiet: true,
    };
    let resim = resim::resimulate(&input, file, tol, &new, &how)?;
    case.detail = detail(&replay, &resim);
    let diverged = divergence(&replay, &resim);
    case.replay = Some(replay);
    case.resim = Some(resim);
    match diverged {
        Some(d) => Err(GoldenError::Diverged(d)),
        None => Ok(()),
    }
}

fn max_of(c: &Comparison) -> f64 {
    c.max_abs_diff.iter().fold(0.0, |a: f64, b| a.max(*b))
}

/// What a check compared, in one line.
fn detail(replay: &ReplayReport, resim: &ResimReport) -> String {
    let mut s = format!(
        "replay {} cycles, max |Δτ| {:.1e} N·m",
        replay.tau.cycles_compared,
        max_of(&replay.tau)
    );
    if replay.theta_hat.cycles_compared > 0 {
        s.push_str(&format!(", max |ΔΘ̂| {:.1e}", max_of(&replay.theta_hat)));
    }
    s.push_str(&format!(
        "; resim {} cycles, max |Δq| {:.1e} rad, |Δq̇| {:.1e} rad/s, |Δτ| {:.1e} N·m{}",
        resim.q.cycles_compared,
        max_of(&resim.q),
        max_of(&resim.qd),
        max_of(&resim.tau),
        if resim.bit_identical {
            " (bit-identical)"
        } else {
            ""
        }
    ));
    s
}

fn fmt_vec(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.9e}")).collect();
    format!("[{}]", s.join(", "))
}

/// The first divergence of each comparison that has one, as replay reports it.
fn divergence(replay: &ReplayReport, resim: &ResimReport) -> Option<String> {
    let mut parts: Vec<String> = Vec::new();
    let mut one = |what: String, c: &Comparison, tol: f64| {
        if let Some(d) = &c.first_beyond {
            let mut p = format!(
                "{what} beyond {tol:e} from cycle {} (t = {:.4} s) at entries {:?}",
                d.cycle, d.t_sim, d.indices
            );
            // The values of the first divergence only: one line stays readable.
            if parts.is_empty() {
                p.push_str(&format!(
                    ": golden {} now {}",
                    fmt_vec(&d.recorded),
                    fmt_vec(&d.replayed)
                ));
            }
            parts.push(p);
        } else if c.unmatched > 0 {
            parts.push(format!("{what}: {} cycles unmatched", c.unmatched));
        }
    };
    one("replay τ".into(), &replay.tau, replay.tol);
    one("replay Θ̂".into(), &replay.theta_hat, replay.tol);
    for (name, c) in resim.parts() {
        let tol = if name == "τ" {
            resim.tol
        } else {
            resim.state_tol
        };
        one(format!("resim {name}"), c, tol);
    }
    if resim.cycles_recorded != resim.cycles_resimulated {
        parts.push(format!(
            "resim: {} cycles, the golden has {}",
            resim.cycles_resimulated, resim.cycles_recorded
        ));
    }
    if parts.is_empty() && !(replay.pass && resim.pass) {
        parts.push("beyond tolerance".into());
    }
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// The suite's exit code: 0 all passed (or skipped), else the gravest failure —
/// 1 a run failed, then 2 bad input (a missing or unreadable golden), then 3 diverged.
pub fn exit_code(cases: &[GoldenCase]) -> i32 {
    let has = |c: i32| cases.iter().any(|x| x.exit == c);
    if has(1) {
        1
    } else if has(2) {
        2
    } else if has(EXIT_DIVERGED) {
        EXIT_DIVERGED
    } else {
        0
    }
}

#[derive(Serialize)]
struct SuiteReport<'a> {
    mode: &'static str,
    dir: String,
    tol: Option<f64>,
    state_tol: Option<f64>,
    passed: usize,
    failed: usize,
    skipped: usize,
    cases: &'a [GoldenCase],
}

/// `--report PATH`: the suite as JSON (every case with its replay and resim reports).
pub fn write_report(path: &Path, mode: &Mode, cases: &[GoldenCase]) -> Result<(), String> {
    let count = |r: &str| cases.iter().filter(|c| c.result == r).count();
    let (name, dir, tol) = match mode {
        Mode::Check { dir, tol } => ("check", dir, Some(*tol)),
        Mode::Update { dir, .. } => ("update", dir, None),
    };
    let r = SuiteReport {
        mode: name,
        dir: dir.display().to_string(),
        tol: tol.map(|t| t.tau),
        state_tol: tol.map(|t| t.state),
        passed: count("pass"),
        failed: count("fail"),
        skipped: count("skip"),
        cases,
    };
    shared::report::write_json(path, &r).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(exit: i32) -> GoldenCase {
        GoldenCase {
            scenario: "s".into(),
            file: "s.toml".into(),
            golden: "g/s.mcap".into(),
            result: if exit == 0 { "pass" } else { "fail" },
            exit,
            reason: None,
            detail: String::new(),
            seconds: 0.0,
            replay: None,
            resim: None,
        }
    }

    #[test]
    fn the_gravest_failure_sets_the_exit_code() {
        assert_eq!(exit_code(&[case(0), case(0)]), 0);
        assert_eq!(exit_code(&[case(0), case(3)]), 3);
        assert_eq!(exit_code(&[case(3), case(2)]), 2);
        assert_eq!(exit_code(&[case(2), case(1), case(3)]), 1);
    }

    #[test]
    fn two_files_with_one_stem_are_refused() {
        let a = PathBuf::from("a/fl-pd.toml");
        let b = PathBuf::from("b/fl-pd.toml");
        assert!(check_stems(&[a.clone(), PathBuf::from("a/x.toml")]).is_ok());
        let e = check_stems(&[a, b]).unwrap_err();
        assert!(e.contains("fl-pd.mcap"), "{e}");
        assert_eq!(
            golden_path(Path::new("g"), Path::new("s/q.toml")),
            PathBuf::from("g/q.mcap")
        );
    }
}
