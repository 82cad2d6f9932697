//! `hilo bench`: the latency benchmark (docs/performance.md). Runs same-run baselines (atomic
//! floor, raw iceoryx2 ping-pong, Unix-socket ping-pong blocking and spinning,
//! clock_nanosleep wake-ups) and the loop matrix, and writes a Markdown report, a JSON
//! document with the ratios, and HdrHistogram interval logs. See docs/performance.md.

pub mod baselines;
pub mod gap;
pub mod matrix;
pub mod pairs;
pub mod report;
pub mod zenoh_cells;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hilo_cli::WaitMode;
use shared::histogram::fmt_ns;

use baselines::PeerResult;
use matrix::{CellSpec, Controller, Mode, RT_PRIO};
use report::{Baseline, BenchReport, Meta};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    /// A small subset of the matrix and the baselines, and shorter pairs (≈ 2 minutes).
    #[arg(long)]
    pub quick: bool,
    /// Output directory: report.md, bench.json, hlog/ (HdrHistogram logs), logs/.
    /// Default: target/bench/<UTC time>.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write the JSON document here.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Also write the Markdown report here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
    /// Scenario files, one per controller under test. Default: every scenarios/*.toml.
    #[arg(long, value_delimiter = ',', value_name = "FILE,…")]
    pub scenarios: Vec<PathBuf>,
    /// Wait modes (default: spin,event).
    #[arg(long, value_delimiter = ',', value_enum, value_name = "spin,event")]
    pub waits: Vec<WaitMode>,
    /// Modes: lockstep and/or paced rates in Hz or with a k suffix (default: lockstep,1k,5k,10k,20k).
    #[arg(long, value_delimiter = ',', value_name = "lockstep,1k,…")]
    pub modes: Vec<String>,
    /// Monitors attached (default: 0,1,4,16).
    #[arg(long, value_delimiter = ',', value_name = "N,…")]
    pub monitors: Vec<u32>,
    /// Pinning + SCHED_FIFO + mlockall on and/or off (default: on,off).
    #[arg(long, value_delimiter = ',', value_enum, value_name = "on,off")]
    pub rt: Vec<OnOff>,
    /// Length of each paced cell and each nanosleep baseline, s.
    #[arg(long, default_value_t = 3.0, value_name = "S")]
    pub cell_seconds: f64,
    /// Paced cells and nanosleep baselines run at least this many cycles (a 1 kHz p99
    /// needs thousands of samples), even if that is longer than --cell-seconds.
    #[arg(long, default_value_t = 5000, value_name = "N")]
    pub min_paced_cycles: u64,
    /// Cycles of each lockstep spin cell (event cells run a tenth of this).
    #[arg(long, default_value_t = 200_000, value_name = "N")]
    pub lockstep_cycles: u64,
    /// Length of the paced 10 kHz spin soak cell, s (0: none; --quick: none).
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    pub soak: f64,
    /// Round trips of each spinning ping-pong baseline (blocking ones run a fifth).
    #[arg(long, default_value_t = 100_000, value_name = "N")]
    pub iters: u64,
    /// Do not run the gap detector threads.
    #[arg(long)]
    pub no_gap_detector: bool,
    /// Gap detector wake-up period, µs. Each wake-up preempts whatever runs on that CPU
    /// (a few µs), so a short period shows in the loop's p99.9; a stall is detected
    /// when it lasts ≥ 10 ms + up to one period.
    #[arg(long, default_value_t = 10_000, value_name = "US")]
    pub gap_period_us: u64,
    /// Run the monitor dimension for the reference controller (fl-pd) only; the other
    /// controllers get the first --monitors value. Cuts the full matrix by ~4× per controller.
    #[arg(long)]
    pub monitors_ref_only: bool,
    /// Do not run the same-run baseline of the monitor tap: by default every cell with 16
    /// monitors has a twin whose monitors subscribe to the loop's services directly
    /// (`monitor --feed direct`), which shows what the tap saves.
    #[arg(long)]
    pub no_direct_baseline: bool,
    /// Interleaved loop/baseline pairs the headline ratios are the median of (each a
    /// short round of their cells and baselines, alternating); the spread is reported.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub pairs: u32,
    /// Only the same-run cells of the loop over Zenoh and their iceoryx2 twins
    /// (lockstep and paced 1 kHz; they are part of every other plan too).
    #[arg(long)]
    pub zenoh_only: bool,
    /// Print the plan and exit.
    #[arg(long)]
    pub list: bool,
    /// Do not measure: re-render the Markdown report of an earlier run's bench.json
    /// (to stdout, or to --report PATH).
    #[arg(long, value_name = "BENCH.json")]
    pub render: Option<PathBuf>,
}

/// How the gap detector runs during each cell and baseline.
pub struct GapConfig {
    pub enabled: bool,
    pub period_ns: u64,
    pub cpus: Vec<usize>,
}

impl GapConfig {
    pub fn start(&self) -> Option<gap::GapDetector> {
        self.enabled
            .then(|| gap::GapDetector::start(&self.cpus, self.period_ns, true))
    }
    fn describe(&self) -> String {
        if self.enabled {
            format!(
                "one SCHED_FIFO 99 thread per CPU ({}), {} µs period, ≥ 10 ms late = gap",
                self.cpus.len(),
                self.period_ns / 1000
            )
        } else {
            "off".into()
        }
    }
}

/// One baseline to run.
#[derive(Clone, Debug)]
pub struct BaselineSpec {
    pub kind: &'static str,
    pub wait: &'static str,
    pub rt: bool,
    pub rate_hz: u32,
    pub iters: u64,
    pub warmup: u64,
    /// The interleaved pair (round) of the headline ratios this belongs to.
    pub pair: Option<u32>,
}

impl BaselineSpec {
    fn expected_s(&self) -> f64 {
        let per = match (self.kind, self.wait) {
            ("nanosleep", _) => 1.0 / self.rate_hz.max(1) as f64,
            ("floor", _) => 0.5e-6,
            (_, "spin") => 3e-6,
            _ => 100e-6,
        };
        (self.iters + self.warmup) as f64 * per + 0.3
    }
    fn label(&self) -> String {
        let b = Baseline {
            kind: self.kind.into(),
            wait: self.wait.into(),
            rt: self.rt,
            rate_hz: self.rate_hz,
            pair: self.pair,
            ..Baseline::default()
        };
        b.id()
    }
}

pub enum Item {
    Baseline(BaselineSpec),
    Cell(CellSpec),
}

impl Item {
    fn expected_s(&self) -> f64 {
        match self {
            Item::Baseline(b) => b.expected_s(),
            Item::Cell(c) => c.expected_s(),
        }
    }
    fn label(&self) -> String {
        match self {
            Item::Baseline(b) => format!("baseline {}", b.label()),
            Item::Cell(c) => format!("cell {}", c.id()),
        }
    }
}

/// The controllers under test: the given scenario files, or every `scenarios/*.toml`.
pub fn controllers(given: &[PathBuf]) -> Vec<Controller> {
    let mut files: Vec<PathBuf> = given.to_vec();
    if files.is_empty() {
        if let Ok(rd) = std::fs::read_dir("scenarios") {
            files = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
        }
        files.sort();
    }
    let discovered = given.is_empty();
    let mut out = Vec::new();
    for f in files {
        match shared::scenario::Scenario::load(Some(&f)) {
            // An external controller process (`controller.command`) is not a law `hilo
            // controller` can run: found by the default scan, it is not a bench subject.
            Ok(s)
                if discovered
                    && matches!(s.controller, shared::scenario::ControllerConfig::Command(_)) => {}
            Ok(s) => out.push(Controller {
                scenario: f.clone(),
                name: s.name.clone(),
                kind: s.controller.kind().as_str().to_string(),
                rate_hz: s.run.rate_hz,
                joints: s.n_joints(),
            }),
            Err(e) => shared::say!("hilo bench: skipping {}: {e}", f.display()),
        }
    }
    // The reference controller first: fl-pd, the loop's default.
    out.sort_by_key(|c| c.name != "fl-pd");
    out
}

/// Build the plan: baselines first, then the cells, the soak cell last.
pub fn plan(a: &BenchArgs, ctrls: &[Controller]) -> Result<Vec<Item>, String> {
    let waits = if a.waits.is_empty() {
        vec![WaitMode::Spin, WaitMode::Event, WaitMode::Hybrid]
    } else {
        a.waits.clone()
    };
    let modes: Vec<Mode> = if a.modes.is_empty() {
        vec![
            Mode::Lockstep,
            Mode::Paced(1000),
            Mode::Paced(5000),
            Mode::Paced(10_000),
            Mode::Paced(20_000),
        ]
    } else {
        a.modes
            .iter()
            .map(|m| {
                Mode::parse(m).ok_or_else(|| format!("--modes: `{m}` is not lockstep or a rate"))
            })
            .collect::<Result<_, _>>()?
    };
    let monitors = if a.monitors.is_empty() {
        vec![0, 1, 4, 16]
    } else {
        a.monitors.clone()
    };
    if monitors.iter().any(|&m| m > 16) {
        return Err("--monitors: at most 16 (the services allow 16 monitors)".into());
    }
    let rts: Vec<bool> = if a.rt.is_empty() {
        vec![true, false]
    } else {
        a.rt.iter().map(|r| *r == OnOff::On).collect()
    };
    if !(a.cell_seconds.is_finite() && a.cell_seconds > 0.0) {
        return Err("--cell-seconds must be > 0".into());
    }
    if ctrls.is_empty() {
        return Err("no usable scenario files (give --scenarios)".into());
    }
    if a.zenoh_only {
        return Ok(zenoh_cells::items(a, &ctrls[0]));
    }
    let spin_iters = a.iters.max(100);
    let block_iters = (a.iters / 5).max(100);
    let mut items = Vec::new();
    let bl = |kind, wait, rt, rate_hz, iters: u64| {
        Item::Baseline(BaselineSpec {
            kind,
            wait,
            rt,
            rate_hz,
            iters,
            warmup: (iters / 10).max(10),
            pair: None,
        })
    };
    let cell = |wait, mode, c: &Controller, monitors, rt, seconds: f64| {
        let seconds = match mode {
            Mode::Paced(hz) => seconds.max(a.min_paced_cycles as f64 / hz as f64),
            Mode::Lockstep => seconds,
        };
        let cycles = match wait {
            WaitMode::Spin | WaitMode::Hybrid => a.lockstep_cycles,
            WaitMode::Event => (a.lockstep_cycles / 10).max(100),
        };
        Item::Cell(CellSpec {
            wait,
            mode,
            controller: c.clone(),
            monitors,
            rt,
            seconds,
            cycles,
            soak: false,
            direct_feed: false,
            pair: None,
            zenoh: false,
        })
    };
    // The twin of a 16-monitor cell whose monitors bypass the plant's tap.
    let direct = |item: Item| match item {
        Item::Cell(mut c) => {
            c.direct_feed = true;
            Item::Cell(c)
        }
        other => other,
    };
    let secs = a.cell_seconds;
    let ns_iters = |hz: u32| ((hz as f64 * secs) as u64).max(a.min_paced_cycles.max(100));
    if a.quick {
        // The pairs carry the ratios' inputs; besides them: the floor, the event
        // transport, every controller's compute, the monitors, event and 10 kHz cells.
        let r = &ctrls[0];
        items.push(bl("floor", "spin", true, 0, spin_iters));
        items.push(bl("iceoryx2", "event", true, 0, block_iters));
        for c in &ctrls[1..] {
            items.push(cell(WaitMode::Spin, Mode::Lockstep, c, 0, true, secs));
        }
        items.push(cell(WaitMode::Spin, Mode::Lockstep, r, 16, true, secs));
        if !a.no_direct_baseline {
            items.push(direct(cell(
                WaitMode::Spin,
                Mode::Lockstep,
                r,
                16,
                true,
                secs,
            )));
        }
        items.push(cell(WaitMode::Event, Mode::Lockstep, r, 0, true, secs));
        items.push(cell(WaitMode::Event, Mode::Paced(1000), r, 0, true, secs));
        items.push(cell(WaitMode::Spin, Mode::Paced(10_000), r, 0, true, secs));
        items.extend(zenoh_cells::items(a, r));
        items.extend(pair_rounds(a, r, true)?);
        return Ok(items);
    }
    items.push(bl("floor", "spin", true, 0, spin_iters));
    items.extend(zenoh_cells::items(a, &ctrls[0]));
    for &rt in &rts {
        for &w in &waits {
            let (ws, n) = match w {
                WaitMode::Spin => ("spin", spin_iters),
                WaitMode::Event => ("event", block_iters),
                // No transport-only counterpart: its cells compare with spin and event.
                WaitMode::Hybrid => continue,
            };
            items.push(bl("iceoryx2", ws, rt, 0, n));
            items.push(bl("uds", ws, rt, 0, n));
        }
        for m in &modes {
            if let Mode::Paced(hz) = m {
                items.push(bl("nanosleep", "sleep", rt, *hz, ns_iters(*hz)));
            }
        }
        // The wake-up ratio needs the 1 kHz nanosleep figure even if 1 kHz is not a mode.
        if !modes.contains(&Mode::Paced(1000)) {
            items.push(bl("nanosleep", "sleep", rt, 1000, ns_iters(1000)));
        }
    }
    for &rt in &rts {
        for &w in &waits {
            for &m in &modes {
                for (ci, c) in ctrls.iter().enumerate() {
                    let mons = if a.monitors_ref_only && ci > 0 {
                        &monitors[..1]
                    } else {
                        &monitors[..]
                    };
                    for &mon in mons {
                        items.push(cell(w, m, c, mon, rt, secs));
                        if mon == 16 && !a.no_direct_baseline {
                            items.push(direct(cell(w, m, c, mon, rt, secs)));
                        }
                    }
                }
            }
        }
    }
    items.extend(pair_rounds(a, &ctrls[0], rts.contains(&true))?);
    if a.soak > 0.0 {
        if let Item::Cell(mut c) = cell(
            WaitMode::Spin,
            Mode::Paced(10_000),
            &ctrls[0],
            0,
            rts.contains(&true),
            a.soak,
        ) {
            c.soak = true;
            items.push(Item::Cell(c));
        }
    }
    Ok(items)
}

/// The headline ratios' inputs as `--pairs` rounds (docs/performance.md, "Ratios
/// from pairs"): in each, baselines and loop cells of the reference controller
/// alternate (B L B L …), so every ratio's two sides run seconds apart; every other
/// round runs in reverse order. `--quick` rounds are shorter (a quarter of the cycles
/// and round trips, paced cells at least 3000 cycles instead of --min-paced-cycles).
pub fn pair_rounds(a: &BenchArgs, r: &Controller, rt: bool) -> Result<Vec<Item>, String> {
    if a.pairs == 0 {
        return Err("--pairs must be ≥ 1 (5 or more for a stable median)".into());
    }
    let scale = if a.quick { 4 } else { 1 };
    let spin_iters = (a.iters / scale).max(100);
    let block_iters = (a.iters / 5 / scale).max(100);
    let lockstep = (a.lockstep_cycles / scale).max(100);
    let min_paced = if a.quick {
        a.min_paced_cycles.min(3000)
    } else {
        a.min_paced_cycles
    };
    let paced_s = a.cell_seconds.max(min_paced as f64 / 1000.0);
    let ns_iters = ((1000.0 * paced_s) as u64).max(100);
    let mut out = Vec::new();
    for k in 0..a.pairs {
        let bl = |kind, wait, rate_hz, iters: u64| {
            Item::Baseline(BaselineSpec {
                kind,
                wait,
                rt,
                rate_hz,
                iters,
                warmup: (iters / 10).max(10),
                pair: Some(k),
            })
        };
        let cell = |wait, mode| {
            Item::Cell(CellSpec {
                wait,
                mode,
                controller: r.clone(),
                monitors: 0,
                rt,
                seconds: paced_s,
                cycles: lockstep,
                soak: false,
                direct_feed: false,
                pair: Some(k),
                zenoh: false,
            })
        };
        let mut round = vec![
            bl("iceoryx2", "spin", 0, spin_iters),
            cell(WaitMode::Spin, Mode::Lockstep),
            bl("uds", "spin", 0, spin_iters),
            cell(WaitMode::Hybrid, Mode::Lockstep),
            bl("uds", "event", 0, block_iters),
            cell(WaitMode::Spin, Mode::Paced(1000)),
            bl("nanosleep", "sleep", 1000, ns_iters),
            cell(WaitMode::Hybrid, Mode::Paced(1000)),
        ];
        if k % 2 == 1 {
            round.reverse();
        }
        out.extend(round);
    }
    Ok(out)
}

/// A one-line progress display: `[i/n] elapsed, ETA, what runs now`.
struct Progress {
    t0: Instant,
    total_s: f64,
    done_s: f64,
    n: usize,
    tty: bool,
}

impl Progress {
    fn show(&self, i: usize, label: &str) {
        let el = self.t0.elapsed().as_secs_f64();
        // Scale the estimate by how the finished items compared with theirs.
        let scale = if self.done_s > 1.0 {
            el / self.done_s
        } else {
            1.0
        };
        let eta = ((self.total_s - self.done_s) * scale).max(0.0);
        let width = 24;
        let filled = (width as f64 * self.done_s / self.total_s.max(1e-9)).round() as usize;
        let bar: String = "#".repeat(filled.min(width)) + &"-".repeat(width - filled.min(width));
        let line = format!(
            "[{bar}] {}/{} {:>4.0}s elapsed, ~{:.0}s left  {label}",
            i + 1,
            self.n,
            el,
            eta
        );
        if self.tty {
            eprint!("\r\x1b[2K{line}");
        } else {
            shared::say!("{line}");
        }
    }
    fn finish(&self) {
        if self.tty {
            shared::say!();
        }
    }
}

fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

fn command_output(cmd: &str, args: &[&str]) -> String {
    std::process::Command::new(cmd)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// Run one baseline: its peer processes (echo side on CPU 0, measuring side on CPU 1).
fn run_baseline(
    exe: &Path,
    b: &BaselineSpec,
    dir: &Path,
    idx: usize,
    gaps: &GapConfig,
) -> Baseline {
    let id = b.label();
    let logs = dir.join("logs");
    let _ = std::fs::create_dir_all(&logs);
    let _ = std::fs::create_dir_all(dir.join("hlog"));
    let out = dir.join(format!("logs/{id}.json"));
    let hlog_rel = format!("hlog/baseline-{id}.hlog");
    let name = match b.kind {
        "uds" => std::env::temp_dir()
            .join(format!("hilo-bench-{}-{idx}.sock", std::process::id()))
            .display()
            .to_string(),
        _ => format!("hilo_bench{}", std::process::id()),
    };
    let (peer_kind, echo_kind) = match b.kind {
        "floor" => ("floor", None),
        "iceoryx2" => ("iox-ping", Some("iox-pong")),
        "uds" => ("uds-ping", Some("uds-pong")),
        _ => ("nanosleep", None),
    };
    let args = |kind: &str, cpu: usize, measuring: bool| -> Vec<String> {
        let mut v = vec![
            "bench-peer".to_string(),
            kind.to_string(),
            format!("--name={name}"),
            format!("--wait={}", if b.wait == "spin" { "spin" } else { "event" }),
            format!("--iters={}", b.iters),
            format!("--warmup={}", b.warmup),
        ];
        if b.rate_hz > 0 {
            v.push(format!("--rate={}", b.rate_hz));
        }
        if b.rt && kind != "floor" {
            v.push(format!("--cpu={cpu}"));
            v.push(format!("--fifo={RT_PRIO}"));
            v.push("--mlock".into());
        }
        if measuring {
            v.push(format!("--out={}", out.display()));
            v.push(format!("--hist-log={}", dir.join(&hlog_rel).display()));
        }
        v
    };
    let load = matrix::load1();
    let det = gaps.start();
    let steal0 = shared::clock::steal_ns().unwrap_or(0);
    let mut procs = Vec::new();
    let mut failure = None;
    if let Some(e) = echo_kind {
        match matrix::start(
            exe,
            &args(e, 0, false),
            &logs.join(format!("{id}.echo.log")),
            e,
        ) {
            Ok(p) => procs.push(p),
            Err(e) => failure = Some(e),
        }
    }
    match matrix::start(
        exe,
        &args(peer_kind, 1, true),
        &logs.join(format!("{id}.log")),
        peer_kind,
    ) {
        Ok(p) => procs.push(p),
        Err(e) => failure = Some(e),
    }
    if !procs.is_empty() {
        let main = procs.len() - 1;
        let timeout = Duration::from_secs_f64(b.expected_s() * 4.0 + 8.0);
        let f = if failure.is_some() {
            matrix::supervise(&mut procs, main, Duration::ZERO, Duration::ZERO)
        } else {
            matrix::supervise(&mut procs, main, timeout, Duration::from_secs(2))
        };
        failure = failure.or(f);
    }
    let steal = shared::clock::steal_ns()
        .unwrap_or(0)
        .saturating_sub(steal0);
    let gaps_seen = det.map(|d| d.stop().0).unwrap_or_default();
    let result: PeerResult = std::fs::read_to_string(&out)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    if result.iters == 0 && failure.is_none() {
        failure = Some("the measuring peer wrote no result".into());
    }
    let _ = std::fs::remove_file(&out);
    Baseline {
        kind: b.kind.into(),
        wait: b.wait.into(),
        rt: b.rt,
        rate_hz: b.rate_hz,
        result,
        steal_ns: steal,
        gaps: gaps_seen,
        load1: load,
        hist_log: hlog_rel,
        failure,
        pair: b.pair,
    }
}

/// Remove the one `…global_mgmt` file iceoryx2 leaves in /dev/shm per prefix even
/// after a clean exit, for the prefixes this bench used.
fn remove_prefix_leftovers(prefixes: &[String]) {
    if let Ok(rd) = std::fs::read_dir("/dev/shm") {
        for e in rd.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            if n.contains("global_mgmt") && prefixes.iter().any(|p| n.starts_with(p.as_str())) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

pub fn run(a: &BenchArgs) -> i32 {
    match run_inner(a) {
        Ok(()) => 0,
        Err(e) => {
            shared::say!("hilo bench: error: {e}");
            2
        }
    }
}

fn run_inner(a: &BenchArgs) -> Result<(), String> {
    if let Some(p) = &a.render {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let mut rep: BenchReport =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
        // Targets again from the stored figures (their notes may have changed format).
        let reference = rep
            .cells
            .iter()
            .find(|c| c.scenario == "fl-pd")
            .or(rep.cells.first())
            .map(|c| c.scenario.clone())
            .unwrap_or_default();
        rep.targets = report::targets(&rep.ratios, &rep.cells, rep.soak.as_deref(), &reference);
        rep.monitor_effect = report::monitor_effect(&rep.cells);
        if let Some(j) = &a.json {
            let json = serde_json::to_string_pretty(&rep).map_err(|e| e.to_string())? + "\n";
            std::fs::write(j, json).map_err(|e| format!("{}: {e}", j.display()))?;
        }
        let md = report::markdown(&rep);
        match &a.report {
            Some(out) => std::fs::write(out, md).map_err(|e| format!("{}: {e}", out.display()))?,
            None => print!("{md}"),
        }
        return Ok(());
    }
    let ctrls = controllers(&a.scenarios);
    let items = plan(a, &ctrls)?;
    let total_s: f64 = items.iter().map(|i| i.expected_s()).sum();
    if a.list {
        for i in &items {
            println!("{:>6.1}s  {}", i.expected_s(), i.label());
        }
        println!(
            "{} items, about {:.0} s (+ start-up of each)",
            items.len(),
            total_s
        );
        return Ok(());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find own executable: {e}"))?;
    let stamp = utc_now().replace([' ', ':'], "-");
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/bench").join(&stamp));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    shared::signals::install();
    let ncpu = std::thread::available_parallelism().map_or(1, |n| n.get());
    let gaps = GapConfig {
        enabled: !a.no_gap_detector,
        period_ns: a.gap_period_us.max(100) * 1000,
        cpus: (0..ncpu).collect(),
    };
    let mut meta = Meta {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        started_utc: utc_now(),
        kernel: command_output("uname", &["-r"]),
        cpus: ncpu,
        load_before: loadavg(),
        quick: a.quick,
        gap_detector: gaps.describe(),
        git_rev: command_output("git", &["rev-parse", "--short", "HEAD"]),
        ..Meta::default()
    };
    shared::say!(
        "hilo bench: {} items ({} controller(s): {}), about {:.0} s; output in {}; load average {}",
        items.len(),
        ctrls.len(),
        ctrls
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        total_s,
        dir.display(),
        meta.load_before
    );
    let steal0 = shared::clock::steal_ns().unwrap_or(0);
    let t0 = Instant::now();
    let mut prog = Progress {
        t0,
        total_s,
        done_s: 0.0,
        n: items.len(),
        tty: std::io::stderr().is_terminal(),
    };
    let mut rep = BenchReport::default();
    let soak_idx = (!a.quick && a.soak > 0.0).then(|| items.len() - 1);
    for (i, item) in items.iter().enumerate() {
        if shared::signals::stop_requested() {
            shared::say!("\nhilo bench: interrupted; writing what was measured");
            break;
        }
        prog.show(i, &item.label());
        match item {
            Item::Baseline(b) => {
                let r = run_baseline(&exe, b, &dir, i, &gaps);
                if let Some(f) = &r.failure {
                    shared::say!("\nhilo bench: baseline {}: {f}", r.id());
                }
                rep.baselines.push(r);
            }
            Item::Cell(c) => {
                let r = matrix::run_cell(&exe, c, &dir, i, &gaps);
                if let Some(f) = &r.failure {
                    shared::say!("\nhilo bench: cell {}: {f}", r.id);
                }
                if Some(i) == soak_idx {
                    rep.soak = Some(r.id.clone());
                }
                rep.cells.push(r);
            }
        }
        prog.done_s += item.expected_s();
    }
    prog.finish();
    remove_prefix_leftovers(&[
        format!("hilo_bench{}_", std::process::id()),
        format!("hilo_bench{}c", std::process::id()),
    ]);
    let _ = std::fs::remove_dir_all(dir.join("tmp"));

    meta.wall_s = t0.elapsed().as_secs_f64();
    meta.load_after = loadavg();
    meta.steal_total_ns = shared::clock::steal_ns()
        .unwrap_or(0)
        .saturating_sub(steal0);
    let reference = ctrls[0].name.clone();
    rep.ratios = pairs::paired_ratios(&rep.cells, &rep.baselines, &reference);
    rep.compute_p999_ns_max = rep.ratios.compute_p999_ns_max;
    rep.compute_p999_ns_max_4dof = rep.ratios.compute_p999_ns_max_4dof;
    rep.compute_p999_ns_by_controller = report::compute_by_controller(&rep.cells);
    rep.monitor_effect = report::monitor_effect(&rep.cells);
    rep.targets = report::targets(&rep.ratios, &rep.cells, rep.soak.as_deref(), &reference);
    rep.meta = meta;

    let json = serde_json::to_string_pretty(&rep).map_err(|e| e.to_string())? + "\n";
    let md = report::markdown(&rep);
    let write = |p: &Path, text: &str| {
        if let Some(d) = p.parent() {
            let _ = std::fs::create_dir_all(d);
        }
        std::fs::write(p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    write(&dir.join("bench.json"), &json)?;
    write(&dir.join("report.md"), &md)?;
    if let Some(p) = &a.json {
        write(p, &json)?;
    }
    if let Some(p) = &a.report {
        write(p, &md)?;
    }
    print_summary(&rep);
    shared::say!(
        "hilo bench: done in {:.0} s: {}/report.md, {}/bench.json, {}/hlog/",
        rep.meta.wall_s,
        dir.display(),
        dir.display(),
        dir.display()
    );
    Ok(())
}

fn print_summary(r: &BenchReport) {
    let q = &r.ratios;
    let f = |key: &str, v: Option<f64>| pairs::fmt_with_spread(q, key, v);
    println!(
        "ratios (this run; median of {} interleaved pairs, min–max beside):",
        q.pairs
    );
    for (key, v) in [
        ("loop_vs_iceoryx2_p50", q.loop_vs_iceoryx2_p50),
        (
            "loop_transport_vs_iceoryx2_p50",
            q.loop_transport_vs_iceoryx2_p50,
        ),
        ("loop_vs_uds_p50", q.loop_vs_uds_p50),
        ("loop_vs_uds_spin_p50", q.loop_vs_uds_spin_p50),
        ("loop_vs_floor_p50", q.loop_vs_floor_p50),
        ("wake_vs_nanosleep_p99", q.wake_vs_nanosleep_p99),
        (
            "wake_vs_nanosleep_p99_hybrid",
            q.wake_vs_nanosleep_p99_hybrid,
        ),
        ("wake_vs_nanosleep_p99_event", q.wake_vs_nanosleep_p99_event),
        ("hybrid_vs_spin_lockstep_p50", q.hybrid_vs_spin_lockstep_p50),
        ("hybrid_vs_uds_p50", q.hybrid_vs_uds_p50),
        ("hybrid_vs_spin_paced1k_p50", q.hybrid_vs_spin_paced1k_p50),
        (
            "paced1k_hybrid_cpu_plant_pct",
            q.paced1k_hybrid_cpu_plant_pct,
        ),
        (
            "paced1k_hybrid_cpu_controller_pct",
            q.paced1k_hybrid_cpu_controller_pct,
        ),
    ] {
        println!("  {key:<34} {}", f(key, v));
    }
    println!(
        "  {:<34} {}",
        "compute_p999_ns_max",
        q.compute_p999_ns_max.map_or("—".to_string(), fmt_ns)
    );
    println!(
        "  {:<34} {}",
        "compute_p999_ns_max_4dof",
        q.compute_p999_ns_max_4dof.map_or("—".to_string(), fmt_ns)
    );
    for line in zenoh_cells::summary_lines(&r.cells) {
        println!("{line}");
    }
    for t in &r.targets {
        println!(
            "  target {:<40} want {:<10} {}",
            t.name,
            t.want,
            match t.met {
                Some(true) => "met",
                Some(false) => "MISSED",
                None => "not measured",
            }
        );
    }
    let failed = r.cells.iter().filter(|c| c.failure.is_some()).count()
        + r.baselines.iter().filter(|b| b.failure.is_some()).count();
    if failed > 0 {
        println!("  {failed} item(s) failed: see the report");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        a: BenchArgs,
    }

    fn args(extra: &[&str]) -> BenchArgs {
        Cli::parse_from(std::iter::once("bench").chain(extra.iter().copied())).a
    }

    fn fl_pd() -> Controller {
        Controller {
            scenario: "scenarios/fl-pd.toml".into(),
            name: "fl-pd".into(),
            kind: "fl-pd".into(),
            rate_hz: 1000.0,
            joints: 4,
        }
    }

    /// (is a baseline, pair) of each item.
    fn shape(items: &[Item]) -> Vec<(bool, Option<u32>)> {
        items
            .iter()
            .map(|i| match i {
                Item::Baseline(b) => (true, b.pair),
                Item::Cell(c) => (false, c.pair),
            })
            .collect()
    }

    #[test]
    fn pair_rounds_alternate_baselines_and_cells_and_reverse_every_other_round() {
        for quick in [false, true] {
            let a = args(if quick { &["--quick"] } else { &[] });
            let items = pair_rounds(&a, &fl_pd(), true).unwrap();
            let s = shape(&items);
            assert_eq!(s.len(), 5 * 8, "quick {quick}: 5 pairs by default");
            for (k, round) in s.chunks(8).enumerate() {
                assert!(round.iter().all(|&(_, p)| p == Some(k as u32)));
                // B L B L … in even rounds, L B L B … in odd ones.
                let first_is_baseline = k % 2 == 0;
                for (j, &(is_b, _)) in round.iter().enumerate() {
                    assert_eq!(
                        is_b,
                        (j % 2 == 0) == first_is_baseline,
                        "round {k} item {j}"
                    );
                }
            }
        }
        // Quick pairs are shorter, but paced cells keep ≥ 3000 cycles at 1 kHz.
        let full = pair_rounds(&args(&[]), &fl_pd(), true).unwrap();
        let quick = pair_rounds(&args(&["--quick"]), &fl_pd(), true).unwrap();
        let cycles = |items: &[Item]| match &items[1] {
            Item::Cell(c) => c.cycles,
            _ => 0,
        };
        assert!(cycles(&quick) < cycles(&full));
        assert!(quick.iter().all(|i| match i {
            Item::Cell(c) if c.mode == Mode::Paced(1000) => c.seconds >= 3.0,
            _ => true,
        }));
        assert!(pair_rounds(&args(&["--pairs", "0"]), &fl_pd(), true).is_err());
    }

    #[test]
    fn quick_plan_gets_its_ratio_inputs_from_the_pairs_only() {
        let items = plan(&args(&["--quick"]), &[fl_pd()]).unwrap();
        let untagged_iox_spin = items.iter().any(|i| {
            matches!(i, Item::Baseline(b) if b.kind == "iceoryx2" && b.wait == "spin" && b.pair.is_none())
        });
        assert!(!untagged_iox_spin, "the ratio's baseline runs in the pairs");
        let pairs: std::collections::BTreeSet<u32> =
            shape(&items).into_iter().filter_map(|(_, p)| p).collect();
        assert_eq!(pairs.len(), 5);
    }
}
