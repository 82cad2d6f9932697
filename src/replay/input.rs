//! What a replay reads: a self-describing recording, checked and cut into the
//! cycles it can feed (cycle 0 on, one state and its recorded torque per cycle, up to
//! the plant's final state or the first gap).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hilo_wire::messages::flags;
use monitor::meta::{key, RUN_METADATA};
use monitor::recording::Recording;
use monitor::wire::{StateRec, TelemetryRec, TorqueRec};
use shared::scenario::Scenario;

/// Why a replay cannot start or cannot go on. One line each, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{file}: not a readable hilo recording: {reason}")]
    Unreadable { file: String, reason: String },
    #[error("{file}: no `hilo.run` metadata: not a self-describing hilo recording (another tool's MCAP, or hilo before recordings carried their scenario)")]
    NoMetadata { file: String },
    #[error("{file}: metadata `{field}`: {reason}")]
    BadMetadata {
        file: String,
        field: &'static str,
        reason: String,
    },
    #[error("{file}: recorded on robot `{recorded}`, but scenario {scenario} is for `{wanted}`")]
    OtherRobot {
        file: String,
        recorded: String,
        scenario: String,
        wanted: String,
    },
    #[error("{file}: no state of cycle 0: the recording began late; a replay starts at cycle 0")]
    NoStart { file: String },
    #[error("{file}: gap in the recording: {stream} of cycle {cycle} missing; replayed cycles 0..{cycle} (exclusive)")]
    Gap {
        file: String,
        stream: &'static str,
        cycle: u64,
    },
    #[error("scenario: {0}")]
    Scenario(shared::HiloError),
    #[error("replay: {0}")]
    Runtime(String),
}

impl ReplayError {
    /// 2 for bad input (the recording, the scenario), 1 for a failure while running.
    pub fn exit_code(&self) -> i32 {
        match self {
            ReplayError::Runtime(_) => 1,
            _ => 2,
        }
    }
}

/// One cycle to feed: the recorded state and the torque that answered it.
#[derive(Clone, Debug)]
pub struct Cycle {
    pub state: StateRec,
    pub torque: TorqueRec,
}

/// A recording ready to replay.
pub struct Input {
    pub file: String,
    pub run: BTreeMap<String, String>,
    pub cycles: Vec<Cycle>,
    /// Recorded telemetry by cycle.
    pub telemetry: BTreeMap<u64, TelemetryRec>,
    /// Why the cycles end before the plant's final state (a gap), if they do.
    pub gap: Option<ReplayError>,
    /// The recording holds the plant's final state.
    pub complete: bool,
}

impl Input {
    pub fn load(path: &Path) -> Result<Input, ReplayError> {
        let file = path.display().to_string();
        let rec = Recording::load(path).map_err(|e| ReplayError::Unreadable {
            file: file.clone(),
            reason: e.without_path(),
        })?;
        let bytes = std::fs::read(path).map_err(|e| ReplayError::Unreadable {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let run = monitor::meta::read_metadata(&bytes)
            .remove(RUN_METADATA)
            .ok_or_else(|| ReplayError::NoMetadata { file: file.clone() })?;
        for k in [key::SCENARIO_TOML, key::ROBOT] {
            if !run.contains_key(k) {
                return Err(ReplayError::BadMetadata {
                    file: file.clone(),
                    field: k,
                    reason: "missing".into(),
                });
            }
        }
        Ok(Self::from_recording(file, run, rec))
    }

    /// Cut a recording into its replayable cycles (no I/O: unit-tested).
    pub fn from_recording(file: String, run: BTreeMap<String, String>, rec: Recording) -> Input {
        let Some(first) = rec.states.first() else {
            return Input {
                gap: Some(ReplayError::NoStart { file: file.clone() }),
                file,
                run,
                cycles: Vec::new(),
                telemetry: BTreeMap::new(),
                complete: false,
            };
        };
        let run_id = first.run_id;
        let mut torques: BTreeMap<u64, TorqueRec> = BTreeMap::new();
        for t in rec.torques.into_iter().filter(|t| t.run_id == run_id) {
            // The first torque of a cycle is the one the plant took; later ones it refused.
            torques.entry(t.seq).or_insert(t);
        }
        let mut telemetry = BTreeMap::new();
        for t in rec.telemetry {
            telemetry.entry(t.seq).or_insert(t);
        }
        let mut cycles = Vec::new();
        let mut gap = None;
        let mut complete = false;
        let states: Vec<StateRec> = rec
            .states
            .into_iter()
            .filter(|s| s.run_id == run_id)
            .collect();
        for (k, s) in states.into_iter().enumerate() {
            let k = k as u64;
            if s.seq != k {
                gap = Some(if k == 0 {
                    ReplayError::NoStart { file: file.clone() }
                } else {
                    ReplayError::Gap {
                        file: file.clone(),
                        stream: "state",
                        cycle: k,
                    }
                });
                break;
            }
            if s.flags & flags::FINAL != 0 {
                complete = true;
                break;
            }
            match torques.remove(&k) {
                Some(torque) => cycles.push(Cycle { state: s, torque }),
                None => {
                    gap = Some(ReplayError::Gap {
                        file: file.clone(),
                        stream: "torque",
                        cycle: k,
                    });
                    break;
                }
            }
        }
        Input {
            file,
            run,
            cycles,
            telemetry,
            gap,
            complete,
        }
    }

    pub fn get(&self, k: &'static str) -> &str {
        self.run.get(k).map_or("", String::as_str)
    }

    /// The recorded command-line overrides (`--duration=2 --lockstep`).
    pub fn overrides(&self) -> Vec<String> {
        self.get(key::OVERRIDES)
            .split_whitespace()
            .map(str::to_string)
            .collect()
    }
}

/// The scenario a replay runs, and the file the controller is started with.
pub struct ReplayScenario {
    pub scenario: Scenario,
    /// A file holding it: the given `--scenario`, the recorded file if it still reads
    /// the same, or a copy of the recorded text in `dir`.
    pub path: PathBuf,
}

impl ReplayScenario {
    pub fn resolve(
        input: &Input,
        given: Option<&Path>,
        dir: &Path,
    ) -> Result<ReplayScenario, ReplayError> {
        let (text, label, base, path) = match given {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    ReplayError::Scenario(shared::HiloError::config(
                        p.display().to_string(),
                        "(file)",
                        format!("cannot read: {e}"),
                    ))
                })?;
                let base = p.parent().map(Path::to_path_buf);
                (text, p.display().to_string(), base, p.to_path_buf())
            }
            None => {
                let text = input.get(key::SCENARIO_TOML).to_string();
                let recorded = PathBuf::from(input.get(key::SCENARIO_FILE));
                let same = std::fs::read_to_string(&recorded).is_ok_and(|t| t == text);
                let path = if same {
                    recorded.clone()
                } else {
                    let p = dir.join(format!("{}.toml", sanitize(input.get(key::SCENARIO_NAME))));
                    std::fs::write(&p, &text)
                        .map_err(|e| ReplayError::Runtime(format!("{}: {e}", p.display())))?;
                    p
                };
                let base = recorded.parent().map(Path::to_path_buf);
                let label = format!(
                    "{} (recorded in {})",
                    input.get(key::SCENARIO_FILE),
                    input.file
                );
                (text, label, base, path)
            }
        };
        let mut sc = Scenario::from_toml_str(&text, &label, base.as_deref())
            .map_err(ReplayError::Scenario)?;
        sc.run.lockstep = true;
        let wanted = sc.robot_name();
        let recorded = input.get(key::ROBOT).to_string();
        if wanted != recorded {
            return Err(ReplayError::OtherRobot {
                file: input.file.clone(),
                recorded,
                scenario: label,
                wanted,
            });
        }
        Ok(ReplayScenario { scenario: sc, path })
    }
}

fn sanitize(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "scenario".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(seq: u64, fl: u32) -> StateRec {
        StateRec {
            seq,
            run_id: 7,
            t_sim: seq as f64 * 1e-3,
            t_tick_ns: 0,
            t_pub_ns: seq,
            q: vec![0.0; 4],
            qd: vec![0.0; 4],
            tau_applied: vec![0.0; 4],
            f_ext: vec![0.0; 3],
            flags: fl,
            prev_round_trip_ns: 0,
        }
    }
    fn torque(seq: u64, run_id: u64, tau0: f64) -> TorqueRec {
        TorqueRec {
            seq,
            run_id,
            t_state_pub_ns: 0,
            t_recv_ns: 0,
            t_compute_start_ns: 0,
            t_compute_end_ns: 0,
            tau: vec![tau0; 4],
            controller_id: 1,
        }
    }
    fn input(states: Vec<StateRec>, torques: Vec<TorqueRec>) -> Input {
        let rec = Recording {
            states,
            torques,
            ..Default::default()
        };
        Input::from_recording("r.mcap".into(), BTreeMap::new(), rec)
    }

    #[test]
    fn a_complete_recording_feeds_every_cycle_with_the_torque_taken() {
        let i = input(
            vec![state(0, 0), state(1, 0), state(2, flags::FINAL)],
            vec![
                torque(0, 7, 1.0),
                torque(0, 9, 5.0), // another run's: not this recording's answer
                torque(1, 7, 2.0),
                torque(1, 7, 3.0), // a refused second answer
            ],
        );
        assert!(i.complete && i.gap.is_none());
        let taus: Vec<f64> = i.cycles.iter().map(|c| c.torque.tau[0]).collect();
        assert_eq!(taus, vec![1.0, 2.0]);
    }

    #[test]
    fn a_gap_ends_the_cycles_before_it_and_is_named() {
        let i = input(
            vec![
                state(0, 0),
                state(1, 0),
                state(3, 0),
                state(4, flags::FINAL),
            ],
            vec![torque(0, 7, 1.0), torque(1, 7, 1.0), torque(3, 7, 1.0)],
        );
        assert_eq!(i.cycles.len(), 2);
        let e = i.gap.expect("a gap").to_string();
        assert!(e.contains("state of cycle 2 missing"), "{e}");
        let i = input(
            vec![state(0, 0), state(1, 0), state(2, flags::FINAL)],
            vec![torque(0, 7, 1.0)],
        );
        assert_eq!(i.cycles.len(), 1);
        assert!(i.gap.unwrap().to_string().contains("torque of cycle 1"));
    }

    #[test]
    fn a_late_start_cannot_be_replayed() {
        let i = input(vec![state(5, 0)], vec![torque(5, 7, 1.0)]);
        assert!(i.cycles.is_empty());
        assert!(matches!(i.gap, Some(ReplayError::NoStart { .. })));
    }
}
