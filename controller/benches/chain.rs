//! The n-joint laws' `update()` on the Panda (7 joints, from its URDF), and, in the
//! same run, the seed's closed-form 4-DOF laws against the same laws on the generic
//! path (`hilo_model::rbd`) for the same robot: planar4 as URDF
//! (`hilo model urdf --robot planar4`, model/src/urdf/seed.rs) with the same
//! parameters, trajectory and gains. Group `closed-vs-generic` holds both sides.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion};
use std::hint::black_box;
use std::path::Path;

use controller::adaptive_joint::AdaptiveJoint;
use controller::build::{chain_law, BuildOptions, ChainLaws};
use controller::chain::{AdaptiveJointN, ChainInput, ChainLaw, ChainTrajectory, FlPdN};
use controller::fl_pd::FlPd;
use controller::law::{ControlLaw, LawInput};
use controller::trajectory::JointTrajectory;
use hilo_model::model::{Planar4, Vec4};
use hilo_model::params::RobotParams;
use hilo_model::urdf::seed::{planar4_urdf, Planar4Urdf};
use shared::scenario::{ControllerConfig, Scenario};

fn scenario(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    Scenario::load(Some(&dir.join(format!("{name}.toml")))).unwrap()
}

/// State k of a motion about `q0` (the same for both paths of a comparison).
fn state(q0: &[f64], k: u64) -> ([f64; 16], [f64; 16], f64) {
    let t = k as f64 * 1e-3;
    let ph = (k % 1000) as f64 * 6.283e-3;
    let (mut q, mut qd) = ([0.0; 16], [0.0; 16]);
    for i in 0..q0.len() {
        let w = 0.3 - 0.1 * i as f64;
        q[i] = q0[i] + w * 0.1 * ph.sin();
        qd[i] = w * 0.3 * ph.cos();
    }
    (q, qd, t)
}

fn bench_chain<L: ChainLaw>(
    c: &mut BenchmarkGroup<'_, WallTime>,
    label: &str,
    mut law: L,
    q0: &[f64],
) {
    let n = q0.len();
    law.start(&ChainInput::new(0.0, q0, &[0.0; 16][..n], [0.0; 3]));
    let mut k = 0;
    c.bench_function(label, |b| {
        b.iter(|| {
            k += 1;
            let (q, qd, t) = state(q0, k);
            let x = ChainInput::new(t, &q[..n], &qd[..n], [0.0; 3]);
            black_box(law.update(black_box(&x), 1e-3).map(|c| c.tau[0]))
        })
    });
}

fn bench_closed<L: ControlLaw>(
    c: &mut BenchmarkGroup<'_, WallTime>,
    label: &str,
    mut law: L,
    q0: &[f64],
) {
    let v = |a: &[f64; 16]| Vec4::new(a[0], a[1], a[2], a[3]);
    law.start(&LawInput {
        t: 0.0,
        q: Vec4::from_column_slice(q0),
        qd: Vec4::zeros(),
        f_ext: [0.0; 3],
    });
    let mut k = 0;
    c.bench_function(label, |b| {
        b.iter(|| {
            k += 1;
            let (q, qd, t) = state(q0, k);
            let x = LawInput {
                t,
                q: v(&q),
                qd: v(&qd),
                f_ext: [0.0; 3],
            };
            black_box(law.update(black_box(&x), 1e-3).map(|c| c.tau[0]))
        })
    });
}

fn panda(c: &mut Criterion) {
    let mut g = c.benchmark_group("panda");
    let on = BuildOptions::default();
    for (file, label, opts) in [
        ("panda-fl-pd", "update/fl-pd", on),
        ("panda-adaptive-joint", "update/adaptive-joint", on),
        ("panda-adaptive-task", "update/adaptive-task", on),
        (
            "panda-adaptive-task",
            "update/adaptive-task-no-subtask",
            BuildOptions { subtask: false },
        ),
    ] {
        let sc = scenario(file);
        match chain_law(&sc, opts).unwrap().unwrap() {
            ChainLaws::FlPd(l) => bench_chain(&mut g, label, l, sc.q0.as_slice()),
            ChainLaws::AdaptiveJoint(l) => bench_chain(&mut g, label, l, sc.q0.as_slice()),
            ChainLaws::Impedance(l) => bench_chain(&mut g, label, l, sc.q0.as_slice()),
            ChainLaws::AdaptiveTask(l) => bench_chain(&mut g, label, l, sc.q0.as_slice()),
        }
    }
    g.finish();
}

/// planar4 (the adaptive-joint scenario's parameters, trajectory and gains) in closed
/// form and as URDF on the generic path: fl-pd and adaptive-joint each way.
fn closed_vs_generic(c: &mut Criterion) {
    let sc = scenario("adaptive-joint");
    let RobotParams::Planar4(p) = &sc.robot else {
        panic!("planar4 scenario")
    };
    let urdf = planar4_urdf(
        &Planar4Urdf {
            l: p.l,
            lc: p.lc,
            m: p.m,
            inertia: p.inertia,
        },
        "bench",
    );
    let model = hilo_model::urdf::from_str(&urdf, "<planar4>", None).unwrap();
    let ControllerConfig::AdaptiveJoint(a) = &sc.controller else {
        panic!("adaptive-joint scenario")
    };
    let (kp, kd) = (a.kp.four(), a.kd.four());
    let q0 = sc.q0.as_slice();
    let closed = Planar4::new(p.clone());
    let tr4 = JointTrajectory::from_config(&sc.trajectory, sc.q0.four());
    let trn = ChainTrajectory::from_config(&sc.trajectory, q0);
    let mut g = c.benchmark_group("closed-vs-generic");
    let fl4 = FlPd::new(closed.clone(), kp, kd, tr4.clone());
    bench_closed(&mut g, "fl-pd/planar4 closed form", fl4, q0);
    let fln = FlPdN::new(model.clone(), &kp, &kd, trn);
    bench_chain(&mut g, "fl-pd/planar4 generic rbd", fln, q0);
    let ad4 = AdaptiveJoint::new(closed, kp, kd, &a.adaptation, tr4);
    bench_closed(&mut g, "adaptive-joint/planar4 closed form", ad4, q0);
    let adn = AdaptiveJointN::new(model, &kp, &kd, &a.adaptation, trn);
    bench_chain(&mut g, "adaptive-joint/planar4 generic rbd", adn, q0);
    g.finish();
}

criterion_group!(benches, panda, closed_vs_generic);
criterion_main!(benches);
