//! planar4: the redundant 4-link planar revolute arm of seed 001 (chapter 1).
//!
//! Conventions (docs/design.md §3, errata in docs/models.md): joints about +z, angles from +x, absolute
//! angle of link i is q1+…+qi, gravity along −y.
//!
//! Structure used for M, C, G and Y alike (so they are consistent by construction):
//! with Θ of seed §1.8,
//!
//! * `M(q) = Σ_{p=1..6} Θp cos(φp) Pp + Σ_{p=7..10} Θp Bp` (eq. 22). Θ1…Θ6 couple link
//!   `k` with link `l > k` (`m l_k l_cl`-type products); their angle is the relative angle
//!   `φ = q_{k+1}+…+q_l` and their constant pattern is `P_ij = [i≤k][j≤l] + [i≤l][j≤k]`,
//!   because the cross term of `|v|²` is `2 l_k l_l cos φ Ω_k Ω_l` with
//!   `Ω_k = q̇1+…+q̇k`. So `(P x)_i = [i≤k] X_l + [i≤l] X_k` with prefix sums `X_k`.
//!   Θ7…Θ10 are the constant parts: `M_ij ∋ Θ_{6+max(i,j)}`.
//! * Christoffel symbols of one cosine basis (`∂Bp/∂q_j = −sin φ δ_j P`, δ the 0/1
//!   indicator of the joints in φ), with the corrected eq. 23
//!   `C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`:
//!   `(Cp v)_i = −½ sin φ [(δ·q̇)(P v)_i + (δ·v)(P q̇)_i − δ_i q̇ᵀ P v]`.
//! * `G_i = g Σ_{k≥i} Θ_{10+k} cos(q1+…+qk)` (eq. 25 with its erratum fixed).

// Index loops below mirror the equations' joint subscripts.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix2x4, SMatrix, SVector, Vector2};

use super::{Mat4, RobotModel, Vec4, GRAVITY, NDOF};
use crate::params::Planar4Params;

/// Length of the planar Θ (seed §1.8).
pub const PLANAR4_NP: usize = 14;
/// Task-space dimension (x, y of the tip).
pub const PLANAR4_TD: usize = 2;

/// Link pairs (k, l), 1-based, of Θ1…Θ6; φ = q_{k+1}+…+q_l.
const PAIRS: [(usize, usize); 6] = [(1, 2), (1, 3), (1, 4), (2, 3), (2, 4), (3, 4)];

/// The planar arm: constant parameters and the derived Θ. Never mutated.
#[derive(Clone, Debug, PartialEq)]
pub struct Planar4 {
    params: Planar4Params,
    theta: [f64; PLANAR4_NP],
}

/// Every sine and cosine the model needs, computed once per evaluation from four
/// `sin_cos` calls and angle-addition identities.
#[derive(Clone, Copy, Debug)]
struct Trig {
    /// cos/sin of the absolute angles q1, q12, q123, q1234.
    ca: [f64; 4],
    sa: [f64; 4],
    /// cos/sin of φ1…φ6 = q2, q23, q234, q3, q34, q4 (order of `PAIRS`).
    cr: [f64; 6],
    sr: [f64; 6],
}

impl Trig {
    #[inline(always)]
    fn new(q: &Vec4) -> Self {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let (s4, c4) = q[3].sin_cos();
        let c12 = c1 * c2 - s1 * s2;
        let s12 = s1 * c2 + c1 * s2;
        let c123 = c12 * c3 - s12 * s3;
        let s123 = s12 * c3 + c12 * s3;
        let c1234 = c123 * c4 - s123 * s4;
        let s1234 = s123 * c4 + c123 * s4;
        let c23 = c2 * c3 - s2 * s3;
        let s23 = s2 * c3 + c2 * s3;
        let c234 = c23 * c4 - s23 * s4;
        let s234 = s23 * c4 + c23 * s4;
        let c34 = c3 * c4 - s3 * s4;
        let s34 = s3 * c4 + c3 * s4;
        Trig {
            ca: [c1, c12, c123, c1234],
            sa: [s1, s12, s123, s1234],
            cr: [c2, c23, c234, c3, c34, c4],
            sr: [s2, s23, s234, s3, s34, s4],
        }
    }
}

/// Prefix sums `[0, x1, x1+x2, x1+x2+x3, x1+…+x4]`.
#[inline(always)]
fn prefix(x: &Vec4) -> [f64; 5] {
    let s1 = x[0];
    let s2 = s1 + x[1];
    let s3 = s2 + x[2];
    [0.0, s1, s2, s3, s3 + x[3]]
}

/// Prefix sums of q̇ (Ω), v and a, shared by all six cosine pairs.
struct Sums {
    om: [f64; 5],
    v: [f64; 5],
    a: [f64; 5],
}

impl Sums {
    #[inline(always)]
    fn new(qd: &Vec4, v: &Vec4, a: &Vec4) -> Self {
        Sums {
            om: prefix(qd),
            v: prefix(v),
            a: prefix(a),
        }
    }

    /// `Bp a + Cp v` of one cosine pair (k, l), given `c = w cos φ` and
    /// `hs = −½ w sin φ` (w = Θp, or 1 for the regressor). Rows i < k get `top`, rows
    /// k ≤ i < l get `mid`, the rest 0, because `(P x)_i = [i≤k] X_l + [i≤l] X_k` and
    /// δ is 1 exactly on k < i ≤ l (1-based).
    #[inline(always)]
    fn pair<const K: usize, const L: usize>(&self, c: f64, hs: f64) -> (f64, f64) {
        let (om, v, a) = (&self.om, &self.v, &self.a);
        let dq = om[L] - om[K];
        let dv = v[L] - v[K];
        let qpv = om[K] * v[L] + om[L] * v[K];
        let top = c * (a[L] + a[K]) + hs * (dq * (v[L] + v[K]) + dv * (om[L] + om[K]));
        let mid = c * a[K] + hs * (dq * v[K] + dv * om[K] - qpv);
        (top, mid)
    }
}

/// `[i ≤ k]` for 0-based row `i` and 1-based count `k`.
#[inline(always)]
fn ind(i: usize, k: usize) -> f64 {
    if i < k {
        1.0
    } else {
        0.0
    }
}

/// `(P x)_i` for pair (k, l), from prefix sums `xs`.
#[inline(always)]
fn p_times(i: usize, k: usize, l: usize, xs: &[f64; 5]) -> f64 {
    ind(i, k) * xs[l] + ind(i, l) * xs[k]
}

/// δ_i: 1 if joint i (0-based) is in φ = q_{k+1}+…+q_l.
#[inline(always)]
fn delta(i: usize, k: usize, l: usize) -> f64 {
    if i >= k && i < l {
        1.0
    } else {
        0.0
    }
}

impl Planar4 {
    /// Build the model; `params` should be validated ([`crate::params::RobotParams::validate`]).
    pub fn new(params: Planar4Params) -> Self {
        let theta = theta_of(&params);
        Planar4 { params, theta }
    }

    pub fn params(&self) -> &Planar4Params {
        &self.params
    }

    /// Θ as a plain array (same as [`RobotModel::theta`]).
    pub fn theta_array(&self) -> [f64; PLANAR4_NP] {
        self.theta
    }

    /// Positions of the joints 2, 3, 4 and the tip (eq. 2), for drawing.
    pub fn joint_positions(&self, q: &Vec4) -> [Vector2<f64>; 4] {
        let t = Trig::new(q);
        let l = &self.params.l;
        let mut out = [Vector2::zeros(); 4];
        let mut p = Vector2::zeros();
        for k in 0..4 {
            p += Vector2::new(l[k] * t.ca[k], l[k] * t.sa[k]);
            out[k] = p;
        }
        out
    }

    /// `Σ_p Θp (Bp a + Cp(q̇) v) + G`: the shared kernel of inverse dynamics (v = q̇,
    /// a = q̈) and of `Y Θ`, written out with prefix sums (no 4×4 products).
    #[inline(always)]
    fn dynamics_kernel(&self, t: &Trig, qd: &Vec4, v: &Vec4, a: &Vec4) -> Vec4 {
        let th = &self.theta;
        let s = Sums::new(qd, v, a);
        let mut tau = [0.0; 4];
        // Pair (k, l) adds `top` to rows i < k and `mid` to rows k ≤ i < l.
        macro_rules! pair {
            ($p:expr, $k:expr, $l:expr) => {{
                let (top, mid) = s.pair::<$k, $l>(th[$p] * t.cr[$p], -0.5 * th[$p] * t.sr[$p]);
                for i in 0..$k {
                    tau[i] += top;
                }
                for i in $k..$l {
                    tau[i] += mid;
                }
            }};
        }
        pair!(0, 1, 2);
        pair!(1, 1, 3);
        pair!(2, 1, 4);
        pair!(3, 2, 3);
        pair!(4, 2, 4);
        pair!(5, 3, 4);
        // Constant part, M_ij ∋ Θ_{6+max(i,j)}: row i sees Θ_{6+j} a_j for j > i and
        // Θ_{6+i} times the prefix sum of a up to i.
        let (a1, a2, a3, a4) = (a[0], a[1], a[2], a[3]);
        tau[0] += th[6] * a1 + th[7] * a2 + th[8] * a3 + th[9] * a4;
        tau[1] += th[7] * s.a[2] + th[8] * a3 + th[9] * a4;
        tau[2] += th[8] * s.a[3] + th[9] * a4;
        tau[3] += th[9] * s.a[4];
        // Gravity (eq. 25, corrected): G_i = g Σ_{k≥i} Θ_{10+k} cos(q1+…+qk).
        let g4 = GRAVITY * th[13] * t.ca[3];
        let g3 = g4 + GRAVITY * th[12] * t.ca[2];
        let g2 = g3 + GRAVITY * th[11] * t.ca[1];
        let g1 = g2 + GRAVITY * th[10] * t.ca[0];
        Vec4::new(tau[0] + g1, tau[1] + g2, tau[2] + g3, tau[3] + g4)
    }

    #[inline(always)]
    fn mass_matrix_trig(&self, t: &Trig) -> Mat4 {
        let th = &self.theta;
        let mut m = Mat4::zeros();
        for i in 0..4 {
            for j in i..4 {
                let mut acc = th[6 + j];
                for (p, &(k, l)) in PAIRS.iter().enumerate() {
                    let pij = ind(i, k) * ind(j, l) + ind(i, l) * ind(j, k);
                    acc += th[p] * t.cr[p] * pij;
                }
                m[(i, j)] = acc;
                m[(j, i)] = acc;
            }
        }
        m
    }
}

/// Θ of seed §1.8 (θ1…θ14), with `l_{12}² = l1² + lc2²` etc.
fn theta_of(p: &Planar4Params) -> [f64; PLANAR4_NP] {
    let [l1, l2, l3, _l4] = p.l;
    let [lc1, lc2, lc3, lc4] = p.lc;
    let [m1, m2, m3, m4] = p.m;
    let [i1, i2, i3, i4] = p.inertia;
    [
        m2 * l1 * lc2 + m3 * l1 * l2 + m4 * l1 * l2,
        m4 * l1 * l3 + m3 * l1 * lc3,
        m4 * l1 * lc4,
        m3 * l2 * lc3 + m4 * l2 * l3,
        m4 * l2 * lc4,
        m4 * l3 * lc4,
        m1 * lc1 * lc1
            + m2 * (l1 * l1 + lc2 * lc2)
            + m3 * (l1 * l1 + l2 * l2 + lc3 * lc3)
            + m4 * (l1 * l1 + l2 * l2 + l3 * l3 + lc4 * lc4)
            + i1
            + i2
            + i3
            + i4,
        m2 * lc2 * lc2
            + m3 * (l2 * l2 + lc3 * lc3)
            + m4 * (l2 * l2 + l3 * l3 + lc4 * lc4)
            + i2
            + i3
            + i4,
        m3 * lc3 * lc3 + m4 * (l3 * l3 + lc4 * lc4) + i3 + i4,
        m4 * lc4 * lc4 + i4,
        m1 * lc1 + (m2 + m3 + m4) * l1,
        m2 * lc2 + (m3 + m4) * l2,
        m3 * lc3 + m4 * l3,
        m4 * lc4,
    ]
}

impl RobotModel<PLANAR4_TD, PLANAR4_NP> for Planar4 {
    fn name(&self) -> &'static str {
        "planar4"
    }

    /// Tip position, eq. 2.
    #[inline]
    fn forward_kinematics(&self, q: &Vec4) -> Vector2<f64> {
        let t = Trig::new(q);
        let l = &self.params.l;
        let mut x = 0.0;
        let mut y = 0.0;
        for k in 0..4 {
            x += l[k] * t.ca[k];
            y += l[k] * t.sa[k];
        }
        Vector2::new(x, y)
    }

    /// Eq. 4: column j sums the links k ≥ j.
    #[inline]
    fn jacobian(&self, q: &Vec4) -> Matrix2x4<f64> {
        let t = Trig::new(q);
        let l = &self.params.l;
        let mut j = Matrix2x4::zeros();
        let (mut sx, mut sy) = (0.0, 0.0);
        for k in (0..4).rev() {
            sx -= l[k] * t.sa[k];
            sy += l[k] * t.ca[k];
            j[(0, k)] = sx;
            j[(1, k)] = sy;
        }
        j
    }

    /// `J̇ q̇ = −Σ_k l_k Ω_k² (cos, sin)(q1+…+qk)`.
    #[inline]
    fn jdot_qdot(&self, q: &Vec4, qd: &Vec4) -> Vector2<f64> {
        let t = Trig::new(q);
        let l = &self.params.l;
        let om = prefix(qd);
        let mut out = Vector2::zeros();
        for k in 0..4 {
            let w2 = om[k + 1] * om[k + 1];
            out[0] -= l[k] * t.ca[k] * w2;
            out[1] -= l[k] * t.sa[k] * w2;
        }
        out
    }

    /// `J̇_{·j} = −Σ_{k≥j} l_k Ω_k (cos, sin)(q1+…+qk)`.
    #[inline]
    fn jacobian_dot(&self, q: &Vec4, qd: &Vec4) -> Matrix2x4<f64> {
        let t = Trig::new(q);
        let l = &self.params.l;
        let om = prefix(qd);
        let mut j = Matrix2x4::zeros();
        let (mut sx, mut sy) = (0.0, 0.0);
        for k in (0..4).rev() {
            sx -= l[k] * t.ca[k] * om[k + 1];
            sy -= l[k] * t.sa[k] * om[k + 1];
            j[(0, k)] = sx;
            j[(1, k)] = sy;
        }
        j
    }

    /// Eq. 22 in the cosine-basis form.
    #[inline]
    fn mass_matrix(&self, q: &Vec4) -> Mat4 {
        self.mass_matrix_trig(&Trig::new(q))
    }

    /// Corrected eq. 23: `C_ij = Σ_p −½ Θp sin φp [(δ·q̇) P_ij + δ_j (P q̇)_i − δ_i (P q̇)_j]`.
    #[inline]
    fn coriolis(&self, q: &Vec4, qd: &Vec4) -> Mat4 {
        let t = Trig::new(q);
        let om = prefix(qd);
        let mut c = Mat4::zeros();
        for (p, &(k, l)) in PAIRS.iter().enumerate() {
            let hs = -0.5 * self.theta[p] * t.sr[p];
            let dq = om[l] - om[k];
            let pq = [
                p_times(0, k, l, &om),
                p_times(1, k, l, &om),
                p_times(2, k, l, &om),
                p_times(3, k, l, &om),
            ];
            for i in 0..4 {
                for j in 0..4 {
                    let pij = ind(i, k) * ind(j, l) + ind(i, l) * ind(j, k);
                    c[(i, j)] += hs * (dq * pij + delta(j, k, l) * pq[i] - delta(i, k, l) * pq[j]);
                }
            }
        }
        c
    }

    #[inline]
    fn gravity(&self, q: &Vec4) -> Vec4 {
        let t = Trig::new(q);
        let mut out = Vec4::zeros();
        let mut g = 0.0;
        for i in (0..4).rev() {
            g += GRAVITY * self.theta[10 + i] * t.ca[i];
            out[i] = g;
        }
        out
    }

    /// Eq. 24: `V = g Σ_k Θ_{10+k} sin(q1+…+qk)` (zero at the base height y = 0).
    #[inline]
    fn potential_energy(&self, q: &Vec4) -> f64 {
        let t = Trig::new(q);
        (0..4).map(|k| GRAVITY * self.theta[10 + k] * t.sa[k]).sum()
    }

    fn theta(&self) -> SVector<f64, PLANAR4_NP> {
        SVector::from(self.theta)
    }

    /// Column p is `Bp a + Cp(q, q̇) v` (+ the gravity basis for p = 11…14), so
    /// `Y Θ = M a + C v + G` by construction; replaces the seed's eq. 27 (errata).
    #[inline]
    fn regressor(&self, q: &Vec4, qd: &Vec4, v: &Vec4, a: &Vec4) -> SMatrix<f64, NDOF, PLANAR4_NP> {
        let t = Trig::new(q);
        let s = Sums::new(qd, v, a);
        let mut y = SMatrix::<f64, NDOF, PLANAR4_NP>::zeros();
        macro_rules! pair {
            ($p:expr, $k:expr, $l:expr) => {{
                let (top, mid) = s.pair::<$k, $l>(t.cr[$p], -0.5 * t.sr[$p]);
                for i in 0..$k {
                    y[(i, $p)] = top;
                }
                for i in $k..$l {
                    y[(i, $p)] = mid;
                }
            }};
        }
        pair!(0, 1, 2);
        pair!(1, 1, 3);
        pair!(2, 1, 4);
        pair!(3, 2, 3);
        pair!(4, 2, 4);
        pair!(5, 3, 4);
        let as_ = &s.a;
        // Θ7…Θ10: (Bp a)_i with M_ij ∋ Θ_{6+max(i,j)}.
        for r in 0..4 {
            for i in 0..4 {
                y[(i, 6 + r)] = if i < r {
                    a[r]
                } else if i == r {
                    as_[r + 1]
                } else {
                    0.0
                };
            }
        }
        // Θ11…Θ14: gravity.
        for k in 0..4 {
            for i in 0..=k {
                y[(i, 10 + k)] = GRAVITY * t.ca[k];
            }
        }
        y
    }

    #[inline]
    fn inverse_dynamics(&self, q: &Vec4, qd: &Vec4, qdd: &Vec4) -> Vec4 {
        self.dynamics_kernel(&Trig::new(q), qd, qd, qdd)
    }

    #[inline]
    fn forward_dynamics(&self, q: &Vec4, qd: &Vec4, tau: &Vec4) -> Option<Vec4> {
        let t = Trig::new(q);
        let m = self.mass_matrix_trig(&t);
        // Bias C q̇ + G is the kernel with a = 0.
        let bias = self.dynamics_kernel(&t, qd, qd, &Vec4::zeros());
        super::cholesky_solve4(&m, &(tau - bias))
    }
}
