//! The bridge skeleton (examples/bridge-skeleton) plays the plant against a real
//! `hilo controller` in lockstep: 1000 cycles, every one answered; and it depends on
//! hilo-wire alone.

mod common;
use common::*;

use std::time::{Duration, Instant};

use hilo_bridge_skeleton::{run, Options};

#[test]
fn the_skeleton_runs_1000_lockstep_cycles_against_hilo_controller_with_none_lost() {
    let s = session("bridge");
    let mut ctl = role(&["controller", "--session", &s, "--wait", "spin"]);
    let pgid = ctl.id();
    let opt = Options {
        session: s.clone(),
        joints: 4,
        cycles: 1000,
        timeout: Duration::from_secs(20),
        ..Options::default()
    };
    let report = run(&opt);
    // The final state ends the controller.
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = ctl.try_wait().unwrap() {
            break Some(st);
        }
        if t0.elapsed() > Duration::from_secs(10) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    if status.is_none() {
        kill_group(pgid);
    }
    let out = ctl.wait_with_output().unwrap();
    // The skeleton (hilo-wire only) does not remove the session's management file
    // when it is the last to leave, as hilo's roles do: the test does.
    remove_session_files(&s);
    let err = String::from_utf8_lossy(&out.stderr);
    let r = report.unwrap_or_else(|e| panic!("bridge: {e}\ncontroller: {err}"));
    assert_eq!(r.cycles, 1000, "{r:?}");
    assert_eq!(
        (r.answered, r.lost, r.rejected),
        (1000, 0, 0),
        "{r:?}\n{err}"
    );
    assert_eq!((r.stale, r.duplicate), (0, 0), "{r:?}");
    let st = status.expect("the final state must end the controller");
    assert!(st.success(), "controller failed: {err}");
    assert!(err.contains("done: 1000 cycles"), "{err}");
}

/// The crates a bridge must not pull in (CLI, plotting, TUI, recording, statistics).
const FORBIDDEN: [&str; 5] = ["clap", "plotters", "ratatui", "mcap", "hdrhistogram"];
/// What hilo-wire may add to iceoryx2's own tree (which brings toml for its config).
const WIRE_OWN: [&str; 11] = [
    "hilo-bridge-skeleton",
    "hilo-wire",
    "serde",
    "serde_core",
    "serde_derive",
    "thiserror",
    "thiserror-impl",
    "libc",
    "proc-macro2",
    "quote",
    "syn",
];

/// Package names in the normal-dependency tree of `pkg`.
fn tree(pkg: &str) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["tree", "--offline", "-e", "normal", "--prefix", "none"])
        .args(["-p", pkg, "--format", "{p}"])
        .current_dir(root())
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree -p {pkg}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn the_skeleton_depends_on_hilo_wire_alone() {
    let bridge = tree("hilo-bridge-skeleton");
    let iceoryx2 = tree("iceoryx2");
    assert!(bridge.iter().any(|n| n == "hilo-wire"), "{bridge:?}");
    for bad in FORBIDDEN {
        assert!(
            !bridge.iter().any(|n| n == bad),
            "{bad} in the bridge's tree: {bridge:?}"
        );
    }
    let added: Vec<&String> = bridge
        .iter()
        .filter(|n| !iceoryx2.contains(n) && !n.starts_with("unicode-ident"))
        .collect();
    for n in &added {
        assert!(
            WIRE_OWN.contains(&n.as_str()),
            "`{n}` is in the bridge's tree and not iceoryx2's: {added:?}"
        );
    }
    assert!(!added
        .iter()
        .any(|n| ["shared", "plant", "controller", "monitor", "hilo"].contains(&n.as_str())));
}
