//! Peer death: a controller notices its plant died and says so (exits, or waits with
//! `--wait-for-plant` and follows the next plant); `--resume` restarts an adaptive
//! controller from the last published estimate.

mod common;
use common::*;

use std::io::Read;
use std::process::Child;
use std::time::{Duration, Instant};

use hilo_wire::messages::TelemetryMsg;
use hilo_wire::session::{self, Session};

fn wait_exit(c: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let t = Instant::now();
    while t.elapsed() < limit {
        if let Some(s) = c.try_wait().unwrap() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

fn stderr_of(c: &mut Child) -> String {
    let mut s = String::new();
    if let Some(mut e) = c.stderr.take() {
        let _ = e.read_to_string(&mut s);
    }
    s
}

fn kill(c: &mut Child, sig: i32) {
    unsafe { libc::kill(c.id() as i32, sig) };
}

#[test]
fn a_controller_reports_its_plant_dead_and_exits() {
    let s = session("plantdeath");
    let mut plant = role(&["plant", "--session", &s, "--duration", "60"]);
    let mut ctl = role(&["controller", "--session", &s]);
    let mut mon = role(&["monitor", "--session", &s, "--headless", "--quiet"]);
    std::thread::sleep(Duration::from_millis(800));
    assert!(ctl.try_wait().unwrap().is_none(), "controller running");
    kill(&mut plant, libc::SIGKILL);
    let _ = plant.wait();
    let st = wait_exit(&mut ctl, Duration::from_secs(15));
    if st.is_none() {
        kill(&mut ctl, libc::SIGKILL);
    }
    let err = stderr_of(&mut ctl);
    let st = st.expect("the controller noticed nothing and kept waiting");
    assert!(
        !st.success(),
        "a dead plant ends the controller with an error: {err}"
    );
    assert!(err.contains("the plant is gone"), "{err}");
    // The monitor says so too.
    let st = wait_exit(&mut mon, Duration::from_secs(15));
    if st.is_none() {
        kill(&mut mon, libc::SIGKILL);
    }
    let err = stderr_of(&mut mon);
    assert!(
        st.is_some_and(|s| !s.success()),
        "monitor must notice: {err}"
    );
    assert!(err.contains("monitor: the plant is gone"), "{err}");
    remove_session_files(&s);
}

#[test]
fn with_wait_for_plant_the_controller_follows_the_next_plant() {
    let s = session("waitplant");
    let dir = tmpdir("waitplant");
    let mut plant = role(&["plant", "--session", &s, "--duration", "60"]);
    let mut ctl = role(&["controller", "--session", &s, "--wait-for-plant"]);
    std::thread::sleep(Duration::from_millis(800));
    kill(&mut plant, libc::SIGKILL);
    let _ = plant.wait();
    // Give the controller time to notice (2 s of silence), then start a new plant.
    std::thread::sleep(Duration::from_millis(3000));
    assert!(
        ctl.try_wait().unwrap().is_none(),
        "the controller must keep waiting"
    );
    let report = dir.join("plant2.json");
    let r = format!("--report={}", report.display());
    let mut plant2 = role(&[
        "plant",
        "--session",
        &s,
        "--duration",
        "1",
        "--lockstep",
        &r,
    ]);
    let st = wait_exit(&mut plant2, Duration::from_secs(30));
    if st.is_none() {
        kill(&mut plant2, libc::SIGKILL);
    }
    assert!(st.expect("second plant finished").success());
    let v = summary(&report);
    assert_eq!(
        v["answered_cycles"], 1000,
        "the waiting controller answered the new plant: {v}"
    );
    // The new plant's final state ends the controller.
    let st = wait_exit(&mut ctl, Duration::from_secs(10));
    if st.is_none() {
        kill(&mut ctl, libc::SIGKILL);
    }
    let err = stderr_of(&mut ctl);
    assert!(st.is_some_and(|s| s.success()), "{err}");
    assert!(err.contains("waiting for a new one"), "{err}");
    remove_session_files(&s);
}

/// The first and last Θ̂ a controller published (seen through the latched telemetry).
fn theta_hats(s: &str, until: Duration) -> (Vec<f64>, Vec<f64>) {
    let sess = Session::join(s, "test-observer").unwrap();
    let sub = session::subscriber(&sess.telemetry().unwrap(), "telemetry", 1024).unwrap();
    let (mut first, mut last) = (Vec::new(), Vec::new());
    let t = Instant::now();
    while t.elapsed() < until {
        let mut x = TelemetryMsg::zeroed();
        while let Ok(true) = session::receive_telemetry(&sub, &mut x) {
            let th = x.theta_hat().to_vec();
            if first.is_empty() {
                first = th.clone();
            }
            last = th;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    (first, last)
}

#[test]
fn resume_starts_the_estimates_from_the_last_published_one() {
    let s = session("resume");
    let scen = root()
        .join("scenarios/adaptive-joint.toml")
        .display()
        .to_string();
    let mut plant = role(&["plant", &scen, "--session", &s, "--duration", "120"]);
    let mut ctl = role(&["controller", &scen, "--session", &s]);
    // Let it adapt for a while, then kill it: its last Θ̂ stays latched in the session.
    // The observer keeps reading until after the kill, so its last sample is the
    // controller's last (it kept adapting until the signal).
    let watch = std::thread::spawn({
        let s = s.clone();
        move || theta_hats(&s, Duration::from_millis(2800))
    });
    std::thread::sleep(Duration::from_millis(2500));
    kill(&mut ctl, libc::SIGKILL);
    let _ = ctl.wait();
    let (_, before) = watch.join().unwrap();
    assert_eq!(before.len(), 14, "adaptive-joint publishes Θ̂");
    let mut ctl2 = role(&["controller", &scen, "--session", &s, "--resume"]);
    let observer = std::thread::spawn({
        let s = s.clone();
        move || theta_hats(&s, Duration::from_millis(1500))
    });
    let (first, _) = observer.join().unwrap();
    kill(&mut ctl2, libc::SIGTERM);
    let _ = wait_exit(&mut ctl2, Duration::from_secs(10));
    let err = stderr_of(&mut ctl2);
    kill(&mut plant, libc::SIGTERM);
    let _ = wait_exit(&mut plant, Duration::from_secs(10));
    assert!(
        err.contains("resuming from the last published estimate (14 parameters)"),
        "{err}"
    );
    // `first` is the latched sample or the resumed controller's first: both are the
    // old estimate (plus at most one update of the new controller).
    let rel = before
        .iter()
        .zip(&first)
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-9))
        .fold(0.0, f64::max);
    assert!(rel < 1e-2, "resumed Θ̂ differs from the last published by {rel:.2e}\nbefore {before:?}\nafter  {first:?}");
    remove_session_files(&s);
}
