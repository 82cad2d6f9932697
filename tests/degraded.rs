//! The expectations discriminate: every scenario's `[expect]` passes with its law and
//! fails (exit 3) with a degraded one — fl-pd without M and C (PD + gravity), the
//! adaptive laws with Γ = 0 (no adaptation, the manipulability experiment's too), the
//! manipulability experiment with a sub-task of gain 0, impedance without M q̈_r +
//! C q̇_r and as the seed's literal eq. 11. The degraded variant is the scenario file
//! with one `[controller]` key overridden, nothing else changed.

mod common;
use common::*;

/// The scenario's text with `key = value` set in its `[controller]` table (an existing
/// line for `key` is replaced, otherwise the line is added after the header).
fn with_controller_key(text: &str, key: &str, value: &str) -> String {
    let mut out = Vec::new();
    let mut in_controller = false;
    let mut done = false;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            if in_controller && !done {
                out.push(format!("{key} = {value}"));
                done = true;
            }
            in_controller = trimmed.starts_with("[controller]");
            out.push(line.to_string());
            continue;
        }
        let is_key = trimmed.split('=').next().is_some_and(|k| k.trim() == key);
        if in_controller && is_key {
            out.push(format!("{key} = {value}"));
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "no [controller] table to set {key} in");
    out.join("\n") + "\n"
}

/// Exit code and summary of a lockstep run of `text`.
fn run_text(tag: &str, text: &str) -> (Option<i32>, serde_json::Value, String) {
    let dir = tmpdir(tag);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let sum = dir.join("summary.json");
    let s = session(tag);
    let out = run_lockstep(&file, &s, &sum);
    remove_session_files(&s);
    remove_session_files(&shared::leftovers::comparison_session(&s));
    let v = summary(&sum);
    let _ = std::fs::remove_dir_all(&dir);
    (out.status.code(), v, describe(&out))
}

/// `name` passes; with `key = value` it exits 3 and one of the failed checks names
/// `must_fail` (the figure the degradation is about, not an incidental one).
fn check(name: &str, key: &str, value: &str, must_fail: &str) {
    let text = std::fs::read_to_string(root().join(format!("scenarios/{name}.toml"))).unwrap();
    // The copy runs from a temporary folder: a URDF named relative to scenarios/ is
    // named by its absolute path instead.
    let models = root().join("models").display().to_string();
    let text = text.replace("\"../models/", &format!("\"{models}/"));
    // Session names have at most 32 characters: a short tag.
    let short: String = name.chars().filter(|c| *c != '-').take(10).collect();
    let (code, good, out) = run_text(&format!("{short}-ok"), &text);
    assert_eq!(code, Some(0), "{name} with its law must pass:\n{out}");
    let degraded = with_controller_key(&text, key, value);
    let (code, bad, out) = run_text(&format!("{short}-bad"), &degraded);
    assert_eq!(
        code,
        Some(3),
        "{name} with {key} = {value} must fail its expectations (exit 3):\n{out}"
    );
    let failed: Vec<_> = bad["expectations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["pass"] == false)
        .map(|o| o["expectation"].to_string())
        .collect();
    eprintln!(
        "{name}: law tracking {}, degraded ({key} = {value}) {}; failed: {failed:?}",
        good["tracking"], bad["tracking"]
    );
    assert!(
        failed.iter().any(|f| f.contains(must_fail)),
        "{name}: no failed check on {must_fail}: {failed:?}"
    );
}

#[test]
fn with_controller_key_replaces_or_adds_only_in_the_controller_table() {
    let t = "[run]\ngamma = 1\n[controller]\nkind = \"x\"\ngamma = [1, 2]\n[expect]\n";
    let r = with_controller_key(t, "gamma", "0.0");
    assert_eq!(
        r,
        "[run]\ngamma = 1\n[controller]\nkind = \"x\"\ngamma = 0.0\n[expect]\n"
    );
    let r = with_controller_key(t, "degrade", "\"no-inertia\"");
    assert!(
        r.contains("gamma = [1, 2]\ndegrade = \"no-inertia\"\n[expect]"),
        "{r}"
    );
}

#[test]
fn fl_pd_fails_without_inertia_and_coriolis() {
    check(
        "fl-pd",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_joint_rad",
    );
}

#[test]
fn quanser_fl_pd_fails_without_inertia_and_coriolis() {
    check(
        "quanser-fl-pd",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_joint_rad",
    );
}

#[test]
fn adaptive_joint_fails_without_adaptation() {
    check("adaptive-joint", "gamma", "0.0", "tracking.rms_joint_rad");
}

#[test]
fn quanser_adaptive_fails_without_adaptation() {
    check("quanser-adaptive", "gamma", "0.0", "tracking.rms_joint_rad");
}

#[test]
fn adaptive_task_type1_fails_without_adaptation() {
    check("adaptive-task-type1", "gamma", "0.0", "tracking.rms_task_m");
}

#[test]
fn adaptive_task_type2_fails_without_adaptation() {
    check("adaptive-task-type2", "gamma", "0.0", "tracking.rms_task_m");
}

#[test]
fn manipulability_from_table_21_start_fails_without_the_redundancy_term() {
    check(
        "manipulability-table21-start",
        "subtask_gain",
        "0.0",
        "manipulability.mean_with_subtask",
    );
}

#[test]
fn impedance_fails_with_the_literal_eq_11() {
    check(
        "impedance",
        "form",
        "\"seed-eq11\"",
        "tracking.final_task_m",
    );
}

#[test]
fn impedance_fails_without_inertia_compensation() {
    check(
        "impedance",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_model_m",
    );
}

#[test]
fn manipulability_fails_without_adaptation() {
    check("manipulability", "gamma", "0.0", "tracking.rms_task_m");
}

#[test]
fn manipulability_from_table_21_start_fails_without_adaptation() {
    check(
        "manipulability-table21-start",
        "gamma",
        "0.0",
        "tracking.rms_task_m",
    );
}

#[test]
fn manipulability_fails_without_the_redundancy_term() {
    check(
        "manipulability",
        "subtask_gain",
        "0.0",
        "manipulability.mean_with_subtask",
    );
}

#[test]
fn panda_fl_pd_fails_without_inertia_and_coriolis() {
    check(
        "panda-fl-pd",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_joint_rad",
    );
}

#[test]
fn ur5_fl_pd_fails_without_inertia_and_coriolis() {
    check(
        "ur5-fl-pd",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_joint_rad",
    );
}

#[test]
fn panda_adaptive_joint_fails_without_adaptation() {
    check(
        "panda-adaptive-joint",
        "gamma",
        "0.0",
        "tracking.rms_joint_rad",
    );
}

#[test]
fn panda_impedance_fails_without_inertia_compensation() {
    check(
        "panda-impedance",
        "degrade",
        "\"no-inertia\"",
        "tracking.rms_model_m",
    );
}

#[test]
fn panda_adaptive_task_fails_without_adaptation() {
    check("panda-adaptive-task", "gamma", "0.0", "tracking.rms_task_m");
}

#[test]
fn panda_adaptive_task_fails_without_the_manipulability_subtask() {
    check(
        "panda-adaptive-task",
        "subtask_gain",
        "0.0",
        "manipulability.mean_with_subtask",
    );
}
