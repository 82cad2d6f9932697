//! `hilo soak --duration SECONDS`: a long lockstep run that checks the loop loses or
//! duplicates nothing and that no process grows (RSS sampled from /proc). Not part of
//! the default test run; the figures go to docs/reliability.md.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hilo_cli::supervise::{describe, stop_all, wait_all, Proc, Sink, Spec};
use hilo_cli::WaitMode;
use serde::Serialize;
use shared::report::{write_json, RunSummary};

#[derive(clap::Args, Debug, Clone)]
pub struct SoakArgs {
    /// Wall-clock length of the soak, s.
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Scenario (default: the built-in fl-pd).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    /// How plant and controller wait for each other.
    #[arg(long, value_enum, default_value_t = WaitMode::Hybrid)]
    pub wait: WaitMode,
    /// Write the soak report (JSON) here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
}

#[derive(Debug, Default, Serialize, Clone)]
pub struct RoleRss {
    pub role: String,
    pub pid: u32,
    /// RSS after the warm-up, KiB.
    pub rss_start_kib: u64,
    /// Last RSS seen before the end, KiB.
    pub rss_end_kib: u64,
    pub growth_kib: i64,
}

#[derive(Debug, Default, Serialize)]
pub struct SoakReport {
    pub wall_s: f64,
    pub cycles: u64,
    pub cycles_per_s: f64,
    pub answered_cycles: u64,
    /// Samples the monitor missed (it never slows the loop; see stalls/steal).
    pub monitor_lost_samples: u64,
    pub duplicate_torques: u64,
    /// Benign identical re-answers to re-sent states.
    pub repeated_torques: u64,
    pub stale_torques: u64,
    pub deadline_misses: u64,
    pub stalls: u64,
    pub steal_ns: u64,
    pub round_trip_p50_ns: u64,
    pub round_trip_p99_ns: u64,
    pub round_trip_max_ns: u64,
    pub rss: Vec<RoleRss>,
    pub pass: bool,
    pub problems: Vec<String>,
}

/// Largest RSS growth a role may show over a soak.
const MAX_GROWTH_KIB: i64 = 1024;

fn rss_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// (pid, role) of the direct children of `parent`.
fn roles_of(parent: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in rd.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let Some(close) = stat.rfind(')') else {
            continue;
        };
        let ppid = stat[close + 2..]
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse::<u32>().ok());
        if ppid == Some(parent) {
            let cmd = std::fs::read_to_string(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            out.push((pid, cmd.split('\0').nth(1).unwrap_or("?").to_string()));
        }
    }
    out
}

/// Start `hilo run` in lockstep, in a process group of its own.
fn start_run(args: &SoakArgs, session: &str, summary_path: &Path) -> Result<Proc, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    // Lockstep runs far faster than real time: give it more simulated time than it can
    // use, and stop it by signal when the wall-clock duration is over.
    let mut run = vec!["run".to_string()];
    if let Some(s) = &args.scenario {
        run.push(s.display().to_string());
    }
    run.extend([
        "--lockstep".to_string(),
        "--headless".into(),
        "--duration=1e7".into(),
        format!("--wait={}", args.wait.as_str()),
        format!("--session={session}"),
        format!("--summary={}", summary_path.display()),
    ]);
    let mut spec = Spec::new("hilo run", &exe, run);
    spec.stdout = Sink::Null;
    Proc::start(&spec).map_err(|e| e.to_string())
}

/// The roles' RSS once the warm-up is over.
fn first_rss(run: &Proc) -> Vec<RoleRss> {
    roles_of(run.child.id())
        .into_iter()
        .map(|(pid, role)| {
            let k = rss_kib(pid).unwrap_or(0);
            RoleRss {
                role,
                pid,
                rss_start_kib: k,
                rss_end_kib: k,
                growth_kib: 0,
            }
        })
        .collect()
}

/// Let the run go for the soak's duration, sampling the roles' RSS; an error if it
/// ended on its own.
fn watch(args: &SoakArgs, run: &mut Proc, t0: Instant) -> Result<Vec<RoleRss>, String> {
    let warmup = Duration::from_secs_f64((args.duration * 0.05).clamp(1.0, 10.0));
    let mut rss: Vec<RoleRss> = Vec::new();
    let mut last_print = Instant::now();
    while t0.elapsed().as_secs_f64() < args.duration {
        std::thread::sleep(Duration::from_millis(200));
        if let Some(s) = run.poll() {
            return Err(format!("the run ended early: it {}", describe(&s)));
        }
        if rss.is_empty() && t0.elapsed() >= warmup {
            rss = first_rss(run);
        }
        for r in rss.iter_mut() {
            if let Some(k) = rss_kib(r.pid) {
                r.rss_end_kib = k;
                r.growth_kib = k as i64 - r.rss_start_kib as i64;
            }
        }
        if last_print.elapsed() > Duration::from_secs(30) {
            last_print = Instant::now();
            let growth: Vec<String> = rss
                .iter()
                .map(|r| format!("{} {:+} KiB", r.role, r.growth_kib))
                .collect();
            shared::say!(
                "hilo soak: {:.0} s, RSS growth: {}",
                t0.elapsed().as_secs_f64(),
                growth.join(", ")
            );
        }
    }
    Ok(rss)
}

/// Stop the run as Ctrl-C would (the whole group at once), and give it time to write
/// its summary.
fn stop(mut run: Proc) {
    run.signal(libc::SIGINT);
    let runs = std::slice::from_mut(&mut run);
    if !wait_all(runs, Instant::now() + Duration::from_secs(30)) {
        stop_all(runs, Duration::from_secs(5));
    }
}

pub fn run(args: &SoakArgs) -> i32 {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        shared::say!(
            "hilo soak: error: --duration {}: must be a number of seconds > 0",
            args.duration
        );
        return 2;
    }
    let session = format!("soak-{}", std::process::id());
    let summary_path = std::env::temp_dir().join(format!("hilo-soak-{}.json", std::process::id()));
    let mut child = match start_run(args, &session, &summary_path) {
        Ok(c) => c,
        Err(e) => {
            shared::say!("hilo soak: error: cannot start hilo run: {e}");
            return 1;
        }
    };
    shared::say!(
        "hilo soak: {} s of lockstep ({}), session `{session}`",
        args.duration,
        args.wait.as_str()
    );
    let t0 = Instant::now();
    let watched = watch(args, &mut child, t0);
    stop(child);
    let rss = match watched {
        Ok(rss) => rss,
        Err(e) => {
            shared::say!("hilo soak: error: {e}");
            return 1;
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let summary: RunSummary = match hilo_cli::supervise::read_json(&summary_path).ok() {
        Some(s) => s,
        None => {
            shared::say!("hilo soak: error: the run wrote no summary");
            return 1;
        }
    };
    let _ = std::fs::remove_file(&summary_path);
    finish(args, summary, rss, wall_s)
}

/// Judge the soak from the run's summary and the RSS samples; print and write the report.
fn finish(args: &SoakArgs, summary: RunSummary, rss: Vec<RoleRss>, wall_s: f64) -> i32 {
    // The loop itself must lose and duplicate nothing. The monitor may fall behind
    // when the machine is overloaded (it never slows the loop); its losses are
    // reported, with the stalls and steal time that explain them, not failed on.
    let mut problems = Vec::new();
    if summary.plant.duplicate_torques > 0 {
        problems.push(format!(
            "{} duplicated torques",
            summary.plant.duplicate_torques
        ));
    }
    if summary.plant.stale_torques > 0 {
        problems.push(format!("{} stale torques", summary.plant.stale_torques));
    }
    if summary.plant.answered_cycles != summary.plant.cycles {
        problems.push(format!(
            "{} of {} cycles answered",
            summary.plant.answered_cycles, summary.plant.cycles
        ));
    }
    if rss.len() < 3 {
        problems.push(format!("sampled RSS of {} roles, expected 3", rss.len()));
    }
    for r in &rss {
        if r.growth_kib > MAX_GROWTH_KIB {
            problems.push(format!("{} grew by {} KiB", r.role, r.growth_kib));
        }
    }
    let report = SoakReport {
        wall_s,
        cycles: summary.plant.cycles,
        cycles_per_s: summary.plant.cycles as f64 / wall_s,
        answered_cycles: summary.plant.answered_cycles,
        monitor_lost_samples: summary.lost_samples,
        duplicate_torques: summary.plant.duplicate_torques,
        repeated_torques: summary.plant.repeated_torques,
        stale_torques: summary.plant.stale_torques,
        deadline_misses: summary.plant.deadline_misses,
        stalls: summary.plant.stalls,
        steal_ns: summary.plant.steal_ns,
        round_trip_p50_ns: summary.plant.round_trip_ns.p50,
        round_trip_p99_ns: summary.plant.round_trip_ns.p99,
        round_trip_max_ns: summary.plant.round_trip_ns.max,
        rss,
        pass: problems.is_empty(),
        problems,
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&report).unwrap_or_default()
    );
    if let Some(p) = &args.report {
        if let Err(e) = write_json(p, &report) {
            shared::say!("hilo soak: error: {}: {e}", p.display());
            return 1;
        }
    }
    if report.pass {
        shared::say!("hilo soak: PASS");
        0
    } else {
        shared::say!("hilo soak: FAIL: {}", report.problems.join("; "));
        1
    }
}
