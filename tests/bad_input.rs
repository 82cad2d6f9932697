//! Bad input everywhere gets one short line naming the file, line or field and the
//! reason, exit code 2, and no panic. One table: input → expected message fragment.

mod common;
use common::*;

use std::io::Write;
use std::process::{Command, Stdio};

struct Case {
    /// Scenario file content (written to a temp file, passed to `hilo run`), or None.
    scenario: Option<&'static str>,
    /// Parameter file content (written next to the scenario as `params.toml`).
    params: Option<&'static str>,
    /// Extra command line (`{s}` = the scenario path, `{p}` = the params path).
    args: &'static [&'static str],
    /// stdin for `plant dynamics`.
    stdin: Option<&'static str>,
    want: &'static str,
}

const fn sc(text: &'static str, want: &'static str) -> Case {
    Case {
        scenario: Some(text),
        params: None,
        args: &["run", "{s}", "--headless"],
        stdin: None,
        want,
    }
}
const fn pf(text: &'static str, want: &'static str) -> Case {
    Case {
        scenario: Some("[robot]\nparams = \"params.toml\"\n"),
        params: Some(text),
        args: &["run", "{s}", "--headless"],
        stdin: None,
        want,
    }
}
const fn cli(args: &'static [&'static str], want: &'static str) -> Case {
    Case {
        scenario: None,
        params: None,
        args,
        stdin: None,
        want,
    }
}
const fn dynamics(stdin: &'static str, want: &'static str) -> Case {
    Case {
        scenario: None,
        params: None,
        args: &["plant", "dynamics", "--robot", "planar4"],
        stdin: Some(stdin),
        want,
    }
}

const CASES: &[Case] = &[
    // scenario files
    sc("[run]\nrate_hz = 0\n", "field `run.rate_hz`: must be > 0"),
    sc("[run]\nrate_hz = -1\n", "field `run.rate_hz`: must be > 0"),
    sc(
        "[run]\nduration_s = 0\n",
        "field `run.duration_s`: must be > 0",
    ),
    sc(
        "[run]\nduration_s = \"ten\"\n",
        "field `run.duration_s`: expected a number",
    ),
    sc("[run]\nsubsteps = 0\n", "field `run.substeps`"),
    sc("[run]\nrate = 5\n", "field `run.rate`: unknown key"),
    sc("wat = true\n", "field `wat`: unknown key"),
    sc(
        "[robot]\nname = \"puma560\"\n",
        "field `robot.name`: unknown robot `puma560`",
    ),
    sc("[robot]\nparams = \"table-7.7\"\n", "field `robot.params`"),
    sc(
        "[initial]\nq = [0.1, 0.2]\n",
        "field `initial.q`: expected 4 values, found 2",
    ),
    sc(
        "[initial]\nq = [0.1, 0.2, 0.3, nan]\n",
        "field `initial.q[3]`: must be a finite number",
    ),
    sc(
        "[controller]\nkind = \"telepathy\"\n",
        "field `controller.kind`: unknown controller",
    ),
    sc(
        "[controller]\nkp = -3\n",
        "field `controller.kp[0]`: gain must be > 0",
    ),
    sc(
        "[trajectory]\nkind = \"joint-cosine\"\n",
        "field `trajectory.offset`: missing",
    ),
    sc("[fallback]\nsafe = \"hope\"\n", "field `fallback.safe`"),
    sc("[run\n", "invalid TOML"),
    sc(
        "[robot]\n[robot.params]\npreset = \"table-2.1\"\nm = [1.0, -2.0, 1.0, 1.0]\n",
        "field `robot.params.m[1]`",
    ),
    sc(
        "[robot]\n[robot.params]\nm = [1.0, 2.0, 1.0, 1.0]\n",
        "field `robot.params.l`: missing (no preset given",
    ),
    // parameter files
    pf(
        "preset = \"table-2.1\"\nm = [1.0, 0.0, 1.0, 1.0]\n",
        "params.toml: field `m[1]`",
    ),
    pf(
        "preset = \"table-2.1\"\nl = [1.0, 1.0, 1.0]\n",
        "params.toml: field `l`",
    ),
    pf(
        "preset = \"table-2.1\"\nlc = [0.5, 0.5, 2.0, 0.5]\n",
        "params.toml: field `lc[2]`",
    ),
    pf("mass = [1.0, 1.0, 1.0, 1.0]\n", "params.toml: field `mass`"),
    pf(
        "preset = \"table-2.1\"\nI = [0.1, 0.1, inf, 0.1]\n",
        "params.toml: field `I[2]`",
    ),
    // no preset: a custom arm that forgets a field is told which
    pf(
        "l = [1.0, 1.0, 1.0, 1.0]\nlc = [0.5, 0.5, 0.5, 0.5]\nm = [1.0, 1.0, 1.0, 1.0]\n",
        "params.toml: field `I`: missing (no preset given, so every field is required)",
    ),
    // command-line values
    cli(&["run", "--rate", "0"], "--rate 0"),
    cli(&["run", "--rate", "-5"], "--rate -5"),
    cli(&["run", "--duration", "0"], "--duration 0"),
    cli(&["run", "--session", "a b"], "invalid session name"),
    cli(&["run", "--session", "../etc"], "invalid session name"),
    cli(&["run", "does-not-exist.toml"], "does-not-exist.toml"),
    cli(
        &["plant", "dynamics", "--robot", "scara"],
        "unknown robot `scara`",
    ),
    cli(&["plant", "dynamics", "--params", "table-9.9"], "table-9.9"),
    cli(
        &[
            "plant",
            "simulate",
            "--dt",
            "0",
            "--duration",
            "1",
            "--out",
            "/tmp/x.csv",
        ],
        "dt",
    ),
    cli(
        &[
            "plant",
            "simulate",
            "--dt",
            "1e-3",
            "--duration",
            "-1",
            "--out",
            "/tmp/x.csv",
        ],
        "duration",
    ),
    cli(
        &[
            "plant",
            "simulate",
            "--q0=1,2,3",
            "--dt",
            "1e-3",
            "--duration",
            "1",
            "--out",
            "/tmp/x.csv",
        ],
        "q0",
    ),
    // JSON lines of plant dynamics
    dynamics(
        "{\"q\":[0,0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}\nnot json\n",
        "line 2",
    ),
    dynamics(
        "{\"q\":[0,0,0],\"qd\":[0,0,0,0],\"qdd\":[0,0,0,0]}\n",
        "line 1",
    ),
];

#[test]
fn every_bad_input_is_one_line_naming_where_and_why_with_exit_code_2() {
    let dir = tmpdir("badinput");
    let scen = dir.join("scenario.toml");
    let params = dir.join("params.toml");
    let (scen_s, params_s) = (scen.display().to_string(), params.display().to_string());
    let mut failures = Vec::new();
    for (i, c) in CASES.iter().enumerate() {
        if let Some(t) = c.scenario {
            std::fs::write(&scen, t).unwrap();
        }
        if let Some(t) = c.params {
            std::fs::write(&params, t).unwrap();
        }
        let mut args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{s}", &scen_s).replace("{p}", &params_s))
            .collect();
        if args[0] == "run" && !args.iter().any(|a| a.starts_with("--session")) {
            // Should anything slip through validation, keep it away from real sessions.
            args.push("--session=t-badinput".into());
        }
        let mut child = Command::new(hilo())
            .args(&args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        {
            let mut stdin = child.stdin.take().unwrap();
            let _ = stdin.write_all(c.stdin.unwrap_or("").as_bytes());
        }
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        let one_line = err.trim_end().lines().count() == 1;
        let ok = out.status.code() == Some(2)
            && one_line
            && err.contains(c.want)
            && !err.contains("panicked");
        if !ok {
            failures.push(format!(
                "case {i} {:?}: exit {:?}, want `{}`, got: {err}",
                c.args,
                out.status.code(),
                c.want
            ));
        }
    }
    assert!(CASES.len() >= 20);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}

#[test]
fn a_bad_loop_subscriber_room_is_one_line_with_exit_code_2_before_any_process_starts() {
    for (args, value) in [
        (&["run", "--headless", "--session=t-badroom"][..], "0"),
        (&["run", "--headless", "--session=t-badroom"][..], "lots"),
        (&["controller", "--session=t-badroom"][..], "65"),
    ] {
        let out = Command::new(hilo())
            .args(args)
            .env("HILO_LOOP_SUBSCRIBERS", value)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?} {value}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?} {value}: {err}");
        assert!(
            err.contains(&format!(
                "HILO_LOOP_SUBSCRIBERS=`{value}`: expected a whole number"
            )),
            "{args:?} {value}: {err}"
        );
    }
}
