//! The plant as safety authority (DESIGN.md §7): a torque that is late, missing,
//! NaN/Inf or beyond the limit never reaches the integrator. Instead the plant holds
//! the last good torque for a bounded number of cycles, then applies the safe torque.

use shared::model::{RobotModel, Vec4};
use shared::scenario::{FallbackConfig, SafeTorque};

/// Why a cycle had no usable controller torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// No torque for this seq by the deadline.
    Missing,
    /// NaN or ±Inf in the torque.
    NonFinite,
    /// |τ_i| beyond the per-joint limit.
    OverLimit,
}

/// Check a controller torque against the policy.
#[inline]
pub fn validate(tau: &[f64; 4], limit: &[f64; 4]) -> Result<Vec4, Fault> {
    let mut out = Vec4::zeros();
    for i in 0..4 {
        if !tau[i].is_finite() {
            return Err(Fault::NonFinite);
        }
        if tau[i].abs() > limit[i] {
            return Err(Fault::OverLimit);
        }
        out[i] = tau[i];
    }
    Ok(out)
}

/// The fallback state machine. Allocation-free; one `apply` per cycle.
#[derive(Clone, Debug)]
pub struct Fallback {
    cfg: FallbackConfig,
    last_good: Vec4,
    have_good: bool,
    /// Consecutive cycles without a good torque (0 = normal operation).
    bad_streak: u64,
}

/// What the plant applies this cycle and how it got there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    pub tau: Vec4,
    /// Not the controller's torque for this cycle.
    pub fallback: bool,
    /// The safe torque (hold time exhausted).
    pub safe_mode: bool,
}

impl Fallback {
    pub fn new(cfg: FallbackConfig) -> Self {
        Fallback {
            cfg,
            last_good: Vec4::zeros(),
            have_good: false,
            bad_streak: 0,
        }
    }

    pub fn limits(&self) -> &[f64; 4] {
        &self.cfg.torque_limit
    }

    pub fn in_fallback(&self) -> bool {
        self.bad_streak > 0
    }

    /// The torque to integrate this cycle, given the controller's torque (already
    /// validated) or the fault that replaced it.
    pub fn apply<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        &mut self,
        input: Result<Vec4, Fault>,
        model: &R,
        q: &Vec4,
        qd: &Vec4,
    ) -> Applied {
        match input {
            Ok(tau) => {
                self.last_good = tau;
                self.have_good = true;
                self.bad_streak = 0;
                Applied {
                    tau,
                    fallback: false,
                    safe_mode: false,
                }
            }
            Err(_) => {
                self.bad_streak += 1;
                if self.have_good && self.bad_streak <= self.cfg.hold_cycles {
                    Applied {
                        tau: self.last_good,
                        fallback: true,
                        safe_mode: false,
                    }
                } else {
                    Applied {
                        tau: self.safe_torque(model, q, qd),
                        fallback: true,
                        safe_mode: true,
                    }
                }
            }
        }
    }

    /// Gravity compensation plus joint damping, or zero — whichever is configured.
    pub fn safe_torque<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        &self,
        model: &R,
        q: &Vec4,
        qd: &Vec4,
    ) -> Vec4 {
        match self.cfg.safe {
            SafeTorque::Zero => Vec4::zeros(),
            SafeTorque::GravityDamping => {
                let d = Vec4::from(self.cfg.damping);
                model.gravity(q) - d.component_mul(qd)
            }
        }
    }
}
