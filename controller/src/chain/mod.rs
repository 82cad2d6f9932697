//! Laws for any serial chain of n ≤ 16 joints, on the generic rigid-body algorithms
//! of `hilo_model::rbd` (a URDF robot): joint space (fl-pd, adaptive-joint) and the
//! adaptive task-space law on the tip position. The seed robots keep their
//! closed-form, statically dispatched laws (`crate::fl_pd`, `crate::adaptive_joint`,
//! on `Vec4`): these are separate implementations of the same formulas, so the 4-DOF
//! numbers do not change and the closed forms keep their speed.
//!
//! Every law owns its `rbd::Data` and fixed-capacity arrays: after `new` (configure
//! time) `start` and `update` never allocate (controller/tests/no_alloc.rs).

pub mod adaptive_joint;
pub mod adaptive_task;
pub mod fl_pd;
pub mod impedance;
pub mod task_trajectory;
pub mod trajectory;

pub use adaptive_joint::AdaptiveJointN;
pub use adaptive_task::AdaptiveTaskChain;
pub use fl_pd::FlPdN;
pub use impedance::{ChainImpedanceForm, ImpedanceN};
pub use task_trajectory::ChainTaskTrajectory;
pub use trajectory::ChainTrajectory;

use hilo_model::rbd::{Model, MAX_DOF};

use crate::law::{ControlError, Tunable};

/// Per-joint values of a chain (the leading n entries are used).
pub type Jv = [f64; MAX_DOF];

/// What an n-joint law sees each cycle.
#[derive(Clone, Copy, Debug)]
pub struct ChainInput {
    pub t: f64,
    pub n: usize,
    pub q: Jv,
    pub qd: Jv,
    pub f_ext: [f64; 3],
}

impl ChainInput {
    /// A state of `q.len()` joints.
    pub fn new(t: f64, q: &[f64], qd: &[f64], f_ext: [f64; 3]) -> ChainInput {
        let mut x = ChainInput {
            t,
            n: q.len(),
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            f_ext,
        };
        x.q[..q.len()].copy_from_slice(q);
        x.qd[..qd.len()].copy_from_slice(qd);
        x
    }
    pub fn q(&self) -> &[f64] {
        &self.q[..self.n]
    }
    pub fn qd(&self) -> &[f64] {
        &self.qd[..self.n]
    }
    /// `Err(NonFiniteInput)` unless every number is finite.
    #[inline]
    pub fn check(&self) -> Result<(), ControlError> {
        let ok = self.t.is_finite()
            && self.q().iter().all(|v| v.is_finite())
            && self.qd().iter().all(|v| v.is_finite())
            && self.f_ext.iter().all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(ControlError::NonFiniteInput)
        }
    }
}

/// What an n-joint law commands: τ (leading n entries) and the references it aims at,
/// as [`crate::law::Command`]: a reference the law does not have is `None` (a
/// task-space law has no joint reference, a joint-space law no tip target of its own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainCommand {
    pub tau: Jv,
    /// The joint reference q_d (leading n entries).
    pub q_des: Option<Jv>,
    /// The tip target x_d in the root frame.
    pub x_des: Option<[f64; 3]>,
}

impl Default for ChainCommand {
    fn default() -> Self {
        ChainCommand {
            tau: [0.0; MAX_DOF],
            q_des: None,
            x_des: None,
        }
    }
}

/// The lifecycle of [`crate::law::ControlLaw`] for a chain of n joints: configured
/// (and allocated) in `new`, `start` on each plant run, `update` once per cycle.
pub trait ChainLaw {
    /// Name as in scenario files (`fl-pd`, `adaptive-joint`).
    fn name(&self) -> &'static str;
    /// The chain the law controls.
    fn model(&self) -> &Model;
    /// A new run begins: forget the last run (estimates back to Θ̂(0)).
    fn start(&mut self, initial: &ChainInput);
    /// This cycle's command. Bad input gives an error and leaves the state unchanged.
    fn update(&mut self, input: &ChainInput, period: f64) -> Result<&ChainCommand, ControlError>;
    /// A reference model's position after the last update (impedance), as
    /// `ControlLaw::reference_model_position`.
    fn reference_model_position(&self) -> Option<[f64; 3]> {
        None
    }
    /// Current Θ̂ (empty for non-adaptive laws).
    fn theta_hat(&self) -> &[f64] {
        &[]
    }
    /// ‖dΘ̂/dt‖ of the last update.
    fn theta_hat_dot_norm(&self) -> f64 {
        0.0
    }
    /// `½ sᵀM(q)s + ½ Θ̃ᵀΓ⁻¹Θ̃` at the last update (adaptive laws); `&mut` because M
    /// is evaluated in the law's own workspace. Not on the hot path.
    fn lyapunov(&mut self, _theta: &[f64]) -> Option<f64> {
        None
    }
    /// Γ's largest entry (0 for non-adaptive laws).
    fn gamma_max(&self) -> f64 {
        0.0
    }
    /// The parameters `hilo param set` may change, as for `ControlLaw::tunables`
    /// (same names and ranges as the 4-DOF law of the same kind). None by default.
    fn tunables(&self) -> &'static [Tunable] {
        &[]
    }
    /// The current value of tunable `i`.
    fn param(&self, _i: usize) -> f64 {
        f64::NAN
    }
    /// Set tunable `i` to `v` (in range, finite), between two cycles only.
    fn set_param(&mut self, _i: usize, _v: f64) {}
}

/// A per-joint gain as one tunable value: the common value of the leading `n`
/// entries, NaN ("per joint") when they differ.
pub(crate) fn uniform_n(v: &[f64]) -> f64 {
    match v.first() {
        Some(&x0) if v.iter().all(|x| *x == x0) => x0,
        _ => f64::NAN,
    }
}

/// `Err(NonFiniteOutput)` unless the leading `n` entries are finite.
#[inline]
pub(crate) fn finite_n(v: &[f64]) -> Result<(), ControlError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFiniteOutput)
    }
}

/// Per-joint gains from the scenario's (sized) lists.
pub(crate) fn gains(xs: &[f64]) -> Jv {
    let mut g = [0.0; MAX_DOF];
    g[..xs.len()].copy_from_slice(xs);
    g
}
