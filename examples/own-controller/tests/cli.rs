//! The example gets hilo's standard controller command line from `controller::serve`
//! (next to its own `--kp`/`--kd`), and refuses bad input with one line and a non-zero
//! exit. Being an integration test of this package, it also makes `cargo test
//! --workspace` build `target/debug/own-controller`, which
//! `scenarios/own-controller-pd.toml` runs.

use std::process::Command;

fn own_controller() -> Command {
    Command::new(env!("CARGO_BIN_EXE_own-controller"))
}

#[test]
fn help_lists_the_standard_controller_flags_and_its_own() {
    let out = own_controller().arg("--help").output().unwrap();
    assert!(out.status.success(), "--help failed: {out:?}");
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--session",
        "--wait",
        "--cpu",
        "--fifo",
        "--resume",
        "--lockstep",
        "--kp",
        "--kd",
    ] {
        assert!(help.contains(flag), "--help lacks {flag}:\n{help}");
    }
}

#[test]
fn a_negative_gain_is_refused_in_one_line() {
    let dir = std::env::temp_dir().join(format!("own-controller-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/own-controller-pd.toml"
    );
    let out = own_controller()
        .args([
            "--session",
            "own-cli-neg",
            "--lockstep",
            "--kp=-1",
            scenario,
        ])
        .env("HILO_REPORT", dir.join("r.json"))
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a negative kp was accepted: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    assert!(
        lines[0].contains("--kp"),
        "the line does not name --kp: {err}"
    );
}
