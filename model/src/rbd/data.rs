//! The mutable half of Pinocchio's split: every intermediate and every result of the
//! algorithms, in fixed-capacity arrays sized for [`MAX_DOF`] joints, so that no call
//! allocates. Create one per thread with [`Data::new`] (one heap allocation), reuse it.

use nalgebra::{SMatrix, SVector};

use super::model::{Model, MAX_DOF};
use super::spatial::{Force, Mat6, Motion, Se3};

/// Capacity of the regressor's columns (10 parameters per body).
pub const MAX_PARAMS: usize = 10 * MAX_DOF;

pub type VecN = SVector<f64, MAX_DOF>;
pub type MatN = SMatrix<f64, MAX_DOF, MAX_DOF>;
pub type Mat6N = SMatrix<f64, 6, MAX_DOF>;
pub type MatY = SMatrix<f64, MAX_DOF, MAX_PARAMS>;

/// Scratch and results. Only the leading `n` entries (rows, columns) are meaningful.
#[derive(Clone, Debug)]
pub struct Data {
    /// Number of joints of the model this data was made for.
    pub n: usize,
    /// Placement of body i in body i−1 (`liMi`).
    pub li_m_i: [Se3; MAX_DOF],
    /// Placement of body i in the root frame (`oMi`).
    pub o_m_i: [Se3; MAX_DOF],
    /// Placement of the tip in the root frame.
    pub o_m_tip: Se3,
    /// Body twists, in body frames.
    pub v: [Motion; MAX_DOF],
    /// Body accelerations (with the gravity offset where an algorithm adds it).
    pub a: [Motion; MAX_DOF],
    /// Second velocity (the regressor's v), in body frames.
    pub w: [Motion; MAX_DOF],
    /// Body forces.
    pub f: [Force; MAX_DOF],
    /// CRBA: the forces `Ĩⱼ Sⱼ` of the columns of M still open, in the frame of the
    /// body being visited (Pinocchio's `Fcrb`).
    pub fcrb: [Force; MAX_DOF],
    /// Articulated inertias (ABA).
    pub ia: [Mat6; MAX_DOF],
    /// ABA: `U = IA S`, `D⁻¹ = 1 / Sᵀ U`, `u = τ − Sᵀ pA`.
    pub u_vec: [Force; MAX_DOF],
    pub d_inv: [f64; MAX_DOF],
    pub u: [f64; MAX_DOF],
    /// Joint torques (RNEA and friends).
    pub tau: VecN,
    /// Generalized gravity.
    pub g: VecN,
    /// Joint accelerations (ABA).
    pub ddq: VecN,
    /// Joint-space inertia matrix (full, symmetric).
    pub m: MatN,
    /// Coriolis matrix with `Ṁ − 2C` skew.
    pub c: MatN,
    /// Tip Jacobian (rows vx vy vz ωx ωy ωz at the tip origin, root-frame axes).
    pub j: Mat6N,
    /// Its time derivative.
    pub dj: Mat6N,
    /// `J̇ q̇` (classical acceleration of the tip origin at q̈ = 0).
    pub dj_dq: SVector<f64, 6>,
    /// Regressor, n × 10n.
    pub y: Box<MatY>,
    /// Regressor scratch: per body, the 10 force columns of `f_i = Φ_i θ_i`.
    pub phi: [[Force; 10]; MAX_DOF],
}

impl Data {
    pub fn new(model: &Model) -> Self {
        Data {
            n: model.nv(),
            li_m_i: [Se3::IDENTITY; MAX_DOF],
            o_m_i: [Se3::IDENTITY; MAX_DOF],
            o_m_tip: Se3::IDENTITY,
            v: [Motion::ZERO; MAX_DOF],
            a: [Motion::ZERO; MAX_DOF],
            w: [Motion::ZERO; MAX_DOF],
            f: [Force::ZERO; MAX_DOF],
            fcrb: [Force::ZERO; MAX_DOF],
            ia: [Mat6::ZERO; MAX_DOF],
            u_vec: [Force::ZERO; MAX_DOF],
            d_inv: [0.0; MAX_DOF],
            u: [0.0; MAX_DOF],
            tau: VecN::zeros(),
            g: VecN::zeros(),
            ddq: VecN::zeros(),
            m: MatN::zeros(),
            c: MatN::zeros(),
            j: Mat6N::zeros(),
            dj: Mat6N::zeros(),
            dj_dq: SVector::zeros(),
            y: Box::new(MatY::zeros()),
            phi: [[Force::ZERO; 10]; MAX_DOF],
        }
    }
}
