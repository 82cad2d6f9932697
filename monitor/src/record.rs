//! `--record FILE.mcap`: every state, torque, telemetry, stats and plant_info message
//! the monitor receives, as JSON on one MCAP channel per service, plus a `/gap`
//! channel for every hole (a hole is recorded and counted, never hidden).
//!
//! Log time = the message's own CLOCK_MONOTONIC timestamp: state `t_pub_ns`, torque
//! `t_compute_end_ns` (its publication), telemetry the `t_compute_end_ns` of the torque
//! of the same cycle (telemetry carries no clock of its own; the controller publishes it
//! right after that torque), stats `t_ns`, plant_info `start_ns`, gap the monitor's
//! clock. Chunked, uncompressed, with the summary section, so Foxglove and PlotJuggler
//! open it and seek.

use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{WriteOptions, Writer};
use serde::Serialize;

use hilo_wire::messages::{PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg};
use shared::error::{BoxError, HiloError, Result};

use crate::wire::{self, GapRec, PlantInfoRec, StateRec, StatsRec, TelemetryRec, TorqueRec};

/// How many recent torque publication times are kept to stamp telemetry.
const TORQUE_TIMES: usize = 4096;

pub struct Recorder {
    path: PathBuf,
    w: Writer<BufWriter<File>>,
    ch: BTreeMap<&'static str, u16>,
    counts: BTreeMap<&'static str, u64>,
    torque_times: VecDeque<(u64, u64)>,
    pub gaps: u64,
    pub missing: u64,
    buf: Vec<u8>,
}

fn err(path: &Path, e: impl Into<BoxError>) -> HiloError {
    HiloError::format(path, "recording", e)
}

impl Recorder {
    pub fn create(path: &Path) -> Result<Recorder> {
        let f = File::create(path).map_err(|e| err(path, e))?;
        let mut w = WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("hilo-monitor/", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(1 << 20))
            .create(BufWriter::with_capacity(1 << 20, f))
            .map_err(|e| err(path, e))?;
        let mut ch = BTreeMap::new();
        for (topic, name, schema) in wire::schemas() {
            let data = serde_json::to_vec(&schema).expect("schema serializes");
            let sid = w
                .add_schema(name, "jsonschema", &data)
                .map_err(|e| err(path, e))?;
            let cid = w
                .add_channel(sid, topic, "json", &BTreeMap::new())
                .map_err(|e| err(path, e))?;
            ch.insert(topic, cid);
        }
        Ok(Recorder {
            path: path.to_path_buf(),
            w,
            ch,
            counts: BTreeMap::new(),
            torque_times: VecDeque::with_capacity(TORQUE_TIMES),
            gaps: 0,
            missing: 0,
            buf: Vec::with_capacity(2048),
        })
    }

    fn put<T: Serialize>(&mut self, topic: &'static str, seq: u64, t: u64, rec: &T) -> Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, rec).map_err(|e| err(&self.path, e))?;
        let header = MessageHeader {
            channel_id: self.ch[topic],
            sequence: seq as u32,
            log_time: t,
            publish_time: t,
        };
        self.w
            .write_to_known_channel(&header, &self.buf)
            .map_err(|e| err(&self.path, e))?;
        *self.counts.entry(topic).or_insert(0) += 1;
        Ok(())
    }

    pub fn state(&mut self, s: &StateMsg) -> Result<()> {
        self.put(wire::TOPIC_STATE, s.seq, s.t_pub_ns, &StateRec::from(s))
    }
    pub fn torque(&mut self, t: &TorqueMsg) -> Result<()> {
        if self.torque_times.len() == TORQUE_TIMES {
            self.torque_times.pop_front();
        }
        self.torque_times.push_back((t.seq, t.t_compute_end_ns));
        self.put(
            wire::TOPIC_TORQUE,
            t.seq,
            t.t_compute_end_ns,
            &TorqueRec::from(t),
        )
    }
    /// `rx_ns`: when the monitor received it (used if the torque of that cycle was not seen).
    pub fn telemetry(&mut self, t: &TelemetryMsg, rx_ns: u64) -> Result<()> {
        let stamp = self
            .torque_times
            .iter()
            .rev()
            .find(|(s, _)| *s == t.seq)
            .map_or(rx_ns, |(_, c1)| *c1);
        self.put(wire::TOPIC_TELEMETRY, t.seq, stamp, &TelemetryRec::from(t))
    }
    pub fn stats(&mut self, s: &StatsMsg) -> Result<()> {
        self.put(wire::TOPIC_STATS, s.cycles, s.t_ns, &StatsRec::from(s))
    }
    pub fn plant_info(&mut self, p: &PlantInfoMsg, rx_ns: u64) -> Result<()> {
        let t = if p.start_ns > 0 { p.start_ns } else { rx_ns };
        self.put(wire::TOPIC_PLANT_INFO, 0, t, &PlantInfoRec::from(p))
    }
    pub fn gap(&mut self, g: &GapRec) -> Result<()> {
        self.gaps += 1;
        self.missing += g.missing;
        self.put(wire::TOPIC_GAP, g.after_seq, g.t_ns, g)
    }

    pub fn count(&self, topic: &str) -> u64 {
        self.counts.get(topic).copied().unwrap_or(0)
    }

    /// Write the run's description (`hilo.run`, see [`crate::meta`]) as a metadata record.
    pub fn describe(&mut self, run: &BTreeMap<String, String>) -> Result<()> {
        self.w
            .write_metadata(&Metadata {
                name: crate::meta::RUN_METADATA.into(),
                metadata: run.clone(),
            })
            .map_err(|e| err(&self.path, e))
    }

    /// Write the closing metadata (message counts, gaps) and the summary section.
    pub fn finish(mut self, extra: &[(&str, String)]) -> Result<()> {
        let mut md = BTreeMap::new();
        for (topic, n) in &self.counts {
            md.insert(
                format!("messages{}", topic.replace('/', ".")),
                n.to_string(),
            );
        }
        md.insert("gaps".into(), self.gaps.to_string());
        md.insert("missing_samples".into(), self.missing.to_string());
        for (k, v) in extra {
            md.insert((*k).to_string(), v.clone());
        }
        self.w
            .write_metadata(&Metadata {
                name: crate::meta::RECORDING_METADATA.into(),
                metadata: md,
            })
            .map_err(|e| err(&self.path, e))?;
        self.w.finish().map_err(|e| err(&self.path, e))?;
        Ok(())
    }
}

/// zstd level of [`write_compressed`]. On a 0.5 s recording (670 kB of JSON) level 9
/// gives 179 kB in 0.16 s, level 19 146 kB in 2.7 s (measured on a loaded 2-core VM):
/// tests write goldens too, so the cheap level.
const GOLDEN_ZSTD_LEVEL: u32 = 9;

/// A copy of the recording `src` at `dst` with zstd-compressed chunks: every message
/// (with its schema and channel) in file order, then every metadata record, `hilo.run`
/// first. Golden recordings are committed this way (JSON floats compress ≈ 4×). The
/// live recorder stays uncompressed: compressing on the monitor's thread would slow a
/// lockstep loop's monitor, and a monitor that falls behind loses samples.
pub fn write_compressed(src: &Path, dst: &Path) -> Result<()> {
    let bytes = std::fs::read(src).map_err(|e| err(src, e))?;
    let f = File::create(dst).map_err(|e| err(dst, e))?;
    let mut w = WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(GOLDEN_ZSTD_LEVEL)
        .profile("")
        .library(concat!("hilo-monitor/", env!("CARGO_PKG_VERSION")))
        .chunk_size(Some(8 << 20))
        .create(BufWriter::new(f))
        .map_err(|e| err(dst, e))?;
    for m in mcap::MessageStream::new(&bytes).map_err(|e| err(src, e))? {
        w.write(&m.map_err(|e| err(src, e))?)
            .map_err(|e| err(dst, e))?;
    }
    let mut md = crate::meta::read_metadata(&bytes);
    let run = md.remove(crate::meta::RUN_METADATA);
    for (name, metadata) in run
        .map(|r| (crate::meta::RUN_METADATA.to_string(), r))
        .into_iter()
        .chain(md)
    {
        w.write_metadata(&Metadata { name, metadata })
            .map_err(|e| err(dst, e))?;
    }
    w.finish().map_err(|e| err(dst, e))?;
    Ok(())
}
