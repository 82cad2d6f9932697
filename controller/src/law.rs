//! The interface every control law implements.

use shared::model::Vec4;

/// What the law sees each cycle.
#[derive(Clone, Copy, Debug)]
pub struct LawInput {
    pub t: f64,
    pub q: Vec4,
    pub qd: Vec4,
    /// Measured external end-effector force (x, y, z).
    pub f_ext: [f64; 3],
}

/// A control law: configured (and all memory allocated) before the loop starts;
/// `update` is bounded, allocation-free and never blocks.
pub trait ControlLaw {
    /// Name as in scenario files (`fl-pd`, …).
    fn name(&self) -> &'static str;
    /// Compute τ for this cycle.
    fn update(&mut self, input: &LawInput) -> Vec4;
    /// Desired joint position of the last update.
    fn q_des(&self) -> Vec4;
    /// Current parameter estimate Θ̂ (empty slice for non-adaptive laws).
    fn theta_hat(&self) -> &[f64] {
        &[]
    }
    /// ‖dΘ̂/dt‖ of the last update.
    fn theta_hat_dot_norm(&self) -> f64 {
        0.0
    }
}
