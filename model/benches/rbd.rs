//! Criterion benchmarks of the generic algorithms: the Panda (tip panda_hand_tcp,
//! fingers locked) for FK + J, RNEA, CRBA, ABA and the regressor, and the seed robots
//! as URDF (`models/planar4-table-2.1.urdf`, `models/quanser4-qarm.urdf`) for the
//! comparison with their closed forms (`cargo bench -p shared --bench models`).
//!
//! The groups `planar4-closed-vs-rbd` and `quanser4-closed-vs-rbd` time a seed robot's
//! closed form (model/src/model/planar4.rs at Table 2.1, quanser4.rs at `qarm`) and the
//! generic path on the URDF of the same preset (`models/planar4-table-2.1.urdf`,
//! `models/quanser4-qarm.urdf`, written by `hilo model urdf`) side by side, on the same
//! states, in one run: M, inverse dynamics, gravity, FK + Jacobian, the regressor,
//! forward dynamics.
//!
//! `cargo bench -p hilo-model --bench rbd -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::{Planar4Params, Quanser4Params};
use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;

fn load(file: &str, tip: &str) -> Model {
    let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
    urdf::load_file(&path, Some(tip)).unwrap_or_else(|e| panic!("{e}"))
}

/// 64 fixed pseudo-random states, cycled, so branch predictors see varied input.
fn states(n: usize) -> Vec<[Vec<f64>; 3]> {
    let mut x = 0x243f6a8885a308d3_u64;
    let mut r = move |s: f64| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        s * ((x >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
    };
    (0..64)
        .map(|_| {
            [
                (0..n).map(|_| r(3.0)).collect(),
                (0..n).map(|_| r(2.0)).collect(),
                (0..n).map(|_| r(2.0)).collect(),
            ]
        })
        .collect()
}

fn bench_robot(c: &mut Criterion, label: &str, model: &Model, with_regressor: bool) {
    let mut data = Data::new(model);
    let st = states(model.nv());
    let mut g = c.benchmark_group(label);
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % st.len();
        &st[i]
    };
    g.bench_function("fk_jacobian", |b| {
        b.iter(|| {
            let [q, _, _] = next();
            rbd::tip_jacobian(model, &mut data, black_box(q));
            black_box(data.j[(0, 0)])
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let [q, v, a] = next();
            black_box(rbd::rnea(model, &mut data, black_box(q), v, a)[0])
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            let [q, _, _] = next();
            rbd::crba(model, &mut data, black_box(q));
            black_box(data.m[(0, 0)])
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            let [q, v, a] = next();
            black_box(rbd::aba(model, &mut data, black_box(q), v, a)[0])
        })
    });
    g.bench_function("gravity", |b| {
        b.iter(|| {
            let [q, _, _] = next();
            black_box(rbd::generalized_gravity(model, &mut data, black_box(q))[0])
        })
    });
    if with_regressor {
        g.bench_function("regressor", |b| {
            b.iter(|| {
                let [q, v, a] = next();
                rbd::regressor(model, &mut data, black_box(q), v, v, a);
                black_box(data.y[(0, 0)])
            })
        });
    }
    g.finish();
}

/// Closed form and generic path on the same robot and states, alternating per function
/// (group `{robot}-closed-vs-rbd`).
fn bench_closed_vs_rbd<const TD: usize, const NP: usize>(
    c: &mut Criterion,
    group: &str,
    closed: &impl RobotModel<TD, NP>,
    model: &Model,
) {
    let mut data = Data::new(model);
    let st = states(4);
    let v4: Vec<[Vec4; 3]> = st
        .iter()
        .map(|[q, v, a]| {
            [
                Vec4::from_column_slice(q),
                Vec4::from_column_slice(v),
                Vec4::from_column_slice(a),
            ]
        })
        .collect();
    let mut g = c.benchmark_group(group);
    let mut i = 0;
    let mut k = || {
        i = (i + 1) % 64;
        i
    };
    // The closed forms' whole results are black-boxed: black-boxing one entry lets the
    // optimiser drop the rest. The generic path writes `data` behind a call it cannot see
    // through.
    g.bench_function("mass_matrix/closed", |b| {
        b.iter(|| black_box(closed.mass_matrix(black_box(&v4[k()][0]))))
    });
    g.bench_function("mass_matrix/rbd", |b| {
        b.iter(|| {
            rbd::crba(model, &mut data, black_box(&st[k()][0]));
            black_box(data.m[(0, 0)])
        })
    });
    g.bench_function("inverse_dynamics/closed", |b| {
        b.iter(|| {
            let [q, v, a] = &v4[k()];
            black_box(closed.inverse_dynamics(black_box(q), v, a))
        })
    });
    g.bench_function("inverse_dynamics/rbd", |b| {
        b.iter(|| {
            let [q, v, a] = &st[k()];
            black_box(rbd::rnea(model, &mut data, black_box(q), v, a)[0])
        })
    });
    g.bench_function("gravity/closed", |b| {
        b.iter(|| black_box(closed.gravity(black_box(&v4[k()][0]))))
    });
    g.bench_function("gravity/rbd", |b| {
        b.iter(|| black_box(rbd::generalized_gravity(model, &mut data, black_box(&st[k()][0]))[0]))
    });
    g.bench_function("fk_jacobian/closed", |b| {
        b.iter(|| {
            let q = black_box(&v4[k()][0]);
            black_box((closed.forward_kinematics(q), closed.jacobian(q)))
        })
    });
    g.bench_function("fk_jacobian/rbd", |b| {
        b.iter(|| {
            rbd::tip_jacobian(model, &mut data, black_box(&st[k()][0]));
            black_box(data.j[(0, 0)])
        })
    });
    g.bench_function("regressor/closed", |b| {
        b.iter(|| {
            let [q, v, a] = &v4[k()];
            black_box(closed.regressor(black_box(q), v, v, a))
        })
    });
    g.bench_function("regressor/rbd", |b| {
        b.iter(|| {
            let [q, v, a] = &st[k()];
            rbd::regressor(model, &mut data, black_box(q), v, v, a);
            black_box(data.y[(0, 0)])
        })
    });
    g.bench_function("forward_dynamics/closed", |b| {
        b.iter(|| {
            let [q, v, a] = &v4[k()];
            black_box(closed.forward_dynamics(black_box(q), v, a))
        })
    });
    g.bench_function("forward_dynamics/rbd", |b| {
        b.iter(|| {
            let [q, v, a] = &st[k()];
            black_box(rbd::aba(model, &mut data, black_box(q), v, a)[0])
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_robot(c, "panda", &load("panda.urdf", "panda_hand_tcp"), true);
    bench_robot(
        c,
        "planar4-urdf",
        &load("planar4-table-2.1.urdf", "tip"),
        true,
    );
    bench_robot(
        c,
        "quanser4-urdf",
        &load("quanser4-qarm.urdf", "payload"),
        true,
    );
    let planar4 = Planar4::new(Planar4Params::preset("table-2.1").expect("preset table-2.1"));
    let urdf = load("planar4-table-2.1.urdf", "tip");
    bench_closed_vs_rbd(c, "planar4-closed-vs-rbd", &planar4, &urdf);
    let quanser4 = Quanser4::new(Quanser4Params::preset("qarm").expect("preset qarm"));
    let urdf = load("quanser4-qarm.urdf", "payload");
    bench_closed_vs_rbd(c, "quanser4-closed-vs-rbd", &quanser4, &urdf);
}

criterion_group!(rbd_benches, benches);
criterion_main!(rbd_benches);
