//! `[fallback]`: what the plant applies when no valid torque arrives in time.

use serde::Deserialize;

use crate::check::{Check, Checked};
use crate::values::per_joint;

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
    #[serde(deserialize_with = "per_joint")]
    pub damping: [f64; 4],
    /// Per-joint |τ| limit, N·m; a larger torque is rejected.
    #[serde(deserialize_with = "per_joint")]
    pub torque_limit: [f64; 4],
}

impl Default for FallbackConfig {
    fn default() -> Self {
        FallbackConfig {
            hold_cycles: 5,
            safe: SafeTorque::GravityDamping,
            damping: [2.0; 4],
            torque_limit: [10_000.0; 4],
        }
    }
}

impl FallbackConfig {
    pub fn validate(&self, c: &Check) -> Checked {
        c.all_non_negative("fallback.damping", &self.damping)?;
        c.all_positive("fallback.torque_limit", &self.torque_limit)
    }
}
