//! The bench's results: ratios against the same-run baselines, the targets of docs/performance.md
//! (reported, never asserted), the JSON document and the Markdown report.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use shared::histogram::{fmt_ns, Summary};

use super::baselines::PeerResult;
use super::gap::GapCounter;
use super::matrix::CellResult;

/// One baseline as run by the bench.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Baseline {
    /// `floor`, `iceoryx2`, `uds`, `nanosleep`.
    pub kind: String,
    /// `spin` or `event` (iceoryx2 listener; for UDS: blocking reads); `sleep` (nanosleep).
    pub wait: String,
    pub rt: bool,
    /// nanosleep: the rate, Hz (0 otherwise).
    pub rate_hz: u32,
    pub result: PeerResult,
    pub steal_ns: u64,
    pub gaps: GapCounter,
    pub load1: f64,
    pub hist_log: String,
    pub failure: Option<String>,
    /// Which interleaved pair (round) of the headline ratios this ran in; `None`: a
    /// matrix item.
    #[serde(default)]
    pub pair: Option<u32>,
}

impl Baseline {
    pub fn id(&self) -> String {
        let rate = if self.rate_hz > 0 {
            format!("-{}hz", self.rate_hz)
        } else {
            String::new()
        };
        format!(
            "{}-{}{rate}-{}{}",
            self.kind,
            self.wait,
            if self.rt { "rt" } else { "nort" },
            self.pair.map_or(String::new(), |k| format!("-pair{k}"))
        )
    }
    fn ok(&self) -> bool {
        self.failure.is_none() && self.result.iters > 0
    }
}

/// The ratios docs/performance.md defines. `None` (JSON null) where a needed cell or baseline is missing.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Ratios {
    /// Lockstep spin round trip p50 / raw iceoryx2 spin ping-pong p50.
    pub loop_vs_iceoryx2_p50: Option<f64>,
    /// Lockstep spin round trip p50 / blocking UDS ping-pong p50.
    pub loop_vs_uds_p50: Option<f64>,
    /// Lockstep spin round trip p50 / spinning UDS ping-pong p50.
    pub loop_vs_uds_spin_p50: Option<f64>,
    /// Lockstep spin round trip p50 / atomic ping-pong p50.
    pub loop_vs_floor_p50: Option<f64>,
    /// Paced 1 kHz (spin) wake-up latency p99 / plain clock_nanosleep 1 kHz p99.
    pub wake_vs_nanosleep_p99: Option<f64>,
    /// The same for the paced 1 kHz event-wait cell.
    pub wake_vs_nanosleep_p99_event: Option<f64>,
    /// (transport out p50 + transport back p50) of lockstep spin / raw iceoryx2 p50:
    /// the loop's IPC without the compute time the round trip includes.
    pub loop_transport_vs_iceoryx2_p50: Option<f64>,
    /// The worst controller's compute p99.9 (each controller's lockstep spin cell), ns.
    pub compute_p999_ns_max: Option<u64>,
    /// The same over the 4-DOF controllers only (the seed robots; the target's scope):
    /// URDF chains run the generic n-joint algorithms, several times longer.
    #[serde(default)]
    pub compute_p999_ns_max_4dof: Option<u64>,
    /// Lockstep hybrid round trip p50 / lockstep spin p50.
    #[serde(default)]
    pub hybrid_vs_spin_lockstep_p50: Option<f64>,
    /// Lockstep hybrid round trip p50 / blocking UDS ping-pong p50.
    #[serde(default)]
    pub hybrid_vs_uds_p50: Option<f64>,
    /// Paced 1 kHz hybrid round trip p50 / paced 1 kHz spin p50.
    #[serde(default)]
    pub hybrid_vs_spin_paced1k_p50: Option<f64>,
    /// Paced 1 kHz hybrid wake-up p99 / plain clock_nanosleep 1 kHz p99.
    #[serde(default)]
    pub wake_vs_nanosleep_p99_hybrid: Option<f64>,
    /// Not a ratio but handled like one (median of the pairs): the plant's CPU in the
    /// paced 1 kHz hybrid cell, % of one core.
    #[serde(default)]
    pub paced1k_hybrid_cpu_plant_pct: Option<f64>,
    /// The same for the controller.
    #[serde(default)]
    pub paced1k_hybrid_cpu_controller_pct: Option<f64>,
    /// How many interleaved loop/baseline pairs the paired figures above are the median
    /// of (0: a run without pairs, each figure from one cell and one baseline).
    #[serde(default)]
    pub pairs: u32,
    /// `<key>_spread`: min and max over the pairs of each paired figure, beside its median.
    #[serde(flatten, default)]
    pub spread: BTreeMap<String, super::pairs::Spread>,
}

/// A target (docs/performance.md, "Ratios and targets") and whether this run met it.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Target {
    pub name: String,
    pub want: String,
    pub value: Option<f64>,
    /// `None`: not measured in this run.
    pub met: Option<bool>,
    pub note: String,
}

/// Host and run conditions.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Meta {
    pub command: String,
    pub started_utc: String,
    pub kernel: String,
    pub cpus: usize,
    pub load_before: String,
    pub load_after: String,
    pub quick: bool,
    pub wall_s: f64,
    pub steal_total_ns: u64,
    pub gap_detector: String,
    pub git_rev: String,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct MonitorEffect {
    /// The cell id with `mon0`.
    pub group: String,
    pub p99_mon0_ns: u64,
    pub p99_mon16_ns: u64,
    /// p99(16) / p99(0) − 1.
    pub change: f64,
    /// The same with the 16 monitors on the loop's services (`--feed direct`), if run.
    #[serde(default)]
    pub p99_mon16_direct_ns: Option<u64>,
    #[serde(default)]
    pub change_direct: Option<f64>,
    /// Messages the plant's tap dropped in the 16-monitor cell (its thread starved: the
    /// monitors saw little, so they cost the loop little), and the cell's cycles.
    #[serde(default)]
    pub mon16_feed_dropped: u64,
    #[serde(default)]
    pub mon16_cycles: u64,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct BenchReport {
    pub meta: Meta,
    pub ratios: Ratios,
    /// Same as `ratios.compute_p999_ns_max` (the targets name it at top level too).
    pub compute_p999_ns_max: Option<u64>,
    /// Same as `ratios.compute_p999_ns_max_4dof`.
    #[serde(default)]
    pub compute_p999_ns_max_4dof: Option<u64>,
    pub compute_p999_ns_by_controller: BTreeMap<String, u64>,
    pub targets: Vec<Target>,
    pub monitor_effect: Vec<MonitorEffect>,
    pub baselines: Vec<Baseline>,
    pub cells: Vec<CellResult>,
    /// Id of the long paced 10 kHz spin cell, if run.
    pub soak: Option<String>,
}

fn ratio(a: u64, b: u64) -> Option<f64> {
    (a > 0 && b > 0).then(|| a as f64 / b as f64)
}

/// The reference cell of a kind: prefer pinned/FIFO, then no monitors, then the
/// reference controller (the first one).
fn pick<'a>(
    cells: &'a [CellResult],
    reference: &str,
    f: impl Fn(&CellResult) -> bool,
) -> Option<&'a CellResult> {
    let ok: Vec<&CellResult> = cells
        .iter()
        .filter(|c| c.failure.is_none() && c.round_trip_ns.count > 0 && f(c))
        .collect();
    ok.iter()
        .copied()
        .min_by_key(|c| (!c.rt, c.monitors, c.scenario != reference))
}

fn pick_baseline<'a>(
    b: &'a [Baseline],
    kind: &str,
    wait: &str,
    rt: bool,
    rate: u32,
) -> Option<&'a Baseline> {
    let m = |want_rt: bool| {
        b.iter().find(|x| {
            x.ok() && x.kind == kind && x.wait == wait && x.rt == want_rt && x.rate_hz == rate
        })
    };
    m(rt).or_else(|| m(!rt))
}

/// The cells whose figures the ratios use.
pub struct RefCells<'a> {
    pub lockstep_spin: Option<&'a CellResult>,
    pub paced1k_spin: Option<&'a CellResult>,
    pub paced1k_event: Option<&'a CellResult>,
    pub lockstep_hybrid: Option<&'a CellResult>,
    pub paced1k_hybrid: Option<&'a CellResult>,
}

pub fn ref_cells<'a>(cells: &'a [CellResult], reference: &str) -> RefCells<'a> {
    RefCells {
        lockstep_spin: pick(cells, reference, |c| c.is_lockstep() && c.wait == "spin"),
        paced1k_spin: pick(cells, reference, |c| c.rate_hz == 1000 && c.wait == "spin"),
        paced1k_event: pick(cells, reference, |c| c.rate_hz == 1000 && c.wait == "event"),
        lockstep_hybrid: pick(cells, reference, |c| c.is_lockstep() && c.wait == "hybrid"),
        paced1k_hybrid: pick(cells, reference, |c| {
            c.rate_hz == 1000 && c.wait == "hybrid"
        }),
    }
}

/// Compute the ratios from the cells and baselines. `reference`: the scenario whose
/// cells represent "the loop" (the first controller).
pub fn compute_ratios(cells: &[CellResult], bl: &[Baseline], reference: &str) -> Ratios {
    let r = ref_cells(cells, reference);
    let mut out = Ratios::default();
    if let Some(c) = r.lockstep_spin {
        let p50 = c.round_trip_ns.p50;
        let base = |kind: &str, wait: &str| pick_baseline(bl, kind, wait, c.rt, 0);
        if let Some(b) = base("iceoryx2", "spin") {
            out.loop_vs_iceoryx2_p50 = ratio(p50, b.result.latency_ns.p50);
            out.loop_transport_vs_iceoryx2_p50 = ratio(
                c.transport_out_ns.p50 + c.transport_back_ns.p50,
                b.result.latency_ns.p50,
            );
        }
        if let Some(b) = base("uds", "event") {
            out.loop_vs_uds_p50 = ratio(p50, b.result.latency_ns.p50);
        }
        if let Some(b) = base("uds", "spin") {
            out.loop_vs_uds_spin_p50 = ratio(p50, b.result.latency_ns.p50);
        }
        if let Some(b) = base("floor", "spin") {
            out.loop_vs_floor_p50 = ratio(p50, b.result.latency_ns.p50);
        }
    }
    let wake = |c: Option<&CellResult>| {
        let c = c?;
        let b = pick_baseline(bl, "nanosleep", "sleep", c.rt, 1000)?;
        ratio(c.wake_latency_ns.p99, b.result.latency_ns.p99)
    };
    out.wake_vs_nanosleep_p99 = wake(r.paced1k_spin);
    out.wake_vs_nanosleep_p99_event = wake(r.paced1k_event);
    out.wake_vs_nanosleep_p99_hybrid = wake(r.paced1k_hybrid);
    if let Some(h) = r.lockstep_hybrid {
        let p50 = h.round_trip_ns.p50;
        if let Some(s) = r.lockstep_spin {
            out.hybrid_vs_spin_lockstep_p50 = ratio(p50, s.round_trip_ns.p50);
        }
        if let Some(b) = pick_baseline(bl, "uds", "event", h.rt, 0) {
            out.hybrid_vs_uds_p50 = ratio(p50, b.result.latency_ns.p50);
        }
    }
    if let Some(h) = r.paced1k_hybrid {
        if let Some(s) = r.paced1k_spin {
            out.hybrid_vs_spin_paced1k_p50 = ratio(h.round_trip_ns.p50, s.round_trip_ns.p50);
        }
        out.paced1k_hybrid_cpu_plant_pct = Some(h.cpu.plant_pct);
        out.paced1k_hybrid_cpu_controller_pct = Some(h.cpu.controller_pct);
    }
    out.compute_p999_ns_max = compute_by_controller(cells).values().copied().max();
    out.compute_p999_ns_max_4dof = compute_max_4dof(cells);
    out
}

/// The worst compute p99.9 of the controllers whose robot has 4 joints (cells from a
/// report without the joint count have 0 and are not counted).
pub fn compute_max_4dof(cells: &[CellResult]) -> Option<u64> {
    let four: Vec<CellResult> = cells.iter().filter(|c| c.joints == 4).cloned().collect();
    compute_by_controller(&four).values().copied().max()
}

/// The 4-DOF target's note: which controllers it covers.
fn four_dof_note(cells: &[CellResult]) -> String {
    let names = controllers_4dof(cells);
    if names.is_empty() {
        // A report from before cells carried the joint count.
        return "no joint counts in this report".into();
    }
    format!("4-DOF controllers: {}", names.join(", "))
}

/// The 4-DOF controllers, by name (the scope of `compute_p999_ns_max_4dof`).
pub fn controllers_4dof(cells: &[CellResult]) -> Vec<String> {
    let mut v: Vec<String> = cells
        .iter()
        .filter(|c| c.joints == 4)
        .map(|c| c.scenario.clone())
        .collect();
    v.sort();
    v.dedup();
    v
}

/// Each controller's compute p99.9 in its quietest lockstep spin cell (pinned, no
/// monitors, if run), falling back to any of its cells.
pub fn compute_by_controller(cells: &[CellResult]) -> BTreeMap<String, u64> {
    let mut names: Vec<&str> = cells.iter().map(|c| c.scenario.as_str()).collect();
    names.sort();
    names.dedup();
    let mut out = BTreeMap::new();
    for n in names {
        let mine = |c: &CellResult| c.scenario == n && c.compute_ns.count > 0;
        let best =
            pick(cells, n, |c| mine(c) && c.is_lockstep() && c.wait == "spin").or_else(|| {
                cells
                    .iter()
                    .filter(|c| mine(c))
                    .min_by_key(|c| (!c.rt, c.monitors))
            });
        if let Some(c) = best {
            out.insert(n.to_string(), c.compute_ns.p999);
        }
    }
    out
}

/// 16 monitors against none, for every group measured both ways.
pub fn monitor_effect(cells: &[CellResult]) -> Vec<MonitorEffect> {
    let mut out = Vec::new();
    let same = |a: &CellResult, b: &CellResult| {
        a.wait == b.wait
            && a.mode == b.mode
            && a.rate_hz == b.rate_hz
            && a.scenario == b.scenario
            && a.rt == b.rt
    };
    // The pairs repeat the reference cell 5 times: one entry per group, the matrix's own
    // cell if there is one, else the first pair's (a `--quick` run has only those).
    let counts = |c: &CellResult| {
        c.pair.is_none()
            || (c.pair == Some(0)
                && !cells
                    .iter()
                    .any(|o| o.pair.is_none() && o.monitors == 0 && same(o, c)))
    };
    for c0 in cells
        .iter()
        .filter(|c| c.monitors == 0 && c.failure.is_none() && counts(c))
    {
        let twin = |direct: bool| {
            cells.iter().find(|c| {
                c.monitors == 16
                    && c.failure.is_none()
                    && (c.monitor_feed == "direct") == direct
                    && same(c, c0)
            })
        };
        if let Some(c16) = twin(false) {
            let (a, b) = (c0.round_trip_ns.p99, c16.round_trip_ns.p99);
            if a > 0 && b > 0 {
                let d = twin(true).map(|c| c.round_trip_ns.p99).filter(|&d| d > 0);
                out.push(MonitorEffect {
                    group: c0.id.clone(),
                    p99_mon0_ns: a,
                    p99_mon16_ns: b,
                    change: b as f64 / a as f64 - 1.0,
                    p99_mon16_direct_ns: d,
                    change_direct: d.map(|d| d as f64 / a as f64 - 1.0),
                    mon16_feed_dropped: c16.monitor_feed_dropped,
                    mon16_cycles: c16.cycles,
                });
            }
        }
    }
    out
}

/// Deadline misses a cell's stalls can account for: every tick inside a gap of the
/// detector or of the steal time, plus one per gap and per plant stall. A cell-level
/// bound, not a per-miss attribution.
pub fn explainable_misses(c: &CellResult) -> u64 {
    if c.rate_hz == 0 {
        return 0;
    }
    let period = 1_000_000_000 / c.rate_hz as u64;
    (c.gaps.gap_ns + c.steal_ns) / period + c.gaps.gaps + c.stalls
}

fn target(name: &str, want: &str, value: Option<f64>, limit: f64, note: String) -> Target {
    Target {
        name: name.into(),
        want: want.into(),
        value,
        met: value.map(|v| v <= limit),
        note,
    }
}

/// The targets of docs/performance.md, evaluated (reported, never asserted).
pub fn targets(
    r: &Ratios,
    cells: &[CellResult],
    soak: Option<&str>,
    reference: &str,
) -> Vec<Target> {
    // The paired figures carry their spread over the pairs in the note.
    let spread = |key: &str| match r.spread.get(&format!("{key}_spread")) {
        Some(s) => format!(
            "median of {} pairs, spread {}–{}",
            s.pairs,
            fmt_ratio(Some(s.min)),
            fmt_ratio(Some(s.max))
        ),
        None => String::new(),
    };
    let join = |a: String, b: String| match (a.is_empty(), b.is_empty()) {
        (true, _) => b,
        (_, true) => a,
        _ => format!("{a}; {b}"),
    };
    let paired = |key: &str, want: &str, value: Option<f64>, limit: f64, note: String| {
        target(key, want, value, limit, join(spread(key), note))
    };
    let mut t = vec![
        paired(
            "loop_vs_iceoryx2_p50",
            "≤ 1.2",
            r.loop_vs_iceoryx2_p50,
            1.2,
            "the round trip includes the controller's compute".into(),
        ),
        paired(
            "loop_transport_vs_iceoryx2_p50",
            "≤ 1.1",
            r.loop_transport_vs_iceoryx2_p50,
            1.1,
            "transport out + back, without the compute".into(),
        ),
        paired(
            "loop_vs_uds_p50",
            "≤ 0.05",
            r.loop_vs_uds_p50,
            0.05,
            String::new(),
        ),
        paired(
            "loop_vs_uds_spin_p50",
            "≤ 0.5",
            r.loop_vs_uds_spin_p50,
            0.5,
            String::new(),
        ),
        Target {
            name: "loop_vs_floor_p50".into(),
            want: "reported".into(),
            value: r.loop_vs_floor_p50,
            met: None,
            note: "how far the loop is from what the hardware allows".into(),
        },
        paired(
            "wake_vs_nanosleep_p99",
            "≤ 0.1",
            r.wake_vs_nanosleep_p99,
            0.1,
            match (
                r.wake_vs_nanosleep_p99_hybrid,
                r.wake_vs_nanosleep_p99_event,
            ) {
                (h, e) if h.is_some() || e.is_some() => format!(
                    "paced 1 kHz spin cell; hybrid cell: {}, event cell: {}",
                    fmt_ratio(h),
                    fmt_ratio(e)
                ),
                _ => String::new(),
            },
        ),
        paired(
            "hybrid_vs_spin_lockstep_p50",
            "≤ 1.3",
            r.hybrid_vs_spin_lockstep_p50,
            1.3,
            String::new(),
        ),
        paired(
            "hybrid_vs_uds_p50",
            "≤ 0.5",
            r.hybrid_vs_uds_p50,
            0.5,
            "lockstep hybrid / blocking UDS".into(),
        ),
        paired(
            "hybrid_vs_spin_paced1k_p50",
            "≤ 2",
            r.hybrid_vs_spin_paced1k_p50,
            2.0,
            String::new(),
        ),
        paired(
            "paced1k_hybrid_cpu_plant_pct",
            "≤ 10 %",
            r.paced1k_hybrid_cpu_plant_pct,
            10.0,
            "% of one core".into(),
        ),
        paired(
            "paced1k_hybrid_cpu_controller_pct",
            "≤ 10 %",
            r.paced1k_hybrid_cpu_controller_pct,
            10.0,
            "% of one core".into(),
        ),
        target(
            "compute_p999_ns_max",
            "≤ 1000 ns",
            r.compute_p999_ns_max.map(|v| v as f64),
            1000.0,
            "every controller, URDF chains included".into(),
        ),
        target(
            "compute_p999_ns_max_4dof",
            "≤ 1000 ns",
            r.compute_p999_ns_max_4dof.map(|v| v as f64),
            1000.0,
            four_dof_note(cells),
        ),
    ];
    let soak_cell = soak.and_then(|id| cells.iter().find(|c| c.id == id));
    t.push(match soak_cell {
        Some(c) => {
            let unexplained = c.deadline_misses.saturating_sub(explainable_misses(c));
            Target {
                name: "paced_10k_spin_soak_unexplained_misses".into(),
                want: "0".into(),
                value: Some(unexplained as f64),
                met: Some(unexplained == 0 && c.failure.is_none()),
                note: format!(
                    "{} s: {} misses, {} gaps ({}), {} plant stalls, steal {}",
                    c.wall_s.round(),
                    c.deadline_misses,
                    c.gaps.gaps,
                    fmt_ns(c.gaps.gap_ns),
                    c.stalls,
                    fmt_ns(c.steal_ns)
                ),
            }
        }
        None => Target {
            name: "paced_10k_spin_soak_unexplained_misses".into(),
            want: "0".into(),
            value: None,
            met: None,
            note: "not run (--soak 0 or --quick)".into(),
        },
    });
    // "The loop": the reference lockstep spin cell's pair; the others are in the table.
    let eff = monitor_effect(cells);
    let ref_id = ref_cells(cells, reference)
        .lockstep_spin
        .map(|c| c.id.clone());
    let main = eff
        .iter()
        .find(|e| Some(&e.group) == ref_id.as_ref())
        .or_else(|| eff.first());
    let worst_rt = eff
        .iter()
        .filter(|e| e.group.ends_with("-rt"))
        .max_by(|a, b| a.change.total_cmp(&b.change));
    t.push(Target {
        name: "monitors16_round_trip_p99_change".into(),
        want: "< +10 %".into(),
        value: main.map(|e| e.change),
        met: main.map(|e| e.change < 0.10),
        note: match (main, worst_rt) {
            (Some(m), Some(w)) => format!(
                "{}: p99 {} → {}{}; worst pinned pair {} {:+.0} %; {} pair(s) in the table below",
                m.group,
                fmt_ns(m.p99_mon0_ns),
                fmt_ns(m.p99_mon16_ns),
                match (m.p99_mon16_direct_ns, m.change_direct) {
                    (Some(d), Some(c)) => format!(
                        " (monitors on the loop's services instead: {} {:+.0} %)",
                        fmt_ns(d),
                        c * 100.0
                    ),
                    _ => String::new(),
                } + &if m.mon16_feed_dropped > 0 {
                    format!(
                        "; the tap was starved there (two SCHED_FIFO spinners on two CPUs) and dropped {} of {} messages: the monitors saw little of the run",
                        m.mon16_feed_dropped,
                        2 * m.mon16_cycles
                    )
                } else {
                    String::new()
                },
                w.group,
                w.change * 100.0,
                eff.len()
            ),
            _ => format!("{} pair(s) with 0 and 16 monitors", eff.len()),
        },
    });
    t
}

// ---------------------------------------------------------------- Markdown

/// A ratio for humans: 3 decimals, or 3 significant digits when it is tiny.
pub fn fmt_ratio(v: Option<f64>) -> String {
    match v {
        Some(x) if x.fract() == 0.0 => format!("{x:.0}"),
        Some(x) if x.abs() < 0.01 => format!("{x:.2e}"),
        Some(x) => format!("{x:.3}"),
        None => "—".into(),
    }
}

fn met(m: Option<bool>) -> &'static str {
    match m {
        Some(true) => "met",
        Some(false) => "**missed**",
        None => "—",
    }
}

fn pcts(s: &Summary) -> String {
    if s.count == 0 {
        return "—".into();
    }
    format!(
        "{} / {} / {} / {}",
        fmt_ns(s.p50),
        fmt_ns(s.p99),
        fmt_ns(s.p999),
        fmt_ns(s.max)
    )
}

pub fn markdown(r: &BenchReport) -> String {
    let mut m = String::new();
    let meta = &r.meta;
    let _ = writeln!(m, "# hilo bench report\n");
    let _ = writeln!(
        m,
        "`{}` — {} UTC, git {}, {} CPUs, kernel {}, {} run, {:.0} s.  ",
        meta.command,
        meta.started_utc,
        meta.git_rev,
        meta.cpus,
        meta.kernel,
        if meta.quick { "quick" } else { "full" },
        meta.wall_s
    );
    let _ = writeln!(
        m,
        "Load average before: {}; after: {}. Steal during the whole bench: {}. Gap detector: {}.\n",
        meta.load_before,
        meta.load_after,
        fmt_ns(meta.steal_total_ns),
        meta.gap_detector
    );
    let _ = writeln!(m, "## Targets (reported, never asserted)\n");
    let _ = writeln!(
        m,
        "| target | want | this run | | note |\n|---|---|---|---|---|"
    );
    for t in &r.targets {
        let _ = writeln!(
            m,
            "| `{}` | {} | {} | {} | {} |",
            t.name,
            t.want,
            fmt_ratio(t.value),
            met(t.met),
            t.note
        );
    }
    let _ = writeln!(
        m,
        "\nCompute p99.9 by controller (lockstep spin cell): {}.\n",
        r.compute_p999_ns_by_controller
            .iter()
            .map(|(k, v)| format!("{k} {}", fmt_ns(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(m, "## Baselines (same run)\n");
    let _ = writeln!(
        m,
        "Latency = round trip (ping-pong, {} B each way, the size of `StateMsg`) or wake-up latency (nanosleep). \
         Percentiles p50 / p99 / p99.9 / max.\n",
        super::baselines::MSG_BYTES
    );
    let _ = writeln!(
        m,
        "| baseline | wait | pinned+FIFO | n | latency p50 / p99 / p99.9 / max | period jitter p50 / p99 / p99.9 / max | gaps | steal | load |\n|---|---|---|---|---|---|---|---|---|"
    );
    for b in &r.baselines {
        let name = if b.rate_hz > 0 {
            format!("{} {} Hz", b.kind, b.rate_hz)
        } else {
            b.kind.clone()
        };
        let wait = match (b.kind.as_str(), b.wait.as_str()) {
            ("uds", "event") => "blocking".to_string(),
            (_, w) => w.to_string(),
        };
        let _ = writeln!(
            m,
            "| {name} | {wait} | {} | {} | {} | {} | {} | {} | {:.2} |{}",
            if b.rt { "yes" } else { "no" },
            b.result.iters,
            pcts(&b.result.latency_ns),
            pcts(&b.result.period_jitter_ns),
            b.gaps.gaps,
            fmt_ns(b.steal_ns),
            b.load1,
            match &b.failure {
                Some(e) => format!(" FAILED: {e}"),
                None => String::new(),
            }
        );
    }
    let _ = writeln!(m, "\n## Loop cells\n");
    let _ = writeln!(
        m,
        "Plant-side figures (ns; p50 / p99 / p99.9 / max). `rt` = plant pinned to CPU 1, controller to CPU 0, \
         SCHED_FIFO {} and mlockall. `gaps` = gap-detector wake-ups ≥ 10 ms late, `stalls` = plant wake-ups ≥ 10 ms late, \
         `steal` = /proc/stat steal during the cell.\n",
        super::matrix::RT_PRIO
    );
    let _ = writeln!(
        m,
        "| cell | cycles | cycles/s | round trip | transport out | compute | transport back | wake-up | period jitter | misses | gaps | stalls | steal | mon lost | CPU % plant / ctrl / mon | load |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for c in &r.cells {
        let _ = writeln!(
            m,
            "| {} | {} | {:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} / {:.1} / {:.1} | {:.2} |{}",
            c.id,
            c.cycles,
            c.cycles_per_s,
            pcts(&c.round_trip_ns),
            pcts(&c.transport_out_ns),
            pcts(&c.compute_ns),
            pcts(&c.transport_back_ns),
            pcts(&c.wake_latency_ns),
            pcts(&c.period_jitter_ns),
            if c.rejected_torques > 0 {
                format!("{} ({} τ rejected)", c.deadline_misses, c.rejected_torques)
            } else {
                c.deadline_misses.to_string()
            },
            c.gaps.gaps,
            c.stalls,
            fmt_ns(c.steal_ns),
            c.monitor_lost_samples,
            c.cpu.plant_pct,
            c.cpu.controller_pct,
            c.cpu.monitor_pct,
            c.load1,
            match (&c.failure, c.interrupted) {
                (Some(e), true) => format!(" FAILED: {e}; partial figures"),
                (Some(e), false) => format!(" FAILED: {e}"),
                (None, _) => String::new(),
            }
        );
    }
    if !r.monitor_effect.is_empty() {
        let _ = writeln!(m, "\n## 16 monitors vs none (round trip p99)\n");
        let _ = writeln!(
            m,
            "Monitors read the plant's tap (`hilo/<session>/monitor`, the default); the \
             `direct` columns are the same-run baseline with 16 monitors subscribed to the \
             loop's own services (`monitor --feed direct`). `tap dropped`: messages the tap \
             could not take in the 16-monitor cell because its thread got no CPU (the monitors \
             then saw that much less of the run, and cost that much less).\n"
        );
        let _ = writeln!(
            m,
            "| cell (mon0) | p99, 0 monitors | p99, 16 monitors | change | tap dropped | p99, 16 direct | change, direct |\n|---|---|---|---|---|---|---|"
        );
        for e in &r.monitor_effect {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {:+.1} % | {} | {} | {} |",
                e.group,
                fmt_ns(e.p99_mon0_ns),
                fmt_ns(e.p99_mon16_ns),
                e.change * 100.0,
                if e.mon16_feed_dropped > 0 {
                    format!("{} of {}", e.mon16_feed_dropped, 2 * e.mon16_cycles)
                } else {
                    "0".into()
                },
                e.p99_mon16_direct_ns.map_or("—".into(), fmt_ns),
                e.change_direct
                    .map_or("—".into(), |c| format!("{:+.1} %", c * 100.0))
            );
        }
    }
    m.push_str(&crate::zenoh_cells::markdown(&r.cells));
    let _ = writeln!(
        m,
        "\nHdrHistogram interval logs (one tagged interval per quantity, values in ns) are in `hlog/`; \
         each role's output is in `logs/`."
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(p50: u64, p99: u64, p999: u64) -> Summary {
        Summary {
            p50,
            p90: p50,
            p99,
            p999,
            p9999: p999,
            max: p999,
            count: 1000,
        }
    }

    fn cell(id: &str, wait: &str, rate: u32, mon: u32, rt: bool, sc: &str) -> CellResult {
        CellResult {
            id: id.into(),
            wait: wait.into(),
            mode: if rate == 0 { "lockstep" } else { "paced" }.into(),
            rate_hz: rate,
            scenario: sc.into(),
            controller: sc.into(),
            monitors: mon,
            rt,
            round_trip_ns: s(2000, 3000, 9000),
            transport_out_ns: s(700, 900, 2000),
            compute_ns: s(500, 800, 900),
            transport_back_ns: s(700, 900, 2000),
            wake_latency_ns: s(50, 100, 300),
            ..CellResult::default()
        }
    }

    fn base(kind: &str, wait: &str, rt: bool, rate: u32, p50: u64, p99: u64) -> Baseline {
        Baseline {
            kind: kind.into(),
            wait: wait.into(),
            rt,
            rate_hz: rate,
            result: PeerResult {
                iters: 1000,
                latency_ns: s(p50, p99, p99),
                ..PeerResult::default()
            },
            ..Baseline::default()
        }
    }

    fn baselines() -> Vec<Baseline> {
        vec![
            base("iceoryx2", "spin", true, 0, 1600, 2000),
            base("uds", "event", true, 0, 80_000, 200_000),
            base("uds", "spin", true, 0, 3200, 5000),
            base("floor", "spin", true, 0, 320, 400),
            base("nanosleep", "sleep", true, 1000, 60_000, 250_000),
        ]
    }

    #[test]
    fn ratios_use_the_pinned_no_monitor_reference_cells() {
        let mut cells = vec![
            cell("a", "spin", 0, 0, true, "fl-pd"),
            cell("b", "spin", 0, 16, true, "fl-pd"),
            cell("c", "spin", 0, 0, false, "fl-pd"),
            cell("d", "spin", 1000, 0, true, "fl-pd"),
            cell("e", "event", 1000, 0, true, "fl-pd"),
        ];
        // Non-reference cells must not be picked: make them obviously different.
        cells[1].round_trip_ns.p50 = 1_000_000;
        cells[2].round_trip_ns.p50 = 1_000_000;
        cells[4].wake_latency_ns.p99 = 25_000;
        let r = compute_ratios(&cells, &baselines(), "fl-pd");
        assert_eq!(r.loop_vs_iceoryx2_p50, Some(2000.0 / 1600.0));
        assert_eq!(r.loop_transport_vs_iceoryx2_p50, Some(1400.0 / 1600.0));
        assert_eq!(r.loop_vs_uds_p50, Some(2000.0 / 80_000.0));
        assert_eq!(r.loop_vs_uds_spin_p50, Some(2000.0 / 3200.0));
        assert_eq!(r.loop_vs_floor_p50, Some(2000.0 / 320.0));
        assert_eq!(r.wake_vs_nanosleep_p99, Some(100.0 / 250_000.0));
        assert_eq!(r.wake_vs_nanosleep_p99_event, Some(0.1));
        assert_eq!(r.compute_p999_ns_max, Some(900));
    }

    #[test]
    fn the_4dof_compute_max_leaves_out_urdf_chains_and_unknown_joint_counts() {
        let mut fl = cell("a", "spin", 0, 0, true, "fl-pd");
        fl.joints = 4;
        let mut imp = cell("b", "spin", 0, 0, true, "impedance");
        imp.joints = 4;
        imp.compute_ns.p999 = 1200;
        let mut panda = cell("c", "spin", 0, 0, true, "panda-fl-pd");
        panda.joints = 7;
        panda.compute_ns.p999 = 5000;
        // An old report's cell: no joint count, not counted as 4-DOF.
        let old = cell("d", "spin", 0, 0, true, "old");
        let cells = vec![fl, imp, panda, old];
        let r = compute_ratios(&cells, &baselines(), "fl-pd");
        assert_eq!(r.compute_p999_ns_max, Some(5000));
        assert_eq!(r.compute_p999_ns_max_4dof, Some(1200));
        let t = targets(&r, &cells, None, "fl-pd");
        let four = t
            .iter()
            .find(|t| t.name == "compute_p999_ns_max_4dof")
            .unwrap();
        assert_eq!(four.met, Some(false));
        assert!(four.note.ends_with("fl-pd, impedance"), "{}", four.note);
        assert_eq!(compute_max_4dof(&cells[3..]), None);
    }

    #[test]
    fn hybrid_ratios_compare_with_spin_and_blocking_uds_in_the_same_set() {
        let mut h = cell("h", "hybrid", 0, 0, true, "fl-pd");
        h.round_trip_ns.p50 = 2600;
        let mut hp = cell("hp", "hybrid", 1000, 0, true, "fl-pd");
        hp.round_trip_ns.p50 = 12_000;
        hp.wake_latency_ns.p99 = 5000;
        hp.cpu.plant_pct = 4.5;
        hp.cpu.controller_pct = 3.0;
        let mut sp = cell("sp", "spin", 1000, 0, true, "fl-pd");
        sp.round_trip_ns.p50 = 8000;
        let cells = vec![cell("s", "spin", 0, 0, true, "fl-pd"), h, hp, sp];
        let r = compute_ratios(&cells, &baselines(), "fl-pd");
        assert_eq!(r.hybrid_vs_spin_lockstep_p50, Some(1.3));
        assert_eq!(r.hybrid_vs_uds_p50, Some(2600.0 / 80_000.0));
        assert_eq!(r.hybrid_vs_spin_paced1k_p50, Some(1.5));
        assert_eq!(r.wake_vs_nanosleep_p99_hybrid, Some(0.02));
        assert_eq!(r.paced1k_hybrid_cpu_plant_pct, Some(4.5));
        assert_eq!(r.paced1k_hybrid_cpu_controller_pct, Some(3.0));
        let t = targets(&r, &cells, None, "fl-pd");
        let get = |n: &str| t.iter().find(|x| x.name == n).unwrap().met;
        assert_eq!(get("hybrid_vs_spin_lockstep_p50"), Some(true));
        assert_eq!(get("hybrid_vs_spin_paced1k_p50"), Some(true));
        assert_eq!(get("paced1k_hybrid_cpu_plant_pct"), Some(true));
    }

    #[test]
    fn missing_inputs_give_null_not_zero_and_failed_cells_are_skipped() {
        let mut c = cell("a", "spin", 0, 0, true, "fl-pd");
        c.failure = Some("plant exited with code 1".into());
        let r = compute_ratios(&[c], &baselines(), "fl-pd");
        assert_eq!(r.loop_vs_iceoryx2_p50, None);
        assert_eq!(r.wake_vs_nanosleep_p99, None);
        let json = serde_json::to_value(&r).unwrap();
        assert!(json["loop_vs_uds_p50"].is_null());
        // A baseline run without pinning still serves a pinned cell (and is labelled so).
        let cells = [cell("a", "spin", 0, 0, true, "fl-pd")];
        let bl = [base("iceoryx2", "spin", false, 0, 1000, 1500)];
        assert_eq!(
            compute_ratios(&cells, &bl, "fl-pd").loop_vs_iceoryx2_p50,
            Some(2.0)
        );
    }

    #[test]
    fn the_direct_feed_twin_is_the_baseline_not_the_measured_pair() {
        let c0 = cell("a", "spin", 0, 0, true, "fl-pd");
        let mut tap = cell("a16", "spin", 0, 16, true, "fl-pd");
        tap.monitor_feed = "tap".into();
        tap.round_trip_ns.p99 = 3100; // +3.3 %
        let mut direct = cell("a16d", "spin", 0, 16, true, "fl-pd");
        direct.monitor_feed = "direct".into();
        direct.round_trip_ns.p99 = 6000; // +100 %
                                         // Whatever the order, the tap cell is the pair and the direct one its baseline.
        for cells in [
            vec![c0.clone(), direct.clone(), tap.clone()],
            vec![c0.clone(), tap.clone(), direct.clone()],
        ] {
            let e = monitor_effect(&cells);
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].p99_mon16_ns, 3100);
            assert_eq!(e[0].p99_mon16_direct_ns, Some(6000));
            assert!((e[0].change_direct.unwrap() - 1.0).abs() < 1e-9);
        }
        // Without the baseline run there is no direct figure (not a zero).
        let e = monitor_effect(&[c0.clone(), tap.clone()]);
        assert_eq!(e[0].change_direct, None);
        // The pairs' copies of the mon0 cell add no entries beside the matrix's own…
        let mut p0 = c0.clone();
        p0.pair = Some(0);
        let mut p1 = c0.clone();
        p1.pair = Some(1);
        let e = monitor_effect(&[c0, p0.clone(), p1.clone(), tap.clone()]);
        assert_eq!(e.len(), 1);
        // …and without it (a quick run) the first pair's stands in, once.
        assert_eq!(monitor_effect(&[p0, p1, tap]).len(), 1);
    }

    #[test]
    fn compute_max_is_the_worst_controller() {
        let mut a = cell("a", "spin", 0, 0, true, "fl-pd");
        let mut b = cell("b", "spin", 0, 0, true, "adaptive-joint");
        let mut b_noisy = cell("b2", "spin", 0, 16, false, "adaptive-joint");
        a.compute_ns.p999 = 700;
        b.compute_ns.p999 = 1500;
        b_noisy.compute_ns.p999 = 90_000; // preempted: not its quiet cell
        let by = compute_by_controller(&[a, b, b_noisy]);
        assert_eq!(by["fl-pd"], 700);
        assert_eq!(by["adaptive-joint"], 1500);
        assert_eq!(by.values().max(), Some(&1500));
    }

    #[test]
    fn targets_report_met_missed_and_not_measured() {
        let cells = vec![cell("a", "spin", 0, 0, true, "fl-pd"), {
            let mut c = cell("a16", "spin", 0, 16, true, "fl-pd");
            c.round_trip_ns.p99 = 3450; // +15 %
            c
        }];
        let r = compute_ratios(&cells, &baselines(), "fl-pd");
        let t = targets(&r, &cells, None, "fl-pd");
        let get = |n: &str| t.iter().find(|x| x.name == n).unwrap();
        assert_eq!(get("loop_vs_iceoryx2_p50").met, Some(false)); // 1.25 > 1.2
        assert_eq!(get("loop_transport_vs_iceoryx2_p50").met, Some(true)); // 0.875
        assert_eq!(get("hybrid_vs_spin_lockstep_p50").met, None); // no hybrid cell
        assert_eq!(get("loop_vs_uds_p50").met, Some(true)); // 0.025
        assert_eq!(get("loop_vs_uds_spin_p50").met, Some(false)); // 0.625
        assert_eq!(get("loop_vs_floor_p50").met, None);
        assert_eq!(get("wake_vs_nanosleep_p99").met, None); // no paced cell
        assert_eq!(get("compute_p999_ns_max").met, Some(true));
        assert_eq!(get("paced_10k_spin_soak_unexplained_misses").met, None);
        let m = get("monitors16_round_trip_p99_change");
        assert_eq!(m.met, Some(false));
        assert!((m.value.unwrap() - 0.15).abs() < 1e-9);
    }

    #[test]
    fn soak_misses_inside_gaps_are_explained() {
        let mut c = cell("soak", "spin", 10_000, 0, true, "fl-pd");
        c.deadline_misses = 1000;
        c.gaps = GapCounter {
            threshold_ns: 10_000_000,
            wakeups: 30_000,
            gaps: 1,
            gap_ns: 100_000_000, // one 100 ms stall = 1000 ticks at 10 kHz
            max_late_ns: 100_000_000,
        };
        assert_eq!(explainable_misses(&c), 1001);
        let r = Ratios::default();
        let t = targets(&r, std::slice::from_ref(&c), Some("soak"), "fl-pd");
        let s = t
            .iter()
            .find(|x| x.name == "paced_10k_spin_soak_unexplained_misses")
            .unwrap();
        assert_eq!((s.value, s.met), (Some(0.0), Some(true)));
        c.gaps = GapCounter::default();
        let t = targets(&r, &[c], Some("soak"), "fl-pd");
        let s = t
            .iter()
            .find(|x| x.name == "paced_10k_spin_soak_unexplained_misses")
            .unwrap();
        assert_eq!((s.value, s.met), (Some(1000.0), Some(false)));
    }

    #[test]
    fn markdown_has_every_section_and_row() {
        let cells = vec![cell(
            "spin-lockstep-fl-pd-mon0-rt",
            "spin",
            0,
            0,
            true,
            "fl-pd",
        )];
        let bl = baselines();
        let ratios = compute_ratios(&cells, &bl, "fl-pd");
        let rep = BenchReport {
            targets: targets(&ratios, &cells, None, "fl-pd"),
            ratios,
            baselines: bl,
            cells,
            ..BenchReport::default()
        };
        let md = markdown(&rep);
        for want in [
            "## Targets",
            "## Baselines",
            "## Loop cells",
            "spin-lockstep-fl-pd-mon0-rt",
            "`loop_vs_iceoryx2_p50`",
            "nanosleep 1000 Hz",
        ] {
            assert!(md.contains(want), "missing {want}\n{md}");
        }
    }
}
