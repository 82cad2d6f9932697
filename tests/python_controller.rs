//! The Python package (`python/`, module `hilo`) against hilo's Rust plant: the same
//! layouts and service settings, every lockstep cycle answered by
//! `examples/python/pd_gravity.py`, a wrong structure refused with the service and
//! the type named, and a killed Python controller survived by the plant and replaced.
//!
//! The tests need a Python with the package installed, named by `HILO_PYTHON`
//! (scripts/test.sh creates `.venv` and sets it); without it they print a note and pass.

mod common;
use common::*;

use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hilo_wire::messages::{flags, PlantInfoMsg, StateMsg, TelemetryMsg, TorqueMsg};
use hilo_wire::session::{self, Session};
use hilo_wire::telemetry::TelemetryHead;
use iceoryx2::prelude::PortFactory;
use iceoryx2::service::static_config::message_type_details::TypeVariant;
use shared::report::{ControllerReport, PlantReport, RunSummary};

/// The set point pd_gravity.py holds.
const Q_DES: [f64; 4] = [0.55, 0.85, 0.75, 1.0];

fn python() -> Option<String> {
    match std::env::var("HILO_PYTHON") {
        Ok(p) if !p.is_empty() => Some(p),
        _ => {
            eprintln!("note: HILO_PYTHON is not set: Python controller test skipped (scripts/test.sh sets it)");
            None
        }
    }
}

/// A process group that is killed when the guard goes (whatever the test did).
struct Group(Option<Child>);

impl Group {
    fn child(&mut self) -> &mut Child {
        self.0.as_mut().expect("running")
    }
    fn kill(&mut self) {
        if let Some(c) = &self.0 {
            kill_group(c.id());
        }
    }
    /// Wait (up to `timeout`, then kill) and return the output.
    fn finish(mut self, timeout: Duration) -> Output {
        let t = Instant::now();
        while self.child().try_wait().unwrap().is_none() {
            if t.elapsed() > timeout {
                self.kill();
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        self.0.take().unwrap().wait_with_output().unwrap()
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            kill_group(c.id());
            let _ = c.wait();
        }
    }
}

/// Start `cmd` in its own process group; stderr to `stderr_to` when given (a plant
/// that logs a lot must never block on a full pipe), else piped.
fn start(mut cmd: Command, stderr_to: Option<&std::path::Path>) -> Group {
    let err = match stderr_to {
        Some(p) => Stdio::from(std::fs::File::create(p).unwrap()),
        None => Stdio::piped(),
    };
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(err)
        .process_group(0);
    Group(Some(cmd.spawn().expect("start a process")))
}

fn py_controller(py: &str, args: &[&str]) -> Group {
    let mut c = Command::new(py);
    c.arg(root().join("examples/python/pd_gravity.py"))
        .args(args);
    start(c, None)
}

/// A plant whose stderr goes to `log`.
fn plant(args: &[&str], log: &std::path::Path) -> Group {
    let mut c = Command::new(hilo());
    c.arg("plant").args(args);
    start(c, Some(log))
}

/// scenarios/python-pd.toml as the plant reads it: the `command` line is for
/// the launcher, not part of the plant's scenario.
fn plant_scenario(dir: &std::path::Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/python-pd.toml")).unwrap();
    let plant_text: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("command"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(
        text.len(),
        plant_text.len(),
        "the scenario names its command"
    );
    let p = dir.join("python-pd.toml");
    std::fs::write(&p, plant_text).unwrap();
    p
}

fn read<T: serde::de::DeserializeOwned>(p: &std::path::Path) -> T {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn python_layouts_and_service_settings_are_hilo_wires() {
    let Some(py) = python() else { return };
    let out = Command::new(&py)
        .args(["-m", "hilo", "layout"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ty = |name: &str| &v["types"][name];
    use std::mem::{align_of, offset_of, size_of};
    for (name, size, align) in [
        (
            "hilo::State/v3",
            size_of::<StateMsg>(),
            align_of::<StateMsg>(),
        ),
        (
            "hilo::Torque/v2",
            size_of::<TorqueMsg>(),
            align_of::<TorqueMsg>(),
        ),
        (
            "hilo::Telemetry/v3",
            size_of::<TelemetryMsg>(),
            align_of::<TelemetryMsg>(),
        ),
        (
            "hilo::TelemetryHead/v4",
            size_of::<TelemetryHead>(),
            align_of::<TelemetryHead>(),
        ),
        (
            "hilo::PlantInfo/v2",
            size_of::<PlantInfoMsg>(),
            align_of::<PlantInfoMsg>(),
        ),
    ] {
        assert_eq!(ty(name)["size"], size, "{name}");
        assert_eq!(ty(name)["align"], align, "{name}");
    }
    let offset = |name: &str, field: &str| -> u64 {
        ty(name)["fields"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f[0] == field)
            .unwrap_or_else(|| panic!("{name}: no field {field}"))[1]
            .as_u64()
            .unwrap()
    };
    macro_rules! same_offsets {
        ($t:ty, $name:expr, [$($f:ident),*]) => {
            $(assert_eq!(offset($name, stringify!($f)), offset_of!($t, $f) as u64, "{}.{}", $name, stringify!($f));)*
        };
    }
    same_offsets!(
        StateMsg,
        "hilo::State/v3",
        [
            seq,
            run_id,
            t_sim,
            t_tick_ns,
            t_pub_ns,
            prev_round_trip_ns,
            n_joints,
            flags,
            f_ext,
            q,
            qd,
            tau_applied
        ]
    );
    same_offsets!(
        TorqueMsg,
        "hilo::Torque/v2",
        [
            seq,
            run_id,
            t_state_pub_ns,
            t_recv_ns,
            t_compute_start_ns,
            t_compute_end_ns,
            controller_id,
            n_joints,
            tau
        ]
    );
    same_offsets!(
        TelemetryMsg,
        "hilo::Telemetry/v3",
        [
            seq,
            t_sim,
            n_theta,
            task_dim,
            n_joints,
            theta_hat_dot_norm,
            manipulability,
            compute_ns,
            x,
            x_des,
            task_err,
            q_des,
            joint_err,
            theta_hat,
            x_m,
            param_rev,
            n_params,
            param_seq,
            params
        ]
    );
    same_offsets!(
        TelemetryHead,
        "hilo::TelemetryHead/v4",
        [
            seq,
            t_sim,
            n_theta,
            task_dim,
            n_joints,
            n_params,
            theta_hat_dot_norm,
            manipulability,
            compute_ns,
            x,
            x_des,
            task_err,
            x_m,
            param_rev,
            _reserved,
            param_seq
        ]
    );
    same_offsets!(
        PlantInfoMsg,
        "hilo::PlantInfo/v2",
        [
            run_id,
            start_ns,
            robot,
            scenario,
            n_theta,
            task_dim,
            n_joints,
            substeps,
            lockstep,
            rate_hz,
            dt,
            planned_cycles,
            theta
        ]
    );

    // The settings: what hilo-wire creates, read back from the services' static config.
    let s = v["settings"].clone();
    assert_eq!(s["prefix_of_s"], "hilo_s_");
    assert_eq!(s["state_service_of_s"], session::service_name("s", "state"));
    let name = session("py-layout");
    let sess = Session::join(&name, "test").unwrap();
    macro_rules! same_settings {
        ($leaf:expr, $svc:expr, $t:ty) => {{
            let f = $svc.unwrap();
            let c = f.static_config();
            let p = &s["pubsub"][$leaf];
            // SAFETY: type_name only returns a static string.
            let tn = unsafe { <$t as iceoryx2::prelude::ZeroCopySend>::type_name() };
            assert_eq!(p["type_name"], tn, "{}", $leaf);
            assert_eq!(p["max_publishers"], c.max_publishers(), "{}", $leaf);
            assert_eq!(p["max_subscribers"], c.max_subscribers(), "{}", $leaf);
            assert_eq!(p["max_nodes"], c.max_nodes(), "{}", $leaf);
            assert_eq!(p["history_size"], c.history_size(), "{}", $leaf);
            assert_eq!(
                p["subscriber_max_buffer_size"],
                c.subscriber_max_buffer_size(),
                "{}",
                $leaf
            );
            assert_eq!(
                p["subscriber_max_borrowed_samples"],
                c.subscriber_max_borrowed_samples(),
                "{}",
                $leaf
            );
            assert_eq!(p["safe_overflow"], c.has_safe_overflow(), "{}", $leaf);
        }};
    }
    same_settings!("state", sess.state(), StateMsg);
    same_settings!("torque", sess.torque(), TorqueMsg);
    // Telemetry: the header's type; the payload a slice of f64 (what iceoryx2 names it).
    same_settings!("telemetry", sess.telemetry(), TelemetryHead);
    assert_eq!(s["pubsub"]["telemetry"]["payload"], "f64 slice");
    assert_eq!(s["pubsub"]["state"]["payload"], "type");
    let tel = sess.telemetry().unwrap();
    let details = tel.static_config().message_type_details();
    assert_eq!(details.payload.type_name().to_string(), "f64");
    assert!(matches!(details.payload.variant(), TypeVariant::Dynamic));
    assert_eq!(
        details.user_header.type_name().to_string(),
        "hilo::TelemetryHead/v4"
    );
    same_settings!("plant_info", sess.plant_info(), PlantInfoMsg);
    for ev in [sess.state_event().unwrap(), sess.torque_event().unwrap()] {
        let c = ev.static_config();
        assert_eq!(s["event"]["max_notifiers"], c.max_notifiers());
        assert_eq!(s["event"]["max_listeners"], c.max_listeners());
        assert_eq!(s["event"]["max_nodes"], c.max_nodes());
    }
    drop(sess);
    remove_session_files(&name);
}

/// One lockstep run of the scenario's plant against pd_gravity.py with `extra` args.
fn lockstep_run(py: &str, tag: &str, extra: &[&str]) -> (PlantReport, ControllerReport, PathBuf) {
    let dir = tmpdir(tag);
    let scen = plant_scenario(&dir);
    let s = session(tag);
    let (pr, cr) = (dir.join("plant.json"), dir.join("controller.json"));
    let (pr_s, cr_s) = (
        format!("--report={}", pr.display()),
        format!("--report={}", cr.display()),
    );
    let log = dir.join("plant.log");
    let p = plant(
        &[scen.to_str().unwrap(), "--lockstep", "--session", &s, &pr_s],
        &log,
    );
    let mut args = vec!["--session", &s, "--lockstep", &cr_s];
    args.extend_from_slice(extra);
    let c = py_controller(py, &args);
    let po = p.finish(Duration::from_secs(120));
    let co = c.finish(Duration::from_secs(10));
    let plant_log = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(po.status.success(), "plant: {}{plant_log}", text(&po));
    assert!(
        co.status.success(),
        "python controller: {}\nplant: {plant_log}",
        text(&co)
    );
    remove_session_files(&s);
    (read(&pr), read(&cr), scen)
}

/// The summary `hilo run` would assemble from the two reports, judged by the
/// scenario's own [expect] table; returns the failed expectations.
fn failed_expectations(
    scen: &std::path::Path,
    plant: &PlantReport,
    ctl: &ControllerReport,
) -> Vec<String> {
    let sc = shared::scenario::Scenario::load(Some(scen)).unwrap();
    assert!(!sc.expect.is_empty(), "the scenario has an [expect] table");
    let summary = RunSummary {
        scenario: sc.name.clone(),
        duration_s: sc.run.duration_s,
        plant: plant
            .clone()
            .for_summary(plant.wall_s, false, ctl.compute_ns),
        tracking: ctl.tracking.clone(),
        ..Default::default()
    };
    let v = serde_json::to_value(&summary).unwrap();
    sc.expect
        .iter()
        .map(|e| e.check(&v))
        .filter(|o| !o.pass)
        .map(|o| format!("{} (measured {:?})", o.expectation, o.measured))
        .collect()
}

#[test]
fn pd_gravity_answers_every_lockstep_cycle_and_meets_the_scenario_while_plain_pd_fails_it() {
    let Some(py) = python() else { return };
    let (plant, ctl, scen) = lockstep_run(&py, "py-pd", &[]);
    let cycles = 5000; // 5 s at 1 kHz
    assert_eq!(plant.cycles, cycles, "{plant:?}");
    assert_eq!(
        plant.answered_cycles, cycles,
        "every cycle answered: {plant:?}"
    );
    assert_eq!(plant.rejected_torques, 0, "{plant:?}");
    assert_eq!(plant.fallback_cycles, 0, "{plant:?}");
    assert_eq!(ctl.cycles, cycles, "{ctl:?}");
    assert!(
        ctl.compute_ns.count == cycles && ctl.compute_ns.p50 > 0,
        "{ctl:?}"
    );
    // The plant's own final state: at the set point.
    for (q, qd) in plant.final_q.iter().zip(Q_DES) {
        assert!(
            (q - qd).abs() < 1e-4,
            "final q {:?} vs {Q_DES:?}",
            plant.final_q
        );
    }
    assert!(ctl.tracking.rms_joint_rad < 1e-4, "{:?}", ctl.tracking);
    let failed = failed_expectations(&scen, &plant, &ctl);
    assert!(failed.is_empty(), "PD + gravity misses: {failed:?}");

    // The worse law: without G it settles away from q_d and fails the table.
    let (plant, ctl, scen) = lockstep_run(&py, "py-pd-nog", &["--no-gravity"]);
    assert_eq!(plant.answered_cycles, cycles, "{plant:?}");
    assert!(ctl.tracking.rms_joint_rad > 1e-2, "{:?}", ctl.tracking);
    let failed = failed_expectations(&scen, &plant, &ctl);
    assert!(
        failed.iter().any(|f| f.contains("tracking.rms_joint_rad")),
        "plain PD must fail the tracking bound: {failed:?}"
    );
}

/// `hilo run` with a command controller that writes no report (pd_gravity.py with
/// `HILO_REPORT` removed from its environment): the run does not fail for it, the
/// figures only the controller knows are absent (null), and an `[expect]` table of the
/// plant's figures passes.
#[test]
fn a_command_controller_without_a_report_is_judged_on_the_plants_figures() {
    let Some(py) = python() else { return };
    let dir = tmpdir("py-norep");
    let text = std::fs::read_to_string(root().join("scenarios/python-pd.toml")).unwrap();
    let script = root().join("examples/python/pd_gravity.py");
    let line = r#"command = ["../examples/python/pd_gravity.py", "--omega", "10"]"#;
    assert!(text.contains(line), "scenario's command line changed");
    let cmd = format!(
        r#"command = ["env", "-u", "HILO_REPORT", "{py}", "{}", "--omega", "10"]"#,
        script.display()
    );
    let (head, _) = text.split_once("[expect]").unwrap();
    let text = head.replace(line, &cmd).replace("duration_s = 5.0", "duration_s = 1.0")
        + "[expect]\nchecks = [\"rejected_torques == 0\", \"cycles == rate_hz * duration_s\", \"round_trip_ns.p99 > 0\"]\n";
    let scen = dir.join("norep.toml");
    std::fs::write(&scen, text).unwrap();
    let (s, sum) = (session("py-norep"), dir.join("summary.json"));
    let out = run_lockstep(&scen, &s, &sum);
    assert!(out.status.success(), "{}", describe(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("wrote no report"),
        "{}",
        describe(&out)
    );
    let j = summary(&sum);
    assert_eq!(j["cycles"], 1000, "{j}");
    assert_eq!(j["rejected_torques"], 0, "{j}");
    assert!(
        j["tracking"]["rms_joint_rad"].is_null(),
        "absent, not 0: {j}"
    );
    assert!(j["cpu"]["controller_pct"].is_null(), "{j}");
    let passed: Vec<bool> = j["expectations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pass"].as_bool().unwrap())
        .collect();
    assert_eq!(passed, [true, true, true], "{j}");
    remove_session_files(&s);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Python that opens `hilo/<session>/state` with a mis-declared State structure.
const WRONG: &str = r#"
import ctypes, sys
import hilo
from hilo.messages import _u32, _u64, _f64
session, kind = sys.argv[1], sys.argv[2]
fields = list(hilo.StateMsg._fields_)
if kind == "order":    # n_joints and flags swapped: same size, iceoryx2 cannot tell
    i = [f[0] for f in fields].index("n_joints")
    fields[i], fields[i + 1] = fields[i + 1], fields[i]
else:                  # 12 joints instead of 16: another size
    fields = fields[:9] + [(n, _f64 * 12) for n in ("q", "qd", "tau_applied")]
Wrong = type("WrongState", (ctypes.Structure,), {"_fields_": fields, "type_name": staticmethod(lambda: "hilo::State/v3")})
try:
    hilo.Session(session, "test-wrong").pubsub("state", Wrong, check=(kind != "size-unchecked"))
except (hilo.HiloError, hilo.LayoutError) as e:
    print(f"refused: {e}", file=sys.stderr)
    sys.exit(1)
print("opened", file=sys.stderr)
"#;

#[test]
fn a_state_structure_with_a_wrong_field_order_or_size_is_refused_naming_service_and_type() {
    let Some(py) = python() else { return };
    let s = session("py-wrong");
    // The service as hilo creates it (the plant would).
    let sess = Session::join(&s, "test").unwrap();
    let _state = sess.state().unwrap();
    let service = format!("service `hilo/{s}/state`");
    for (kind, why) in [
        (
            "order",
            "field `flags` at offset 48 (4 bytes), the Rust layout has `n_joints` at offset 48",
        ),
        (
            "size",
            "368 bytes, alignment 8; the Rust layout is 464 bytes",
        ),
        // With the package's check skipped, iceoryx2's own (name, size, alignment) refuses it.
        (
            "size-unchecked",
            "incompatible message type: this process speaks `hilo::State/v3` (368 bytes)",
        ),
    ] {
        let out = Command::new(&py)
            .args(["-c", WRONG, &s, kind])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{kind}: {}", text(&out));
        let line = err
            .lines()
            .find(|l| l.starts_with("refused: "))
            .unwrap_or_else(|| panic!("{kind}: {err}"));
        assert!(line.contains(&service), "{kind}: names the service: {line}");
        assert!(
            line.contains("hilo::State/v3"),
            "{kind}: names the type: {line}"
        );
        assert!(line.contains(why), "{kind}: says why: {line}");
    }
    drop(_state);
    drop(sess);
    remove_session_files(&s);
}

#[derive(Default)]
struct Seen {
    states: Vec<(u64, u32, [f64; 4])>,         // (seq, flags, q)
    torques: Vec<(u64, u64)>,                  // (seq, controller_id)
    telemetry: Vec<(u64, Vec<f64>, Vec<f64>)>, // (seq, q_des, joint_err)
}

fn observer(
    s: String,
    stop: Arc<AtomicBool>,
    seen: Arc<Mutex<Seen>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let sess = Session::join(&s, "test-observer").unwrap();
        let st = session::subscriber(&sess.state().unwrap(), "state", 1024).unwrap();
        let tq = session::subscriber(&sess.torque().unwrap(), "torque", 1024).unwrap();
        let tl = session::subscriber(&sess.telemetry().unwrap(), "telemetry", 1024).unwrap();
        let mut t = TelemetryMsg::zeroed();
        while !stop.load(Ordering::Relaxed) {
            {
                let mut g = seen.lock().unwrap_or_else(|e| e.into_inner());
                while let Ok(Some(x)) = st.receive() {
                    g.states
                        .push((x.seq, x.flags, [x.q[0], x.q[1], x.q[2], x.q[3]]));
                }
                while let Ok(Some(x)) = tq.receive() {
                    g.torques.push((x.seq, x.controller_id));
                }
                while let Ok(true) = session::receive_telemetry(&tl, &mut t) {
                    g.telemetry
                        .push((t.seq, t.q_des().to_vec(), t.joint_err().to_vec()));
                }
            }
            std::thread::sleep(Duration::from_micros(500));
        }
    })
}

/// pd_gravity.py's telemetry (a header and a slice, sent by `hilo.serve`) reads back in
/// Rust as what it sent: 4 joints, q_des the set point, and joint_err = q_des − q of the
/// state of the same seq (a slice packed in another order or length fails this).
fn python_telemetry_is_packed_as_rust_reads_it(g: &Seen) {
    assert!(
        g.telemetry.len() >= 100,
        "telemetry samples: {}",
        g.telemetry.len()
    );
    let q_of: std::collections::HashMap<u64, [f64; 4]> =
        g.states.iter().map(|s| (s.0, s.2)).collect();
    let mut compared = 0;
    for (seq, q_des, err) in &g.telemetry {
        assert_eq!((q_des.len(), err.len()), (4, 4), "seq {seq}");
        assert_eq!(q_des, &g.telemetry[0].1, "a constant set point");
        if let Some(q) = q_of.get(seq) {
            for i in 0..4 {
                assert!(
                    (err[i] - (q_des[i] - q[i])).abs() < 1e-12,
                    "seq {seq} joint {i}"
                );
            }
            compared += 1;
        }
    }
    assert!(compared >= 50, "telemetry matched to states: {compared}");
}

#[test]
fn a_killed_python_controller_is_survived_by_the_plant_and_a_restarted_one_takes_over() {
    let Some(py) = python() else { return };
    let dir = tmpdir("py-restart");
    let scen = plant_scenario(&dir);
    let s = session("py-restart");
    let report = dir.join("plant.json");
    let report_s = format!("--report={}", report.display());
    // Paced (1 kHz): a silent controller's cycles go to the fallback, the clock runs on.
    let log = dir.join("plant.log");
    let mut p = plant(
        &[
            scen.to_str().unwrap(),
            "--session",
            &s,
            "--duration",
            "120",
            &report_s,
        ],
        &log,
    );
    let stop = Arc::new(AtomicBool::new(false));
    let seen = Arc::new(Mutex::new(Seen::default()));
    let obs = observer(s.clone(), stop.clone(), seen.clone());
    let answers_of = |id: u64| {
        seen.lock()
            .unwrap()
            .torques
            .iter()
            .filter(|t| t.1 == id)
            .count()
    };

    let mut first = py_controller(&py, &["--session", &s]);
    wait_until(
        "the first controller's answers",
        Duration::from_secs(30),
        || seen.lock().unwrap().torques.len() >= 500,
    );
    let id1 = seen.lock().unwrap().torques[0].1;
    python_telemetry_is_packed_as_rust_reads_it(&seen.lock().unwrap());
    first.kill();
    let _ = first.child().wait();
    std::thread::sleep(Duration::from_millis(50));
    let last_seq = seen
        .lock()
        .unwrap()
        .torques
        .iter()
        .map(|t| t.0)
        .max()
        .unwrap();
    wait_until(
        "the plant's fallback after the kill",
        Duration::from_secs(10),
        || {
            seen.lock()
                .unwrap()
                .states
                .iter()
                .any(|x| x.0 >= last_seq + 50)
        },
    );
    {
        let g = seen.lock().unwrap();
        let after: Vec<_> = g.states.iter().filter(|x| x.0 >= last_seq + 2).collect();
        assert!(
            after.iter().all(|x| x.1 & flags::FALLBACK != 0),
            "every cycle after the kill is a fallback cycle"
        );
    }
    assert!(
        p.child().try_wait().unwrap().is_none(),
        "the plant survives the kill"
    );

    let second = py_controller(&py, &["--session", &s]);
    wait_until(
        "the restarted controller's answers",
        Duration::from_secs(30),
        || seen.lock().unwrap().torques.iter().any(|t| t.1 != id1),
    );
    let first2 = {
        let g = seen.lock().unwrap();
        g.torques.iter().find(|t| t.1 != id1).unwrap().0
    };
    // Taken over: the plant applies the new controller's torques again (counted as the
    // states after its first answer that are not fallback cycles; a loaded 2-core
    // machine makes a Python controller miss some 1 kHz deadlines, so this may take a
    // while, never forever).
    let taken = || {
        let g = seen.lock().unwrap();
        g.states
            .iter()
            .filter(|x| x.0 > first2 && x.1 & flags::FALLBACK == 0)
            .count()
    };
    wait_until(
        "1000 cycles of the restarted controller's torques",
        Duration::from_secs(60),
        || taken() >= 1000,
    );
    // Deadline misses of a Python controller on a loaded machine hand cycles to the
    // fallback, which lets the arm sag: the restarted controller must bring it back to
    // the set point (and hold it there), not merely be answering.
    wait_until(
        "the arm back within 1e-2 rad of the set point",
        Duration::from_secs(30),
        || {
            let g = seen.lock().unwrap();
            let q = g.states.last().unwrap().2;
            q.iter().zip(Q_DES).all(|(a, b)| (a - b).abs() < 1e-2)
        },
    );
    stop.store(true, Ordering::Relaxed);
    obs.join().unwrap();
    drop(second);
    unsafe { libc::kill(p.child().id() as i32, libc::SIGTERM) };
    let out = p.finish(Duration::from_secs(10));
    let plant_log = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(out.status.success(), "plant: {}{plant_log}", text(&out));
    assert!(
        plant_log.contains("fallback"),
        "entering fallback is logged: {plant_log}"
    );
    let r: PlantReport = read(&report);
    assert!(r.fallback_cycles >= 50, "{r:?}");
    // The plant took the restarted controller's torques, not only the first one's.
    let n1 = answers_of(id1) as u64;
    assert!(
        r.answered_cycles >= n1 + 800,
        "{n1} answers of the first controller; {r:?}"
    );
    remove_session_files(&s);
}
