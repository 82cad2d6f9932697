//! A 7-joint URDF robot (the Panda) in the live loop: paced at 1 kHz and in lockstep,
//! nothing lost or rejected, and the recording carries all seven joints.

mod common;
use common::*;
use std::time::Duration;

/// Runs the Panda fl-pd scenario for 1 s with `extra` flags, recording; returns the
/// summary and the recorded messages' JSON by topic.
fn panda_run(tag: &str, extra: &[&str]) -> (serde_json::Value, Vec<(String, serde_json::Value)>) {
    let s = session(tag);
    let dir = tmpdir(tag);
    let (sum, rec) = (dir.join("summary.json"), dir.join("run.mcap"));
    let (sum_s, rec_s) = (sum.display().to_string(), rec.display().to_string());
    let scen = root()
        .join("scenarios/panda-fl-pd.toml")
        .display()
        .to_string();
    let mut args = vec![
        "run",
        &scen,
        "--duration",
        "1",
        "--headless",
        "--session",
        &s,
        "--summary",
        &sum_s,
        "--record",
        &rec_s,
    ];
    args.extend_from_slice(extra);
    let out = run(&args, Duration::from_secs(120));
    remove_session_files(&s);
    assert!(out.status.success(), "{}", describe(&out));
    let v = summary(&sum);
    let bytes = std::fs::read(&rec).unwrap();
    let msgs = monitor::mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (
                m.channel.topic.clone(),
                serde_json::from_slice(&m.data).unwrap(),
            )
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    (v, msgs)
}

fn check(mode: &str, v: &serde_json::Value, msgs: &[(String, serde_json::Value)]) {
    assert_eq!(v["mode"], mode, "{v}");
    assert_eq!(v["robot"], "panda", "{v}");
    assert_eq!(v["cycles"], 1000, "{v}");
    assert_eq!(v["lost_samples"], 0, "{v}");
    assert_eq!(v["rejected_torques"], 0, "{v}");
    let info: Vec<_> = msgs.iter().filter(|(t, _)| t == "/plant_info").collect();
    assert_eq!(info.len(), 1);
    // Θ ∈ R^{10n}: ten inertial parameters per body of the 7-joint chain.
    assert_eq!(
        info[0].1["theta"].as_array().map(Vec::len),
        Some(70),
        "{}",
        info[0].1
    );
    assert_eq!(info[0].1["task_dim"], 3);
    let states: Vec<_> = msgs.iter().filter(|(t, _)| t == "/state").collect();
    assert_eq!(
        states.len(),
        1001,
        "every state recorded (1000 cycles + the final one)"
    );
    for (_, s) in &states {
        assert_eq!(s["q"].as_array().map(Vec::len), Some(7), "{s}");
        assert_eq!(s["qd"].as_array().map(Vec::len), Some(7), "{s}");
    }
    // The summary's final state is the run's seven joints: the last recorded state's.
    let last = &states.last().expect("states").1;
    assert_eq!(v["final_q"].as_array().map(Vec::len), Some(7), "{v}");
    assert_eq!(v["final_qd"].as_array().map(Vec::len), Some(7), "{v}");
    assert_eq!(v["final_q"], last["q"], "final q");
    assert_eq!(v["final_qd"], last["qd"], "final qd");
    let torques = msgs.iter().filter(|(t, _)| t == "/torque").count();
    // Lockstep: one answer per cycle. Paced: a late answer (a deadline miss on this
    // loaded machine) may be missing or recorded as stale; every accepted one is there.
    let answered = v["answered_cycles"].as_u64().unwrap() as usize;
    if mode == "lockstep" {
        assert_eq!(torques, 1000);
    } else {
        assert!(
            torques >= answered && answered > 0,
            "{torques} torques, {answered} answered"
        );
    }
    for (_, t) in msgs.iter().filter(|(t, _)| t == "/torque") {
        assert_eq!(t["tau"].as_array().map(Vec::len), Some(7), "{t}");
    }
}

#[test]
fn a_seven_joint_urdf_robot_runs_paced_at_1khz_and_in_lockstep_losing_nothing() {
    let (v, msgs) = panda_run("urdf-paced", &[]);
    check("paced", &v, &msgs);
    let (v, msgs) = panda_run("urdf-lock", &["--lockstep"]);
    check("lockstep", &v, &msgs);
    // Lockstep is deterministic: the law tracks (fl-pd on the exact model keeps the
    // error far below the motion's 0.2–0.3 rad).
    let rms = v["tracking"]["rms_joint_rad"].as_f64().unwrap();
    assert!(rms < 1e-3, "joint RMS {rms}");
}
