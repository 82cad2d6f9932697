//! Helpers for integration tests that start real hilo processes.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub fn hilo() -> &'static str {
    env!("CARGO_BIN_EXE_hilo")
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A session name no other test (or test run) uses.
pub fn session(tag: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    format!("t-{tag}-{}-{}", std::process::id(), nanos % 100_000)
}

pub fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-test-{}", session(tag)));
    std::fs::create_dir_all(&d).unwrap();
    remove_at_exit(&d);
    d
}

/// Folders made by [`tmpdir`]; removed when the test binary exits (pass or fail) unless
/// `HILO_KEEP_TEST_DIRS` is set, so test runs do not pile up folders in /tmp.
static MADE: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn remove_at_exit(dir: &Path) {
    static HOOK: std::sync::Once = std::sync::Once::new();
    extern "C" fn remove_made() {
        if std::env::var_os("HILO_KEEP_TEST_DIRS").is_some() {
            return;
        }
        if let Ok(dirs) = MADE.lock() {
            for d in dirs.iter() {
                let _ = std::fs::remove_dir_all(d);
            }
        }
    }
    // SAFETY: registers a plain function with the C runtime's exit handlers; it only
    // touches a static and the file system.
    HOOK.call_once(|| unsafe {
        libc::atexit(remove_made);
    });
    if let Ok(mut dirs) = MADE.lock() {
        dirs.push(dir.to_path_buf());
    }
}

/// Start hilo in its own process group (so a test can kill everything it started).
pub fn spawn(args: &[&str]) -> Child {
    let mut cmd = Command::new(hilo());
    cmd.args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .stdin(Stdio::null());
    cmd.process_group(0);
    cmd.spawn().expect("start hilo")
}

/// Start one role (`plant`, `controller`, `monitor` …) in its own process group, stderr
/// captured, stdout discarded.
pub fn role(args: &[&str]) -> Child {
    Command::new(hilo())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .expect("start a hilo role")
}

/// Kill a process group started by [`spawn`].
pub fn kill_group(pgid: u32) {
    unsafe { libc::kill(-(pgid as i32), libc::SIGKILL) };
}

/// True if any process of the group is still alive.
pub fn group_alive(pgid: u32) -> bool {
    unsafe { libc::kill(-(pgid as i32), 0) == 0 }
}

/// Run hilo to completion with a timeout; the whole group is killed on timeout.
pub fn run(args: &[&str], timeout: Duration) -> Output {
    let mut child = spawn(args);
    let pgid = child.id();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > timeout {
            kill_group(pgid);
            let out = child.wait_with_output().unwrap();
            panic!(
                "hilo {args:?} timed out after {timeout:?}\nstdout:\n{}\nstderr:\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    // Nothing of this run may outlive it.
    std::thread::sleep(Duration::from_millis(50));
    if group_alive(pgid) {
        kill_group(pgid);
        panic!("hilo {args:?} left processes behind");
    }
    out
}

/// The run most tests make: `hilo run SCENARIO --session S --lockstep --headless
/// --no-monitor --summary SUMMARY`, within 120 s.
pub fn run_lockstep(scenario: &Path, session: &str, summary: &Path) -> Output {
    let (scenario, summary) = (
        scenario.display().to_string(),
        summary.display().to_string(),
    );
    run(
        &[
            "run",
            &scenario,
            "--session",
            session,
            "--lockstep",
            "--headless",
            "--no-monitor",
            "--summary",
            &summary,
        ],
        Duration::from_secs(120),
    )
}

pub fn summary(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("summary is valid JSON")
}

pub fn describe(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Files in /dev/shm of this session other than iceoryx2's per-prefix management
/// file (a finished session removes it; `tests/leftovers.rs` checks that).
pub fn session_shm_files(session: &str) -> Vec<String> {
    hilo_wire::session::session_files(session)
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.ends_with("global_mgmt"))
        .collect()
}

/// Remove what a finished test session leaves (the management file).
pub fn remove_session_files(session: &str) {
    hilo_wire::session::remove_session_files(session)
}

/// Everything of this session iceoryx2 keeps on the machine: its files in /dev/shm
/// (management file included) and under iceoryx2's folder in /tmp.
pub fn session_leftovers(session: &str) -> Vec<String> {
    let prefix = hilo_wire::session::file_prefix(session);
    let mut out = Vec::new();
    let mut walk = vec![PathBuf::from("/dev/shm"), PathBuf::from("/tmp/iceoryx2")];
    while let Some(dir) = walk.pop() {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() && p.starts_with("/tmp/iceoryx2") {
                walk.push(p.clone());
            }
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                out.push(p.display().to_string());
            }
        }
    }
    out.sort();
    out
}

/// Poll `f` every 2 ms until it holds; fail the test naming `what` after `timeout`.
pub fn wait_until(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let t = Instant::now();
    while !f() {
        assert!(t.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A child's stderr lines as they come, read by a thread of their own (so the pipe
/// never fills and blocks the child).
pub struct StderrLines(Arc<Mutex<Vec<String>>>);

impl StderrLines {
    /// Take `child`'s piped stderr.
    pub fn collect(child: &mut Child) -> StderrLines {
        let lines = Arc::new(Mutex::new(Vec::new()));
        let err = child.stderr.take().expect("stderr piped");
        let sink = lines.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(|l| l.ok()) {
                sink.lock().unwrap().push(l);
            }
        });
        StderrLines(lines)
    }
    pub fn has(&self, text: &str) -> bool {
        self.0.lock().unwrap().iter().any(|l| l.contains(text))
    }
    pub fn text(&self) -> String {
        self.0.lock().unwrap().join("\n")
    }
    /// Until a line holds `text`; fails the test with what came after `limit`.
    pub fn wait_for(&self, text: &str, limit: Duration) {
        let t = Instant::now();
        while !self.has(text) {
            assert!(
                t.elapsed() < limit,
                "no `{text}` within {limit:?}:\n{}",
                self.text()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
