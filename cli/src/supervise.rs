//! Child processes, supervised the one way `hilo run`, `hilo test`, `hilo soak` and
//! `hilo bench` all need: start (optionally in a process group of its own, always
//! dying with its parent), poll, wait with a timeout, stop (SIGTERM, a grace period,
//! SIGKILL), say how it ended in words, and read the report file it left.

use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use shared::error::{HiloError, Result};

/// How often supervisors look at their children.
const POLL: Duration = Duration::from_millis(10);

/// Where a child's stdout or stderr goes.
#[derive(Clone, Debug, Default)]
pub enum Sink {
    /// The supervisor's own stream.
    #[default]
    Inherit,
    /// Nowhere.
    Null,
    /// Captured by the supervisor ([`Proc::output`] reads it).
    Pipe,
    /// A file, created (truncated) at start.
    File(PathBuf),
}

/// What to start: `exe args…` under a name used in every message about it.
#[derive(Clone, Debug)]
pub struct Spec {
    pub name: String,
    pub exe: PathBuf,
    pub args: Vec<String>,
    pub stdout: Sink,
    pub stderr: Sink,
    /// Put the child in a process group of its own, so stopping it stops whatever it
    /// started too. Off for roles that must share the terminal's foreground group
    /// (the monitor's live view reads the keyboard).
    pub own_group: bool,
    /// The report file the child writes at exit, if any.
    pub report: Option<PathBuf>,
    /// Environment variables set for the child (on top of the inherited ones).
    pub env: Vec<(String, String)>,
}

impl Spec {
    pub fn new(name: impl Into<String>, exe: &Path, args: Vec<String>) -> Self {
        Spec {
            name: name.into(),
            exe: exe.to_path_buf(),
            args,
            stdout: Sink::Inherit,
            stderr: Sink::Inherit,
            own_group: true,
            report: None,
            env: Vec::new(),
        }
    }
    /// Both streams into one file (the bench's per-process logs).
    pub fn log_to(mut self, path: &Path) -> Self {
        self.stdout = Sink::File(path.to_path_buf());
        self.stderr = Sink::File(path.to_path_buf());
        self
    }
}

fn stdio(sink: &Sink, shared_file: &mut Option<File>) -> Result<Stdio> {
    Ok(match sink {
        Sink::Inherit => Stdio::inherit(),
        Sink::Null => Stdio::null(),
        Sink::Pipe => Stdio::piped(),
        Sink::File(p) => {
            // stdout and stderr to the same path share one file (and its offset).
            let f = match shared_file.take() {
                Some(f) => f,
                None => File::create(p).map_err(|e| HiloError::file(p, "cannot create", e))?,
            };
            *shared_file = Some(
                f.try_clone()
                    .map_err(|e| HiloError::file(p, "cannot open", e))?,
            );
            Stdio::from(f)
        }
    })
}

/// A started child and, once seen, how it ended.
#[derive(Debug)]
pub struct Proc {
    pub name: String,
    pub child: Child,
    pub status: Option<ExitStatus>,
    pub report: Option<PathBuf>,
    own_group: bool,
}

impl Proc {
    /// Start `spec`. The child gets SIGTERM if this process dies, so no child outlives
    /// a killed supervisor.
    pub fn start(spec: &Spec) -> Result<Proc> {
        let mut cmd = Command::new(&spec.exe);
        cmd.args(&spec.args).stdin(Stdio::null());
        cmd.envs(spec.env.iter().map(|(k, v)| (k, v)));
        let mut file = None;
        cmd.stdout(stdio(&spec.stdout, &mut file)?);
        if !matches!((&spec.stdout, &spec.stderr), (Sink::File(a), Sink::File(b)) if a == b) {
            file = None;
        }
        cmd.stderr(stdio(&spec.stderr, &mut file)?);
        if spec.own_group {
            cmd.process_group(0);
        }
        // SAFETY: prctl is async-signal-safe; it only asks the kernel to SIGTERM the
        // child when its parent dies.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let child = cmd.spawn().map_err(|source| HiloError::Spawn {
            role: spec.name.clone(),
            source,
        })?;
        Ok(Proc {
            name: spec.name.clone(),
            child,
            status: None,
            report: spec.report.clone(),
            own_group: spec.own_group,
        })
    }

    pub fn running(&self) -> bool {
        self.status.is_none()
    }

    /// Look once whether it ended; returns the status once it has.
    pub fn poll(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            if let Ok(Some(s)) = self.child.try_wait() {
                self.status = Some(s);
            }
        }
        self.status
    }

    /// Send `sig` to the child (its whole group if it has one). A reaped child is left
    /// alone: its pid may belong to someone else by now.
    pub fn signal(&self, sig: i32) {
        if self.status.is_some() {
            return;
        }
        let pid = self.child.id() as i32;
        let target = if self.own_group { -pid } else { pid };
        // SAFETY: kill on our own, not yet reaped child (or its group).
        unsafe { libc::kill(target, sig) };
    }

    /// Whether it ended with exit code 0.
    pub fn succeeded(&self) -> bool {
        self.status.is_some_and(|s| s.success())
    }

    /// Its report file, parsed; a one-line reason when it is missing or unreadable.
    pub fn read_report<T: serde::de::DeserializeOwned>(&self) -> std::result::Result<T, String> {
        match &self.report {
            Some(p) => read_json(p),
            None => Err(format!("{} writes no report", self.name)),
        }
    }

    /// Wait until it ends or `timeout` passes; then stop it (SIGTERM, `grace`,
    /// SIGKILL) and collect its captured output. `None` status means it timed out.
    pub fn finish(mut self, timeout: Duration, grace: Duration) -> Finished {
        // Drain the pipes while waiting: a child that fills one would block forever.
        let stdout = self.child.stdout.take().map(drain);
        let stderr = self.child.stderr.take().map(drain);
        let timed_out = !wait_all(std::slice::from_mut(&mut self), Instant::now() + timeout);
        stop_all(std::slice::from_mut(&mut self), grace);
        let text = |h: Option<std::thread::JoinHandle<String>>| {
            h.and_then(|h| h.join().ok()).unwrap_or_default()
        };
        Finished {
            status: if timed_out { None } else { self.status },
            stdout: text(stdout),
            stderr: text(stderr),
        }
    }
}

fn drain(mut r: impl std::io::Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut buf = Vec::new();
        let _ = r.read_to_end(&mut buf);
        String::from_utf8_lossy(&buf).into_owned()
    })
}

/// A child that ran to its end (or was stopped at its timeout).
#[derive(Debug)]
pub struct Finished {
    /// `None` if it was stopped at the timeout.
    pub status: Option<ExitStatus>,
    pub stdout: String,
    pub stderr: String,
}

/// Parse a JSON report file; the error names the file.
pub fn read_json<T: serde::de::DeserializeOwned>(p: &Path) -> std::result::Result<T, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// How a process ended, as the end of a sentence: `exited with code 1`,
/// `was killed by signal 9 (SIGKILL)`.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("was killed by signal {s} ({})", signal_name(s)),
        _ => "ended".into(),
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        _ => "signal",
    }
}

pub fn poll_all(procs: &mut [Proc]) {
    for p in procs.iter_mut() {
        p.poll();
    }
}

/// Poll until every child has ended or `deadline` passes; true if all ended.
pub fn wait_all(procs: &mut [Proc], deadline: Instant) -> bool {
    loop {
        poll_all(procs);
        if procs.iter().all(|p| !p.running()) {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(POLL);
    }
}

/// SIGTERM the children still running, wait up to `grace`, then SIGKILL and reap.
pub fn stop_all(procs: &mut [Proc], grace: Duration) {
    for p in procs.iter() {
        p.signal(libc::SIGTERM);
    }
    if wait_all(procs, Instant::now() + grace) {
        return;
    }
    for p in procs.iter_mut() {
        if p.running() {
            p.signal(libc::SIGKILL);
            p.status = p.child.wait().ok();
        }
    }
}

/// Wait for `procs[main]` to end, for `timeout`, for a stop request, or for any child
/// to fail; give the rest `grace` to end on their own, then stop them. Returns why the
/// group failed, if it did (the bench's cells and baselines).
pub fn supervise(
    procs: &mut [Proc],
    main: usize,
    timeout: Duration,
    grace: Duration,
) -> Option<String> {
    let failure = watch(procs, main, timeout);
    wait_all(procs, Instant::now() + grace);
    stop_all(procs, Duration::from_secs(2));
    failure
}

fn watch(procs: &mut [Proc], main: usize, timeout: Duration) -> Option<String> {
    let t0 = Instant::now();
    loop {
        std::thread::sleep(POLL);
        poll_all(procs);
        if let Some(s) = procs[main].status {
            return (!s.success()).then(|| format!("{} {}", procs[main].name, describe(&s)));
        }
        if let Some(p) = procs.iter().find(|p| p.status.is_some() && !p.succeeded()) {
            let s = p.status.expect("checked");
            return Some(format!("{} {}", p.name, describe(&s)));
        }
        if t0.elapsed() > timeout {
            return Some(format!(
                "timed out after {:.0} s ({} still running)",
                timeout.as_secs_f64(),
                procs[main].name
            ));
        }
        if shared::signals::stop_requested() {
            return Some("interrupted".into());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> Spec {
        let mut s = Spec::new("sh", Path::new("/bin/sh"), vec!["-c".into(), script.into()]);
        s.stdout = Sink::Pipe;
        s.stderr = Sink::Pipe;
        s
    }

    #[test]
    fn finish_collects_status_and_output() {
        let p = Proc::start(&sh("echo out; echo err >&2; exit 3")).unwrap();
        let f = p.finish(Duration::from_secs(10), Duration::from_secs(1));
        assert_eq!(f.status.and_then(|s| s.code()), Some(3));
        assert_eq!(f.stdout, "out\n");
        assert_eq!(f.stderr, "err\n");
    }

    #[test]
    fn a_timeout_stops_the_whole_group() {
        // The shell starts a grandchild; stopping the group must end both.
        let p = Proc::start(&sh("sleep 30 & sleep 30; wait")).unwrap();
        let pgid = p.child.id() as i32;
        let t = Instant::now();
        let f = p.finish(Duration::from_millis(200), Duration::from_secs(1));
        assert!(f.status.is_none(), "timed out, so no status");
        assert!(t.elapsed() < Duration::from_secs(5));
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(
            live_members(pgid),
            0,
            "the grandchild survived its group's stop"
        );
    }

    /// Processes of group `pgid` that still run (zombies waiting for a reaper that is
    /// not us do not count).
    fn live_members(pgid: i32) -> usize {
        let Ok(rd) = std::fs::read_dir("/proc") else {
            return 0;
        };
        rd.flatten()
            .filter_map(|e| std::fs::read_to_string(e.path().join("stat")).ok())
            .filter(|stat| {
                let Some(close) = stat.rfind(')') else {
                    return false;
                };
                // After the command: state, ppid, pgrp.
                let f: Vec<&str> = stat[close + 2..].split_whitespace().collect();
                f.len() > 2 && f[0] != "Z" && f[2] == pgid.to_string()
            })
            .count()
    }

    #[test]
    fn supervise_names_the_child_that_failed_first() {
        let mut procs = vec![
            Proc::start(&sh("sleep 30")).unwrap(),
            Proc::start(&Spec {
                name: "quitter".into(),
                ..sh("exit 7")
            })
            .unwrap(),
        ];
        let why = supervise(&mut procs, 0, Duration::from_secs(20), Duration::ZERO);
        assert_eq!(why.as_deref(), Some("quitter exited with code 7"));
        assert!(procs.iter().all(|p| !p.running()), "everyone was stopped");
    }

    #[test]
    fn describe_says_how_it_ended() {
        let s = ExitStatus::from_raw(libc::SIGKILL);
        assert_eq!(describe(&s), "was killed by signal 9 (SIGKILL)");
        assert_eq!(
            describe(&ExitStatus::from_raw(1 << 8)),
            "exited with code 1"
        );
    }

    #[test]
    fn a_missing_report_is_a_one_line_reason() {
        let mut s = sh("true");
        s.report = Some(PathBuf::from("/nonexistent/hilo/report.json"));
        let mut p = Proc::start(&s).unwrap();
        let _ = p.child.wait();
        let e = p.read_report::<serde_json::Value>().unwrap_err();
        assert!(e.starts_with("/nonexistent/hilo/report.json: "), "{e}");
        assert!(!e.contains('\n'));
    }
}
