//! quanser4: the Quanser 4-DOF arm of seed 000, built from the physical chain of
//! docs/models.md "Errata" (not from the seed's eq. 1, which has two kinetic errata).
//!
//! World z up, gravity (0, 0, −g). Waist θ1 about z, shoulder θ2 and elbow θ3 about y
//! (θ2 > 0 lowers the upper arm), wrist roll θ4 along the forearm. A point at distance d
//! down the forearm sits at radius `r = λ2 c2 − d s23` and height `λ1 − λ2 s2 − d c23`.
//!
//! From `T = ½ Σ (m v² + ωᵀ I ω)`:
//!
//! ```text
//! M11 = I1A + I2A s2² + (I3A+I4A) c23² + A c2² + K s23² − 2 λ2Km c2 s23
//! M22 = A + K − 2 λ2Km s3     M23 = K − λ2Km s3     M33 = K
//! M44 = I4A                   M14 = −I4A c23        (all others 0)
//! A  = m2(λ2−λc2)² + I2L + (m3+m4+mL) λ2²
//! K  = m3 λc3² + I3L + m4 (λ3−λc4)² + I4L + mL λ3²
//! Km = m3 λc3 + m4 (λ3−λc4) + mL λ3
//! V  = g[m1(λ1−λc1) + m2(λ1−(λ2−λc2)s2) + m3(λ1−λ2s2−λc3c23)
//!        + m4(λ1−λ2s2−(λ3−λc4)c23) + mL(λ1−λ2s2−λ3c23)]          (eq. 1, potential part)
//! ```
//!
//! Θ (9 entries): `[A, K, λ2·Km, I4A, I1A, I2A, I3A+I4A, Gs, Km]` with
//! `Gs = m2(λ2−λc2) + (m3+m4+mL)λ2`, so `M = Σ_{p≤7} Θp Bp(q)` and
//! `G = g(−Gs c2 + Km s23) e2 + g Km s23 e3`. C is the Christoffel matrix of that M; each
//! regressor column is `Bp a + Cp(q, q̇) v (+ gravity basis)`, derived by hand from
//! `∂Bp/∂q2`, `∂Bp/∂q3` (the only non-zero derivatives). docs/models.md has the table.

use nalgebra::{Matrix3x4, SMatrix, SVector, Vector3};

use super::{Mat4, RobotModel, Vec4, GRAVITY, NDOF};
use crate::params::Quanser4Params;

/// Length of the Quanser Θ.
pub const QUANSER4_NP: usize = 9;
/// Task-space dimension (x, y, z of the payload point).
pub const QUANSER4_TD: usize = 3;

/// The Quanser arm: constant parameters and the derived Θ. Never mutated.
#[derive(Clone, Debug, PartialEq)]
pub struct Quanser4 {
    params: Quanser4Params,
    theta: [f64; QUANSER4_NP],
}

/// Sines and cosines of θ2, θ3, θ2+θ3 (the dynamics does not depend on θ1, θ4).
#[derive(Clone, Copy, Debug)]
struct Trig {
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
}

impl Trig {
    #[inline(always)]
    fn new(q: &Vec4) -> Self {
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        Trig {
            s2,
            c2,
            s3,
            c3,
            s23: s2 * c3 + c2 * s3,
            c23: c2 * c3 - s2 * s3,
        }
    }
}

impl Quanser4 {
    /// Build the model; `params` should be validated ([`crate::params::RobotParams::validate`]).
    pub fn new(params: Quanser4Params) -> Self {
        let theta = theta_of(&params);
        Quanser4 { params, theta }
    }

    pub fn params(&self) -> &Quanser4Params {
        &self.params
    }

    pub fn theta_array(&self) -> [f64; QUANSER4_NP] {
        self.theta
    }

    #[inline(always)]
    fn mass_matrix_trig(&self, t: &Trig) -> Mat4 {
        let [a, k, lkm, i4a, i1a, i2a, i34a, _, _] = self.theta;
        let m11 =
            i1a + i2a * t.s2 * t.s2 + i34a * t.c23 * t.c23 + a * t.c2 * t.c2 + k * t.s23 * t.s23
                - 2.0 * lkm * t.c2 * t.s23;
        let m22 = a + k - 2.0 * lkm * t.s3;
        let m23 = k - lkm * t.s3;
        let m14 = -i4a * t.c23;
        Mat4::new(
            m11, 0.0, 0.0, m14, //
            0.0, m22, m23, 0.0, //
            0.0, m23, k, 0.0, //
            m14, 0.0, 0.0, i4a,
        )
    }

    /// `M a + C(q, q̇) v + G` written out (shared by inverse dynamics and forward
    /// dynamics' bias); identical algebra to the regressor columns below.
    #[inline(always)]
    fn dynamics_kernel(&self, t: &Trig, qd: &Vec4, v: &Vec4, a: &Vec4) -> Vec4 {
        let m = self.mass_matrix_trig(t);
        let c = self.coriolis_trig(t, qd);
        let g = self.gravity_trig(t);
        // Sparse products: M and C have known zero patterns, but the dense 4×4 product
        // is already only 32 FMAs each; keep it simple.
        m * a + c * v + g
    }

    #[inline(always)]
    fn gravity_trig(&self, t: &Trig) -> Vec4 {
        let gs = self.theta[7];
        let km = self.theta[8];
        let g3 = GRAVITY * km * t.s23;
        Vec4::new(0.0, -GRAVITY * gs * t.c2 + g3, g3, 0.0)
    }

    /// Christoffel matrix (corrected eq. 23 applied to the M above).
    #[inline(always)]
    fn coriolis_trig(&self, t: &Trig, qd: &Vec4) -> Mat4 {
        let [a, k, lkm, i4a, _i1a, i2a, i34a, _, _] = self.theta;
        let (q1, q2, q3, q4) = (qd[0], qd[1], qd[2], qd[3]);
        let w = q2 + q3;
        // ½ ∂M11/∂q2 and ½ ∂M11/∂q3.
        let sc2 = t.s2 * t.c2;
        let sc23 = t.s23 * t.c23;
        let c2p23 = t.c2 * t.c23 - t.s2 * t.s23; // cos(2θ2 + θ3)
        let alpha = (i2a - a) * sc2; // from A c2² and I2A s2²
        let beta = (k - i34a) * sc23; // from K s23² and (I3A+I4A) c23²
        let h2 = -lkm * c2p23; // ½ ∂(−2 λ2Km c2 s23)/∂q2
        let h3 = -lkm * t.c2 * t.c23; // ½ ∂(−2 λ2Km c2 s23)/∂q3
        let e = 0.5 * i4a * t.s23; // ½ ∂M14/∂q2 = ½ ∂M14/∂q3
        let kc3 = lkm * t.c3;

        let c11 = (alpha + h2) * q2 + (beta + h3) * q3 + beta * q2;
        let c12 = (alpha + beta + h2) * q1 + e * q4;
        let c13 = (beta + h3) * q1 + e * q4;
        let c14 = e * w;
        Mat4::new(
            c11,
            c12,
            c13,
            c14,
            -c12,
            -kc3 * q3,
            -kc3 * w,
            -e * q1,
            -c13,
            kc3 * q2,
            0.0,
            -e * q1,
            e * w,
            e * q1,
            e * q1,
            0.0,
        )
    }
}

/// Θ = [A, K, λ2·Km, I4A, I1A, I2A, I3A+I4A, Gs, Km].
fn theta_of(p: &Quanser4Params) -> [f64; QUANSER4_NP] {
    let d4 = p.lambda3 - p.lambda_c4;
    let d2 = p.lambda2 - p.lambda_c2;
    let m_dist = p.m3 + p.m4 + p.m_l;
    let a = p.m2 * d2 * d2 + p.i2l + m_dist * p.lambda2 * p.lambda2;
    let k = p.m3 * p.lambda_c3 * p.lambda_c3
        + p.i3l
        + p.m4 * d4 * d4
        + p.i4l
        + p.m_l * p.lambda3 * p.lambda3;
    let km = p.m3 * p.lambda_c3 + p.m4 * d4 + p.m_l * p.lambda3;
    let gs = p.m2 * d2 + m_dist * p.lambda2;
    [
        a,
        k,
        p.lambda2 * km,
        p.i4a,
        p.i1a,
        p.i2a,
        p.i3a + p.i4a,
        gs,
        km,
    ]
}

impl RobotModel<QUANSER4_TD, QUANSER4_NP> for Quanser4 {
    fn name(&self) -> &'static str {
        "quanser4"
    }

    /// Payload point (0, 0, −λ3) of link 4: `(r c1, r s1, λ1 − λ2 s2 − λ3 c23)`,
    /// `r = λ2 c2 − λ3 s23`.
    #[inline]
    fn forward_kinematics(&self, q: &Vec4) -> Vector3<f64> {
        let t = Trig::new(q);
        let (s1, c1) = q[0].sin_cos();
        let p = &self.params;
        let r = p.lambda2 * t.c2 - p.lambda3 * t.s23;
        Vector3::new(
            r * c1,
            r * s1,
            p.lambda1 - p.lambda2 * t.s2 - p.lambda3 * t.c23,
        )
    }

    #[inline]
    fn jacobian(&self, q: &Vec4) -> Matrix3x4<f64> {
        let t = Trig::new(q);
        let (s1, c1) = q[0].sin_cos();
        let p = &self.params;
        let r = p.lambda2 * t.c2 - p.lambda3 * t.s23;
        let r3 = -p.lambda3 * t.c23;
        let r2 = -p.lambda2 * t.s2 + r3;
        let z3 = p.lambda3 * t.s23;
        let z2 = -p.lambda2 * t.c2 + z3;
        Matrix3x4::new(
            -r * s1,
            r2 * c1,
            r3 * c1,
            0.0, //
            r * c1,
            r2 * s1,
            r3 * s1,
            0.0, //
            0.0,
            z2,
            z3,
            0.0,
        )
    }

    #[inline]
    fn jdot_qdot(&self, q: &Vec4, qd: &Vec4) -> Vector3<f64> {
        self.jacobian_dot(q, qd) * qd
    }

    /// Time derivative of [`Self::jacobian`] along q̇.
    #[inline]
    fn jacobian_dot(&self, q: &Vec4, qd: &Vec4) -> Matrix3x4<f64> {
        let t = Trig::new(q);
        let (s1, c1) = q[0].sin_cos();
        let p = &self.params;
        let (w1, w2) = (qd[0], qd[1]);
        let w = qd[1] + qd[2];
        let r = p.lambda2 * t.c2 - p.lambda3 * t.s23;
        let r3 = -p.lambda3 * t.c23;
        let r2 = -p.lambda2 * t.s2 + r3;
        let rd = r2 * qd[1] + r3 * qd[2];
        let r3d = p.lambda3 * t.s23 * w;
        let r2d = -p.lambda2 * t.c2 * w2 + r3d;
        let z3d = p.lambda3 * t.c23 * w;
        let z2d = p.lambda2 * t.s2 * w2 + z3d;
        Matrix3x4::new(
            -rd * s1 - r * c1 * w1,
            r2d * c1 - r2 * s1 * w1,
            r3d * c1 - r3 * s1 * w1,
            0.0, //
            rd * c1 - r * s1 * w1,
            r2d * s1 + r2 * c1 * w1,
            r3d * s1 + r3 * c1 * w1,
            0.0, //
            0.0,
            z2d,
            z3d,
            0.0,
        )
    }

    #[inline]
    fn mass_matrix(&self, q: &Vec4) -> Mat4 {
        self.mass_matrix_trig(&Trig::new(q))
    }

    #[inline]
    fn coriolis(&self, q: &Vec4, qd: &Vec4) -> Mat4 {
        self.coriolis_trig(&Trig::new(q), qd)
    }

    #[inline]
    fn gravity(&self, q: &Vec4) -> Vec4 {
        self.gravity_trig(&Trig::new(q))
    }

    /// Potential part of eq. 1 (zero reference: the floor the base stands on).
    #[inline]
    fn potential_energy(&self, q: &Vec4) -> f64 {
        let t = Trig::new(q);
        let p = &self.params;
        let h_elbow = p.lambda1 - p.lambda2 * t.s2;
        GRAVITY
            * (p.m1 * (p.lambda1 - p.lambda_c1)
                + p.m2 * (p.lambda1 - (p.lambda2 - p.lambda_c2) * t.s2)
                + p.m3 * (h_elbow - p.lambda_c3 * t.c23)
                + p.m4 * (h_elbow - (p.lambda3 - p.lambda_c4) * t.c23)
                + p.m_l * (h_elbow - p.lambda3 * t.c23))
    }

    fn theta(&self) -> SVector<f64, QUANSER4_NP> {
        SVector::from(self.theta)
    }

    /// Column p = `Bp a + Cp(q, q̇) v` (+ gravity basis), see the module doc.
    #[inline]
    fn regressor(
        &self,
        q: &Vec4,
        qd: &Vec4,
        v: &Vec4,
        a: &Vec4,
    ) -> SMatrix<f64, NDOF, QUANSER4_NP> {
        let t = Trig::new(q);
        let (q1, q2, q3, q4) = (qd[0], qd[1], qd[2], qd[3]);
        let (v1, v2, v3, v4) = (v[0], v[1], v[2], v[3]);
        let (a1, a2, a3, a4) = (a[0], a[1], a[2], a[3]);
        let w = q2 + q3;
        let vw = v2 + v3;
        let sc2 = t.s2 * t.c2;
        let sc23 = t.s23 * t.c23;
        let c2p23 = t.c2 * t.c23 - t.s2 * t.s23;
        let qv11 = q1 * v1;
        // Shared velocity products of the c2² / s2² and s23² / c23² bases.
        let p2 = q2 * v1 + q1 * v2;
        let p23 = w * v1 + q1 * vw;
        let mut y = SMatrix::<f64, NDOF, QUANSER4_NP>::zeros();
        // Θ1 = A: M11 c2², M22 1.
        y[(0, 0)] = t.c2 * t.c2 * a1 - sc2 * p2;
        y[(1, 0)] = a2 + sc2 * qv11;
        // Θ2 = K: M11 s23², M22 = M23 = M33 = 1.
        y[(0, 1)] = t.s23 * t.s23 * a1 + sc23 * p23;
        y[(1, 1)] = a2 + a3 - sc23 * qv11;
        y[(2, 1)] = a2 + a3 - sc23 * qv11;
        // Θ3 = λ2·Km: M11 −2 c2 s23, M22 −2 s3, M23 −s3.
        let u2 = -c2p23; // ½ ∂(−2 c2 s23)/∂q2
        let u3 = -t.c2 * t.c23; // ½ ∂(−2 c2 s23)/∂q3
        y[(0, 2)] = -2.0 * t.c2 * t.s23 * a1 + u2 * p2 + u3 * (q3 * v1 + q1 * v3);
        y[(1, 2)] = -t.s3 * (2.0 * a2 + a3) - t.c3 * (q3 * v2 + w * v3) - u2 * qv11;
        y[(2, 2)] = -t.s3 * a2 + t.c3 * q2 * v2 - u3 * qv11;
        // Θ4 = I4A: M14 = M41 = −c23, M44 = 1.
        let hs = 0.5 * t.s23;
        y[(0, 3)] = -t.c23 * a4 + hs * (w * v4 + vw * q4);
        y[(1, 3)] = -hs * (v1 * q4 + v4 * q1);
        y[(2, 3)] = y[(1, 3)];
        y[(3, 3)] = -t.c23 * a1 + a4 + hs * p23;
        // Θ5 = I1A: M11 1.
        y[(0, 4)] = a1;
        // Θ6 = I2A: M11 s2².
        y[(0, 5)] = t.s2 * t.s2 * a1 + sc2 * p2;
        y[(1, 5)] = -sc2 * qv11;
        // Θ7 = I3A + I4A: M11 c23².
        y[(0, 6)] = t.c23 * t.c23 * a1 - sc23 * p23;
        y[(1, 6)] = sc23 * qv11;
        y[(2, 6)] = sc23 * qv11;
        // Θ8 = Gs, Θ9 = Km: gravity.
        y[(1, 7)] = -GRAVITY * t.c2;
        y[(1, 8)] = GRAVITY * t.s23;
        y[(2, 8)] = GRAVITY * t.s23;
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
        let bias = self.coriolis_trig(&t, qd) * qd + self.gravity_trig(&t);
        super::cholesky_solve4(&m, &(tau - bias))
    }
}
