//! The n-joint adaptive task-space law (controller/src/adaptive_task_n.rs) and its
//! sub-tasks on the Panda (and the UR5 for the joint-range cost), offline, no
//! processes: the joint-range gradient against finite differences, q̈_r against the
//! time derivative of q̇_r, no allocation and errors instead of panics in `update`, and
//! a closed loop (RK4 on rbd ABA, dt 1 ms) tracking a task-space circle.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use controller::adaptive_task_n::{AdaptiveTaskN, AdaptiveTaskNConfig, TaskPoint};
use controller::law::ControlError;
use controller::subtask_n::{JointRangeCost, SubTaskGains};
use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;

/// Counts allocations of the thread that armed it (the harness's threads allocate too).
struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn load(file: &str, tip: &str) -> Model {
    let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
    urdf::load_file(&path, Some(tip)).unwrap_or_else(|e| panic!("{e}"))
}

fn panda() -> Model {
    load("panda.urdf", "panda_hand_tcp")
}

/// The Panda's "ready" pose (elbow bent, hand down): well inside the joint ranges.
const Q_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn config(
    model: &Model,
    gamma: f64,
    theta_fraction: f64,
    subtask: SubTaskGains,
) -> AdaptiveTaskNConfig {
    let n = model.nv();
    AdaptiveTaskNConfig {
        ks: vec![20.0, 20.0, 20.0, 20.0, 8.0, 8.0, 4.0],
        lambda: 10.0,
        kx: 300.0,
        gamma: vec![gamma; 10 * n],
        theta_hat0: model
            .parameters()
            .iter()
            .map(|p| p * theta_fraction)
            .collect(),
        subtask,
    }
}

#[test]
fn joint_range_gradient_matches_finite_differences() {
    for model in [panda(), load("ur5.urdf", "tool0")] {
        let n = model.nv();
        let cost = JointRangeCost::new(&model);
        let q: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 + 1.0).sin()).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.5 * (i as f64 * 0.7).cos()).collect();
        let (mut g, mut gd) = (vec![0.0; n], vec![0.0; n]);
        cost.add_gradient(&q, &qd, 1.0, &mut g, &mut gd);
        let h = 1e-6;
        for i in 0..n {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let fd = (cost.cost(&qp) - cost.cost(&qm)) / (2.0 * h);
            assert!(
                (fd - g[i]).abs() <= 1e-6 * g[i].abs() + 1e-12,
                "{} joint {i}: {fd} vs {}",
                model.name,
                g[i]
            );
        }
        // d/dt ∇H along q + t q̇.
        let (mut gp, mut gm, mut dummy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        cost.add_gradient(&qp, &qd, 1.0, &mut gp, &mut dummy);
        cost.add_gradient(&qm, &qd, 1.0, &mut gm, &mut dummy);
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            assert!(
                (fd - gd[i]).abs() <= 1e-6 * gd[i].abs() + 1e-12,
                "{} joint {i}",
                model.name
            );
        }
        assert!(
            g.iter().any(|x| x.abs() > 1e-5),
            "{}: the cost is not flat here",
            model.name
        );
    }
}

/// A smooth joint path and a moving target, for the derivative check.
fn path(t: f64) -> ([f64; 7], [f64; 7], TaskPoint) {
    let mut q = Q_READY;
    let mut qd = [0.0; 7];
    for i in 0..7 {
        let (a, w) = (0.2 + 0.03 * i as f64, 0.8 + 0.2 * i as f64);
        q[i] += a * (w * t).sin();
        qd[i] = a * w * (w * t).cos();
    }
    let target = TaskPoint {
        x: [0.3 + 0.05 * t.cos(), 0.05 * t.sin(), 0.5],
        xd: [-0.05 * t.sin(), 0.05 * t.cos(), 0.0],
        xdd: [-0.05 * t.cos(), -0.05 * t.sin(), 0.0],
    };
    (q, qd, target)
}

#[test]
fn qr_ddot_is_the_time_derivative_of_qr_dot_with_each_subtask() {
    let model = panda();
    for sub in [
        SubTaskGains::default(),
        SubTaskGains {
            manipulability: 3.0,
            joint_limits: 0.0,
        },
        SubTaskGains {
            manipulability: 0.0,
            joint_limits: 2.0,
        },
        SubTaskGains {
            manipulability: 3.0,
            joint_limits: 2.0,
        },
    ] {
        let mut law = AdaptiveTaskN::new(model.clone(), &config(&model, 0.0, 1.0, sub)).unwrap();
        let mut at = |t: f64| {
            let (q, qd, target) = path(t);
            law.update(t, &q, &qd, &target).unwrap();
            *law.last()
        };
        let h = 1e-6;
        for k in 0..8 {
            let t = 0.37 * k as f64;
            let (p, m, c) = (at(t + h), at(t - h), at(t));
            for i in 0..7 {
                let fd = (p.qr_d[i] - m.qr_d[i]) / (2.0 * h);
                assert!(
                    (fd - c.qr_dd[i]).abs() < 1e-5 * c.qr_dd[i].abs().max(1.0),
                    "{sub:?} t={t} joint {i}: fd {fd} vs {}",
                    c.qr_dd[i]
                );
            }
        }
    }
}

#[test]
fn update_allocates_nothing_and_rejects_bad_input_without_changing_state() {
    let model = panda();
    let sub = SubTaskGains {
        manipulability: 3.0,
        joint_limits: 2.0,
    };
    let mut law = AdaptiveTaskN::new(model.clone(), &config(&model, 1.0, 0.8, sub)).unwrap();
    let inputs: Vec<_> = (0..500).map(|k| path(k as f64 * 1e-3)).collect();
    ALLOCS.store(0, Ordering::Relaxed);
    ARMED.with(|a| a.set(true));
    let mut ok = 0;
    for (k, (q, qd, target)) in inputs.iter().enumerate() {
        ok += law.update(k as f64 * 1e-3, q, qd, target).is_ok() as usize;
    }
    law.start();
    ARMED.with(|a| a.set(false));
    assert_eq!(
        ALLOCS.load(Ordering::Relaxed),
        0,
        "update or start allocated"
    );
    assert_eq!(ok, 500);

    for (k, (q, qd, target)) in inputs.iter().enumerate().take(20) {
        law.update(k as f64 * 1e-3, q, qd, target).unwrap();
    }
    let before = law.theta_hat().to_vec();
    let (q, qd, target) = inputs[20];
    assert_eq!(
        law.update(0.02, &q[..6], &qd, &target),
        Err(ControlError::WrongLength)
    );
    let mut bad = q;
    bad[3] = f64::NAN;
    assert_eq!(
        law.update(0.02, &bad, &qd, &target),
        Err(ControlError::NonFiniteInput)
    );
    let mut far = target;
    far.x[0] = f64::INFINITY;
    assert_eq!(
        law.update(0.02, &q, &qd, &far),
        Err(ControlError::NonFiniteInput)
    );
    assert_eq!(law.theta_hat(), &before[..], "a rejected update changed Θ̂");
    assert!(law.update(0.02, &q, &qd, &target).is_ok());
}

/// One closed-loop run: the Panda (rbd ABA, RK4, dt 1 ms, torque held over the step)
/// under the law from the ready pose, tracking a circle of radius 0.1 m (period 2 s)
/// in the horizontal plane through the start tip position. Returns (task RMS over the
/// last second, mean manipulability).
fn closed_loop(gamma: f64, subtask: SubTaskGains, seconds: f64) -> (f64, f64) {
    let model = panda();
    let n = model.nv();
    let mut law = AdaptiveTaskN::new(model.clone(), &config(&model, gamma, 0.6, subtask)).unwrap();
    let mut data = Data::new(&model);
    let mut q = Q_READY.to_vec();
    let mut qd = vec![0.0; n];
    rbd::forward_kinematics(&model, &mut data, &q);
    let x0 = data.o_m_tip.p;
    let (r, w) = (0.1, std::f64::consts::PI);
    let circle = |t: f64| TaskPoint {
        x: [x0.x - r + r * (w * t).cos(), x0.y + r * (w * t).sin(), x0.z],
        xd: [-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.0],
        xdd: [-r * w * w * (w * t).cos(), -r * w * w * (w * t).sin(), 0.0],
    };
    let dt = 1e-3;
    let steps = (seconds / dt).round() as usize;
    let (mut sq, mut count, mut w_sum) = (0.0, 0, 0.0);
    let accel = |data: &mut Data, q: &[f64], v: &[f64], tau: &[f64]| {
        rbd::aba(&model, data, q, v, tau).to_vec()
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        let tau = law.update(t, &q, &qd, &circle(t)).unwrap().to_vec();
        let e = law.last().e;
        w_sum += law.last().w;
        if t >= seconds - 1.0 {
            sq += e.iter().map(|x| x * x).sum::<f64>();
            count += 1;
        }
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + s * y).collect()
        };
        let a1 = accel(&mut data, &q, &qd, &tau);
        let (q2, v2) = (add(&q, &qd, dt / 2.0), add(&qd, &a1, dt / 2.0));
        let a2 = accel(&mut data, &q2, &v2, &tau);
        let (q3, v3) = (add(&q, &v2, dt / 2.0), add(&qd, &a2, dt / 2.0));
        let a3 = accel(&mut data, &q3, &v3, &tau);
        let (q4, v4) = (add(&q, &v3, dt), add(&qd, &a3, dt));
        let a4 = accel(&mut data, &q4, &v4, &tau);
        for i in 0..n {
            q[i] += dt / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    ((sq / count as f64).sqrt(), w_sum / steps as f64)
}

#[test]
fn panda_closed_loop_adaptation_and_the_manipulability_subtask_do_what_they_claim() {
    let sub = SubTaskGains {
        manipulability: 100.0,
        joint_limits: 1.0,
    };
    let (rms, w_with) = closed_loop(2.0, sub, 3.0);
    let (rms_fixed, _) = closed_loop(0.0, sub, 3.0);
    let (_, w_without) = closed_loop(2.0, SubTaskGains::default(), 3.0);
    eprintln!("task RMS {rms:.3e} (Γ = 0: {rms_fixed:.3e}); mean w {w_with:.4} with the sub-task, {w_without:.4} without");
    let bound = 2e-3;
    assert!(rms < bound, "adaptive: task RMS {rms:.3e} m ≥ {bound}");
    assert!(
        rms_fixed >= 3.0 * bound,
        "Γ = 0: task RMS {rms_fixed:.3e} m does not miss the bound by 3×"
    );
    assert!(
        w_with > 1.01 * w_without,
        "mean w {w_with} with the sub-task, {w_without} without"
    );
}
