//! Live tuning against a running lockstep loop (`hilo param list|set`): the
//! declarations are listed, refusals change nothing, and a change of fl-pd's `kp`
//! takes effect at the cycle its acknowledgement names — the recording's telemetry
//! shows it there, and its torques equal a run without the change before that cycle
//! and differ from it on.
//!
//! To change a parameter at a cycle the test controls, it pauses the plant
//! (SIGSTOP): the lockstep loop then waits, and the controller still answers
//! `hilo param` while it waits for the next state.

mod common;
use common::*;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

const CYCLES: u64 = 2000;

fn param(args: &[&str]) -> Output {
    Command::new(hilo())
        .arg("param")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("start hilo param")
}

/// `hilo run` of the built-in fl-pd scenario, lockstep, recorded.
fn run_args<'a>(session: &'a str, rec: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "--lockstep",
        "--headless",
        "--wait",
        "event",
        "--duration",
        "2",
        "--session",
        session,
        "--record",
        rec,
    ]
}

/// The plant process `hilo run` (pid `run`) started, if it has yet.
fn plant_of(run: u32) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        // pid (comm) state ppid …: comm may hold spaces, so split after the ')'.
        let ppid: u32 = stat
            .rsplit_once(')')?
            .1
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
        let is_plant = cmd.split(|b| *b == 0).nth(1) == Some(b"plant");
        (ppid == run && is_plant).then_some(pid)
    })
}

fn signal(pid: u32, sig: i32) {
    assert_eq!(
        unsafe { libc::kill(pid as i32, sig) },
        0,
        "signal {sig} to {pid}"
    );
}

/// The row of parameter `name` in a `hilo param list` answer, split at blanks.
fn row(list: &str, name: &str) -> Vec<String> {
    let l = list
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no {name} in {list}"));
    l.split_whitespace().map(String::from).collect()
}

/// `N cycles computed` of a `hilo param list` answer.
fn cycles_of(list: &str) -> u64 {
    let head = list.lines().next().unwrap_or_default();
    let n = head
        .split(" cycles computed")
        .next()
        .and_then(|h| h.rsplit(' ').next());
    n.and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cycle count in {list:?}"))
}

/// Per seq: the torque, and the telemetry's (param_rev, param_seq, params).
type Rec = (
    BTreeMap<u64, Vec<f64>>,
    BTreeMap<u64, (u64, Option<u64>, Vec<f64>)>,
);

fn read_recording(path: &Path) -> Rec {
    let bytes = std::fs::read(path).unwrap();
    let (mut tau, mut tel) = (BTreeMap::new(), BTreeMap::new());
    let f = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for m in monitor::mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let seq = || v["seq"].as_u64().unwrap();
        match m.channel.topic.as_str() {
            "/torque" => {
                tau.insert(seq(), f(&v["tau"]));
            }
            "/telemetry" => {
                let rev = v["param_rev"].as_u64().unwrap();
                tel.insert(seq(), (rev, v["param_seq"].as_u64(), f(&v["params"])));
            }
            _ => {}
        }
    }
    (tau, tel)
}

#[test]
fn kp_changed_mid_run_takes_effect_at_the_acknowledged_cycle() {
    let dir = tmpdir("param");
    let (base_rec, tuned_rec) = (dir.join("base.mcap"), dir.join("tuned.mcap"));
    let (base_s, tuned_s) = (session("pbase"), session("ptuned"));

    let out = run(
        &run_args(&base_s, base_rec.to_str().unwrap()),
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", describe(&out));
    remove_session_files(&base_s);

    let mut child = spawn(&run_args(&tuned_s, tuned_rec.to_str().unwrap()));
    let pgid = child.id();
    let log = StderrLines::collect(&mut child);
    // Paused only once it announced its run, i.e. after it created its services: a
    // plant stopped in the middle of creating one leaves the controller facing a
    // service that "hangs in creation", and the controller gives up on it.
    log.wait_for("plant: session `", Duration::from_secs(20));
    let mut plant = None;
    wait_until("the plant", Duration::from_secs(20), || {
        plant = plant_of(child.id());
        plant.is_some()
    });
    let plant = plant.unwrap();
    signal(plant, libc::SIGSTOP);

    // The controller answers while the loop waits.
    let mut list = String::new();
    wait_until(
        "the controller's parameters",
        Duration::from_secs(30),
        || {
            let o = param(&["list", "--session", &tuned_s]);
            list = String::from_utf8_lossy(&o.stdout).into_owned();
            o.status.success()
        },
    );
    assert_eq!(
        row(&list, "kp"),
        ["kp", "1/s²", "0", "100000", "100", "100"],
        "{list}"
    );
    assert_eq!(
        row(&list, "kd"),
        ["kd", "1/s", "0", "1000", "20", "20"],
        "{list}"
    );

    // Refusals: a one-line reason, exit 2, and the values stay.
    for (pair, reason) in [
        ("ki=1", "unknown parameter `ki`"),
        ("kp=1e9", "kp = 1000000000: out of range [0, 100000] 1/s²"),
        ("kp=nan", "kp = NaN: not a finite number"),
    ] {
        let o = param(&["set", "--session", &tuned_s, pair]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{pair}: {err}");
        assert!(
            err.contains(reason) && err.lines().count() == 1,
            "{pair}: {err}"
        );
    }
    let o = param(&["list", "--session", &tuned_s]);
    list = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(row(&list, "kp")[5], "100", "refusals left kp alone: {list}");
    assert!(list.contains("0 change(s) applied"), "{list}");

    // Let the loop run a little at a time until it is well past the handshake.
    let mut at = 0;
    while at < 50 {
        signal(plant, libc::SIGCONT);
        std::thread::sleep(Duration::from_millis(1));
        signal(plant, libc::SIGSTOP);
        at = cycles_of(&String::from_utf8_lossy(
            &param(&["list", "--session", &tuned_s]).stdout,
        ));
    }
    assert!(
        at < CYCLES - 100,
        "the run got too far to change anything ({at} cycles)"
    );

    // The change is taken while the plant is stopped and used by the next cycle.
    let set = Command::new(hilo())
        .args([
            "param",
            "set",
            "--session",
            &tuned_s,
            "--timeout-ms",
            "20000",
            "kp=120",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    signal(plant, libc::SIGCONT);
    let o = set.wait_with_output().unwrap();
    let ack = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{}", describe(&o));
    let k: u64 = ack
        .split("took effect at cycle ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cycle in {ack:?}"));
    assert!(ack.contains("(change #1)"), "{ack}");
    assert!(
        k >= at && k < CYCLES,
        "ack at {k}, loop stopped after {at} cycles"
    );

    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    if group_alive(pgid) {
        kill_group(pgid);
    }
    let _ = child.wait_with_output().unwrap();
    assert!(status.success(), "{status}: {}", log.text());
    remove_session_files(&tuned_s);

    let (base_tau, _) = read_recording(&base_rec);
    let (tuned_tau, tel) = read_recording(&tuned_rec);
    assert_eq!(
        (base_tau.len(), tuned_tau.len()),
        (CYCLES as usize, CYCLES as usize)
    );
    for seq in 0..CYCLES {
        let (b, t) = (&base_tau[&seq], &tuned_tau[&seq]);
        if seq < k {
            assert_eq!(b, t, "cycle {seq} < {k}: same torque as without the change");
        } else {
            assert_ne!(b, t, "cycle {seq} ≥ {k}: the new kp acts");
        }
        let (rev, at_seq, params) = &tel[&seq];
        if seq < k {
            assert_eq!(
                (*rev, at_seq, &params[..]),
                (0, &None, &[100.0, 20.0][..]),
                "{seq}"
            );
        } else {
            assert_eq!(
                (*rev, at_seq, &params[..]),
                (1, &Some(k), &[120.0, 20.0][..]),
                "{seq}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_session_without_controller_is_an_error_not_a_hang() {
    let s = session("pnone");
    let o = param(&["list", "--session", &s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no controller serves parameters"), "{err}");
    assert!(
        session_leftovers(&s).is_empty(),
        "{:?}",
        session_leftovers(&s)
    );
}
