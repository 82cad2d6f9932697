//! Recursive Newton–Euler inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)`, in body
//! frames (Featherstone's form, as Pinocchio): gravity enters as a base acceleration
//! of −g, so one pass gives the full torque.

use super::data::Data;
use super::model::{Model, MAX_DOF};
use super::spatial::{Motion, Vec3};

/// `τ = RNEA(q, q̇, q̈)` into `data.tau`; returns its first n entries.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'d [f64] {
    rnea_with_gravity(model, data, q, v, a, model.gravity);
    &data.tau.as_slice()[..model.nv()]
}

/// `C(q, q̇) q̇ + G(q)` (RNEA with q̈ = 0) into `data.tau`.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> &'d [f64] {
    let zero = [0.0; MAX_DOF];
    rnea_with_gravity(model, data, q, v, &zero[..model.nv()], model.gravity);
    &data.tau.as_slice()[..model.nv()]
}

/// `G(q)` into `data.g` (RNEA with q̇ = q̈ = 0); returns its first n entries.
pub fn generalized_gravity<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d [f64] {
    let n = model.nv();
    let zero = [0.0; MAX_DOF];
    rnea_with_gravity(model, data, q, &zero[..n], &zero[..n], model.gravity);
    data.g = data.tau;
    &data.g.as_slice()[..n]
}

/// The RNEA passes with an explicit gravity vector (zero gravity gives `M q̈ + C q̇`).
pub(crate) fn rnea_with_gravity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    gravity: Vec3,
) {
    let n = model.nv();
    debug_assert!(q.len() == n && v.len() == n && a.len() == n);
    let mut v_p = Motion::ZERO;
    let mut a_p = Motion::new(-gravity, Vec3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        let x = joint.transform(q[i]);
        data.li_m_i[i] = x;
        let vi = joint.add_s(&x.act_inv_motion(&v_p), v[i]);
        let ai = joint
            .add_s(&x.act_inv_motion(&a_p), a[i])
            .add(&joint.cross_s(&vi, v[i]));
        let inertia = &joint.inertia;
        data.f[i] = inertia
            .mul_motion(&ai)
            .add(&vi.cross_force(&inertia.mul_motion(&vi)));
        data.v[i] = vi;
        data.a[i] = ai;
        (v_p, a_p) = (vi, ai);
    }
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        data.tau[i] = joint.s_dot(&data.f[i]);
        if i > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[i - 1] = data.f[i - 1].add(&fp);
        }
    }
}
