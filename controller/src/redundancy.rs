//! Redundancy resolution for the planar arm (2-D task, 4 joints): the pseudo-inverse
//! `J⁺ = Jᵀ(JJᵀ)⁻¹` and null-space projector `N = I − J⁺J` with their exact time
//! derivatives, the sub-tasks Ψ (seed 001 eqs. 4–6) with Ψ̇, and the joint reference
//! `q̇_r = J⁺u + NΨ`, `q̈_r = J̇⁺u + J⁺u̇ + ṄΨ + NΨ̇` (all analytic, no allocation).

use hilo_model::model::{Mat4, Vec4};
use nalgebra::{Matrix2, SMatrix, Vector2};
use shared::scenario::SubTask;

pub type Jac = SMatrix<f64, 2, 4>;
pub type JacT = SMatrix<f64, 4, 2>;

/// `det(J Jᵀ)` below this: treat J as rank-deficient (w = √det ≈ 3e-6 m²).
const SINGULAR_DET: f64 = 1e-11;

/// `J⁺`, `d/dt J⁺`, `N`, `Ṅ` at one (q, q̇).
#[derive(Clone, Copy, Debug)]
pub struct PseudoInverse {
    pub jp: JacT,
    pub jp_dot: JacT,
    pub n: Mat4,
    pub n_dot: Mat4,
}

/// `None` if `J Jᵀ` is (numerically) singular.
#[inline]
pub fn pseudo_inverse(j: &Jac, jd: &Jac) -> Option<PseudoInverse> {
    let a: Matrix2<f64> = j * j.transpose();
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    if det.is_nan() || det <= SINGULAR_DET {
        return None;
    }
    let ainv = Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]) / det;
    let jp = j.transpose() * ainv;
    // d/dt (JJᵀ)⁻¹ = −A⁻¹ Ȧ A⁻¹, Ȧ = J̇Jᵀ + JJ̇ᵀ.
    let a_dot = jd * j.transpose() + j * jd.transpose();
    let jp_dot = jd.transpose() * ainv - jp * (a_dot * ainv);
    let n = Mat4::identity() - jp * j;
    let n_dot = -(jp_dot * j + jp * jd);
    Some(PseudoInverse {
        jp,
        jp_dot,
        n,
        n_dot,
    })
}

/// `(q̇_r, q̈_r)` for task reference velocity `u` and its derivative `u̇`.
#[inline]
pub fn joint_reference(
    p: &PseudoInverse,
    u: &Vector2<f64>,
    u_dot: &Vector2<f64>,
    psi: &Vec4,
    psi_dot: &Vec4,
) -> (Vec4, Vec4) {
    let qr_d = p.jp * u + p.n * psi;
    let qr_dd = p.jp_dot * u + p.jp * u_dot + p.n_dot * psi + p.n * psi_dot;
    (qr_d, qr_dd)
}

/// Manipulability `w = √det(JJᵀ)`, its gradient `∇_q w` and `d/dt ∇_q w`, analytic.
///
/// For a planar chain of revolute joints about z, column i of J is `ẑ × r_i` with
/// `r_i = p_tip − p_i`, so `r_i = (J₁ᵢ, −J₀ᵢ)` and `ṙ_i = (J̇₁ᵢ, −J̇₀ᵢ)`. By
/// Cauchy–Binet `det(JJᵀ) = Σ_{i<j} m_ij²`, `m_ij = r_i × r_j`, and since
/// `∂r_i/∂q_k = ẑ × r_max(i,k)`, `∂m_ij/∂q_k = r_i·r_b − r_a·r_j` with `a = max(i,k)`,
/// `b = max(j,k)`. Differentiating those along the motion gives `d/dt ∇w`.
/// Returns zeros for the gradient at a singularity (w ≈ 0, where ∇w is undefined).
#[inline]
pub fn manipulability_gradient(j: &Jac, jd: &Jac) -> (f64, Vec4, Vec4) {
    let r = |i: usize| Vector2::new(j[(1, i)], -j[(0, i)]);
    let rd = |i: usize| Vector2::new(jd[(1, i)], -jd[(0, i)]);
    let rs = [r(0), r(1), r(2), r(3)];
    let rds = [rd(0), rd(1), rd(2), rd(3)];
    let cross = |a: &Vector2<f64>, b: &Vector2<f64>| a[0] * b[1] - a[1] * b[0];
    let mut det = 0.0;
    let mut det_dot = 0.0;
    let mut g = [0.0f64; 4]; // ∂D/∂q_k
    let mut g_dot = [0.0f64; 4]; // d/dt ∂D/∂q_k
    for i in 0..4 {
        for jj in (i + 1)..4 {
            let m = cross(&rs[i], &rs[jj]);
            let m_dot = cross(&rds[i], &rs[jj]) + cross(&rs[i], &rds[jj]);
            det += m * m;
            det_dot += 2.0 * m * m_dot;
            for (k, (gk, gdk)) in g.iter_mut().zip(g_dot.iter_mut()).enumerate() {
                let a = i.max(k);
                let b = jj.max(k);
                let dm = rs[i].dot(&rs[b]) - rs[a].dot(&rs[jj]);
                let dm_dot = rds[i].dot(&rs[b]) + rs[i].dot(&rds[b])
                    - rds[a].dot(&rs[jj])
                    - rs[a].dot(&rds[jj]);
                *gk += 2.0 * m * dm;
                *gdk += 2.0 * (m_dot * dm + m * dm_dot);
            }
        }
    }
    let w = det.max(0.0).sqrt();
    if w < 1e-9 {
        return (w, Vec4::zeros(), Vec4::zeros());
    }
    // w = √D: ∇w = ∇D / 2w, d/dt ∇w = (d/dt ∇D)/2w − ∇D ẇ/2w², ẇ = Ḋ/2w.
    let w_dot = det_dot / (2.0 * w);
    let grad = Vec4::from(g) / (2.0 * w);
    let grad_dot = Vec4::from(g_dot) / (2.0 * w) - Vec4::from(g) * (w_dot / (2.0 * w * w));
    (w, grad, grad_dot)
}

/// The sub-task as the loop evaluates it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SubTaskLaw {
    None,
    /// `Ψ = −gain · a aᵀ q` (eq. 4).
    Linear {
        gain: f64,
        a: Vec4,
    },
    /// `Ψ = gain · ∇w` (eqs. 5–6). The seed prints `Ψ = −∂w/∂q`, but Ψ enters
    /// `q̇_r = … + NΨ`, so `ẇ = ∇wᵀ N Ψ ≥ 0` only for `+∇w` (N is a projector).
    Manipulability {
        gain: f64,
    },
}

impl SubTaskLaw {
    pub fn from_config(c: &SubTask) -> Self {
        match c {
            SubTask::None => SubTaskLaw::None,
            SubTask::Linear { gain, a } => SubTaskLaw::Linear {
                gain: *gain,
                a: Vec4::from(*a),
            },
            SubTask::Manipulability { gain } => SubTaskLaw::Manipulability { gain: *gain },
        }
    }

    /// The sub-task gain (None for Ψ = 0, which has none).
    pub fn gain(&self) -> Option<f64> {
        match self {
            SubTaskLaw::None => None,
            SubTaskLaw::Linear { gain, .. } | SubTaskLaw::Manipulability { gain } => Some(*gain),
        }
    }

    /// Change the gain (nothing to change for Ψ = 0).
    pub fn set_gain(&mut self, v: f64) {
        match self {
            SubTaskLaw::None => {}
            SubTaskLaw::Linear { gain, .. } | SubTaskLaw::Manipulability { gain } => *gain = v,
        }
    }

    /// `(Ψ, Ψ̇)` at (q, q̇) with this J, J̇.
    #[inline]
    pub fn eval(&self, q: &Vec4, qd: &Vec4, j: &Jac, jd: &Jac) -> (Vec4, Vec4) {
        match self {
            SubTaskLaw::None => (Vec4::zeros(), Vec4::zeros()),
            SubTaskLaw::Linear { gain, a } => (a * (-gain * a.dot(q)), a * (-gain * a.dot(qd))),
            SubTaskLaw::Manipulability { gain } => {
                let (_, g, gd) = manipulability_gradient(j, jd);
                (g * *gain, gd * *gain)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_model::model::{manipulability, Planar4, RobotModel};
    use hilo_model::params::Planar4Params;

    fn arm() -> Planar4 {
        Planar4::new(Planar4Params::preset("table-2.1").unwrap())
    }

    #[test]
    fn pseudo_inverse_is_a_right_inverse_and_n_projects_onto_the_null_space() {
        let m = arm();
        let q = Vec4::new(0.4, 0.3, 0.3, 0.4);
        let qd = Vec4::new(0.1, -0.2, 0.3, 0.05);
        let p = pseudo_inverse(&m.jacobian(&q), &m.jacobian_dot(&q, &qd)).unwrap();
        let j = m.jacobian(&q);
        assert!((j * p.jp - Matrix2::identity()).amax() < 1e-12);
        assert!((j * p.n).amax() < 1e-12);
        assert!((p.n * p.n - p.n).amax() < 1e-12);
    }

    /// Along a smooth joint path q(t), d/dt J⁺ and Ṅ match central differences.
    #[test]
    fn pseudo_inverse_derivatives_match_finite_differences() {
        let m = arm();
        let path = |t: f64| {
            (
                Vec4::new(
                    0.4 + 0.3 * t.sin(),
                    0.3 + 0.2 * t,
                    0.5 - 0.1 * t * t,
                    0.2 * t.cos(),
                ),
                Vec4::new(0.3 * t.cos(), 0.2, -0.2 * t, -0.2 * t.sin()),
            )
        };
        let at = |t: f64| {
            let (q, qd) = path(t);
            pseudo_inverse(&m.jacobian(&q), &m.jacobian_dot(&q, &qd)).unwrap()
        };
        let h = 1e-6;
        for k in 0..10 {
            let t = 0.3 * k as f64;
            let (a, b, c) = (at(t - h), at(t), at(t + h));
            assert!(
                ((c.jp - a.jp) / (2.0 * h) - b.jp_dot).amax() < 1e-6,
                "t={t}"
            );
            assert!(((c.n - a.n) / (2.0 * h) - b.n_dot).amax() < 1e-6, "t={t}");
        }
    }

    #[test]
    fn manipulability_gradient_matches_finite_differences() {
        let m = arm();
        let h = 1e-6;
        for k in 0..25 {
            let f = k as f64;
            let q = Vec4::new(
                0.3 + 0.21 * f,
                -0.4 + 0.13 * f,
                0.9 - 0.17 * f,
                0.2 * f.sin(),
            );
            let qd = Vec4::new(0.3, -0.5 + 0.05 * f, 0.2, 0.7 * f.cos());
            let j = m.jacobian(&q);
            let (w, g, gd) = manipulability_gradient(&j, &m.jacobian_dot(&q, &qd));
            assert!((w - manipulability(&j)).abs() < 1e-12);
            if w < 1e-3 {
                continue;
            }
            for i in 0..4 {
                let mut e = Vec4::zeros();
                e[i] = h;
                let fd = (manipulability(&m.jacobian(&(q + e)))
                    - manipulability(&m.jacobian(&(q - e))))
                    / (2.0 * h);
                assert!((fd - g[i]).abs() < 1e-7, "q={q:?} i={i}: {fd} vs {}", g[i]);
            }
            // d/dt ∇w along q(t) = q + t q̇.
            let grad_at = |dq: Vec4| {
                let qq = q + dq;
                manipulability_gradient(&m.jacobian(&qq), &m.jacobian_dot(&qq, &qd)).1
            };
            let fd = (grad_at(qd * h) - grad_at(-qd * h)) / (2.0 * h);
            assert!((fd - gd).amax() < 1e-6, "q={q:?}: {fd:?} vs {gd:?}");
        }
    }

    /// With Ψ = k∇w, moving along NΨ increases w (the sign the seed's eq. 6 gets wrong).
    #[test]
    fn manipulability_subtask_increases_w() {
        let m = arm();
        // A folded (zig-zag) configuration: w = 2.05 where ≈ 5 is reachable for this tip.
        let mut q = Vec4::new(1.524, -0.919, 1.003, -0.725);
        let sub = SubTaskLaw::Manipulability { gain: 1.0 };
        let w0 = manipulability(&m.jacobian(&q));
        let mut w_prev = w0;
        for _ in 0..200 {
            let j = m.jacobian(&q);
            let p = pseudo_inverse(&j, &Jac::zeros()).unwrap();
            let (psi, _) = sub.eval(&q, &Vec4::zeros(), &j, &Jac::zeros());
            q += p.n * psi * 0.02;
            let w = manipulability(&m.jacobian(&q));
            assert!(
                w > w_prev - 1e-12,
                "w must not fall along NΨ: {w_prev} -> {w}"
            );
            w_prev = w;
        }
        let w1 = manipulability(&m.jacobian(&q));
        assert!(w1 > 1.5 * w0, "w {w0} -> {w1}");
    }
}
