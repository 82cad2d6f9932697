//! `plant dynamics --urdf` and `plant simulate --urdf` as a user runs them.

mod common;
use common::{dynamics, nums, plant};

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
const REFERENCE: &str = include_str!("../../model/tests/data/reference_urdf.json");

#[test]
fn dynamics_on_the_panda_matches_pinocchio_and_is_consistent() {
    let doc: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    let panda = &doc["robots"][0];
    assert_eq!(panda["robot"], "panda");
    let st = &panda["states"][0];
    let line = serde_json::json!({"q": st["q"], "qd": st["qd"], "qdd": st["qdd"]}).to_string();
    let urdf = format!("{MODELS}/panda.urdf");
    let out = dynamics(
        &["--urdf", &urdf, "--tip", "panda_hand_tcp"],
        &format!("{line}\n\n"),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let n = 7;
    let (tau, m, cqd, g) = (
        nums(&v, "tau"),
        nums(&v, "M"),
        nums(&v, "cqd"),
        nums(&v, "g"),
    );
    let (j, y, theta) = (nums(&v, "J"), nums(&v, "Y"), nums(&v, "theta"));
    assert_eq!(
        (m.len(), j.len(), y.len(), theta.len()),
        (n * n, 6 * n, n * 10 * n, 10 * n)
    );
    let qdd = nums(st, "qdd");
    for i in 0..n {
        let scale = 1.0 + tau[i].abs();
        let mq: f64 = (0..n).map(|k| m[n * i + k] * qdd[k]).sum();
        assert!(
            (tau[i] - (mq + cqd[i] + g[i])).abs() < 1e-10 * scale,
            "row {i}"
        );
        let yt: f64 = (0..10 * n).map(|k| y[10 * n * i + k] * theta[k]).sum();
        assert!((tau[i] - yt).abs() < 1e-10 * scale, "row {i}: Y θ");
    }
    for (got, want) in [
        (tau, nums(st, "tau")),
        (j, nums(st, "J")),
        (nums(&v, "x_ee"), nums(st, "x_tip")),
    ] {
        for (a, b) in got.iter().zip(&want) {
            assert!(
                (a - b).abs() < 1e-10 * b.abs().max(1.0),
                "{a} vs Pinocchio {b}"
            );
        }
    }
}

#[test]
fn dynamics_rejects_a_line_of_the_wrong_length() {
    let urdf = format!("{MODELS}/ur5.urdf");
    let out = dynamics(
        &["--urdf", &urdf, "--tip", "tool0"],
        "{\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}\n",
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("line 1") && err.contains("6 joints"), "{err}");
}

#[test]
fn bad_urdf_and_missing_tip_are_one_line_errors() {
    let urdf = format!("{MODELS}/panda.urdf");
    // Several leaves and no --tip.
    let out = dynamics(&["--urdf", &urdf], "");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("panda.urdf")
            && err.contains("several leaves")
            && err.contains("panda_hand_tcp"),
        "{err}"
    );
    let out = dynamics(&["--urdf", &urdf, "--tip", "nope"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tip link `nope` does not exist"));
}

#[test]
fn simulate_ur5_free_motion_conserves_energy() {
    let dir = std::env::temp_dir().join(format!("hilo-urdf-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("ur5.csv");
    let out = plant()
        .args([
            "simulate",
            "--urdf",
            &format!("{MODELS}/ur5.urdf"),
            "--tip",
            "tool0",
        ])
        .args(["--q0=0.1,-0.5,0.4,0.2,0.3,0", "--qd0=0.5,0,-0.3,0,0.2,1"])
        .args([
            "--duration",
            "0.2",
            "--dt",
            "1e-4",
            "--every",
            "100",
            "--out",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,energy"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 21);
    assert_eq!(rows[0][1], 0.1);
    let e0 = rows[0][13];
    for r in &rows {
        assert!(
            (r[13] - e0).abs() < 1e-9 * e0.abs().max(1.0),
            "energy {} vs {e0}",
            r[13]
        );
    }
    // It moved: gravity pulls the arm.
    assert!((rows[20][2] - rows[0][2]).abs() > 1e-3);
    let _ = std::fs::remove_file(&csv);
}

#[test]
fn simulate_rejects_the_wrong_number_of_initial_values() {
    let out = plant()
        .args([
            "simulate",
            "--urdf",
            &format!("{MODELS}/ur5.urdf"),
            "--tip",
            "tool0",
        ])
        .args([
            "--q0=0,0,0,0",
            "--duration",
            "0.1",
            "--dt",
            "1e-3",
            "--out",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--q0 expects 6"), "{err}");
}
