//! `[run]`: how the loop runs (rate, length, integration, pacing) and what the launcher
//! does around it.

use serde::Deserialize;

use crate::check::{Check, Checked};

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Loop rate, Hz (> 0, ≤ 100 kHz).
    pub rate_hz: f64,
    /// Run length, s (> 0).
    pub duration_s: f64,
    /// RK4 sub-steps per control period (1..=1000).
    pub substeps: u32,
    /// No pacing: the plant waits for each torque (deterministic).
    pub lockstep: bool,
    /// Torque deadline as a fraction of the period (0 < D/T ≤ 1; default ½).
    pub deadline_fraction: f64,
    /// Cap of the wake-up margin, µs: a paced plant stops sleeping at most this long
    /// before each tick and spins to it; below the cap the margin follows this machine's
    /// measured sleep overshoot (shared/src/wait.rs). The paced hybrid controller's
    /// pre-wake margin has the same cap.
    pub spin_margin_us: f64,
    /// Manipulability experiment: `hilo run` runs the loop again with Ψ = 0 and
    /// reports both means (a launcher instruction, not a controller setting).
    pub compare_without_subtask: bool,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            rate_hz: 1000.0,
            duration_s: 10.0,
            substeps: 1,
            lockstep: false,
            deadline_fraction: 0.5,
            spin_margin_us: 500.0,
            compare_without_subtask: false,
        }
    }
}

/// Above this the plant's pacing (sleep, then spin) cannot keep up.
pub const MAX_RATE_HZ: f64 = 100_000.0;

impl RunConfig {
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }
    pub fn cycles(&self) -> u64 {
        (self.duration_s * self.rate_hz).round() as u64
    }

    pub fn validate(&self, c: &Check) -> Checked {
        c.positive("run.rate_hz", self.rate_hz)?;
        if self.rate_hz > MAX_RATE_HZ {
            return Err(c.err(
                "run.rate_hz",
                format!("{} Hz is above the supported 100 kHz", self.rate_hz),
            ));
        }
        c.positive("run.duration_s", self.duration_s)?;
        if !(1..=1000).contains(&self.substeps) {
            return Err(c.err(
                "run.substeps",
                format!("must be 1..=1000, got {}", self.substeps),
            ));
        }
        c.positive("run.deadline_fraction", self.deadline_fraction)?;
        if self.deadline_fraction > 1.0 {
            return Err(c.err(
                "run.deadline_fraction",
                format!("must be in (0, 1], got {}", self.deadline_fraction),
            ));
        }
        c.non_negative("run.spin_margin_us", self.spin_margin_us)
    }
}
