//! Articulated-body algorithm: forward dynamics `q̈ = M⁻¹ (τ − C q̇ − G)` in O(n), no
//! matrix factorisation.

use super::data::Data;
use super::model::Model;
use super::spatial::{Motion, Vec3};

/// `q̈ = ABA(q, q̇, τ)` into `data.ddq`; returns its first n entries. A body whose
/// articulated inertia about its joint axis is zero gives non-finite q̈ (models loaded
/// from URDF are checked for that at load time).
pub fn aba<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> &'d [f64] {
    let n = model.nv();
    debug_assert!(q.len() == n && v.len() == n && tau.len() == n);
    // Pass 1: velocities, velocity-product accelerations c_i (kept in data.a), bias
    // forces pA_i (data.f), and the rigid inertias as starting articulated inertias.
    let mut v_p = Motion::ZERO;
    for (i, joint) in model.joints.iter().enumerate() {
        let x = joint.transform(q[i]);
        data.li_m_i[i] = x;
        let vi = joint.add_s(&x.act_inv_motion(&v_p), v[i]);
        data.a[i] = joint.cross_s(&vi, v[i]);
        let inertia = &joint.inertia;
        data.f[i] = vi.cross_force(&inertia.mul_motion(&vi));
        data.ia[i] = inertia.matrix();
        data.v[i] = vi;
        v_p = vi;
    }
    // Pass 2: articulated inertias and bias forces, tip to root.
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        let u_vec = joint.mat6_s(&data.ia[i]);
        let d_inv = 1.0 / joint.s_dot(&u_vec);
        let u = tau[i] - joint.s_dot(&data.f[i]);
        data.u_vec[i] = u_vec;
        data.d_inv[i] = d_inv;
        data.u[i] = u;
        if i > 0 {
            let ia = data.ia[i].sub_rank1(&u_vec, d_inv);
            let pa = data.f[i]
                .add(&ia.mul_motion(&data.a[i]))
                .add(&u_vec.scale(u * d_inv));
            let x = &data.li_m_i[i];
            data.ia[i - 1] = data.ia[i - 1].add(&ia.act(x));
            data.f[i - 1] = data.f[i - 1].add(&x.act_force(&pa));
        }
    }
    // Pass 3: accelerations, root to tip (gravity as a base acceleration of −g).
    let mut a_p = Motion::new(-model.gravity, Vec3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        let a_i = data.li_m_i[i].act_inv_motion(&a_p).add(&data.a[i]);
        let ddq = (data.u[i] - a_i.dot(&data.u_vec[i])) * data.d_inv[i];
        data.ddq[i] = ddq;
        let a_i = joint.add_s(&a_i, ddq);
        data.a[i] = a_i;
        a_p = a_i;
    }
    &data.ddq.as_slice()[..n]
}
