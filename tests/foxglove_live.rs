//! `hilo monitor --foxglove`: the official Foxglove WebSocket client (the npm package
//! `@foxglove/ws-protocol`, tests/foxglove/client.js) subscribes to the live view of a
//! short paced run, decodes every message with the schema its channel advertises, and
//! prints them; this test checks what it got:
//!
//! * state, torque, telemetry, /tf and /scene all arrive, decoded;
//! * decimated: on each channel consecutive log times are ≥ 20 ms apart (≤ 50 Hz) and
//!   consecutive states skip cycles of the 1 kHz loop;
//! * the arm's transforms are the forward kinematics of the received q: every link
//!   frame's origin and the tip's orientation from the closed-form planar4 kinematics
//!   (not the chain code the server uses);
//! * the scene's links are cylinders of the robot's link lengths, and its actual path
//!   ends at the end-effector position telemetry reported.
//!
//! protobufjs decodes with the descriptor's field names in camelCase (`childFrameId`).
//!
//! Needs `node` (skipped with a note without it) and tests/foxglove/node_modules
//! (`scripts/test.sh` runs `npm ci --prefix tests/foxglove`).

mod common;
use common::*;

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hilo_model::model::{Planar4, Vec4};
use hilo_model::params::RobotParams;
use serde_json::Value;

/// A process group killed when the guard goes, whatever the test did.
struct Group(Option<Child>);

impl Group {
    fn wait(&mut self, timeout: Duration) -> std::process::Output {
        let mut c = self.0.take().expect("running");
        let t = Instant::now();
        while c.try_wait().unwrap().is_none() && t.elapsed() < timeout {
            std::thread::sleep(Duration::from_millis(20));
        }
        kill_group(c.id());
        c.wait_with_output().unwrap()
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            kill_group(c.id());
            let _ = c.wait();
        }
    }
}

fn node_present() -> bool {
    Command::new("node")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[derive(Debug)]
struct Msg {
    topic: String,
    log_time: u64,
    msg: Value,
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn vec3(v: &Value) -> [f64; 3] {
    [f(&v["x"]), f(&v["y"]), f(&v["z"])]
}

/// Rotates e_x by the quaternion (x, y, z, w).
fn x_axis(q: &Value) -> [f64; 3] {
    let (x, y, z, w) = (f(&q["x"]), f(&q["y"]), f(&q["z"]), f(&q["w"]));
    [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
    ]
}

fn near(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

#[test]
fn the_official_client_sees_decimated_channels_and_the_arm_following_fk() {
    if !node_present() {
        eprintln!("note: `node` not found: the Foxglove client test is skipped");
        return;
    }
    let client_dir = root().join("tests/foxglove");
    assert!(
        client_dir.join("node_modules/@foxglove/ws-protocol").exists(),
        "tests/foxglove/node_modules is missing: run scripts/test.sh (it runs `npm ci --prefix tests/foxglove`)"
    );
    let port = free_port();
    let sess = session("fox");
    let addr = format!("127.0.0.1:{port}");
    // The monitor (with the server) first, then the client, then the loop once the
    // client has subscribed: it sees the run from its first cycles.
    let mut monitor = Group(Some(spawn(&[
        "monitor",
        "--session",
        &sess,
        "--headless",
        "--quiet",
        "--foxglove",
        &addr,
    ])));
    let mut client = Group(Some(
        Command::new("node")
            .arg(client_dir.join("client.js"))
            .args([
                &format!("ws://{addr}"),
                "60",
                "/state,/torque,/telemetry,/tf,/scene",
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .expect("start node"),
    ));
    let stdout = client.0.as_mut().unwrap().stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let first = rx.recv_timeout(Duration::from_secs(30));
    assert_eq!(
        first.as_deref(),
        Ok(r#"{"event":"subscribed"}"#),
        "the client did not subscribe"
    );
    // The loop's two other roles by hand (`hilo run` wants a session of its own).
    let mut controller = Group(Some(role(&[
        "controller",
        "--session",
        &sess,
        "--wait",
        "event",
    ])));
    let run_out = run(
        &[
            "plant",
            "--session",
            &sess,
            "--duration",
            "3",
            "--wait",
            "event",
        ],
        Duration::from_secs(60),
    );
    assert!(run_out.status.success(), "plant: {}", describe(&run_out));
    let ctl_out = controller.wait(Duration::from_secs(20));
    assert!(
        ctl_out.status.success(),
        "controller: {}",
        describe(&ctl_out)
    );
    let mon_out = monitor.wait(Duration::from_secs(20));
    assert!(mon_out.status.success(), "monitor: {}", describe(&mon_out));
    let out = client.wait(Duration::from_secs(15));
    assert!(
        out.status.success(),
        "client: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    reader.join().unwrap();
    let msgs: Vec<Msg> = rx
        .try_iter()
        .map(|l| {
            let v: Value = serde_json::from_str(&l).unwrap();
            Msg {
                topic: v["topic"].as_str().unwrap().to_string(),
                log_time: v["log_time"].as_str().unwrap().parse().unwrap(),
                msg: v["msg"].clone(),
            }
        })
        .collect();
    let on = |t: &str| msgs.iter().filter(|m| m.topic == t).collect::<Vec<_>>();

    // Every channel arrives, at most once per 20 ms of its own clock.
    for topic in ["/state", "/torque", "/telemetry", "/tf", "/scene"] {
        let got = on(topic);
        assert!(got.len() >= 5, "{topic}: {} messages", got.len());
        if topic == "/scene" {
            continue; // bodies and paths: two kinds, each slower than the poses
        }
        for w in got.windows(2) {
            let dt = w[1].log_time.saturating_sub(w[0].log_time);
            assert!(
                dt >= 20_000_000,
                "{topic}: two messages {dt} ns apart (> 50 Hz)"
            );
        }
    }
    let states = on("/state");
    for w in states.windows(2) {
        let skip = w[1].msg["seq"].as_u64().unwrap() - w[0].msg["seq"].as_u64().unwrap();
        assert!(
            skip > 1,
            "consecutive states {skip} cycle apart: not decimated"
        );
    }

    // The transforms are FK of the received q (closed-form planar4, Table 2.4).
    let sc = shared::scenario::Scenario::default_scenario();
    let RobotParams::Planar4(params) = sc.robot.clone() else {
        panic!("fl-pd runs planar4");
    };
    let arm = Planar4::new(params.clone());
    let q_at: HashMap<u64, Vec<f64>> = states
        .iter()
        .map(|m| {
            let q = m.msg["q"].as_array().unwrap().iter().map(f).collect();
            (m.msg["t_pub_ns"].as_u64().unwrap(), q)
        })
        .collect();
    let mut matched = 0;
    for tf in on("/tf") {
        let Some(q) = q_at.get(&tf.log_time) else {
            continue;
        };
        matched += 1;
        let q = Vec4::new(q[0], q[1], q[2], q[3]);
        let joints = arm.joint_positions(&q);
        // Seed plane (x, y) is the URDF root's (x, z).
        let root = |p: &nalgebra::Vector2<f64>| [p.x, 0.0, p.y];
        let mut want: Vec<(&str, [f64; 3])> = vec![("link1", [0.0; 3])];
        want.push(("link2", root(&joints[0])));
        want.push(("link3", root(&joints[1])));
        want.push(("link4", root(&joints[2])));
        want.push(("tip", root(&joints[3])));
        let frames = tf.msg["transforms"].as_array().unwrap();
        for (name, p) in want {
            let t = frames
                .iter()
                .find(|t| t["childFrameId"] == name)
                .unwrap_or_else(|| panic!("no transform of {name}: {frames:?}"));
            assert_eq!(t["parentFrameId"], "world");
            let got = vec3(&t["translation"]);
            assert!(
                near(got, p, 1e-9),
                "{name} at {got:?}, FK says {p:?} (q = {q:?})"
            );
        }
        let tip = frames.iter().find(|t| t["childFrameId"] == "tip").unwrap();
        let a = q.sum();
        let axis = x_axis(&tip["rotation"]);
        assert!(
            near(axis, [a.cos(), 0.0, a.sin()], 1e-9),
            "tip x axis {axis:?}, Σq = {a}"
        );
    }
    assert!(
        matched >= 5,
        "{matched} transforms matched a received state"
    );

    // The scene: links as cylinders of the link lengths; the actual path ends where
    // telemetry put the end effector.
    let scenes = on("/scene");
    let entities: Vec<&Value> = scenes
        .iter()
        .flat_map(|m| m.msg["entities"].as_array().unwrap())
        .collect();
    for (k, l) in params.l.iter().enumerate() {
        let id = format!("arm/link{}", k + 1);
        let e = entities
            .iter()
            .find(|e| e["id"] == id.as_str())
            .unwrap_or_else(|| panic!("no entity {id}"));
        assert_eq!(e["frameId"], format!("link{}", k + 1));
        let len = f(&e["cylinders"][0]["size"]["z"]);
        assert!(
            (len - l).abs() < 1e-12,
            "{id}: cylinder {len} m, link {l} m"
        );
    }
    let paths = entities
        .iter()
        .rev()
        .find(|e| e["id"] == "paths")
        .expect("a paths entity");
    let actual = paths["lines"][1]["points"].as_array().unwrap();
    assert!(actual.len() >= 2, "actual path: {} points", actual.len());
    let last = vec3(actual.last().unwrap());
    let reported = on("/telemetry").iter().any(|m| {
        let x = &m.msg["x"];
        near(last, [f(&x[0]), 0.0, f(&x[1])], 1e-12)
    });
    assert!(reported, "the path's last point {last:?} is no telemetry x");
    remove_session_files(&sess);
}

#[test]
fn a_bad_foxglove_address_stops_the_run_before_it_starts() {
    let sess = session("foxbad");
    let out = run(
        &[
            "run",
            "--session",
            &sess,
            "--lockstep",
            "--duration",
            "0.1",
            "--headless",
            "--foxglove",
            "localhost:80",
        ],
        Duration::from_secs(30),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(
        err.contains("--foxglove localhost:80: not HOST:PORT"),
        "{err}"
    );
    assert!(!err.contains("plant: done"), "the loop ran: {err}");
}
