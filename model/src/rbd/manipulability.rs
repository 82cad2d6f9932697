//! The manipulability gradient `∂w/∂q` and its rate `d/dt ∂w/∂q` in O(n), from the
//! Jacobian and pseudo-inverse alone: the same numbers as
//! [`super::manipulability_gradient`] on the kinematic Hessian, without forming the
//! n² columns of `H_k` and `Ḣ_k`.
//!
//! With the notation of [`super::hessian`] (world unit twists `Sⱼ` at the root
//! origin, `J⁺ⱼ` row j of `J⁺`), `∂w/∂q_k = w t_k`, `t_k = tr(J⁺H_k) = Σⱼ J⁺ⱼ · H_k[:, j]`
//! and `H_k[:, j] = Sⱼ.ω × J_p_k + [k < j] ((S_k × Sⱼ).v + (S_k × Sⱼ).ω × p)`. Two
//! rewritings make every sum over j independent of k:
//!
//! * `J⁺ⱼ · (Sⱼ.ω × J_p_k) = J_p_k · (J⁺ⱼ × Sⱼ.ω)`, so the first term is `J_p_k · c`,
//!   `c = Σⱼ J⁺ⱼ × Sⱼ.ω`;
//! * `J⁺ⱼ · (d.v + d.ω × p) = d · Fⱼ` for the force `Fⱼ = (J⁺ⱼ, p × J⁺ⱼ)`, and
//!   `(S_k × Sⱼ) · F = S_k · (Sⱼ ×* F)` (the duality `y · (m ×* f) = −(m × y) · f`),
//!   so the second is `S_k · G_k` with the suffix sum `G_k = Σ_{j > k} Sⱼ ×* Fⱼ`.
//!
//! Hence `t_k = J_p_k · c + S_k · G_k`. `tr(J̇⁺H_k)` is the same with `J̇⁺`, and
//! differentiating `H_k` term by term (`Ṡ`, `J̇_p`, `ṗ` as in [`super::hessian`]) gives
//!
//! ```text
//! tr(J⁺Ḣ_k) = J_p_k · c̃ + J̇_p_k · c + Ṡ_k · G_k + S_k · K_k,
//! c̃ = Σⱼ J⁺ⱼ × Ṡⱼ.ω,   K_k = Σ_{j > k} (Ṡⱼ ×* Fⱼ + Sⱼ ×* Eⱼ),   Eⱼ = (0, ṗ × J⁺ⱼ),
//! ```
//!
//! the last from `J⁺ⱼ · (d.ω × ṗ) = d · Eⱼ`. Then, as before,
//! `d/dt ∂w/∂q_k = ẇ t_k + w (tr(J̇⁺H_k) + tr(J⁺Ḣ_k))`, `ẇ = w tr(J⁺J̇_p)`.

use super::hessian::{Hessian, Manipulability};
use super::spatial::{Force, Vec3};

/// `w`, `ẇ`, and `∂w/∂q`, `d/dt ∂w/∂q` into `grad`, `grad_dot` (first n entries), from
/// a [`super::position_jacobian`] (no Hessian needed) and a successful
/// [`super::pseudo_inverse`] on the same `hs`.
pub fn manipulability_gradient_from_jacobian(
    hs: &Hessian,
    grad: &mut [f64],
    grad_dot: &mut [f64],
) -> Manipulability {
    let n = hs.n;
    let w = hs.det.max(0.0).sqrt();
    let (p, p_dot) = (&hs.p, &hs.p_dot);
    let (mut c, mut c_dot_s, mut c_pinv_dot, mut tr_jd) =
        (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0.0);
    for j in 0..n {
        let (pinv, pinv_dot) = (&hs.jpinv[j], &hs.jpinv_dot[j]);
        c += pinv.cross(&hs.s[j].ang);
        c_dot_s += pinv.cross(&hs.s_dot[j].ang);
        c_pinv_dot += pinv_dot.cross(&hs.s[j].ang);
        tr_jd += pinv.dot(&hs.jp_dot[j]);
    }
    let w_dot = w * tr_jd;
    // Suffix sums over j > k: G (with J⁺), G' (with J̇⁺), K.
    let (mut g, mut g_pd, mut kk) = (Force::ZERO, Force::ZERO, Force::ZERO);
    for k in (0..n).rev() {
        let (sk, skd) = (&hs.s[k], &hs.s_dot[k]);
        let (jk, jkd) = (&hs.jp[k], &hs.jp_dot[k]);
        let t = jk.dot(&c) + sk.dot(&g);
        let t_pd = jk.dot(&c_pinv_dot) + sk.dot(&g_pd);
        let u = jk.dot(&c_dot_s) + jkd.dot(&c) + skd.dot(&g) + sk.dot(&kk);
        grad[k] = w * t;
        grad_dot[k] = w_dot * t + w * (t_pd + u);
        let (pinv, pinv_dot) = (&hs.jpinv[k], &hs.jpinv_dot[k]);
        let f = Force {
            lin: *pinv,
            ang: p.cross(pinv),
        };
        let f_pd = Force {
            lin: *pinv_dot,
            ang: p.cross(pinv_dot),
        };
        let e = Force {
            lin: Vec3::zeros(),
            ang: p_dot.cross(pinv),
        };
        g = g.add(&sk.cross_force(&f));
        g_pd = g_pd.add(&sk.cross_force(&f_pd));
        kk = kk.add(&skd.cross_force(&f)).add(&sk.cross_force(&e));
    }
    Manipulability { w, w_dot }
}
