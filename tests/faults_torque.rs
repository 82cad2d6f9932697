//! A misbehaving controller: NaN, ±Inf and 1e9 torques never reach the integrator —
//! each is rejected and counted. And a binary speaking another message layout is
//! refused with an error naming the service and the type.

mod common;
use common::*;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hilo_wire::messages::{flags, TorqueMsg};
use hilo_wire::session::{self, Session};
use iceoryx2::prelude::*;

#[test]
fn nan_inf_and_huge_torques_are_rejected_and_counted() {
    let s = session("badtau");
    let dir = tmpdir("badtau");
    let report = dir.join("plant.json");
    let mut plant = Command::new(hilo())
        .args(["plant", "--lockstep", "--duration", "0.4", "--session", &s])
        .arg(format!("--report={}", report.display()))
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

    // This test is the controller: answer every state, a bad torque every third cycle.
    let sess = Session::join(&s, "test-controller").unwrap();
    let st = session::subscriber(&sess.state().unwrap(), "state", 16).unwrap();
    let tq = session::publisher(&sess.torque().unwrap(), "torque").unwrap();
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e9, -1e9];
    let (mut sent_bad, mut answered) = (0u64, std::collections::HashSet::new());
    let mut last_good_seen = true;
    let t0 = Instant::now();
    loop {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "plant did not finish"
        );
        let Some(x) = st.receive().unwrap() else {
            if plant.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_micros(50));
            continue;
        };
        if x.flags & flags::FINAL != 0 {
            break;
        }
        // A state after a bad torque must be flagged fallback and must not carry it.
        if !last_good_seen {
            assert!(
                x.flags & flags::FALLBACK != 0,
                "seq {}: bad torque not replaced",
                x.seq
            );
            assert!(
                x.tau_applied.iter().all(|t| t.is_finite() && t.abs() < 1e6),
                "integrated {:?}",
                x.tau_applied
            );
        }
        if !answered.insert(x.seq) {
            continue; // a re-sent state: already answered
        }
        let mut tau = [0.0; 4];
        let is_bad = x.seq % 3 == 1;
        if is_bad {
            tau[(x.seq as usize / 3) % 4] = bad[(x.seq as usize / 3) % bad.len()];
            sent_bad += 1;
        }
        last_good_seen = !is_bad;
        let now = shared::clock::now_ns();
        let mut msg = TorqueMsg::answering(&x, 1);
        (msg.t_recv_ns, msg.t_compute_start_ns, msg.t_compute_end_ns) = (now, now, now);
        msg.set_tau(&tau);
        session::send(&tq, msg).unwrap();
    }
    let out = plant.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = summary(&report);
    assert!(sent_bad >= 100, "sent {sent_bad}");
    assert_eq!(
        r["rejected_torques"].as_u64().unwrap(),
        sent_bad,
        "every bad torque rejected: {r}"
    );
    assert_eq!(
        r["fallback_cycles"].as_u64().unwrap(),
        sent_bad,
        "every rejection replaced: {r}"
    );
    assert_eq!(
        r["answered_cycles"].as_u64().unwrap() + sent_bad,
        r["cycles"].as_u64().unwrap()
    );
    drop(sess);
    remove_session_files(&s);
}

/// Same type name, other layout: what an older or newer hilo would publish.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::State/v0")]
#[repr(C)]
struct OldState {
    seq: u64,
    q: [f64; 4],
}

#[test]
fn a_message_layout_mismatch_is_a_clear_error_naming_service_and_type() {
    let s = session("mismatch");
    let cfg = hilo_wire::session::session_config(&s).unwrap();
    let node = NodeBuilder::new()
        .config(&cfg)
        .create::<ipc::Service>()
        .unwrap();
    let name = format!("hilo/{s}/state");
    let _svc = node
        .service_builder(&name.as_str().try_into().unwrap())
        .publish_subscribe::<OldState>()
        .open_or_create()
        .unwrap();
    let out = run(
        &["plant", "--lockstep", "--duration", "0.1", "--session", &s],
        Duration::from_secs(30),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "must refuse: {err}");
    assert!(err.contains(&name), "names the service: {err}");
    assert!(err.contains("hilo::State/v"), "names the type: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    drop(_svc);
    drop(node);
    remove_session_files(&s);
}
