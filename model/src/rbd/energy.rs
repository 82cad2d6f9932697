//! Kinetic and potential energy of the chain (potential zero at the root frame's
//! z = 0, gravity −z).

use super::data::Data;
use super::fk::forward_kinematics;
use super::model::Model;
use super::spatial::Motion;

/// `½ Σ Vᵢ · Iᵢ Vᵢ` (= ½ q̇ᵀ M q̇).
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    let mut v_p = Motion::ZERO;
    let mut t = 0.0;
    for (i, joint) in model.joints.iter().enumerate() {
        let x = joint.transform(q[i]);
        data.li_m_i[i] = x;
        let vi = x.act_inv_motion(&v_p).add(&joint.subspace().scale(qd[i]));
        t += 0.5 * vi.dot(&joint.inertia.mul_motion(&vi));
        data.v[i] = vi;
        v_p = vi;
    }
    t
}

/// `−Σ mᵢ g · cᵢ` with `cᵢ` the body's centre of mass in the root frame.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    model
        .joints
        .iter()
        .enumerate()
        .map(|(i, joint)| {
            let o = &data.o_m_i[i];
            // m c in the root frame = R h + m p.
            let mc = o.r * joint.inertia.h + o.p * joint.inertia.m;
            -model.gravity.dot(&mc)
        })
        .sum()
}
