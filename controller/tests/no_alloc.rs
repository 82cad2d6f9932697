//! Every law's `start()` and `update()` allocate nothing, and answers non-finite input with an
//! error (never a panic), leaving its state as it was. A parameter change between two
//! cycles (`hilo param set`: validate, apply, answer, and a refusal) allocates nothing
//! either.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

use controller::build::{chain_law, with_law, BuildOptions, ChainLaws, LawVisitor};
use controller::chain::{ChainCommand, ChainInput, ChainLaw};
use controller::law::{Command, ControlError, ControlLaw, LawInput};
use controller::params::ParamTable;
use hilo_model::model::{RobotModel, Vec4};
use hilo_wire::params::{ParamRequest, ParamResponse};
use shared::scenario::Scenario;

/// Counts allocations made by the thread that armed it (the test harness's own
/// threads allocate concurrently).
struct Counting;

static ARMED: AtomicBool = AtomicBool::new(false);
thread_local! {
    static COUNT_HERE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    /// Allocations counted on this thread: tests run in parallel, and another test's
    /// counted section must not be charged to this one.
    static ALLOCS_HERE: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// This thread's allocation count so far.
fn allocs() -> u64 {
    ALLOCS_HERE.with(|n| n.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) && COUNT_HERE.with(|c| c.get()) {
            ALLOCS_HERE.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) && COUNT_HERE.with(|c| c.get()) {
            ALLOCS_HERE.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const SCENARIOS: &[&str] = &[
    "fl-pd",
    "adaptive-joint",
    "adaptive-task-type1",
    "adaptive-task-type2",
    "manipulability",
    "impedance",
    "quanser-fl-pd",
    "quanser-adaptive",
];

/// Inputs along a plausible motion: the start configuration drifting a little.
fn input(sc: &Scenario, k: usize) -> LawInput {
    let t = k as f64 * 1e-3;
    let q0 = Vec4::from(sc.q0.four());
    let w = Vec4::new(0.3, -0.2, 0.25, 0.4);
    LawInput {
        t,
        q: q0 + w * (0.1 * (3.0 * t).sin()),
        qd: w * (0.3 * (3.0 * t).cos()),
        f_ext: [1.0, -0.5, 0.0],
    }
}

struct CountAllocs {
    sc: Scenario,
}

impl LawVisitor for CountAllocs {
    type Out = u64;
    fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L) -> u64
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw,
    {
        let inputs: Vec<LawInput> = (0..2000).map(|k| input(&self.sc, k)).collect();
        // A change of the first tunable by 1 %, and a refused one, prepared outside.
        let mut table = ParamTable::new(&law);
        let decl = law.tunables();
        assert!(!decl.is_empty(), "{}: declares no tunables", law.name());
        let v0 = law.param(0);
        let new = if v0.is_finite() {
            v0 * 1.01
        } else {
            decl[0].min
        };
        let new = new.clamp(decl[0].min, decl[0].max);
        let good = ParamRequest::set(&[(decl[0].name, new)]).unwrap();
        let bad = ParamRequest::set(&[("no-such", 1.0)]).unwrap();
        let mut resp = ParamResponse::zeroed();
        let mut sink = 0.0;
        COUNT_HERE.with(|c| c.set(true));
        let before = allocs();
        // The first start and update included: configure time is over once the law
        // exists. A restart halfway (a new plant run) is counted too.
        law.start(&inputs[0]);
        for (k, x) in inputs.iter().enumerate() {
            if k == 1000 {
                law.start(x);
            }
            if k == 500 {
                let c = table.validate(&good).expect("a value within range");
                table.apply(&mut law, &c);
                table.took_effect(k as u64);
                let e = table.validate(&bad).unwrap_err();
                table.fill(&law, Some(&e), &mut resp);
            }
            if let Ok(cmd) = law.update(x, 1e-3) {
                sink += cmd.tau[0];
            }
            sink += law.theta_hat_dot_norm();
        }
        let n = allocs() - before;
        COUNT_HERE.with(|c| c.set(false));
        assert!(sink.is_finite());
        // Within rounding: adaptive-joint keeps Λ = K_D⁻¹K_P, not K_P itself.
        let near = |v: f64| (v - new).abs() <= 1e-12 * new.abs().max(1.0);
        let name = decl[0].name;
        assert!(near(law.param(0)), "{}: {name} applied", law.name());
        assert!(
            near(resp.current[0]),
            "{}: the answer shows {name}",
            law.name()
        );
        n
    }
}

#[test]
fn no_update_allocates() {
    ARMED.store(true, Ordering::Relaxed);
    for name in SCENARIOS {
        let sc = common::scenario(name);
        for subtask in [true, false] {
            let n = with_law(
                &sc,
                BuildOptions { subtask },
                CountAllocs { sc: sc.clone() },
            )
            .unwrap();
            assert_eq!(
                n, 0,
                "{name}: start()/update() or a parameter change allocated {n} times in 2 + 2000 calls"
            );
        }
    }
    // The counter works: an allocation on this thread is seen.
    COUNT_HERE.with(|c| c.set(true));
    let before = allocs();
    let v = std::hint::black_box(vec![1u8; 64]);
    let seen = allocs() - before;
    COUNT_HERE.with(|c| c.set(false));
    drop(v);
    assert!(seen >= 1, "the counting allocator must see allocations");
}

/// Two identical laws: one sees only good input, the other also bad input in between.
/// The bad input must give `NonFiniteInput` and change nothing.
struct BadInput {
    sc: Scenario,
    other: Scenario,
}

impl LawVisitor for BadInput {
    type Out = ();
    fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L)
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw,
    {
        struct Twin {
            sc: Scenario,
        }
        impl LawVisitor for Twin {
            type Out = Vec<Command>;
            fn visit<R, L, const TD: usize, const NP: usize>(
                self,
                _m: R,
                mut law: L,
            ) -> Vec<Command>
            where
                R: RobotModel<TD, NP> + Clone,
                L: ControlLaw,
            {
                law.start(&input(&self.sc, 0));
                (0..300)
                    .map(|k| law.update(&input(&self.sc, k), 1e-3).unwrap())
                    .collect()
            }
        }
        let clean = with_law(
            &self.other,
            BuildOptions::default(),
            Twin {
                sc: self.other.clone(),
            },
        )
        .unwrap();
        let bad_values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        law.start(&input(&self.sc, 0));
        for k in 0..300 {
            let good = input(&self.sc, k);
            let v = bad_values[k % 3];
            let mut bad = good;
            match k % 4 {
                0 => bad.q[k % 4] = v,
                1 => bad.qd[(k / 4) % 4] = v,
                2 => bad.t = v,
                _ => bad.f_ext[k % 3] = v,
            }
            assert_eq!(
                law.update(&bad, 1e-3),
                Err(ControlError::NonFiniteInput),
                "{}: k={k}",
                self.sc.name
            );
            let cmd = law.update(&good, 1e-3).unwrap();
            assert_eq!(
                cmd, clean[k],
                "{}: state changed by bad input at k={k}",
                self.sc.name
            );
        }
    }
}

#[test]
fn non_finite_input_is_an_error_and_changes_nothing() {
    for name in SCENARIOS {
        let sc = common::scenario(name);
        with_law(
            &sc,
            BuildOptions::default(),
            BadInput {
                sc: sc.clone(),
                other: sc.clone(),
            },
        )
        .unwrap();
    }
}

/// The URDF scenarios' n-joint laws (fl-pd, its degraded form, adaptive-joint,
/// impedance, adaptive-task with and without its sub-task).
const CHAIN_SCENARIOS: &[&str] = &[
    "panda-fl-pd",
    "panda-adaptive-joint",
    "ur5-fl-pd",
    "panda-impedance",
    "panda-adaptive-task",
];

/// Inputs of n joints along a plausible motion about the start configuration.
fn chain_input(sc: &Scenario, k: usize) -> ChainInput {
    let t = k as f64 * 1e-3;
    let n = sc.n_joints();
    let mut q = [0.0; 16];
    let mut qd = [0.0; 16];
    for i in 0..n {
        let w = 0.2 + 0.05 * i as f64;
        q[i] = sc.q0[i] + w * 0.1 * (3.0 * t).sin();
        qd[i] = w * 0.3 * (3.0 * t).cos();
    }
    ChainInput::new(t, &q[..n], &qd[..n], [1.0, -0.5, 0.0])
}

/// Allocations made by `law`'s start and 2000 updates (a restart halfway).
fn chain_allocs<L: ChainLaw>(mut law: L, sc: &Scenario) -> u64 {
    let inputs: Vec<ChainInput> = (0..2000).map(|k| chain_input(sc, k)).collect();
    let mut sink = 0.0;
    COUNT_HERE.with(|c| c.set(true));
    let before = allocs();
    law.start(&inputs[0]);
    for (k, x) in inputs.iter().enumerate() {
        if k == 1000 {
            law.start(x);
        }
        if let Ok(cmd) = law.update(x, 1e-3) {
            sink += cmd.tau[0];
        }
        sink += law.theta_hat_dot_norm();
    }
    let n = allocs() - before;
    COUNT_HERE.with(|c| c.set(false));
    assert!(sink.is_finite() && sink != 0.0);
    n
}

/// Bad input gives `NonFiniteInput` and leaves the law as a twin that never saw it.
fn chain_bad_input<L: ChainLaw + Clone>(mut law: L, sc: &Scenario) {
    let mut twin = law.clone();
    law.start(&chain_input(sc, 0));
    twin.start(&chain_input(sc, 0));
    let n = sc.n_joints();
    for k in 0..300 {
        let good = chain_input(sc, k);
        let mut bad = good;
        let v = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
        match k % 4 {
            0 => bad.q[k % n] = v,
            1 => bad.qd[(k / 4) % n] = v,
            2 => bad.t = v,
            _ => bad.f_ext[k % 3] = v,
        }
        assert_eq!(
            law.update(&bad, 1e-3).err(),
            Some(ControlError::NonFiniteInput),
            "{}: k={k}",
            sc.name
        );
        let a = *law.update(&good, 1e-3).unwrap();
        let b = *twin.update(&good, 1e-3).unwrap();
        // Bit for bit (NaN is never `==`); an absent q_des contributes nothing.
        let bits = |c: &ChainCommand| {
            c.tau
                .iter()
                .chain(c.q_des.iter().flatten())
                .chain(c.x_des.iter().flatten())
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(
            bits(&a),
            bits(&b),
            "{}: state changed by bad input at k={k}",
            sc.name
        );
    }
}

fn for_chain_laws(f: &mut dyn FnMut(&Scenario, ChainLaws)) {
    for name in CHAIN_SCENARIOS {
        let mut sc = common::scenario(name);
        let opts = BuildOptions::default();
        f(&sc, chain_law(&sc, opts).unwrap().expect("a URDF scenario"));
        if let shared::scenario::ControllerConfig::AdaptiveTask(_) = sc.controller {
            // Ψ = 0 (the comparison run) skips the kinematic Hessian: count it too.
            let off = BuildOptions { subtask: false };
            f(&sc, chain_law(&sc, off).unwrap().unwrap());
        }
        if let shared::scenario::ControllerConfig::FlPd(_) = sc.controller {
            // The degraded form runs another branch: count it too.
            let text = std::fs::read_to_string(
                std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../scenarios")
                    .join(format!("{name}.toml")),
            )
            .unwrap()
            .replace(
                "kind = \"fl-pd\"",
                "kind = \"fl-pd\"\ndegrade = \"no-inertia\"",
            );
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
            sc = Scenario::from_toml_str(&text, name, Some(&dir)).unwrap();
            f(&sc, chain_law(&sc, opts).unwrap().unwrap());
        }
    }
}

#[test]
fn no_chain_law_update_allocates() {
    ARMED.store(true, Ordering::Relaxed);
    for_chain_laws(&mut |sc, law| {
        let n = match law {
            ChainLaws::FlPd(l) => chain_allocs(l, sc),
            ChainLaws::AdaptiveJoint(l) => chain_allocs(l, sc),
            ChainLaws::Impedance(l) => chain_allocs(l, sc),
            ChainLaws::AdaptiveTask(l) => chain_allocs(l, sc),
        };
        assert_eq!(n, 0, "{}: start()/update() allocated {n} times", sc.name);
    });
}

#[test]
fn chain_laws_refuse_non_finite_input_and_change_nothing() {
    for_chain_laws(&mut |sc, law| match law {
        ChainLaws::FlPd(l) => chain_bad_input(l, sc),
        ChainLaws::AdaptiveJoint(l) => chain_bad_input(l, sc),
        ChainLaws::Impedance(l) => chain_bad_input(l, sc),
        ChainLaws::AdaptiveTask(l) => chain_bad_input(l, sc),
    });
}

/// The n-joint laws declare the tunables of their 4-DOF kind (`hilo param` on a URDF
/// robot), a change reads back, moves the next torque, and allocates nothing.
#[test]
fn chain_laws_declare_their_tunables_and_a_change_moves_the_torque() {
    ARMED.store(true, Ordering::Relaxed);
    for_chain_laws(&mut |sc, law| match law {
        ChainLaws::FlPd(l) => chain_tune(l, sc),
        ChainLaws::AdaptiveJoint(l) => chain_tune(l, sc),
        ChainLaws::Impedance(l) => chain_tune(l, sc),
        ChainLaws::AdaptiveTask(l) => chain_tune(l, sc),
    });
}

fn chain_tune<L: ChainLaw + Clone>(mut law: L, sc: &Scenario) {
    let names: Vec<&str> = law.tunables().iter().map(|t| t.name).collect();
    // The 4-DOF kind's names, in its order.
    let kind: &[&str] = match law.name() {
        "adaptive-task" => &["ks", "lambda", "kx", "gamma_scale", "subtask_gain"],
        "impedance" => &["ks", "lambda"],
        _ => &["kp", "kd"],
    };
    assert!(names.starts_with(kind), "{}: {names:?}", sc.name);
    let n = law.model().nv();
    let x = chain_input(sc, 10);
    let mut twin = law.clone();
    law.start(&x);
    twin.start(&x);
    let kp = law.param(0);
    let want = if kp.is_finite() { 1.5 * kp } else { 100.0 };
    COUNT_HERE.with(|c| c.set(true));
    let before = allocs();
    law.set_param(0, want);
    let seen = allocs() - before;
    COUNT_HERE.with(|c| c.set(false));
    assert_eq!(seen, 0, "{}: set_param allocated", sc.name);
    let got = law.param(0);
    assert!(
        (got - want).abs() <= 1e-12 * want,
        "{}: {} {got} after setting {want}",
        sc.name,
        names[0]
    );
    let a = law.update(&x, 1e-3).unwrap().tau;
    let b = twin.update(&x, 1e-3).unwrap().tau;
    assert_ne!(
        a[..n],
        b[..n],
        "{}: a new {} changed no torque",
        sc.name,
        names[0]
    );
    if let Some(i) = names.iter().position(|t| *t == "gamma_scale") {
        law.set_param(i, 2.0);
        assert_eq!(law.param(i), 2.0, "{}", sc.name);
        assert_eq!(
            law.gamma_max(),
            2.0 * twin.gamma_max(),
            "{}: Γ scaled",
            sc.name
        );
    }
}

/// The n-joint impedance law in both its forms, on the Panda of `panda-fl-pd` (its
/// state and tip), regulating to a point 5 cm off the start: no allocation, bad input
/// refused, its tunables served.
#[test]
fn the_chain_impedance_law_allocates_nothing_and_refuses_bad_input() {
    use controller::chain::{ChainImpedanceForm, ImpedanceN};
    use shared::scenario::ReferenceModel;
    ARMED.store(true, Ordering::Relaxed);
    let sc = common::scenario("panda-fl-pd");
    let model = sc.urdf.as_ref().unwrap().as_ref().clone();
    let mut data = hilo_model::rbd::Data::new(&model);
    hilo_model::rbd::forward_kinematics(&model, &mut data, sc.q0.as_slice());
    let p = data.o_m_tip.p;
    let rm = ReferenceModel {
        mass: 1.0,
        damping: 20.0,
        stiffness: 100.0,
    };
    for form in [ChainImpedanceForm::Standard, ChainImpedanceForm::NoInertia] {
        let law = ImpedanceN::new(model.clone(), &[5.0; 7], 10.0, &rm, [p.x + 0.05, p.y, p.z])
            .with_form(form);
        assert_eq!(chain_allocs(law.clone(), &sc), 0, "{form:?} allocated");
        chain_bad_input(law.clone(), &sc);
        chain_tune(law, &sc);
    }
}
