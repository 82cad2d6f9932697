//! The seed robots' closed forms against the generic algorithms on the URDF of the same
//! preset, timed by rbd_batches' method (64 pre-drawn states, 2000 warm-up calls, the
//! median of 51 batches of 2000 calls, closed and generic alternating per function) so
//! that a loaded machine's preemptions drop out of the figure, which criterion's mean
//! does not. One JSON line per robot: ns per call, `closed_*` and `rbd_*`.
//!
//! `cargo run --release -p hilo-model --example closed_vs_rbd`

use std::hint::black_box;

#[path = "common/batches.rs"]
mod batches;
use batches::{median_ns, uniform};

use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::{Planar4Params, Quanser4Params};
use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;

/// 64 states (q, v, a) uniform in (−3, 3), (−2, 2), (−2, 2), as rbd_batches draws them.
fn states() -> Vec<[Vec4; 3]> {
    let mut r = uniform();
    let mut v = |s: f64| Vec4::new(r(s), r(s), r(s), r(s));
    (0..64).map(|_| [v(3.0), v(2.0), v(2.0)]).collect()
}

fn compare<const TD: usize, const NP: usize>(
    robot: &str,
    closed: &impl RobotModel<TD, NP>,
    model: &Model,
) {
    let mut data = Data::new(model);
    let st = states();
    let sl: Vec<[Vec<f64>; 3]> = st
        .iter()
        .map(|s| s.map(|x| x.as_slice().to_vec()))
        .collect();
    let k = |i: usize| i % 64;
    let mut out = vec![];
    let mut put = |name: &str, closed_ns: f64, rbd_ns: f64| {
        out.push(format!(
            "\"closed_{name}_ns\":{closed_ns:.1},\"rbd_{name}_ns\":{rbd_ns:.1}"
        ));
    };
    let c = median_ns(|i| {
        black_box(closed.mass_matrix(black_box(&st[k(i)][0])));
    });
    let g = median_ns(|i| {
        rbd::crba(model, &mut data, black_box(&sl[k(i)][0]));
        black_box(data.m[(0, 0)]);
    });
    put("mass_matrix", c, g);
    let c = median_ns(|i| {
        let [q, v, a] = &st[k(i)];
        black_box(closed.inverse_dynamics(black_box(q), v, a));
    });
    let g = median_ns(|i| {
        let [q, v, a] = &sl[k(i)];
        black_box(rbd::rnea(model, &mut data, black_box(q), v, a)[0]);
    });
    put("inverse_dynamics", c, g);
    let c = median_ns(|i| {
        black_box(closed.gravity(black_box(&st[k(i)][0])));
    });
    let g = median_ns(|i| {
        black_box(rbd::generalized_gravity(model, &mut data, black_box(&sl[k(i)][0]))[0]);
    });
    put("gravity", c, g);
    let c = median_ns(|i| {
        let q = black_box(&st[k(i)][0]);
        black_box((closed.forward_kinematics(q), closed.jacobian(q)));
    });
    let g = median_ns(|i| {
        rbd::tip_jacobian(model, &mut data, black_box(&sl[k(i)][0]));
        black_box(data.j[(0, 0)]);
    });
    put("fk_jacobian", c, g);
    let c = median_ns(|i| {
        let [q, v, a] = &st[k(i)];
        black_box(closed.regressor(black_box(q), v, v, a));
    });
    let g = median_ns(|i| {
        let [q, v, a] = &sl[k(i)];
        rbd::regressor(model, &mut data, black_box(q), v, v, a);
        black_box(data.y[(0, 0)]);
    });
    put("regressor", c, g);
    let c = median_ns(|i| {
        let [q, v, a] = &st[k(i)];
        black_box(closed.forward_dynamics(black_box(q), v, a));
    });
    let g = median_ns(|i| {
        let [q, v, a] = &sl[k(i)];
        black_box(rbd::aba(model, &mut data, black_box(q), v, a)[0]);
    });
    put("forward_dynamics", c, g);
    println!("{{\"robot\":\"{robot}\",{}}}", out.join(","));
}

fn load(file: &str, tip: &str) -> Model {
    let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
    urdf::load_file(&path, Some(tip)).unwrap_or_else(|e| {
        eprintln!("closed_vs_rbd: {e}");
        std::process::exit(1);
    })
}

fn main() {
    let planar4 = Planar4::new(Planar4Params::preset("table-2.1").expect("preset table-2.1"));
    compare("planar4", &planar4, &load("planar4-table-2.1.urdf", "tip"));
    let quanser4 = Quanser4::new(Quanser4Params::preset("qarm").expect("preset qarm"));
    compare(
        "quanser4",
        &quanser4,
        &load("quanser4-qarm.urdf", "payload"),
    );
}
