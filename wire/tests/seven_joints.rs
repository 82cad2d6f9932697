//! A 7-joint loop over real hilo-wire services (two threads of this process, one
//! session): a stub plant of seven double integrators publishes states with n = 7, a
//! stub PD law answers with seven torques; the plant checks every value, seq and
//! run id it gets back against what it sent.

mod common;

use std::time::{Duration, Instant};

use common::{remove_session_files, session_name};

use hilo_wire::cycle::{ControllerCycle, Event, PlantCycle, PlantTiming, Verdict};
use hilo_wire::messages::{flags, StateMsg, TorqueMsg};
use hilo_wire::now_ns;
use hilo_wire::session::{self, Session};

const N: usize = 7;
const CYCLES: u64 = 300;
const DT: f64 = 1e-3;

/// The stub law: τ_i = −k_i q_i − d q̇_i, different gains per joint so a swapped or
/// truncated entry shows.
fn law(s: &StateMsg) -> [f64; N] {
    std::array::from_fn(|i| -(10.0 + i as f64) * s.q()[i] - 2.0 * s.qd()[i])
}

fn controller(name: String) {
    let sess = Session::join(&name, "controller").unwrap();
    let n = |leaf: &str| session::service_name(&name, leaf);
    let st = session::subscriber(&sess.state().unwrap(), &n("state"), 4).unwrap();
    let tq = session::publisher(&sess.torque().unwrap(), &n("torque")).unwrap();
    let mut cycle = ControllerCycle::new(42);
    let until = Instant::now() + Duration::from_secs(30);
    while Instant::now() < until {
        let Some(s) = st.receive().unwrap() else {
            std::thread::yield_now();
            continue;
        };
        let s = *s;
        match cycle.on_state(&s) {
            Event::Final => return,
            Event::Resend(t) => {
                session::send(&tq, t).unwrap();
            }
            Event::NewRun { .. } | Event::Compute => {
                assert_eq!(s.n(), N, "the controller sees seven joints");
                assert!(s.check().is_ok());
                let mut t = cycle.answer_for(&s, now_ns());
                t.set_tau(&law(&s));
                session::send(&tq, t).unwrap();
                cycle.sent(&t);
            }
        }
    }
    panic!("controller: no final state");
}

#[test]
fn seven_joint_states_out_seven_torques_back() {
    let name = session_name("seven");
    let sess = Session::join(&name, "plant").unwrap();
    let n = |leaf: &str| session::service_name(&name, leaf);
    let sp = session::publisher(&sess.state().unwrap(), &n("state")).unwrap();
    let ts = session::subscriber(&sess.torque().unwrap(), &n("torque"), 8).unwrap();
    let ctl = std::thread::spawn({
        let name = name.clone();
        move || controller(name)
    });

    let run_id = now_ns();
    let mut cycle = PlantCycle::new(run_id, true, PlantTiming::default(), now_ns());
    let (mut q, mut qd) = ([0.0; N], [0.0; N]);
    for (i, x) in q.iter_mut().enumerate() {
        *x = 0.05 * (i + 1) as f64;
    }
    let mut s = StateMsg::with_joints(N);
    s.run_id = run_id;
    let mut tau_prev = [0.0; N];
    let deadline = Instant::now() + Duration::from_secs(30);
    while cycle.seq() < CYCLES {
        s.seq = cycle.seq();
        s.set_joints(&q, &qd, &tau_prev);
        s.t_pub_ns = now_ns();
        session::send(&sp, s).unwrap();
        let mut last_send = s.t_pub_ns;
        let answer: TorqueMsg = loop {
            assert!(Instant::now() < deadline, "no answer to cycle {}", s.seq);
            if let Some(t) = ts.receive().unwrap() {
                if cycle.classify(&t, hilo_wire::now_ns()) == Verdict::Accept {
                    break *t;
                }
                continue;
            }
            if cycle.should_resend(u64::MAX, now_ns(), last_send) {
                s.t_pub_ns = now_ns();
                session::send(&sp, s).unwrap();
                last_send = s.t_pub_ns;
            }
            std::thread::yield_now();
        };
        assert_eq!((answer.seq, answer.run_id), (s.seq, run_id));
        assert_eq!(answer.controller_id, 42);
        assert_eq!(answer.n(), N, "seven torques back");
        assert_eq!(answer.tau(), &law(&s)[..], "cycle {}", s.seq);
        for i in 0..N {
            qd[i] += answer.tau()[i] * DT;
            q[i] += qd[i] * DT;
        }
        tau_prev.copy_from_slice(answer.tau());
        cycle.finish(now_ns());
    }
    s.seq = cycle.seq();
    s.flags = flags::FINAL;
    session::send(&sp, s).unwrap();
    ctl.join().expect("controller thread");
    drop((sp, ts, sess));
    remove_session_files(&name);
    // The stub PD law pulls every joint toward 0.
    assert!(
        q.iter().zip(1..).all(|(x, i)| x.abs() < 0.05 * i as f64),
        "{q:?}"
    );
}
