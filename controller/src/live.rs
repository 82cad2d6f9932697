//! The live controller: wait for a state, compute τ, publish it with its timestamps
//! (receive r_k, compute c0_k..c1_k), publish telemetry, and keep the figures of the
//! run. What a received state calls for (a new run, an answer, a re-send from the
//! cache, the end) is decided by hilo-wire's [`ControllerCycle`].

use std::time::Duration;

use hilo_cli::args::{CommonArgs, WaitMode};
use hilo_model::model::{RobotModel, Vec4, NDOF};
use hilo_wire::cycle::{ControllerCycle, Event};
use hilo_wire::messages::{flags, role, stat, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg};
use hilo_wire::session::{self, Listen, Notif, Pub, Session, Sub, TelemetryPub};
use hilo_wire::telemetry;
use hilo_wire::WireError;
use shared::clock::{now_ns, sleep_until_ns};
use shared::error::{HiloError, Result};
use shared::histogram::LatencyHistogram;
use shared::report::{write_json, ControllerReport, Estimates};
use shared::scenario::Scenario;
use shared::signals;
use shared::wait::{SpinBudget, WakeMargin};

use crate::build::{chain_law, with_law, BuildOptions, ChainLaws, LawVisitor};
use crate::chain::{ChainCommand, ChainInput, ChainLaw};
use crate::law::Tunable;
use crate::law::{Command, ControlError, ControlLaw, LawInput};
use crate::tracking::{LyapunovWatch, RunMeans, TrackingWindow};
use crate::tuning::{Tunables, Tuning};
use hilo_model::rbd::{self, Data, MAX_DOF};

#[derive(clap::Args, Debug, Clone, Default)]
pub struct LiveArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub transport: hilo_cli::transport::TransportArgs,
    /// Keep running after the plant's final state (wait for the next plant run).
    #[arg(long)]
    pub stay: bool,
    /// Run the task-space law with its sub-task switched off (Ψ = 0): the comparison
    /// run of the manipulability experiment.
    #[arg(long)]
    pub no_subtask: bool,
    /// Start the estimates from the last Θ̂ published in this session (a restarted
    /// adaptive controller resumes instead of re-learning).
    #[arg(long)]
    pub resume: bool,
    /// When the plant dies or goes silent, keep waiting for a new plant instead of exiting.
    #[arg(long)]
    pub wait_for_plant: bool,
}

/// No state for this long (after the first) makes the controller look for the plant.
const PLANT_SILENT_NS: u64 = 2_000_000_000;

/// Θ̂ the plant latched from the last controller's telemetry, if any.
fn last_published_estimate(session: &str) -> Result<Option<Vec<f64>>> {
    let sess = Session::join(session, "controller-resume")?;
    let sub = session::subscriber(
        &sess.estimate()?,
        &session::service_name(session, "estimate"),
        1,
    )?;
    let until = now_ns() + 500_000_000;
    while now_ns() < until {
        if let Ok(Some(t)) = sub.receive() {
            let th = t.theta_hat();
            return Ok((!th.is_empty()).then(|| th.to_vec()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(None)
}

/// The SDK's entry point: a program of its own with `hilo controller`'s command line
/// (every [`LiveArgs`] flag, plus the user's `A`, e.g. `--kp`), handshake, timing
/// stamps, telemetry, report and restart behaviour, running the law `factory` builds
/// for the scenario (the model it returns is the one telemetry and the report use).
/// Returns the process exit code: `std::process::exit(controller::serve(…))`.
///
/// ```no_run
/// # use controller::law::*;
/// # #[derive(clap::Args, Debug)] struct Gains { #[arg(long, default_value_t = 80.0)] kp: f64 }
/// # struct MyLaw;
/// # impl ControlLaw for MyLaw {
/// #   fn name(&self) -> &'static str { "mine" }
/// #   fn start(&mut self, _: &LawInput) {}
/// #   fn update(&mut self, _: &LawInput, _: f64) -> Result<Command, ControlError> { unimplemented!() }
/// # }
/// fn main() {
///     std::process::exit(controller::serve("own-controller", |sc: &shared::scenario::Scenario, g: &Gains| {
///         let hilo_model::params::RobotParams::Planar4(p) = &sc.robot else {
///             return Err(format!("{}: this controller is for planar4", sc.file));
///         };
///         Ok((hilo_model::model::Planar4::new(p.clone()), MyLaw))
///     }))
/// }
/// ```
pub fn serve<A, F, R, L, E, const TD: usize, const NP: usize>(name: &'static str, factory: F) -> i32
where
    A: clap::Args + std::fmt::Debug,
    F: FnOnce(&Scenario, &A) -> std::result::Result<(R, L), E>,
    E: std::fmt::Display,
    R: RobotModel<TD, NP>,
    L: ControlLaw,
{
    #[derive(clap::Parser, Debug)]
    struct SdkCli<A: clap::Args> {
        #[command(flatten)]
        live: LiveArgs,
        #[command(flatten)]
        user: A,
    }
    hilo_cli::run_cli(name, std::env::args_os().skip(1), |mut cli: SdkCli<A>| {
        // Started by `hilo run`/`hilo test` from a scenario's `command`: the report
        // file is named in the environment, not on the command line.
        if cli.live.common.report.is_none() {
            cli.live.common.report = std::env::var_os("HILO_REPORT").map(Into::into);
        }
        let sc = cli.live.common.load_scenario()?;
        signals::install();
        if cli.live.resume {
            shared::say!("{name}: --resume: estimates are the law's own business here; ignored");
        }
        let (model, law) = factory(&sc, &cli.user).map_err(|e| HiloError::LawBuild {
            role: name,
            reason: e.to_string(),
        })?;
        run_with(model, law, &sc, &cli.live)
    })
}

pub fn run(args: &LiveArgs) -> Result<()> {
    let mut sc = args.common.load_scenario()?;
    signals::install();
    if args.resume {
        let np = n_params(&sc);
        match (last_published_estimate(&args.common.session)?, sc.controller.adaptation_mut()) {
            (Some(th), Some(ad)) if th.len() == np => {
                shared::say!("controller: resuming from the last published estimate ({} parameters)", th.len());
                ad.theta_hat0 = shared::scenario::ThetaHat0::Values(th);
            }
            (Some(th), Some(_)) => shared::say!(
                "controller: --resume: the published estimate has {} parameters, this robot {}; starting from the scenario's",
                th.len(),
                np
            ),
            (None, Some(_)) => shared::say!(
                "controller: --resume: no estimate published in session `{}`; starting from the scenario's",
                args.common.session
            ),
            (_, None) => shared::say!("controller: --resume: `{}` has no estimates; ignored", sc.controller.kind().as_str()),
        }
    }
    let opts = BuildOptions {
        subtask: !args.no_subtask,
    };
    match chain_law(&sc, opts)? {
        Some(ChainLaws::FlPd(law)) => return serve_loop(Chain::new(law), &sc, args),
        Some(ChainLaws::AdaptiveJoint(law)) => return serve_loop(Chain::new(law), &sc, args),
        Some(ChainLaws::AdaptiveTask(law)) => return serve_loop(Chain::new(law), &sc, args),
        Some(ChainLaws::Impedance(law)) => return serve_loop(Chain::new(law), &sc, args),
        None => {}
    }
    with_law(&sc, opts, Live { sc: &sc, args })?
}

/// Length of the scenario robot's Θ.
fn n_params(sc: &Scenario) -> usize {
    match &sc.urdf {
        Some(m) => 10 * m.nv(),
        None => hilo_model::model::AnyRobot::from_params(&sc.robot).n_params(),
    }
}

/// Runs the loop with whichever (model, law) the scenario configures.
struct Live<'a> {
    sc: &'a Scenario,
    args: &'a LiveArgs,
}

impl LawVisitor for Live<'_> {
    type Out = Result<()>;
    fn visit<R, L, const TD: usize, const NP: usize>(self, model: R, law: L) -> Result<()>
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw,
    {
        run_with(model, law, self.sc, self.args)
    }
}

struct Ports {
    state: Sub<StateMsg>,
    torque: Pub<TorqueMsg>,
    telemetry: TelemetryPub,
    stats: Pub<StatsMsg>,
    torque_notify: Notif,
    state_listen: Option<Listen>,
    /// Hybrid wait's state (None: `--wait spin|event`).
    hybrid: Option<Hybrid>,
}

/// The hybrid wait for states. Lockstep (or before the first paced state): spin for
/// the adaptive budget after the torque went out, then block. Paced: sleep until
/// `margin` before the next state is due (the last tick + the tick interval seen on
/// the wire), then spin until `after` past the due time, then block. Both follow
/// shared/src/wait.rs: `after` (a [`SpinBudget`]) learns from when states arrive
/// (after the torque went out, or after the due time); `margin` (a budgeted
/// [`WakeMargin`]) from how much earlier than the state's publication the sleep would
/// have had to end: its overshoot less the plant's own lateness (`t_pub − due`), so a
/// plant that came late asks the controller for less, and the mean spin before a
/// state stays within the wake budget.
struct Hybrid {
    after: SpinBudget,
    margin: WakeMargin,
    prev_seq: u64,
    prev_tick: u64,
    /// Tick interval of the paced plant, ns (0 = not known yet, or lockstep).
    period: u64,
    spent: Spent,
}

/// Where the paced hybrid wait's CPU went (printed at the end of the run).
#[derive(Default)]
struct Spent {
    /// Spinning for states (after the sleep, before blocking).
    spin_ns: u64,
    /// Waits that blocked on the event.
    blocked: u64,
    /// Sleeps that ended after the state was published.
    late: u64,
}

impl Hybrid {
    fn new(after_ns: u64, margin_cap_ns: u64, wake_budget_ns: u64) -> Hybrid {
        Hybrid {
            after: SpinBudget::new(after_ns),
            margin: WakeMargin::budgeted(margin_cap_ns, wake_budget_ns),
            prev_seq: 0,
            prev_tick: 0,
            period: 0,
            spent: Spent::default(),
        }
    }

    /// The state `s` due at `due` came after a sleep that overshot by `overshoot`:
    /// learn what margin would have caught its publication.
    #[inline]
    fn woke_for(&mut self, s: &StateMsg, due: u64, overshoot: u64) {
        let plant_late = s.t_pub_ns.saturating_sub(due);
        self.spent.late += (overshoot > self.margin.margin_ns() + plant_late) as u64;
        self.margin.observe(overshoot.saturating_sub(plant_late));
    }

    /// When the state after `last` is due (0: not paced, or unknown).
    #[inline]
    fn due_after(&self, last: &StateMsg) -> u64 {
        if self.period == 0 || last.flags & flags::LOCKSTEP != 0 || last.t_tick_ns == 0 {
            return 0;
        }
        last.t_tick_ns + self.period
    }

    /// One line: how much of `cpu_pct` (over `wall_ns`) was the wait's spin.
    fn print_spent(&self, cpu_pct: f64, wall_ns: u64) {
        let sp = &self.spent;
        shared::say!(
            "controller: cpu {cpu_pct:.1} % of a core: state spin {:.1} % ({} waits blocked, {} woke after the state, margin now {} µs), rest {:.1} %",
            shared::cpu::pct_of(sp.spin_ns, wall_ns),
            sp.blocked,
            sp.late,
            self.margin.margin_ns() / 1000,
            cpu_pct - shared::cpu::pct_of(sp.spin_ns, wall_ns),
        );
    }

    /// A state arrived at `now` (`from`: the due time, or when the wait started).
    #[inline]
    fn arrived(&mut self, s: &StateMsg, from: u64, now: u64) {
        self.after.observe(now.saturating_sub(from));
        if s.flags & flags::LOCKSTEP != 0 || s.t_tick_ns == 0 {
            self.period = 0;
        } else if s.seq == self.prev_seq + 1 && s.t_tick_ns > self.prev_tick && self.prev_tick != 0
        {
            self.period = s.t_tick_ns - self.prev_tick;
        }
        self.prev_seq = s.seq;
        self.prev_tick = s.t_tick_ns;
    }
}

/// `tel_values`: how many values each telemetry sample carries (the law's counts).
fn open_ports(
    sess: &Session,
    common: &CommonArgs,
    sc: &Scenario,
    tel_values: usize,
) -> Result<Ports> {
    let wait = common.wait;
    let n = |leaf: &str| session::service_name(&sess.name, leaf);
    let state_svc = sess.state()?;
    let torque_svc = sess.torque()?;
    let tel_svc = sess.telemetry()?;
    let stats_svc = sess.stats()?;
    let state_ev = sess.state_event()?;
    let torque_ev = sess.torque_event()?;
    Ok(Ports {
        state: session::subscriber(&state_svc, &n("state"), 4)?,
        torque: session::publisher(&torque_svc, &n("torque"))?,
        telemetry: session::telemetry_publisher(&tel_svc, &n("telemetry"), tel_values)?,
        stats: session::publisher(&stats_svc, &n("stats"))?,
        torque_notify: session::notifier(&torque_ev, &n("torque"))?,
        state_listen: match wait {
            WaitMode::Event | WaitMode::Hybrid => Some(session::listener(&state_ev, &n("state"))?),
            WaitMode::Spin => None,
        },
        hybrid: match wait {
            WaitMode::Hybrid => Some(Hybrid::new(
                common.spin_budget_ns()?,
                (sc.run.spin_margin_us * 1e3) as u64,
                common.wake_budget_ns(sc.run.period_ns())?,
            )),
            _ => None,
        },
    })
}

/// What waiting for the plant produced.
enum Next {
    /// The newest state is in the caller's buffer.
    State,
    /// SIGINT/SIGTERM.
    Stop,
    /// No state for `PLANT_SILENT_NS` and no live plant node in the session.
    PlantGone,
}

/// Wait for the newest state sample, copied into `rx` (`last_rx`: when the last one
/// came, 0 = never). `rx` is the caller's: no 464-byte message is built or moved per
/// cycle on the way to the law. `idle` runs now and then while no state comes (every
/// 10 ms blocked, every 1024 spins): `hilo param` requests are served then too.
fn next_state(
    ports: &mut Ports,
    sess: &Session,
    last_rx: u64,
    rx: &mut StateMsg,
    idle: &mut dyn FnMut(),
) -> Result<Next> {
    let mut spins: u32 = 0;
    let mut next_check = last_rx.saturating_add(PLANT_SILENT_NS);
    // Hybrid: when to wake (paced), and until when to spin before blocking.
    let (mut wake, from, spin_until) = match &ports.hybrid {
        Some(h) => {
            let due = h.due_after(rx);
            if due != 0 {
                let wake = due.saturating_sub(h.margin.margin_ns());
                (wake, due, due.saturating_add(h.after.budget_ns()))
            } else {
                let t = now_ns();
                (0, t, t.saturating_add(h.after.budget_ns()))
            }
        }
        None => (0, 0, 0),
    };
    // Hybrid: the sleep's overshoot (learned from once the state is in) and when the
    // spin began (counted until the state comes or the wait blocks).
    let mut overshoot = None;
    let mut spin_from = ports.hybrid.as_ref().map(|_| now_ns());
    loop {
        let mut got = false;
        // Drain: if we fell behind, answer the newest state, not a stale one. Only the
        // valid part is copied: the 16-joint padding never crosses the cores.
        while let Some(s) = ports.state.receive().map_err(|source| WireError::Receive {
            service: "state",
            source,
        })? {
            rx.copy_feedback_from(&s);
            got = true;
        }
        if got {
            if let Some(h) = &mut ports.hybrid {
                let now = now_ns();
                if let Some(o) = overshoot {
                    h.woke_for(rx, from, o);
                }
                if let Some(t) = spin_from {
                    h.spent.spin_ns += now.saturating_sub(t);
                }
                h.arrived(rx, from, now);
            }
            return Ok(Next::State);
        }
        if wake != 0 {
            // Paced hybrid: sleep until shortly before the state is due (once).
            if now_ns() < wake {
                sleep_until_ns(wake);
                let t = now_ns();
                overshoot = Some(t.saturating_sub(wake));
                spin_from = Some(t);
            }
            wake = 0;
            continue;
        }
        let block = match &ports.state_listen {
            Some(_) if ports.hybrid.is_some() => now_ns() >= spin_until,
            Some(_) => true,
            None => false,
        };
        let check_now = match (&ports.state_listen, block) {
            (Some(l), true) => {
                if let (Some(h), Some(t)) = (&mut ports.hybrid, spin_from.take()) {
                    h.spent.spin_ns += now_ns().saturating_sub(t);
                    h.spent.blocked += 1;
                }
                let _ = l.timed_wait(|_| {}, Duration::from_millis(10));
                true
            }
            _ => {
                std::hint::spin_loop();
                spins = spins.wrapping_add(1);
                // Check the flags now and then (an atomic load: cheap, no syscall).
                spins.is_multiple_of(1024)
            }
        };
        if check_now {
            idle();
            if signals::stop_requested() {
                return Ok(Next::Stop);
            }
            // Peer death: iceoryx2 tells nobody, so look. Only once a plant was seen.
            if last_rx != 0 && now_ns() >= next_check {
                next_check = now_ns() + PLANT_SILENT_NS;
                if !session::role_alive(&sess.cfg, "plant") {
                    return Ok(Next::PlantGone);
                }
            }
        }
    }
}

/// The law's once-a-cycle call (`start` is in [`Controller::begin_run`]).
#[inline]
fn law_update<L: ControlLaw>(
    law: &mut L,
    input: &LawInput,
    period: f64,
) -> std::result::Result<Command, ControlError> {
    law.update(input, period)
}

/// The law's input from a state whose joint count was checked.
fn law_input(s: &StateMsg) -> LawInput {
    LawInput {
        t: s.t_sim,
        q: Vec4::from_fn(|i, _| s.q[i]),
        qd: Vec4::from_fn(|i, _| s.qd[i]),
        f_ext: s.f_ext,
    }
}

fn run_with<R, L, const TD: usize, const NP: usize>(
    model: R,
    law: L,
    sc: &Scenario,
    args: &LiveArgs,
) -> Result<()>
where
    R: RobotModel<TD, NP>,
    L: ControlLaw,
{
    serve_loop(Seed::<R, L, TD, NP>::new(model, law), sc, args)
}

/// The loop around whatever [`Served`] law the scenario configured.
fn serve_loop<P: Served>(p: P, sc: &Scenario, args: &LiveArgs) -> Result<()> {
    let common = &args.common;
    // Across machines: the gateway carries the session's loop over Zenoh.
    let _gateway = args
        .transport
        .start_gateway("controller", &common.session)?;
    let sess = Session::join(&common.session, "controller")?;
    // Telemetry samples are sized to the law: q_des and the joint error, Θ̂, tunables.
    let tel_values = telemetry::values_len(
        p.n_joints(),
        p.theta_hat().len(),
        p.tunables().len().min(hilo_wire::params::MAX_TUNABLES),
    );
    let ports = open_ports(&sess, common, sc, tel_values)?;
    shared::realtime::apply("controller", common.cpu, common.fifo, common.mlock);
    shared::say!(
        "controller: session `{}`, {} on {}, waiting for the plant",
        sess.name,
        p.law_name(),
        p.robot_name()
    );
    let tuning = Tuning::new(&sess, &p)?;
    let mut c = Controller::new(p, sc, sess, ports, tuning);
    let cpu = shared::cpu::CpuMeter::start();
    let outcome = c.serve(args);
    let mut report = c.report();
    report.cpu_pct = cpu.pct();
    if let Some(h) = &c.ports.hybrid {
        h.print_spent(report.cpu_pct, now_ns().saturating_sub(cpu.wall0()));
    }
    c.write_report(&report, args)?;
    outcome
}

/// What the loop needs of the law it serves and of the model its telemetry uses.
/// Two implementations, both statically dispatched: [`Seed`] (a 4-DOF closed-form
/// model with a [`ControlLaw`]) and [`Chain`] (an n-joint [`ChainLaw`] on a URDF).
trait Served: Tunables {
    fn law_name(&self) -> &'static str;
    fn robot_name(&self) -> &str;
    fn n_joints(&self) -> usize;
    fn task_dim(&self) -> usize;
    /// The model's true Θ (configure time).
    fn theta_true(&self) -> Vec<f64>;
    /// Take the law's input from a state whose joint count was checked (outside the
    /// timed part, as before).
    fn take_state(&mut self, s: &StateMsg);
    /// The law's `start` at the input taken last.
    fn start(&mut self);
    /// The law's `update` at the input taken last: the timed part.
    fn update(&mut self, period: f64) -> std::result::Result<(), ControlError>;
    /// τ of the last successful update (n entries).
    fn tau(&self) -> &[f64];
    /// Telemetry of the last successful update.
    fn fill_telemetry(&mut self, tel: &mut TelemetryMsg, seq: u64, compute_ns: u64);
    fn t(&self) -> f64;
    fn theta_hat(&self) -> &[f64];
    fn lyapunov(&mut self, theta: &[f64]) -> Option<f64>;
    fn gamma_max(&self) -> f64;
}

/// A seed robot's closed-form model and its 4-DOF law (`TD`, `NP`: the model's task
/// dimension and parameter count).
struct Seed<R, L, const TD: usize, const NP: usize> {
    model: R,
    law: L,
    input: LawInput,
    cmd: Command,
}

impl<R, L, const TD: usize, const NP: usize> Seed<R, L, TD, NP> {
    fn new(model: R, law: L) -> Self {
        Seed {
            model,
            law,
            input: LawInput {
                t: 0.0,
                q: Vec4::zeros(),
                qd: Vec4::zeros(),
                f_ext: [0.0; 3],
            },
            cmd: Command {
                tau: Vec4::zeros(),
                q_des: None,
                x_des: None,
            },
        }
    }
}

impl<R, L, const TD: usize, const NP: usize> Served for Seed<R, L, TD, NP>
where
    R: RobotModel<TD, NP>,
    L: ControlLaw,
{
    fn law_name(&self) -> &'static str {
        self.law.name()
    }
    fn robot_name(&self) -> &str {
        self.model.name()
    }
    fn n_joints(&self) -> usize {
        NDOF
    }
    fn task_dim(&self) -> usize {
        TD
    }
    fn theta_true(&self) -> Vec<f64> {
        self.model.theta().iter().copied().collect()
    }
    #[inline]
    fn take_state(&mut self, s: &StateMsg) {
        self.input = law_input(s);
    }
    fn start(&mut self) {
        self.law.start(&self.input);
    }
    #[inline]
    fn update(&mut self, period: f64) -> std::result::Result<(), ControlError> {
        self.cmd = law_update(&mut self.law, &self.input, period)?;
        Ok(())
    }
    fn tau(&self) -> &[f64] {
        self.cmd.tau.as_slice()
    }
    fn fill_telemetry(&mut self, tel: &mut TelemetryMsg, seq: u64, compute_ns: u64) {
        fill_telemetry(
            tel,
            &self.model,
            &self.law,
            &self.cmd,
            &self.input,
            seq,
            compute_ns,
        );
    }
    fn t(&self) -> f64 {
        self.input.t
    }
    fn theta_hat(&self) -> &[f64] {
        self.law.theta_hat()
    }
    fn lyapunov(&mut self, theta: &[f64]) -> Option<f64> {
        self.law.lyapunov(theta)
    }
    fn gamma_max(&self) -> f64 {
        self.law.gamma_max()
    }
}

/// A seed law's tunable parameters are its own.
impl<R, L: ControlLaw, const TD: usize, const NP: usize> Tunables for Seed<R, L, TD, NP> {
    fn name(&self) -> &'static str {
        self.law.name()
    }
    fn tunables(&self) -> &'static [Tunable] {
        self.law.tunables()
    }
    fn param(&self, i: usize) -> f64 {
        self.law.param(i)
    }
    fn set_param(&mut self, i: usize, v: f64) {
        self.law.set_param(i, v)
    }
}

/// An n-joint chain law's tunable parameters are its own.
impl<L: ChainLaw> Tunables for Chain<L> {
    fn name(&self) -> &'static str {
        self.law.name()
    }
    fn tunables(&self) -> &'static [Tunable] {
        self.law.tunables()
    }
    fn param(&self, i: usize) -> f64 {
        self.law.param(i)
    }
    fn set_param(&mut self, i: usize, v: f64) {
        self.law.set_param(i, v)
    }
}

/// An n-joint law on a URDF chain, with a workspace of its own for the telemetry's
/// kinematics (the tip position of q and of q_d, the manipulability).
struct Chain<L> {
    law: L,
    data: Data,
    theta_true: Vec<f64>,
    input: ChainInput,
    cmd: ChainCommand,
}

impl<L: ChainLaw> Chain<L> {
    fn new(law: L) -> Self {
        let m = law.model();
        Chain {
            data: Data::new(m),
            theta_true: m.parameters(),
            input: ChainInput::new(
                0.0,
                &[0.0; MAX_DOF][..m.nv()],
                &[0.0; MAX_DOF][..m.nv()],
                [0.0; 3],
            ),
            cmd: ChainCommand::default(),
            law,
        }
    }
}

impl<L: ChainLaw> Served for Chain<L> {
    fn law_name(&self) -> &'static str {
        self.law.name()
    }
    fn robot_name(&self) -> &str {
        &self.law.model().name
    }
    fn n_joints(&self) -> usize {
        self.law.model().nv()
    }
    fn task_dim(&self) -> usize {
        3
    }
    fn theta_true(&self) -> Vec<f64> {
        self.theta_true.clone()
    }
    #[inline]
    fn take_state(&mut self, s: &StateMsg) {
        let n = s.n_joints as usize;
        self.input = ChainInput::new(s.t_sim, &s.q[..n], &s.qd[..n], s.f_ext);
    }
    fn start(&mut self) {
        self.law.start(&self.input);
    }
    #[inline]
    fn update(&mut self, period: f64) -> std::result::Result<(), ControlError> {
        self.cmd = *self.law.update(&self.input, period)?;
        Ok(())
    }
    fn tau(&self) -> &[f64] {
        &self.cmd.tau[..self.input.n]
    }
    fn fill_telemetry(&mut self, tel: &mut TelemetryMsg, seq: u64, compute_ns: u64) {
        let n = self.input.n;
        let model = self.law.model();
        tel.seq = seq;
        tel.t_sim = self.input.t;
        tel.compute_ns = compute_ns;
        // An absent joint reference is NaN in q_des and joint_err (as `fill_telemetry`).
        let q_des = self.cmd.q_des.unwrap_or([f64::NAN; MAX_DOF]);
        let mut e = [0.0; MAX_DOF];
        for (i, e) in e[..n].iter_mut().enumerate() {
            *e = q_des[i] - self.input.q[i];
        }
        tel.set_joints(&q_des[..n], &e[..n]);
        // A task-space law says what it aims at; for a joint-space law it is h(q_d).
        let xd = match (self.cmd.x_des, self.cmd.q_des) {
            (Some(xd), _) => xd,
            (None, Some(qd)) => {
                rbd::forward_kinematics(model, &mut self.data, &qd[..n]);
                self.data.o_m_tip.p.into()
            }
            (None, None) => [f64::NAN; 3],
        };
        // Last: the Jacobian's FK leaves the measured tip in data.
        rbd::tip_jacobian(model, &mut self.data, self.input.q());
        let x = self.data.o_m_tip.p;
        tel.task_dim = 3;
        tel.x_m = self.law.reference_model_position().unwrap_or([f64::NAN; 3]);
        for i in 0..3 {
            tel.x[i] = x[i];
            tel.x_des[i] = xd[i];
            tel.task_err[i] = xd[i] - x[i];
        }
        let jv = self.data.j.fixed_rows::<3>(0);
        let a = jv * jv.transpose();
        tel.manipulability = a.determinant().max(0.0).sqrt();
        tel.set_theta_hat(self.law.theta_hat());
        tel.theta_hat_dot_norm = self.law.theta_hat_dot_norm();
    }
    fn t(&self) -> f64 {
        self.input.t
    }
    fn theta_hat(&self) -> &[f64] {
        self.law.theta_hat()
    }
    fn lyapunov(&mut self, theta: &[f64]) -> Option<f64> {
        self.law.lyapunov(theta)
    }
    fn gamma_max(&self) -> f64 {
        self.law.gamma_max()
    }
}

/// One controller run: everything the loop touches, allocated before the first state.
struct Controller<P> {
    p: P,
    sess: Session,
    ports: Ports,
    cycle: ControllerCycle,
    compute: LatencyHistogram,
    tracking: TrackingWindow,
    means: RunMeans,
    /// The Lyapunov oracle (adaptive laws), restarted with the law on a new run.
    lyapunov: LyapunovWatch,
    /// The model's true Θ, for the oracle and the report.
    theta_true: Vec<f64>,
    /// Control period, s (the law's `update` argument).
    period: f64,
    tel: TelemetryMsg,
    /// A failed telemetry send was said (once).
    tel_error_said: bool,
    /// The tunable parameters' server (`hilo param`).
    tuning: Tuning,
    stats_msg: StatsMsg,
    cycles: u64,
    update_errors: u64,
    last_stats: u64,
}

impl<P: Served> Controller<P> {
    fn new(p: P, sc: &Scenario, sess: Session, ports: Ports, tuning: Tuning) -> Self {
        let mut tel = TelemetryMsg::zeroed();
        tel.task_dim = p.task_dim() as u32;
        let theta_true = p.theta_true();
        Controller {
            p,
            tuning,
            sess,
            ports,
            cycle: ControllerCycle::new(now_ns()),
            compute: LatencyHistogram::new(),
            // The last 2 s (TrackingWindow falls back to the last half of a shorter run).
            tracking: TrackingWindow::new(sc.run.rate_hz, 2.0),
            means: RunMeans::new(sc.run.rate_hz),
            lyapunov: LyapunovWatch::new(),
            theta_true,
            period: sc.run.dt(),
            tel,
            tel_error_said: false,
            stats_msg: StatsMsg::zeroed(role::CONTROLLER),
            cycles: 0,
            update_errors: 0,
            last_stats: now_ns(),
        }
    }

    /// Answer states until the run is over, a stop is asked, or the plant is gone.
    fn serve(&mut self, args: &LiveArgs) -> Result<()> {
        let mut last_rx: u64 = 0;
        let mut s = StateMsg::zeroed();
        loop {
            let (law, tuning, cycles) = (&mut self.p, &mut self.tuning, self.cycles);
            let mut idle = || tuning.poll(law, cycles);
            match next_state(&mut self.ports, &self.sess, last_rx, &mut s, &mut idle)? {
                Next::State => {}
                Next::Stop => return Ok(()),
                Next::PlantGone => {
                    let secs = PLANT_SILENT_NS / 1_000_000_000;
                    if !args.wait_for_plant {
                        shared::say!("controller: the plant is gone (no state for {secs} s, no live plant node); exiting");
                        return Err(WireError::PeerGone {
                            session: self.sess.name.clone(),
                            role: "plant",
                        }
                        .into());
                    }
                    shared::say!("controller: the plant is gone (no state for {secs} s, no live plant node); waiting for a new one");
                    last_rx = 0;
                    self.cycle.plant_gone();
                    continue;
                }
            }
            let t_recv = now_ns();
            last_rx = t_recv;
            match self.cycle.on_state(&s) {
                Event::Final if args.stay => {}
                Event::Final => return Ok(()),
                Event::Resend(t) => self.send_torque(&t)?,
                Event::NewRun { previous } => {
                    if previous.is_some() {
                        shared::say!("controller: a new plant run started; following it");
                    }
                    self.check_joints(&s)?;
                    self.begin_run(&s);
                    self.answer(&s, t_recv)?;
                }
                Event::Compute => {
                    self.check_joints(&s)?;
                    self.answer(&s, t_recv)?;
                }
            }
        }
    }

    /// A new plant run (first state, or a restart): the law starts afresh at the run's
    /// first state (ros2_control's on_activate), and so does the Lyapunov oracle.
    fn begin_run(&mut self, s: &StateMsg) {
        self.p.take_state(s);
        self.p.start();
        self.lyapunov.restart();
    }

    /// A state for another robot (joint count) is a configuration error: say which.
    #[inline]
    fn check_joints(&self, s: &StateMsg) -> Result<()> {
        let n = self.p.n_joints();
        if s.n_joints as usize == n {
            return Ok(());
        }
        Err(WireError::JointCount {
            service: "state",
            role: "controller",
            expected: n,
            got: s.n_joints as usize,
        }
        .into())
    }

    fn send_torque(&self, t: &TorqueMsg) -> Result<()> {
        session::send_valid(&self.ports.torque, t)?;
        let _ = self.ports.torque_notify.notify();
        Ok(())
    }

    /// Compute τ for `s`, send it, then telemetry and the once-a-second stats.
    fn answer(&mut self, s: &StateMsg, t_recv: u64) -> Result<()> {
        self.p.take_state(s);
        // The performance-critical part, and the only part the compute time covers.
        let c0 = now_ns();
        let result = self.p.update(self.period);
        let c1 = now_ns();
        let ok = match result {
            Ok(()) => true,
            Err(e) => {
                // No torque for this state. Say so explicitly with a NaN torque, which
                // the plant rejects and covers with its fallback (silence would stall
                // a lockstep plant, which waits for every answer).
                if self.update_errors == 0 {
                    shared::say!(
                        "controller: no torque for state {} (t = {:.3} s): {e}; the plant's fallback takes over",
                        s.seq, s.t_sim
                    );
                }
                self.update_errors += 1;
                false
            }
        };
        let mut msg = self.cycle.answer_for(s, t_recv);
        msg.t_compute_start_ns = c0;
        msg.t_compute_end_ns = c1;
        if ok {
            msg.set_tau(self.p.tau());
        } else {
            msg.set_tau(&[f64::NAN; MAX_DOF][..self.p.n_joints()]);
        }
        self.send_torque(&msg)?;
        self.cycle.sent(&msg);
        self.cycles += 1;
        self.compute.record(c1 - c0);
        self.tuning.computed(&self.p, s.seq, self.cycles);
        if ok {
            // Telemetry after the torque is out: never delays the plant.
            self.publish_telemetry(s.seq, c1 - c0);
        }
        self.send_stats_now_and_then(c1);
        // Between two cycles: this one's torque is out, the next state not yet in.
        self.tuning.poll(&mut self.p, self.cycles);
        Ok(())
    }

    fn publish_telemetry(&mut self, seq: u64, compute_ns: u64) {
        self.p.fill_telemetry(&mut self.tel, seq, compute_ns);
        self.tuning.fill_telemetry(&self.p, &mut self.tel);
        let v = self.p.lyapunov(&self.theta_true);
        self.lyapunov.push(v, self.p.theta_hat(), &self.theta_true);
        let tel = &self.tel;
        let td = self.p.task_dim().min(3);
        let task_err = tel.task_err[..td].iter().map(|e| e * e).sum::<f64>().sqrt();
        let n = self.p.n_joints();
        self.tracking.push(&tel.joint_err[..n], task_err);
        if tel.x_m[0].is_finite() {
            // How far the tip is from the reference model it is made to follow.
            let d = (0..td)
                .map(|i| (tel.x[i] - tel.x_m[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            self.tracking.push_model_err(d);
        }
        self.means.push(
            self.p.t(),
            tel.theta_hat_dot_norm,
            tel.manipulability,
            self.p.theta_hat(),
        );
        // Packed to the law's counts (hilo_wire::telemetry): a 4-joint law's sample is
        // a few hundred bytes, not the 1.8 KB of a 16-joint one.
        if let Err(e) = session::send_telemetry(&self.ports.telemetry, &self.tel) {
            if !self.tel_error_said {
                shared::say!("controller: telemetry not sent: {e} (further failures silently)");
                self.tel_error_said = true;
            }
        }
    }

    fn send_stats_now_and_then(&mut self, now: u64) {
        if now - self.last_stats >= 1_000_000_000 {
            self.last_stats = now;
            self.stats_msg.t_ns = now;
            self.stats_msg.cycles = self.cycles;
            self.stats_msg.hist[stat::COMPUTE] = self.compute.summary().into();
            let _ = session::send(&self.ports.stats, self.stats_msg);
        }
    }

    fn report(&self) -> ControllerReport {
        let theta_true = self.theta_true.clone();
        let theta_hat: Vec<f64> = self.p.theta_hat().to_vec();
        let rel_err_final = relative_error(&theta_hat, &theta_true);
        ControllerReport {
            controller: self.p.law_name().into(),
            cycles: self.cycles,
            resent: self.cycle.resent(),
            compute_ns: self.compute.summary(),
            tracking: self.tracking.summary(),
            estimates: Estimates {
                theta_true,
                theta_hat_final: theta_hat,
                rel_err_final,
                theta_hat_dot_norm_first_s: self.means.rate_first_s(),
                theta_hat_dot_norm_last_s: self.means.rate_last_s(),
                theta_hat_norm_max: self.means.theta_hat_norm_max(),
                lyapunov_initial: self.lyapunov.initial(),
                lyapunov_max_rise: self.lyapunov.max_rise(),
                theta_tilde_norm_max: self.lyapunov.theta_tilde_norm_max(),
                theta_tilde_bound: self.lyapunov.theta_tilde_bound(self.p.gamma_max()),
            },
            manipulability_mean: self.means.manipulability_mean(),
            update_errors: self.update_errors,
            cpu_pct: 0.0,
        }
    }

    fn write_report(&self, report: &ControllerReport, args: &LiveArgs) -> Result<()> {
        shared::say!(
            "controller: done: {} cycles, compute p50 {} p99 {}, joint RMS error {:.3e} rad over the last {:.1} s",
            self.cycles,
            shared::histogram::fmt_ns(report.compute_ns.p50),
            shared::histogram::fmt_ns(report.compute_ns.p99),
            report.tracking.rms_joint_rad,
            report.tracking.window_s
        );
        if let Some(path) = &args.common.report {
            write_json(path, report)
                .map_err(|e| HiloError::file(path, "cannot write report", e))?;
        }
        Ok(())
    }
}

/// ‖Θ̂ − Θ‖ / ‖Θ‖ (0 when there is nothing to compare).
fn relative_error(theta_hat: &[f64], theta_true: &[f64]) -> f64 {
    if theta_hat.len() != theta_true.len() || theta_hat.is_empty() {
        return 0.0;
    }
    let num: f64 = theta_hat
        .iter()
        .zip(theta_true)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = theta_true.iter().map(|b| b * b).sum::<f64>().sqrt();
    num / den
}

/// Telemetry of one cycle. An absent joint reference (task-space laws) is sent as NaN
/// in every `q_des` and `joint_err` entry: "absent", never a fake 0 (the monitor and
/// the summary show "–"/`null` for it).
fn fill_telemetry<R, L, const TD: usize, const NP: usize>(
    tel: &mut TelemetryMsg,
    model: &R,
    law: &L,
    cmd: &Command,
    x: &LawInput,
    seq: u64,
    compute_ns: u64,
) where
    R: RobotModel<TD, NP>,
    L: ControlLaw,
{
    tel.seq = seq;
    tel.t_sim = x.t;
    tel.compute_ns = compute_ns;
    let qd = cmd.q_des.unwrap_or(Vec4::repeat(f64::NAN));
    let e = qd - x.q;
    tel.set_joints(qd.as_slice(), e.as_slice());
    let xe = model.forward_kinematics(&x.q);
    // Task-space laws say what they aim at; for joint-space laws it is h(q_d).
    let xd = cmd.x_des.unwrap_or_else(|| {
        let h = model.forward_kinematics(&qd);
        std::array::from_fn(|i| if i < TD { h[i] } else { 0.0 })
    });
    for i in 0..TD.min(3) {
        tel.x[i] = xe[i];
        tel.x_des[i] = xd[i];
        tel.task_err[i] = xd[i] - xe[i];
    }
    tel.x_m = law.reference_model_position().unwrap_or([f64::NAN; 3]);
    tel.manipulability = hilo_model::model::manipulability(&model.jacobian(&x.q));
    tel.set_theta_hat(law.theta_hat());
    tel.theta_hat_dot_norm = law.theta_hat_dot_norm();
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::wait::{affordable_margin, MARGIN_MIN_NS, MARGIN_SLACK_NS, MARGIN_WINDOW};

    /// A paced state of tick `k` (1 ms period) published `late` after its tick.
    fn state(k: u64, late: u64) -> StateMsg {
        let mut s = StateMsg::zeroed();
        s.seq = k;
        s.t_tick_ns = k * 1_000_000;
        s.t_pub_ns = s.t_tick_ns + late;
        s
    }

    #[test]
    fn the_margin_learns_the_overshoot_less_the_plants_lateness() {
        // Sleeps overshoot by 70 µs, the plant publishes 30 µs after its tick: a
        // margin of 40 µs would have caught every state (the raw overshoot would ask
        // for 80 µs); the budget could buy 25 µs more, the tail rule caps it first.
        let mut h = Hybrid::new(50_000, 500_000, 25_000);
        assert_eq!(h.margin.margin_ns(), 25_000, "starts at the wake budget");
        for k in 1..=MARGIN_WINDOW as u64 {
            let s = state(k, 30_000);
            h.woke_for(&s, s.t_tick_ns, 70_000);
        }
        assert_eq!(h.margin.margin_ns(), 40_000 + 5_000 + MARGIN_SLACK_NS);
        assert_eq!(
            h.spent.late, MARGIN_WINDOW as u64,
            "the 25 µs start was late for all"
        );
        // A plant later than the controller's overshoot asks for no margin at all.
        for k in 1..=MARGIN_WINDOW as u64 {
            let s = state(k, 120_000);
            h.woke_for(&s, s.t_tick_ns, 70_000);
        }
        assert_eq!(h.margin.margin_ns(), MARGIN_MIN_NS);
        // Half the states 40 µs away, half 400 µs: the budget, not the tail, decides.
        for k in 1..=MARGIN_WINDOW as u64 {
            let s = state(k, 30_000);
            h.woke_for(&s, s.t_tick_ns, if k % 2 == 0 { 70_000 } else { 430_000 });
        }
        let mut w = [40_000u64; MARGIN_WINDOW];
        w[MARGIN_WINDOW / 2..].fill(400_000);
        assert_eq!(h.margin.margin_ns(), affordable_margin(&w, 25_000));
        assert_eq!(h.margin.margin_ns(), 90_000);
    }

    #[test]
    fn the_tick_interval_is_read_off_consecutive_states() {
        let mut h = Hybrid::new(50_000, 500_000, 25_000);
        let (a, b) = (state(7, 0), state(8, 0));
        h.arrived(&a, 0, 0);
        assert_eq!(h.due_after(&a), 0, "one state: no period yet");
        h.arrived(&b, 0, 0);
        assert_eq!(h.due_after(&b), 9_000_000);
    }
}
