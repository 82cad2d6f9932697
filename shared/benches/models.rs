//! Per-call cost of the model functions, both robots (`cargo bench -p hilo-shared`).
//! Inputs go through `black_box` so nothing is constant-folded; results too.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::{Planar4Params, Quanser4Params};

fn bench_robot<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(c: &mut Criterion, r: &R) {
    let q = Vec4::new(0.3, -0.7, 1.1, 0.4);
    let qd = Vec4::new(0.5, -0.2, 0.8, -1.0);
    let v = Vec4::new(0.1, 0.2, -0.3, 0.4);
    let a = Vec4::new(1.0, -2.0, 0.5, 0.3);
    let tau = r.inverse_dynamics(&q, &qd, &a);
    let mut g = c.benchmark_group(r.name());
    g.bench_function("mass_matrix", |b| b.iter(|| r.mass_matrix(black_box(&q))));
    g.bench_function("gravity", |b| b.iter(|| r.gravity(black_box(&q))));
    g.bench_function("coriolis", |b| {
        b.iter(|| r.coriolis(black_box(&q), black_box(&qd)))
    });
    g.bench_function("inverse_dynamics", |b| {
        b.iter(|| r.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&a)))
    });
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| r.forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("regressor", |b| {
        b.iter(|| r.regressor(black_box(&q), black_box(&qd), black_box(&v), black_box(&a)))
    });
    g.bench_function("fk_jacobian", |b| {
        b.iter(|| {
            let q = black_box(&q);
            (r.forward_kinematics(q), r.jacobian(q))
        })
    });
    g.finish();
}

fn models(c: &mut Criterion) {
    bench_robot(c, &Planar4::new(Planar4Params::default()));
    bench_robot(c, &Quanser4::new(Quanser4Params::default()));
}

criterion_group!(benches, models);
criterion_main!(benches);
