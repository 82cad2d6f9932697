//! `--hlog FILE`: HdrHistogram interval logs (the format of Java's
//! `HistogramLogWriter`, read by `HistogramLogProcessor`, HdrHistogram's plotters and
//! the hdrhistogram crate's `IntervalLogIterator`), one interval per second with two
//! tagged histograms: `round_trip` and `compute`, values in ns.
//!
//! Where the values come from (the monitor sees no raw plant samples): the round trip
//! of cycle k−1 travels on state k (`StateMsg::prev_round_trip_ns`, State/v2), the
//! compute time of cycle k is `t_compute_end_ns − t_compute_start_ns` of torque k. So
//! as long as the monitor loses nothing (lockstep: never), the log holds exactly the
//! plant's and the controller's samples.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::V2DeflateSerializer;
use hdrhistogram::Histogram;

use shared::error::{BoxError, HiloError, Result};

pub const TAG_ROUND_TRIP: &str = "round_trip";
pub const TAG_COMPUTE: &str = "compute";

pub struct HlogWriter {
    path: PathBuf,
    out: BufWriter<File>,
    ser: V2DeflateSerializer,
    /// Monitor clock (ns) at the log's BaseTime.
    base_ns: u64,
    pub intervals: u64,
}

fn err(path: &Path, e: impl Into<BoxError>) -> HiloError {
    HiloError::format(path, "histogram log", e)
}

impl HlogWriter {
    /// Start a log; `base_ns` is the monitor clock that interval timestamps count from.
    pub fn create(path: &Path, base_ns: u64, comment: &str) -> Result<HlogWriter> {
        let f = File::create(path).map_err(|e| err(path, e))?;
        let mut out = BufWriter::new(f);
        let mut ser = V2DeflateSerializer::new();
        let now = SystemTime::now();
        {
            let mut b = IntervalLogWriterBuilder::new();
            for line in comment.lines() {
                b.add_comment(line);
            }
            b.add_comment("tags: round_trip (plant: torque received - state published), compute (controller: torque computation); values in ns");
            b.with_start_time(now)
                .with_base_time(now)
                .begin_log_with(&mut out, &mut ser)
                .map_err(|e| err(path, e))?;
        }
        out.flush().map_err(|e| err(path, e))?;
        Ok(HlogWriter {
            path: path.to_path_buf(),
            out,
            ser,
            base_ns,
            intervals: 0,
        })
    }

    /// Append one interval `[start_ns, end_ns)` (monitor clock); empty histograms are skipped.
    pub fn interval(
        &mut self,
        start_ns: u64,
        end_ns: u64,
        hists: &[(&str, &Histogram<u64>)],
    ) -> Result<()> {
        let start = Duration::from_nanos(start_ns.saturating_sub(self.base_ns));
        let dur = Duration::from_nanos(end_ns.saturating_sub(start_ns));
        // A header-less writer per interval: the builder writes nothing without options.
        let mut w = IntervalLogWriterBuilder::new()
            .begin_log_with(&mut self.out, &mut self.ser)
            .map_err(|e| err(&self.path, e))?;
        for (tag, h) in hists {
            if h.is_empty() {
                continue;
            }
            let tag = Tag::new(tag).expect("static tags are valid");
            w.write_histogram(*h, start, dur, Some(tag))
                .map_err(|e| err(&self.path, e))?;
        }
        self.intervals += 1;
        self.out.flush().map_err(|e| err(&self.path, e))
    }
}
