//! Null-space sub-tasks for an n-joint arm on a 3-D position task: `Ψ = k_w ∇w −
//! k_l ∇H` with `(Ψ, Ψ̇)` analytic, for the law in [`crate::adaptive_task_n`].
//!
//! - Manipulability `w = √det(J_pJ_pᵀ)`: `∇w` and `d/dt ∇w` from the kinematic Hessian
//!   (`hilo_model::rbd::hessian`), `+k_w ∇w` because `q̇_r ∋ NΨ` gives `ẇ ∋ ∇wᵀNΨ ≥ 0`.
//! - Joint-range cost (Liégeois' distance from the middle of the range):
//!   `H(q) = 1/(2n) Σᵢ ((qᵢ − q̄ᵢ)/(q_max,ᵢ − q_min,ᵢ))²`, `∂H/∂qᵢ = (qᵢ − q̄ᵢ)/(n Δᵢ²)`,
//!   `d/dt ∂H/∂qᵢ = q̇ᵢ/(n Δᵢ²)`; joints without finite limits (URDF `continuous`) are
//!   left out of the sum. `−k_l ∇H` pushes towards mid-range.

use hilo_model::rbd::{Model, MAX_DOF};

/// Which sub-tasks run, and their gains (0 = off).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubTaskGains {
    /// k_w (1/s per m² of w).
    pub manipulability: f64,
    /// k_l.
    pub joint_limits: f64,
}

/// The joint-range cost of the model's URDF limits: mid-range q̄ and `1/(n Δᵢ²)`
/// (0 for unlimited joints).
#[derive(Clone, Copy, Debug)]
pub struct JointRangeCost {
    n: usize,
    mid: [f64; MAX_DOF],
    weight: [f64; MAX_DOF],
}

impl JointRangeCost {
    pub fn new(model: &Model) -> Self {
        let n = model.nv();
        let (mut mid, mut weight) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for (i, j) in model.joints.iter().enumerate().take(MAX_DOF) {
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            if lo.is_finite() && hi.is_finite() && hi > lo {
                mid[i] = 0.5 * (lo + hi);
                weight[i] = 1.0 / (n as f64 * (hi - lo) * (hi - lo));
            }
        }
        JointRangeCost { n, mid, weight }
    }

    /// `H(q)`.
    pub fn cost(&self, q: &[f64]) -> f64 {
        (0..self.n)
            .map(|i| 0.5 * self.weight[i] * (q[i] - self.mid[i]).powi(2))
            .sum()
    }

    /// Adds `scale ∂H/∂q` to `grad` and `scale d/dt ∂H/∂q` to `grad_dot`.
    #[inline]
    pub fn add_gradient(
        &self,
        q: &[f64],
        qd: &[f64],
        scale: f64,
        grad: &mut [f64],
        grad_dot: &mut [f64],
    ) {
        for i in 0..self.n {
            grad[i] += scale * self.weight[i] * (q[i] - self.mid[i]);
            grad_dot[i] += scale * self.weight[i] * qd[i];
        }
    }
}
