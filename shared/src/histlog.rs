//! HdrHistogram interval logs (the format of Java's `HistogramLogWriter`, readable by
//! `HistogramLogProcessor` and HdrHistogram plotters): one tagged interval per
//! measured quantity, values in ns (the max-value divisor 1000 makes the log's `max`
//! column read in µs). `hilo plant --hist-log` and the `hilo bench` baselines write them.

use std::path::Path;
use std::time::{Duration, SystemTime};

use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::V2DeflateSerializer;

use crate::histogram::LatencyHistogram;

/// Write `hists` (tag, histogram, interval length) as one interval log to `path`.
/// Tags must not contain spaces or commas; empty histograms are skipped.
pub fn write_interval_log(
    path: &Path,
    comment: &str,
    hists: &[(&str, &LatencyHistogram, Duration)],
) -> std::io::Result<()> {
    let mut buf: Vec<u8> = Vec::new();
    let mut ser = V2DeflateSerializer::new();
    let now = SystemTime::now();
    {
        let mut builder = IntervalLogWriterBuilder::new();
        for line in comment.lines() {
            builder.add_comment(line);
        }
        builder.add_comment("values in ns; max column in us (max value divisor 1000)");
        let mut w = builder
            .with_start_time(now)
            .with_base_time(now)
            .with_max_value_divisor(1000.0)
            .begin_log_with(&mut buf, &mut ser)?;
        for (tag, h, dur) in hists {
            if h.count() == 0 {
                continue;
            }
            let t = Tag::new(tag).ok_or_else(|| {
                std::io::Error::other(format!("invalid histogram log tag `{tag}`"))
            })?;
            w.write_histogram(h.inner(), Duration::ZERO, *dur, Some(t))
                .map_err(|e| std::io::Error::other(format!("histogram log: {e}")))?;
        }
    }
    std::fs::write(path, buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};

    #[test]
    fn log_has_one_tagged_interval_per_non_empty_histogram() {
        let mut a = LatencyHistogram::new();
        let mut b = LatencyHistogram::new();
        let empty = LatencyHistogram::new();
        for v in 1..=1000 {
            a.record(v * 10);
            b.record(v * 1000);
        }
        let dir = std::env::temp_dir().join(format!("hilo-histlog-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.hlog");
        let d = Duration::from_secs(2);
        write_interval_log(
            &p,
            "test log\nsecond line",
            &[("a", &a, d), ("empty", &empty, d), ("b", &b, d)],
        )
        .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let mut tags = Vec::new();
        let mut maxes = Vec::new();
        for e in IntervalLogIterator::new(&bytes) {
            if let LogEntry::Interval(h) = e.unwrap() {
                tags.push(h.tag().unwrap().as_str().to_string());
                maxes.push(h.max());
                assert_eq!(h.duration(), d);
            }
        }
        assert_eq!(tags, ["a", "b"]);
        // max in µs: 10 µs and 1 ms (within the histogram's 3 significant digits).
        assert!((maxes[0] - 10.0).abs() < 0.02, "{maxes:?}");
        assert!((maxes[1] - 1000.0).abs() < 2.0, "{maxes:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
