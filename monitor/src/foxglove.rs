//! `--foxglove [ADDR]`: the live Foxglove view of what this monitor receives.
//!
//! The channels are the recording's (same topics, JSON records and schemas, see
//! [`crate::wire`]), decimated for a viewer: state, torque and telemetry at
//! [`VIEW_HZ`] on their own clocks (state `t_pub_ns`, torque `t_compute_end_ns`,
//! telemetry the monitor's receipt time), stats, plant_info and gaps all. Two derived
//! JSON channels: `/latency` (the last second's round trip and compute percentiles,
//! as the monitor measured them) and `/estimate` (‖Θ̂ − Θ‖/‖Θ‖, ‖dΘ̂/dt‖, the norms of
//! the tracking errors), and the arm in 3-D on `/tf` and `/scene` (hilo-foxglove).
//!
//! It is fed from the same drain as everything else in the monitor: a slow viewer
//! only loses frames in the server's per-client queue, never stalls the drain.

use std::net::SocketAddr;
use std::sync::Arc;

pub use hilo_foxglove::parse_addr;
use hilo_foxglove::{ArmScene, JsonTopic, LiveServer, TaskFrame};
use hilo_model::params::RobotParams;
use hilo_model::rbd::Model as RbdModel;
use hilo_wire::messages::{PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg};
use serde::Serialize;
use serde_json::json;
use shared::error::{HiloError, Result};
use shared::histogram::Summary;
use shared::scenario::Scenario;

use crate::model::{norm, relative_error};
use crate::wire::{self, GapRec, PlantInfoRec, StateRec, StatsRec, TelemetryRec, TorqueRec};

/// Messages per second of the per-cycle channels (state, torque, telemetry, estimate).
pub const VIEW_HZ: f64 = 50.0;
pub const TOPIC_LATENCY: &str = "/latency";
pub const TOPIC_ESTIMATE: &str = "/estimate";

/// One second of the loop's latency, as the monitor measured it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LatencyRec {
    /// Start and end of the interval, CLOCK_MONOTONIC ns.
    pub t_start_ns: u64,
    pub t_ns: u64,
    /// State → torque → plant, from the states' `prev_round_trip_ns`.
    pub round_trip: Summary,
    /// The torque computation, from the telemetry's `compute_ns`.
    pub compute: Summary,
}

/// What the plots of a run show, computed per telemetry sample.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EstimateRec {
    pub seq: u64,
    pub t_sim: f64,
    /// ‖Θ̂ − Θ‖/‖Θ‖ (null: no estimate or Θ unknown).
    pub theta_err_rel: Option<f64>,
    /// The true parameters Θ (plant_info's, repeated so a plot draws them as lines
    /// beside telemetry's Θ̂).
    pub theta: Vec<f64>,
    pub theta_hat_dot_norm: f64,
    /// ‖q_des − q‖, rad (null: the law has no joint reference).
    pub joint_err_norm: Option<f64>,
    /// ‖x_des − x‖, m.
    pub task_err_norm: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The JSON channels: the recording's, then the two derived ones.
pub fn topics() -> Vec<JsonTopic> {
    let per_cycle = [wire::TOPIC_STATE, wire::TOPIC_TORQUE, wire::TOPIC_TELEMETRY];
    let mut out: Vec<JsonTopic> = wire::schemas()
        .into_iter()
        .map(|(topic, schema_name, schema)| JsonTopic {
            topic,
            schema_name,
            schema,
            max_hz: if per_cycle.contains(&topic) {
                VIEW_HZ
            } else {
                0.0
            },
        })
        .collect();
    let num = |d: &str| json!({"type": ["number", "null"], "description": d});
    out.push(JsonTopic {
        topic: TOPIC_LATENCY,
        schema_name: "hilo.Latency",
        schema: wire::object(
            "hilo.Latency",
            json!({
                "t_start_ns": {"type": "integer", "description": "interval start, CLOCK_MONOTONIC ns"},
                "t_ns": {"type": "integer", "description": "interval end, CLOCK_MONOTONIC ns"},
                "round_trip": wire::summary_schema(), "compute": wire::summary_schema(),
            }),
        ),
        max_hz: 0.0,
    });
    out.push(JsonTopic {
        topic: TOPIC_ESTIMATE,
        schema_name: "hilo.Estimate",
        schema: wire::object(
            "hilo.Estimate",
            json!({
                "seq": {"type": "integer", "description": "state seq"}, "t_sim": num("s"),
                "theta_err_rel": num("‖Θ̂ − Θ‖/‖Θ‖"),
                "theta": {"type": "array", "items": {"type": ["number", "null"]}, "description": "true parameters Θ"},
                "theta_hat_dot_norm": num("‖dΘ̂/dt‖"),
                "joint_err_norm": num("‖q_des − q‖, rad"), "task_err_norm": num("‖x_des − x‖, m"),
            }),
        ),
        max_hz: VIEW_HZ,
    });
    out
}

/// The chain the scenario's robot is drawn with: its URDF, or the seed robot's URDF
/// written from its parameters (the same links as the closed forms).
pub fn arm_of(sc: &Scenario) -> Result<ArmScene> {
    if let Some(m) = &sc.urdf {
        return Ok(ArmScene::new(m.clone(), TaskFrame::Spatial));
    }
    let (tip, task) = match &sc.robot {
        RobotParams::Planar4(_) => (hilo_model::urdf::seed::PLANAR4_TIP, TaskFrame::Planar),
        RobotParams::Quanser4(_) => (hilo_model::urdf::seed::QUANSER4_TIP, TaskFrame::Spatial),
    };
    let text = hilo_model::urdf::seed::seed_urdf(&sc.robot, &sc.name);
    let model: RbdModel = hilo_model::urdf::from_str(&text, &sc.file, Some(tip))
        .map_err(|e| HiloError::Usage(format!("{}: the arm for the 3-D view: {e}", sc.file)))?;
    Ok(ArmScene::new(Arc::new(model), task))
}

pub struct FoxgloveView {
    server: LiveServer,
    theta: Vec<f64>,
    run_id: Option<u64>,
}

impl FoxgloveView {
    pub fn start(addr: SocketAddr, sc: &Scenario) -> Result<FoxgloveView> {
        let name = format!("hilo {}", sc.name);
        let server = LiveServer::start(addr, &name, topics(), Some(arm_of(sc)?))
            .map_err(|e| HiloError::Usage(e.to_string()))?;
        Ok(FoxgloveView {
            server,
            theta: Vec::new(),
            run_id: None,
        })
    }

    pub fn port(&self) -> u16 {
        self.server.port()
    }

    pub fn state(&mut self, m: &StateMsg) {
        if self.run_id.is_some_and(|r| r != m.run_id) {
            self.server.new_run();
        }
        self.run_id = Some(m.run_id);
        self.server
            .publish_with(wire::TOPIC_STATE, m.t_pub_ns, || StateRec::from(m));
        self.server.pose(m.q(), m.t_pub_ns);
    }

    pub fn torque(&mut self, m: &TorqueMsg) {
        self.server
            .publish_with(wire::TOPIC_TORQUE, m.t_compute_end_ns, || {
                TorqueRec::from(m)
            });
    }

    /// `now`: when the monitor received it (telemetry carries no clock of its own).
    pub fn telemetry(&mut self, m: &TelemetryMsg, now: u64) {
        self.server
            .publish_with(wire::TOPIC_TELEMETRY, now, || TelemetryRec::from(m));
        let theta = &self.theta;
        self.server
            .publish_with(TOPIC_ESTIMATE, now, || EstimateRec {
                seq: m.seq,
                t_sim: m.t_sim,
                theta_err_rel: relative_error(m.theta_hat(), theta),
                theta: theta.clone(),
                theta_hat_dot_norm: m.theta_hat_dot_norm,
                joint_err_norm: finite(norm(m.joint_err())),
                task_err_norm: finite(norm(&m.task_err[..(m.task_dim as usize).min(3)])),
            });
        let d = (m.task_dim as usize).min(3);
        self.server.path(&m.x[..d], &m.x_des[..d], now);
    }

    pub fn stats(&mut self, m: &StatsMsg) {
        self.server
            .publish_with(wire::TOPIC_STATS, m.t_ns, || StatsRec::from(m));
    }

    pub fn plant_info(&mut self, p: &PlantInfoMsg, now: u64) {
        self.theta = p.theta().to_vec();
        let t = if p.start_ns > 0 { p.start_ns } else { now };
        self.server
            .publish_with(wire::TOPIC_PLANT_INFO, t, || PlantInfoRec::from(p));
    }

    pub fn gap(&mut self, g: &GapRec) {
        self.server
            .publish_with(wire::TOPIC_GAP, g.t_ns, || g.clone());
    }

    pub fn latency(&mut self, rec: LatencyRec) {
        self.server.publish_with(TOPIC_LATENCY, rec.t_ns, || rec);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// Every plot of the committed layout reads a field this view publishes: a renamed
    /// field or topic breaks the layout, and this test.
    #[test]
    fn the_layout_plots_fields_the_view_publishes() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../docs/foxglove/hilo-layout.json"
        );
        let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let topics = topics();
        let mut plotted = 0;
        for (id, cfg) in layout["configById"].as_object().unwrap() {
            for p in cfg["paths"].as_array().into_iter().flatten() {
                let v = p["value"].as_str().unwrap();
                let (topic, field) = v.split_once('.').unwrap();
                let t = topics
                    .iter()
                    .find(|t| t.topic == topic)
                    .unwrap_or_else(|| panic!("{id}: no channel {topic}"));
                let mut schema = &t.schema;
                for part in field.split('.') {
                    let name = part.split('[').next().unwrap();
                    schema = &schema["properties"][name];
                    assert!(
                        !schema.is_null(),
                        "{id}: {v}: no field {name} in {}",
                        t.schema_name
                    );
                }
                plotted += 1;
            }
        }
        assert!(plotted >= 10, "{plotted} plotted series");
        let three_d = &layout["configById"]["3D!arm"];
        assert_eq!(three_d["followTf"], "world");
        for t in [hilo_foxglove::TOPIC_SCENE, hilo_foxglove::TOPIC_TF] {
            assert_eq!(three_d["topics"][t]["visible"], true, "{t}");
        }
    }

    #[test]
    fn the_seed_arms_are_drawn_with_their_tip_where_the_closed_form_puts_it() {
        let sc = Scenario::default_scenario();
        let mut arm = arm_of(&sc).unwrap();
        let RobotParams::Planar4(p) = &sc.robot else {
            panic!("fl-pd is planar4")
        };
        let q = [0.3, -0.2, 0.5, 0.1];
        let tf = arm.transforms(&q, 0).unwrap();
        let tip = tf
            .transforms
            .iter()
            .find(|t| t.child_frame_id == hilo_model::urdf::seed::PLANAR4_TIP)
            .unwrap();
        let closed = hilo_model::model::Planar4::new(p.clone())
            .joint_positions(&hilo_model::model::Vec4::new(q[0], q[1], q[2], q[3]))[3];
        let t = tip.translation.unwrap();
        assert!(
            (t.x - closed.x).abs() < 1e-12 && t.y.abs() < 1e-12 && (t.z - closed.y).abs() < 1e-12
        );
    }
}
