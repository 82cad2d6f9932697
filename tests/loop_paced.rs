//! Paced 1 kHz: completes, writes a valid summary, counts add up; sessions isolate.

mod common;
use common::*;
use std::time::Duration;

#[test]
fn paced_one_kilohertz_for_two_seconds_writes_a_consistent_summary() {
    let s = session("paced");
    let dir = tmpdir("paced");
    let sum = dir.join("summary.json");
    let sum_s = sum.display().to_string();
    let out = run(
        &[
            "run",
            "--duration",
            "2",
            "--headless",
            "--wait",
            "event",
            "--session",
            &s,
            "--summary",
            &sum_s,
        ],
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", describe(&out));
    let v = summary(&sum);
    assert_eq!(v["mode"], "paced");
    assert_eq!(v["rate_hz"], 1000.0);
    assert_eq!(v["cycles"], 2000, "{v}");
    let answered = v["answered_cycles"].as_u64().unwrap();
    assert_eq!(
        v["round_trip_ns"]["count"].as_u64().unwrap(),
        answered,
        "{v}"
    );
    // Each cycle was either answered in time or missed (fallback): nothing vanishes.
    assert_eq!(
        answered + v["deadline_misses"].as_u64().unwrap(),
        2000,
        "{v}"
    );
    assert_eq!(v["wake_latency_ns"]["count"], 1999);
    for key in [
        "round_trip_ns",
        "transport_out_ns",
        "compute_ns",
        "transport_back_ns",
        "wake_latency_ns",
        "period_jitter_ns",
    ] {
        let h = &v[key];
        for p in ["p50", "p90", "p99", "p999", "p9999", "max", "count"] {
            assert!(h[p].is_u64(), "{key}.{p} missing: {v}");
        }
        assert!(
            h["p50"].as_u64() <= h["p99"].as_u64() && h["p99"].as_u64() <= h["max"].as_u64(),
            "{key}"
        );
    }
    for key in [
        "scenario",
        "robot",
        "controller",
        "duration_s",
        "lost_samples",
        "tracking",
        "estimates",
    ] {
        assert!(!v[key].is_null(), "{key} missing");
    }
    remove_session_files(&s);
}

#[test]
fn two_sessions_at_once_do_not_see_each_other() {
    let (sa, sb) = (session("iso-a"), session("iso-b"));
    let (sa2, sb2) = (sa.clone(), sb.clone());
    let dir = tmpdir("iso");
    let (pa, pb) = (dir.join("a.json"), dir.join("b.json"));
    let (pa_s, pb_s) = (pa.display().to_string(), pb.display().to_string());
    // Different lengths: if either loop answered the other's states, counts would break.
    let a = std::thread::spawn(move || {
        run(
            &[
                "run",
                "--lockstep",
                "--headless",
                "--wait",
                "event",
                "--duration",
                "1",
                "--session",
                &sa,
                "--summary",
                &pa_s,
            ],
            Duration::from_secs(90),
        )
    });
    let b = std::thread::spawn(move || {
        run(
            &[
                "run",
                "--lockstep",
                "--headless",
                "--wait",
                "event",
                "--duration",
                "0.6",
                "--rate",
                "500",
                "--session",
                &sb,
                "--summary",
                &pb_s,
            ],
            Duration::from_secs(90),
        )
    });
    let (oa, ob) = (a.join().unwrap(), b.join().unwrap());
    assert!(oa.status.success(), "{}", describe(&oa));
    assert!(ob.status.success(), "{}", describe(&ob));
    let (va, vb) = (summary(&pa), summary(&pb));
    assert_eq!(va["cycles"], 1000);
    assert_eq!(va["answered_cycles"], 1000);
    assert_eq!(vb["cycles"], 300);
    assert_eq!(vb["answered_cycles"], 300);
    for v in [&va, &vb] {
        assert_eq!(v["stale_torques"], 0, "a foreign torque arrived: {v}");
        assert_eq!(v["duplicate_torques"], 0, "{v}");
    }
    remove_session_files(&sa2);
    remove_session_files(&sb2);
}
