//! Lockstep: every state answered by exactly one torque; deterministic; tracks.

mod common;
use common::*;
use std::time::Duration;

fn lockstep_run(tag: &str, extra: &[&str]) -> serde_json::Value {
    let s = session(tag);
    let dir = tmpdir(tag);
    let sum = dir.join("summary.json");
    let sum_s = sum.display().to_string();
    let mut args = vec![
        "run",
        "--lockstep",
        "--headless",
        "--wait",
        "event",
        "--session",
        &s,
        "--summary",
        &sum_s,
    ];
    args.extend_from_slice(extra);
    let out = run(&args, Duration::from_secs(120));
    assert!(out.status.success(), "{}", describe(&out));
    assert!(
        session_shm_files(&s).is_empty(),
        "stale shm after a clean run: {:?}",
        session_shm_files(&s)
    );
    remove_session_files(&s);
    summary(&sum)
}

#[test]
fn every_state_is_answered_exactly_once_and_runs_are_bit_identical() {
    let a = lockstep_run("lock-a", &["--duration", "1.5"]);
    let b = lockstep_run("lock-b", &["--duration", "1.5"]);
    for s in [&a, &b] {
        assert_eq!(s["cycles"], 1500, "{s}");
        assert_eq!(s["answered_cycles"], 1500, "every cycle answered: {s}");
        assert_eq!(s["deadline_misses"], 0);
        assert_eq!(s["fallback_cycles"], 0);
        assert_eq!(s["duplicate_torques"], 0, "no duplicated answer: {s}");
        assert_eq!(s["stale_torques"], 0, "no answer for a wrong seq: {s}");
        assert_eq!(s["round_trip_ns"]["count"], 1500);
        assert_eq!(s["mode"], "lockstep");
    }
    // Bit-identical: compare the JSON numbers' exact text (serde_json round-trips f64).
    assert_eq!(
        a["final_q"], b["final_q"],
        "lockstep runs must be deterministic"
    );
    let q0 = a["final_q"][0].as_f64().unwrap();
    assert!(q0.is_finite() && q0 != 0.0);
}

#[test]
fn fl_pd_scenario_tracks_the_seed_trajectory() {
    let scen = root().join("scenarios/fl-pd.toml");
    let scen_s = scen.display().to_string();
    let s = lockstep_run("flpd", &[&scen_s]);
    assert_eq!(s["scenario"], "fl-pd");
    assert_eq!(s["cycles"], 10_000);
    let rms = s["tracking"]["rms_joint_rad"].as_f64().unwrap();
    let window = s["tracking"]["window_s"].as_f64().unwrap();
    eprintln!("fl-pd joint RMS error over the last {window} s: {rms:.3e} rad");
    assert!((window - 2.0).abs() < 1e-9, "window {window}");
    // Between the law's 9.0e-6 rad and PD + gravity's 7.7e-4 rad (×5.5 and ×15), as
    // the scenario's [expect].
    assert!(rms <= 5e-5, "joint RMS error {rms} rad > 5e-5");
    assert!(
        rms > 0.0,
        "an exactly zero error means nothing was measured"
    );
}
