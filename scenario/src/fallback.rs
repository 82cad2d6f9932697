//! `[fallback]`: what the plant applies when no valid torque arrives in time.

use serde::Deserialize;

use crate::check::{Check, Checked};
use crate::values::Joints;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SafeTorque {
    /// Gravity compensation plus joint damping.
    #[default]
    GravityDamping,
    /// Zero torque.
    Zero,
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FallbackConfig {
    /// Hold the last good torque for at most this many cycles, then the safe torque.
    pub hold_cycles: u64,
    pub safe: SafeTorque,
    /// Joint damping of the safe torque, N·m·s/rad (one number or one per joint).
    pub damping: Joints,
    /// Per-joint |τ| limit, N·m; a larger torque is rejected. A URDF robot's effort
    /// limits apply as well (the smaller of the two).
    pub torque_limit: Joints,
}

impl Default for FallbackConfig {
    fn default() -> Self {
        FallbackConfig {
            hold_cycles: 5,
            safe: SafeTorque::GravityDamping,
            damping: Joints::all(2.0),
            torque_limit: Joints::all(10_000.0),
        }
    }
}

impl FallbackConfig {
    /// Fix the per-joint lists to the robot's `n` joints.
    pub fn size_for(&mut self, n: usize, c: &Check) -> Checked {
        self.damping.size_for(n, "fallback.damping", c)?;
        self.torque_limit.size_for(n, "fallback.torque_limit", c)
    }

    pub fn validate(&self, c: &Check) -> Checked {
        c.all_non_negative("fallback.damping", self.damping.as_slice())?;
        c.all_positive("fallback.torque_limit", self.torque_limit.as_slice())
    }
}
