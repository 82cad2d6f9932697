//! Where the compute tail comes from (docs/performance.md, "The compute tail"): runs
//! one scenario's law in closed loop with its own robot model in this one process (no
//! IPC, no other role), times each `update()` the way the live controller does (two
//! `now_ns()` around the call), and prints the percentiles, the page faults and context
//! switches of the run (getrusage), and when the slow updates happened: how many fell
//! in the first 1 % of the cycles (warm-up, first-touch faults) and the median spacing
//! of the rest (≈ 4 ms would be the 250 Hz timer tick). Options reproduce one suspect
//! at a time: `--evict KB` touches that much memory between updates (what a cache-cold
//! telemetry publish would do), `--ftz` sets flush-to-zero/denormals-are-zero (slow
//! subnormal arithmetic), `--twin` times each update also on a copy of the law with the
//! same input (a slow path of the law's own is slow on both; an interruption on one),
//! `--cpu N --fifo P --mlock` as the loop roles do. With `--cpu N` it also counts the
//! interrupts CPU N took during the run (/proc/interrupts, by kind) and how many of
//! them would have landed inside an update if they fell at random times (interrupts ×
//! the share of the run's wall time spent inside `update()`): beside the count of slow
//! updates, that says whether interruptions account for the tail.
//!
//! `--clock-gaps S` runs no law: it reads the clock back to back for S seconds and
//! counts the gaps between two reads longer than 1 µs and 5 µs, beside the interrupts
//! the guest saw on that CPU: gaps the guest has no interrupt for are the host's (a VM
//! exit, the vCPU descheduled for a moment).
//!
//! `cargo run --release -p hilo-controller --example compute_probe -- scenarios/adaptive-task-type2.toml --cpu 0`

use std::path::PathBuf;

use controller::build::{with_law, BuildOptions, LawVisitor};
use controller::law::{ControlLaw, LawInput};
use hilo_model::model::{RobotModel, Vec4};
use shared::clock::now_ns;
use shared::histogram::{fmt_ns, LatencyHistogram};
use shared::scenario::Scenario;

struct Opts {
    cycles: usize,
    evict_kb: usize,
    ftz: bool,
    twin: bool,
    clock_gaps_s: f64,
}

struct Probe {
    opts: Opts,
    /// `--cpu`: whose interrupts to count.
    cpu: Option<usize>,
    q0: [f64; 4],
    dt: f64,
}

/// Per-run counters of this thread (getrusage RUSAGE_THREAD).
fn usage() -> (i64, i64, i64) {
    // SAFETY: rusage is plain data, written by the kernel.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut u) };
    (u.ru_minflt, u.ru_nvcsw, u.ru_nivcsw)
}

impl LawVisitor for Probe {
    type Out = ();
    fn visit<R, L, const TD: usize, const NP: usize>(self, model: R, mut law: L)
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw + Clone,
    {
        let n = self.opts.cycles;
        let mut q = Vec4::from(self.q0);
        let mut qd = Vec4::zeros();
        let mut times: Vec<u64> = vec![0; n];
        // `--twin`: each update also timed on a copy of the law, same input, just before.
        let mut twins: Vec<u64> = vec![0; if self.opts.twin { n } else { 0 }];
        let mut starts: Vec<u64> = vec![0; n];
        let mut junk: Vec<u8> = vec![1; self.opts.evict_kb * 1024];
        let mut sink = 0u64;
        law.start(&LawInput {
            t: 0.0,
            q,
            qd,
            f_ext: [0.0; 3],
        });
        let u0 = usage();
        let irq0 = self.cpu.map(irq_counts);
        let steal0 = shared::clock::steal_ns();
        let wall0 = now_ns();
        for k in 0..n {
            let x = LawInput {
                t: k as f64 * self.dt,
                q,
                qd,
                f_ext: [0.0; 3],
            };
            if self.opts.twin {
                let mut copy = law.clone();
                let t0 = now_ns();
                let r = copy.update(&x, self.dt);
                twins[k] = now_ns() - t0;
                std::hint::black_box(r.ok());
            }
            let c0 = now_ns();
            let r = law.update(&x, self.dt);
            let c1 = now_ns();
            times[k] = c1 - c0;
            starts[k] = c0;
            let tau = r.map(|c| c.tau).unwrap_or_else(|_| Vec4::zeros());
            // Semi-implicit Euler is enough to keep the law on a realistic trajectory.
            if let Some(qdd) = model.forward_dynamics(&q, &qd, &tau) {
                qd += qdd * self.dt;
                q += qd * self.dt;
            }
            for i in (0..junk.len()).step_by(64) {
                junk[i] = junk[i].wrapping_add(1);
                sink = sink.wrapping_add(junk[i] as u64);
            }
        }
        let u1 = usage();
        let wall = now_ns() - wall0;
        if let (Some(cpu), Some(before)) = (self.cpu, irq0) {
            let busy: u64 = times.iter().sum();
            print_irqs(cpu, &before, &irq_counts(cpu), busy as f64 / wall as f64);
        }
        if let (Some(a), Some(b)) = (steal0, shared::clock::steal_ns()) {
            println!(
                "steal (all CPUs) during the run: {}",
                fmt_ns(b.saturating_sub(a))
            );
        }
        let mut h = LatencyHistogram::new();
        for &t in &times {
            h.record(t);
        }
        let s = h.summary();
        // Slow = above 4 × p50 (and 1 µs): where they fall in the run.
        let slow_at = (s.p50 * 4).max(1000);
        let slow: Vec<usize> = (0..n).filter(|&k| times[k] > slow_at).collect();
        let early = slow.iter().filter(|&&k| k < n / 100).count();
        let mut gaps: Vec<u64> = slow
            .windows(2)
            .filter(|w| w[0] >= n / 100)
            .map(|w| starts[w[1]] - starts[w[0]])
            .collect();
        gaps.sort_unstable();
        let spacing = gaps.get(gaps.len() / 2).copied().unwrap_or(0);
        if self.opts.twin {
            // A slow path of the law's own (data-dependent) is slow for both copies; an
            // interruption of the thread hits one of them.
            let both = slow.iter().filter(|&&k| twins[k] > slow_at).count();
            let twin_slow = twins.iter().filter(|&&t| t > slow_at).count();
            println!(
                "twin: {} of the {} slow updates were slow on the copy too (the copy: {} slow)",
                both,
                slow.len(),
                twin_slow
            );
        }
        println!(
            "{}: {} updates, p50 {} p90 {} p99 {} p99.9 {} p99.99 {} max {}; \
             > {}: {} ({} in the first 1 %), median spacing {}; \
             minor faults {}, voluntary/involuntary switches {}/{}{}{} (sink {})",
            law.name(),
            n,
            fmt_ns(s.p50),
            fmt_ns(s.p90),
            fmt_ns(s.p99),
            fmt_ns(s.p999),
            fmt_ns(s.p9999),
            fmt_ns(s.max),
            fmt_ns(slow_at),
            slow.len(),
            early,
            fmt_ns(spacing),
            u1.0 - u0.0,
            u1.1 - u0.1,
            u1.2 - u0.2,
            if self.opts.ftz { ", FTZ/DAZ" } else { "" },
            if self.opts.evict_kb > 0 {
                format!(", {} KB touched between updates", self.opts.evict_kb)
            } else {
                String::new()
            },
            sink % 2
        );
    }
}

/// Interrupts taken by `cpu` so far, by kind (the first column of /proc/interrupts).
fn irq_counts(cpu: usize) -> Vec<(String, u64)> {
    let text = std::fs::read_to_string("/proc/interrupts").unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let (name, rest) = l.split_once(':')?;
            let v = rest.split_whitespace().nth(cpu)?.parse().ok()?;
            Some((name.trim().to_string(), v))
        })
        .collect()
}

/// The interrupts of the run and how many would fall inside an update at random.
fn print_irqs(cpu: usize, before: &[(String, u64)], after: &[(String, u64)], share: f64) {
    let mut kinds: Vec<(String, u64)> = after
        .iter()
        .filter_map(|(k, v)| {
            let b = before.iter().find(|(kb, _)| kb == k).map_or(0, |x| x.1);
            (v > &b).then(|| (k.clone(), v - b))
        })
        .collect();
    kinds.sort_by_key(|k| std::cmp::Reverse(k.1));
    let total: u64 = kinds.iter().map(|k| k.1).sum();
    let list: Vec<String> = kinds.iter().map(|(k, v)| format!("{k} {v}")).collect();
    println!(
        "cpu {cpu}: {total} interrupts ({}); {:.1} % of the wall time inside update(), so ≈ {:.0} would land in one",
        list.join(", "),
        share * 100.0,
        total as f64 * share
    );
}

/// Read the clock back to back for `secs`: gaps > 1 µs and > 5 µs between two reads,
/// and the interrupts the guest counted on `cpu` meanwhile.
fn clock_gaps(cpu: Option<usize>, secs: f64) {
    let irq0 = cpu.map(irq_counts);
    let steal0 = shared::clock::steal_ns();
    let t0 = now_ns();
    let end = t0 + (secs * 1e9) as u64;
    let (mut prev, mut over1, mut over5, mut lost) = (t0, 0u64, 0u64, 0u64);
    while prev < end {
        let t = now_ns();
        let d = t - prev;
        if d > 1000 {
            over1 += 1;
            lost += d;
            if d > 5000 {
                over5 += 1;
            }
        }
        prev = t;
    }
    println!(
        "clock gaps in {secs} s: {over1} > 1 µs ({:.0}/s), {over5} > 5 µs, {} lost in them",
        over1 as f64 / secs,
        fmt_ns(lost)
    );
    if let (Some(c), Some(b)) = (cpu, irq0) {
        print_irqs(c, &b, &irq_counts(c), 1.0);
    }
    if let (Some(a), Some(b)) = (steal0, shared::clock::steal_ns()) {
        println!("steal (all CPUs): {}", fmt_ns(b.saturating_sub(a)));
    }
}

fn set_ftz() {
    #[cfg(target_arch = "x86_64")]
    #[allow(deprecated)]
    // SAFETY: only sets the FTZ (bit 15) and DAZ (bit 6) flags of this thread's MXCSR.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | (1 << 15) | (1 << 6));
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut file: Option<PathBuf> = None;
    let mut opts = Opts {
        cycles: 200_000,
        evict_kb: 0,
        ftz: false,
        twin: false,
        clock_gaps_s: 0.0,
    };
    let (mut cpu, mut fifo, mut mlock) = (None, None, false);
    let num = |v: Option<String>, what: &str| -> usize {
        v.and_then(|s| s.parse().ok()).unwrap_or_else(|| {
            eprintln!("compute_probe: {what} needs a number");
            std::process::exit(2)
        })
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--cycles" => opts.cycles = num(args.next(), "--cycles"),
            "--evict" => opts.evict_kb = num(args.next(), "--evict"),
            "--cpu" => cpu = Some(num(args.next(), "--cpu")),
            "--fifo" => fifo = Some(num(args.next(), "--fifo") as i32),
            "--mlock" => mlock = true,
            "--ftz" => opts.ftz = true,
            "--twin" => opts.twin = true,
            "--clock-gaps" => opts.clock_gaps_s = num(args.next(), "--clock-gaps") as f64,
            _ => file = Some(PathBuf::from(a)),
        }
    }
    let sc = match Scenario::load(file.as_deref()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("compute_probe: {e}");
            std::process::exit(2)
        }
    };
    shared::realtime::apply("compute_probe", cpu, fifo, mlock);
    if opts.ftz {
        set_ftz();
    }
    if opts.clock_gaps_s > 0.0 {
        clock_gaps(cpu, opts.clock_gaps_s);
        return;
    }
    let probe = Probe {
        opts,
        cpu,
        q0: sc.q0.four(),
        dt: sc.run.dt(),
    };
    if let Err(e) = with_law(&sc, BuildOptions::default(), probe) {
        eprintln!("compute_probe: {e}");
        std::process::exit(2);
    }
}
