//! Composite rigid-body algorithm: the joint-space inertia matrix `M(q)`.

use super::data::Data;
use super::model::Model;

/// `M(q)` into `data.m` (both triangles filled).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    debug_assert_eq!(q.len(), n);
    for (i, joint) in model.joints.iter().enumerate() {
        data.li_m_i[i] = joint.transform(q[i]);
        data.ic[i] = joint.inertia;
    }
    for i in (0..n).rev() {
        // Ic_i is complete here: every body below i was folded in by an earlier step.
        let s = model.joints[i].subspace();
        let mut f = data.ic[i].mul_motion(&s);
        data.m[(i, i)] = s.dot(&f);
        for j in (0..i).rev() {
            f = data.li_m_i[j + 1].act_force(&f);
            let mji = model.joints[j].subspace().dot(&f);
            data.m[(j, i)] = mji;
            data.m[(i, j)] = mji;
        }
        if i > 0 {
            let folded = data.li_m_i[i].act_inertia(&data.ic[i]);
            data.ic[i - 1] = data.ic[i - 1].add(&folded);
        }
    }
}
