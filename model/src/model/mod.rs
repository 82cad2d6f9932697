//! Robot models (seed 001 planar arm, seed 000 Quanser arm).
//!
//! Pinocchio-style split: a model holds constant parameters and is never mutated;
//! every algorithm is a pure function of (model, state). The closed-form models here
//! need no scratch workspace, so the "data" half is simply the stack.
//!
//! Dispatch is static: generic code takes `R: RobotModel<TD, NP>` and is
//! monomorphised once per robot at configure time (see [`AnyRobot`]).

use nalgebra::{SMatrix, SVector};

pub mod planar4;
pub mod quanser4;
pub mod quanser4_bc;

pub use planar4::Planar4;
pub use quanser4::Quanser4;

/// Number of joints of every robot hilo models.
pub const NDOF: usize = 4;
/// Standard gravity, m/s² (docs/design.md §3).
pub const GRAVITY: f64 = 9.81;

pub type Vec4 = SVector<f64, NDOF>;
pub type Mat4 = SMatrix<f64, NDOF, NDOF>;

/// A rigid 4-joint robot: `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ`.
///
/// `TD` is the task-space dimension (2 for the planar arm, 3 for the Quanser arm),
/// `NP` the length of the parameter vector Θ of the linear parameterisation
/// `Y(q, q̇, v, a) Θ = M(q) a + C(q, q̇) v + G(q)`.
pub trait RobotModel<const TD: usize, const NP: usize> {
    /// Robot name as used on the command line and in messages (`planar4`, `quanser4`).
    fn name(&self) -> &'static str;
    /// End-effector position `x = h(q)`.
    fn forward_kinematics(&self, q: &Vec4) -> SVector<f64, TD>;
    /// `J = ∂h/∂q`.
    fn jacobian(&self, q: &Vec4) -> SMatrix<f64, TD, NDOF>;
    /// `J̇(q, q̇) q̇`, the velocity-product part of the task acceleration.
    fn jdot_qdot(&self, q: &Vec4, qd: &Vec4) -> SVector<f64, TD>;
    /// `J̇(q, q̇)` itself (needed by task-space controllers for d/dt J⁺).
    fn jacobian_dot(&self, q: &Vec4, qd: &Vec4) -> SMatrix<f64, TD, NDOF>;
    /// Joint-space inertia matrix `M(q)` (symmetric positive definite).
    fn mass_matrix(&self, q: &Vec4) -> Mat4;
    /// Coriolis/centrifugal matrix from Christoffel symbols, so `Ṁ − 2C` is skew.
    fn coriolis(&self, q: &Vec4, qd: &Vec4) -> Mat4;
    /// Gravity torque `G(q) = ∂V/∂q`.
    fn gravity(&self, q: &Vec4) -> Vec4;
    /// Potential energy `V(q)` (J), zero reference of the model's choosing.
    fn potential_energy(&self, q: &Vec4) -> f64;
    /// The true parameter vector Θ.
    fn theta(&self) -> SVector<f64, NP>;
    /// General (Slotine–Li) regressor: `Y(q, q̇, v, a) Θ = M a + C(q, q̇) v + G`.
    fn regressor(&self, q: &Vec4, qd: &Vec4, v: &Vec4, a: &Vec4) -> SMatrix<f64, NDOF, NP>;

    /// `M q̈ + C q̇ + G`.
    fn inverse_dynamics(&self, q: &Vec4, qd: &Vec4, qdd: &Vec4) -> Vec4 {
        self.mass_matrix(q) * qdd + self.coriolis(q, qd) * qd + self.gravity(q)
    }
    /// `q̈ = M⁻¹ (τ − C q̇ − G)` by Cholesky. `None` only if M is not positive
    /// definite, which validated parameters rule out.
    fn forward_dynamics(&self, q: &Vec4, qd: &Vec4, tau: &Vec4) -> Option<Vec4> {
        let m = self.mass_matrix(q);
        let rhs = tau - self.coriolis(q, qd) * qd - self.gravity(q);
        m.cholesky().map(|c| c.solve(&rhs))
    }
    /// `½ q̇ᵀ M q̇`.
    fn kinetic_energy(&self, q: &Vec4, qd: &Vec4) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }
    /// Kinetic plus potential energy.
    fn total_energy(&self, q: &Vec4, qd: &Vec4) -> f64 {
        self.kinetic_energy(q, qd) + self.potential_energy(q)
    }
}

pub use planar4::{PLANAR4_NP, PLANAR4_TD};
pub use quanser4::{QUANSER4_NP, QUANSER4_TD};

use crate::params::RobotParams;

/// Solve `M x = b` for a symmetric positive definite 4×4 `M` by a hand-unrolled
/// Cholesky factorisation (M = L Lᵀ), without allocation. `None` if a pivot is not
/// strictly positive (M not PD, or not finite).
// Index loops mirror the subscripts of the factorisation.
#[allow(clippy::needless_range_loop)]
#[inline]
pub fn cholesky_solve4(m: &Mat4, b: &Vec4) -> Option<Vec4> {
    let mut l = [[0.0f64; 4]; 4];
    for j in 0..4 {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        let inv = 1.0 / ljj;
        for i in (j + 1)..4 {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    // Forward substitution L y = b, then back substitution Lᵀ x = y.
    let mut y = [0.0f64; 4];
    for i in 0..4 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0f64; 4];
    for i in (0..4).rev() {
        let mut s = y[i];
        for k in (i + 1)..4 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(Vec4::new(x[0], x[1], x[2], x[3]))
}

/// One of the robots, chosen at configure time. Hot-path code matches once and then
/// runs generic code monomorphised for the concrete model (static dispatch).
#[derive(Clone, Debug, PartialEq)]
pub enum AnyRobot {
    Planar4(Planar4),
    Quanser4(Quanser4),
}

impl AnyRobot {
    pub fn from_params(params: &RobotParams) -> Self {
        match params {
            RobotParams::Planar4(p) => AnyRobot::Planar4(Planar4::new(p.clone())),
            RobotParams::Quanser4(p) => AnyRobot::Quanser4(Quanser4::new(p.clone())),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            AnyRobot::Planar4(r) => r.name(),
            AnyRobot::Quanser4(r) => r.name(),
        }
    }
    /// The true Θ (length [`Self::n_params`]).
    pub fn theta_vec(&self) -> Vec<f64> {
        match self {
            AnyRobot::Planar4(r) => r.theta_array().to_vec(),
            AnyRobot::Quanser4(r) => r.theta_array().to_vec(),
        }
    }
    pub fn task_dim(&self) -> usize {
        match self {
            AnyRobot::Planar4(_) => PLANAR4_TD,
            AnyRobot::Quanser4(_) => QUANSER4_TD,
        }
    }
    pub fn n_params(&self) -> usize {
        match self {
            AnyRobot::Planar4(_) => PLANAR4_NP,
            AnyRobot::Quanser4(_) => QUANSER4_NP,
        }
    }
    pub fn params(&self) -> RobotParams {
        match self {
            AnyRobot::Planar4(r) => RobotParams::Planar4(r.params().clone()),
            AnyRobot::Quanser4(r) => RobotParams::Quanser4(r.params().clone()),
        }
    }
}

/// Manipulability `w = √det(J Jᵀ)` (seed 001 ch. 2, eq. 5) for a task Jacobian with
/// 1–3 rows (closed-form determinant, no allocation).
pub fn manipulability<const TD: usize>(j: &SMatrix<f64, TD, NDOF>) -> f64 {
    let a = j * j.transpose();
    let det = match TD {
        1 => a[(0, 0)],
        2 => a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)],
        3 => {
            a[(0, 0)] * (a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(2, 1)])
                - a[(0, 1)] * (a[(1, 0)] * a[(2, 2)] - a[(1, 2)] * a[(2, 0)])
                + a[(0, 2)] * (a[(1, 0)] * a[(2, 1)] - a[(1, 1)] * a[(2, 0)])
        }
        _ => 0.0,
    };
    det.max(0.0).sqrt()
}
