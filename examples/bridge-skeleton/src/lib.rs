//! The skeleton of a hardware bridge: it joins a hilo session and plays the plant,
//! with `hilo-wire` as its only dependency. Replace [`Robot`] with the driver of a
//! real robot (read the encoders in `measure`, command the drives in `apply`) and the
//! rest stays: publish the state, wait for the torque that answers it, classify what
//! arrives with [`PlantCycle`], apply.
//!
//! It runs in lockstep (the next state goes out as soon as the torque for the last one
//! is in), which is how a simulation meets `hilo controller`; a real robot would pace
//! the cycles with its own clock and give each one a deadline (`PlantCycle::due`).

use std::time::Duration;

use hilo_wire::cycle::{PlantCycle, PlantTiming, Verdict};
use hilo_wire::messages::{flags, put_str, PlantInfoMsg, StateMsg, TorqueMsg, MAX_JOINTS};
use hilo_wire::session::{self, Notif, Pub, Session, Sub};
use hilo_wire::{now_ns, WireError, WireResult};

/// What the bridge does (its command line).
#[derive(Debug, Clone)]
pub struct Options {
    pub session: String,
    pub joints: usize,
    pub cycles: u64,
    /// Integration step, s.
    pub dt: f64,
    /// Give up waiting for one answer after this long.
    pub timeout: Duration,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            session: "default".into(),
            joints: 4,
            cycles: 1000,
            dt: 1e-3,
            timeout: Duration::from_secs(10),
        }
    }
}

/// What happened to the cycles of a run.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Report {
    pub cycles: u64,
    pub answered: u64,
    /// Cycles without an answer (0 in a healthy lockstep run).
    pub lost: u64,
    pub repeats: u64,
    pub stale: u64,
    pub duplicate: u64,
    pub rejected: u64,
}

/// The stand-in for the hardware: n unit double integrators, q̈ = τ.
pub struct Robot {
    q: [f64; MAX_JOINTS],
    qd: [f64; MAX_JOINTS],
    tau: [f64; MAX_JOINTS],
    n: usize,
}

impl Robot {
    pub fn new(n: usize) -> Robot {
        let mut q = [0.0; MAX_JOINTS];
        for (i, x) in q.iter_mut().enumerate().take(n) {
            *x = 0.1 * (i + 1) as f64;
        }
        Robot {
            q,
            qd: [0.0; MAX_JOINTS],
            tau: [0.0; MAX_JOINTS],
            n,
        }
    }
    /// Read the joints into the state (a driver reads its encoders here).
    pub fn measure(&self, s: &mut StateMsg) {
        s.set_joints(&self.q[..self.n], &self.qd[..self.n], &self.tau[..self.n]);
    }
    /// Apply τ for one step (semi-implicit Euler).
    pub fn apply(&mut self, tau: &[f64], dt: f64) {
        let n = self.n.min(tau.len());
        self.tau[..n].copy_from_slice(&tau[..n]);
        for ((q, qd), t) in self.q.iter_mut().zip(&mut self.qd).zip(&tau[..n]) {
            *qd += t * dt;
            *q += *qd * dt;
        }
    }
}

struct Ports {
    state: Pub<StateMsg>,
    torque: Sub<TorqueMsg>,
    notify: Notif,
    info: Pub<PlantInfoMsg>,
}

fn open(sess: &Session) -> WireResult<Ports> {
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    Ok(Ports {
        state: session::publisher(&sess.state()?, &n("state"))?,
        torque: session::subscriber(&sess.torque()?, &n("torque"), 8)?,
        notify: session::notifier(&sess.state_event()?, &n("state"))?,
        info: session::publisher(&sess.plant_info()?, &n("plant_info"))?,
    })
}

/// Play the plant for `opt.cycles` lockstep cycles, then send the final state.
pub fn run(opt: &Options) -> WireResult<Report> {
    if opt.joints == 0 || opt.joints > MAX_JOINTS {
        return Err(WireError::Message {
            service: "state",
            source: hilo_wire::messages::MsgError::TooManyJoints {
                n: opt.joints as u32,
            },
        });
    }
    let sess = Session::join(&opt.session, "plant")?;
    let ports = open(&sess)?;
    let run_id = now_ns();
    let mut info = PlantInfoMsg::zeroed();
    (info.run_id, info.start_ns, info.n_joints) = (run_id, run_id, opt.joints as u32);
    put_str(&mut info.robot, "double-integrators");
    (info.dt, info.lockstep, info.planned_cycles) = (opt.dt, 1, opt.cycles);
    session::send(&ports.info, info)?;

    let mut robot = Robot::new(opt.joints);
    let mut cycle = PlantCycle::new(run_id, true, PlantTiming::default(), now_ns());
    let mut state = StateMsg::with_joints(opt.joints);
    state.run_id = run_id;
    state.flags = flags::LOCKSTEP;
    let mut report = Report::default();
    while cycle.seq() < opt.cycles {
        state.seq = cycle.seq();
        state.t_sim = cycle.seq() as f64 * opt.dt;
        robot.measure(&mut state);
        let tau = exchange(&ports, &mut cycle, &mut state, opt.timeout, &mut report)?;
        match tau {
            Some(t) if t.check().is_ok() && t.n() == opt.joints => {
                report.answered += 1;
                robot.apply(t.tau(), opt.dt);
            }
            // A real bridge holds or brakes here; the skeleton applies nothing.
            Some(_) => report.rejected += 1,
            None => report.lost += 1,
        }
        cycle.finish(now_ns());
        report.cycles += 1;
    }
    state.seq = cycle.seq();
    robot.measure(&mut state);
    state.flags |= flags::FINAL;
    send(&ports, &mut state)?;
    Ok(report)
}

fn send(ports: &Ports, state: &mut StateMsg) -> WireResult<()> {
    state.t_pub_ns = now_ns();
    session::send(&ports.state, *state)?;
    let _ = ports.notify.notify();
    Ok(())
}

/// Publish the state and wait for its answer (re-sending as the protocol says);
/// `None` if nothing answered within `timeout`.
fn exchange(
    ports: &Ports,
    cycle: &mut PlantCycle,
    state: &mut StateMsg,
    timeout: Duration,
    report: &mut Report,
) -> WireResult<Option<TorqueMsg>> {
    send(ports, state)?;
    let (start, mut last_send) = (state.t_pub_ns, state.t_pub_ns);
    loop {
        while let Some(sample) = ports
            .torque
            .receive()
            .map_err(|source| WireError::Receive {
                service: "torque",
                source,
            })?
        {
            match cycle.classify(&sample, hilo_wire::now_ns()) {
                Verdict::Accept => return Ok(Some(*sample)),
                Verdict::Repeat | Verdict::HandshakeExtra => report.repeats += 1,
                Verdict::Stale | Verdict::Foreign => report.stale += 1,
                Verdict::Duplicate | Verdict::Unbound => report.duplicate += 1,
            }
        }
        let now = now_ns();
        if now - start > timeout.as_nanos() as u64 {
            return Ok(None);
        }
        if cycle.should_resend(u64::MAX, now, last_send) {
            send(ports, state)?;
            last_send = state.t_pub_ns;
        }
        if cycle.is_handshake() {
            std::thread::sleep(Duration::from_micros(100));
        } else {
            std::hint::spin_loop();
        }
    }
}
