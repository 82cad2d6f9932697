//! HIL-style suites: scenarios state what must hold; `hilo run` checks it; `hilo test`
//! runs a folder of scenarios and writes JUnit XML CI systems can read.

mod common;
use common::*;
use std::time::Duration;

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const SHORT: &str = "[run]\nduration_s = 0.5\n[trajectory]\nkind = \"hold\"\n";

#[test]
fn a_failing_expectation_exits_non_zero_and_shows_the_measured_value() {
    let dir = tmpdir("expect-fail");
    let f = write(
        &dir,
        "tight.toml",
        &format!("{SHORT}[expect]\n\"cycles\" = \"> 1e6\"\ndeadline_misses = 0\n"),
    );
    let s = session("expect-fail");
    let out = run(
        &["run", &f, "--lockstep", "--headless", "--session", &s],
        Duration::from_secs(60),
    );
    assert_eq!(out.status.code(), Some(3), "{}", describe(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("FAIL cycles > 1e6   measured 5.000000e2"),
        "{text}"
    );
    assert!(text.contains("PASS deadline_misses == 0"), "{text}");
    remove_session_files(&s);
}

#[test]
fn an_unknown_summary_path_is_a_load_time_error_naming_it() {
    let dir = tmpdir("expect-path");
    let f = write(
        &dir,
        "typo.toml",
        &format!("{SHORT}[expect]\n\"tracking.rms_jiont_rad\" = \"<= 1e-3\"\n"),
    );
    let out = run(
        &["run", &f, "--lockstep", "--headless"],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "field `expect.tracking.rms_jiont_rad`: unknown summary path `tracking.rms_jiont_rad`"
        ),
        "{err}"
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).is_empty(),
        "nothing ran"
    );
}

#[test]
fn the_seed_suite_passes_in_lockstep_and_its_junit_lists_every_scenario() {
    let dir = tmpdir("suite");
    let junit = dir.join("junit.xml");
    let junit_s = junit.display().to_string();
    let scen = root().join("scenarios");
    let scen_s = scen.display().to_string();
    let out = run(
        &[
            "test",
            &scen_s,
            "--lockstep",
            "--jobs",
            "2",
            "--junit",
            &junit_s,
        ],
        Duration::from_secs(600),
    );
    assert!(out.status.success(), "{}", describe(&out));
    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("well-formed JUnit XML");
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    let files = std::fs::read_dir(&scen)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(cases.len(), files, "one test case per scenario");
    assert!(cases
        .iter()
        .all(|c| c.attribute("name").is_some() && c.attribute("time").is_some()));
    assert_eq!(
        doc.descendants()
            .filter(|n| n.has_tag_name("failure"))
            .count(),
        0
    );
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(suite.attribute("tests"), Some(files.to_string().as_str()));
}

#[test]
fn a_broken_gain_makes_the_suite_fail_with_a_readable_reason() {
    let dir = tmpdir("broken");
    let good = std::fs::read_to_string(root().join("scenarios/fl-pd.toml")).unwrap();
    // Far too weak a PD: the initial error (≈ 0.6 rad) cannot decay in 10 s.
    let broken = good
        .replace(
            "kp = [100.0, 100.0, 100.0, 100.0]",
            "kp = [0.01, 0.01, 0.01, 0.01]",
        )
        .replace("kd = [20.0, 20.0, 20.0, 20.0]", "kd = [0.2, 0.2, 0.2, 0.2]");
    assert_ne!(good, broken, "the test must actually break the gains");
    write(&dir, "fl-pd-broken.toml", &broken);
    write(&dir, "short-ok.toml", SHORT);
    let junit = dir.join("junit.xml");
    let (dir_s, junit_s) = (dir.display().to_string(), junit.display().to_string());
    let out = run(
        &["test", &dir_s, "--lockstep", "--junit", &junit_s],
        Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("1 passed, 1 failed"), "{text}");
    assert!(
        text.contains("expectation failed: tracking.rms_joint_rad <= 5e-5 (measured"),
        "{text}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let failed: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("failure"))
        .collect();
    assert_eq!(failed.len(), 1);
    assert!(failed[0]
        .attribute("message")
        .unwrap()
        .contains("tracking.rms_joint_rad"));
}
