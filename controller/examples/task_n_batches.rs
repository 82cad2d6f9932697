//! `update()` of the n-joint adaptive task-space law on the Panda, timed like
//! model/examples/rbd_batches.rs (median over 51 batches of 2000 calls, after 2000
//! warm-up calls): on a loaded machine a batch median discards the preempted batches
//! that inflate criterion's figures (controller/benches/task_n.rs has the criterion
//! version).
//!
//! `cargo run --release -p hilo-controller --example task_n_batches`

use std::hint::black_box;
use std::time::Instant;

use controller::adaptive_task_n::{AdaptiveTaskN, AdaptiveTaskNConfig, TaskPoint};
use controller::subtask_n::SubTaskGains;
use hilo_model::urdf;

const Q_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn main() {
    let path = format!("{}/../models/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    let model = match urdf::load_file(&path, Some("panda_hand_tcp")) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("task_n_batches: {e}");
            std::process::exit(1);
        }
    };
    let mut out = Vec::new();
    for (label, sub) in [
        (
            "manipulability+limits",
            SubTaskGains {
                manipulability: 4.0,
                joint_limits: 1.0,
            },
        ),
        (
            "limits",
            SubTaskGains {
                manipulability: 0.0,
                joint_limits: 1.0,
            },
        ),
        ("no_subtask", SubTaskGains::default()),
    ] {
        let cfg = AdaptiveTaskNConfig {
            ks: vec![20.0; 7],
            lambda: 10.0,
            kx: 300.0,
            gamma: vec![2.0; 70],
            theta_hat0: model.parameters().iter().map(|p| 0.6 * p).collect(),
            subtask: sub,
        };
        let mut law = match AdaptiveTaskN::new(model.clone(), &cfg) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("task_n_batches: {e}");
                std::process::exit(1);
            }
        };
        let mut k: u64 = 0;
        let mut call = || {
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
            black_box(law.update(t, black_box(&q), &qd, &target).map(|tau| tau[0])).ok();
        };
        for _ in 0..2000 {
            call();
        }
        let mut per_call: Vec<f64> = (0..51)
            .map(|_| {
                let t0 = Instant::now();
                for _ in 0..2000 {
                    call();
                }
                t0.elapsed().as_nanos() as f64 / 2000.0
            })
            .collect();
        per_call.sort_by(f64::total_cmp);
        out.push(format!("\"{label}_ns\":{:.1}", per_call[25]));
    }
    println!(
        "{{\"tool\":\"hilo-controller\",\"law\":\"adaptive-task-n\",\"robot\":\"panda\",{}}}",
        out.join(",")
    );
}
