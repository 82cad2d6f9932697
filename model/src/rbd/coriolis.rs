//! The Coriolis matrix `C(q, q̇)` of the Christoffel symbols (so `Ṁ − 2C` is skew and
//! `C(q, x) y = C(q, y) x`), and `M a + C(q, q̇) v + G` for independent `v`, `a`.
//!
//! Why this works: the velocity terms of RNEA are a quadratic form `c(q̇) = Γ(q̇, q̇)`,
//! and the Christoffel `C(q, q̇) v` is the unique symmetric bilinear form `Γ(q̇, v)` with
//! that diagonal. Polarising each body's quadratic terms gives a one-pass recursion
//! (Slotine–Li's reference-velocity Newton–Euler): with body twists `V = J q̇`,
//! `W = J v`,
//!
//! ```text
//! ᾱᵢ = ᵢX₍ᵢ₋₁₎ ᾱᵢ₋₁ + Sᵢ aᵢ + ½ (Vᵢ × Sᵢ vᵢ + Wᵢ × Sᵢ q̇ᵢ)      (ᾱ₋₁ = −g)
//! fᵢ = Iᵢ ᾱᵢ + ½ (Vᵢ ×* Iᵢ Wᵢ + Wᵢ ×* Iᵢ Vᵢ)
//! τᵢ = Sᵢᵀ Σ_{k ≥ i} ᵢX*ₖ fₖ
//! ```
//!
//! which is RNEA exactly when `v = q̇`. The same per-body forces, linear in the
//! inertial parameters, give the regressor ([`super::regressor`]).

use super::data::Data;
use super::model::{Model, MAX_DOF};
use super::spatial::{Force, Inertia, Motion, SymInertia, Vec3};

/// Forward pass of the reference-velocity recursion: `data.li_m_i`, `data.v` (= J q̇),
/// `data.w` (= J v) and `data.a` (= ᾱ), for placements already in `data.li_m_i` when
/// `transforms_ready`.
// The algorithm's signature: model, data, the four joint vectors, gravity, and whether
// the placements are already computed (the Coriolis matrix reuses them per column).
#[allow(clippy::too_many_arguments)]
pub(crate) fn reference_forward(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    a: &[f64],
    gravity: Vec3,
    transforms_ready: bool,
) {
    let (mut v_p, mut w_p) = (Motion::ZERO, Motion::ZERO);
    let mut a_p = Motion::new(-gravity, Vec3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        if !transforms_ready {
            data.li_m_i[i] = joint.transform(q[i]);
        }
        let x = &data.li_m_i[i];
        let vi = joint.add_s(&x.act_inv_motion(&v_p), qd[i]);
        let wi = joint.add_s(&x.act_inv_motion(&w_p), v[i]);
        let ai = joint.add_s(&x.act_inv_motion(&a_p), a[i]).add(
            &joint
                .cross_s(&vi, v[i])
                .add(&joint.cross_s(&wi, qd[i]))
                .scale(0.5),
        );
        data.v[i] = vi;
        data.w[i] = wi;
        data.a[i] = ai;
        (v_p, w_p, a_p) = (vi, wi, ai);
    }
}

/// A body inertia's momentum map `I · v`, so the backward pass runs on the model's
/// inertias ([`Inertia`]) or on an estimate's ([`SymInertia`], `Y Θ̂`) alike.
pub(crate) trait Momentum {
    fn momentum(&self, v: &Motion) -> Force;
}

impl Momentum for Inertia {
    #[inline(always)]
    fn momentum(&self, v: &Motion) -> Force {
        self.mul_motion(v)
    }
}

impl<T: Momentum> Momentum for &T {
    #[inline(always)]
    fn momentum(&self, v: &Motion) -> Force {
        (**self).momentum(v)
    }
}

impl Momentum for SymInertia {
    #[inline(always)]
    fn momentum(&self, v: &Motion) -> Force {
        self.mul_motion(v)
    }
}

/// Backward pass on the forward pass in `data`, with body i's inertia
/// `inertia(i)`: body forces accumulated to the root, joint i's torque to `put(i, τᵢ)`.
#[inline(always)]
pub(crate) fn reference_backward_with<I: Momentum>(
    model: &Model,
    data: &mut Data,
    inertia: impl Fn(usize) -> I,
    mut put: impl FnMut(usize, f64),
) {
    let n = model.nv();
    for i in 0..n {
        let inertia = inertia(i);
        let (vi, wi) = (&data.v[i], &data.w[i]);
        let gyro = vi
            .cross_force(&inertia.momentum(wi))
            .add(&wi.cross_force(&inertia.momentum(vi)))
            .scale(0.5);
        data.f[i] = inertia.momentum(&data.a[i]).add(&gyro);
    }
    for i in (0..n).rev() {
        put(i, model.joints[i].s_dot(&data.f[i]));
        if i > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[i - 1] = data.f[i - 1].add(&fp);
        }
    }
}

/// Backward pass with the model's inertias: joint torques into `data.tau`.
fn reference_backward(model: &Model, data: &mut Data) {
    let mut tau = data.tau;
    reference_backward_with(model, data, |i| &model.joints[i].inertia, |i, t| tau[i] = t);
    data.tau = tau;
}

/// `M(q) a + C(q, q̇) v + G(q)` into `data.tau` (= `Y(q, q̇, v, a) Θ`); returns its first
/// n entries.
pub fn reference_torque<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    a: &[f64],
) -> &'d [f64] {
    reference_forward(model, data, q, qd, v, a, model.gravity, false);
    reference_backward(model, data);
    &data.tau.as_slice()[..model.nv()]
}

/// `C(q, q̇) v` into `data.tau`; returns its first n entries.
pub fn coriolis_times<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
) -> &'d [f64] {
    let zero = [0.0; MAX_DOF];
    reference_forward(
        model,
        data,
        q,
        qd,
        v,
        &zero[..model.nv()],
        Vec3::zeros(),
        false,
    );
    reference_backward(model, data);
    &data.tau.as_slice()[..model.nv()]
}

/// The full `C(q, q̇)` into `data.c`, one column `C eⱼ` per reference pass.
pub fn coriolis_matrix(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.nv();
    let zero = [0.0; MAX_DOF];
    let mut e = [0.0; MAX_DOF];
    for j in 0..n {
        e[j] = 1.0;
        reference_forward(
            model,
            data,
            q,
            qd,
            &e[..n],
            &zero[..n],
            Vec3::zeros(),
            j > 0,
        );
        reference_backward(model, data);
        for i in 0..n {
            data.c[(i, j)] = data.tau[i];
        }
        e[j] = 0.0;
    }
}
