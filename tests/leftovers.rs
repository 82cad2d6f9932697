//! A session that ends cleanly leaves nothing on the machine: not its services' and
//! nodes' files, not even iceoryx2's per-prefix management file.

mod common;

use std::time::Duration;

#[test]
fn a_finished_run_leaves_nothing_of_its_session() {
    let session = common::session("leftovers");
    let out = common::run(
        &[
            "run",
            "--lockstep",
            "--duration",
            "0.2",
            "--headless",
            "--session",
            &session,
        ],
        Duration::from_secs(90),
    );
    let left = common::session_leftovers(&session);
    // Whatever the outcome, do not leave this test's files to the next one.
    common::remove_session_files(&session);
    assert!(out.status.success(), "{}", common::describe(&out));
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_role_that_ends_last_removes_the_session() {
    // Started by hand, without the launcher: plant and controller run 50 lockstep
    // cycles and exit on the plant's final state; whichever ends last removes the
    // session.
    let session = common::session("leftovers-role");
    let mut plant = common::role(&[
        "plant",
        "--lockstep",
        "--duration",
        "0.05",
        "--session",
        &session,
    ]);
    let mut ctl = common::role(&["controller", "--lockstep", "--session", &session]);
    let t = std::time::Instant::now();
    let mut done = (false, false);
    while t.elapsed() < Duration::from_secs(60) && !(done.0 && done.1) {
        done.0 = done.0 || plant.try_wait().unwrap().is_some();
        done.1 = done.1 || ctl.try_wait().unwrap().is_some();
        std::thread::sleep(Duration::from_millis(20));
    }
    if !(done.0 && done.1) {
        common::kill_group(plant.id());
        common::kill_group(ctl.id());
    }
    let _ = plant.wait();
    let _ = ctl.wait();
    let left = common::session_leftovers(&session);
    common::remove_session_files(&session);
    assert!(done.0 && done.1, "plant and controller did not finish");
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_comparison_run_leaves_nothing_of_either_session() {
    // The manipulability experiment runs the loop twice (`[run]
    // compare_without_subtask`): the second time in a session of its own.
    let session = common::session("leftovers-cmp");
    let second = shared::leftovers::comparison_session(&session);
    let dir = common::tmpdir("leftovers-cmp");
    let sum = dir.join("summary.json");
    let scen = common::root().join("scenarios/manipulability.toml");
    let out = common::run(
        &[
            "run",
            &scen.display().to_string(),
            "--lockstep",
            "--duration",
            "0.3",
            "--headless",
            "--session",
            &session,
            "--summary",
            &sum.display().to_string(),
        ],
        Duration::from_secs(90),
    );
    let left: Vec<String> = [&session, &second]
        .iter()
        .flat_map(|s| common::session_leftovers(s))
        .collect();
    common::remove_session_files(&session);
    common::remove_session_files(&second);
    let v = std::fs::read_to_string(&sum).ok();
    let _ = std::fs::remove_dir_all(&dir);
    // 0.3 s is too short for the scenario's expectations (exit 3 is theirs); what
    // counts here is that both runs happened and ended.
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        common::describe(&out)
    );
    let v: serde_json::Value = serde_json::from_str(&v.expect("a summary")).unwrap();
    assert!(
        v["manipulability"]["mean_without_subtask"].is_f64(),
        "no comparison run: {v}"
    );
    assert!(left.is_empty(), "left behind: {left:?}");
}
