//! Reading a recording back (export, plots, tests).

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

use shared::error::{BoxError, HiloError, Result};

use crate::wire::{self, GapRec, PlantInfoRec, StateRec, StatsRec, TelemetryRec, TorqueRec};

/// One recorded message as it is in the file.
#[derive(Clone, Debug)]
pub struct RawMsg {
    pub topic: String,
    pub log_time: u64,
    pub sequence: u32,
    pub json: Value,
}

/// Every message of a recording, typed, in file order per channel.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub states: Vec<StateRec>,
    pub torques: Vec<TorqueRec>,
    pub telemetry: Vec<TelemetryRec>,
    pub stats: Vec<StatsRec>,
    pub plant_info: Option<PlantInfoRec>,
    pub gaps: Vec<GapRec>,
    pub metadata: BTreeMap<String, String>,
}

/// All messages in file order, undecoded beyond JSON.
pub fn read_raw(path: &Path) -> Result<(Vec<RawMsg>, BTreeMap<String, String>)> {
    let bytes = std::fs::read(path).map_err(|e| HiloError::file(path, "cannot read", e))?;
    let bad = |e: BoxError| HiloError::format(path, "not a readable MCAP file", e);
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| bad(e.into()))? {
        let m = m.map_err(|e| bad(e.into()))?;
        let json: Value = serde_json::from_slice(&m.data).map_err(|e| bad(e.into()))?;
        out.push(RawMsg {
            topic: m.channel.topic.clone(),
            log_time: m.log_time,
            sequence: m.sequence,
            json,
        });
    }
    let mut md = BTreeMap::new();
    if let Ok(Some(summary)) = mcap::Summary::read(&bytes) {
        for idx in summary.metadata_indexes {
            if let Ok(m) = summary_metadata(&bytes, &idx) {
                md.extend(m);
            }
        }
    }
    Ok((out, md))
}

fn summary_metadata(
    bytes: &[u8],
    idx: &mcap::records::MetadataIndex,
) -> std::result::Result<BTreeMap<String, String>, mcap::McapError> {
    let m = mcap::read::metadata(bytes, idx)?;
    Ok(m.metadata)
}

impl Recording {
    pub fn load(path: &Path) -> Result<Recording> {
        let (raw, metadata) = read_raw(path)?;
        let mut r = Recording {
            metadata,
            ..Default::default()
        };
        let bad = |topic: &str, e: serde_json::Error| HiloError::format(path, topic, e);
        for m in raw {
            let t = m.topic.as_str();
            match t {
                wire::TOPIC_STATE => r
                    .states
                    .push(serde_json::from_value(m.json).map_err(|e| bad(t, e))?),
                wire::TOPIC_TORQUE => r
                    .torques
                    .push(serde_json::from_value(m.json).map_err(|e| bad(t, e))?),
                wire::TOPIC_TELEMETRY => r
                    .telemetry
                    .push(serde_json::from_value(m.json).map_err(|e| bad(t, e))?),
                wire::TOPIC_STATS => r
                    .stats
                    .push(serde_json::from_value(m.json).map_err(|e| bad(t, e))?),
                wire::TOPIC_PLANT_INFO => {
                    r.plant_info = Some(serde_json::from_value(m.json).map_err(|e| bad(t, e))?)
                }
                wire::TOPIC_GAP => r
                    .gaps
                    .push(serde_json::from_value(m.json).map_err(|e| bad(t, e))?),
                _ => {}
            }
        }
        Ok(r)
    }

    /// The scenario name the plant announced (empty if unknown).
    pub fn scenario(&self) -> String {
        self.plant_info
            .as_ref()
            .map(|p| p.scenario.clone())
            .unwrap_or_default()
    }
}
