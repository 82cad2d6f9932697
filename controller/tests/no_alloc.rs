//! Every law's `update()` allocates nothing, and answers non-finite input with an
//! error (never a panic), leaving its state as it was.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use controller::build::{with_law, BuildOptions, LawVisitor};
use controller::law::{ControlError, ControlLaw, LawInput};
use shared::model::{RobotModel, Vec4};
use shared::scenario::Scenario;

/// Counts allocations made by the thread that armed it (the test harness's own
/// threads allocate concurrently).
struct Counting;

static ARMED: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNT_HERE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) && COUNT_HERE.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) && COUNT_HERE.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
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
    let q0 = Vec4::from(sc.q0);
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
        let mut sink = 0.0;
        COUNT_HERE.with(|c| c.set(true));
        let before = ALLOCS.load(Ordering::Relaxed);
        for x in &inputs {
            // The first update included: configure time is over once the law exists.
            if let Ok(tau) = law.update(x) {
                sink += tau[0];
            }
            sink += law.theta_hat_dot_norm();
        }
        let n = ALLOCS.load(Ordering::Relaxed) - before;
        COUNT_HERE.with(|c| c.set(false));
        assert!(sink.is_finite());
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
            assert_eq!(n, 0, "{name}: update() allocated {n} times in 2000 calls");
        }
    }
    // The counter works: an allocation on this thread is seen.
    COUNT_HERE.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let v = std::hint::black_box(vec![1u8; 64]);
    let seen = ALLOCS.load(Ordering::Relaxed) - before;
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
            type Out = Vec<Vec4>;
            fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L) -> Vec<Vec4>
            where
                R: RobotModel<TD, NP> + Clone,
                L: ControlLaw,
            {
                (0..300)
                    .map(|k| law.update(&input(&self.sc, k)).unwrap())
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
                law.update(&bad),
                Err(ControlError::NonFiniteInput),
                "{}: k={k}",
                self.sc.name
            );
            let tau = law.update(&good).unwrap();
            assert_eq!(
                tau, clean[k],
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
