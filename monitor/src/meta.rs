//! What makes a recording self-describing: the `hilo.run` metadata record every MCAP
//! hilo writes carries — the scenario text as read and the command-line overrides, the
//! resolved robot parameters, mode and rate, the initial state, hilo's version and git
//! commit, and the controller's identity. `hilo replay` re-runs a recording from it;
//! `hilo monitor info FILE.mcap` prints it.

use std::collections::BTreeMap;
use std::path::Path;

use hilo_cli::args::CommonArgs;
use hilo_model::params::RobotParams;
use serde_json::json;
use shared::error::{HiloError, Result};
use shared::scenario::{Scenario, DEFAULT_SCENARIO_TOML};

/// Name of the metadata record written at the start of each recording.
pub const RUN_METADATA: &str = "hilo.run";
/// Name of the closing metadata record (message counts, gaps).
pub const RECORDING_METADATA: &str = "hilo.recording";

/// hilo's version and the git commit it was built from ("unknown" outside a checkout).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
pub const GIT_COMMIT: &str = env!("HILO_GIT_COMMIT");

/// Keys of the `hilo.run` record.
pub mod key {
    pub const SCENARIO_NAME: &str = "scenario.name";
    pub const SCENARIO_FILE: &str = "scenario.file";
    pub const SCENARIO_TOML: &str = "scenario.toml";
    pub const OVERRIDES: &str = "scenario.overrides";
    pub const DURATION_S: &str = "run.duration_s";
    pub const RATE_HZ: &str = "run.rate_hz";
    pub const MODE: &str = "run.mode";
    pub const ROBOT: &str = "robot.name";
    pub const ROBOT_PARAMS: &str = "robot.params";
    pub const Q0: &str = "initial.q";
    pub const QD0: &str = "initial.qd";
    pub const CONTROLLER: &str = "controller";
    pub const CONTROLLER_LAW: &str = "controller.law";
    pub const VERSION: &str = "hilo.version";
    pub const GIT_COMMIT: &str = "hilo.git_commit";
}

/// The resolved parameters as JSON (`{"kind": …, "params": {…}}`).
pub fn robot_params_json(p: &RobotParams) -> String {
    let v = match p {
        RobotParams::Planar4(x) => json!({"kind": "planar4", "params": x}),
        RobotParams::Quanser4(x) => json!({"kind": "quanser4", "params": x}),
    };
    v.to_string()
}

/// The command-line overrides of the scenario, as arguments (`--duration=2 --lockstep`).
pub fn overrides(common: &CommonArgs) -> Vec<String> {
    let mut a = Vec::new();
    if let Some(d) = common.duration {
        a.push(format!("--duration={d}"));
    }
    if let Some(r) = common.rate {
        a.push(format!("--rate={r}"));
    }
    if common.lockstep {
        a.push("--lockstep".into());
    }
    a
}

/// The `hilo.run` record for a run of `sc` (loaded from `common`); `controller`: how
/// the controller was started, if not as the scenario's built-in law.
pub fn run_metadata(
    common: &CommonArgs,
    sc: &Scenario,
    controller: Option<&str>,
) -> Result<BTreeMap<String, String>> {
    let text = match &common.scenario {
        Some(p) => std::fs::read_to_string(p).map_err(|e| {
            HiloError::config(
                p.display().to_string(),
                "(file)",
                format!("cannot read: {e}"),
            )
        })?,
        None => DEFAULT_SCENARIO_TOML.to_string(),
    };
    let law = sc.controller.kind().as_str();
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put(key::SCENARIO_NAME, sc.name.clone());
    put(key::SCENARIO_FILE, sc.file.clone());
    put(key::SCENARIO_TOML, text);
    put(key::OVERRIDES, overrides(common).join(" "));
    put(key::DURATION_S, sc.run.duration_s.to_string());
    put(key::RATE_HZ, sc.run.rate_hz.to_string());
    put(
        key::MODE,
        if sc.run.lockstep { "lockstep" } else { "paced" }.into(),
    );
    put(key::ROBOT, sc.robot_name());
    // A URDF robot's parameters are its file (by name; Θ is in the plant info).
    let params = match &sc.urdf_file {
        Some(f) => json!({"kind": "urdf", "urdf": f}).to_string(),
        None => robot_params_json(&sc.robot),
    };
    put(key::ROBOT_PARAMS, params);
    put(key::Q0, json!(sc.q0).to_string());
    put(key::QD0, json!(sc.qd0).to_string());
    put(
        key::CONTROLLER,
        controller.map_or_else(|| format!("built-in {law}"), |c| format!("command {c}")),
    );
    put(key::CONTROLLER_LAW, law.to_string());
    put(key::VERSION, VERSION.to_string());
    put(key::GIT_COMMIT, GIT_COMMIT.to_string());
    Ok(m)
}

/// Every metadata record of an MCAP file by name (from its summary section; a file
/// without one — truncated — is read record by record).
pub fn read_metadata(bytes: &[u8]) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    if let Ok(Some(summary)) = mcap::Summary::read(bytes) {
        for idx in &summary.metadata_indexes {
            if let Ok(m) = mcap::read::metadata(bytes, idx) {
                out.insert(m.name, m.metadata);
            }
        }
        return out;
    }
    if let Ok(records) = mcap::read::LinearReader::new(bytes) {
        for r in records {
            match r {
                Ok(mcap::records::Record::Metadata(m)) => {
                    out.insert(m.name, m.metadata);
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }
    out
}

/// Message count per channel topic (the summary's statistics, else counted).
pub fn message_counts(bytes: &[u8]) -> std::result::Result<BTreeMap<String, u64>, String> {
    let mut out = BTreeMap::new();
    if let Ok(Some(summary)) = mcap::Summary::read(bytes) {
        if let Some(stats) = &summary.stats {
            for (id, ch) in &summary.channels {
                let n = stats.channel_message_counts.get(id).copied().unwrap_or(0);
                out.insert(ch.topic.clone(), n);
            }
            return Ok(out);
        }
    }
    for m in mcap::MessageStream::new(bytes).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| e.to_string())?;
        *out.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    Ok(out)
}

/// `monitor info FILE.mcap`: the run's description and the message counts.
pub fn info(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| HiloError::file(path, "cannot read", e))?;
    let bad = |e: String| HiloError::format(path, "not a readable MCAP file", e);
    let counts = message_counts(&bytes).map_err(bad)?;
    let md = read_metadata(&bytes);
    let mut s = format!("{}\n", path.display());
    match md.get(RUN_METADATA) {
        Some(run) => {
            for (k, v) in run {
                if k == key::SCENARIO_TOML {
                    continue;
                }
                s.push_str(&format!("  {k}: {v}\n"));
            }
        }
        None => s.push_str("  (no hilo.run metadata: not self-describing)\n"),
    }
    if let Some(rec) = md.get(RECORDING_METADATA) {
        for (k, v) in rec.iter().filter(|(k, _)| !k.starts_with("messages.")) {
            s.push_str(&format!("  {k}: {v}\n"));
        }
    }
    s.push_str("  messages:\n");
    for (topic, n) in &counts {
        s.push_str(&format!("    {topic:<12} {n}\n"));
    }
    if let Some(text) = md.get(RUN_METADATA).and_then(|r| r.get(key::SCENARIO_TOML)) {
        s.push_str("  scenario (as read):\n");
        for line in text.lines() {
            s.push_str(&format!("    | {line}\n"));
        }
    }
    Ok(s)
}
