//! The torque computation of every law (`update()`), as the live loop calls it: one
//! state in, τ out. Inputs move along the start configuration so trig and branches
//! see realistic values.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

use controller::build::{with_law, BuildOptions, LawVisitor};
use controller::law::{ControlLaw, LawInput};
use hilo_model::model::{RobotModel, Vec4};
use shared::scenario::Scenario;

struct Bench<'a> {
    c: &'a mut Criterion,
    name: String,
    q0: [f64; 4],
}

impl LawVisitor for Bench<'_> {
    type Out = ();
    fn visit<R, L, const TD: usize, const NP: usize>(self, _m: R, mut law: L)
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw,
    {
        let q0 = Vec4::from(self.q0);
        let w = Vec4::new(0.3, -0.2, 0.25, 0.4);
        let mut k: u64 = 0;
        law.start(&LawInput {
            t: 0.0,
            q: q0,
            qd: Vec4::zeros(),
            f_ext: [0.0; 3],
        });
        self.c.bench_function(&self.name, |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * 1e-3;
                let ph = (k % 1000) as f64 * 6.283e-3;
                let x = LawInput {
                    t,
                    q: q0 + w * (0.1 * ph.sin()),
                    qd: w * (0.3 * ph.cos()),
                    f_ext: [0.0; 3],
                };
                black_box(law.update(black_box(&x), 1e-3))
            })
        });
    }
}

fn updates(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for (file, label, subtask) in [
        ("fl-pd", "update/fl-pd (planar4)", true),
        ("adaptive-joint", "update/adaptive-joint (planar4)", true),
        (
            "adaptive-task-type1",
            "update/adaptive-task, Ψ eq. 4 (planar4)",
            true,
        ),
        (
            "manipulability",
            "update/adaptive-task, Ψ = k∇w (planar4)",
            true,
        ),
        (
            "manipulability",
            "update/adaptive-task, Ψ = 0 (planar4)",
            false,
        ),
        ("impedance", "update/impedance (planar4)", true),
        ("quanser-fl-pd", "update/fl-pd (quanser4)", true),
        ("quanser-adaptive", "update/adaptive-joint (quanser4)", true),
    ] {
        let sc = Scenario::load(Some(&dir.join(format!("{file}.toml")))).unwrap();
        with_law(
            &sc,
            BuildOptions { subtask },
            Bench {
                c,
                name: label.into(),
                q0: sc.q0.four(),
            },
        )
        .unwrap();
    }
}

criterion_group!(benches, updates);
criterion_main!(benches);
