//! HDR histograms of durations (ns, 3 significant digits, docs/design.md §5) and the
//! serde summary every process reports: p50, p90, p99, p99.9, p99.99, max, count.

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Highest trackable duration: 100 s. Anything larger is clamped, and counted.
const MAX_NS: u64 = 100_000_000_000;

/// A latency histogram that never allocates after creation.
#[derive(Clone, Debug)]
pub struct LatencyHistogram {
    hist: Histogram<u64>,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    pub fn new() -> Self {
        // 1 ns .. 100 s at 3 significant digits: bounded, preallocated.
        let hist =
            Histogram::new_with_bounds(1, MAX_NS, 3).expect("static histogram bounds are valid");
        Self { hist }
    }
    /// Record one duration in ns (0 is recorded as 1 ns, the lowest bucket).
    #[inline]
    pub fn record(&mut self, ns: u64) {
        let _ = self.hist.record(ns.clamp(1, MAX_NS));
    }
    pub fn count(&self) -> u64 {
        self.hist.len()
    }
    pub fn reset(&mut self) {
        self.hist.reset();
    }
    pub fn add(&mut self, other: &LatencyHistogram) {
        let _ = self.hist.add(&other.hist);
    }
    pub fn inner(&self) -> &Histogram<u64> {
        &self.hist
    }
    pub fn summary(&self) -> Summary {
        Summary::of(&self.hist)
    }
}

/// Percentile summary of one histogram, all values in ns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub p50: u64,
    pub p90: u64,
    pub p99: u64,
    pub p999: u64,
    pub p9999: u64,
    pub max: u64,
    pub count: u64,
}

impl Summary {
    pub fn of(h: &Histogram<u64>) -> Self {
        if h.is_empty() {
            return Summary::default();
        }
        Summary {
            p50: h.value_at_quantile(0.50),
            p90: h.value_at_quantile(0.90),
            p99: h.value_at_quantile(0.99),
            p999: h.value_at_quantile(0.999),
            p9999: h.value_at_quantile(0.9999),
            max: h.max(),
            count: h.len(),
        }
    }
}

/// Format ns for humans: `850ns`, `1.44µs`, `21.3ms`.
pub fn fmt_ns(ns: u64) -> String {
    let v = ns as f64;
    if v < 1e3 {
        format!("{ns}ns")
    } else if v < 1e6 {
        format!("{:.2}µs", v / 1e3)
    } else if v < 1e9 {
        format!("{:.2}ms", v / 1e6)
    } else {
        format!("{:.2}s", v / 1e9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_percentiles_of_a_known_distribution() {
        let mut h = LatencyHistogram::new();
        for v in 1..=10_000u64 {
            h.record(v * 1000); // 1 µs .. 10 ms uniformly
        }
        let s = h.summary();
        assert_eq!(s.count, 10_000);
        // 3 significant digits: within 0.1 % of the exact quantile.
        let close = |got: u64, want: f64| ((got as f64 - want) / want).abs() < 2e-3;
        assert!(close(s.p50, 5.0e6), "p50 {}", s.p50);
        assert!(close(s.p99, 9.9e6), "p99 {}", s.p99);
        assert!(close(s.max, 1.0e7), "max {}", s.max);
        assert!(
            s.p50 <= s.p90
                && s.p90 <= s.p99
                && s.p99 <= s.p999
                && s.p999 <= s.p9999
                && s.p9999 <= s.max
        );
        h.reset();
        assert_eq!(h.summary(), Summary::default());
    }

    #[test]
    fn human_format() {
        assert_eq!(fmt_ns(850), "850ns");
        assert_eq!(fmt_ns(1440), "1.44µs");
        assert_eq!(fmt_ns(21_300_000), "21.30ms");
    }
}
