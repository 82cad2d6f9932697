//! A killed child stops the run cleanly; the session is reusable; bad input is named.

mod common;
use common::*;
use std::time::{Duration, Instant};

fn children_of(pid: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...
        let after = &stat[stat.rfind(')').unwrap() + 2..];
        let ppid: u32 = after.split_whitespace().nth(1).unwrap().parse().unwrap();
        if ppid == pid {
            let cmd = std::fs::read_to_string(format!("/proc/{p}/cmdline")).unwrap_or_default();
            let role = cmd.split('\0').nth(1).unwrap_or("").to_string();
            out.push((p, role));
        }
    }
    out
}

#[test]
fn killing_the_controller_stops_the_others_and_leaves_nothing_behind() {
    let s = session("kill");
    let mut launcher = spawn(&[
        "run",
        "--duration",
        "60",
        "--headless",
        "--wait",
        "event",
        "--session",
        &s,
    ]);
    let pgid = launcher.id();
    // Wait until all three roles run.
    let start = Instant::now();
    let controller = loop {
        let kids = children_of(launcher.id());
        if kids.len() == 3 {
            if let Some((pid, _)) = kids.iter().find(|(_, r)| r == "controller") {
                break *pid;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "roles did not start: {kids:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    std::thread::sleep(Duration::from_millis(500)); // let the loop run
    unsafe { libc::kill(controller as i32, libc::SIGKILL) };
    let t_kill = Instant::now();
    loop {
        if launcher.try_wait().unwrap().is_some() {
            break;
        }
        if t_kill.elapsed() > Duration::from_secs(15) {
            kill_group(pgid);
            panic!("launcher did not stop after its controller died");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = launcher.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a dead child is a failed run");
    assert!(
        err.contains("controller was killed by signal 9"),
        "says which and why: {err}"
    );
    std::thread::sleep(Duration::from_millis(100));
    assert!(!group_alive(pgid), "orphan processes remain");
    assert!(
        session_shm_files(&s).is_empty(),
        "stale shared memory: {:?}",
        session_shm_files(&s)
    );

    // The next run in the same session starts cleanly.
    let out = run(
        &[
            "run",
            "--lockstep",
            "--headless",
            "--wait",
            "event",
            "--duration",
            "0.3",
            "--session",
            &s,
        ],
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", describe(&out));
    remove_session_files(&s);
}

#[test]
fn a_bad_scenario_file_gets_one_line_naming_file_and_field() {
    let dir = tmpdir("bad");
    let f = dir.join("broken.toml");
    std::fs::write(&f, "[run]\nrate_hz = -1000\n").unwrap();
    let f_s = f.display().to_string();
    let out = run(&["run", &f_s, "--headless"], Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "exactly one line: {err}");
    assert!(
        lines[0].contains(&f_s)
            && lines[0].contains("run.rate_hz")
            && lines[0].contains("must be > 0"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_command_line_values_are_refused_before_anything_starts() {
    for (args, want) in [
        (vec!["run", "--rate", "0"], "--rate 0"),
        (vec!["run", "--duration", "-1"], "--duration -1"),
        (vec!["run", "--session", "no/slash"], "invalid session name"),
    ] {
        let out = run(&args, Duration::from_secs(20));
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", describe(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// A controller that destabilises the sampled loop (K_D·T = 10) with no torque limit to
/// speak of: the state diverges to ±Inf/NaN, the controller refuses it, the plant
/// rejects the non-finite torques. The run must say so — the rejected torques counted
/// in the summary and its `[expect]` failing (exit 3) — even though the final state
/// (NaN) is not a JSON number: before, the plant's report failed to parse and the
/// summary read as zeros, which passed `rejected_torques == 0`.
#[test]
fn a_run_that_blows_up_is_reported_not_hidden() {
    let s = session("blowup");
    let dir = tmpdir("blowup");
    let sc = dir.join("unstable.toml");
    std::fs::write(
        &sc,
        r#"name = "unstable"
[robot]
name = "planar4"
[run]
rate_hz = 1000.0
duration_s = 0.5
[controller]
kind = "fl-pd"
kp = 1e7
kd = 1e4
[trajectory]
kind = "joint-cosine"
offset = [0.3, 0.4, -0.5, 0.2]
amplitude = [0.1, 0.1, 0.1, 0.1]
omega = [1.0, 1.0, 1.0, 1.0]
[fallback]
torque_limit = [1e308, 1e308, 1e308, 1e308]
[expect]
checks = ["rejected_torques == 0"]
"#,
    )
    .unwrap();
    let sum = dir.join("summary.json");
    let out = run(
        &[
            "run",
            sc.to_str().unwrap(),
            "--headless",
            "--session",
            &s,
            "--summary",
            sum.to_str().unwrap(),
        ],
        Duration::from_secs(60),
    );
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    let sm = summary(&sum);
    assert_eq!(sm["cycles"], 500, "{sm}");
    assert!(sm["failure"].is_null(), "{sm}");
    let rejected = sm["rejected_torques"].as_u64().unwrap();
    assert!(rejected > 100, "{sm}");
    assert!(sm["fallback_cycles"].as_u64().unwrap() >= rejected, "{sm}");
    // The diverged final state is written as null (NaN), not dropped.
    assert!(
        sm["final_q"]
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v.is_null() || v.as_f64().is_some_and(|x| x.abs() > 1e6)),
        "{sm}"
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("FAIL rejected_torques == 0"), "{text}");
    remove_session_files(&s);
    let _ = std::fs::remove_dir_all(&dir);
}
