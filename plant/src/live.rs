//! The live plant: publishes the state at each tick, waits for the torque that
//! answers it, validates it, integrates, and measures every stage (docs/design.md §5).

use std::time::Duration;

use hilo_cli::args::{CommonArgs, WaitMode};
use shared::clock::{now_ns, sleep_then_spin_until, steal_ns};
use shared::error::{HiloError, Result};
use shared::histogram::LatencyHistogram;
use shared::messages::{
    flags, put_str, role, stat, PlantInfoMsg, StateMsg, StatsMsg, TorqueMsg, MAX_PARAMS,
};
use shared::model::{Planar4, Quanser4, RobotModel, Vec4};
use shared::params::RobotParams;
use shared::report::{write_json, PlantReport};
use shared::scenario::Scenario;
use shared::session::{self, Listen, Notif, Pub, Session, Sub};
use shared::signals;

use crate::external_force::{joint_torque, ForceProfile};
use crate::fallback::{validate, Applied, Fallback, Fault};
use crate::integrator::rk4_substeps;
use crate::tap::Tap;

/// A wake-up this late is a stall of the machine, not scheduling noise.
const STALL_NS: u64 = 10_000_000;
/// No torque for this long (paced mode) means the controller is gone.
const SILENT_NS: u64 = 1_000_000_000;
/// While waiting for a first (or a restarted) controller, re-send the state this often.
const RESEND_NS: u64 = 20_000_000;
/// In lockstep, after the handshake: re-send only after this long without an answer.
const RESEND_LOCKSTEP_NS: u64 = 200_000_000;

/// Options of the live plant beyond the common ones.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LiveArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Torque deadline after each tick, µs (default: the scenario's fraction of the period, ½).
    #[arg(long, value_name = "US")]
    pub deadline_us: Option<f64>,
    /// Stop sleeping this long before each tick and spin, µs (default: the scenario's, 150).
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
    match scenario.robot.clone() {
        RobotParams::Planar4(p) => run_with(Planar4::new(p), &scenario, args),
        RobotParams::Quanser4(p) => run_with(Quanser4::new(p), &scenario, args),
    }
}

/// The plant's ports.
struct Ports {
    state: Pub<StateMsg>,
    torque: Sub<TorqueMsg>,
    stats: Pub<StatsMsg>,
    state_notify: Notif,
    torque_listen: Option<Listen>,
}

fn open_ports(sess: &Session, wait: WaitMode) -> Result<Ports> {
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
        state_notify: state_ev
            .notifier_builder()
            .create()
            .map_err(|e| HiloError::ipc(n("state"), format!("notifier: {e:?}")))?,
        torque_listen: match wait {
            WaitMode::Event => Some(
                torque_ev
                    .listener_builder()
                    .create()
                    .map_err(|e| HiloError::ipc(n("torque"), format!("listener: {e:?}")))?,
            ),
            WaitMode::Spin => None,
        },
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
    stale: u64,
    duplicate: u64,
    /// Identical re-answers to a re-sent state (benign).
    repeats: u64,
    stalls: u64,
}

fn run_with<R, const TD: usize, const NP: usize>(
    model: R,
    sc: &Scenario,
    args: &LiveArgs,
) -> Result<()>
where
    R: RobotModel<TD, NP>,
{
    let common = &args.common;
    let sess = Session::join(&common.session, "plant")?;
    let ports = open_ports(&sess, common.wait)?;

    let run = &sc.run;
    let period = run.period_ns();
    let dt = run.dt();
    let deadline = match args.deadline_us {
        Some(us) => (us * 1e3) as u64,
        None => (run.deadline_fraction * period as f64) as u64,
    };
    let margin = (args.spin_margin_us.unwrap_or(run.spin_margin_us) * 1e3) as u64;
    let planned = run.cycles();
    let lockstep = run.lockstep;
    let run_id = now_ns();
    let mode = if lockstep { "lockstep" } else { "paced" };

    // Latched description for late joiners (monitor, controller).
    let mut info = PlantInfoMsg::zeroed();
    info.run_id = run_id;
    info.start_ns = run_id;
    put_str(&mut info.robot, model.name());
    put_str(&mut info.scenario, &sc.name);
    let theta = model.theta();
    info.n_theta = NP.min(MAX_PARAMS) as u32;
    for i in 0..info.n_theta as usize {
        info.theta[i] = theta[i];
    }
    info.task_dim = TD as u32;
    info.rate_hz = run.rate_hz;
    info.dt = dt;
    info.substeps = run.substeps;
    info.lockstep = lockstep as u32;
    info.planned_cycles = planned;
    // The tap publishes `info` (latched) and feeds the monitors; it starts before this
    // thread pins itself, so it stays an ordinary thread (plant/src/tap.rs).
    let mut tap = Tap::start(&sess.name, info)?;
    shared::realtime::apply("plant", common.cpu, common.fifo, common.mlock);

    let mut q = Vec4::from(sc.q0);
    let mut qd = Vec4::from(sc.qd0);
    let mut fb = Fallback::new(sc.fallback.clone(), dt);
    let force = ForceProfile::new(&sc.external_force);
    let mut h = Hists::default();
    let mut c = Counters::default();
    let mut stats_msg = StatsMsg::zeroed(role::PLANT);
    let mut tau_prev = [0.0; 4];
    let mut flags_now: u32 = if lockstep { flags::LOCKSTEP } else { 0 };
    let steal0 = steal_ns().unwrap_or(0);
    let wall0 = now_ns();

    eprintln!(
        "plant: session `{}`, {} on {}, {mode}, {} Hz, {} cycles{}",
        sess.name,
        sc.name,
        model.name(),
        run.rate_hz,
        planned,
        if lockstep {
            String::new()
        } else {
            format!(", deadline {} µs", deadline / 1000)
        }
    );

    // Cycle 0 doubles as the handshake: re-send it until a controller answers, so
    // nobody has to start first and no early sample is lost to a late subscriber.
    let mut state = StateMsg::zeroed();
    state.run_id = run_id;
    let mut seq: u64 = 0;
    let mut waiting_logged = false;
    // The last answer taken (this cycle's, once `answer` is set): recognises benign
    // repeats, and goes to the monitors with its cycle.
    let mut accepted: Option<TorqueMsg> = None;
    let mut controller_silent = false;
    let mut last_answer_ns = now_ns();
    let mut in_fallback_logged = false;
    let mut t0: u64 = 0;
    let mut w_prev: u64 = 0;
    let mut interrupted = false;
    let mut last_stats = now_ns();
    // Round trip of the previous cycle, carried on the next state (StateMsg v2) so a
    // monitor can log it cycle by cycle; 0 = no answer was measured.
    let mut prev_rtt: u64 = 0;

    'cycles: loop {
        // --- 1. wake at t_k (paced) ---
        let t_k = if lockstep || seq == 0 {
            0
        } else {
            t0 + seq * period
        };
        if !lockstep && seq > 0 {
            let w = sleep_then_spin_until(t_k, margin);
            let late = w - t_k;
            h.wake.record(late);
            if late >= STALL_NS {
                c.stalls += 1;
            }
            if seq > 1 {
                h.jitter.record((w - w_prev).abs_diff(period));
            }
            w_prev = w;
        }

        // --- 2. publish state k ---
        state.seq = seq;
        state.t_sim = seq as f64 * dt;
        state.t_tick_ns = t_k;
        state.q = q.into();
        state.qd = qd.into();
        state.tau_applied = tau_prev;
        // The external force over [t_k, t_{k+1}), as the wrist sensor reads it at t_k.
        let f_ext = force.at(state.t_sim);
        state.f_ext = f_ext;
        state.flags = flags_now;
        state.prev_round_trip_ns = prev_rtt;
        state.t_pub_ns = now_ns();
        session::send(&ports.state, state)?;
        let _ = ports.state_notify.notify();

        // --- 3./4. wait for τ_k ---
        let due = if lockstep || seq == 0 {
            u64::MAX
        } else {
            t_k + deadline
        };
        let mut answer: Option<std::result::Result<Vec4, Fault>> = None;
        let mut last_send = state.t_pub_ns;
        prev_rtt = 0;
        loop {
            while let Ok(Some(sample)) = ports.torque.receive() {
                let a = now_ns();
                let t = *sample;
                // A controller answers a re-sent state again from its cache: the same
                // torque from the same controller is a benign repeat, not a second answer.
                if t.run_id == run_id
                    && accepted.is_some_and(|a| {
                        a.seq == t.seq && a.controller_id == t.controller_id && a.tau == t.tau
                    })
                {
                    c.repeats += 1;
                    continue;
                }
                if t.run_id != run_id || t.seq < seq {
                    // Extra answers to the handshake state (re-sent while the controller
                    // attached) are expected; anything else is a late or foreign torque.
                    if !(t.run_id == run_id && t.seq == 0) {
                        c.stale += 1;
                        tap.torque(&t);
                    }
                    continue;
                }
                if t.seq > seq || answer.is_some() {
                    c.duplicate += 1;
                    tap.torque(&t);
                    continue;
                }
                accepted = Some(t);
                // The answer to this cycle: measure every stage of its round trip.
                prev_rtt = a.saturating_sub(t.t_state_pub_ns);
                h.round_trip.record(prev_rtt);
                h.transport_out
                    .record(t.t_recv_ns.saturating_sub(t.t_state_pub_ns));
                h.compute
                    .record(t.t_compute_end_ns.saturating_sub(t.t_compute_start_ns));
                h.transport_back
                    .record(a.saturating_sub(t.t_compute_end_ns));
                let v = validate(&t.tau, fb.limits());
                if v.is_err() {
                    c.rejected += 1;
                }
                answer = Some(v);
            }
            if answer.is_some() {
                break;
            }
            let now = now_ns();
            if now >= due {
                break;
            }
            if signals::stop_requested() {
                interrupted = true;
                break 'cycles;
            }
            // Mid-run (lockstep) the controller is normally just busy: re-offer the
            // state only after a long silence (a restarted controller needs one).
            let resend_after = if seq == 0 {
                RESEND_NS
            } else {
                RESEND_LOCKSTEP_NS
            };
            if due == u64::MAX && now - last_send > resend_after {
                // No controller (yet, or any more): say so once, keep offering the state.
                if !waiting_logged && now - state.t_pub_ns > 1_000_000_000 {
                    eprintln!(
                        "plant: waiting for a controller in session `{}` …",
                        sess.name
                    );
                    waiting_logged = true;
                }
                state.t_pub_ns = now_ns();
                session::send(&ports.state, state)?;
                let _ = ports.state_notify.notify();
                last_send = state.t_pub_ns;
            }
            match &ports.torque_listen {
                Some(l) => {
                    let _ = l.timed_wait(|_| {}, Duration::from_millis(10));
                }
                // Before the first answer nobody is in a hurry: don't burn a core.
                None if seq == 0 => std::thread::sleep(Duration::from_micros(100)),
                None => std::hint::spin_loop(),
            }
        }
        // The monitors get the state as it was answered (not its re-sends), then the
        // torque that answered it.
        tap.state(&state);
        if let (Some(_), Some(t)) = (&answer, &accepted) {
            tap.torque(t);
        }
        if seq == 0 {
            // Handshake done: the clock starts now.
            t0 = now_ns();
            w_prev = t0;
            if waiting_logged {
                eprintln!("plant: controller attached");
                waiting_logged = false;
            }
        }
        let input = match answer {
            Some(v) => {
                if v.is_ok() {
                    c.answered += 1;
                }
                if controller_silent {
                    eprintln!("plant: a controller answers again (cycle {seq})");
                    controller_silent = false;
                }
                last_answer_ns = now_ns();
                v
            }
            None => {
                c.misses += 1;
                // Peer death: iceoryx2 does not tell us, silence does. Say it once.
                if !controller_silent && now_ns().saturating_sub(last_answer_ns) > SILENT_NS {
                    eprintln!(
                        "plant: no torque for {:.1} s: the controller is gone or stuck; fallback keeps the robot safe, a new controller may attach",
                        SILENT_NS as f64 * 1e-9
                    );
                    controller_silent = true;
                }
                Err(Fault::Missing)
            }
        };

        // --- 5. fallback policy, then integrate over [t_k, t_{k+1}) ---
        let Applied {
            tau,
            fallback,
            safe_mode,
        } = fb.apply(input, &model, &q, &qd);
        if fallback {
            c.fallback += 1;
            if !in_fallback_logged {
                eprintln!("plant: fallback at cycle {seq} ({:?}): holding last good torque, then safe torque", input.err());
                in_fallback_logged = true;
            }
        } else if in_fallback_logged {
            eprintln!("plant: fallback ended at cycle {seq}: controller torque valid again");
            in_fallback_logged = false;
        }
        flags_now = if lockstep { flags::LOCKSTEP } else { 0 }
            | if fallback { flags::FALLBACK } else { 0 }
            | if safe_mode { flags::SAFE_MODE } else { 0 };
        // The controller's torque passed validation; the environment's Jᵀ f is physics.
        let tau_total = tau + joint_torque(&model, &q, &f_ext);
        let (qn, qdn) = rk4_substeps(&model, &q, &qd, &tau_total, dt, run.substeps as usize);
        q = qn;
        qd = qdn;
        tau_prev = tau.into();
        c.cycles += 1;
        seq += 1;

        // Once a second: cumulative figures for the monitor.
        let now = now_ns();
        if now - last_stats >= 1_000_000_000 {
            last_stats = now;
            fill_stats(&mut stats_msg, &h, &c, now);
            let _ = session::send(&ports.stats, stats_msg);
        }
        if seq >= planned {
            break;
        }
        if signals::stop_requested() {
            interrupted = true;
            break;
        }
    }

    // Final state: tells controller and monitor the run is over.
    state.seq = seq;
    state.t_sim = seq as f64 * dt;
    state.q = q.into();
    state.qd = qd.into();
    state.tau_applied = tau_prev;
    state.flags = flags_now | flags::FINAL;
    state.prev_round_trip_ns = prev_rtt;
    state.t_pub_ns = now_ns();
    let _ = session::send(&ports.state, state);
    let _ = ports.state_notify.notify();
    let tap_stats = tap.finish(&state);
    fill_stats(&mut stats_msg, &h, &c, now_ns());
    let _ = session::send(&ports.stats, stats_msg);

    let report = PlantReport {
        mode: mode.into(),
        rate_hz: run.rate_hz,
        cycles: c.cycles,
        answered_cycles: c.answered,
        deadline_misses: c.misses,
        fallback_cycles: c.fallback,
        rejected_torques: c.rejected,
        stale_torques: c.stale,
        duplicate_torques: c.duplicate,
        repeated_torques: c.repeats,
        stalls: c.stalls,
        steal_ns: steal_ns().unwrap_or(0).saturating_sub(steal0),
        t_sim: seq as f64 * dt,
        wall_s: (now_ns() - wall0) as f64 * 1e-9,
        loop_s: if t0 > 0 {
            now_ns().saturating_sub(t0) as f64 * 1e-9
        } else {
            0.0
        },
        final_q: q.into(),
        final_qd: qd.into(),
        round_trip_ns: h.round_trip.summary(),
        transport_out_ns: h.transport_out.summary(),
        compute_ns: h.compute.summary(),
        transport_back_ns: h.transport_back.summary(),
        wake_latency_ns: h.wake.summary(),
        period_jitter_ns: h.jitter.summary(),
        monitor_feed_batches: tap_stats.batches,
        monitor_feed_dropped: tap_stats.dropped,
        interrupted,
    };
    eprintln!(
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
        let d = std::time::Duration::from_secs_f64(report.loop_s.max(0.0));
        let comment = format!(
            "hilo plant: {} on {}, {mode}, {} Hz, {} cycles",
            sc.name,
            model.name(),
            run.rate_hz,
            c.cycles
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
            eprintln!("plant: warning: {}: {e}", path.display());
        }
    }
    if let Some(path) = &common.report {
        write_json(path, &report)
            .map_err(|e| HiloError::Io(format!("{}: cannot write report: {e}", path.display())))?;
    }
    Ok(())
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
