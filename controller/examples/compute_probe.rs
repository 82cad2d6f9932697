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
//! `--cpu N --fifo P --mlock` as the loop roles do.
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
}

struct Probe {
    opts: Opts,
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
    let probe = Probe {
        opts,
        q0: sc.q0.four(),
        dt: sc.run.dt(),
    };
    if let Err(e) = with_law(&sc, BuildOptions::default(), probe) {
        eprintln!("compute_probe: {e}");
        std::process::exit(2);
    }
}
