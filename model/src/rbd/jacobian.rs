//! The tip Jacobian `J` (6×n: rows vx vy vz ωx ωy ωz of the tip frame's origin, in root
//! frame axes — Pinocchio's LOCAL_WORLD_ALIGNED) and its time derivative.
//!
//! Written in the world frame column by column (revolute `[zᵢ × (p − pᵢ); zᵢ]`,
//! prismatic `[zᵢ; 0]`) because that is both the cheapest form for a chain and the one
//! whose derivative is a one-liner: `ż = ω × z`.

use super::data::Data;
use super::fk::forward_kinematics;
use super::model::{JointKind, Model};
use super::spatial::Vec3;

/// Forward kinematics, then `data.j`. Returns nothing: read `data.j` (first n columns)
/// and `data.o_m_tip`.
pub fn tip_jacobian(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    let pt = data.o_m_tip.p;
    for (i, joint) in model.joints.iter().enumerate() {
        let o = &data.o_m_i[i];
        let z = o.r * joint.axis;
        let (lin, ang) = match joint.kind {
            JointKind::Revolute => (z.cross(&(pt - o.p)), z),
            JointKind::Prismatic => (z, Vec3::zeros()),
        };
        data.j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        data.j.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
    }
}

/// `tip_jacobian`, then `J̇(q, q̇)` into `data.dj` and `J̇ q̇` (the classical acceleration of
/// the tip origin at q̈ = 0, `[a; ω̇]`) into `data.dj_dq`.
pub fn jacobian_time_variation(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    tip_jacobian(model, data, q);
    let n = model.nv();
    debug_assert_eq!(qd.len(), n);
    // World angular velocity ω and origin velocity ṗ of every body.
    let mut om = [Vec3::zeros(); super::model::MAX_DOF];
    let mut pd = [Vec3::zeros(); super::model::MAX_DOF];
    let (mut om_p, mut pd_p, mut p_p) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        let o = &data.o_m_i[i];
        let z = o.r * joint.axis;
        let mut pdi = pd_p + om_p.cross(&(o.p - p_p));
        let mut omi = om_p;
        match joint.kind {
            JointKind::Revolute => omi += z * qd[i],
            JointKind::Prismatic => pdi += z * qd[i],
        }
        om[i] = omi;
        pd[i] = pdi;
        (om_p, pd_p, p_p) = (omi, pdi, o.p);
    }
    let pt = data.o_m_tip.p;
    let pdt = pd_p + om_p.cross(&(pt - p_p));
    data.dj_dq.fill(0.0);
    for (i, joint) in model.joints.iter().enumerate() {
        let o = &data.o_m_i[i];
        let z = o.r * joint.axis;
        let zd = om[i].cross(&z);
        let (lin, ang) = match joint.kind {
            JointKind::Revolute => (zd.cross(&(pt - o.p)) + z.cross(&(pdt - pd[i])), zd),
            JointKind::Prismatic => (zd, Vec3::zeros()),
        };
        data.dj.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        data.dj.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        for r in 0..3 {
            data.dj_dq[r] += lin[r] * qd[i];
            data.dj_dq[r + 3] += ang[r] * qd[i];
        }
    }
}
