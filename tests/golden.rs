//! Golden suites (`hilo test --golden DIR`, `--update-golden DIR`): the committed
//! goldens of the seed scenarios pass; a law with one gain off by 1 % fails, naming the
//! scenario and its first divergent cycle; a missing or truncated golden is an error;
//! fresh goldens re-simulate bit-identically (`hilo resim`) and pass.

mod common;
use common::*;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The committed goldens.
fn golden_dir() -> PathBuf {
    root().join("tests/golden")
}

/// The seed scenarios a golden suite covers: all of scenarios/ but those whose
/// controller is an external command (skipped by the suite).
fn built_in_scenarios() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for e in std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .flatten()
    {
        let p = e.path();
        let text = std::fs::read_to_string(&p).unwrap();
        if p.extension().is_some_and(|x| x == "toml") && !text.contains("\ncommand = ") {
            out.insert(p.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    assert!(out.len() >= 9, "the seed scenarios: {out:?}");
    out
}

/// `hilo test ARGS --report R`: its output and the report.
fn golden_suite(args: &[&str], tag: &str) -> (std::process::Output, serde_json::Value) {
    let dir = tmpdir(tag);
    let report = dir.join("report.json");
    let report_s = report.display().to_string();
    let mut a = vec![
        "test", "--jobs", "2", "--wait", "event", "--report", &report_s,
    ];
    a.extend(args);
    let out = run(&a, Duration::from_secs(300));
    let r = summary(&report);
    let _ = std::fs::remove_dir_all(&dir);
    (out, r)
}

fn cases(r: &serde_json::Value) -> Vec<&serde_json::Value> {
    r["cases"].as_array().expect("cases").iter().collect()
}

fn case<'a>(r: &'a serde_json::Value, scenario: &str) -> &'a serde_json::Value {
    cases(r)
        .into_iter()
        .find(|c| c["scenario"] == scenario)
        .unwrap_or_else(|| panic!("no case {scenario} in {r}"))
}

/// Every built-in scenario passed, the command ones were skipped; the comparison
/// covered every cycle of the golden.
fn assert_all_pass(out: &std::process::Output, r: &serde_json::Value) {
    assert_eq!(out.status.code(), Some(0), "{}", describe(out));
    let passed: BTreeSet<String> = cases(r)
        .into_iter()
        .filter(|c| c["result"] == "pass")
        .map(|c| c["scenario"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(passed, built_in_scenarios(), "{}", describe(out));
    for c in cases(r).into_iter().filter(|c| c["result"] == "pass") {
        let n = c["resim"]["cycles_recorded"].as_u64().unwrap();
        assert!(n > 0, "{c}");
        assert_eq!(c["replay"]["tau"]["cycles_compared"], n, "{c}");
        assert_eq!(c["resim"]["q"]["cycles_compared"], n, "{c}");
        assert_eq!(c["resim"]["cycles_resimulated"], n, "{c}");
    }
    for name in ["python-pd", "own-controller-pd"] {
        assert_eq!(case(r, name)["result"], "skip", "{r}");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("PASS fl-pd"), "{stdout}");
}

/// The committed goldens: small, zstd-compressed, one per built-in seed scenario.
fn assert_committed_files() {
    let mut total = 0;
    let mut names = BTreeSet::new();
    for e in std::fs::read_dir(golden_dir()).unwrap().flatten() {
        let p = e.path();
        if p.extension().is_none_or(|x| x != "mcap") {
            continue;
        }
        let bytes = std::fs::read(&p).unwrap();
        total += bytes.len();
        let s = monitor::mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a summary");
        assert!(!s.chunk_indexes.is_empty());
        for c in &s.chunk_indexes {
            assert_eq!(c.compression, "zstd", "{}", p.display());
        }
        names.insert(p.file_stem().unwrap().to_string_lossy().into_owned());
    }
    assert_eq!(names, built_in_scenarios());
    assert!(total <= 5_000_000, "goldens take {total} bytes");
}

#[test]
fn the_committed_goldens_pass() {
    assert_committed_files();
    let scenarios = root().join("scenarios").display().to_string();
    let g = golden_dir().display().to_string();
    let (out, r) = golden_suite(&["--golden", &g, &scenarios], "gd-ok");
    assert_all_pass(&out, &r);
    assert_eq!(r["tol"], 1e-9, "{r}");
}

/// `scenarios/fl-pd.toml` with one line replaced, under its own name in a new folder.
fn perturbed_fl_pd(from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/fl-pd.toml")).unwrap();
    assert!(text.contains(from), "fl-pd.toml has `{from}`");
    let p = tmpdir("gd-sc").join("fl-pd.toml");
    std::fs::write(&p, text.replace(from, to)).unwrap();
    p
}

#[test]
fn a_perturbed_law_fails_naming_the_scenario_and_its_first_divergent_cycle() {
    // K_P + 1 % on joint 3: e ≠ 0 from cycle 0, so the torque differs at cycle 0 (M(q)
    // couples it into every joint) and the re-run's state from cycle 1 (the state of
    // cycle 0 is the initial one).
    let fl = perturbed_fl_pd(
        "kp = [100.0, 100.0, 100.0, 100.0]",
        "kp = [100.0, 100.0, 101.0, 100.0]",
    );
    let other = root().join("scenarios/impedance.toml");
    let g = golden_dir().display().to_string();
    let (out, r) = golden_suite(
        &[
            "--golden",
            &g,
            &fl.display().to_string(),
            &other.display().to_string(),
        ],
        "gd-bad",
    );
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.contains("FAIL fl-pd"))
        .unwrap_or_else(|| panic!("no FAIL line for fl-pd:\n{stdout}"));
    assert!(
        line.contains("replay τ beyond 1e-9 from cycle 0 "),
        "{line}"
    );
    assert!(stdout.contains("PASS impedance"), "{stdout}");
    let c = case(&r, "fl-pd");
    assert_eq!(c["exit"], 3, "{c}");
    assert_eq!(c["replay"]["tau"]["first_beyond"]["cycle"], 0, "{c}");
    assert!(
        c["replay"]["tau"]["first_beyond"]["indices"]
            .as_array()
            .unwrap()
            .contains(&2.into()),
        "{c}"
    );
    assert_eq!(c["resim"]["tau"]["first_beyond"]["cycle"], 0, "{c}");
    assert_eq!(c["resim"]["q"]["first_beyond"]["cycle"], 1, "{c}");
    assert_eq!(case(&r, "impedance")["result"], "pass", "{r}");
    let _ = std::fs::remove_dir_all(fl.parent().unwrap());
}

#[test]
fn a_missing_or_truncated_golden_is_a_named_error_not_a_pass() {
    let dir = tmpdir("gd-none");
    // No fl-pd.mcap; an impedance.mcap cut in half.
    let bytes = std::fs::read(golden_dir().join("impedance.mcap")).unwrap();
    std::fs::write(dir.join("impedance.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    let fl = root().join("scenarios/fl-pd.toml").display().to_string();
    let imp = root()
        .join("scenarios/impedance.toml")
        .display()
        .to_string();
    let d = dir.display().to_string();
    let (out, r) = golden_suite(&["--golden", &d, &fl, &imp], "gd-miss");
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    for (name, want) in [
        (
            "fl-pd",
            "fl-pd.mcap: no golden recording for scenario `fl-pd`",
        ),
        ("impedance", "impedance.mcap: not a readable hilo recording"),
    ] {
        let c = case(&r, name);
        assert_eq!(
            (&c["result"], &c["exit"]),
            (&"fail".into(), &2.into()),
            "{c}"
        );
        let reason = c["reason"].as_str().unwrap();
        assert!(reason.contains(want), "{reason}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fresh_goldens_resimulate_bit_identically_and_pass() {
    let dir = tmpdir("gd-new");
    let d = dir.display().to_string();
    let scenarios = root().join("scenarios").display().to_string();
    // 0.2 s (200 cycles) each: what bit-identity needs is every law's code path, not time.
    let (out, r) = golden_suite(
        &["--update-golden", &d, "--duration", "0.2", &scenarios],
        "gd-up",
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let written: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path().file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(written, built_in_scenarios(), "{r}");
    for name in &written {
        assert_resim_bit_identical(&dir.join(format!("{name}.mcap")), 200);
    }
    let (out, r) = golden_suite(&["--golden", &d, &scenarios], "gd-new-ok");
    assert_all_pass(&out, &r);
    for c in cases(&r).into_iter().filter(|c| c["result"] == "pass") {
        assert_eq!(c["resim"]["bit_identical"], true, "{c}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hilo resim REC` (tolerance 0): every cycle compared, none differs.
fn assert_resim_bit_identical(rec: &Path, cycles: u64) {
    let report = rec.with_extension("json");
    let out = run(
        &[
            "resim",
            &rec.display().to_string(),
            "--report",
            &report.display().to_string(),
        ],
        Duration::from_secs(120),
    );
    assert!(
        out.status.success(),
        "{}: {}",
        rec.display(),
        describe(&out)
    );
    let r = summary(&report);
    let _ = std::fs::remove_file(&report);
    assert_eq!(r["tol"], 0.0, "{r}");
    assert_eq!(r["cycles_resimulated"], cycles, "{}: {r}", rec.display());
    for k in ["q", "qd", "tau"] {
        assert_eq!(r[k]["cycles_compared"], cycles, "{k}: {r}");
        assert_eq!(r[k]["cycles_beyond"], 0, "{}: {k}: {r}", rec.display());
    }
    assert_eq!(r["bit_identical"], true, "{r}");
}
