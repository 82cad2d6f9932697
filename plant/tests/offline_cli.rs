//! The offline tools as a user runs them: `plant dynamics` and `plant simulate`.

mod common;
use common::{dynamics, nums, plant};
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// tau = M qdd + cqd + g = Y θ, from the tool's own output.
fn check_line(v: &serde_json::Value, qdd: [f64; 4], task_dim: usize, n_params: usize) {
    let (tau, m, cqd, g) = (nums(v, "tau"), nums(v, "M"), nums(v, "cqd"), nums(v, "g"));
    let (y, theta) = (nums(v, "Y"), nums(v, "theta"));
    assert_eq!(
        (m.len(), theta.len(), y.len()),
        (16, n_params, 4 * n_params)
    );
    assert_eq!(nums(v, "x_ee").len(), task_dim);
    assert_eq!(nums(v, "J").len(), task_dim * 4);
    for i in 0..4 {
        let mq: f64 = (0..4).map(|j| m[4 * i + j] * qdd[j]).sum();
        let yt: f64 = (0..n_params).map(|p| y[n_params * i + p] * theta[p]).sum();
        let scale = 1.0 + tau[i].abs();
        assert!(
            (tau[i] - (mq + cqd[i] + g[i])).abs() < 1e-12 * scale,
            "row {i}"
        );
        assert!((tau[i] - yt).abs() < 1e-12 * scale, "row {i}: Y θ");
        for j in 0..4 {
            assert_eq!(m[4 * i + j], m[4 * j + i], "M symmetric");
        }
    }
}

#[test]
fn dynamics_good_run_both_robots() {
    let input = "{\"q\":[0.1,0.2,0.3,0.4],\"qd\":[0.5,-0.5,0.25,1],\"qdd\":[1,2,3,4]}\n\n\
                 {\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}\n";
    for (robot, params, td, np) in [("planar4", "table-2.3", 2, 14), ("quanser4", "qarm", 3, 9)] {
        let out = dynamics(&["--robot", robot, "--params", params], input);
        assert!(out.status.success(), "{robot}: {}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "blank line skipped");
        let first: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
        check_line(&first, [1.0, 2.0, 3.0, 4.0], td, np);
        // At rest with q̈ = 0 the torque is the gravity torque.
        let rest: serde_json::Value = serde_json::from_str(lines[1]).unwrap();
        assert_eq!(nums(&rest, "tau"), nums(&rest, "g"));
        assert!(nums(&rest, "cqd").iter().all(|&x| x == 0.0));
    }
    // Defaults: planar4, table-2.1. Stretched along +x at q = 0: x = Σ l.
    let out = dynamics(
        &[],
        "{\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}\n",
    );
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let x = nums(&v, "x_ee");
    assert!((x[0] - (1.05 + 0.96 + 0.94 + 0.92)).abs() < 1e-12 && x[1] == 0.0);
}

#[test]
fn dynamics_malformed_lines_name_their_line_number() {
    let good = "{\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}";
    let cases = [
        (
            "{\"q\":[0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}",
            "input line 3:",
        ),
        ("{\"q\":[0,0,0,0],\"qd\":[0,0,0,0]}", "missing field `qdd`"),
        (
            "{\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0],\"x\":1}",
            "unknown field `x`",
        ),
        (
            "{\"q\":[0,0,\"a\",0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}",
            "input line 3:",
        ),
        (
            "{\"q\":[0,0,NaN,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}",
            "input line 3:",
        ),
        (
            "{\"q\":[0,0,1e999,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}",
            "input line 3:",
        ),
        ("not json", "input line 3:"),
    ];
    for (bad, want) in cases {
        let out = dynamics(&[], &format!("{good}\n\n{bad}\n{good}\n"));
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = stderr(&out);
        assert!(
            err.contains(want) && err.contains("input line 3:"),
            "{bad}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        // The good line before it was answered.
        assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
    }
}

#[test]
fn unknown_robot_and_preset_are_named() {
    let out = dynamics(&["--robot", "puma560"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("unknown robot `puma560` (expected planar4 or quanser4)"),
        "{}",
        stderr(&out)
    );
    let out = dynamics(&["--robot", "quanser4", "--params", "table-2.1"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out)
            .contains("unknown quanser4 parameter preset `table-2.1` (known: qarm, default"),
        "{}",
        stderr(&out)
    );
    let out = dynamics(&["--params", "/nonexistent/p.toml"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("/nonexistent/p.toml: field"),
        "{}",
        stderr(&out)
    );
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hilo-plant-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn read_csv(path: &std::path::Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn simulate_free_motion_writes_the_csv() {
    let out_path = tmp("free.csv");
    let out = plant()
        .args([
            "simulate",
            "--robot",
            "planar4",
            "--params",
            "table-2.2",
            "--q0=0.4,-0.3,0.3,0.4",
            "--qd0=0,0.5,0,0",
        ])
        .args(["--duration", "1", "--dt", "1e-3", "--every", "10", "--out"])
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = read_csv(&out_path);
    assert_eq!(header, "t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,energy");
    assert_eq!(rows.len(), 101, "1000 steps, every 10, t = 0 included");
    assert_eq!(rows[0][..9], [0.0, 0.4, -0.3, 0.3, 0.4, 0.0, 0.5, 0.0, 0.0]);
    assert!((rows[100][0] - 1.0).abs() < 1e-12);
    let e0 = rows[0][9];
    for r in &rows {
        assert_eq!(r.len(), 10);
        assert!(
            (r[9] - e0).abs() < 1e-7 * e0.abs().max(1.0),
            "energy conserved"
        );
    }
    assert!(rows[100][1] != 0.4, "the arm fell");
}

#[test]
fn simulate_gravity_compensation_stays_put() {
    let out_path = tmp("hold.csv");
    let out = plant()
        .args([
            "simulate",
            "--robot",
            "quanser4",
            "--q0=0.1,0.5,-0.7,0.2",
            "--duration",
            "0.5",
            "--dt",
            "1e-3",
        ])
        .args(["--torque", "gravity", "--substeps", "2", "--out"])
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let (_, rows) = read_csv(&out_path);
    assert_eq!(rows.len(), 501);
    for r in &rows {
        assert_eq!(r[1..9], [0.1, 0.5, -0.7, 0.2, 0.0, 0.0, 0.0, 0.0]);
    }
}

#[test]
fn simulate_rejects_bad_arguments() {
    let out_path = tmp("bad.csv");
    let cases: &[(&[&str], &str)] = &[
        (&["--dt", "0"], "--dt must be a finite number > 0, got 0"),
        (&["--dt", "-1e-3"], "--dt must be a finite number > 0"),
        (
            &["--dt", "NaN"],
            "--dt must be a finite number > 0, got NaN",
        ),
        (
            &["--duration", "0"],
            "--duration must be a finite number > 0",
        ),
        (
            &["--duration", "inf"],
            "--duration must be a finite number > 0, got inf",
        ),
        (&["--every", "0"], "--every must be >= 1"),
        (&["--substeps", "0"], "--substeps must be >= 1"),
        (
            &["--q0=1,2,3"],
            "--q0 expects 4 comma-separated numbers, got 3",
        ),
        (&["--qd0=1,2,x,4"], "--qd0: element 3 `x` is not a number"),
        (&["--q0=1,2,inf,4"], "--q0: element 3 `inf` is not finite"),
        (&["--robot", "scara"], "unknown robot `scara`"),
        (
            &["--params", "table-7"],
            "unknown planar4 parameter preset `table-7`",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["simulate"];
        args.extend_from_slice(extra);
        for (flag, default) in [("--duration", "1"), ("--dt", "1e-3")] {
            if !extra.contains(&flag) {
                args.extend([flag, default]);
            }
        }
        let out = plant()
            .args(&args)
            .arg("--out")
            .arg(&out_path)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains(want), "{extra:?}: got {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
}
