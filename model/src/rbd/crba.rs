//! Composite rigid-body algorithm: the joint-space inertia matrix `M(q)`.
//!
//! In the root frame (Pinocchio's WORLD convention): with every body's inertia and
//! motion subspace expressed in root axes, the composite inertia of the subtree at i is
//! a plain sum `Ĩᵢ = Σ_{k≥i} ⁰Iₖ`, and `M_ji = ⁰Sⱼ · (Ĩᵢ ⁰Sᵢ)` for j ≤ i needs no
//! transform up the chain — one 6-term dot product per entry.

use super::data::Data;
use super::model::{Model, MAX_DOF};
use super::spatial::{Motion, Se3, SymInertia};

/// `M(q)` into `data.m` (both triangles filled).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    debug_assert_eq!(q.len(), n);
    let mut s_world = [Motion::ZERO; MAX_DOF];
    let mut o = Se3::IDENTITY;
    for (i, joint) in model.joints.iter().enumerate() {
        // The placements are not stored (CRBA's only result is M): 24 stores per body
        // saved.
        o = o.compose(&joint.transform(q[i]));
        s_world[i] = joint.subspace_in(&o);
        data.ic[i] = SymInertia::from_inertia(&joint.inertia).act(&o);
    }
    let mut composite = SymInertia::ZERO;
    for i in (0..n).rev() {
        composite = composite.add(&data.ic[i]);
        let f = composite.mul_motion(&s_world[i]);
        for (j, s_j) in s_world[..=i].iter().enumerate() {
            let mji = s_j.dot(&f);
            data.m[(j, i)] = mji;
            data.m[(i, j)] = mji;
        }
    }
}
