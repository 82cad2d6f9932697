//! `update()` of the n-joint adaptive task-space law (controller/src/adaptive_task_n.rs)
//! on the Panda (tip panda_hand_tcp): with both sub-tasks (the kinematic Hessian and
//! the manipulability gradient every cycle), with the joint-range sub-task only, and
//! without sub-task. Inputs move along the ready pose and a task-space circle.
//!
//! `cargo bench -p hilo-controller --bench task_n -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use controller::adaptive_task_n::{AdaptiveTaskN, AdaptiveTaskNConfig, TaskPoint};
use controller::subtask_n::SubTaskGains;
use criterion::{criterion_group, criterion_main, Criterion};
use hilo_model::urdf;

const Q_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn bench(c: &mut Criterion) {
    let path = format!("{}/../models/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let model = urdf::load_file(&path, Some("panda_hand_tcp")).unwrap_or_else(|e| panic!("{e}"));
    let mut g = c.benchmark_group("panda-adaptive-task-n");
    for (label, sub) in [
        (
            "update/manipulability+limits",
            SubTaskGains {
                manipulability: 4.0,
                joint_limits: 1.0,
            },
        ),
        (
            "update/limits",
            SubTaskGains {
                manipulability: 0.0,
                joint_limits: 1.0,
            },
        ),
        ("update/no-subtask", SubTaskGains::default()),
    ] {
        let cfg = AdaptiveTaskNConfig {
            ks: vec![20.0; 7],
            lambda: 10.0,
            kx: 300.0,
            gamma: vec![2.0; 70],
            theta_hat0: model.parameters().iter().map(|p| 0.6 * p).collect(),
            subtask: sub,
        };
        let mut law = AdaptiveTaskN::new(model.clone(), &cfg).unwrap_or_else(|e| panic!("{e}"));
        let mut k: u64 = 0;
        g.bench_function(label, |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * 1e-3;
                let (s, co) = (3.0 * t).sin_cos();
                let mut q = Q_READY;
                let mut qd = [0.0; 7];
                for i in 0..7 {
                    q[i] += 0.1 * s * (1.0 + 0.1 * i as f64);
                    qd[i] = 0.3 * co * (1.0 + 0.1 * i as f64);
                }
                let target = TaskPoint {
                    x: [0.3 + 0.1 * co, 0.1 * s, 0.5],
                    xd: [-0.3 * s, 0.3 * co, 0.0],
                    xdd: [-0.9 * co, -0.9 * s, 0.0],
                };
                black_box(law.update(t, black_box(&q), &qd, &target).map(|tau| tau[0]))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
