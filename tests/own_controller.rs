//! A controller of one's own (examples/own-controller, built on `controller::serve`)
//! started from a scenario's `[controller] command`, in lockstep, against its [expect].

mod common;
use common::*;

use std::path::PathBuf;
use std::time::Duration;

/// The example's binary next to `hilo`, brought up to date first (a stale one from
/// before a change of the controller flags would fail for that reason). Under `cargo
/// test` it is brought up to date the way `cargo test --workspace` builds it — same
/// package selection, so the same feature unification — which makes this a no-op inside
/// the suite's own run (a `cargo build -p` here resolved the dependencies' features for
/// one package and rebuilt them: two minutes of CI). Under a release `hilo`, a release
/// build of the example.
///
/// It also takes [`ONE_AT_A_TIME`] for the caller: the three loops of this file run one
/// after another, since the paced one (1 kHz, 500 µs deadline) cannot keep its deadlines
/// on a 2-core machine beside two lockstep loops and would never leave fallback.
fn own_controller() -> (PathBuf, std::sync::MutexGuard<'static, ()>) {
    let guard = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let bin = PathBuf::from(hilo()).with_file_name("own-controller");
    let release = PathBuf::from(hilo()).parent().unwrap().ends_with("release");
    let mut cmd = std::process::Command::new(env!("CARGO"));
    if release {
        cmd.args(["build", "--quiet", "--release", "-p", "hilo-own-controller"]);
    } else {
        cmd.args(["test", "--quiet", "--workspace", "--no-run"]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "cannot build own-controller: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (bin, guard)
}

static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The committed scenario with `command` pointing at `bin` (and `extra` flags).
fn scenario_with(bin: &std::path::Path, extra: &str, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/own-controller-pd.toml")).unwrap();
    let line = r#"command = ["../target/debug/own-controller", "--kp", "800", "--kd", "100"]"#;
    assert!(text.contains(line), "scenario's command line changed");
    let text = text.replace(line, &format!("command = [\"{}\"{extra}]", bin.display()));
    let path = tmpdir(tag).join("own.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn own_controller_passes_its_expect_in_lockstep() {
    let (bin, _one_at_a_time) = own_controller();
    let sc = scenario_with(&bin, r#", "--kp", "800", "--kd", "100""#, "own");
    let s = session("own");
    let sum = sc.with_file_name("summary.json");
    let out = run_lockstep(&sc, &s, &sum);
    assert!(out.status.success(), "{}", describe(&out));
    let j = summary(&sum);
    assert_eq!(j["cycles"], 4000, "{j}");
    assert_eq!(j["expectations"].as_array().map(Vec::len), Some(3), "{j}");
    assert_eq!(j["controller"], "command", "{j}");
    let rms = j["tracking"]["rms_joint_rad"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 1e-3, "rms {rms}");
    // Compute figures come from the external controller's own report.
    assert!(j["compute_ns"]["count"].as_u64() == Some(4000), "{j}");
}

#[test]
fn own_controller_with_weak_gains_fails_expect() {
    let (bin, _one_at_a_time) = own_controller();
    // K_P = 80: a lag the [expect] bound must catch; the [expect] bound must catch it.
    let sc = scenario_with(&bin, r#", "--kp", "80", "--kd", "16""#, "ownweak");
    let s = session("ownweak");
    let out = run(
        &[
            "run",
            sc.to_str().unwrap(),
            "--session",
            &s,
            "--lockstep",
            "--headless",
            "--no-monitor",
        ],
        Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("rms_joint_rad")
            || String::from_utf8_lossy(&out.stdout).contains("rms_joint_rad"),
        "{}",
        describe(&out)
    );
}

/// A killed external controller is survived by the plant (fallback), and a restarted
/// one takes the loop over again, as for the built-in controller.
#[test]
fn killed_own_controller_is_survived_and_a_restarted_one_takes_over() {
    use hilo_wire::messages::{flags, TelemetryMsg};
    use hilo_wire::session::{self, Session};
    use std::os::unix::process::CommandExt;
    use std::process::{Command, Stdio};
    use std::time::Instant;

    let (bin, _one_at_a_time) = own_controller();
    let sc = scenario_with(&bin, "", "ownkill");
    let sc_s = sc.to_str().unwrap();
    let s = session("ownkill");
    // The plant's log to a file, not a pipe nobody reads: under load it logs every
    // fallback, and a full pipe would block it (the loop then stalls and this test
    // times out waiting for answered states).
    let log = sc.with_file_name("plant.log");
    let mut plant = Command::new(hilo())
        .args(["plant", sc_s, "--session", &s, "--duration", "120"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(std::fs::File::create(&log).unwrap()))
        .process_group(0)
        .spawn()
        .expect("start the plant");
    let start_ctl = || {
        Command::new(&bin)
            .args(["--session", &s, "--wait-for-plant", sc_s])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("start own-controller")
    };
    let sess = Session::join(&s, "test-observer").unwrap();
    let st = session::subscriber(&sess.state().unwrap(), "state", 1024).unwrap();
    let tl = session::subscriber(&sess.telemetry().unwrap(), "telemetry", 1024).unwrap();
    // Wait until `f` holds for a received sample, draining both services.
    let wait_for = |what: &str, want_state: &dyn Fn(u32) -> bool, want_tel: bool| {
        let t = Instant::now();
        loop {
            assert!(
                t.elapsed() < Duration::from_secs(30),
                "timed out waiting for {what}"
            );
            let mut hit = false;
            while let Ok(Some(x)) = st.receive() {
                hit |= !want_tel && want_state(x.flags);
            }
            let mut x = TelemetryMsg::zeroed();
            while let Ok(true) = session::receive_telemetry(&tl, &mut x) {
                hit |= want_tel;
            }
            if hit {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    for round in 0..2 {
        let mut ctl = start_ctl();
        wait_for("the controller's telemetry", &|_| false, true);
        wait_for(
            "a state the controller answered",
            &|f| f & flags::FALLBACK == 0,
            false,
        );
        std::thread::sleep(Duration::from_millis(200));
        unsafe { libc::kill(ctl.id() as i32, libc::SIGKILL) };
        let _ = ctl.wait();
        wait_for(
            "fallback after the kill",
            &|f| f & flags::FALLBACK != 0,
            false,
        );
        assert!(
            plant.try_wait().unwrap().is_none(),
            "round {round}: the plant must survive its controller"
        );
    }
    // A last controller takes over once more, then everything ends.
    let mut ctl = start_ctl();
    wait_for("the last controller's telemetry", &|_| false, true);
    wait_for(
        "answered states again",
        &|f| f & flags::FALLBACK == 0,
        false,
    );
    kill_group(ctl.id());
    kill_group(plant.id());
    let _ = ctl.wait();
    let _ = plant.wait();
    remove_session_files(&s);
}
