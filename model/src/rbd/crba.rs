//! Composite rigid-body algorithm: the joint-space inertia matrix `M(q)`.
//!
//! In body frames (Pinocchio's LOCAL convention). Backwards from the tip, the composite
//! inertia of the subtree at i, in frame i, is `Ĩᵢ = Iᵢ + ⁱXᵢ₊₁* Ĩᵢ₊₁`; column i of M
//! starts as the force `Fᵢ = Ĩᵢ Sᵢ` and is carried one frame down per level, where
//! `M_ji = Sⱼᵀ F` is one entry of F for a revolute joint about a unit axis
//! ([`super::subspace`]). Per level: the joint's own placement (no composition to the
//! root), one inertia transform and one force transform per open column — where the
//! root-frame form needs a root placement, an inertia rotated to root axes and a
//! six-term dot per entry.
//!
//! Row 0 is the exception: instead of carrying every open column (and Ĩ₁) into frame 0
//! for one entry each, S₀ is carried up into frame 1 once (`Sᵀ X* F = (X⁻¹ S) · F`), so
//! joint 0's placement — and its `sin_cos` — is never needed: M does not depend on q₀.

use super::data::{Data, MatN};
use super::model::{Joint, Model};
use super::spatial::{Force, Se3, SymInertia};

/// `M(q)` into `data.m` (both triangles filled).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    debug_assert_eq!(q.len(), n);
    if n == 0 {
        return;
    }
    let joints = &model.joints[..n];
    // The placements first, in a pass of their own: `sin_cos` is a call, and every
    // vector register is caller-saved — inside the backward pass each call would spill
    // the composite and the open columns.
    for ((x, joint), &qi) in data.li_m_i[1..n].iter_mut().zip(&joints[1..]).zip(&q[1..]) {
        *x = joint.transform(qi);
    }
    let mut composite = SymInertia::ZERO;
    for i in (1..n).rev() {
        let joint = &joints[i];
        composite = composite.add(&SymInertia::from_inertia(&joint.inertia));
        data.fcrb[i] = joint.sym_inertia_s(&composite);
        row(joint, &data.fcrb[i..n], &mut data.m, i);
        if i > 1 {
            let x = &data.li_m_i[i];
            carry_down(x, &mut data.fcrb[i..n]);
            composite = composite.act(x);
        }
    }
    row_zero(model, data, &composite);
}

/// Row i of M (and, by symmetry, column i) from the open columns' forces in frame i.
#[inline(always)]
fn row(joint: &Joint, forces: &[Force], m: &mut MatN, i: usize) {
    let mut put = |j: usize, mij: f64| {
        m[(i, j)] = mij;
        m[(j, i)] = mij;
    };
    // The joint's kind matched once per row, not per entry ([`Joint::s_dot`]).
    match joint.revolute_unit() {
        Some(k) => (i..).zip(forces).for_each(|(j, f)| put(j, f.ang[k])),
        None => {
            let s = joint.subspace();
            (i..).zip(forces).for_each(|(j, f)| put(j, s.dot(f)));
        }
    }
}

/// The open columns' forces from frame i into its parent's frame.
#[inline(always)]
fn carry_down(x: &Se3, forces: &mut [Force]) {
    for f in forces {
        *f = x.act_force(f);
    }
}

/// Row 0 from frame 1: `composite` is Ĩ₁ in frame 1 (zero for a one-joint chain),
/// `data.fcrb[1..n]` the open columns there and `data.li_m_i[1]` frame 1 in frame 0.
#[inline(always)]
fn row_zero(model: &Model, data: &mut Data, composite: &SymInertia) {
    let n = model.nv();
    let j0 = &model.joints[0];
    let own = j0.s_dot(&j0.sym_inertia_s(&SymInertia::from_inertia(&j0.inertia)));
    if n == 1 {
        data.m[(0, 0)] = own;
        return;
    }
    let s0 = data.li_m_i[1].act_inv_motion(&j0.subspace());
    data.m[(0, 0)] = own + s0.dot(&composite.mul_motion(&s0));
    for (j, f) in (1..n).zip(&data.fcrb[1..n]) {
        let m0j = s0.dot(f);
        data.m[(0, j)] = m0j;
        data.m[(j, 0)] = m0j;
    }
}
