//! The live controller: wait for a state, compute τ, publish it with the timestamps
//! of DESIGN.md §5, publish telemetry, and keep the figures of the run.

use std::time::Duration;

use nalgebra::SVector;
use shared::args::{CommonArgs, WaitMode};
use shared::clock::now_ns;
use shared::error::{HiloError, Result};
use shared::histogram::LatencyHistogram;
use shared::messages::{
    flags, role, stat, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg, MAX_PARAMS,
};
use shared::model::{RobotModel, Vec4};
use shared::report::{write_json, ControllerReport, Estimates};
use shared::scenario::Scenario;
use shared::session::{self, Listen, Notif, Pub, Session, Sub};
use shared::signals;

use crate::build::{with_law, BuildOptions, LawVisitor};
use crate::law::{Command, ControlLaw, LawInput};
use crate::tracking::{LyapunovWatch, RunMeans, TrackingWindow};

#[derive(clap::Args, Debug, Clone, Default)]
pub struct LiveArgs {
    #[command(flatten)]
    pub common: CommonArgs,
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
            let n = (t.n_theta as usize).min(t.theta_hat.len());
            return Ok((n > 0).then(|| t.theta_hat[..n].to_vec()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(None)
}

pub fn run(args: &LiveArgs) -> Result<()> {
    let mut sc = args.common.load_scenario()?;
    signals::install();
    if args.resume {
        match (last_published_estimate(&args.common.session)?, sc.controller.adaptation.as_mut()) {
            (Some(th), Some(ad)) if th.len() == shared::model::AnyRobot::from_params(&sc.robot).n_params() => {
                eprintln!("controller: resuming from the last published estimate ({} parameters)", th.len());
                ad.theta_hat0 = shared::scenario::ThetaHat0::Values(th);
            }
            (Some(th), Some(_)) => eprintln!(
                "controller: --resume: the published estimate has {} parameters, this robot {}; starting from the scenario's",
                th.len(),
                shared::model::AnyRobot::from_params(&sc.robot).n_params()
            ),
            (None, Some(_)) => eprintln!(
                "controller: --resume: no estimate published in session `{}`; starting from the scenario's",
                args.common.session
            ),
            (_, None) => eprintln!("controller: --resume: `{}` has no estimates; ignored", sc.controller.kind.as_str()),
        }
    }
    let opts = BuildOptions {
        subtask: !args.no_subtask,
    };
    with_law(&sc, opts, Live { sc: &sc, args })?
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
    telemetry: Pub<TelemetryMsg>,
    stats: Pub<StatsMsg>,
    torque_notify: Notif,
    state_listen: Option<Listen>,
}

fn open_ports(sess: &Session, wait: WaitMode) -> Result<Ports> {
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
        telemetry: session::publisher(&tel_svc, &n("telemetry"))?,
        stats: session::publisher(&stats_svc, &n("stats"))?,
        torque_notify: torque_ev
            .notifier_builder()
            .create()
            .map_err(|e| HiloError::ipc(n("torque"), format!("notifier: {e:?}")))?,
        state_listen: match wait {
            WaitMode::Event => Some(
                state_ev
                    .listener_builder()
                    .create()
                    .map_err(|e| HiloError::ipc(n("state"), format!("listener: {e:?}")))?,
            ),
            WaitMode::Spin => None,
        },
    })
}

/// Wait for the newest state sample, or `None` when asked to stop.
/// What waiting for the plant produced.
enum Next {
    State(StateMsg),
    /// SIGINT/SIGTERM.
    Stop,
    /// No state for `PLANT_SILENT_NS` and no live plant node in the session.
    PlantGone,
}

fn next_state(ports: &Ports, sess: &Session, last_rx: u64) -> Result<Next> {
    let mut spins: u32 = 0;
    let mut next_check = last_rx.saturating_add(PLANT_SILENT_NS);
    loop {
        let mut newest: Option<StateMsg> = None;
        // Drain: if we fell behind, answer the newest state, not a stale one.
        while let Some(s) = ports
            .state
            .receive()
            .map_err(|e| HiloError::ipc("state", format!("receive: {e:?}")))?
        {
            newest = Some(*s);
        }
        if let Some(st) = newest {
            return Ok(Next::State(st));
        }
        let check_now = match &ports.state_listen {
            Some(l) => {
                let _ = l.timed_wait(|_| {}, Duration::from_millis(10));
                true
            }
            None => {
                std::hint::spin_loop();
                spins = spins.wrapping_add(1);
                // Check the flags now and then (an atomic load: cheap, no syscall).
                spins.is_multiple_of(1024)
            }
        };
        if check_now {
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

fn run_with<R, L, const TD: usize, const NP: usize>(
    model: R,
    mut law: L,
    sc: &Scenario,
    args: &LiveArgs,
) -> Result<()>
where
    R: RobotModel<TD, NP>,
    L: ControlLaw,
{
    let common = &args.common;
    let sess = Session::join(&common.session, "controller")?;
    let ports = open_ports(&sess, common.wait)?;
    shared::realtime::apply("controller", common.cpu, common.fifo, common.mlock);
    let controller_id = now_ns();
    eprintln!(
        "controller: session `{}`, {} on {}, waiting for the plant",
        sess.name,
        law.name(),
        model.name()
    );

    // Everything the loop touches is allocated here.
    let mut compute = LatencyHistogram::new();
    // The last 2 s (TrackingWindow falls back to the last half of a shorter run).
    let window_s = 2.0;
    let mut tracking = TrackingWindow::new(sc.run.rate_hz, window_s);
    let mut tel = TelemetryMsg::zeroed();
    tel.task_dim = TD as u32;
    let mut stats_msg = StatsMsg::zeroed(role::CONTROLLER);
    let mut last: Option<TorqueMsg> = None;
    let mut cycles: u64 = 0;
    let mut resent: u64 = 0;
    let mut last_stats = now_ns();
    let mut run_id: u64 = 0;
    let mut update_errors: u64 = 0;
    let mut means = RunMeans::new(sc.run.rate_hz);
    let theta_true: Vec<f64> = model.theta().iter().copied().collect();
    let mut lyapunov = LyapunovWatch::new();

    let mut last_rx: u64 = 0;
    let mut exit_error: Option<HiloError> = None;
    loop {
        let s = match next_state(&ports, &sess, last_rx)? {
            Next::State(s) => s,
            Next::Stop => break,
            Next::PlantGone if args.wait_for_plant => {
                eprintln!("controller: the plant is gone (no state for {} s, no live plant node); waiting for a new one", PLANT_SILENT_NS / 1_000_000_000);
                last_rx = 0;
                last = None;
                continue;
            }
            Next::PlantGone => {
                eprintln!("controller: the plant is gone (no state for {} s, no live plant node); exiting", PLANT_SILENT_NS / 1_000_000_000);
                exit_error = Some(HiloError::Io("the plant died".into()));
                break;
            }
        };
        let t_recv = now_ns();
        last_rx = t_recv;
        if s.flags & flags::FINAL != 0 {
            if args.stay {
                last = None;
                continue;
            }
            break;
        }
        if s.run_id != run_id {
            if run_id != 0 {
                eprintln!("controller: a new plant run started; following it");
            }
            run_id = s.run_id;
            last = None;
            begin_run(&mut law, &mut lyapunov, &s);
        }
        // The plant re-sends a state while it waits: answer it again, identically.
        if let Some(prev) = last {
            if prev.seq == s.seq && prev.run_id == s.run_id {
                let mut again = prev;
                again.t_state_pub_ns = s.t_pub_ns;
                session::send(&ports.torque, again)?;
                let _ = ports.torque_notify.notify();
                resent += 1;
                continue;
            }
        }
        let input = LawInput {
            t: s.t_sim,
            q: Vec4::from(s.q),
            qd: Vec4::from(s.qd),
            f_ext: s.f_ext,
        };

        // The performance-critical part, and the only part the compute time covers.
        let c0 = now_ns();
        let result = law.update(&input, sc.run.dt());
        let c1 = now_ns();
        let (tau, cmd) = match result {
            Ok(cmd) => (cmd.tau, Some(cmd)),
            Err(e) => {
                // No torque for this state. Say so explicitly with a NaN torque, which
                // the plant rejects and covers with its fallback (silence would stall
                // a lockstep plant, which waits for every answer).
                if update_errors == 0 {
                    eprintln!(
                        "controller: no torque for state {} (t = {:.3} s): {e}; the plant's fallback takes over",
                        s.seq, s.t_sim
                    );
                }
                update_errors += 1;
                (Vec4::repeat(f64::NAN), None)
            }
        };

        let msg = TorqueMsg {
            seq: s.seq,
            run_id: s.run_id,
            t_state_pub_ns: s.t_pub_ns,
            t_recv_ns: t_recv,
            t_compute_start_ns: c0,
            t_compute_end_ns: c1,
            tau: tau.into(),
            controller_id,
        };
        session::send(&ports.torque, msg)?;
        let _ = ports.torque_notify.notify();
        last = Some(msg);
        cycles += 1;
        compute.record(c1 - c0);
        let Some(cmd) = cmd else {
            continue;
        };

        // Telemetry (after the torque is out: never delays the plant).
        fill_telemetry(&mut tel, &model, &law, &cmd, &input, s.seq, c1 - c0);
        lyapunov.push(law.lyapunov(&theta_true), law.theta_hat(), &theta_true);
        let task_err = SVector::<f64, TD>::from_fn(|i, _| tel.task_err[i]).norm();
        tracking.push(&tel.joint_err, task_err);
        means.push(
            input.t,
            tel.theta_hat_dot_norm,
            tel.manipulability,
            law.theta_hat(),
        );
        let _ = session::send(&ports.telemetry, tel);

        if c1 - last_stats >= 1_000_000_000 {
            last_stats = c1;
            stats_msg.t_ns = c1;
            stats_msg.cycles = cycles;
            stats_msg.hist[stat::COMPUTE] = compute.summary().into();
            let _ = session::send(&ports.stats, stats_msg);
        }
    }

    let theta_hat: Vec<f64> = law.theta_hat().to_vec();
    let rel_err_final = if theta_hat.len() == theta_true.len() && !theta_hat.is_empty() {
        let num: f64 = theta_hat
            .iter()
            .zip(&theta_true)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let den: f64 = theta_true.iter().map(|b| b * b).sum::<f64>().sqrt();
        num / den
    } else {
        0.0
    };
    let report = ControllerReport {
        controller: law.name().into(),
        cycles,
        resent,
        compute_ns: compute.summary(),
        tracking: tracking.summary(),
        estimates: Estimates {
            theta_true,
            theta_hat_final: theta_hat,
            rel_err_final,
            theta_hat_dot_norm_first_s: means.rate_first_s(),
            theta_hat_dot_norm_last_s: means.rate_last_s(),
            theta_hat_norm_max: means.theta_hat_norm_max(),
            lyapunov_initial: lyapunov.initial(),
            lyapunov_max_rise: lyapunov.max_rise(),
            theta_tilde_norm_max: lyapunov.theta_tilde_norm_max(),
            theta_tilde_bound: lyapunov.theta_tilde_bound(law.gamma_max()),
        },
        manipulability_mean: means.manipulability_mean(),
        update_errors,
    };
    eprintln!(
        "controller: done: {} cycles, compute p50 {} p99 {}, joint RMS error {:.3e} rad over the last {:.1} s",
        cycles,
        shared::histogram::fmt_ns(report.compute_ns.p50),
        shared::histogram::fmt_ns(report.compute_ns.p99),
        report.tracking.rms_joint_rad,
        report.tracking.window_s
    );
    if let Some(path) = &common.report {
        write_json(path, &report)
            .map_err(|e| HiloError::Io(format!("{}: cannot write report: {e}", path.display())))?;
    }
    match exit_error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A new plant run (first state, or a restart): the law starts afresh at the run's
/// first state (ros2_control's on_activate), and so does the Lyapunov oracle.
fn begin_run<L: ControlLaw>(law: &mut L, lyapunov: &mut LyapunovWatch, s: &StateMsg) {
    law.start(&LawInput {
        t: s.t_sim,
        q: Vec4::from(s.q),
        qd: Vec4::from(s.qd),
        f_ext: s.f_ext,
    });
    lyapunov.restart();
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
    let absent = Vec4::repeat(f64::NAN);
    let qd = cmd.q_des.unwrap_or(absent);
    tel.q_des = qd.into();
    tel.joint_err = (qd - x.q).into();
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
    tel.manipulability = shared::model::manipulability(&model.jacobian(&x.q));
    let th = law.theta_hat();
    tel.n_theta = th.len().min(MAX_PARAMS) as u32;
    tel.theta_hat[..tel.n_theta as usize].copy_from_slice(&th[..tel.n_theta as usize]);
    tel.theta_hat_dot_norm = law.theta_hat_dot_norm();
}
