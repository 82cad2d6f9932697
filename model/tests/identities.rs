//! Identities of the generic algorithms on the Panda and the UR5, each against an
//! independent derivation: finite differences of M, V and FK, the Christoffel symmetry,
//! and energy conservation of ABA under RK4.

use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;

fn robots() -> Vec<(&'static str, Model)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
    vec![
        (
            "panda",
            urdf::load_file(format!("{dir}/panda.urdf"), Some("panda_hand_tcp")).unwrap(),
        ),
        (
            "ur5",
            urdf::load_file(format!("{dir}/ur5.urdf"), Some("tool0")).unwrap(),
        ),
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

fn mass(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Vec<f64>> {
    rbd::crba(model, data, q);
    let n = model.nv();
    (0..n)
        .map(|i| (0..n).map(|j| data.m[(i, j)]).collect())
        .collect()
}

fn axpy(x: &[f64], s: f64, d: &[f64]) -> Vec<f64> {
    x.iter().zip(d).map(|(a, b)| a + s * b).collect()
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for (name, model) in robots() {
        let n = model.nv();
        let mut data = Data::new(&model);
        for _ in 0..50 {
            let q = rng.vec(n, 3.0);
            let m = mass(&model, &mut data, &q);
            let mm = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]);
            assert_eq!(mm, mm.transpose(), "{name}: M not symmetric");
            let eig = mm.symmetric_eigenvalues();
            assert!(eig.min() > 1e-4, "{name}: M not PD: {eig}");
        }
    }
}

#[test]
fn mdot_minus_two_c_is_skew_and_c_is_christoffel() {
    let mut rng = Rng(12345);
    let h = 1e-6;
    for (name, model) in robots() {
        let n = model.nv();
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, qd) = (rng.vec(n, 3.0), rng.vec(n, 2.0));
            let mp = mass(&model, &mut data, &axpy(&q, h, &qd));
            let mm = mass(&model, &mut data, &axpy(&q, -h, &qd));
            rbd::coriolis_matrix(&model, &mut data, &q, &qd);
            let c = data.c;
            let mut worst = 0.0_f64;
            for i in 0..n {
                for j in 0..n {
                    let md = |i: usize, j: usize| (mp[i][j] - mm[i][j]) / (2.0 * h);
                    let s = md(i, j) - 2.0 * c[(i, j)] + md(j, i) - 2.0 * c[(j, i)];
                    worst = worst.max(s.abs());
                }
            }
            assert!(worst < 1e-7, "{name}: Ṁ − 2C not skew ({worst:e})");
            // Christoffel: C(q, x) y = C(q, y) x.
            let (x, y) = (rng.vec(n, 2.0), rng.vec(n, 2.0));
            let cxy = rbd::coriolis_times(&model, &mut data, &q, &x, &y).to_vec();
            let cyx = rbd::coriolis_times(&model, &mut data, &q, &y, &x).to_vec();
            for k in 0..n {
                assert!(
                    (cxy[k] - cyx[k]).abs() < 1e-12 * (1.0 + cxy[k].abs()),
                    "{name}: C not symmetric in its slots"
                );
            }
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let mut rng = Rng(777);
    let h = 1e-6;
    for (name, model) in robots() {
        let n = model.nv();
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let q = rng.vec(n, 3.0);
            let g = rbd::generalized_gravity(&model, &mut data, &q).to_vec();
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let vp = rbd::potential_energy(&model, &mut data, &axpy(&q, h, &e));
                let vm = rbd::potential_energy(&model, &mut data, &axpy(&q, -h, &e));
                let fd = (vp - vm) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                    "{name}: G[{k}] {} vs ∂V/∂q {fd}",
                    g[k]
                );
            }
        }
    }
}

#[test]
fn jacobian_is_the_derivative_of_forward_kinematics() {
    let mut rng = Rng(4242);
    let h = 1e-6;
    for (name, model) in robots() {
        let n = model.nv();
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, qd) = (rng.vec(n, 3.0), rng.vec(n, 2.0));
            rbd::jacobian_time_variation(&model, &mut data, &q, &qd);
            let (j, djdq) = (data.j, data.dj_dq);
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                rbd::forward_kinematics(&model, &mut data, &axpy(&q, h, &e));
                let (pp, rp) = (data.o_m_tip.p, data.o_m_tip.r);
                rbd::forward_kinematics(&model, &mut data, &axpy(&q, -h, &e));
                let (pm, rm) = (data.o_m_tip.p, data.o_m_tip.r);
                let dp = (pp - pm) / (2.0 * h);
                // Angular rate from Ṙ Rᵀ = [ω]×.
                rbd::forward_kinematics(&model, &mut data, &q);
                let w = (rp - rm) / (2.0 * h) * data.o_m_tip.r.transpose();
                let om = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
                for r in 0..3 {
                    assert!((dp[r] - j[(r, k)]).abs() < 1e-7, "{name}: J[{r},{k}]");
                    assert!(
                        (om[r] - j[(r + 3, k)]).abs() < 1e-7,
                        "{name}: J[{},{k}]",
                        r + 3
                    );
                }
            }
            // J̇ q̇ = d/dt (J) q̇ along q̇, by central differences.
            rbd::tip_jacobian(&model, &mut data, &axpy(&q, h, &qd));
            let jp = data.j;
            rbd::tip_jacobian(&model, &mut data, &axpy(&q, -h, &qd));
            let jm = data.j;
            for r in 0..6 {
                let fd: f64 = (0..n)
                    .map(|k| (jp[(r, k)] - jm[(r, k)]) / (2.0 * h) * qd[k])
                    .sum();
                assert!(
                    (fd - djdq[r]).abs() < 1e-6,
                    "{name}: J̇q̇[{r}] {} vs {fd}",
                    djdq[r]
                );
            }
        }
    }
}

#[test]
fn aba_inverts_rnea_and_crba() {
    let mut rng = Rng(99);
    for (name, model) in robots() {
        let n = model.nv();
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, qd, qdd) = (rng.vec(n, 3.0), rng.vec(n, 2.0), rng.vec(n, 2.0));
            let tau = rbd::rnea(&model, &mut data, &q, &qd, &qdd).to_vec();
            let back = rbd::aba(&model, &mut data, &q, &qd, &tau).to_vec();
            for k in 0..n {
                assert!(
                    (back[k] - qdd[k]).abs() < 1e-9,
                    "{name}: ABA(RNEA) ≠ id at {k}"
                );
            }
        }
    }
}

/// Max |E − E0| / (|KE0| + |V0|) over a free-motion run of `steps` RK4 steps on ABA.
fn energy_drift(model: &Model, q0: &[f64], qd0: &[f64], dt: f64, steps: usize) -> f64 {
    let n = model.nv();
    let mut data = Data::new(model);
    let zero = vec![0.0; n];
    let energy = |data: &mut Data, q: &[f64], qd: &[f64]| {
        rbd::kinetic_energy(model, data, q, qd) + rbd::potential_energy(model, data, q)
    };
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let e0 = energy(&mut data, &q, &qd);
    let scale = rbd::kinetic_energy(model, &mut data, &q, &qd).abs()
        + rbd::potential_energy(model, &mut data, &q).abs();
    let mut worst = 0.0_f64;
    let acc = |data: &mut Data, q: &[f64], qd: &[f64]| rbd::aba(model, data, q, qd, &zero).to_vec();
    for _ in 0..steps {
        let k1v = acc(&mut data, &q, &qd);
        let k1q = qd.clone();
        let (q2, qd2) = (axpy(&q, dt / 2.0, &k1q), axpy(&qd, dt / 2.0, &k1v));
        let k2v = acc(&mut data, &q2, &qd2);
        let (q3, qd3) = (axpy(&q, dt / 2.0, &qd2), axpy(&qd, dt / 2.0, &k2v));
        let k3v = acc(&mut data, &q3, &qd3);
        let (q4, qd4) = (axpy(&q, dt, &qd3), axpy(&qd, dt, &k3v));
        let k4v = acc(&mut data, &q4, &qd4);
        for i in 0..n {
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * qd2[i] + 2.0 * qd3[i] + qd4[i]);
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        worst = worst.max((energy(&mut data, &q, &qd) - e0).abs() / scale);
    }
    worst
}

fn start(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let n = model.nv();
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let qd: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.5 } else { -0.4 })
        .collect();
    (q, qd)
}

/// The full 10 s for both robots (about 8 s in the test profile; in release 2.7 s:
/// Panda 5.9e-11, UR5 5.8e-13).
#[test]
fn energy_drift_ten_seconds() {
    for (name, model) in robots() {
        let (q, qd) = start(&model);
        let drift = energy_drift(&model, &q, &qd, 1e-4, 100_000);
        println!("{name}: energy drift over 10 s {drift:.2e}");
        assert!(drift <= 1e-9, "{name}: drift {drift:e}");
    }
}
