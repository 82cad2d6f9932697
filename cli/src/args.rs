//! Command-line options every role shares (and the launcher forwards), and how they
//! override the scenario.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use hilo_wire::session::validate_session_name;
use shared::error::{HiloError, Result};
use shared::scenario::Scenario;

/// How a process waits for its peer's message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum WaitMode {
    /// Busy-poll: lowest latency, takes a whole core (pin the roles: `--pin`).
    Spin,
    /// Block on an iceoryx2 event (≈ 20–90 µs wake-up on a VM), leaves the core free.
    Event,
    /// The default: spin for a bounded, adaptive budget after publishing, then block
    /// on the event; a paced controller sleeps until shortly before the next state is
    /// due, then spins (rule: shared/src/wait.rs).
    #[default]
    Hybrid,
}

/// `--spin-budget-us` when not given: the cap of the hybrid wait's spin, µs.
pub const DEFAULT_SPIN_BUDGET_US: f64 = 50.0;
/// `--wake-budget-us` when not given, as a fraction of the period: what the paced
/// hybrid wait may spend spinning before each tick (plant) or state (controller), on
/// average. 2.5 % of a core each leaves room under 10 % for the answer spin, the
/// physics or law, the system calls and the monitor tap (docs/performance.md).
pub const DEFAULT_WAKE_BUDGET_FRACTION: f64 = 0.025;

impl WaitMode {
    pub fn as_str(&self) -> &'static str {
        match self {
            WaitMode::Spin => "spin",
            WaitMode::Event => "event",
            WaitMode::Hybrid => "hybrid",
        }
    }
}

#[derive(Args, Clone, Debug, Default)]
pub struct CommonArgs {
    /// Scenario file (TOML). Default: the built-in `fl-pd` scenario.
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    /// Session name: loops in different sessions never see each other.
    #[arg(long, default_value = "default")]
    pub session: String,
    /// Override the scenario's run length, s.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Override the scenario's loop rate, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// No pacing: the plant waits for every torque (deterministic, as fast as possible).
    #[arg(long)]
    pub lockstep: bool,
    /// How to wait for the peer's message.
    #[arg(long, value_enum, default_value_t = WaitMode::Hybrid)]
    pub wait: WaitMode,
    /// Hybrid wait: spin at most this long before blocking, µs (adapts below it).
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    pub spin_budget_us: Option<f64>,
    /// Hybrid wait, paced: the mean spin before each tick (plant) or state
    /// (controller) the wake-up margin may cost, µs (default: 2.5 % of the period).
    #[arg(long, value_name = "US", allow_negative_numbers = true)]
    pub wake_budget_us: Option<f64>,
    /// Pin this process to CPU N.
    #[arg(long, value_name = "N")]
    pub cpu: Option<usize>,
    /// Run with SCHED_FIFO at this priority (1–99) where permitted.
    #[arg(long, value_name = "PRIO")]
    pub fifo: Option<i32>,
    /// Lock memory (mlockall) so the loop never page-faults.
    #[arg(long)]
    pub mlock: bool,
    /// Write this process's final report (JSON) here.
    #[arg(long, value_name = "PATH")]
    pub report: Option<PathBuf>,
}

impl CommonArgs {
    /// Validate the options and load the scenario with the overrides applied.
    pub fn load_scenario(&self) -> Result<Scenario> {
        validate_session_name(&self.session)?;
        let mut s = Scenario::load(self.scenario.as_deref())?;
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(HiloError::Usage(format!(
                    "--duration {d}: must be a number of seconds > 0"
                )));
            }
            s.run.duration_s = d;
        }
        if let Some(r) = self.rate {
            if !(r.is_finite() && r > 0.0 && r <= 100_000.0) {
                return Err(HiloError::Usage(format!(
                    "--rate {r}: must be > 0 and ≤ 100000 Hz"
                )));
            }
            s.run.rate_hz = r;
        }
        if self.lockstep {
            s.run.lockstep = true;
        }
        self.spin_budget_ns()?;
        self.wake_budget_ns(s.run.period_ns())?;
        Ok(s)
    }

    /// The paced hybrid wait's spin budget per wake-up, ns (`--wake-budget-us`, else
    /// [`DEFAULT_WAKE_BUDGET_FRACTION`] of `period_ns`).
    pub fn wake_budget_ns(&self, period_ns: u64) -> Result<u64> {
        match self.wake_budget_us {
            None => Ok((period_ns as f64 * DEFAULT_WAKE_BUDGET_FRACTION) as u64),
            Some(us) if us.is_finite() && (0.0..=1_000_000.0).contains(&us) => {
                Ok((us * 1e3) as u64)
            }
            Some(us) => Err(HiloError::Usage(format!(
                "--wake-budget-us {us}: must be ≥ 0 and ≤ 1000000"
            ))),
        }
    }

    /// The hybrid wait's spin cap, ns (`--spin-budget-us`, else the default).
    pub fn spin_budget_ns(&self) -> Result<u64> {
        let us = self.spin_budget_us.unwrap_or(DEFAULT_SPIN_BUDGET_US);
        if !(us.is_finite() && (0.0..=1_000_000.0).contains(&us)) {
            return Err(HiloError::Usage(format!(
                "--spin-budget-us {us}: must be ≥ 0 and ≤ 1000000"
            )));
        }
        Ok((us * 1e3) as u64)
    }

    /// The options as arguments again (the launcher forwards them to each role).
    pub fn to_args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(p) = &self.scenario {
            a.push(p.display().to_string());
        }
        a.push(format!("--session={}", self.session));
        if let Some(d) = self.duration {
            a.push(format!("--duration={d}"));
        }
        if let Some(r) = self.rate {
            a.push(format!("--rate={r}"));
        }
        if self.lockstep {
            a.push("--lockstep".into());
        }
        a.push(format!("--wait={}", self.wait.as_str()));
        if let Some(b) = self.spin_budget_us {
            a.push(format!("--spin-budget-us={b}"));
        }
        if let Some(b) = self.wake_budget_us {
            a.push(format!("--wake-budget-us={b}"));
        }
        if self.mlock {
            a.push("--mlock".into());
        }
        a
    }
}
