//! Recorded against replayed: max |Δ| per joint (per parameter for Θ̂), the first
//! cycle beyond the tolerance with both values, the JSON report and the diff MCAP.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;
use shared::scenario::Scenario;

use super::input::Input;
use super::peer::{ControllerCmd, Fed};

/// |a − b|, with two non-finite values of the same kind equal (a NaN torque answers a
/// state the law refused) and a finite against a non-finite one infinitely apart.
pub fn abs_diff(a: f64, b: f64) -> f64 {
    if a.is_finite() && b.is_finite() {
        (a - b).abs()
    } else if (a.is_nan() && b.is_nan()) || a == b {
        0.0
    } else {
        f64::INFINITY
    }
}

/// The first cycle where some entry differs by more than the tolerance.
#[derive(Clone, Debug, Serialize)]
pub struct Divergence {
    pub cycle: u64,
    pub t_sim: f64,
    /// The entries (joints, or parameters) beyond the tolerance at that cycle.
    pub indices: Vec<usize>,
    pub recorded: Vec<f64>,
    pub replayed: Vec<f64>,
}

/// One compared quantity (τ, or Θ̂).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Comparison {
    pub cycles_compared: u64,
    /// Cycles with some entry beyond the tolerance.
    pub cycles_beyond: u64,
    /// Max |Δ| per entry over the compared cycles.
    pub max_abs_diff: Vec<f64>,
    pub first_beyond: Option<Divergence>,
    /// Cycles whose value was recorded but not replayed, or the other way round.
    pub unmatched: u64,
}

impl Comparison {
    pub fn push(&mut self, cycle: u64, t_sim: f64, recorded: &[f64], replayed: &[f64], tol: f64) {
        let n = recorded.len().max(replayed.len());
        if self.max_abs_diff.len() < n {
            self.max_abs_diff.resize(n, 0.0);
        }
        let mut beyond = Vec::new();
        for i in 0..n {
            let d = match (recorded.get(i), replayed.get(i)) {
                (Some(a), Some(b)) => abs_diff(*a, *b),
                _ => f64::INFINITY,
            };
            if d > self.max_abs_diff[i] || d.is_nan() {
                self.max_abs_diff[i] = d;
            }
            if d > tol {
                beyond.push(i);
            }
        }
        self.cycles_compared += 1;
        if !beyond.is_empty() {
            self.cycles_beyond += 1;
            if self.first_beyond.is_none() {
                self.first_beyond = Some(Divergence {
                    cycle,
                    t_sim,
                    indices: beyond,
                    recorded: recorded.to_vec(),
                    replayed: replayed.to_vec(),
                });
            }
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ReplayReport {
    pub recording: String,
    pub scenario: String,
    pub robot: String,
    /// How the replayed controller was started.
    pub controller: String,
    pub recorded_git_commit: String,
    pub git_commit: String,
    pub tol: f64,
    /// Cycles in the recording that could be fed (up to its end or its first gap).
    pub cycles: u64,
    pub tau: Comparison,
    /// Θ̂ of adaptive laws, from the telemetry (empty for other laws).
    pub theta_hat: Comparison,
    /// The cycles fed per second (from the answer to cycle 0 to the last).
    pub cycles_per_s: f64,
    pub wall_s: f64,
    /// The recording holds the plant's final state (a run recorded to its end).
    pub complete: bool,
    /// The recording's gap that ended the replay early, if any.
    pub gap: Option<String>,
    pub pass: bool,
}

pub fn compare(
    tol: f64,
    input: &Input,
    sc: &Scenario,
    controller: &ControllerCmd,
    fed: &Fed,
    wall_s: f64,
) -> ReplayReport {
    let mut tau = Comparison::default();
    for (k, (c, replayed)) in input.cycles.iter().zip(&fed.torques).enumerate() {
        tau.push(k as u64, c.state.t_sim, &c.torque.tau, replayed, tol);
    }
    tau.unmatched = input.cycles.len().abs_diff(fed.torques.len()) as u64;
    let mut theta_hat = Comparison::default();
    let n = input.cycles.len() as u64;
    let recorded: BTreeMap<u64, &[f64]> = input
        .telemetry
        .iter()
        .filter(|(k, t)| **k < n && !t.theta_hat.is_empty())
        .map(|(k, t)| (*k, t.theta_hat.as_slice()))
        .collect();
    let replayed: BTreeMap<u64, &[f64]> = fed
        .theta_hat
        .iter()
        .filter(|(k, t)| **k < n && !t.is_empty())
        .map(|(k, t)| (*k, t.as_slice()))
        .collect();
    for (k, rec) in &recorded {
        match replayed.get(k) {
            Some(rep) => {
                let t_sim = input.cycles[*k as usize].state.t_sim;
                theta_hat.push(*k, t_sim, rec, rep, tol);
            }
            None => theta_hat.unmatched += 1,
        }
    }
    theta_hat.unmatched += replayed
        .keys()
        .filter(|k| !recorded.contains_key(k))
        .count() as u64;
    let pass = tau.cycles_beyond == 0
        && tau.unmatched == 0
        && theta_hat.cycles_beyond == 0
        && theta_hat.unmatched == 0;
    ReplayReport {
        recording: input.file.clone(),
        scenario: sc.file.clone(),
        robot: sc.robot_name(),
        controller: controller.describe(),
        recorded_git_commit: input.get(monitor::meta::key::GIT_COMMIT).to_string(),
        git_commit: monitor::meta::GIT_COMMIT.to_string(),
        tol,
        cycles: input.cycles.len() as u64,
        tau,
        theta_hat,
        cycles_per_s: if fed.loop_s > 0.0 {
            (fed.torques.len().saturating_sub(1)) as f64 / fed.loop_s
        } else {
            0.0
        },
        wall_s,
        complete: input.complete,
        gap: input.gap.as_ref().map(|g| g.to_string()),
        pass,
    }
}

fn fmt_vec(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.12e}")).collect();
    format!("[{}]", s.join(", "))
}

impl ReplayReport {
    pub fn print(&self, _sc: &Scenario) {
        println!(
            "hilo replay: {} ({} cycles) against {}: tol {:e}",
            self.recording, self.cycles, self.controller, self.tol
        );
        let show = |name: &str, unit: &str, c: &Comparison| {
            if c.cycles_compared == 0 && c.unmatched == 0 {
                return;
            }
            let max: Vec<String> = c.max_abs_diff.iter().map(|x| format!("{x:.3e}")).collect();
            println!(
                "  {name}: {} cycles compared, {} beyond tol, {} unmatched; max |Δ| per entry {unit}: [{}]",
                c.cycles_compared,
                c.cycles_beyond,
                c.unmatched,
                max.join(", ")
            );
            if let Some(d) = &c.first_beyond {
                println!(
                    "    first beyond tol: cycle {} (t = {:.4} s), entries {:?}\n      recorded {}\n      replayed {}",
                    d.cycle,
                    d.t_sim,
                    d.indices,
                    fmt_vec(&d.recorded),
                    fmt_vec(&d.replayed)
                );
            }
        };
        show("τ", "(N·m)", &self.tau);
        show("Θ̂", "", &self.theta_hat);
        println!(
            "  {:.0} cycles/s; {}",
            self.cycles_per_s,
            if self.pass {
                "PASS: within tolerance"
            } else {
                "FAIL: beyond tolerance"
            }
        );
    }
}

/// `--out DIFF.mcap`: channel `/replay`, one message per cycle with the recorded and
/// the replayed torque and their difference side by side (log time = simulated time).
pub fn write_diff(
    path: &Path,
    input: &Input,
    fed: &Fed,
    report: &ReplayReport,
) -> Result<(), String> {
    use monitor::mcap::records::{MessageHeader, Metadata};
    let f = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = monitor::mcap::WriteOptions::new()
        .profile("")
        .library(concat!("hilo-replay/", env!("CARGO_PKG_VERSION")))
        .create(std::io::BufWriter::new(f))
        .map_err(|e| e.to_string())?;
    let schema = serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "hilo.Replay",
        "type": "object",
        "properties": {
            "seq": {"type": "integer"}, "t_sim": {"type": "number"},
            "tau_recorded": {"type": "array", "items": {"type": ["number", "null"]}},
            "tau_replayed": {"type": "array", "items": {"type": ["number", "null"]}},
            "dtau": {"type": "array", "items": {"type": ["number", "null"]}},
            "theta_hat_recorded": {"type": "array", "items": {"type": ["number", "null"]}},
            "theta_hat_replayed": {"type": "array", "items": {"type": ["number", "null"]}},
        },
    });
    let sid = w
        .add_schema("hilo.Replay", "jsonschema", schema.to_string().as_bytes())
        .map_err(|e| e.to_string())?;
    let cid = w
        .add_channel(sid, "/replay", "json", &BTreeMap::new())
        .map_err(|e| e.to_string())?;
    let empty: Vec<f64> = Vec::new();
    for (k, (c, rep)) in input.cycles.iter().zip(&fed.torques).enumerate() {
        let k = k as u64;
        let dtau: Vec<f64> = c.torque.tau.iter().zip(rep).map(|(a, b)| b - a).collect();
        let msg = serde_json::json!({
            "seq": k,
            "t_sim": c.state.t_sim,
            "tau_recorded": c.torque.tau,
            "tau_replayed": rep,
            "dtau": dtau,
            "theta_hat_recorded": input.telemetry.get(&k).map_or(&empty, |t| &t.theta_hat),
            "theta_hat_replayed": fed.theta_hat.get(&k).unwrap_or(&empty),
        });
        let t = (c.state.t_sim.max(0.0) * 1e9) as u64;
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: cid,
                sequence: k as u32,
                log_time: t,
                publish_time: t,
            },
            msg.to_string().as_bytes(),
        )
        .map_err(|e| e.to_string())?;
    }
    let mut md = input.run.clone();
    md.insert(
        "replay.report".into(),
        serde_json::to_string(report).map_err(|e| e.to_string())?,
    );
    w.write_metadata(&Metadata {
        name: "hilo.replay".into(),
        metadata: md,
    })
    .map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())?;
    Ok(())
}
