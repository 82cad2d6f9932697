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
    /// q or q̇ does not have the model's number of joints (the slice-based n-joint laws).
    WrongLength,
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ControlError::NonFiniteInput => "non-finite input (NaN or Inf in t, q, q̇ or f_ext)",
            ControlError::NonFiniteOutput => "non-finite torque or estimate rate",
            ControlError::Singular => "task Jacobian singular (J Jᵀ not invertible)",
            ControlError::WrongLength => "q or q̇ length differs from the model's joint count",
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

/// What a law commands for one cycle: the torque, and the references it aims at.
///
/// A reference the law does not have is `None`, never a stand-in value: task-space
/// laws have no joint reference (`q_des: None`), joint-space laws no task reference of
/// their own (`x_des: None`; the task error is then measured against h(q_d)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    pub tau: Vec4,
    pub q_des: Option<Vec4>,
    pub x_des: Option<[f64; 3]>,
}

/// A control law, after ros2_control's controller lifecycle: configured (and all
/// memory allocated) before the loop starts; `start` on every new plant run (what
/// ros2_control calls `on_activate`); then `update` once per cycle. `start` and
/// `update` are bounded, allocation-free, never block and never panic: bad input
/// gives an error, and the law's state is then left unchanged.
pub trait ControlLaw {
    /// Name as in scenario files (`fl-pd`, …).
    fn name(&self) -> &'static str;
    /// A new run begins at `initial`: forget everything the last run left behind
    /// (reference-model state, integrators, filtered signals); adaptive estimates
    /// return to their configured Θ̂(0) (which `--resume` sets to the last published
    /// estimate before the law is built).
    fn start(&mut self, initial: &LawInput);
    /// Compute this cycle's command. `period` is the nominal control period (s); the
    /// laws integrate over the measured gap between states' `t`, which equals it
    /// unless a state was skipped.
    fn update(&mut self, input: &LawInput, period: f64) -> Result<Command, ControlError>;
    /// Current parameter estimate Θ̂ (empty slice for non-adaptive laws).
    fn theta_hat(&self) -> &[f64] {
        &[]
    }
    /// ‖dΘ̂/dt‖ of the last update.
    fn theta_hat_dot_norm(&self) -> f64 {
        0.0
    }
    /// The law's Lyapunov function at its last update, given the true parameters Θ
    /// (which only the caller knows): adaptive laws return
    /// `½ sᵀM(q)s + ½ Θ̃ᵀΓ⁻¹Θ̃` (+ their task term). `None` for laws without one, or
    /// before the first update. Not on the hot path: called after the torque is out.
    fn lyapunov(&self, _theta: &[f64]) -> Option<f64> {
        None
    }
    /// Γ's largest entry (0 for non-adaptive laws): `½ Θ̃ᵀΓ⁻¹Θ̃ ≤ V` then bounds
    /// `‖Θ̃‖ ≤ √(2 Γ_max V)`.
    fn gamma_max(&self) -> f64 {
        0.0
    }
}
