//! What each role writes at exit (`--report PATH`) and the run summary the launcher
//! assembles from them (`hilo run --summary PATH`).

use serde::{Deserialize, Serialize};

use crate::histogram::Summary;

/// The plant's authoritative loop figures (it sees both ends of the round trip).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PlantReport {
    pub mode: String,
    pub rate_hz: f64,
    /// Integrated control periods.
    pub cycles: u64,
    /// Cycles whose torque arrived in time, valid, for the current seq.
    pub answered_cycles: u64,
    pub deadline_misses: u64,
    pub fallback_cycles: u64,
    /// Torques refused: NaN/Inf or beyond the limit.
    pub rejected_torques: u64,
    /// Torques for an older seq (arrived after their deadline) or another run.
    pub stale_torques: u64,
    /// Torques for the current seq that arrived after one was already taken.
    pub duplicate_torques: u64,
    /// Torques from another controller than the one the run shook hands with
    /// (refused while that one answers).
    #[serde(default)]
    pub unbound_torques: u64,
    /// Identical re-answers to a state the plant re-sent while waiting (benign).
    #[serde(default)]
    pub repeated_torques: u64,
    /// Control periods in which a URDF joint was put back on a position limit.
    #[serde(default)]
    pub position_limited_cycles: u64,
    /// Control periods in which a URDF joint's speed was cut to its velocity limit.
    #[serde(default)]
    pub velocity_limited_cycles: u64,
    /// Plant wake-ups ≥ 10 ms late: the VM took the vCPU away (or worse).
    pub stalls: u64,
    /// Steal time of the whole machine during the run (from /proc/stat), ns.
    pub steal_ns: u64,
    pub t_sim: f64,
    pub wall_s: f64,
    /// Wall time from the end of the handshake (cycle 0 answered) to the last cycle, s:
    /// cycles / loop_s is the loop's throughput without the wait for a controller.
    #[serde(default)]
    pub loop_s: f64,
    /// The plant's last state, one entry per joint of the run's robot (n of them).
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub final_q: Vec<f64>,
    #[serde(deserialize_with = "nan_as_null::deserialize")]
    pub final_qd: Vec<f64>,
    pub round_trip_ns: Summary,
    pub transport_out_ns: Summary,
    /// `null` when nothing measured it (count 0): a command controller that writes no
    /// report and leaves its torques' compute stamps at 0.
    #[serde(with = "absent_if_empty")]
    pub compute_ns: Summary,
    pub transport_back_ns: Summary,
    pub wake_latency_ns: Summary,
    pub period_jitter_ns: Summary,
    /// Batches the plant's monitor tap published (`hilo/<session>/monitor`).
    #[serde(default)]
    pub monitor_feed_batches: u64,
    /// Messages the hot loop dropped because the tap's ring was full (the tap thread
    /// stalled): monitors saw them as sequence gaps. The loop itself lost nothing.
    #[serde(default)]
    pub monitor_feed_dropped: u64,
    /// The plant process's CPU time (user + sys, all threads) per second of run, % of
    /// one core.
    #[serde(default)]
    pub cpu_pct: f64,
    pub interrupted: bool,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Tracking {
    /// √(mean ‖q_d − q‖²) over the window, rad. NaN (`null` in JSON) when the law has
    /// no joint reference (task-space laws): absent, not 0.
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub rms_joint_rad: f64,
    /// max |q_d,i − q_i| over the window, rad (NaN/`null` as above).
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub max_joint_rad: f64,
    /// √(mean ‖x_d − x‖²) over the window, m (NaN/`null`: no controller report).
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub rms_task_m: f64,
    /// ‖x_d − x‖ at the last cycle, m (NaN/`null` as above).
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub final_task_m: f64,
    /// Length of the window the figures cover, s.
    pub window_s: f64,
    /// √(mean ‖X − X_m‖²) over the whole run, m: how closely the tip follows the law's
    /// reference model X_m (the impedance law's claim). `null` for laws without one.
    #[serde(default)]
    pub rms_model_m: Option<f64>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Estimates {
    pub theta_true: Vec<f64>,
    pub theta_hat_final: Vec<f64>,
    /// ‖Θ̂ − Θ‖ / ‖Θ‖ at the end.
    pub rel_err_final: f64,
    /// Mean ‖dΘ̂/dt‖ over the first second of the run.
    #[serde(default)]
    pub theta_hat_dot_norm_first_s: f64,
    /// Mean ‖dΘ̂/dt‖ over the last second of the run.
    #[serde(default)]
    pub theta_hat_dot_norm_last_s: f64,
    /// Largest ‖Θ̂‖ seen during the run (boundedness of the estimate).
    #[serde(default)]
    pub theta_hat_norm_max: f64,
    /// The law's Lyapunov function V (`½sᵀMs + ½Θ̃ᵀΓ⁻¹Θ̃` [+ `½k_x eᵀe`]) at the first
    /// update of the run; `null` for laws without one.
    #[serde(default)]
    pub lyapunov_initial: Option<f64>,
    /// Largest relative rise of V over the run, `max_k (V_k − min_{j≤k} V_j) / min_{j≤k} V_j`:
    /// 0 for a V that never increases (its derivative is ≤ 0 in continuous time, so
    /// what remains is the discretisation).
    #[serde(default)]
    pub lyapunov_max_rise: Option<f64>,
    /// Largest ‖Θ̂ − Θ‖ seen during the run.
    #[serde(default)]
    pub theta_tilde_norm_max: Option<f64>,
    /// The bound V implies: `½Θ̃ᵀΓ⁻¹Θ̃ ≤ V ≤ V(0)` gives `‖Θ̃‖ ≤ √(2 Γ_max V(0))`.
    #[serde(default)]
    pub theta_tilde_bound: Option<f64>,
}

/// Manipulability `w = √det(J Jᵀ)` over a run (seed 001 eq. 5).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Manipulability {
    /// Mean w over this run's cycles (NaN/`null`: no controller report).
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub mean: f64,
    /// Manipulability experiment only: mean w with the sub-task Ψ, and with Ψ = 0.
    pub mean_with_subtask: Option<f64>,
    pub mean_without_subtask: Option<f64>,
}

/// The eq. 4 sub-task's objective `aᵀq` at the end of the run (seed 001 eq. 4 drives
/// it towards 0), with the sub-task and, in the comparison run, without it. `null`
/// when the scenario has no eq. 4 sub-task (or no comparison run).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Redundancy {
    pub subtask_objective_with: Option<f64>,
    pub subtask_objective_without: Option<f64>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ControllerReport {
    pub controller: String,
    /// States answered (each exactly once).
    pub cycles: u64,
    /// Repeated states answered again from the cache (plant re-sent while waiting).
    pub resent: u64,
    pub compute_ns: Summary,
    pub tracking: Tracking,
    pub estimates: Estimates,
    /// Mean manipulability over the run.
    #[serde(default)]
    pub manipulability_mean: f64,
    /// Cycles the law returned an error (non-finite input, singular J): no torque
    /// was sent and the plant's fallback covered them.
    #[serde(default)]
    pub update_errors: u64,
    /// CPU time per second of run, % of one core.
    #[serde(default)]
    pub cpu_pct: f64,
}

impl ControllerReport {
    /// What the summary takes when a command controller wrote no report: every figure
    /// only the controller knows is absent (NaN, `null` in JSON, "–" when printed), so
    /// an `[expect]` check on one fails as "not a number" instead of passing on 0.
    pub fn absent() -> ControllerReport {
        ControllerReport {
            controller: "command".into(),
            tracking: Tracking {
                rms_joint_rad: f64::NAN,
                max_joint_rad: f64::NAN,
                rms_task_m: f64::NAN,
                final_task_m: f64::NAN,
                window_s: f64::NAN,
                rms_model_m: None,
            },
            manipulability_mean: f64::NAN,
            cpu_pct: f64::NAN,
            ..Default::default()
        }
    }
}

/// A histogram summary that measured nothing is absent: `null`, read back as empty.
pub mod absent_if_empty {
    use crate::histogram::Summary;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(s: &Summary, ser: S) -> Result<S::Ok, S::Error> {
        (s.count > 0).then_some(s).serialize(ser)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Summary, D::Error> {
        Ok(Option::<Summary>::deserialize(d)?.unwrap_or_default())
    }
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct MonitorReport {
    pub states_received: u64,
    pub torques_received: u64,
    pub telemetry_received: u64,
    /// Samples the monitor missed (sequence gaps); the loop never waited for it.
    pub lost_samples: u64,
    /// CPU time per second of run, % of one core.
    #[serde(default)]
    pub cpu_pct: f64,
}

/// Each role's CPU time per second of run, % of one core (0: the role left no report).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CpuCost {
    pub plant_pct: f64,
    /// NaN/`null`: the controller wrote no report.
    #[serde(deserialize_with = "nan_as_null::scalar")]
    pub controller_pct: f64,
    pub monitor_pct: f64,
}

/// The run summary (`hilo run --summary PATH`): the plant's report, flattened so its
/// keys stay at the top level of the JSON, plus what only the launcher and the other
/// roles know. Where the run has a better figure than the plant alone, the launcher
/// puts it in `plant` ([`PlantReport::for_summary`]): `wall_s` is the whole run's wall
/// time, `compute_ns` the controller's own measurement, `interrupted` the launcher's.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunSummary {
    pub scenario: String,
    pub robot: String,
    pub controller: String,
    pub wait: String,
    pub session: String,
    pub duration_s: f64,
    #[serde(flatten)]
    pub plant: PlantReport,
    /// Samples the monitor missed (see `MonitorReport`).
    pub lost_samples: u64,
    pub tracking: Tracking,
    pub estimates: Estimates,
    #[serde(default)]
    pub manipulability: Manipulability,
    #[serde(default)]
    pub redundancy: Redundancy,
    /// Cycles the controller's law refused (see `ControllerReport::update_errors`).
    #[serde(default)]
    pub update_errors: u64,
    /// CPU cost of the roles (`cpu.plant_pct`, `cpu.controller_pct`, `cpu.monitor_pct`).
    #[serde(default)]
    pub cpu: CpuCost,
    /// Set when a role failed; names it and says why.
    pub failure: Option<String>,
    /// The scenario's `[expect]` checks, evaluated on this summary.
    #[serde(default)]
    pub expectations: Vec<crate::expect::Outcome>,
}

impl PlantReport {
    /// The plant's report as the summary embeds it: the run's wall time and interrupt
    /// flag replace the plant's own, and the controller's compute time (measured where
    /// the law runs) replaces the plant's estimate of it when the controller has one.
    pub fn for_summary(
        mut self,
        wall_s: f64,
        interrupted: bool,
        controller_compute_ns: Summary,
    ) -> PlantReport {
        self.wall_s = wall_s;
        self.interrupted = interrupted;
        if controller_compute_ns.count > 0 {
            self.compute_ns = controller_compute_ns;
        } else if self.compute_ns.max == 0 {
            // Torques without compute stamps (c0 = c1 = 0) measured nothing: absent.
            self.compute_ns = Summary::default();
        }
        self
    }
}

/// Write any report as pretty JSON (atomically: temp file then rename).
/// A state that diverged has NaN/±Inf in it, which JSON cannot hold: serde_json writes
/// them as `null`. Read `null` back as NaN, so the report of a run that blew up still
/// reads (and says so) instead of failing to parse and reading as an empty report.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer};

    /// A joint vector of any length (a report holds the run's n joints).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v: Vec<Option<f64>> = Deserialize::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }

    /// One number, `null` read as NaN (an absent figure, e.g. a joint error of a law
    /// without a joint reference).
    pub fn scalar<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let v: Option<f64> = Deserialize::deserialize(d)?;
        Ok(v.unwrap_or(f64::NAN))
    }
}

pub fn write_json<T: Serialize>(path: &std::path::Path, value: &T) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text + "\n")?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod nan_tests {
    use super::*;

    #[test]
    fn a_report_with_a_diverged_state_reads_back() {
        let r = PlantReport {
            cycles: 42,
            rejected_torques: 7,
            final_q: vec![f64::NAN, 1.0, f64::INFINITY, -2.0],
            final_qd: vec![f64::NAN; 4],
            ..Default::default()
        };
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains("null"), "{text}");
        let back: PlantReport = serde_json::from_str(&text).unwrap();
        assert_eq!((back.cycles, back.rejected_torques), (42, 7));
        assert!(back.final_q[0].is_nan() && back.final_q[2].is_nan());
        assert_eq!((back.final_q[1], back.final_q[3]), (1.0, -2.0));
        assert!(back.final_qd.iter().all(|x| x.is_nan()));
    }

    #[test]
    fn the_summary_keeps_the_plant_keys_at_the_top_level() {
        let plant = PlantReport {
            cycles: 1000,
            deadline_misses: 3,
            final_q: vec![0.5, f64::NAN, 0.0, 0.0],
            ..Default::default()
        };
        let s = RunSummary {
            scenario: "fl-pd".into(),
            plant,
            lost_samples: 2,
            ..Default::default()
        };
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["cycles"], 1000);
        assert_eq!(v["deadline_misses"], 3);
        assert_eq!(v["lost_samples"], 2);
        assert!(v["round_trip_ns"]["p99"].is_number(), "{v}");
        assert!(v.get("plant").is_none(), "flattened: {v}");
        let back: RunSummary = serde_json::from_value(v).unwrap();
        assert_eq!(back.plant.cycles, 1000);
        assert_eq!(back.plant.final_q[0], 0.5);
        assert!(back.plant.final_q[1].is_nan());
        assert_eq!(back.lost_samples, 2);
    }

    #[test]
    fn final_state_has_the_runs_joint_count() {
        // A 7-joint run's report keeps all seven joints.
        let q7: Vec<f64> = (0..7).map(|i| 0.1 * i as f64 - 0.2).collect();
        let r = PlantReport {
            final_q: q7.clone(),
            final_qd: vec![0.0; 7],
            ..Default::default()
        };
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["final_q"].as_array().map(Vec::len), Some(7), "{v}");
        let back: PlantReport = serde_json::from_value(v).unwrap();
        assert_eq!(back.final_q, q7);
        assert_eq!(back.final_qd.len(), 7);
    }

    #[test]
    fn a_four_joint_report_of_before_still_reads() {
        let mut v = serde_json::to_value(PlantReport::default()).unwrap();
        v["final_q"] = serde_json::json!([0.1, 0.2, null, 0.4]);
        v["final_qd"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]);
        let back: PlantReport = serde_json::from_value(v).unwrap();
        assert_eq!(back.final_q.len(), 4);
        assert_eq!((back.final_q[0], back.final_q[3]), (0.1, 0.4));
        assert!(back.final_q[2].is_nan());
    }
}
