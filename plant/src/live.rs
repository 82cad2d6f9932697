//! The live plant: publishes the state at each tick, waits for the torque that
//! answers it, validates it, integrates, and measures every stage. Which torque
//! answers a cycle, when to re-send and when a cycle is due are decided by hilo-wire's
//! [`PlantCycle`]; this file does the I/O, the pacing, the measuring and the physics.

use std::time::Duration;

use hilo_cli::args::{CommonArgs, WaitMode};
use hilo_model::model::{Planar4, Quanser4, PLANAR4_NP, PLANAR4_TD, QUANSER4_NP, QUANSER4_TD};
use hilo_model::params::RobotParams;
use hilo_wire::cycle::{Liveness, PlantCycle, PlantTiming, Verdict};
use hilo_wire::messages::{
    flags, put_str, role, stat, PlantInfoMsg, StateMsg, StatsMsg, TorqueMsg, ValidPart,
};
use hilo_wire::session::{self, Listen, Notif, Pub, Session, Sub};
use hilo_wire::WireError;
use shared::clock::{now_ns, sleep_then_spin_until, steal_ns};
use shared::error::{HiloError, Result};
use shared::histogram::LatencyHistogram;
use shared::report::{write_json, PlantReport};
use shared::scenario::Scenario;
use shared::signals;
use shared::wait::{SpinBudget, WakeMargin};

use crate::external_force::ForceProfile;
use crate::fallback::Fault;
use crate::physics::{ChainPhysics, Outcome, Physics, SeedPhysics};
use crate::tap::{Tap, TapStats};

/// A wake-up this late is a stall of the machine, not scheduling noise.
const STALL_NS: u64 = 10_000_000;
/// Waiting this long for an answer is worth a line on stderr.
const WAITING_LOG_NS: u64 = 1_000_000_000;

/// Options of the live plant beyond the common ones.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LiveArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub transport: hilo_cli::transport::TransportArgs,
    /// Torque deadline after each tick, µs (default: the scenario's fraction of the period, ½).
    #[arg(long, value_name = "US")]
    pub deadline_us: Option<f64>,
    /// Cap of the wake-up margin: the plant stops sleeping at most this long before each
    /// tick and spins; below it the margin follows the measured sleep overshoot
    /// (shared/src/wait.rs, `WakeMargin`), µs (default: the scenario's, 500).
    #[arg(long, value_name = "US")]
    pub spin_margin_us: Option<f64>,
    /// At exit, write the cycle histograms as an HdrHistogram interval log here.
    #[arg(long, value_name = "PATH")]
    pub hist_log: Option<std::path::PathBuf>,
}

/// Run the live plant until its duration is over or it is asked to stop.
pub fn run(args: &LiveArgs) -> Result<()> {
    let scenario = args.common.load_scenario()?;
    if let Some(d) = args.deadline_us {
        if !(d.is_finite() && d > 0.0) {
            return Err(HiloError::Usage(format!("--deadline-us {d}: must be > 0")));
        }
    }
    if let Some(m) = args.spin_margin_us {
        if !(m.is_finite() && m >= 0.0) {
            return Err(HiloError::Usage(format!(
                "--spin-margin-us {m}: must be ≥ 0"
            )));
        }
    }
    signals::install();
    // Across machines: the gateway carries the session's loop over Zenoh (it stops
    // when this guard drops, after the final state went out).
    let _gateway = args
        .transport
        .start_gateway("plant", &args.common.session)?;
    if let Some(model) = &scenario.urdf {
        let phys = ChainPhysics::new(model.as_ref().clone(), &scenario);
        return run_with(phys, &scenario, args);
    }
    match scenario.robot.clone() {
        RobotParams::Planar4(p) => {
            let m = SeedPhysics::<_, PLANAR4_TD, PLANAR4_NP>::new(Planar4::new(p), &scenario);
            run_with(m, &scenario, args)
        }
        RobotParams::Quanser4(p) => {
            let m = SeedPhysics::<_, QUANSER4_TD, QUANSER4_NP>::new(Quanser4::new(p), &scenario);
            run_with(m, &scenario, args)
        }
    }
}

/// The plant's ports.
struct Ports {
    state: Pub<StateMsg>,
    torque: Sub<TorqueMsg>,
    stats: Pub<StatsMsg>,
    state_notify: Notif,
    torque_listen: Option<Listen>,
    /// Hybrid wait: how long to spin for the torque before blocking on its event.
    hybrid: Option<SpinBudget>,
}

fn open_ports(sess: &Session, wait: WaitMode, spin_budget_ns: u64) -> Result<Ports> {
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    let state_svc = sess.state()?;
    let torque_svc = sess.torque()?;
    let stats_svc = sess.stats()?;
    let state_ev = sess.state_event()?;
    let torque_ev = sess.torque_event()?;
    Ok(Ports {
        state: session::publisher(&state_svc, &n("state"))?,
        // Several torques in flight at most (a re-sent answer plus the current one).
        torque: session::subscriber(&torque_svc, &n("torque"), 8)?,
        stats: session::publisher(&stats_svc, &n("stats"))?,
        state_notify: session::notifier(&state_ev, &n("state"))?,
        torque_listen: match wait {
            WaitMode::Event | WaitMode::Hybrid => {
                Some(session::listener(&torque_ev, &n("torque"))?)
            }
            WaitMode::Spin => None,
        },
        hybrid: (wait == WaitMode::Hybrid).then(|| SpinBudget::new(spin_budget_ns)),
    })
}

/// Histograms of the stages of one cycle.
#[derive(Default)]
struct Hists {
    round_trip: LatencyHistogram,
    transport_out: LatencyHistogram,
    compute: LatencyHistogram,
    transport_back: LatencyHistogram,
    wake: LatencyHistogram,
    jitter: LatencyHistogram,
}

#[derive(Default)]
struct Counters {
    cycles: u64,
    answered: u64,
    misses: u64,
    fallback: u64,
    rejected: u64,
    /// Late answers and answers of another plant run.
    stale: u64,
    duplicate: u64,
    unbound: u64,
    /// Identical re-answers to a re-sent state (benign).
    repeats: u64,
    stalls: u64,
}

/// Where the loop thread's CPU went, as far as the loop can see without a system call:
/// the spins are wall time on a busy core (docs/performance.md, "CPU cost").
#[derive(Default)]
struct Spent {
    /// Spinning from the end of each tick's sleep to the tick.
    tick_spin_ns: u64,
    /// Spinning for the answer after publishing (before blocking, hybrid).
    answer_spin_ns: u64,
    /// Answer waits that blocked on the event.
    blocked: u64,
    /// Ticks whose sleep overshot the margin (late wake-ups).
    late_ticks: u64,
}

/// What the run's options fix before the first cycle.
struct Plan {
    period: u64,
    dt: f64,
    deadline: u64,
    /// Cap of the wake-up margin, ns.
    margin: u64,
    /// Hybrid: the mean spin per tick the margin may cost, ns (None: cover the tail).
    wake_budget: Option<u64>,
    planned: u64,
    lockstep: bool,
    substeps: usize,
    mode: &'static str,
}

impl Plan {
    fn new(sc: &Scenario, args: &LiveArgs) -> Result<Plan> {
        let run = &sc.run;
        let period = run.period_ns();
        let common = &args.common;
        Ok(Plan {
            period,
            dt: run.dt(),
            deadline: match args.deadline_us {
                Some(us) => (us * 1e3) as u64,
                None => (run.deadline_fraction * period as f64) as u64,
            },
            margin: (args.spin_margin_us.unwrap_or(run.spin_margin_us) * 1e3) as u64,
            wake_budget: match common.wait {
                WaitMode::Hybrid => Some(common.wake_budget_ns(period)?),
                WaitMode::Spin | WaitMode::Event => None,
            },
            planned: run.cycles(),
            lockstep: run.lockstep,
            substeps: run.substeps as usize,
            mode: if run.lockstep { "lockstep" } else { "paced" },
        })
    }
}

/// The latched description of this run for late joiners (monitor, controller).
fn plant_info<P: Physics>(model: &P, sc: &Scenario, plan: &Plan, run_id: u64) -> PlantInfoMsg {
    let mut info = PlantInfoMsg::zeroed();
    info.run_id = run_id;
    info.start_ns = run_id;
    put_str(&mut info.robot, model.name());
    put_str(&mut info.scenario, &sc.name);
    info.set_theta(&model.theta());
    info.task_dim = model.task_dim() as u32;
    info.n_joints = model.n() as u32;
    info.rate_hz = sc.run.rate_hz;
    info.dt = plan.dt;
    info.substeps = sc.run.substeps;
    info.lockstep = plan.lockstep as u32;
    info.planned_cycles = plan.planned;
    info
}

fn run_with<P: Physics>(model: P, sc: &Scenario, args: &LiveArgs) -> Result<()> {
    let common = &args.common;
    let sess = Session::join(&common.session, "plant")?;
    let ports = open_ports(&sess, common.wait, common.spin_budget_ns()?)?;
    let plan = Plan::new(sc, args)?;
    let run_id = now_ns();
    // The tap publishes the info (latched) and feeds the monitors; it starts before this
    // thread pins itself, so it stays an ordinary thread (plant/src/tap.rs).
    let tap = Tap::start(&sess.name, plant_info(&model, sc, &plan, run_id))?;
    shared::realtime::apply("plant", common.cpu, common.fifo, common.mlock);
    let steal0 = steal_ns().unwrap_or(0);
    let wall0 = now_ns();
    let cpu = shared::cpu::CpuMeter::start();
    let mut p = Plant::new(model, sc, plan, sess, ports, tap, run_id);
    p.announce();
    let interrupted = p.run_cycles()?;
    let tap_stats = p.publish_final();
    let mut report = p.report(interrupted, steal0, wall0, tap_stats);
    report.cpu_pct = cpu.pct();
    p.print_spent(
        report.cpu_pct,
        now_ns().saturating_sub(cpu.wall0()),
        tap_stats,
    );
    p.write_outputs(&report, args)
}

/// One plant run: everything the cycle loop touches, allocated before the first cycle.
struct Plant<'a, P> {
    /// The robot: its state, fallback and integrator.
    model: P,
    sc: &'a Scenario,
    plan: Plan,
    sess: Session,
    ports: Ports,
    /// The monitor tap (taken at the end by [`Plant::publish_final`]).
    tap: Option<Tap>,
    cycle: PlantCycle,
    state: StateMsg,
    /// Where received torques land (their valid part).
    rx: TorqueMsg,
    flags_now: u32,
    force: ForceProfile,
    h: Hists,
    c: Counters,
    spent: Spent,
    stats_msg: StatsMsg,
    /// How long before each tick the sleep ends (learned from its overshoots).
    margin: WakeMargin,
    /// When the handshake ended (the loop's clock origin) and the previous wake-up.
    t0: u64,
    w_prev: u64,
    last_stats: u64,
    /// Round trip of the previous cycle, carried on the next state so a monitor can
    /// log it cycle by cycle; 0 = no answer was measured.
    prev_rtt: u64,
    waiting_logged: bool,
    in_fallback_logged: bool,
    bad_joints_logged: bool,
    /// Whether a second controller was named (the bound one is the cycle's).
    other_controller_logged: bool,
}

impl<'a, P: Physics> Plant<'a, P> {
    fn new(
        model: P,
        sc: &'a Scenario,
        plan: Plan,
        sess: Session,
        ports: Ports,
        tap: Tap,
        run_id: u64,
    ) -> Self {
        let now = now_ns();
        let mut state = StateMsg::with_joints(model.n());
        state.run_id = run_id;
        Plant {
            cycle: PlantCycle::new(run_id, plan.lockstep, PlantTiming::default(), now),
            flags_now: if plan.lockstep { flags::LOCKSTEP } else { 0 },
            force: ForceProfile::new(&sc.external_force),
            // Hybrid trades late ticks for CPU; spin and event cover the overshoot tail.
            margin: match plan.wake_budget {
                Some(b) => WakeMargin::budgeted(plan.margin, b),
                None => WakeMargin::new(plan.margin),
            },
            model,
            sc,
            plan,
            sess,
            ports,
            tap: Some(tap),
            state,
            rx: TorqueMsg::zeroed(),
            h: Hists::default(),
            c: Counters::default(),
            spent: Spent::default(),
            stats_msg: StatsMsg::zeroed(role::PLANT),
            t0: 0,
            w_prev: 0,
            last_stats: now,
            prev_rtt: 0,
            waiting_logged: false,
            in_fallback_logged: false,
            bad_joints_logged: false,
            other_controller_logged: false,
        }
    }

    fn announce(&self) {
        let p = &self.plan;
        shared::say!(
            "plant: session `{}`, {} on {}, {}, {} Hz, {} cycles{}",
            self.sess.name,
            self.sc.name,
            self.model.name(),
            p.mode,
            self.sc.run.rate_hz,
            p.planned,
            if p.lockstep {
                String::new()
            } else {
                format!(", deadline {} µs", p.deadline / 1000)
            }
        );
    }

    /// The cycles until the planned count; true if asked to stop first.
    fn run_cycles(&mut self) -> Result<bool> {
        loop {
            let t_k = self.wake();
            let f_ext = self.publish(t_k)?;
            let due = self.cycle.due(t_k, self.plan.deadline);
            if !self.await_answer(due)? {
                return Ok(true);
            }
            let (seq, input) = self.close_cycle();
            self.integrate(seq, input, &f_ext);
            self.send_stats_now_and_then();
            if self.cycle.seq() >= self.plan.planned {
                return Ok(false);
            }
            if signals::stop_requested() {
                return Ok(true);
            }
        }
    }

    /// Paced: sleep until t_k (recording wake latency and jitter); lockstep and the
    /// handshake: now. Returns t_k (0 when not paced).
    fn wake(&mut self) -> u64 {
        let seq = self.cycle.seq();
        if self.plan.lockstep || seq == 0 {
            return 0;
        }
        let t_k = self.t0 + seq * self.plan.period;
        let margin = self.margin.margin_ns();
        let woke = sleep_then_spin_until(t_k, margin);
        if let Some(o) = woke.overshoot_ns {
            self.margin.observe(o);
            self.spent.late_ticks += (o > margin) as u64;
        }
        self.spent.tick_spin_ns += woke.spun_ns;
        let w = woke.at_ns;
        let late = w - t_k;
        self.h.wake.record(late);
        if late >= STALL_NS {
            self.c.stalls += 1;
        }
        if seq > 1 {
            self.h
                .jitter
                .record((w - self.w_prev).abs_diff(self.plan.period));
        }
        self.w_prev = w;
        t_k
    }

    /// Publish state k; returns the external force over [t_k, t_{k+1}), as the wrist
    /// sensor reads it at t_k.
    fn publish(&mut self, t_k: u64) -> Result<[f64; 3]> {
        let seq = self.cycle.seq();
        let s = &mut self.state;
        s.seq = seq;
        s.t_sim = seq as f64 * self.plan.dt;
        s.t_tick_ns = t_k;
        s.set_joints(self.model.q(), self.model.qd(), self.model.tau_prev());
        let f_ext = self.force.at(s.t_sim);
        s.f_ext = f_ext;
        s.flags = self.flags_now;
        s.prev_round_trip_ns = self.prev_rtt;
        self.send_state()?;
        Ok(f_ext)
    }

    fn send_state(&mut self) -> Result<()> {
        self.state.t_pub_ns = now_ns();
        session::send_valid(&self.ports.state, &self.state)?;
        let _ = self.ports.state_notify.notify();
        Ok(())
    }

    /// Wait until the open cycle is answered or due, re-sending its state when the
    /// protocol says so; false when asked to stop.
    fn await_answer(&mut self, due: u64) -> Result<bool> {
        let first_send = self.state.t_pub_ns;
        let mut last_send = first_send;
        self.prev_rtt = 0;
        let spin_until = match &self.ports.hybrid {
            Some(b) => first_send.saturating_add(b.budget_ns()),
            None => 0,
        };
        loop {
            self.drain_torques();
            if self.cycle.answered() {
                if let Some(b) = &mut self.ports.hybrid {
                    // The wait since the state went out (re-sends included).
                    b.observe(self.prev_rtt);
                }
                self.count_answer_spin(first_send, spin_until, now_ns());
                return Ok(true);
            }
            let now = now_ns();
            if now >= due {
                self.count_answer_spin(first_send, spin_until, now);
                return Ok(true);
            }
            if signals::stop_requested() {
                return Ok(false);
            }
            if self.cycle.should_resend(due, now, last_send) {
                // No controller (yet, or any more): say so once, keep offering the state.
                if !self.waiting_logged && now - first_send > WAITING_LOG_NS {
                    shared::say!(
                        "plant: waiting for a controller in session `{}` …",
                        self.sess.name
                    );
                    self.waiting_logged = true;
                }
                self.send_state()?;
                last_send = self.state.t_pub_ns;
            }
            self.spent.blocked += self.idle(now < spin_until) as u64;
        }
    }

    /// The answer wait's spin: all of it spinning, up to `spin_until` hybrid.
    #[inline]
    fn count_answer_spin(&mut self, from: u64, spin_until: u64, end: u64) {
        let spun = match (&self.ports.hybrid, &self.ports.torque_listen) {
            (Some(_), _) => end.min(spin_until),
            (None, Some(_)) => from,
            (None, None) => end,
        };
        self.spent.answer_spin_ns += spun.saturating_sub(from);
    }

    /// Between polls: block on the torque event, or spin (sleep before the first
    /// answer: nobody is in a hurry, don't burn a core). Hybrid: spin while `in_budget`.
    /// True when it blocked on the event.
    fn idle(&self, in_budget: bool) -> bool {
        match &self.ports.torque_listen {
            Some(_) if in_budget => std::hint::spin_loop(),
            Some(l) => {
                let _ = l.timed_wait(|_| {}, Duration::from_millis(10));
                return true;
            }
            None if self.cycle.is_handshake() => std::thread::sleep(Duration::from_micros(100)),
            None => std::hint::spin_loop(),
        }
        false
    }

    fn drain_torques(&mut self) {
        while let Ok(Some(sample)) = self.ports.torque.receive() {
            let a = now_ns();
            // Only the valid part: the 16-joint padding never crosses the cores.
            self.rx.copy_valid_from(&sample);
            drop(sample);
            let t = self.rx;
            self.take(&t, a);
        }
    }

    /// Count a received torque by its verdict; the accepted one is measured.
    fn take(&mut self, t: &TorqueMsg, a: u64) {
        match self.cycle.classify(t, a) {
            Verdict::Accept => self.measure(t, a),
            Verdict::Repeat => self.c.repeats += 1,
            Verdict::HandshakeExtra => {}
            Verdict::Stale | Verdict::Foreign => {
                self.c.stale += 1;
                self.tap_torque(t);
            }
            Verdict::Duplicate => {
                self.c.duplicate += 1;
                self.tap_torque(t);
            }
            Verdict::Unbound => {
                self.c.unbound += 1;
                self.tap_torque(t);
                self.note_other_controller(t);
            }
        }
    }

    /// A second controller answering too (a stray process in the session, or one
    /// more gateway on the network): say so once; the run takes torques only from the
    /// controller it shook hands with (until that one falls silent).
    fn note_other_controller(&mut self, t: &TorqueMsg) {
        if self.other_controller_logged {
            return;
        }
        // Unbound only comes while the run is bound to another controller.
        let bound = self.cycle.bound_controller().unwrap_or_default();
        shared::say!(
            "plant: a second controller (id {}) answers beside controller {}, the one this run shook hands with; its torques are refused (unbound_torques)",
            t.controller_id, bound
        );
        self.other_controller_logged = true;
    }

    #[inline]
    fn tap_torque(&mut self, t: &TorqueMsg) {
        if let Some(tap) = &mut self.tap {
            tap.torque(t);
        }
    }

    /// Every stage of the answered cycle's round trip (`a`: when it arrived).
    fn measure(&mut self, t: &TorqueMsg, a: u64) {
        self.prev_rtt = a.saturating_sub(t.t_state_pub_ns);
        let h = &mut self.h;
        h.round_trip.record(self.prev_rtt);
        h.transport_out
            .record(t.t_recv_ns.saturating_sub(t.t_state_pub_ns));
        h.compute
            .record(t.t_compute_end_ns.saturating_sub(t.t_compute_start_ns));
        h.transport_back
            .record(a.saturating_sub(t.t_compute_end_ns));
    }

    /// End the open cycle: hand the monitors its state and answer, validate the answer
    /// (or report it missing: the fallback's turn), open the next cycle. Returns the
    /// closed cycle's seq and what the fallback policy gets.
    fn close_cycle(&mut self) -> (u64, std::result::Result<(), Fault>) {
        let seq = self.cycle.seq();
        // The monitors get the state as it was answered (not its re-sends), then the
        // torque that answered it.
        if let Some(tap) = &mut self.tap {
            tap.state(&self.state);
        }
        let answer = self.cycle.answer().copied();
        let input = match answer {
            Some(t) => {
                self.tap_torque(&t);
                self.validate(&t)
            }
            None => {
                self.c.misses += 1;
                Err(Fault::Missing)
            }
        };
        if seq == 0 {
            // Handshake done: the clock starts now.
            self.t0 = now_ns();
            self.w_prev = self.t0;
            if self.waiting_logged {
                shared::say!("plant: controller attached");
                self.waiting_logged = false;
            }
        }
        match self.cycle.finish(now_ns()) {
            Some(Liveness::Back) => shared::say!("plant: a controller answers again (cycle {seq})"),
            Some(Liveness::Silent) => shared::say!(
                "plant: no torque for {:.1} s: the controller is gone or stuck; fallback keeps the robot safe, a new controller may attach",
                PlantTiming::default().silent_ns as f64 * 1e-9
            ),
            None => {}
        }
        (seq, input)
    }

    /// The answer's τ against the policy; a torque for another joint count is refused
    /// like a non-finite one (the fallback holds) and named once on stderr.
    fn validate(&mut self, t: &TorqueMsg) -> std::result::Result<(), Fault> {
        let n = self.model.n();
        let v = match t.tau() {
            tau if tau.len() == n => self.model.check(tau),
            _ => {
                if !self.bad_joints_logged {
                    let e = WireError::JointCount {
                        service: "torque",
                        role: "plant",
                        expected: n,
                        got: t.n(),
                    };
                    shared::say!("plant: {e}; the torque is refused");
                    self.bad_joints_logged = true;
                }
                Err(Fault::NonFinite)
            }
        };
        match v {
            Ok(_) => self.c.answered += 1,
            Err(_) => self.c.rejected += 1,
        }
        v
    }

    /// Fallback policy, then integrate over [t_k, t_{k+1}).
    fn integrate(&mut self, seq: u64, input: std::result::Result<(), Fault>, f_ext: &[f64; 3]) {
        let Outcome {
            fallback,
            safe_mode,
        } = self
            .model
            .advance(input, f_ext, self.plan.dt, self.plan.substeps);
        self.log_fallback(seq, fallback, input);
        self.flags_now = if self.plan.lockstep {
            flags::LOCKSTEP
        } else {
            0
        } | if fallback { flags::FALLBACK } else { 0 }
            | if safe_mode { flags::SAFE_MODE } else { 0 };
        self.c.cycles += 1;
    }

    fn log_fallback(&mut self, seq: u64, fallback: bool, input: std::result::Result<(), Fault>) {
        if fallback {
            self.c.fallback += 1;
            if !self.in_fallback_logged {
                shared::say!(
                    "plant: fallback at cycle {seq} ({:?}): holding last good torque, then safe torque",
                    input.err()
                );
                self.in_fallback_logged = true;
            }
        } else if self.in_fallback_logged {
            shared::say!("plant: fallback ended at cycle {seq}: controller torque valid again");
            self.in_fallback_logged = false;
        }
    }

    /// Once a second: cumulative figures for the monitor.
    fn send_stats_now_and_then(&mut self) {
        let now = now_ns();
        if now - self.last_stats >= 1_000_000_000 {
            self.last_stats = now;
            fill_stats(&mut self.stats_msg, &self.h, &self.c, now);
            let _ = session::send(&self.ports.stats, self.stats_msg);
        }
    }

    /// The last stats, then the final state (tells controller and monitor the run is
    /// over); waits for the tap to publish what is left. Stats first: a monitor stops at
    /// the final state, so stats sent after it could miss the monitors (they did, now
    /// and then, in tests/zenoh_monitor.rs).
    fn publish_final(&mut self) -> TapStats {
        fill_stats(&mut self.stats_msg, &self.h, &self.c, now_ns());
        let _ = session::send(&self.ports.stats, self.stats_msg);
        let seq = self.cycle.seq();
        let s = &mut self.state;
        s.seq = seq;
        s.t_sim = seq as f64 * self.plan.dt;
        s.set_joints(self.model.q(), self.model.qd(), self.model.tau_prev());
        s.flags = self.flags_now | flags::FINAL;
        s.prev_round_trip_ns = self.prev_rtt;
        let _ = self.send_state();
        match self.tap.take() {
            Some(tap) => tap.finish(&self.state),
            None => TapStats::default(),
        }
    }

    /// One line: where the CPU of `cpu_pct` (of `wall_ns`) went (the spins, the tap
    /// thread, the rest: physics, messages, system calls and wake-ups).
    fn print_spent(&self, cpu_pct: f64, wall_ns: u64, tap: TapStats) {
        let sp = &self.spent;
        let pct = |ns: u64| shared::cpu::pct_of(ns, wall_ns);
        let (tick, answer, tap_pct) = (
            pct(sp.tick_spin_ns),
            pct(sp.answer_spin_ns),
            pct(tap.cpu_ns),
        );
        shared::say!(
            "plant: cpu {cpu_pct:.1} % of a core: tick spin {tick:.1} % ({} late ticks, margin now {} µs), answer spin {answer:.1} % ({} waits blocked), tap {tap_pct:.1} %, rest {:.1} %",
            sp.late_ticks,
            self.margin.margin_ns() / 1000,
            sp.blocked,
            cpu_pct - tick - answer - tap_pct,
        );
    }

    fn report(&self, interrupted: bool, steal0: u64, wall0: u64, tap: TapStats) -> PlantReport {
        let (c, h) = (&self.c, &self.h);
        let t_sim = self.cycle.seq() as f64 * self.plan.dt;
        PlantReport {
            mode: self.plan.mode.into(),
            rate_hz: self.sc.run.rate_hz,
            cycles: c.cycles,
            answered_cycles: c.answered,
            deadline_misses: c.misses,
            fallback_cycles: c.fallback,
            rejected_torques: c.rejected,
            stale_torques: c.stale,
            duplicate_torques: c.duplicate,
            unbound_torques: c.unbound,
            repeated_torques: c.repeats,
            position_limited_cycles: self.model.limit_cycles().position,
            velocity_limited_cycles: self.model.limit_cycles().velocity,
            stalls: c.stalls,
            steal_ns: steal_ns().unwrap_or(0).saturating_sub(steal0),
            t_sim,
            wall_s: (now_ns() - wall0) as f64 * 1e-9,
            loop_s: if self.t0 > 0 {
                now_ns().saturating_sub(self.t0) as f64 * 1e-9
            } else {
                0.0
            },
            final_q: self.model.q().to_vec(),
            final_qd: self.model.qd().to_vec(),
            round_trip_ns: h.round_trip.summary(),
            transport_out_ns: h.transport_out.summary(),
            compute_ns: h.compute.summary(),
            transport_back_ns: h.transport_back.summary(),
            wake_latency_ns: h.wake.summary(),
            period_jitter_ns: h.jitter.summary(),
            monitor_feed_batches: tap.batches,
            monitor_feed_dropped: tap.dropped,
            cpu_pct: 0.0,
            interrupted,
        }
    }

    /// The closing line, the histogram log and the JSON report.
    fn write_outputs(&self, report: &PlantReport, args: &LiveArgs) -> Result<()> {
        let c = &self.c;
        shared::say!(
            "plant: done: {} cycles, {} answered, {} deadline misses, {} fallback, {} rejected, {} stalls; round trip p50 {} p99 {}",
            c.cycles,
            c.answered,
            c.misses,
            c.fallback,
            c.rejected,
            c.stalls,
            shared::histogram::fmt_ns(report.round_trip_ns.p50),
            shared::histogram::fmt_ns(report.round_trip_ns.p99),
        );
        if let Some(path) = &args.hist_log {
            self.write_hist_log(path, report.loop_s);
        }
        if let Some(path) = &args.common.report {
            write_json(path, report)
                .map_err(|e| HiloError::file(path, "cannot write report", e))?;
        }
        Ok(())
    }

    fn write_hist_log(&self, path: &std::path::Path, loop_s: f64) {
        let h = &self.h;
        let d = Duration::from_secs_f64(loop_s.max(0.0));
        let comment = format!(
            "hilo plant: {} on {}, {}, {} Hz, {} cycles",
            self.sc.name,
            self.model.name(),
            self.plan.mode,
            self.sc.run.rate_hz,
            self.c.cycles
        );
        let hists = [
            ("round_trip", &h.round_trip, d),
            ("transport_out", &h.transport_out, d),
            ("compute", &h.compute, d),
            ("transport_back", &h.transport_back, d),
            ("wake_latency", &h.wake, d),
            ("period_jitter", &h.jitter, d),
        ];
        if let Err(e) = shared::histlog::write_interval_log(path, &comment, &hists) {
            shared::say!("plant: warning: {}: {e}", path.display());
        }
    }
}

fn fill_stats(m: &mut StatsMsg, h: &Hists, c: &Counters, now: u64) {
    m.t_ns = now;
    m.cycles = c.cycles;
    m.deadline_misses = c.misses;
    m.fallback_cycles = c.fallback;
    m.rejected_torques = c.rejected;
    m.hist[stat::ROUND_TRIP] = h.round_trip.summary().into();
    m.hist[stat::TRANSPORT_OUT] = h.transport_out.summary().into();
    m.hist[stat::TRANSPORT_BACK] = h.transport_back.summary().into();
    m.hist[stat::WAKE_LATENCY] = h.wake.summary().into();
    m.hist[stat::PERIOD_JITTER] = h.jitter.summary().into();
    m.hist[stat::COMPUTE] = h.compute.summary().into();
}
