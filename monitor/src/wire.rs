//! The messages as JSON records: what a recording holds, one channel per service.
//!
//! The loop's messages have one serde shape, hilo-wire's `record` (joint vectors of
//! `n_joints` entries, Θ̂ and Θ of `n_theta`, fixed strings as strings); here are the
//! monitor's own records (stats with named histogram summaries, gaps). Each record type has a JSON Schema
//! (draft 2020-12) so Foxglove and PlotJuggler show typed fields.
//!
//! JSON has no NaN/Inf: a non-finite float is written as `null` (serde_json's rule)
//! and read back as NaN. Like hilo-wire's records, these are `#[serde(default)]`: a
//! field added later reads as its default from older recordings.

use hilo_wire::messages::{role, stat, StatsMsg};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use shared::histogram::Summary;

pub use hilo_wire::record::{PlantInfoRec, StateRec, TelemetryRec, TorqueRec};

/// The stats' histogram summaries by name (the `stat::*` indices).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StatsHists {
    pub round_trip: Summary,
    pub transport_out: Summary,
    pub transport_back: Summary,
    pub wake_latency: Summary,
    pub period_jitter: Summary,
    pub compute: Summary,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StatsRec {
    /// `plant` or `controller`.
    pub role: String,
    pub t_ns: u64,
    pub cycles: u64,
    pub deadline_misses: u64,
    pub fallback_cycles: u64,
    pub rejected_torques: u64,
    pub hist: StatsHists,
}

impl From<&StatsMsg> for StatsRec {
    fn from(s: &StatsMsg) -> Self {
        let h = |i: usize| Summary::from(s.hist[i]);
        StatsRec {
            role: match s.role {
                role::PLANT => "plant".into(),
                role::CONTROLLER => "controller".into(),
                r => format!("role{r}"),
            },
            t_ns: s.t_ns,
            cycles: s.cycles,
            deadline_misses: s.deadline_misses,
            fallback_cycles: s.fallback_cycles,
            rejected_torques: s.rejected_torques,
            hist: StatsHists {
                round_trip: h(stat::ROUND_TRIP),
                transport_out: h(stat::TRANSPORT_OUT),
                transport_back: h(stat::TRANSPORT_BACK),
                wake_latency: h(stat::WAKE_LATENCY),
                period_jitter: h(stat::PERIOD_JITTER),
                compute: h(stat::COMPUTE),
            },
        }
    }
}

/// A hole in a recorded stream: the monitor lagged (its queue overflowed) or attached
/// late; the samples `after_seq+1 ..= next_seq-1` of `stream` are not in the file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GapRec {
    /// `state`, `torque` or `telemetry`.
    pub stream: String,
    pub run_id: u64,
    pub after_seq: u64,
    pub next_seq: u64,
    pub missing: u64,
    /// Samples drained from that queue in the poll that saw the gap (= the queue
    /// depth when it overflowed).
    pub drained: u64,
    /// Monitor's clock when it saw the gap, ns.
    pub t_ns: u64,
}

fn num_array(desc: &str) -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}, "description": desc})
}
fn int(desc: &str) -> Value {
    json!({"type": "integer", "description": desc})
}
fn num(desc: &str) -> Value {
    json!({"type": ["number", "null"], "description": desc})
}
/// A record's JSON Schema: an object with these properties.
pub fn object(title: &str, props: Value) -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": props,
    })
}
/// The schema of a histogram [`Summary`].
pub fn summary_schema() -> Value {
    let mut props = serde_json::Map::new();
    for k in ["p50", "p90", "p99", "p999", "p9999", "max", "count"] {
        props.insert(k.into(), int("ns (count: samples)"));
    }
    json!({"type": "object", "properties": props})
}

/// (topic, schema name, JSON Schema) of every channel a recording has.
pub fn schemas() -> Vec<(&'static str, &'static str, Value)> {
    vec![
        (
            TOPIC_STATE,
            "hilo.State",
            object(
                "hilo.State",
                json!({
                    "seq": int("tick k"), "run_id": int("plant run"), "t_sim": num("simulated time, s"),
                    "t_tick_ns": int("scheduled tick, CLOCK_MONOTONIC ns (0 in lockstep)"),
                    "t_pub_ns": int("publish time p_k, CLOCK_MONOTONIC ns"),
                    "q": num_array("joint angles, rad"), "qd": num_array("joint velocities, rad/s"),
                    "tau_applied": num_array("torque integrated over the previous period, N·m"),
                    "f_ext": num_array("measured end-effector force, N"),
                    "flags": int("1 fallback, 2 safe mode, 4 lockstep, 8 final"),
                    "prev_round_trip_ns": int("round trip of cycle seq-1, ns (0: none)"),
                }),
            ),
        ),
        (
            TOPIC_TORQUE,
            "hilo.Torque",
            object(
                "hilo.Torque",
                json!({
                    "seq": int("state seq answered"), "run_id": int("plant run"),
                    "t_state_pub_ns": int("p_k"), "t_recv_ns": int("r_k"),
                    "t_compute_start_ns": int("c0_k"), "t_compute_end_ns": int("c1_k"),
                    "tau": num_array("commanded torque, N·m"), "controller_id": int("controller run"),
                }),
            ),
        ),
        (
            TOPIC_TELEMETRY,
            "hilo.Telemetry",
            object(
                "hilo.Telemetry",
                json!({
                    "seq": int("state seq"), "t_sim": num("s"),
                    "theta_hat": num_array("parameter estimates"),
                    "task_dim": int("task-space dimension"),
                    "theta_hat_dot_norm": num("‖dΘ̂/dt‖"),
                    "q_des": num_array("rad"), "joint_err": num_array("q_des − q, rad"),
                    "x": num_array("end effector, m"), "x_des": num_array("desired end effector, m"),
                    "task_err": num_array("x_des − x, m"), "manipulability": num("√det(J Jᵀ)"),
                    "compute_ns": int("torque computation, ns"),
                    "x_m": num_array("reference model position X_m, m (null: the law has none)"),
                    "param_rev": int("parameter changes applied so far (0: none)"),
                    "param_seq": {"type": ["integer", "null"], "description": "first cycle computed with change param_rev (null: none)"},
                    "params": num_array("tunable parameters' values this cycle (declaration order)"),
                }),
            ),
        ),
        (
            TOPIC_STATS,
            "hilo.Stats",
            object(
                "hilo.Stats",
                json!({
                    "role": {"type": "string"}, "t_ns": int("CLOCK_MONOTONIC ns"),
                    "cycles": int(""), "deadline_misses": int(""), "fallback_cycles": int(""),
                    "rejected_torques": int(""),
                    "hist": {"type": "object", "properties": {
                        "round_trip": summary_schema(), "transport_out": summary_schema(),
                        "transport_back": summary_schema(), "wake_latency": summary_schema(),
                        "period_jitter": summary_schema(), "compute": summary_schema(),
                    }},
                }),
            ),
        ),
        (
            TOPIC_PLANT_INFO,
            "hilo.PlantInfo",
            object(
                "hilo.PlantInfo",
                json!({
                    "run_id": int(""), "start_ns": int(""), "robot": {"type": "string"},
                    "scenario": {"type": "string"}, "theta": num_array("true parameters Θ"),
                    "task_dim": int(""), "rate_hz": num(""), "dt": num("s"), "substeps": int(""),
                    "lockstep": int(""), "planned_cycles": int("0: until stopped"),
                }),
            ),
        ),
        (
            TOPIC_GAP,
            "hilo.Gap",
            object(
                "hilo.Gap",
                json!({
                    "stream": {"type": "string"}, "run_id": int(""), "after_seq": int(""),
                    "next_seq": int(""), "missing": int("samples not recorded"),
                    "drained": int("samples drained in that poll"), "t_ns": int("monitor clock"),
                }),
            ),
        ),
    ]
}

pub const TOPIC_STATE: &str = "/state";
pub const TOPIC_TORQUE: &str = "/torque";
pub const TOPIC_TELEMETRY: &str = "/telemetry";
pub const TOPIC_STATS: &str = "/stats";
pub const TOPIC_PLANT_INFO: &str = "/plant_info";
pub const TOPIC_GAP: &str = "/gap";

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_wire::messages::{PlantInfoMsg, StateMsg, TelemetryMsg, TorqueMsg};

    /// The property names of a record as serde writes it.
    fn keys<T: Serialize>(rec: &T) -> Vec<String> {
        match serde_json::to_value(rec).unwrap() {
            Value::Object(m) => m.keys().cloned().collect(),
            v => panic!("not an object: {v}"),
        }
    }

    #[test]
    fn every_schema_names_exactly_the_fields_of_its_record() {
        let gap = GapRec {
            stream: "state".into(),
            run_id: 0,
            after_seq: 0,
            next_seq: 0,
            missing: 0,
            drained: 0,
            t_ns: 0,
        };
        let records = [
            (
                TOPIC_STATE,
                keys(&StateRec::from(&StateMsg::with_joints(4))),
            ),
            (TOPIC_TORQUE, keys(&TorqueRec::from(&TorqueMsg::zeroed()))),
            (
                TOPIC_TELEMETRY,
                keys(&TelemetryRec::from(&TelemetryMsg::zeroed())),
            ),
            (TOPIC_STATS, keys(&StatsRec::from(&StatsMsg::zeroed(1)))),
            (
                TOPIC_PLANT_INFO,
                keys(&PlantInfoRec::from(&PlantInfoMsg::zeroed())),
            ),
            (TOPIC_GAP, keys(&gap)),
        ];
        let schemas = schemas();
        assert_eq!(schemas.len(), records.len());
        for (topic, mut fields) in records {
            let (_, _, schema) = schemas.iter().find(|(t, _, _)| *t == topic).unwrap();
            let mut props: Vec<String> = schema["properties"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect();
            props.sort();
            fields.sort();
            assert_eq!(props, fields, "{topic}: schema and record disagree");
        }
    }
}
