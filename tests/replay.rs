//! `hilo replay`: a fresh lockstep recording replayed by the same build is bit-exact;
//! a changed gain diverges where the control law says it must; every bad input is a
//! one-line error with exit code 2.

mod common;
use common::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

use monitor::mcap;

const CYCLES: u64 = 1000;

/// One 1 s lockstep fl-pd recording, shared by the tests of this file.
fn recording() -> &'static Path {
    static REC: OnceLock<PathBuf> = OnceLock::new();
    REC.get_or_init(|| record("rp-fl", None))
}

fn record(tag: &str, scenario: Option<&str>) -> PathBuf {
    let s = session(tag);
    let dir = tmpdir(tag);
    let rec = dir.join("run.mcap");
    let rec_s = rec.display().to_string();
    let mut args = vec!["run"];
    if let Some(sc) = scenario {
        args.push(sc);
    }
    args.extend([
        "--lockstep",
        "--headless",
        "--duration",
        "1",
        "--session",
        &s,
        "--record",
        &rec_s,
    ]);
    let out = run(&args, Duration::from_secs(120));
    remove_session_files(&s);
    assert!(out.status.success(), "{}", describe(&out));
    rec
}

fn replay(args: &[&str]) -> (std::process::Output, Option<serde_json::Value>) {
    let dir = tmpdir("rp-out");
    let report = dir.join("report.json");
    let report_s = report.display().to_string();
    let mut a = vec!["replay"];
    a.extend(args);
    a.extend(["--report", &report_s]);
    let out = run(&a, Duration::from_secs(60));
    let json = std::fs::read_to_string(&report)
        .ok()
        .map(|t| serde_json::from_str(&t).expect("report is JSON"));
    let _ = std::fs::remove_dir_all(&dir);
    (out, json)
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The scenario file with one line replaced.
fn edited_scenario(from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/fl-pd.toml")).unwrap();
    assert!(text.contains(from), "fl-pd.toml has `{from}`");
    let dir = tmpdir("rp-sc");
    let p = dir.join("edited.toml");
    std::fs::write(&p, text.replace(from, to)).unwrap();
    p
}

#[test]
fn the_same_build_replays_a_recording_bit_exactly() {
    let rec = recording();
    let rec_s = rec.display().to_string();
    let dir = tmpdir("rp-diff");
    let diff = dir.join("diff.mcap");
    let diff_s = diff.display().to_string();
    let (out, report) = replay(&[&rec_s, "--tol", "1e-12", "--out", &diff_s]);
    assert!(out.status.success(), "{}", describe(&out));
    let r = report.expect("a report");
    assert_eq!(r["cycles"], CYCLES, "{r}");
    assert_eq!(r["tau"]["cycles_compared"], CYCLES, "{r}");
    assert_eq!(r["tau"]["cycles_beyond"], 0, "{r}");
    assert_eq!(r["tau"]["unmatched"], 0, "{r}");
    for d in r["tau"]["max_abs_diff"].as_array().unwrap() {
        assert!(d.as_f64().unwrap() <= 1e-12, "{r}");
    }
    assert_eq!(r["pass"], true);
    assert_eq!(r["complete"], true);
    // The diff file: one message per cycle, recorded and replayed torque side by side.
    let bytes = std::fs::read(&diff).unwrap();
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.topic, "/replay");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        assert_eq!(v["tau_recorded"], v["tau_replayed"], "{v}");
        assert_eq!(v["seq"], n);
        n += 1;
    }
    assert_eq!(n, CYCLES);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_recording_describes_its_run() {
    let rec = recording();
    let out = run(
        &["monitor", "info", &rec.display().to_string()],
        Duration::from_secs(30),
    );
    assert!(out.status.success(), "{}", describe(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for want in [
        "scenario.name: fl-pd",
        "scenario.overrides: --duration=1 --lockstep",
        "run.mode: lockstep",
        "run.rate_hz: 1000",
        "robot.name: planar4",
        "controller: built-in fl-pd",
        "hilo.git_commit: ",
        "/state       1001",
        "/torque      1000",
        "kd = [20.0, 20.0, 20.0, 20.0]",
    ] {
        assert!(text.contains(want), "`{want}` not in:\n{text}");
    }
    let bytes = std::fs::read(rec).unwrap();
    let md = monitor::meta::read_metadata(&bytes);
    let run = &md["hilo.run"];
    let params: serde_json::Value = serde_json::from_str(&run["robot.params"]).unwrap();
    assert_eq!(params["kind"], "planar4");
    assert_eq!(params["params"]["m"].as_array().unwrap().len(), 4);
    assert_ne!(run["hilo.git_commit"], "", "a commit or `unknown`");
}

#[test]
fn a_changed_gain_diverges_where_the_law_says() {
    let rec_s = recording().display().to_string();
    // K_D + 1 %: at cycle 0 q̇ = q̇_d = 0 (the trajectory's cosine starts at rest), so
    // K_D multiplies ė = 0 and the torques agree; from cycle 1 on ė ≠ 0 on every joint.
    let kd = edited_scenario(
        "kd = [20.0, 20.0, 20.0, 20.0]",
        "kd = [20.2, 20.2, 20.2, 20.2]",
    );
    let (out, r) = replay(&[&rec_s, "--scenario", &kd.display().to_string()]);
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    let r = r.expect("a report");
    let first = &r["tau"]["first_beyond"];
    assert_eq!(first["cycle"], 1, "{r}");
    assert_eq!(first["indices"], serde_json::json!([0, 1, 2, 3]), "{r}");
    assert_ne!(first["recorded"], first["replayed"]);
    assert_eq!(r["tau"]["cycles_beyond"], CYCLES - 1, "{r}");
    // K_P + 1 % on joint 3 alone: e ≠ 0 from cycle 0; M(q) couples it into every joint.
    let kp = edited_scenario(
        "kp = [100.0, 100.0, 100.0, 100.0]",
        "kp = [100.0, 100.0, 101.0, 100.0]",
    );
    let (out, r) = replay(&[&rec_s, "--scenario", &kp.display().to_string()]);
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    let r = r.expect("a report");
    assert_eq!(r["tau"]["first_beyond"]["cycle"], 0, "{r}");
    let _ = std::fs::remove_dir_all(kd.parent().unwrap());
    let _ = std::fs::remove_dir_all(kp.parent().unwrap());
}

#[test]
fn an_adaptive_law_replays_its_estimates_too() {
    let sc = root().join("scenarios/adaptive-joint.toml");
    let rec = record("rp-ad", Some(&sc.display().to_string()));
    let (out, r) = replay(&[&rec.display().to_string()]);
    assert!(out.status.success(), "{}", describe(&out));
    let r = r.expect("a report");
    assert_eq!(r["theta_hat"]["cycles_compared"], CYCLES, "{r}");
    assert_eq!(r["theta_hat"]["cycles_beyond"], 0, "{r}");
    assert_eq!(
        r["theta_hat"]["max_abs_diff"].as_array().unwrap().len(),
        14,
        "Θ̂ ∈ R¹⁴ on planar4"
    );
    let _ = std::fs::remove_dir_all(rec.parent().unwrap());
}

/// A copy of `src` with only the messages `keep` accepts, and its metadata if `meta`.
fn rewrite(src: &Path, dst: &Path, keep: impl Fn(&str, &serde_json::Value) -> bool, meta: bool) {
    let bytes = std::fs::read(src).unwrap();
    let f = std::fs::File::create(dst).unwrap();
    let mut w = mcap::WriteOptions::new()
        .create(std::io::BufWriter::new(f))
        .unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if !keep(&topic, &v) {
            continue;
        }
        let cid = *channels.entry(topic.clone()).or_insert_with(|| {
            let s = m.channel.schema.as_ref().unwrap();
            let sid = w.add_schema(&s.name, &s.encoding, &s.data).unwrap();
            w.add_channel(sid, &topic, "json", &BTreeMap::new())
                .unwrap()
        });
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: cid,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            },
            &m.data,
        )
        .unwrap();
    }
    if meta {
        for (name, metadata) in monitor::meta::read_metadata(&bytes) {
            w.write_metadata(&mcap::records::Metadata { name, metadata })
                .unwrap();
        }
    }
    w.finish().unwrap();
}

/// Exit 2 and a single line on stderr that contains `want`.
fn assert_bad_input(out: &std::process::Output, want: &str) {
    assert_eq!(out.status.code(), Some(2), "{}", describe(out));
    let err = stderr(out);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("hilo replay"))
        .collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    assert!(lines[0].contains(want), "`{want}` not in `{}`", lines[0]);
}

#[test]
fn bad_recordings_are_one_line_errors_with_exit_2() {
    let rec = recording();
    let dir = tmpdir("rp-bad");
    let bytes = std::fs::read(rec).unwrap();

    let truncated = dir.join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let (out, _) = replay(&[&truncated.display().to_string()]);
    assert_bad_input(&out, "truncated.mcap: not a readable hilo recording");

    let corrupt = dir.join("corrupt.mcap");
    let mut b = bytes.clone();
    for x in &mut b[8..4096] {
        *x ^= 0x5a;
    }
    std::fs::write(&corrupt, &b).unwrap();
    let (out, _) = replay(&[&corrupt.display().to_string()]);
    assert_bad_input(&out, "corrupt.mcap: not a readable hilo recording");

    let bare = dir.join("bare.mcap");
    rewrite(rec, &bare, |_, _| true, false);
    let (out, _) = replay(&[&bare.display().to_string()]);
    assert_bad_input(&out, "bare.mcap: no `hilo.run` metadata");

    let quanser = root().join("scenarios/quanser-fl-pd.toml");
    let (out, _) = replay(&[
        &rec.display().to_string(),
        "--scenario",
        &quanser.display().to_string(),
    ]);
    assert_bad_input(&out, "recorded on robot `planar4`");

    // States 500..=502 lost: replayed (and compared) up to the gap, then named.
    let gap = dir.join("gap.mcap");
    rewrite(
        rec,
        &gap,
        |t, v| !(t == "/state" && (500..=502).contains(&v["seq"].as_u64().unwrap())),
        true,
    );
    let (out, r) = replay(&[&gap.display().to_string()]);
    assert_bad_input(&out, "gap in the recording: state of cycle 500 missing");
    let r = r.expect("the comparison up to the gap is reported");
    assert_eq!(r["tau"]["cycles_compared"], 500, "{r}");
    assert_eq!(r["tau"]["cycles_beyond"], 0, "{r}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_external_controller_command_is_compared_like_the_built_in_law() {
    let rec_s = recording().display().to_string();
    // Any process playing the controller role; here hilo's own, started by the command.
    let cmd = format!("{} controller --session {{session}} --lockstep", hilo());
    let (out, r) = replay(&[&rec_s, "--controller-cmd", &cmd, "--tol", "1e-12"]);
    assert!(out.status.success(), "{}", describe(&out));
    let r = r.expect("a report");
    assert_eq!(r["tau"]["cycles_compared"], CYCLES, "{r}");
    assert_eq!(r["tau"]["cycles_beyond"], 0, "{r}");
    assert!(
        r["controller"].as_str().unwrap().contains("{session}"),
        "{r}"
    );
}

#[test]
fn resim_of_a_fresh_recording_is_bit_identical() {
    let rec_s = recording().display().to_string();
    let dir = tmpdir("rp-resim");
    let report = dir.join("resim.json");
    let report_s = report.display().to_string();
    let out = run(
        &["resim", &rec_s, "--report", &report_s],
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", describe(&out));
    let r = summary(&report);
    assert_eq!(r["tol"], 0.0, "{r}");
    assert_eq!(r["cycles_resimulated"], CYCLES, "{r}");
    for k in ["q", "qd", "tau"] {
        assert_eq!(r[k]["cycles_compared"], CYCLES, "{k}: {r}");
        assert_eq!(r[k]["cycles_beyond"], 0, "{k}: {r}");
    }
    assert_eq!(r["pass"], true);
    let _ = std::fs::remove_dir_all(&dir);
}
