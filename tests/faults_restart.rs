//! The plant stays safe when its controller is SIGKILLed, and a restarted controller
//! picks the loop up again, bumplessly — 20 times in a row, at random cycles.

mod common;
use common::*;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hilo_wire::messages::{flags, StateMsg, TelemetryMsg, TorqueMsg};
use hilo_wire::session::{self, Session};

#[derive(Default)]
struct Seen {
    states: Vec<StateMsg>,
    torques: Vec<TorqueMsg>,
    telemetry: Vec<(u64, f64, f64)>, // (seq, t_sim, ‖e‖)
}

/// Subscribes like a monitor and keeps everything, in a thread.
fn observer(
    sess_name: String,
    stop: Arc<AtomicBool>,
    seen: Arc<Mutex<Seen>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let sess = Session::join(&sess_name, "test-observer").unwrap();
        let st = session::subscriber(&sess.state().unwrap(), "state", 1024).unwrap();
        let tq = session::subscriber(&sess.torque().unwrap(), "torque", 1024).unwrap();
        let tl = session::subscriber(&sess.telemetry().unwrap(), "telemetry", 1024).unwrap();
        while !stop.load(Ordering::Relaxed) {
            {
                let mut s = seen.lock().unwrap_or_else(|e| e.into_inner());
                while let Ok(Some(x)) = st.receive() {
                    s.states.push(*x);
                }
                while let Ok(Some(x)) = tq.receive() {
                    s.torques.push(*x);
                }
                let mut x = TelemetryMsg::zeroed();
                while let Ok(true) = session::receive_telemetry(&tl, &mut x) {
                    let e = x.joint_err().iter().map(|e| e * e).sum::<f64>().sqrt();
                    s.telemetry.push((x.seq, x.t_sim, e));
                }
            }
            std::thread::sleep(Duration::from_micros(500));
        }
    })
}

/// A small deterministic PRNG (splitmix64) seeded from the clock: random kill cycles.
fn rng(seed: &mut u64) -> u64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn controller_sigkill_twenty_times_plant_stays_safe_and_restart_resumes() {
    const THRESHOLD: f64 = 1e-3; // fl-pd's tracking threshold, rad
    let s = session("restart");
    let dir = tmpdir("restart");
    let report = dir.join("plant.json");
    let report_s = format!("--report={}", report.display());
    let mut plant = role(&["plant", "--session", &s, "--duration", "300", &report_s]);
    let stop = Arc::new(AtomicBool::new(false));
    let seen = Arc::new(Mutex::new(Seen::default()));
    let obs = observer(s.clone(), stop.clone(), seen.clone());
    let mut seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    eprintln!("restart test seed {seed}");

    let mut recoveries = Vec::new();
    for round in 0..20 {
        let n_tel_before = seen.lock().unwrap().telemetry.len();
        let mut ctl = role(&["controller", "--session", &s]);
        // Wait for the new controller's first answer, then for the error to settle.
        wait_until(
            "the restarted controller's telemetry",
            Duration::from_secs(20),
            || seen.lock().unwrap().telemetry.len() > n_tel_before,
        );
        let t_first = seen.lock().unwrap().telemetry[n_tel_before].1;
        let limit = if round == 0 {
            Duration::from_secs(20)
        } else {
            Duration::from_secs(10)
        };
        wait_until("tracking error under threshold", limit, || {
            seen.lock().unwrap().telemetry[n_tel_before..]
                .iter()
                .any(|t| t.2 < THRESHOLD)
        });
        let t_ok = seen.lock().unwrap().telemetry[n_tel_before..]
            .iter()
            .find(|t| t.2 < THRESHOLD)
            .unwrap()
            .1;
        if round > 0 {
            recoveries.push(t_ok - t_first);
        }
        // Kill at a random cycle 50–350 ms later.
        std::thread::sleep(Duration::from_millis(50 + rng(&mut seed) % 300));
        unsafe { libc::kill(ctl.id() as i32, libc::SIGKILL) };
        let _ = ctl.wait();
        // Let the observer drain the dead controller's last torques (it polls every
        // 0.5 ms) before asking which cycle it answered last.
        std::thread::sleep(Duration::from_millis(50));
        let last_seq = seen
            .lock()
            .unwrap()
            .torques
            .iter()
            .map(|t| t.seq)
            .max()
            .unwrap();
        // The first unanswered cycle is last_seq + 1; the state after it must say fallback.
        wait_until(
            "fallback flag after the kill",
            Duration::from_secs(10),
            || {
                seen.lock()
                    .unwrap()
                    .states
                    .iter()
                    .any(|x| x.seq >= last_seq + 2)
            },
        );
        {
            let g = seen.lock().unwrap();
            let after = g
                .states
                .iter()
                // The state integrated after the first unanswered cycle (or a later one,
                // should this observer have been descheduled past it: still no controller).
                .find(|x| x.seq >= last_seq + 2)
                .expect("state after the first miss");
            assert!(
                after.flags & flags::FALLBACK != 0,
                "round {round}: plant not in fallback 2 periods after the miss"
            );
        }
        assert!(
            plant.try_wait().unwrap().is_none(),
            "the plant must keep running"
        );
    }
    stop.store(true, Ordering::Relaxed);
    obs.join().unwrap();

    // Never integrated a missing torque: every cycle not flagged fallback applied
    // exactly the controller's torque for that cycle.
    let g = seen.lock().unwrap();
    let mut by_seq = std::collections::HashMap::new();
    for t in &g.torques {
        by_seq.entry((t.run_id, t.seq)).or_insert(t.tau);
    }
    let (mut checked, mut unobserved) = (0usize, 0usize);
    for st in &g.states {
        if st.seq == 0 || st.flags & flags::FALLBACK != 0 || st.flags & flags::FINAL != 0 {
            continue;
        }
        match by_seq.get(&(st.run_id, st.seq - 1)) {
            Some(tau) => {
                assert_eq!(
                    tau,
                    &st.tau_applied,
                    "state {} applied a torque other than the one sent for seq {}",
                    st.seq,
                    st.seq - 1
                );
                checked += 1;
            }
            // The observer itself may miss a sample on a loaded machine; then this
            // cycle cannot be checked, which is counted, not hidden.
            None => unobserved += 1,
        }
    }
    eprintln!(
        "checked {checked} controller cycles against the torques sent; {unobserved} not observable"
    );
    assert!(checked > 1000, "too few cycles checked: {checked}");
    assert!(
        unobserved * 100 <= checked,
        "the observer missed too much to judge: {unobserved} of {checked}"
    );
    let worst = recoveries.iter().cloned().fold(0.0, f64::max);
    eprintln!("recovery after restart (sim time to error < {THRESHOLD} rad): worst {worst:.3} s over {} restarts", recoveries.len());
    assert!(
        worst <= 1.0,
        "a restarted controller took {worst:.3} s to get the error under {THRESHOLD}"
    );
    drop(g);

    unsafe { libc::kill(plant.id() as i32, libc::SIGTERM) };
    let out = plant.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "plant exit: {err}");
    assert!(
        err.contains("fallback"),
        "entering fallback is logged: {err}"
    );
    let r = summary(&report);
    assert!(r["fallback_cycles"].as_u64().unwrap() > 20, "{r}");
    assert!(r["deadline_misses"].as_u64().unwrap() >= 20, "{r}");
    remove_session_files(&s);
}

#[test]
fn sigkill_of_all_three_then_a_fresh_run_works_ten_times() {
    let s = session("killall");
    for round in 0..10 {
        let mut launcher = spawn(&[
            "run",
            "--lockstep",
            "--headless",
            "--duration",
            "60",
            "--session",
            &s,
        ]);
        let pgid = launcher.id();
        // Let the loop get going (the plant prints its start line within a few ms).
        std::thread::sleep(Duration::from_millis(300 + 37 * round));
        kill_group(pgid);
        let _ = launcher.wait();
        // The roles are re-parented and reaped by init: give that a moment.
        let t = Instant::now();
        while group_alive(pgid) && t.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            !group_alive(pgid),
            "round {round}: processes survived SIGKILL of the group"
        );
        let out = run(
            &[
                "run",
                "--lockstep",
                "--headless",
                "--duration",
                "0.2",
                "--session",
                &s,
            ],
            Duration::from_secs(60),
        );
        assert!(
            out.status.success(),
            "round {round}: fresh run after SIGKILL failed: {}",
            describe(&out)
        );
    }
    assert!(
        session_shm_files(&s).is_empty(),
        "{:?}",
        session_shm_files(&s)
    );
    remove_session_files(&s);
}
