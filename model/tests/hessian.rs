//! The kinematic Hessian and the manipulability gradient (model/src/rbd/hessian.rs) on
//! the Panda and the UR5 at random configurations, against finite differences of
//! quantities computed independently from `tip_jacobian` (J) and `jacobian_time_variation`
//! (J̇): J_p and J̇_p themselves, `H_k = ∂J_p/∂q_k`, `∂w/∂q` with
//! `w = √det(J_pJ_pᵀ)` from nalgebra's determinant, and `d/dt ∂w/∂q` along q + t q̇.

use hilo_model::rbd::{self, Data, Hessian, Model};
use hilo_model::urdf;
use nalgebra::Matrix3;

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

struct Rng(u64);
impl Rng {
    fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                self.0 ^= self.0 << 13;
                self.0 ^= self.0 >> 7;
                self.0 ^= self.0 << 17;
                scale * ((self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
            })
            .collect()
    }
}

fn axpy(q: &[f64], h: f64, d: &[f64]) -> Vec<f64> {
    q.iter().zip(d).map(|(a, b)| a + h * b).collect()
}

/// `w(q)` from the full Jacobian, without the code under test.
fn manipulability(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    rbd::tip_jacobian(model, data, q);
    let jp = data
        .j
        .fixed_view::<3, 16>(0, 0)
        .columns(0, model.nv())
        .into_owned();
    let a: Matrix3<f64> = &jp * jp.transpose();
    a.determinant().sqrt()
}

/// `(∂w/∂q, d/dt ∂w/∂q)` from the code under test.
fn gradient(
    model: &Model,
    data: &mut Data,
    hs: &mut Hessian,
    q: &[f64],
    qd: &[f64],
) -> (Vec<f64>, Vec<f64>, f64) {
    let n = model.nv();
    rbd::position_hessian(model, data, q, qd, hs);
    assert!(rbd::pseudo_inverse(hs, 1e-14), "singular at {q:?}");
    let (mut g, mut gd) = (vec![0.0; n], vec![0.0; n]);
    let m = rbd::manipulability_gradient(hs, &mut g, &mut gd);
    (g, gd, m.w)
}

fn amax(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn position_jacobian_and_hessian_match_the_full_jacobian_and_its_differences() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for (name, model) in robots() {
        let n = model.nv();
        let (mut data, mut hs) = (Data::new(&model), Hessian::new(&model));
        for _ in 0..10 {
            let (q, qd) = (rng.vec(n, 2.5), rng.vec(n, 1.5));
            rbd::jacobian_time_variation(&model, &mut data, &q, &qd);
            let (j, dj, tip) = (data.j, data.dj, data.o_m_tip.p);
            rbd::position_hessian(&model, &mut data, &q, &qd, &mut hs);
            assert!((hs.p - tip).amax() < 1e-14, "{name}: p");
            for c in 0..n {
                for r in 0..3 {
                    assert!((hs.jp[c][r] - j[(r, c)]).abs() < 1e-13, "{name}: J col {c}");
                    assert!(
                        (hs.jp_dot[c][r] - dj[(r, c)]).abs() < 1e-12,
                        "{name}: J̇ col {c}"
                    );
                }
            }
            let h = 1e-6;
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                rbd::tip_jacobian(&model, &mut data, &axpy(&q, h, &e));
                let jp = data.j;
                rbd::tip_jacobian(&model, &mut data, &axpy(&q, -h, &e));
                let jm = data.j;
                for c in 0..n {
                    for r in 0..3 {
                        let fd = (jp[(r, c)] - jm[(r, c)]) / (2.0 * h);
                        assert!(
                            (fd - hs.h[k][c][r]).abs() < 1e-8,
                            "{name}: H[{k}][{c}][{r}] {fd} vs {}",
                            hs.h[k][c][r]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn manipulability_gradient_matches_finite_differences_of_w() {
    let mut rng = Rng(0x243f6a8885a308d3);
    for (name, model) in robots() {
        let n = model.nv();
        let (mut data, mut hs) = (Data::new(&model), Hessian::new(&model));
        let mut checked = 0;
        for _ in 0..20 {
            let (q, qd) = (rng.vec(n, 2.5), rng.vec(n, 1.5));
            let (g, gd, w) = gradient(&model, &mut data, &mut hs, &q, &qd);
            assert!((w - manipulability(&model, &mut data, &q)).abs() < 1e-12 * w.max(1.0));
            // Near a singularity ∇w varies fast and central differences lose digits.
            if w < 1e-3 {
                continue;
            }
            checked += 1;
            let h = 1e-6;
            let fd: Vec<f64> = (0..n)
                .map(|k| {
                    let mut e = vec![0.0; n];
                    e[k] = h;
                    (manipulability(&model, &mut data, &axpy(&q, 1.0, &e))
                        - manipulability(&model, &mut data, &axpy(&q, -1.0, &e)))
                        / (2.0 * h)
                })
                .collect();
            let scale = amax(fd.iter().copied());
            let err = amax(fd.iter().zip(&g).map(|(a, b)| a - b));
            assert!(
                err <= 1e-6 * scale,
                "{name} q={q:?}: ∇w {g:?} vs fd {fd:?} (rel {})",
                err / scale
            );
            // d/dt ∇w along q(t) = q + t q̇.
            let (gp, _, _) = gradient(&model, &mut data, &mut hs, &axpy(&q, h, &qd), &qd);
            let (gm, _, _) = gradient(&model, &mut data, &mut hs, &axpy(&q, -h, &qd), &qd);
            let fd_dot: Vec<f64> = gp
                .iter()
                .zip(&gm)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            let scale = amax(fd_dot.iter().copied()).max(1e-3);
            let err = amax(fd_dot.iter().zip(&gd).map(|(a, b)| a - b));
            assert!(
                err <= 1e-6 * scale,
                "{name} q={q:?}: d/dt ∇w {gd:?} vs fd {fd_dot:?}"
            );
        }
        assert!(checked >= 10, "{name}: only {checked} non-singular samples");
    }
}

/// The O(n) gradient (no Hessian) equals the one traced from the n² Hessian columns,
/// to rounding, at random non-singular configurations.
#[test]
fn manipulability_gradient_from_jacobian_equals_the_hessian_traces() {
    let mut rng = Rng(0x13198a2e03707344);
    for (name, model) in robots() {
        let n = model.nv();
        let (mut data, mut hs) = (Data::new(&model), Hessian::new(&model));
        let mut checked = 0;
        for _ in 0..200 {
            let (q, qd) = (rng.vec(n, 2.5), rng.vec(n, 1.5));
            let (g, gd, w) = gradient(&model, &mut data, &mut hs, &q, &qd);
            if w < 1e-3 {
                continue;
            }
            checked += 1;
            rbd::position_jacobian(&model, &mut data, &q, &qd, &mut hs);
            assert!(rbd::pseudo_inverse(&mut hs, 1e-14));
            let (mut g2, mut gd2) = (vec![0.0; n], vec![0.0; n]);
            let m = rbd::manipulability_gradient_from_jacobian(&hs, &mut g2, &mut gd2);
            assert!((m.w - w).abs() <= 1e-15 * w, "{name}: w");
            for (what, a, b) in [("∇w", &g2, &g), ("d/dt ∇w", &gd2, &gd)] {
                let scale = amax(b.iter().copied());
                let err = amax(a.iter().zip(b.iter()).map(|(x, y)| x - y));
                assert!(err <= 1e-12 * scale, "{name}: {what} {a:?} vs {b:?}");
            }
        }
        assert!(checked >= 50, "{name}: only {checked} non-singular samples");
    }
}
