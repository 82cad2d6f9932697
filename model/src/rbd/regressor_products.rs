//! The two products an adaptive law needs from the Slotine–Li regressor,
//! `Y(q, q̇, v, a) Θ̂` (n) and `Yᵀ(q, q̇, v, a) s` (10n), in O(n) without forming the
//! n × 10n matrix Y of [`super::regressor`].
//!
//! **Y Θ̂.** Y is defined by `Y Θ = M a + C(q, q̇) v + G` for every Θ (the body forces
//! of the reference recursion are linear in the parameters, `fᵢ = Φᵢ θᵢ`), so `Y Θ̂` is
//! the reference recursion of [`super::coriolis`] run with Θ̂'s inertias in place of
//! the model's: per body, `Îᵢ = (m, h, I_o)` read from θ̂ᵢ in the order of
//! [`super::Model::parameters`], in the body frame about its origin — the frame and
//! order [`super::regressor`] uses.
//!
//! **Yᵀ s.** Block (j, i) of Y is `Sⱼᵀ ⱼX*ᵢ Φᵢ` for j ≤ i, zero for j > i. Block i of
//! `Yᵀ s` is therefore
//!
//! ```text
//! Σ_{j ≤ i} sⱼ Φᵢᵀ (ⱼX*ᵢ)ᵀ Sⱼ = Φᵢᵀ Σ_{j ≤ i} sⱼ ᵢXⱼ Sⱼ = Φᵢᵀ ωᵢ,
//! ```
//!
//! because the transpose of a force transform is the inverse motion transform,
//! `(ⱼX*ᵢ)ᵀ = ᵢXⱼ`. `ωᵢ` is the twist body i would have if the joint rates were s,
//! in body i's frame — one more velocity recursion, `ωᵢ = ᵢX₍ᵢ₋₁₎ ωᵢ₋₁ + Sᵢ sᵢ`.
//! With `Φᵢ = A(ᾱᵢ) + ½ (Vᵢ ×* A(Wᵢ) + Wᵢ ×* A(Vᵢ))` (`I x = A(x) θ`) and the duality
//! `y · (m ×* f) = −(m × y) · f` of the two cross products,
//!
//! ```text
//! Φᵢᵀ ωᵢ = A(ᾱᵢ)ᵀ ωᵢ − ½ (A(Wᵢ)ᵀ (Vᵢ × ωᵢ) + A(Vᵢ)ᵀ (Wᵢ × ωᵢ)),
//! ```
//!
//! and `A(x)ᵀ y` (x, y motions) is ten scalar products written out in [`a_transpose`].
//! Both products cost one forward pass (shared by [`regressor_products`]) and one
//! backward pass each: no Φ, no Y, nothing allocated.

use super::coriolis::{reference_backward_with, reference_forward};
use super::data::Data;
use super::model::Model;
use super::spatial::{Motion, SymInertia, Vec3};

/// Body i's inertia from its ten parameters `[m, hx, hy, hz, xx, xy, yy, xz, yz, zz]`.
#[inline(always)]
fn inertia_of(theta: &[f64], i: usize) -> SymInertia {
    let p = &theta[10 * i..10 * i + 10];
    SymInertia {
        m: p[0],
        h: Vec3::new(p[1], p[2], p[3]),
        i: [p[4], p[5], p[6], p[7], p[8], p[9]],
    }
}

/// `A(x)ᵀ y`: the power of each of the ten force columns of `A(x)` (see
/// [`super::regressor`]: `f = m v + ω × h`, `n = I_o ω + h × v`) against the motion y.
#[inline(always)]
fn a_transpose(x: &Motion, y: &Motion) -> [f64; 10] {
    let (v, w) = (&x.lin, &x.ang);
    let (yl, ya) = (&y.lin, &y.ang);
    // Column h_k: (ω × e_k) · y_l + (e_k × v) · y_a = e_k · (y_l × ω + v × y_a).
    let h = yl.cross(w) + v.cross(ya);
    [
        v.dot(yl),
        h.x,
        h.y,
        h.z,
        w.x * ya.x,
        w.y * ya.x + w.x * ya.y,
        w.y * ya.y,
        w.z * ya.x + w.x * ya.z,
        w.z * ya.y + w.y * ya.z,
        w.z * ya.z,
    ]
}

/// Backward pass of `Y Θ̂` on the forward pass in `data`: body forces with Θ̂'s
/// inertias, accumulated to the root, projected on the joints.
fn times_backward(model: &Model, data: &mut Data, theta: &[f64], out: &mut [f64]) {
    reference_backward_with(model, data, |i| inertia_of(theta, i), |i, t| out[i] = t);
}

/// `Yᵀ s` on the forward pass in `data`: the s-twist recursion and `Φᵢᵀ ωᵢ` per body.
fn transpose_pass(model: &Model, data: &Data, s: &[f64], out: &mut [f64]) {
    let mut om = Motion::ZERO;
    for (i, joint) in model.joints.iter().enumerate() {
        om = joint.add_s(&data.li_m_i[i].act_inv_motion(&om), s[i]);
        let (vi, wi) = (&data.v[i], &data.w[i]);
        let base = a_transpose(&data.a[i], &om);
        let gw = a_transpose(wi, &vi.cross(&om));
        let gv = a_transpose(vi, &wi.cross(&om));
        for (k, o) in out[10 * i..10 * i + 10].iter_mut().enumerate() {
            *o = base[k] - 0.5 * (gw[k] + gv[k]);
        }
    }
}

/// `Y(q, q̇, v, a) Θ̂` into `out` (n entries; `theta` has 10n). Uses `data`'s scratch.
// The regressor's four joint vectors, the parameters and the result.
#[allow(clippy::too_many_arguments)]
pub fn regressor_times(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    a: &[f64],
    theta: &[f64],
    out: &mut [f64],
) {
    let n = model.nv();
    debug_assert!(theta.len() >= 10 * n && out.len() >= n);
    reference_forward(model, data, q, qd, v, a, model.gravity, false);
    times_backward(model, data, theta, out);
}

/// `Yᵀ(q, q̇, v, a) s` into `out` (10n entries; `s` has n). Uses `data`'s scratch.
#[allow(clippy::too_many_arguments)]
pub fn regressor_transpose_times(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    a: &[f64],
    s: &[f64],
    out: &mut [f64],
) {
    let n = model.nv();
    debug_assert!(s.len() >= n && out.len() >= 10 * n);
    reference_forward(model, data, q, qd, v, a, model.gravity, false);
    transpose_pass(model, data, s, out);
}

/// Both products from one forward pass: `Y Θ̂` into `y_theta` (n), `Yᵀ s` into
/// `yt_s` (10n).
#[allow(clippy::too_many_arguments)]
pub fn regressor_products(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    a: &[f64],
    theta: &[f64],
    s: &[f64],
    y_theta: &mut [f64],
    yt_s: &mut [f64],
) {
    let n = model.nv();
    debug_assert!(theta.len() >= 10 * n && s.len() >= n);
    debug_assert!(y_theta.len() >= n && yt_s.len() >= 10 * n);
    reference_forward(model, data, q, qd, v, a, model.gravity, false);
    transpose_pass(model, data, s, yt_s);
    times_backward(model, data, theta, y_theta);
}
