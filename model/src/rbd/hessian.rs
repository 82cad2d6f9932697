//! The kinematic Hessian of the tip position, `H_k = ∂J_p/∂q_k` (J_p: the first three
//! rows of the tip Jacobian), its time derivative along the motion, and from them the
//! manipulability `w = √det(J_p J_pᵀ)` with its analytic gradient `∂w/∂q` and
//! `d/dt ∂w/∂q` — what a redundancy-resolution sub-task needs, without finite
//! differences.
//!
//! In the root frame every joint's unit twist `Sⱼ` (taken at the root origin) moves
//! only with the joints before it: `∂Sⱼ/∂q_k = S_k × Sⱼ` for k < j, 0 for k ≥ j (the
//! motion cross product; revolute and prismatic alike). The tip-point column is
//! `J_pⱼ = Sⱼ.v + Sⱼ.ω × p`, so with `∂p/∂q_k = J_p_k`
//!
//! `H_k[:, j] = D_kj.v + D_kj.ω × p + Sⱼ.ω × J_p_k`, `D_kj = ∂Sⱼ/∂q_k`,
//!
//! and every time derivative follows from `Ṡⱼ = V_{j−1} × Sⱼ` (`V_{j−1} = Σ_{k<j} q̇_k S_k`,
//! the parent body's twist) and `ṗ = J_p q̇`. With `A = J_p J_pᵀ` and `J⁺ = J_pᵀA⁻¹`,
//! `∂w/∂q_k = w tr(J⁺ H_k)` (Jacobi's formula) and
//! `d/dt ∂w/∂q_k = ẇ tr(J⁺H_k) + w tr(J̇⁺H_k + J⁺Ḣ_k)`, `ẇ = w tr(J⁺ J̇_p)`.

use super::data::Data;
use super::fk::forward_kinematics;
use super::model::{Model, MAX_DOF};
use super::spatial::{Mat3, Motion, Vec3};

/// Scratch and results of [`position_hessian`] (fixed capacity, no allocation).
#[derive(Clone, Debug)]
pub struct Hessian {
    pub n: usize,
    /// Tip position in the root frame.
    pub p: Vec3,
    /// `ṗ = J_p q̇`.
    pub p_dot: Vec3,
    /// Columns of `J_p` and `J̇_p`.
    pub jp: [Vec3; MAX_DOF],
    pub jp_dot: [Vec3; MAX_DOF],
    /// `h[k][j] = ∂J_pⱼ/∂q_k` and its time derivative.
    pub h: [[Vec3; MAX_DOF]; MAX_DOF],
    pub h_dot: [[Vec3; MAX_DOF]; MAX_DOF],
    /// `det(J_pJ_pᵀ)`, and from [`pseudo_inverse`] `(J_pJ_pᵀ)⁻¹` and the rows of
    /// `J⁺ = J_pᵀ(J_pJ_pᵀ)⁻¹` and of `d/dt J⁺ = J̇_pᵀA⁻¹ − J⁺ȦA⁻¹`
    /// (row j: `A⁻¹(J̇_pⱼ − Ȧ J⁺ⱼ)`, `Ȧ = J̇_pJ_pᵀ + J_pJ̇_pᵀ`).
    pub det: f64,
    pub a_inv: Mat3,
    pub jpinv: [Vec3; MAX_DOF],
    pub jpinv_dot: [Vec3; MAX_DOF],
    /// World unit twists `Sⱼ` and `Ṡⱼ`.
    pub(crate) s: [Motion; MAX_DOF],
    pub(crate) s_dot: [Motion; MAX_DOF],
}

impl Hessian {
    pub fn new(model: &Model) -> Self {
        Hessian {
            n: model.nv(),
            p: Vec3::zeros(),
            p_dot: Vec3::zeros(),
            jp: [Vec3::zeros(); MAX_DOF],
            jp_dot: [Vec3::zeros(); MAX_DOF],
            h: [[Vec3::zeros(); MAX_DOF]; MAX_DOF],
            h_dot: [[Vec3::zeros(); MAX_DOF]; MAX_DOF],
            det: 0.0,
            a_inv: Mat3::zeros(),
            jpinv: [Vec3::zeros(); MAX_DOF],
            jpinv_dot: [Vec3::zeros(); MAX_DOF],
            s: [Motion::ZERO; MAX_DOF],
            s_dot: [Motion::ZERO; MAX_DOF],
        }
    }
}

/// The linear part of a root-origin twist moved to the point p: `v + ω × p`.
#[inline(always)]
fn at_point(m: &Motion, p: &Vec3) -> Vec3 {
    m.lin + m.ang.cross(p)
}

/// Forward kinematics, then the tip position, `J_p` and `J̇_p` at (q, q̇) into `out`
/// (what a position task needs when no sub-task wants the Hessian).
pub fn position_jacobian(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], out: &mut Hessian) {
    forward_kinematics(model, data, q);
    let n = model.nv();
    debug_assert!(q.len() == n && qd.len() == n);
    let p = data.o_m_tip.p;
    let mut v_parent = Motion::ZERO;
    let mut p_dot = Vec3::zeros();
    for (j, joint) in model.joints.iter().enumerate() {
        let s = data.o_m_i[j].act_motion(&joint.subspace());
        out.s[j] = s;
        out.s_dot[j] = v_parent.cross(&s);
        v_parent = v_parent.add(&s.scale(qd[j]));
        out.jp[j] = at_point(&s, &p);
        p_dot += out.jp[j] * qd[j];
    }
    out.p = p;
    out.p_dot = p_dot;
    for j in 0..n {
        let (s, sd) = (&out.s[j], &out.s_dot[j]);
        out.jp_dot[j] = at_point(sd, &p) + s.ang.cross(&p_dot);
    }
    out.n = n;
}

/// [`position_jacobian`], then `H_k` and `Ḣ_k` at (q, q̇) into `out` (n² pairs).
pub fn position_hessian(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], out: &mut Hessian) {
    position_jacobian(model, data, q, qd, out);
    let n = out.n;
    let (p, p_dot) = (out.p, out.p_dot);
    for k in 0..n {
        let (sk, skd) = (out.s[k], out.s_dot[k]);
        let (jk, jkd) = (out.jp[k], out.jp_dot[k]);
        for j in 0..n {
            let (sj, sjd) = (&out.s[j], &out.s_dot[j]);
            let mut h = sj.ang.cross(&jk);
            let mut hd = sjd.ang.cross(&jk) + sj.ang.cross(&jkd);
            if k < j {
                let d = sk.cross(sj);
                let dd = skd.cross(sj).add(&sk.cross(sjd));
                h += at_point(&d, &p);
                hd += at_point(&dd, &p) + d.ang.cross(&p_dot);
            }
            out.h[k][j] = h;
            out.h_dot[k][j] = hd;
        }
    }
}

/// `J⁺` and `d/dt J⁺` of the position Jacobian from the last [`position_jacobian`]
/// into `out`; `false` (and `out.det` set) if `det(J_pJ_pᵀ) ≤ min_det`: a singular
/// configuration, where neither exists.
pub fn pseudo_inverse(out: &mut Hessian, min_det: f64) -> bool {
    let n = out.n;
    let mut a = Mat3::zeros();
    let mut a_dot = Mat3::zeros();
    for (c, cd) in out.jp[..n].iter().zip(&out.jp_dot[..n]) {
        a += c * c.transpose();
        let x = cd * c.transpose();
        a_dot += x + x.transpose();
    }
    out.det = a.determinant();
    // NaN fails this test too.
    if out.det.is_nan() || out.det <= min_det {
        return false;
    }
    let Some(a_inv) = a.try_inverse() else {
        return false;
    };
    out.a_inv = a_inv;
    for j in 0..n {
        let jp = a_inv * out.jp[j];
        out.jpinv[j] = jp;
        out.jpinv_dot[j] = a_inv * (out.jp_dot[j] - a_dot * jp);
    }
    true
}

/// Manipulability of the position task and its rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Manipulability {
    /// `w = √det(J_p J_pᵀ)`.
    pub w: f64,
    /// `ẇ`.
    pub w_dot: f64,
}

/// `w`, `ẇ`, and `∂w/∂q`, `d/dt ∂w/∂q` into `grad`, `grad_dot` (first n entries), from
/// a [`position_hessian`] and a successful [`pseudo_inverse`] on the same `out`.
pub fn manipulability_gradient(
    hs: &Hessian,
    grad: &mut [f64],
    grad_dot: &mut [f64],
) -> Manipulability {
    let n = hs.n;
    let w = hs.det.max(0.0).sqrt();
    // tr(J⁺ M) for a 3×n matrix M given as columns: Σ_j J⁺[j, :] · M[:, j].
    let tr = |m: &[Vec3]| -> f64 { hs.jpinv[..n].iter().zip(m).map(|(a, b)| a.dot(b)).sum() };
    let trd = |m: &[Vec3]| -> f64 { hs.jpinv_dot[..n].iter().zip(m).map(|(a, b)| a.dot(b)).sum() };
    let w_dot = w * tr(&hs.jp_dot[..n]);
    for k in 0..n {
        let t = tr(&hs.h[k][..n]);
        grad[k] = w * t;
        grad_dot[k] = w_dot * t + w * (trd(&hs.h[k][..n]) + tr(&hs.h_dot[k][..n]));
    }
    Manipulability { w, w_dot }
}
