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

/// Why a law produced no torque this cycle. The live loop then publishes nothing, so
/// the plant's fallback policy (docs/design.md §6) takes over for that cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlError {
    /// t, q, q̇ or f_ext contained NaN or ±∞.
    NonFiniteInput,
    /// The computation overflowed (the law's state is left as it was).
    NonFiniteOutput,
    /// The task Jacobian lost rank (J Jᵀ not invertible): no pseudo-inverse.
    Singular,
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ControlError::NonFiniteInput => "non-finite input (NaN or Inf in t, q, q̇ or f_ext)",
            ControlError::NonFiniteOutput => "non-finite torque or estimate rate",
            ControlError::Singular => "task Jacobian singular (J Jᵀ not invertible)",
        })
    }
}

impl std::error::Error for ControlError {}

impl LawInput {
    /// `Err(NonFiniteInput)` unless every number is finite.
    #[inline]
    pub fn check(&self) -> Result<(), ControlError> {
        let ok = self.t.is_finite()
            && self.q.iter().all(|v| v.is_finite())
            && self.qd.iter().all(|v| v.is_finite())
            && self.f_ext.iter().all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(ControlError::NonFiniteInput)
        }
    }
}

/// `Err(NonFiniteOutput)` unless τ is finite.
#[inline]
pub fn finite(tau: Vec4) -> Result<Vec4, ControlError> {
    if tau.iter().all(|v| v.is_finite()) {
        Ok(tau)
    } else {
        Err(ControlError::NonFiniteOutput)
    }
}

/// A control law: configured (and all memory allocated) before the loop starts;
/// `update` is bounded, allocation-free, never blocks and never panics: bad input
/// gives an error, and the law's state is then left unchanged.
pub trait ControlLaw {
    /// Name as in scenario files (`fl-pd`, …).
    fn name(&self) -> &'static str;
    /// Compute τ for this cycle.
    fn update(&mut self, input: &LawInput) -> Result<Vec4, ControlError>;
    /// Desired joint position of the last update (task-space laws, which have none,
    /// return the measured q, so their joint error reads 0).
    fn q_des(&self) -> Vec4;
    /// Task-space reference of the last update, for task-space laws: x_d (tracking)
    /// or X_eq (impedance regulation). `None` for joint-space laws (the task error is
    /// then measured against h(q_d)).
    fn x_des(&self) -> Option<[f64; 3]> {
        None
    }
    /// Current parameter estimate Θ̂ (empty slice for non-adaptive laws).
    fn theta_hat(&self) -> &[f64] {
        &[]
    }
    /// ‖dΘ̂/dt‖ of the last update.
    fn theta_hat_dot_norm(&self) -> f64 {
        0.0
    }
}
