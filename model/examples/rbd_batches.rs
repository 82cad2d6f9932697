//! hilo-model's side of the same-run comparison with Pinocchio C++: times FK + J,
//! RNEA, CRBA, ABA and the regressor exactly as scripts/bench_pinocchio.cpp does
//! (64 pre-drawn random states, 2000 warm-up calls, the median over 51 batches of
//! 2000 calls), so that on a loaded machine both sides see the same statistic — a
//! batch median discards the batches a preemption hit, a criterion mean does not.
//!
//! `cargo run --release -p hilo-model --example rbd_batches -- models/panda.urdf panda_hand_tcp`
//! (scripts/bench_rbd_vs_pinocchio.sh alternates it with the Pinocchio binary).

use std::hint::black_box;

#[path = "common/batches.rs"]
mod batches;
use batches::{median_ns, uniform};

use hilo_model::rbd::{self, Data};
use hilo_model::urdf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(file), Some(tip)) = (args.first(), args.get(1)) else {
        eprintln!("usage: rbd_batches URDF TIP");
        std::process::exit(2);
    };
    let model = match urdf::load_file(file, Some(tip)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("rbd_batches: {e}");
            std::process::exit(1);
        }
    };
    let n = model.nv();
    let mut data = Data::new(&model);
    let mut r = uniform();
    let mut draw =
        |s: f64| -> Vec<Vec<f64>> { (0..64).map(|_| (0..n).map(|_| r(s)).collect()).collect() };
    let (q, v, a, tau) = (draw(3.0), draw(2.0), draw(2.0), draw(10.0));
    let k = |i: usize| i % 64;
    let fkj = median_ns(|i| {
        rbd::tip_jacobian(&model, &mut data, black_box(&q[k(i)]));
        black_box(data.j[(0, 0)]);
    });
    let rnea = median_ns(|i| {
        black_box(rbd::rnea(&model, &mut data, black_box(&q[k(i)]), &v[k(i)], &a[k(i)])[0]);
    });
    let crba = median_ns(|i| {
        rbd::crba(&model, &mut data, black_box(&q[k(i)]));
        black_box(data.m[(0, 0)]);
    });
    let aba = median_ns(|i| {
        black_box(rbd::aba(&model, &mut data, black_box(&q[k(i)]), &v[k(i)], &tau[k(i)])[0]);
    });
    let reg = median_ns(|i| {
        let j = k(i);
        rbd::regressor(&model, &mut data, black_box(&q[j]), &v[j], &v[j], &a[j]);
        black_box(data.y[(0, 0)]);
    });
    println!(
        "{{\"tool\":\"hilo-model\",\"urdf\":\"{file}\",\"nv\":{n},\"fk_jacobian_ns\":{fkj:.1},\
         \"rnea_ns\":{rnea:.1},\"crba_ns\":{crba:.1},\"aba_ns\":{aba:.1},\"regressor_ns\":{reg:.1}}}"
    );
}
