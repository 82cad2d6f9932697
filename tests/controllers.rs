//! The seed's experiments, three processes, lockstep, headless: every controller
//! meets the thresholds over the loop (docs/design.md §7; thresholds in docs/control.md).

mod common;
use common::*;
use std::time::Duration;

/// Run a scenario (file under scenarios/, or an absolute path) and return its summary.
fn run_scenario(tag: &str, scenario: &str) -> serde_json::Value {
    let scen = if scenario.starts_with('/') {
        scenario.to_string()
    } else {
        root()
            .join("scenarios")
            .join(format!("{scenario}.toml"))
            .display()
            .to_string()
    };
    let s = session(tag);
    let dir = tmpdir(tag);
    let sum = dir.join("summary.json");
    let sum_s = sum.display().to_string();
    let args = [
        "run",
        &scen,
        "--lockstep",
        "--headless",
        "--wait",
        "event",
        "--session",
        &s,
        "--summary",
        &sum_s,
    ];
    let out = run(&args, Duration::from_secs(180));
    assert!(out.status.success(), "{}", describe(&out));
    remove_session_files(&s);
    remove_session_files(&shared::leftovers::comparison_session(&s));
    let v = summary(&sum);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        v["answered_cycles"], v["cycles"],
        "every cycle answered: {v}"
    );
    assert_eq!(v["fallback_cycles"], 0, "{v}");
    assert_eq!(v["update_errors"], 0, "{v}");
    v
}

fn f(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{path:?} missing in {v}"))
}

fn check_adaptive_task(name: &str) {
    let v = run_scenario(&name[name.len() - 5..], name);
    let rms = f(&v, &["tracking", "rms_task_m"]);
    let window = f(&v, &["tracking", "window_s"]);
    let r0 = f(&v, &["estimates", "theta_hat_dot_norm_first_s"]);
    let r1 = f(&v, &["estimates", "theta_hat_dot_norm_last_s"]);
    let th_max = f(&v, &["estimates", "theta_hat_norm_max"]);
    let th_true: f64 = v["estimates"]["theta_true"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().powi(2))
        .sum::<f64>()
        .sqrt();
    eprintln!(
        "{name}: task RMS {rms:.3e} m over the last {window} s; ‖dΘ̂/dt‖ {r0:.3e} → {r1:.3e}; max ‖Θ̂‖ {th_max:.3} (‖Θ‖ {th_true:.3})"
    );
    assert!((window - 2.0).abs() < 1e-9);
    // The scenario's own bound (between the law's ≈ 2e-4 m and Γ = 0's ≈ 2e-3 m).
    let bound = if name.ends_with("type1") {
        7e-4
    } else {
        5.5e-4
    };
    assert!(rms > 0.0 && rms <= bound, "task RMS {rms} m > {bound}");
    assert!(r1 <= 0.1 * r0, "‖dΘ̂/dt‖ last second {r1} vs first {r0}");
    assert!(
        th_max.is_finite() && th_max < 10.0 * th_true,
        "Θ̂ unbounded: {th_max}"
    );
    // A task-space law has no joint reference: its joint error is absent (null), not 0.
    assert!(
        v["tracking"]["rms_joint_rad"].is_null(),
        "{}",
        v["tracking"]
    );
    // The Lyapunov oracle: V never rises; ‖Θ̃‖ stays within what V(0) allows.
    let rise = f(&v, &["estimates", "lyapunov_max_rise"]);
    let tt = f(&v, &["estimates", "theta_tilde_norm_max"]);
    let tt_bound = f(&v, &["estimates", "theta_tilde_bound"]);
    eprintln!(
        "{name}: Lyapunov largest relative rise {rise:.3e}; ‖Θ̃‖ ≤ {tt:.3} (bound {tt_bound:.3})"
    );
    assert!(rise <= 1e-6, "V rose by {rise}");
    assert!(tt > 0.0 && tt <= tt_bound, "‖Θ̃‖ {tt} vs bound {tt_bound}");
    // The eq. 4 objective aᵀq at the end, with and without the sub-task: `with` is aᵀq
    // of the plant's final q, and the sub-task changed the null-space motion.
    let a = [1.0, -2.0, -0.9, 1.4];
    let q_end: Vec<f64> = (0..4).map(|i| v["final_q"][i].as_f64().unwrap()).collect();
    let expected: f64 = a.iter().zip(&q_end).map(|(a, q)| a * q).sum();
    let with = f(&v, &["redundancy", "subtask_objective_with"]);
    let without = f(&v, &["redundancy", "subtask_objective_without"]);
    eprintln!("{name}: aᵀq at the end {with:.4} with the sub-task, {without:.4} without");
    assert!(
        (with - expected).abs() < 1e-12,
        "{with} vs aᵀq_end {expected}"
    );
    assert!(
        (with - without).abs() > 0.01,
        "the sub-task changed nothing"
    );
}

#[test]
fn adaptive_task_type1_tracks_with_settling_estimates() {
    check_adaptive_task("adaptive-task-type1");
}

#[test]
fn adaptive_task_type2_tracks_with_settling_estimates() {
    check_adaptive_task("adaptive-task-type2");
}

#[test]
fn adaptive_joint_tracks_with_settling_estimates() {
    let v = run_scenario("adaptive-joint", "adaptive-joint");
    let rms = f(&v, &["tracking", "rms_joint_rad"]);
    let r0 = f(&v, &["estimates", "theta_hat_dot_norm_first_s"]);
    let r1 = f(&v, &["estimates", "theta_hat_dot_norm_last_s"]);
    eprintln!("adaptive-joint: joint RMS {rms:.3e} rad; ‖dΘ̂/dt‖ {r0:.3e} → {r1:.3e}");
    assert!(rms > 0.0 && rms <= 1e-3, "joint RMS {rms} rad");
    assert!(r1 <= 0.1 * r0, "‖dΘ̂/dt‖ last second {r1} vs first {r0}");
    let rise = f(&v, &["estimates", "lyapunov_max_rise"]);
    eprintln!("adaptive-joint: Lyapunov largest relative rise {rise:.3e}");
    assert!(rise <= 1e-6, "V rose by {rise}");
}

#[test]
fn manipulability_subtask_raises_mean_manipulability() {
    let v = run_scenario("manip", "manipulability");
    let with = f(&v, &["manipulability", "mean_with_subtask"]);
    let without = f(&v, &["manipulability", "mean_without_subtask"]);
    eprintln!("manipulability: mean {with:.3} with the sub-task, {without:.3} without");
    assert!(with >= 1.2 * without, "{with} vs {without}");
    assert!(f(&v, &["tracking", "rms_task_m"]) <= 1e-3);
}

#[test]
fn impedance_settles_at_x_eq_and_complies_like_the_reference_model() {
    let free = run_scenario("imp-free", "impedance");
    let d0 = f(&free, &["tracking", "final_task_m"]);
    eprintln!("impedance, f_ext = 0: final distance to X_eq {d0:.3e} m");
    assert!(d0 <= 1e-3, "distance to X_eq {d0} m");

    // The same scenario with a 10 N push along +x from t = 1 s: f/k = 0.1 m.
    let text = std::fs::read_to_string(root().join("scenarios/impedance.toml")).unwrap();
    let pushed = text.replace(
        "kind = \"none\"                  # free motion; tests/controllers.rs adds a 10 N step",
        "kind = \"step\"\nstart_s = 1.0\nforce = [10.0, 0.0]",
    );
    assert_ne!(pushed, text, "the test's edit of impedance.toml must apply");
    // The scenario's [expect] describes free motion (settle at X_eq): not this variant.
    let pushed = match pushed.find("\n[expect]") {
        Some(i) => pushed[..i].to_string(),
        None => pushed,
    };
    let dir = tmpdir("imp-step-scen");
    let path = dir.join("impedance-step.toml");
    std::fs::write(&path, pushed).unwrap();
    let v = run_scenario("imp-step", &path.display().to_string());
    let _ = std::fs::remove_dir_all(&dir);
    let d = f(&v, &["tracking", "final_task_m"]);
    // The direction too: the tip is displaced along +x (planar FK of the final q).
    let q: Vec<f64> = v["final_q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let l = [1.08, 0.98, 0.94, 0.92];
    let (mut a, mut x, mut y) = (0.0, 0.0, 0.0);
    for i in 0..4 {
        a += q[i];
        x += l[i] * f64::cos(a);
        y += l[i] * f64::sin(a);
    }
    eprintln!(
        "impedance, 10 N step: deflection {d:.5} m (f/k = 0.1 m, {:+.2} %); tip ({x:.4}, {y:.4})",
        (d / 0.1 - 1.0) * 100.0
    );
    assert!(
        (d - 0.1).abs() <= 0.05 * 0.1,
        "deflection {d} m vs f/k = 0.1 m"
    );
    assert!(
        (x - 1.9).abs() <= 0.005 && (y - 2.6).abs() <= 0.005,
        "tip ({x}, {y})"
    );
}

#[test]
fn quanser_fl_pd_and_adaptive_track() {
    for name in ["quanser-fl-pd", "quanser-adaptive"] {
        let v = run_scenario(&name[..9], name);
        let rms = f(&v, &["tracking", "rms_joint_rad"]);
        eprintln!("{name}: joint RMS {rms:.3e} rad over the last 2 s");
        // The scenarios' own bounds (between the law's figure and its degraded one's).
        let bound = if name == "quanser-fl-pd" { 3e-4 } else { 1e-3 };
        assert!(rms > 0.0 && rms <= bound, "{name}: joint RMS {rms} rad");
    }
}
