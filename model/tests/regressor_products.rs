//! `regressor_times` (Y Θ̂) and `regressor_transpose_times` (Yᵀ s), the O(n)
//! recursions, against the explicit n × 10n regressor on the Panda, the UR5 and the
//! two seed robots' URDFs, at random states, v ≠ q̇, and random Θ̂ (not the model's:
//! a recursion that used the model's inertias would fail).

use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;

fn robots() -> Vec<(&'static str, Model)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
    let load = |f: &str, tip: &str| {
        urdf::load_file(format!("{dir}/{f}"), Some(tip)).unwrap_or_else(|e| panic!("{f}: {e}"))
    };
    vec![
        ("panda", load("panda.urdf", "panda_hand_tcp")),
        ("ur5", load("ur5.urdf", "tool0")),
        ("planar4", load("planar4-table-2.1.urdf", "tip")),
        ("quanser4", load("quanser4-qarm.urdf", "payload")),
    ]
}

/// Deterministic pseudo-random numbers in [−1, 1) (xorshift; no dependency).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * self.next()).collect()
    }
}

/// Relative error of `got` against `want`, scaled by the largest entry of `want`
/// (entries that cancel to ~0 are compared at the vector's scale).
fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0, "a zero reference discriminates nothing");
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn products_equal_the_explicit_regressor() {
    let mut rng = Rng(0x2545f4914f6cdd1d);
    for (name, model) in robots() {
        let n = model.nv();
        let np = 10 * n;
        let mut data = Data::new(&model);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let (q, qd) = (rng.vec(n, 3.0), rng.vec(n, 2.0));
            let (v, a) = (rng.vec(n, 2.0), rng.vec(n, 5.0));
            let theta: Vec<f64> = model
                .parameters()
                .iter()
                .map(|p| p * (1.0 + 0.5 * rng.next()) + 0.01 * rng.next())
                .collect();
            let s = rng.vec(n, 1.0);
            rbd::regressor(&model, &mut data, &q, &qd, &v, &a);
            let y = &data.y;
            let want_t: Vec<f64> = (0..n)
                .map(|i| (0..np).map(|c| y[(i, c)] * theta[c]).sum())
                .collect();
            let want_ts: Vec<f64> = (0..np)
                .map(|c| (0..n).map(|i| y[(i, c)] * s[i]).sum())
                .collect();
            let (mut yt, mut yts) = (vec![0.0; n], vec![0.0; np]);
            rbd::regressor_times(&model, &mut data, &q, &qd, &v, &a, &theta, &mut yt);
            worst = worst.max(rel_err(&yt, &want_t));
            rbd::regressor_transpose_times(&model, &mut data, &q, &qd, &v, &a, &s, &mut yts);
            worst = worst.max(rel_err(&yts, &want_ts));
            let (mut yt2, mut yts2) = (vec![0.0; n], vec![0.0; np]);
            rbd::regressor_products(
                &model, &mut data, &q, &qd, &v, &a, &theta, &s, &mut yt2, &mut yts2,
            );
            assert_eq!((&yt2, &yts2), (&yt, &yts), "{name}: one pass ≠ two passes");
        }
        assert!(worst <= 1e-12, "{name}: worst relative error {worst:e}");
    }
}
