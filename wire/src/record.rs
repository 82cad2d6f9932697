//! One serde shape per message: what a recording holds, what CSV export flattens and
//! what the JSON schemas describe. Joint vectors carry their `n_joints` entries, Θ̂ and
//! Θ their `n_theta` entries, fixed strings become strings.
//!
//! JSON has no NaN/Inf: a non-finite float is written as `null` (serde_json's rule)
//! and read back as NaN.
//!
//! Every record is `#[serde(default)]`: a field missing from a record (a recording
//! made before that field was added) reads as its default, so adding a field never
//! makes older recordings — the committed golden ones among them — unreadable.

use serde::{Deserialize, Deserializer, Serialize};

use crate::messages::{get_str, PlantInfoMsg, StateMsg, TelemetryMsg, TorqueMsg};

/// Deserialize a float that may have been written as `null` (non-finite).
pub fn nan_or<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
/// Deserialize a float array whose non-finite entries were written as `null`.
pub fn nan_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v: Vec<Option<f64>> = Vec::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StateRec {
    pub seq: u64,
    pub run_id: u64,
    #[serde(deserialize_with = "nan_or")]
    pub t_sim: f64,
    pub t_tick_ns: u64,
    pub t_pub_ns: u64,
    #[serde(deserialize_with = "nan_vec")]
    pub q: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub qd: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub tau_applied: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub f_ext: Vec<f64>,
    pub flags: u32,
    pub prev_round_trip_ns: u64,
}

impl From<&StateMsg> for StateRec {
    fn from(s: &StateMsg) -> Self {
        StateRec {
            seq: s.seq,
            run_id: s.run_id,
            t_sim: s.t_sim,
            t_tick_ns: s.t_tick_ns,
            t_pub_ns: s.t_pub_ns,
            q: s.q().to_vec(),
            qd: s.qd().to_vec(),
            tau_applied: s.tau_applied().to_vec(),
            f_ext: s.f_ext.to_vec(),
            flags: s.flags,
            prev_round_trip_ns: s.prev_round_trip_ns,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TorqueRec {
    pub seq: u64,
    pub run_id: u64,
    pub t_state_pub_ns: u64,
    pub t_recv_ns: u64,
    pub t_compute_start_ns: u64,
    pub t_compute_end_ns: u64,
    #[serde(deserialize_with = "nan_vec")]
    pub tau: Vec<f64>,
    pub controller_id: u64,
}

impl From<&TorqueMsg> for TorqueRec {
    fn from(t: &TorqueMsg) -> Self {
        TorqueRec {
            seq: t.seq,
            run_id: t.run_id,
            t_state_pub_ns: t.t_state_pub_ns,
            t_recv_ns: t.t_recv_ns,
            t_compute_start_ns: t.t_compute_start_ns,
            t_compute_end_ns: t.t_compute_end_ns,
            tau: t.tau().to_vec(),
            controller_id: t.controller_id,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TelemetryRec {
    pub seq: u64,
    #[serde(deserialize_with = "nan_or")]
    pub t_sim: f64,
    #[serde(deserialize_with = "nan_vec")]
    pub theta_hat: Vec<f64>,
    pub task_dim: u32,
    #[serde(deserialize_with = "nan_or")]
    pub theta_hat_dot_norm: f64,
    #[serde(deserialize_with = "nan_vec")]
    pub q_des: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub joint_err: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub x: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub x_des: Vec<f64>,
    #[serde(deserialize_with = "nan_vec")]
    pub task_err: Vec<f64>,
    #[serde(deserialize_with = "nan_or")]
    pub manipulability: f64,
    pub compute_ns: u64,
    /// The law's reference-model position X_m (`null` entries: the law has none).
    /// Absent in recordings made before telemetry v3: read as empty.
    #[serde(default, deserialize_with = "nan_vec")]
    pub x_m: Vec<f64>,
    /// Parameter changes applied so far (0: none); `default`: recordings made before
    /// tunable parameters existed still load.
    #[serde(default)]
    pub param_rev: u32,
    /// The first cycle computed with change `param_rev`; null while there is none.
    #[serde(default)]
    pub param_seq: Option<u64>,
    /// The tunable parameters' values this cycle used (the law's declaration order).
    #[serde(default, deserialize_with = "nan_vec")]
    pub params: Vec<f64>,
}

impl From<&TelemetryMsg> for TelemetryRec {
    fn from(t: &TelemetryMsg) -> Self {
        TelemetryRec {
            seq: t.seq,
            t_sim: t.t_sim,
            theta_hat: t.theta_hat().to_vec(),
            task_dim: t.task_dim,
            theta_hat_dot_norm: t.theta_hat_dot_norm,
            q_des: t.q_des().to_vec(),
            joint_err: t.joint_err().to_vec(),
            x: t.x.to_vec(),
            x_des: t.x_des.to_vec(),
            task_err: t.task_err.to_vec(),
            manipulability: t.manipulability,
            compute_ns: t.compute_ns,
            x_m: t.x_m.to_vec(),
            param_rev: t.param_rev,
            param_seq: (t.param_rev > 0).then_some(t.param_seq),
            params: t.params().to_vec(),
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlantInfoRec {
    pub run_id: u64,
    pub start_ns: u64,
    pub robot: String,
    pub scenario: String,
    #[serde(deserialize_with = "nan_vec")]
    pub theta: Vec<f64>,
    pub task_dim: u32,
    pub rate_hz: f64,
    pub dt: f64,
    pub substeps: u32,
    pub lockstep: u32,
    pub planned_cycles: u64,
}

impl From<&PlantInfoMsg> for PlantInfoRec {
    fn from(p: &PlantInfoMsg) -> Self {
        PlantInfoRec {
            run_id: p.run_id,
            start_ns: p.start_ns,
            robot: get_str(&p.robot),
            scenario: get_str(&p.scenario),
            theta: p.theta().to_vec(),
            task_dim: p.task_dim,
            rate_hz: p.rate_hz,
            dt: p.dt,
            substeps: p.substeps,
            lockstep: p.lockstep,
            planned_cycles: p.planned_cycles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_vectors_have_n_entries() {
        let mut s = StateMsg::zeroed();
        s.set_joints(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7], &[0.0; 7], &[1.0; 7]);
        let r = StateRec::from(&s);
        assert_eq!(r.q, vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        assert_eq!(r.tau_applied.len(), 7);
        let mut t = TorqueMsg::zeroed();
        t.set_tau(&[1.0, f64::NAN]);
        assert_eq!(TorqueRec::from(&t).tau.len(), 2);
    }

    /// The JSON of `rec` without `field`, read back.
    fn without<T: Serialize + serde::de::DeserializeOwned>(rec: &T, field: &str) -> T {
        let mut v = serde_json::to_value(rec).unwrap();
        assert!(
            v.as_object_mut().unwrap().remove(field).is_some(),
            "{field}"
        );
        serde_json::from_value(v).unwrap_or_else(|e| panic!("without `{field}`: {e}"))
    }

    #[test]
    fn a_record_without_a_later_field_reads_with_its_default() {
        // What a recording made before a field existed looks like to this build.
        let mut t = TelemetryMsg::zeroed();
        t.seq = 7;
        t.manipulability = 0.5;
        let r = without(&TelemetryRec::from(&t), "manipulability");
        assert_eq!((r.seq, r.manipulability), (7, 0.0));
        let mut s = StateMsg::zeroed();
        s.seq = 3;
        let r = without(&StateRec::from(&s), "prev_round_trip_ns");
        assert_eq!(r.seq, 3);
        let r = without(&TorqueRec::from(&TorqueMsg::zeroed()), "controller_id");
        assert_eq!(r.controller_id, 0);
        let r = without(&PlantInfoRec::from(&PlantInfoMsg::zeroed()), "substeps");
        assert_eq!(r.substeps, 0);
    }
}
