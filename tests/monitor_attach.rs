//! Monitors attach and detach at any time, several at once, without disturbing the
//! loop: one is killed mid-run, another joins late; every cycle is still answered,
//! and the monitors still attached leave by themselves on the plant's final state.
//! The late one subscribes to the loop's services directly (`--feed direct`), the
//! others read the plant's monitor tap (the default).

mod common;
use common::*;
use std::time::{Duration, Instant};

#[test]
fn monitors_come_and_go_without_disturbing_the_loop() {
    let s = session("attach");
    let dir = tmpdir("attach");
    let sum = dir.join("summary.json");
    let sum_s = sum.display().to_string();
    let mut run_child = spawn(&[
        "run",
        "--lockstep",
        "--headless",
        "--wait",
        "event",
        "--duration",
        "600",
        "--session",
        &s,
        "--summary",
        &sum_s,
    ]);
    let run_pgid = run_child.id();
    std::thread::sleep(Duration::from_millis(400));
    let reports: Vec<String> = (0..3)
        .map(|i| dir.join(format!("mon{i}.json")).display().to_string())
        .collect();
    let mon = |r: &str, feed: &str| {
        spawn(&[
            "monitor",
            "--session",
            &s,
            "--headless",
            "--quiet",
            "--feed",
            feed,
            "--report",
            r,
        ])
    };
    let mut killed = mon(&reports[0], "tap");
    let mut early = mon(&reports[1], "tap");
    std::thread::sleep(Duration::from_millis(400));
    // Detach the hard way: SIGKILL, no clean-up.
    kill_group(killed.id());
    let _ = killed.wait();
    std::thread::sleep(Duration::from_millis(200));
    // The late monitor counts from when it is subscribed: wait for that (its ready
    // file) before giving it 0.7 s of the loop. A monitor runs at nice 10, and on a
    // loaded machine joining can take longer than that window (it then drained one
    // queue of states and torques after the run and no telemetry).
    let ready = dir.join("late.ready");
    let ready_arg = format!("--ready-file={}", ready.display());
    let mut late = spawn(&[
        "monitor",
        "--session",
        &s,
        "--headless",
        "--quiet",
        "--feed",
        "direct",
        "--report",
        &reports[2],
        &ready_arg,
    ]);
    let t_ready = Instant::now();
    while !ready.exists() && t_ready.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    if !ready.exists() {
        for p in [run_pgid, early.id(), late.id()] {
            kill_group(p);
        }
        panic!("the late monitor did not subscribe within 60 s");
    }
    std::thread::sleep(Duration::from_millis(700));
    // End the (long) lockstep run as Ctrl-C would: the plant still sends its final state.
    unsafe { libc::kill(run_pgid as i32, libc::SIGINT) };

    let start = Instant::now();
    let status = loop {
        if let Some(st) = run_child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed() > Duration::from_secs(120) {
            for p in [run_pgid, early.id(), late.id()] {
                kill_group(p);
            }
            panic!("run timed out");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = run_child.wait_with_output().unwrap();
    // Exit 3: the scenario's [expect] table counts the planned cycles, which an
    // interrupted run does not reach; any other failure is one.
    assert!(
        status.success() || status.code() == Some(3),
        "{}",
        describe(&out)
    );
    // The attached monitors see the final state and leave by themselves.
    for m in [&mut early, &mut late] {
        let until = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(st) = m.try_wait().unwrap() {
                assert!(st.success(), "monitor exit {st:?}");
                break;
            }
            if Instant::now() > until {
                kill_group(m.id());
                panic!("a monitor did not exit after the run");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let sm = summary(&sum);
    let cycles = sm["cycles"].as_u64().unwrap();
    assert!(cycles > 1000, "{sm}");
    assert_eq!(sm["interrupted"], true, "{sm}");
    assert_eq!(sm["answered_cycles"], cycles, "every cycle answered: {sm}");
    assert_eq!(sm["fallback_cycles"], 0, "{sm}");
    assert_eq!(sm["deadline_misses"], 0, "{sm}");
    for r in &reports[1..] {
        let rep = summary(std::path::Path::new(r));
        let got = rep["states_received"].as_u64().unwrap();
        // Monitors may lose samples when they lag (never the loop): received + lost
        // covers what they were attached for.
        let lost = rep["lost_samples"].as_u64().unwrap();
        assert!(got > 100 && got + lost <= cycles + 2, "{r}: {rep}");
        // Torques and telemetry came too, by either feed.
        assert!(
            rep["torques_received"].as_u64().unwrap() > 100,
            "{r}: {rep}"
        );
        assert!(
            rep["telemetry_received"].as_u64().unwrap() > 100,
            "{r}: {rep}"
        );
    }
    remove_session_files(&s);
    let _ = std::fs::remove_dir_all(&dir);
}
