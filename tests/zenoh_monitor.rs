//! Remote monitors over Zenoh on loopback: `hilo bridge zenoh` beside the loop,
//! `hilo monitor --zenoh` as the remote end. A remote recording of a lockstep run equals
//! a local one message for message; a monitor that joins late still gets the plant's
//! description; a bridge killed mid-run leaves the loop alone.
//!
//! The roles are started by hand (not `hilo run`, which claims its session for itself)
//! so the bridge and both monitors are subscribed before the plant's first cycle.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use monitor::recording::read_raw;

/// `hilo-zenoh` beside the test's `hilo` (what `hilo bridge` and `hilo monitor --zenoh`
/// run). `cargo test --workspace` builds it (its package has tests of its own); a test
/// run alone builds it here when it is missing (after changing it: `cargo build -p
/// hilo-zenoh` first).
fn build_zenoh() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let exe = Path::new(hilo()).with_file_name("hilo-zenoh");
        if exe.is_file() {
            return;
        }
        let out = Command::new(env!("CARGO"))
            .args(["build", "-p", "hilo-zenoh"])
            .current_dir(root())
            .output()
            .expect("run cargo");
        assert!(
            out.status.success(),
            "cargo build -p hilo-zenoh: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(exe.is_file(), "{} missing after the build", exe.display());
    });
}

/// A free loopback port for a bridge.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// Everything a test started, killed (by process group) when dropped.
#[derive(Default)]
struct Procs(Vec<Child>);

impl Procs {
    fn start(&mut self, args: &[&str]) -> usize {
        self.0.push(role(args));
        self.0.len() - 1
    }
    /// Wait until process `i` exits by itself; its stderr on failure or timeout.
    fn wait(&mut self, i: usize, timeout: Duration) -> (std::process::ExitStatus, String) {
        let t = Instant::now();
        loop {
            if let Some(st) = self.0[i].try_wait().unwrap() {
                let mut err = String::new();
                if let Some(mut e) = self.0[i].stderr.take() {
                    use std::io::Read;
                    let _ = e.read_to_string(&mut err);
                }
                return (st, err);
            }
            if t.elapsed() > timeout {
                kill_group(self.0[i].id());
                panic!("process {i} did not end within {timeout:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    fn kill(&mut self, i: usize) {
        kill_group(self.0[i].id());
        let _ = self.0[i].wait();
    }
}

impl Drop for Procs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            kill_group(c.id());
            let _ = c.wait();
        }
    }
}

fn wait_file(p: &Path, what: &str) {
    wait_until(what, Duration::from_secs(60), || p.exists());
}

struct Setup {
    s: String,
    dir: PathBuf,
    endpoint: String,
}

impl Setup {
    fn new(tag: &str) -> Setup {
        build_zenoh();
        Setup {
            s: session(tag),
            dir: tmpdir(tag),
            endpoint: format!("tcp/127.0.0.1:{}", free_port()),
        }
    }
    fn path(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }
    /// `hilo bridge zenoh` on this session, started and ready.
    fn bridge(&self, p: &mut Procs) -> usize {
        let ready = self.path("bridge.ready");
        let i = p.start(&[
            "bridge",
            "zenoh",
            "--session",
            &self.s,
            "--listen",
            &self.endpoint,
            "--ready-file",
            &ready,
        ]);
        wait_file(Path::new(&ready), "the bridge");
        i
    }
    /// `hilo monitor --zenoh … --headless --record NAME.mcap`, started and subscribed.
    fn remote_monitor(&self, p: &mut Procs, name: &str) -> usize {
        let ready = self.path(&format!("{name}.ready"));
        let i = p.start(&[
            "monitor",
            "--zenoh",
            &self.endpoint,
            "--headless",
            "--quiet",
            "--record",
            &self.path(&format!("{name}.mcap")),
            "--ready-file",
            &ready,
        ]);
        wait_file(Path::new(&ready), "the remote monitor");
        i
    }
    /// Controller and plant (`--report plant.json`) with the same options.
    fn run_loop(&self, p: &mut Procs, opts: &[&str]) -> usize {
        let mut c = vec!["controller", "--session", &self.s];
        c.extend_from_slice(opts);
        p.start(&c);
        let report = self.path("plant.json");
        let mut pl = vec!["plant", "--session", &self.s, "--report", &report];
        pl.extend_from_slice(opts);
        p.start(&pl)
    }
}

impl Drop for Setup {
    fn drop(&mut self) {
        remove_session_files(&self.s);
    }
}

/// Every message of a recording but the monitor's own (`/gap`), by channel, in order.
fn messages(path: &str) -> std::collections::BTreeMap<String, Vec<(u64, String)>> {
    let (raw, _) = read_raw(Path::new(path)).unwrap();
    let mut by = std::collections::BTreeMap::<String, Vec<(u64, String)>>::new();
    for m in raw {
        by.entry(m.topic)
            .or_default()
            .push((m.log_time, m.json.to_string()));
    }
    by
}

const LOCKSTEP: &[&str] = &["--lockstep", "--wait", "event", "--duration", "2"];

#[test]
fn a_remote_monitor_records_a_lockstep_run_as_a_local_one_does() {
    let t = Setup::new("zrec");
    let mut p = Procs::default();
    let local_ready = t.path("local.ready");
    let local = p.start(&[
        "monitor",
        "--session",
        &t.s,
        "--headless",
        "--quiet",
        "--record",
        &t.path("local.mcap"),
        "--ready-file",
        &local_ready,
    ]);
    wait_file(Path::new(&local_ready), "the local monitor");
    let bridge = t.bridge(&mut p);
    let remote = t.remote_monitor(&mut p, "remote");
    let plant = t.run_loop(&mut p, LOCKSTEP);
    let (st, err) = p.wait(plant, Duration::from_secs(120));
    assert!(st.success(), "plant: {err}");
    // Both monitors end by themselves on the plant's final state.
    for (m, name) in [(local, "local"), (remote, "remote")] {
        let (st, err) = p.wait(m, Duration::from_secs(30));
        assert!(st.success(), "{name} monitor: {err}");
    }
    p.kill(bridge);
    let (l, r) = (
        messages(&t.path("local.mcap")),
        messages(&t.path("remote.mcap")),
    );
    assert!(!l.contains_key("/gap"), "the local monitor lost samples");
    assert_eq!(l["/state"].len(), 2001, "2000 cycles and the final state");
    for topic in ["/state", "/torque", "/plant_info"] {
        assert_eq!(l.get(topic), r.get(topic), "{topic} differs");
    }
    // A telemetry sample's log time is its torque's when the monitor has that torque
    // at hand, else its own receipt time: compare the messages.
    let body = |m: &[(u64, String)]| m.iter().map(|(_, j)| j.clone()).collect::<Vec<_>>();
    assert_eq!(l["/telemetry"].len(), 2000);
    assert_eq!(
        body(&l["/telemetry"]),
        body(&r["/telemetry"]),
        "/telemetry differs"
    );
    // Stats (sent every few seconds): the remote monitor may leave before the last one
    // crosses, never with another one.
    let none = Vec::new();
    let (ls, rs) = (
        l.get("/stats").unwrap_or(&none),
        r.get("/stats").unwrap_or(&none),
    );
    assert!(ls.starts_with(rs), "/stats: {rs:?} vs {ls:?}");
    assert_eq!(r.get("/gap"), None);
    wait_until("the mirror's session gone", Duration::from_secs(5), || {
        mirror_sessions(p.0[remote].id()).is_empty()
    });
}

/// The /dev/shm files of a remote monitor's private session (`zmirror-<pid>`).
fn mirror_sessions(pid: u32) -> Vec<String> {
    session_leftovers(&format!("zmirror-{pid}"))
}

#[test]
fn a_late_remote_monitor_still_gets_the_plant_description() {
    let t = Setup::new("zlate");
    let mut p = Procs::default();
    let plant = t.run_loop(
        &mut p,
        &["--lockstep", "--wait", "event", "--duration", "600"],
    );
    // The bridge joins the running session (its plant_info has history 1), the remote
    // monitor a while later: it can only have the description from the bridge's query.
    std::thread::sleep(Duration::from_millis(1000));
    let bridge = t.bridge(&mut p);
    std::thread::sleep(Duration::from_millis(800));
    let remote = t.remote_monitor(&mut p, "late");
    std::thread::sleep(Duration::from_millis(500));
    // End the run (the plant sends its final state, which ends the monitor).
    unsafe { libc::kill(p.0[plant].id() as i32, libc::SIGINT) };
    let (st, err) = p.wait(plant, Duration::from_secs(60));
    assert!(st.success(), "plant: {err}");
    let (st, err) = p.wait(remote, Duration::from_secs(30));
    assert!(st.success(), "remote monitor: {err}");
    p.kill(bridge);
    let rec = monitor::recording::Recording::load(Path::new(&t.path("late.mcap"))).unwrap();
    let info = rec
        .plant_info
        .expect("the late monitor recorded plant_info");
    assert_eq!(info.robot, "planar4");
    let first = rec.states.first().expect("states came").seq;
    assert!(first > 0, "the monitor joined at cycle {first}: not late");
}

#[test]
fn killing_the_bridge_mid_run_leaves_the_loop_alone() {
    let t = Setup::new("zkill");
    let mut p = Procs::default();
    let bridge = t.bridge(&mut p);
    let remote = t.remote_monitor(&mut p, "killed");
    // A long lockstep run, ended below by SIGINT (the plant then sends its final state
    // and reports as usual): lockstep has no deadlines, so every cycle must be answered.
    let plant = t.run_loop(
        &mut p,
        &["--lockstep", "--wait", "event", "--duration", "600"],
    );
    let report = PathBuf::from(t.path("plant.json"));
    std::thread::sleep(Duration::from_millis(1000));
    p.kill(bridge);
    // The loop goes on without the bridge for a while.
    std::thread::sleep(Duration::from_millis(1000));
    assert!(
        p.0[plant].try_wait().unwrap().is_none(),
        "the plant ended early"
    );
    unsafe { libc::kill(p.0[plant].id() as i32, libc::SIGINT) };
    let (st, err) = p.wait(plant, Duration::from_secs(60));
    assert!(st.success(), "plant: {st:?} {err}");
    let r = summary(&report);
    let cycles = r["cycles"].as_u64().unwrap();
    assert!(cycles > 1000, "{r}");
    assert_eq!(r["answered_cycles"], cycles, "0 lost cycles: {r}");
    assert_eq!(r["fallback_cycles"], 0, "{r}");
    assert_eq!(r["deadline_misses"], 0, "{r}");
    assert_eq!(r["interrupted"], true, "{r}");
    // The remote monitor learns that its feed is gone: the mirror ends, and the
    // monitor reports the plant gone (as for a local plant that died).
    let (st, err) = p.wait(remote, Duration::from_secs(30));
    assert!(!st.success(), "{err}");
    assert!(err.contains("bridge") && err.contains("gone"), "{err}");
}
