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
//!
//! Stores: the pass writes M's lower triangle only — column i, rows i..n, contiguous in
//! the column-major matrix — and mirrors it once at the end. The joint's unit axis is
//! matched once per level to a constant, so that `Fᵢ` and the entries are read from
//! registers, not through a run-time index: on the Panda 5051 → 4499 instructions per
//! call from these two, 3943 with the copies for n = 6, 7 below (docs/performance.md
//! has the timings).

use super::data::Data;
use super::model::{Joint, Model, MAX_DOF};
use super::spatial::{Force, Se3, SymInertia};
use super::subspace::sym_inertia_unit;

/// `M(q)` into `data.m` (both triangles filled).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    // The seed arms' joint counts (Panda 7, UR5 6) get a copy of the pass with n a
    // constant (loop bounds and slice lengths known: fewer checks and loop tests),
    // measured 6 % faster on the Panda than the same code with n a variable.
    match model.nv() {
        7 => crba_n(model, data, q, 7),
        6 => crba_n(model, data, q, 6),
        n => crba_n(model, data, q, n),
    }
}

/// The pass, for `n = model.nv()`.
#[inline(always)]
fn crba_n(model: &Model, data: &mut Data, q: &[f64], n: usize) {
    debug_assert_eq!(q.len(), n);
    if n == 0 {
        return;
    }
    assert!(n <= MAX_DOF && n == model.nv());
    let joints = &model.joints[..n];
    // The placements first, in a pass of their own: `sin_cos` is a call, and every
    // vector register is caller-saved — inside the backward pass each call would spill
    // the composite and the open columns.
    for ((x, joint), &qi) in data.li_m_i[1..n].iter_mut().zip(&joints[1..]).zip(&q[1..]) {
        *x = joint.transform(qi);
    }
    // M column-major: the pass writes the lower triangle only, column i (rows i..n)
    // being contiguous, and the upper one is mirrored once at the end — one store per
    // entry in the pass instead of two, one of them strided and index-checked.
    let m = data.m.as_mut_slice();
    let mut composite = SymInertia::ZERO;
    for i in (1..n).rev() {
        let joint = &joints[i];
        composite = composite.add(&SymInertia::from_inertia(&joint.inertia));
        let forces = &mut data.fcrb[i..n];
        let col = &mut m[MAX_DOF * i + i..MAX_DOF * i + n];
        // The joint's kind matched once per level, the unit axis as a constant.
        match joint.revolute_unit() {
            Some(0) => open_unit::<0>(&composite, forces, col),
            Some(1) => open_unit::<1>(&composite, forces, col),
            Some(_) => open_unit::<2>(&composite, forces, col),
            None => open_general(joint, &composite, forces, col),
        }
        if i > 1 {
            let x = &data.li_m_i[i];
            // The composite (the level-to-level dependency chain) first, then the
            // columns, whose carries are independent of each other: 3 % faster than
            // the other order.
            composite = composite.act(x);
            carry_down(x, forces);
        }
    }
    row_zero(model, data, &composite, n);
    let m = data.m.as_mut_slice();
    for j in 1..n {
        for i in 0..j {
            m[MAX_DOF * j + i] = m[MAX_DOF * i + j];
        }
    }
}

/// Column i opens (`forces[0] = Ĩᵢ Sᵢ`) and its entries `M_ji = Sᵢᵀ Fⱼ` (j ≥ i, the
/// open columns' forces in frame i) go to `col`, for a revolute joint about e_K.
#[inline(always)]
fn open_unit<const K: usize>(composite: &SymInertia, forces: &mut [Force], col: &mut [f64]) {
    forces[0] = sym_inertia_unit::<K>(composite);
    for (mji, f) in col.iter_mut().zip(forces.iter()) {
        *mji = f.ang[K];
    }
}

/// [`open_unit`] for any other joint.
#[inline(always)]
fn open_general(joint: &Joint, composite: &SymInertia, forces: &mut [Force], col: &mut [f64]) {
    forces[0] = joint.sym_inertia_s(composite);
    let s = joint.subspace();
    for (mji, f) in col.iter_mut().zip(forces.iter()) {
        *mji = s.dot(f);
    }
}

/// The open columns' forces from frame i into its parent's frame.
#[inline(always)]
fn carry_down(x: &Se3, forces: &mut [Force]) {
    for f in forces {
        *f = x.act_force(f);
    }
}

/// Row 0 from frame 1 (stored as column 0): `composite` is Ĩ₁ in frame 1 (zero for a
/// one-joint chain), `data.fcrb[1..n]` the open columns there and `data.li_m_i[1]`
/// frame 1 in frame 0.
#[inline(always)]
fn row_zero(model: &Model, data: &mut Data, composite: &SymInertia, n: usize) {
    let j0 = &model.joints[0];
    let own = j0.s_dot(&j0.sym_inertia_s(&SymInertia::from_inertia(&j0.inertia)));
    let col = &mut data.m.as_mut_slice()[..n];
    if n == 1 {
        col[0] = own;
        return;
    }
    let s0 = data.li_m_i[1].act_inv_motion(&j0.subspace());
    col[0] = own + s0.dot(&composite.mul_motion(&s0));
    for (mj0, f) in col[1..].iter_mut().zip(&data.fcrb[1..n]) {
        *mj0 = s0.dot(f);
    }
}
