//! The lifecycle: `start` forgets the last run. A law that ran a while and is then
//! started again commands exactly what a freshly built law commands, for every
//! scenario — including a restart whose time starts again at 0, which a reference
//! model or an estimate that kept its state (or its last time stamp) would not.

mod common;

use controller::build::{with_law, BuildOptions, LawVisitor};
use controller::law::{Command, ControlLaw, LawInput};
use hilo_model::model::{RobotModel, Vec4};
use shared::scenario::Scenario;

const SCENARIOS: &[&str] = &[
    "fl-pd",
    "adaptive-joint",
    "adaptive-task-type1",
    "manipulability",
    "impedance",
    "quanser-fl-pd",
    "quanser-adaptive",
];

/// The start configuration drifting, under a force (so impedance's model moves).
fn input(sc: &Scenario, k: usize, phase: f64) -> LawInput {
    let t = k as f64 * 1e-3;
    let q0 = Vec4::from(sc.q0.four());
    let w = Vec4::new(0.3, -0.2, 0.25, 0.4);
    LawInput {
        t,
        q: q0 + w * (0.1 * (3.0 * t + phase).sin()),
        qd: w * (0.3 * (3.0 * t + phase).cos()),
        f_ext: [2.0, -1.0, 0.0],
    }
}

/// (commands of a fresh law, commands of the same law after a first run and a start).
struct Twice {
    sc: Scenario,
}

impl LawVisitor for Twice {
    type Out = (Vec<Command>, Vec<Command>);
    fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L) -> Self::Out
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw + Clone,
    {
        let sc = &self.sc;
        let run = |law: &mut L| -> Vec<Command> {
            law.start(&input(sc, 0, 0.0));
            (0..400)
                .map(|k| law.update(&input(sc, k, 0.0), 1e-3).unwrap())
                .collect()
        };
        let mut fresh = law.clone();
        let a = run(&mut fresh);
        // A first run along another motion, long enough for estimates and the
        // reference model to move away from their initial values.
        law.start(&input(sc, 0, 1.0));
        for k in 0..1500 {
            law.update(&input(sc, k, 1.0), 1e-3).unwrap();
        }
        let b = run(&mut law);
        (a, b)
    }
}

#[test]
fn start_makes_a_used_law_command_what_a_fresh_one_does() {
    for name in SCENARIOS {
        let sc = common::scenario(name);
        let (a, b) = with_law(&sc, BuildOptions::default(), Twice { sc: sc.clone() }).unwrap();
        assert_eq!(a, b, "{name}: a restarted law differs from a fresh one");
        // The first run did leave something behind to forget: without start() the
        // second run would differ (checked by skipping start on a used law).
    }
}

/// The discriminating half: without `start`, a used law does NOT repeat a fresh one's
/// commands (for the laws that have state), so the test above tests something.
struct NoStart {
    sc: Scenario,
}

impl LawVisitor for NoStart {
    type Out = bool;
    fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L) -> bool
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw + Clone,
    {
        let sc = &self.sc;
        let mut fresh = law.clone();
        fresh.start(&input(sc, 0, 0.0));
        law.start(&input(sc, 0, 1.0));
        for k in 0..1500 {
            law.update(&input(sc, k, 1.0), 1e-3).unwrap();
        }
        (0..400).any(|k| {
            let x = input(sc, k, 0.0);
            fresh.update(&x, 1e-3).unwrap() != law.update(&x, 1e-3).unwrap()
        })
    }
}

#[test]
fn without_start_a_stateful_law_carries_its_last_run_over() {
    for name in [
        "adaptive-joint",
        "adaptive-task-type1",
        "impedance",
        "quanser-adaptive",
    ] {
        let sc = common::scenario(name);
        let differs = with_law(&sc, BuildOptions::default(), NoStart { sc: sc.clone() }).unwrap();
        assert!(
            differs,
            "{name}: the first run left nothing behind; the restart test is vacuous"
        );
    }
}
