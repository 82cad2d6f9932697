//! The plant's side of a replay: a private session, the controller as a child process
//! in its own process group (always killed at the end), and the recorded states fed
//! one by one with the plant's handshake.

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use hilo_wire::messages::{flags, StateMsg, TelemetryMsg, TorqueMsg};
use hilo_wire::session::{
    self, cleanup_dead_nodes, Listen, Notif, Pub, Session, Sub, TelemetrySub,
};
use shared::clock::now_ns;
use shared::signals;

use hilo_wire::cycle::{PlantCycle, PlantTiming, Verdict};

use super::input::{Input, ReplayError};

/// No torque for this long (the controller alive but silent) ends the replay.
const SILENT_NS: u64 = 10_000_000_000;

/// How the controller is started.
#[derive(Clone, Debug)]
pub enum ControllerCmd {
    /// `hilo controller --session S <these args>`.
    BuiltIn(Vec<String>),
    /// `sh -c CMD` with `{session}` replaced and `HILO_SESSION` set.
    Shell(String),
}

impl ControllerCmd {
    pub fn describe(&self) -> String {
        match self {
            ControllerCmd::BuiltIn(a) => format!("hilo controller {}", a.join(" ")),
            ControllerCmd::Shell(c) => c.clone(),
        }
    }
}

/// What the controller answered.
pub struct Fed {
    /// τ per fed cycle, in order.
    pub torques: Vec<Vec<f64>>,
    /// Θ̂ of the replayed telemetry by cycle.
    pub theta_hat: BTreeMap<u64, Vec<f64>>,
    /// From the answer to cycle 0 to the answer to the last cycle.
    pub loop_s: f64,
}

struct Ports {
    state: Pub<StateMsg>,
    torque: Sub<TorqueMsg>,
    telemetry: TelemetrySub,
    state_notify: Notif,
    torque_listen: Listen,
}

fn ipc(e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Runtime(e.to_string())
}

fn open_ports(sess: &Session) -> Result<Ports, ReplayError> {
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    let tel = sess.telemetry().map_err(ipc)?;
    Ok(Ports {
        state: session::publisher(&sess.state().map_err(ipc)?, &n("state")).map_err(ipc)?,
        torque: session::subscriber(&sess.torque().map_err(ipc)?, &n("torque"), 8).map_err(ipc)?,
        telemetry: session::subscriber(&tel, &n("telemetry"), usize::MAX).map_err(ipc)?,
        state_notify: session::notifier(&sess.state_event().map_err(ipc)?, &n("state"))
            .map_err(ipc)?,
        torque_listen: session::listener(&sess.torque_event().map_err(ipc)?, &n("torque"))
            .map_err(ipc)?,
    })
}

/// The controller process; its whole process group is SIGKILLed on drop.
struct Peer {
    child: Child,
    reaped: bool,
}

impl Peer {
    /// `quiet`: its stderr is discarded (a golden suite prints one line per case).
    fn start(cmd: &ControllerCmd, session: &str, quiet: bool) -> Result<Peer, ReplayError> {
        let mut c = match cmd {
            ControllerCmd::BuiltIn(args) => {
                let exe = std::env::current_exe().map_err(|e| {
                    ReplayError::Runtime(format!("cannot find own executable: {e}"))
                })?;
                let mut c = Command::new(exe);
                c.arg("controller")
                    .arg(format!("--session={session}"))
                    .arg("--wait=event")
                    .args(args);
                c
            }
            ControllerCmd::Shell(s) => {
                let mut c = Command::new("sh");
                c.arg("-c").arg(s.replace("{session}", session));
                c
            }
        };
        c.env("HILO_SESSION", session)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .process_group(0);
        if quiet {
            c.stderr(Stdio::null());
        }
        // SAFETY: prctl is async-signal-safe; the kernel SIGTERMs the child if we die.
        unsafe {
            c.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
        let child = c.spawn().map_err(|e| {
            ReplayError::Runtime(format!(
                "cannot start the controller `{}`: {e}",
                cmd.describe()
            ))
        })?;
        Ok(Peer {
            child,
            reaped: false,
        })
    }

    /// Exited (not reaped, so its process group id stays ours until we kill it).
    fn exited(&self) -> Option<String> {
        // SAFETY: waitid on our own child with WNOWAIT leaves it waitable.
        let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
        let r = unsafe {
            libc::waitid(
                libc::P_PID,
                self.child.id(),
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            )
        };
        // SAFETY: si_pid/si_status are valid after a successful waitid.
        if r == 0 && unsafe { info.si_pid() } != 0 {
            let status = unsafe { info.si_status() };
            Some(if info.si_code == libc::CLD_EXITED {
                format!("exited with code {status}")
            } else {
                format!("was killed by signal {status}")
            })
        } else {
            None
        }
    }

    /// Give it `grace` to exit by itself, then kill its process group and reap it.
    fn stop(mut self, grace: Duration) {
        let until = now_ns() + grace.as_nanos() as u64;
        while self.exited().is_none() && now_ns() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        self.kill();
    }

    fn kill(&mut self) {
        // SAFETY: the group is the child's own (process_group(0)); the child is not
        // reaped yet, so the id cannot belong to anyone else.
        if !self.reaped {
            unsafe { libc::kill(-(self.child.id() as i32), libc::SIGKILL) };
            let _ = self.child.wait();
            self.reaped = true;
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.kill();
    }
}

fn state_msg(c: &super::input::Cycle, seq: u64, run_id: u64) -> StateMsg {
    let r = &c.state;
    let mut s = StateMsg::with_joints(r.q.len());
    s.seq = seq;
    s.run_id = run_id;
    s.t_sim = r.t_sim;
    s.set_joints(&r.q, &r.qd, &r.tau_applied);
    for (d, v) in s.f_ext.iter_mut().zip(&r.f_ext) {
        *d = *v;
    }
    s.flags = (r.flags & !flags::FINAL) | flags::LOCKSTEP;
    s.prev_round_trip_ns = r.prev_round_trip_ns;
    s
}

fn send(p: &Ports, s: &mut StateMsg) -> Result<(), ReplayError> {
    s.t_pub_ns = now_ns();
    session::send(&p.state, *s).map_err(ipc)?;
    let _ = p.state_notify.notify();
    Ok(())
}

fn drain_telemetry(p: &Ports, out: &mut BTreeMap<u64, Vec<f64>>) {
    let mut t = TelemetryMsg::zeroed();
    // Samples that do not hold together are skipped.
    let mut refused = session::Refused::default();
    while let Ok(true) = session::next_telemetry(&p.telemetry, &mut t, &mut refused) {
        out.entry(t.seq).or_insert_with(|| t.theta_hat().to_vec());
    }
}

/// Feed every cycle of `input` to the controller `cmd` in `session`.
/// `private`: the session is this replay's own (its files are removed at the end);
/// `quiet`: the controller's stderr is discarded.
pub fn feed(
    session: &str,
    cmd: &ControllerCmd,
    input: &Input,
    private: bool,
    quiet: bool,
) -> Result<Fed, ReplayError> {
    signals::install();
    let sess = Session::join(session, "plant").map_err(|e| ReplayError::Runtime(e.to_string()))?;
    let ports = open_ports(&sess)?;
    let peer = Peer::start(cmd, session, quiet)?;
    let out = feed_cycles(&ports, &peer, input);
    // The run is over: tell the controller (a final state), then stop it for sure.
    let mut fin = StateMsg::with_joints(input.cycles.first().map_or(4, |c| c.state.q.len()));
    fin.seq = input.cycles.len() as u64;
    fin.flags = flags::LOCKSTEP | flags::FINAL;
    if let Ok(f) = &out {
        fin.run_id = f.run_id;
        let _ = send(&ports, &mut fin);
    }
    let mut fed = out?;
    // The last telemetry follows the last torque.
    let until = now_ns() + 300_000_000;
    let last = input.cycles.len() as u64;
    while now_ns() < until && last > 0 && !fed.fed.theta_hat.contains_key(&(last - 1)) {
        std::thread::sleep(Duration::from_millis(1));
        drain_telemetry(&ports, &mut fed.fed.theta_hat);
    }
    peer.stop(Duration::from_secs(2));
    drop(ports);
    drop(sess);
    if let Ok(cfg) = hilo_wire::session::session_config(session) {
        let _ = cleanup_dead_nodes(&cfg);
    }
    if private {
        remove_session_files(session);
    }
    Ok(fed.fed)
}

/// The private session is ours alone: remove what iceoryx2 keeps of it in /dev/shm
/// (its management file), so replays leave nothing behind.
pub(super) use hilo_wire::session::remove_session_files;

struct FedRun {
    fed: Fed,
    run_id: u64,
}

fn feed_cycles(ports: &Ports, peer: &Peer, input: &Input) -> Result<FedRun, ReplayError> {
    let run_id = now_ns();
    let mut cycle = PlantCycle::new(run_id, true, PlantTiming::default(), now_ns());
    let mut fed = Fed {
        torques: Vec::with_capacity(input.cycles.len()),
        theta_hat: BTreeMap::new(),
        loop_s: 0.0,
    };
    let mut t_first = 0;
    for (k, c) in input.cycles.iter().enumerate() {
        let k = k as u64;
        let mut s = state_msg(c, k, run_id);
        send(ports, &mut s)?;
        let first_send = s.t_pub_ns;
        let mut last_send = first_send;
        let mut polls: u32 = 0;
        loop {
            while let Ok(Some(sample)) = ports.torque.receive() {
                let t = *sample;
                drop(sample);
                if cycle.classify(&t, hilo_wire::now_ns()) == Verdict::Accept {
                    break;
                }
            }
            if cycle.answered() {
                break;
            }
            drain_telemetry(ports, &mut fed.theta_hat);
            let now = now_ns();
            if cycle.should_resend(u64::MAX, now, last_send) {
                send(ports, &mut s)?;
                last_send = s.t_pub_ns;
            }
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(8) {
                if let Some(how) = peer.exited() {
                    return Err(ReplayError::Runtime(format!(
                        "the controller {how} at cycle {k} (before answering it)"
                    )));
                }
                if signals::stop_requested() {
                    return Err(ReplayError::Runtime(format!("interrupted at cycle {k}")));
                }
                if now.saturating_sub(first_send) > SILENT_NS {
                    return Err(ReplayError::Runtime(format!(
                        "no torque for cycle {k} in {} s",
                        SILENT_NS / 1_000_000_000
                    )));
                }
            }
            let _ = ports
                .torque_listen
                .timed_wait(|_| {}, Duration::from_millis(10));
        }
        let t = cycle.answer().expect("answered");
        fed.torques.push(t.tau().to_vec());
        let now = now_ns();
        if k == 0 {
            t_first = now;
        }
        fed.loop_s = (now - t_first) as f64 * 1e-9;
        cycle.finish(now);
    }
    drain_telemetry(ports, &mut fed.theta_hat);
    Ok(FedRun { fed, run_id })
}
