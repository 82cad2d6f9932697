//! The interface every control law implements.

use hilo_model::model::Vec4;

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

/// One tunable parameter as a law declares it (`hilo param list` shows it). Its
/// default is the value the law was configured with (scenario or command line),
/// read once before the loop starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tunable {
    /// As `hilo param set` names it (`kp`); at most 23 bytes.
    pub name: &'static str,
    /// SI unit, `1` for a pure number; at most 15 bytes.
    pub unit: &'static str,
    /// Accepted values, inclusive: a change outside is refused.
    pub min: f64,
    pub max: f64,
}

/// `gamma_scale`, shared by the adaptive laws: Γ = scale · Γ(scenario).
pub const GAMMA_SCALE: Tunable = Tunable {
    name: "gamma_scale",
    unit: "1",
    min: 0.0,
    max: 100.0,
};

/// `ks`: the s-loop damping K of the task-space laws (`−K s`), every joint.
pub const KS: Tunable = Tunable {
    name: "ks",
    unit: "N·m·s/rad",
    min: 0.0,
    max: 1e4,
};

/// `lambda`: the task-space laws' λ (error decay rate, 1/s).
pub const LAMBDA: Tunable = Tunable {
    name: "lambda",
    unit: "1/s",
    min: 0.0,
    max: 1e3,
};

/// A gain given per joint, as one tunable value: the common value if every joint has
/// it, NaN ("per joint", shown as such) otherwise. Setting it sets every joint.
#[inline]
pub fn uniform(v: &Vec4) -> f64 {
    if v.iter().all(|x| *x == v[0]) {
        v[0]
    } else {
        f64::NAN
    }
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
    /// Position X_m of the law's reference model after the last update (the
    /// impedance law's eq. 10 state: the trajectory its tip is made to follow); `None`
    /// for laws without one. Published as telemetry `x_m` (NaN when `None`).
    fn reference_model_position(&self) -> Option<[f64; 3]> {
        None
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
    /// The parameters `hilo param set` may change while the loop runs, in a fixed
    /// order (indices below refer to it). None by default.
    fn tunables(&self) -> &'static [Tunable] {
        &[]
    }
    /// The current value of tunable `i`.
    fn param(&self, _i: usize) -> f64 {
        f64::NAN
    }
    /// Set tunable `i` to `v`. Called between two cycles only (never inside
    /// `update`), with `i` in range and `v` finite and within the declared range;
    /// bounded and allocation-free like `update`. The value holds across plant runs
    /// (`start` does not reset it).
    fn set_param(&mut self, _i: usize, _v: f64) {}
}
