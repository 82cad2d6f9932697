//! Gap detector: one thread per CPU, pinned and (where permitted) SCHED_FIFO 99,
//! waking every `period` on an absolute deadline. A wake-up `threshold` or more past
//! its deadline means that CPU ran nothing for that long: the hypervisor took the vCPU
//! away (the ≈ 100 ms stalls of this VM) or something with higher priority held it.
//! The count sits beside each cell's deadline misses, so misses can be attributed.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use serde::{Deserialize, Serialize};
use shared::clock::{now_ns, sleep_until_ns};

/// A wake-up this late is a stall (same threshold as the plant's `stalls`).
pub const GAP_THRESHOLD_NS: u64 = 10_000_000;

/// Counts late wake-ups of a periodic thread. Pure: fed deadline and wake time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GapCounter {
    pub threshold_ns: u64,
    /// Wake-ups observed.
    pub wakeups: u64,
    /// Wake-ups at least `threshold_ns` late.
    pub gaps: u64,
    /// Sum of the lateness of those wake-ups, ns.
    pub gap_ns: u64,
    /// Worst lateness seen (gap or not), ns.
    pub max_late_ns: u64,
}

impl GapCounter {
    pub fn new(threshold_ns: u64) -> Self {
        Self {
            threshold_ns,
            ..Self::default()
        }
    }
    /// One wake-up at `woke_ns` for the deadline `due_ns`.
    pub fn observe(&mut self, due_ns: u64, woke_ns: u64) {
        let late = woke_ns.saturating_sub(due_ns);
        self.wakeups += 1;
        self.max_late_ns = self.max_late_ns.max(late);
        if late >= self.threshold_ns {
            self.gaps += 1;
            self.gap_ns += late;
        }
    }
    /// Combine the counts of two detectors (e.g. one per CPU).
    pub fn merge(&mut self, o: &GapCounter) {
        self.wakeups += o.wakeups;
        self.gaps += o.gaps;
        self.gap_ns += o.gap_ns;
        self.max_late_ns = self.max_late_ns.max(o.max_late_ns);
    }
}

/// Next absolute deadline after a wake-up at `now`: skip the ticks a stall swallowed
/// so one long gap counts once, not once per missed tick.
pub fn next_due(due: u64, period: u64, now: u64) -> u64 {
    let mut d = due + period;
    if d <= now {
        d += (now - d) / period * period + period;
    }
    d
}

/// Running detector threads; `stop()` joins them and returns the merged and per-CPU counts.
pub struct GapDetector {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<GapCounter>>,
}

impl GapDetector {
    /// Start one thread per CPU in `cpus`, waking every `period_ns`.
    pub fn start(cpus: &[usize], period_ns: u64, fifo: bool) -> GapDetector {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = cpus
            .iter()
            .map(|&cpu| {
                let stop = stop.clone();
                std::thread::Builder::new()
                    .name(format!("gap-cpu{cpu}"))
                    .spawn(move || {
                        let _ = shared::realtime::pin_to_cpu(cpu);
                        if fifo {
                            let _ = shared::realtime::set_fifo(99);
                        }
                        let mut g = GapCounter::new(GAP_THRESHOLD_NS);
                        let mut due = now_ns() + period_ns;
                        while !stop.load(Ordering::Relaxed) {
                            sleep_until_ns(due);
                            let w = now_ns();
                            g.observe(due, w);
                            due = next_due(due, period_ns, w);
                        }
                        g
                    })
                    .expect("spawn gap detector thread")
            })
            .collect();
        GapDetector { stop, threads }
    }

    pub fn stop(self) -> (GapCounter, Vec<GapCounter>) {
        self.stop.store(true, Ordering::Relaxed);
        let per: Vec<GapCounter> = self
            .threads
            .into_iter()
            .map(|t| t.join().unwrap_or_default())
            .collect();
        let mut all = GapCounter::new(GAP_THRESHOLD_NS);
        for g in &per {
            all.merge(g);
        }
        (all, per)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_only_wakeups_past_the_threshold() {
        let mut g = GapCounter::new(10_000_000);
        g.observe(1_000, 1_050); // 50 ns late
        g.observe(2_000_000, 2_000_000 + 9_999_999); // just under
        g.observe(3_000_000, 3_000_000 + 10_000_000); // exactly the threshold
        g.observe(4_000_000, 4_000_000 + 100_000_000); // a 100 ms vCPU stall
        g.observe(5_000_000, 4_000_000); // woke early (clock says before due): 0 late
        assert_eq!(g.wakeups, 5);
        assert_eq!(g.gaps, 2);
        assert_eq!(g.gap_ns, 110_000_000);
        assert_eq!(g.max_late_ns, 100_000_000);
    }

    #[test]
    fn merge_adds_counts_and_keeps_the_worst() {
        let mut a = GapCounter::new(10);
        a.observe(0, 20);
        let mut b = GapCounter::new(10);
        b.observe(0, 5);
        b.observe(0, 50);
        a.merge(&b);
        assert_eq!((a.wakeups, a.gaps, a.gap_ns, a.max_late_ns), (3, 2, 70, 50));
    }

    #[test]
    fn a_long_stall_skips_the_ticks_it_swallowed() {
        // 2 ms period; woke 101 ms after the deadline at 10 ms.
        let d = next_due(10_000_000, 2_000_000, 111_000_000);
        assert!(d > 111_000_000 && d <= 113_000_000, "{d}");
        assert_eq!((d - 10_000_000) % 2_000_000, 0);
        // On time: simply the next tick.
        assert_eq!(next_due(10_000_000, 2_000_000, 10_000_100), 12_000_000);
    }

    #[test]
    fn detector_threads_run_and_stop() {
        let det = GapDetector::start(&[0], 1_000_000, false);
        std::thread::sleep(std::time::Duration::from_millis(20));
        let (all, per) = det.stop();
        assert_eq!(per.len(), 1);
        assert!(all.wakeups >= 1, "{all:?}");
        assert_eq!(all.threshold_ns, GAP_THRESHOLD_NS);
    }
}
