//! `hilo test`: run every scenario under the given paths as a HIL-style test case —
//! each in its own session, optionally in parallel — check its `[expect]` table,
//! print a results table, write JUnit XML for CI, and exit non-zero on any failure.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hilo_cli::supervise::{Proc, Sink, Spec};

use crate::launcher::EXIT_EXPECTATION_FAILED;
use crate::replay::golden;
use crate::replay::resim::Tolerances;

use hilo_cli::WaitMode;
use shared::expect::Outcome;
use shared::report::RunSummary;
use shared::scenario::Scenario;

#[derive(clap::Args, Debug, Clone)]
pub struct TestArgs {
    /// Scenario files or folders (default: scenarios/).
    #[arg(value_name = "PATHS")]
    pub paths: Vec<PathBuf>,
    /// Run every scenario in lockstep (deterministic; what CI should use).
    #[arg(long)]
    pub lockstep: bool,
    /// Write JUnit XML here.
    #[arg(long, value_name = "FILE.xml")]
    pub junit: Option<PathBuf>,
    /// Scenarios run at the same time (each run is three processes).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub jobs: usize,
    /// How plant and controller wait for each other (event leaves cores free).
    #[arg(long, value_enum, default_value_t = WaitMode::Hybrid)]
    pub wait: WaitMode,
    /// Compare each scenario with DIR/<stem>.mcap: its states replayed into this
    /// build's law (τ, Θ̂) and a lockstep re-run (q, q̇, τ). Exit 3 on a divergence.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["update_golden", "duration"])]
    pub golden: Option<PathBuf>,
    /// Record each scenario in lockstep into DIR/<stem>.mcap (zstd), replacing it.
    #[arg(long, value_name = "DIR")]
    pub update_golden: Option<PathBuf>,
    /// Simulated time of each run, s (with --update-golden: 0.5 unless given).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// --golden: largest |Δτ| (N·m) and |ΔΘ̂| that count as equal.
    #[arg(long, default_value_t = 1e-9, value_name = "X")]
    pub tol: f64,
    /// --golden: largest |Δq| (rad) and |Δq̇| (rad/s) of the re-run that count as equal.
    #[arg(long, default_value_t = 1e-9, value_name = "X")]
    pub state_tol: f64,
    /// --golden / --update-golden: write every case's comparison as JSON here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
}

/// One scenario's result.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub name: String,
    pub file: PathBuf,
    pub seconds: f64,
    pub pass: bool,
    /// Why it failed, in one line (run failure, load error, failed expectations).
    pub reason: Option<String>,
    pub expectations: Vec<Outcome>,
    pub output: String,
}

/// All `*.toml` files under `paths` (folders searched recursively), sorted.
pub fn collect(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    fn walk(p: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|e| format!("{}: {e}", p.display()))?;
            for e in rd.flatten() {
                walk(&e.path(), out)?;
            }
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p.to_path_buf());
        } else if !p.exists() {
            return Err(format!("{}: no such file or folder", p.display()));
        }
        Ok(())
    }
    let defaults = [PathBuf::from("scenarios")];
    let roots = if paths.is_empty() {
        &defaults[..]
    } else {
        paths
    };
    let mut out = Vec::new();
    for r in roots {
        walk(r, &mut out)?;
    }
    out.sort();
    Ok(out)
}

fn run_case(exe: &Path, file: &Path, idx: usize, args: &TestArgs, dir: &Path) -> CaseResult {
    let name = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scenario")
        .to_string();
    let t = Instant::now();
    // Load first: a bad scenario is a failed test case with the loader's one-line reason.
    let sc = match Scenario::load(Some(file)) {
        Ok(s) => s,
        Err(e) => {
            return CaseResult {
                name,
                file: file.into(),
                seconds: 0.0,
                pass: false,
                reason: Some(e.to_string()),
                expectations: vec![],
                output: String::new(),
            }
        }
    };
    let session = format!("hilotest-{}-{idx}", std::process::id());
    let summary_path = dir.join(format!("{idx}-{name}.json"));
    // A paced run takes its duration in real time; a hung one must not hang the suite.
    let timeout = Duration::from_secs_f64(sc.run.duration_s.max(1.0) * 10.0 + 120.0);
    let run = run_args(file, &session, &summary_path, args);
    let (code, output) = run_once(exe, run, timeout);
    let seconds = t.elapsed().as_secs_f64();
    let summary: Option<RunSummary> = hilo_cli::supervise::read_json(&summary_path).ok();
    let _ = std::fs::remove_file(&summary_path);
    remove_management_files(&session);
    let expectations = summary
        .as_ref()
        .map(|s| s.expectations.clone())
        .unwrap_or_default();
    let failure = summary.as_ref().and_then(|s| s.failure.clone());
    let reason = verdict(code, failure, &expectations, timeout, &output);
    CaseResult {
        name: sc.name,
        file: file.into(),
        seconds,
        pass: reason.is_none(),
        reason,
        expectations,
        output,
    }
}

/// `hilo run` for one case: headless, its own session and summary file.
fn run_args(file: &Path, session: &str, summary: &Path, args: &TestArgs) -> Vec<String> {
    let mut run = vec![
        "run".to_string(),
        file.display().to_string(),
        "--headless".into(),
        format!("--session={session}"),
        format!("--summary={}", summary.display()),
        format!("--wait={}", args.wait.as_str()),
    ];
    if args.lockstep {
        run.push("--lockstep".into());
    }
    if let Some(d) = args.duration {
        run.push(format!("--duration={d}"));
    }
    run
}

/// Run `hilo <run>` to its end (or `timeout`); its exit code and all it printed.
pub(crate) fn run_once(exe: &Path, run: Vec<String>, timeout: Duration) -> (Option<i32>, String) {
    let mut spec = Spec::new("hilo run", exe, run);
    spec.stdout = Sink::Pipe;
    spec.stderr = Sink::Pipe;
    match Proc::start(&spec) {
        Ok(p) => {
            let f = p.finish(timeout, Duration::from_secs(5));
            let code = match f.status {
                Some(s) => s.code(),
                None => Some(EXIT_TIMED_OUT),
            };
            (code, format!("{}{}", f.stdout, f.stderr))
        }
        Err(e) => (None, e.to_string()),
    }
}

/// Why a case failed, in one line; `None` if it passed.
fn verdict(
    code: Option<i32>,
    failure: Option<String>,
    expectations: &[Outcome],
    timeout: Duration,
    output: &str,
) -> Option<String> {
    let failed: Vec<String> = expectations
        .iter()
        .filter(|o| !o.pass)
        .map(|o| match o.measured {
            Some(m) => format!("{} (measured {m:.4e})", o.expectation),
            None => format!(
                "{} ({})",
                o.expectation,
                o.error.as_deref().unwrap_or("no value")
            ),
        })
        .collect();
    match (code, failure) {
        (Some(0), _) => None,
        (_, Some(f)) => Some(format!("run failed: {f}")),
        (Some(EXIT_EXPECTATION_FAILED), _) if !failed.is_empty() => {
            Some(format!("expectation failed: {}", failed.join("; ")))
        }
        (Some(EXIT_TIMED_OUT), _) => Some(format!(
            "hilo run timed out after {:.0} s and was stopped",
            timeout.as_secs_f64()
        )),
        (Some(c), _) => Some(format!(
            "hilo run exited with code {c}: {}",
            last_line(output)
        )),
        (None, _) => Some("hilo run was killed".to_string()),
    }
}

/// A test session is used once: remove what a killed run may have left of it (and
/// of its Ψ = 0 comparison session).
fn remove_management_files(session: &str) {
    for s in [
        session.to_string(),
        shared::leftovers::comparison_session(session),
    ] {
        shared::leftovers::remove_if_unused(&s);
    }
}

/// The code a case reports when its run was stopped at the timeout (not a code
/// `hilo run` itself uses).
const EXIT_TIMED_OUT: i32 = 124;

fn last_line(s: &str) -> &str {
    s.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("")
}

pub fn run(args: &TestArgs) -> i32 {
    let files = match collect(&args.paths) {
        Ok(f) if f.is_empty() => {
            shared::say!("hilo test: error: no scenario files (*.toml) found");
            return 2;
        }
        Ok(f) => f,
        Err(e) => {
            shared::say!("hilo test: error: {e}");
            return 2;
        }
    };
    if args.jobs == 0 {
        shared::say!("hilo test: error: --jobs 0: need at least 1");
        return 2;
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            shared::say!("hilo test: error: cannot find own executable: {e}");
            return 1;
        }
    };
    let dir = std::env::temp_dir().join(format!("hilo-test-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        shared::say!("hilo test: error: {}: {e}", dir.display());
        return 1;
    }
    let code = match golden_mode(args) {
        Some(Ok(mode)) => run_golden(args, &mode, &files, &dir),
        Some(Err(e)) => {
            shared::say!("hilo test: error: {e}");
            2
        }
        None => run_plain(args, &exe, &files, &dir),
    };
    let _ = std::fs::remove_dir_all(&dir);
    code
}

/// `hilo test` without goldens: each scenario's `[expect]` table, a results table, JUnit.
fn run_plain(args: &TestArgs, exe: &Path, files: &[PathBuf], dir: &Path) -> i32 {
    let n = files.len();
    shared::say!(
        "hilo test: {n} scenario(s), {} at a time{}",
        args.jobs,
        if args.lockstep { ", lockstep" } else { "" }
    );
    let t0 = Instant::now();
    let show = |k: usize, r: &CaseResult| {
        shared::say!(
            "[{k}/{n}] {:<28} {} ({:.1} s){}",
            r.name,
            if r.pass { "PASS" } else { "FAIL" },
            r.seconds,
            r.reason
                .as_deref()
                .map(|x| format!(": {x}"))
                .unwrap_or_default()
        );
    };
    let results = in_parallel(
        n,
        args.jobs,
        |i| run_case(exe, &files[i], i, args, dir),
        show,
    );
    print_table(&results);
    let failures = results.iter().filter(|r| !r.pass).count();
    println!(
        "{} passed, {} failed ({:.1} s)",
        results.len() - failures,
        failures,
        t0.elapsed().as_secs_f64()
    );
    if let Some(p) = &args.junit {
        if let Err(e) = std::fs::write(p, junit_xml(&results, t0.elapsed().as_secs_f64())) {
            shared::say!(
                "hilo test: error: {}: cannot write JUnit XML: {e}",
                p.display()
            );
            return 1;
        }
    }
    if failures > 0 {
        1
    } else {
        0
    }
}

/// `f(i)` for every `i < n`, `jobs` at a time, each result shown by `show(k, &r)` as
/// soon as it is there (`k` counts finished cases from 1). The results in `i` order.
fn in_parallel<R: Send>(
    n: usize,
    jobs: usize,
    f: impl Fn(usize) -> R + Sync,
    show: impl Fn(usize, &R) + Sync,
) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = std::sync::Mutex::new((0..n).map(|_| None).collect::<Vec<Option<R>>>());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(n) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n {
                    break;
                }
                let r = f(i);
                show(done.fetch_add(1, Ordering::SeqCst) + 1, &r);
                results.lock().expect("results lock")[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("results lock")
        .into_iter()
        .flatten()
        .collect()
}

/// The golden suite's mode, if `--golden` or `--update-golden` was given.
fn golden_mode(args: &TestArgs) -> Option<Result<golden::Mode, String>> {
    let check_tol = |name: &str, x: f64| {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(format!("--{name} {x}: must be a number ≥ 0"))
        }
    };
    if let Some(dir) = &args.golden {
        let tol = check_tol("tol", args.tol).and_then(|tau| {
            Ok(Tolerances {
                tau,
                state: check_tol("state-tol", args.state_tol)?,
            })
        });
        return Some(tol.map(|tol| golden::Mode::Check {
            dir: dir.clone(),
            tol,
        }));
    }
    let dir = args.update_golden.as_ref()?;
    let d = args.duration.unwrap_or(golden::GOLDEN_DURATION_S);
    Some(if d.is_finite() && d > 0.0 {
        Ok(golden::Mode::Update {
            dir: dir.clone(),
            duration_s: d,
        })
    } else {
        Err(format!("--duration {d}: must be a number of seconds > 0"))
    })
}

/// `hilo test --golden DIR` / `--update-golden DIR`: a PASS/FAIL/SKIP line per scenario
/// (with the first divergence), the totals, then `--report` and `--junit`.
fn run_golden(args: &TestArgs, mode: &golden::Mode, files: &[PathBuf], tmp: &Path) -> i32 {
    if let Err(e) = golden::check_stems(files) {
        shared::say!("hilo test: error: {e}");
        return 2;
    }
    let n = files.len();
    let what = match mode {
        golden::Mode::Check { dir, .. } => format!("compared with {}", dir.display()),
        golden::Mode::Update { dir, duration_s } => {
            format!("recorded ({duration_s} s, lockstep) into {}", dir.display())
        }
    };
    shared::say!("hilo test: {n} scenario(s) {what}, {} at a time", args.jobs);
    let t0 = Instant::now();
    let wait = args.wait.as_str();
    let show = |k: usize, c: &golden::GoldenCase| {
        let tail = match (&c.reason, c.detail.is_empty()) {
            (Some(r), true) => r.clone(),
            (Some(r), false) => format!("{r} [{}]", c.detail),
            (None, _) => c.detail.clone(),
        };
        println!(
            "[{k}/{n}] {} {} ({:.1} s): {tail}",
            c.result.to_uppercase(),
            c.scenario,
            c.seconds
        );
    };
    let run = |i: usize| golden::run_case(mode, &files[i], i, wait, tmp);
    let cases = in_parallel(n, args.jobs, run, show);
    let count = |r: &str| cases.iter().filter(|c| c.result == r).count();
    println!(
        "{} passed, {} failed, {} skipped ({:.1} s)",
        count("pass"),
        count("fail"),
        count("skip"),
        t0.elapsed().as_secs_f64()
    );
    if let Some(p) = &args.report {
        if let Err(e) = golden::write_report(p, mode, &cases) {
            shared::say!("hilo test: error: cannot write the report: {e}");
            return 1;
        }
    }
    if let Some(p) = &args.junit {
        let results: Vec<CaseResult> = cases
            .iter()
            .map(|c| CaseResult {
                name: c.scenario.clone(),
                file: PathBuf::from(&c.file),
                seconds: c.seconds,
                pass: c.result != "fail",
                reason: c.reason.clone().filter(|_| c.result == "fail"),
                expectations: vec![],
                output: c.detail.clone(),
            })
            .collect();
        if let Err(e) = std::fs::write(p, junit_xml(&results, t0.elapsed().as_secs_f64())) {
            shared::say!(
                "hilo test: error: {}: cannot write JUnit XML: {e}",
                p.display()
            );
            return 1;
        }
    }
    golden::exit_code(&cases)
}

fn print_table(results: &[CaseResult]) {
    println!(
        "{:<28} {:>8}  {:<6} expectations",
        "scenario", "time", "result"
    );
    for r in results {
        println!(
            "{:<28} {:>7.1}s  {:<6} {}",
            r.name,
            r.seconds,
            if r.pass { "PASS" } else { "FAIL" },
            r.reason.as_deref().unwrap_or("")
        );
        for o in &r.expectations {
            let m = o
                .measured
                .map(|m| format!("{m:.4e}"))
                .unwrap_or_else(|| "n/a".into());
            println!(
                "{:<28} {:>8}  {:<6}   {}  = {m}",
                "",
                "",
                if o.pass { "ok" } else { "FAIL" },
                o.expectation
            );
        }
    }
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // XML 1.0 forbids most control characters (e.g. terminal escapes).
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\r' | '\t') => {}
            c => o.push(c),
        }
    }
    o
}

/// JUnit XML: one `<testcase>` per scenario; expectations in `<system-out>`.
pub fn junit_xml(results: &[CaseResult], total_s: f64) -> String {
    let failures = results.iter().filter(|r| !r.pass).count();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<testsuites name=\"hilo\" tests=\"{}\" failures=\"{failures}\" time=\"{total_s:.3}\">\n",
        results.len()
    ));
    x.push_str(&format!(
        "  <testsuite name=\"hilo.scenarios\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" time=\"{total_s:.3}\">\n",
        results.len()
    ));
    for r in results {
        x.push_str(&format!(
            "    <testcase name=\"{}\" classname=\"hilo.scenarios\" file=\"{}\" time=\"{:.3}\">\n",
            xml_escape(&r.name),
            xml_escape(&r.file.display().to_string()),
            r.seconds
        ));
        if let Some(reason) = &r.reason {
            x.push_str(&format!(
                "      <failure message=\"{}\">{}</failure>\n",
                xml_escape(reason),
                xml_escape(&r.output)
            ));
        }
        let mut out = String::new();
        for o in &r.expectations {
            out.push_str(&format!(
                "{} {} measured {}\n",
                if o.pass { "PASS" } else { "FAIL" },
                o.expectation,
                o.measured
                    .map(|m| format!("{m:e}"))
                    .unwrap_or_else(|| "n/a".into())
            ));
        }
        if !out.is_empty() {
            x.push_str(&format!(
                "      <system-out>{}</system-out>\n",
                xml_escape(&out)
            ));
        }
        x.push_str("    </testcase>\n");
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn junit_escapes_and_counts() {
        let r = vec![
            CaseResult {
                name: "a<b".into(),
                file: "s/a.toml".into(),
                seconds: 1.5,
                pass: true,
                reason: None,
                expectations: vec![],
                output: String::new(),
            },
            CaseResult {
                name: "c".into(),
                file: "s/c.toml".into(),
                seconds: 0.5,
                pass: false,
                reason: Some("x > 1 & \"y\"".into()),
                expectations: vec![],
                output: "\u{1b}[1mbold".into(),
            },
        ];
        let x = junit_xml(&r, 2.0);
        assert!(x.contains("tests=\"2\" failures=\"1\""));
        assert!(x.contains("name=\"a&lt;b\""));
        assert!(x.contains("message=\"x &gt; 1 &amp; &quot;y&quot;\""));
        assert!(!x.contains('\u{1b}'));
        assert_eq!(x.matches("<testcase ").count(), 2);
    }
}
