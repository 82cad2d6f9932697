//! Products with a joint's motion subspace S, written for the joint kinds the models
//! have. For a revolute joint about the unit axis e_k of its frame (every Panda joint,
//! every UR5 joint), S is the unit 6-vector e₃₊ₖ, so `Sᵀ f` is one entry of f, `I S` one
//! column of I, `m + S x` one addition and `m × S x` two cross-product terms — where
//! the general form spends 6, 36, 6 and 12 multiplications on zeros (Pinocchio's
//! revolute-X/Y/Z joints do the same). The results are bit-identical to the general
//! products (a product with an exact zero adds an exact zero).

use super::model::{Joint, JointKind};
use super::spatial::{Force, Mat6, Motion, SymInertia, Vec3};

/// The cyclic successors (k + 1, k + 2) mod 3 of an axis index.
#[inline(always)]
fn next_two(k: usize) -> (usize, usize) {
    ((k + 1) % 3, (k + 2) % 3)
}

/// `x × (s e_k)`: `e_k × ...` written out, component k zero.
#[inline(always)]
fn cross_unit(x: &Vec3, k: usize, s: f64) -> Vec3 {
    let (a, b) = next_two(k);
    let mut r = Vec3::zeros();
    // (x × e_k)_a = x_b, (x × e_k)_b = −x_a for (k, a, b) cyclic.
    r[a] = x[b] * s;
    r[b] = -(x[a] * s);
    r
}

impl Joint {
    /// A revolute joint about e_k: `Some(k)`.
    #[inline(always)]
    pub(super) fn revolute_unit(&self) -> Option<usize> {
        match self.kind {
            JointKind::Revolute => self.unit_axis,
            JointKind::Prismatic => None,
        }
    }

    /// `Sᵀ f`.
    #[inline(always)]
    pub fn s_dot(&self, f: &Force) -> f64 {
        match self.revolute_unit() {
            Some(k) => f.ang[k],
            None => self.subspace().dot(f),
        }
    }

    /// `m + S x`.
    #[inline(always)]
    pub fn add_s(&self, m: &Motion, x: f64) -> Motion {
        match self.revolute_unit() {
            Some(k) => {
                let mut r = *m;
                r.ang[k] += x;
                r
            }
            None => m.add(&self.subspace().scale(x)),
        }
    }

    /// `m × S x` (motion cross product).
    #[inline(always)]
    pub fn cross_s(&self, m: &Motion, x: f64) -> Motion {
        match self.revolute_unit() {
            // (v, ω) × (0, x e_k) = (v × x e_k, ω × x e_k).
            Some(k) => Motion::new(cross_unit(&m.lin, k, x), cross_unit(&m.ang, k, x)),
            None => m.cross(&self.subspace().scale(x)),
        }
    }

    /// `M S` for a spatial matrix M (the articulated-body algorithm's `U = IA S`).
    #[inline(always)]
    pub fn mat6_s(&self, m: &Mat6) -> Force {
        match self.revolute_unit() {
            Some(k) => Force {
                lin: m.b.column(k).into_owned(),
                ang: m.c.column(k).into_owned(),
            },
            None => m.mul_motion(&self.subspace()),
        }
    }

    /// `I S` for an inertia in its 10-number form (CRBA's `F = Ĩ S`): for S = e₃₊ₖ,
    /// `(−h × e_k, column k of I_o)`.
    #[inline(always)]
    pub fn sym_inertia_s(&self, i: &SymInertia) -> Force {
        match self.revolute_unit() {
            Some(0) => sym_inertia_unit::<0>(i),
            Some(1) => sym_inertia_unit::<1>(i),
            Some(_) => sym_inertia_unit::<2>(i),
            None => i.mul_motion(&self.subspace()),
        }
    }
}

/// `I e₃₊ₖ` for a constant axis K: `(−h × e_K, column K of I_o)`. The axis is a
/// constant so that the components land in registers — with a run-time k the cross
/// product went through the stack and was read back with a wider load
/// (a store-forwarding stall on the way to every column of M).
#[inline(always)]
pub(super) fn sym_inertia_unit<const K: usize>(i: &SymInertia) -> Force {
    let [xx, xy, yy, xz, yz, zz] = i.i;
    let h = &i.h;
    // −h × e_K, component K zero.
    let (lin, ang) = match K {
        0 => (Vec3::new(0.0, -h.z, h.y), Vec3::new(xx, xy, xz)),
        1 => (Vec3::new(h.z, 0.0, -h.x), Vec3::new(xy, yy, yz)),
        _ => (Vec3::new(-h.y, h.x, 0.0), Vec3::new(xz, yz, zz)),
    };
    Force { lin, ang }
}
