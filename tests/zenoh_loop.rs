//! The loop across Zenoh (loopback TCP): plant and controller each beside their own
//! `hilo-zenoh loop` gateway, in two local iceoryx2 sessions, as on two machines.
//! Needs the `hilo-zenoh` binary beside `hilo` (`cargo test --workspace` builds it;
//! alone: `cargo build -p hilo-zenoh` first).

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn gateway_bin() -> PathBuf {
    let p = Path::new(hilo()).with_file_name("hilo-zenoh");
    assert!(
        p.is_file(),
        "{} missing: cargo build -p hilo-zenoh",
        p.display()
    );
    p
}

/// A loopback endpoint on a port nobody listens on right now.
fn endpoint() -> String {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    format!("tcp/127.0.0.1:{}", l.local_addr().unwrap().port())
}

/// fl-pd for `secs` of simulated time (the torque deadline at `deadline` of the
/// period: the round trip across a network is longer than through shared memory), with the seed's [expect] checks and a
/// tracking bound for a run that short: a 2 s lockstep run over iceoryx2 ends at
/// joint RMS 1.3e-4 rad (the seed's 5e-5 needs the full 10 s); 5e-4 is ×4 of that,
/// and a loop that loses or scrambles torques ends far above it (no torque at all:
/// the arm falls, ~1 rad).
fn short_fl_pd(dir: &Path, secs: f64, deadline: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/fl-pd.toml")).unwrap();
    let body = text.split("[expect]").next().unwrap();
    let body = body.replace(
        "duration_s = 10.0",
        &format!("duration_s = {secs}\ndeadline_fraction = {deadline}"),
    );
    assert!(
        body.contains(&format!("duration_s = {secs}")),
        "fl-pd.toml changed shape"
    );
    let expect = "[expect]\n\"tracking.rms_joint_rad\" = \"<= 5e-4\"\nchecks = [\"rejected_torques == 0\", \"cycles == rate_hz * duration_s\"]\n";
    let p = dir.join("fl-pd-short.toml");
    std::fs::write(&p, format!("{body}{expect}")).unwrap();
    p
}

/// `hilo run SCENARIO --transport zenoh` with `extra` flags; the summary.
fn run_over_zenoh(tag: &str, deadline: f64, extra: &[&str]) -> (serde_json::Value, String) {
    gateway_bin();
    let dir = tmpdir(tag);
    let scen = short_fl_pd(&dir, 2.0, deadline).display().to_string();
    let summary = dir.join("summary.json").display().to_string();
    let (s, ep) = (session(tag), endpoint());
    let mut args = vec![
        "run",
        &scen,
        "--session",
        &s,
        "--transport",
        "zenoh",
        "--endpoint",
        &ep,
        "--headless",
        "--no-monitor",
        "--summary",
        &summary,
    ];
    args.extend(extra);
    let out = run(&args, Duration::from_secs(120));
    let text = describe(&out);
    assert!(out.status.success(), "{text}");
    remove_session_files(&s);
    remove_session_files(&format!("{s}-zc"));
    (common::summary(Path::new(&summary)), text)
}

fn assert_expectations_passed(v: &serde_json::Value, text: &str) {
    let ex = v["expectations"]
        .as_array()
        .expect("expectations in the summary");
    assert_eq!(
        ex.len(),
        3,
        "the scenario's [expect] was checked: {v}\n{text}"
    );
    assert!(ex.iter().all(|e| e["pass"] == true), "{v}\n{text}");
}

#[test]
fn a_lockstep_run_across_zenoh_passes_the_scenarios_expectations() {
    let (v, text) = run_over_zenoh("zlock", 0.5, &["--lockstep"]);
    assert_expectations_passed(&v, &text);
    assert_eq!(v["cycles"], 2000, "{v}");
    assert_eq!(v["fallback_cycles"], 0, "no cycle lost: {v}");
    assert_eq!(v["deadline_misses"], 0, "{v}");
    assert!(
        v["round_trip_ns"]["count"].as_u64() >= Some(1999),
        "measured on the plant's clock: {v}"
    );
    assert!(
        text.contains("hilo-zenoh loop (plant side): link up"),
        "{text}"
    );
}

/// In CI too: the debug Zenoh path keeps 1 kHz with the other tests of this file
/// running beside it and a release build in the background (load 2–3); it was left
/// out of the suite once when four builds at a time (load 15–22) made it miss.
#[test]
fn a_1khz_paced_run_across_zenoh_passes_the_tracking_bound() {
    let (v, text) = run_over_zenoh("zpaced", 0.9, &["--wait", "event"]);
    assert_expectations_passed(&v, &text);
    assert_eq!(v["rate_hz"], 1000.0, "{v}");
    assert!(!text.contains("lockstep"), "{text}");
}

/// A child whose stderr lines are collected as they come.
struct Watched {
    child: Child,
    lines: StderrLines,
}

impl Watched {
    fn start(mut cmd: Command) -> Watched {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .expect("start");
        let lines = StderrLines::collect(&mut child);
        Watched { child, lines }
    }
    fn has(&self, text: &str) -> bool {
        self.lines.has(text)
    }
    fn text(&self) -> String {
        self.lines.text()
    }
    fn wait_for(&self, text: &str, limit: Duration) {
        self.lines.wait_for(text, limit)
    }
    fn kill(&mut self) {
        kill_group(self.child.id());
        let _ = self.child.wait();
    }
}

use std::os::unix::process::CommandExt;

fn hilo_cmd(args: &[&str]) -> Command {
    let mut c = Command::new(hilo());
    c.args(args);
    c
}

/// The pids of `parent`'s children (from /proc).
fn children_of(parent: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid …: comm may hold spaces, so split after its ')'.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, r)| r.split_whitespace().nth(1)?.parse::<u32>().ok());
        if ppid == Some(parent) {
            out.push(pid);
        }
    }
    out
}

#[test]
fn a_cut_link_puts_the_plant_in_fallback_and_the_run_recovers_when_it_returns() {
    let gw = gateway_bin();
    let (sp, sc, ep) = (session("zcut-p"), session("zcut-c"), endpoint());
    let link = sp.clone();
    let dir = tmpdir("zcut");
    let report = dir.join("plant.json");
    let r = format!("--report={}", report.display());
    // 50 Hz with a 15 ms deadline: a loaded test machine's Zenoh round trip fits
    // (the link's speed is the bench's business), so fallback means the cut.
    let mut plant = Watched::start(hilo_cmd(&[
        "plant",
        "--session",
        &sp,
        "--rate",
        "50",
        "--deadline-us",
        "15000",
        "--duration",
        "8",
        "--transport",
        "zenoh",
        "--listen",
        &ep,
        "--link",
        &link,
        &r,
    ]));
    let mut ctl = Watched::start(hilo_cmd(&[
        "controller",
        "--session",
        &sc,
        "--wait-for-plant",
        "--transport",
        "zenoh",
        "--connect",
        &ep,
        "--link",
        &link,
    ]));
    plant.wait_for("(plant side): link up", Duration::from_secs(30));
    std::thread::sleep(Duration::from_millis(1500));
    assert!(!plant.has("the controller is gone"), "{}", plant.text());
    // Cut the link: kill the controller's gateway (its only child).
    let kids = children_of(ctl.child.id());
    assert_eq!(kids.len(), 1, "the controller runs one gateway: {kids:?}");
    unsafe { libc::kill(kids[0] as i32, libc::SIGKILL) };
    plant.wait_for("the controller is gone or stuck", Duration::from_secs(10));
    assert!(plant.has("plant: fallback at cycle"), "{}", plant.text());
    // The link returns: a new gateway beside the controller.
    let mut gw2 = Watched::start({
        let mut c = Command::new(&gw);
        c.args([
            "loop",
            "--role",
            "controller",
            "--session",
            &sc,
            "--link",
            &link,
            "--connect",
            &ep,
        ]);
        c
    });
    plant.wait_for("plant: a controller answers again", Duration::from_secs(15));
    let t = Instant::now();
    while plant.child.try_wait().unwrap().is_none() && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = plant.child.try_wait().unwrap();
    let text = plant.text();
    plant.kill();
    ctl.kill();
    gw2.kill();
    assert!(st.is_some_and(|s| s.success()), "{text}");
    assert!(
        text.contains("fallback ended"),
        "torques accepted again: {text}"
    );
    let v = summary(&report);
    let (cycles, answered) = (
        v["cycles"].as_u64().unwrap(),
        v["answered_cycles"].as_u64().unwrap(),
    );
    assert!(
        v["fallback_cycles"].as_u64().unwrap() >= 50,
        "≥ 1 s of fallback at 50 Hz: {v}"
    );
    assert!(answered > 0 && answered < cycles, "{v}");
    for s in [&sp, &sc] {
        remove_session_files(s);
    }
}

#[test]
fn a_second_controller_on_the_network_is_refused_and_the_plant_says_so() {
    gateway_bin();
    let (sp, ep) = (session("z2nd-p"), endpoint());
    let (sc1, sc2) = (session("z2nd-c1"), session("z2nd-c2"));
    let dir = tmpdir("z2nd");
    let report = dir.join("plant.json");
    let r = format!("--report={}", report.display());
    let link = sp.clone();
    // Lockstep: both controllers answer every state; the plant takes torques only from
    // the one whose handshake answer came first.
    let mut plant = Watched::start(hilo_cmd(&[
        "plant",
        "--session",
        &sp,
        "--lockstep",
        // Long enough (≈ 3 s of lockstep over Zenoh) for the second controller's gateway
        // to connect and answer under load: a 1 s run once ended before it did.
        "--duration",
        "5",
        "--transport",
        "zenoh",
        "--listen",
        &ep,
        "--link",
        &link,
        &r,
    ]));
    let ctl = |s: &str| {
        Watched::start(hilo_cmd(&[
            "controller",
            "--session",
            s,
            "--transport",
            "zenoh",
            "--connect",
            &ep,
            "--link",
            &link,
        ]))
    };
    let (mut c1, mut c2) = (ctl(&sc1), ctl(&sc2));
    let t = Instant::now();
    while plant.child.try_wait().unwrap().is_none() && t.elapsed() < Duration::from_secs(90) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = plant.child.try_wait().unwrap();
    let text = plant.text();
    for w in [&mut plant, &mut c1, &mut c2] {
        w.kill();
    }
    for s in [&sp, &sc1, &sc2] {
        remove_session_files(s);
    }
    assert!(st.is_some_and(|s| s.success()), "{text}");
    assert!(text.contains("plant: a second controller (id"), "{text}");
    let v = summary(&report);
    assert_eq!(
        v["answered_cycles"], v["cycles"],
        "one answer taken per cycle: {v}"
    );
    assert!(
        v["unbound_torques"].as_u64() > Some(0),
        "the other controller's torques were refused: {v}"
    );
    assert_eq!(v["rejected_torques"], 0, "{v}");
}
