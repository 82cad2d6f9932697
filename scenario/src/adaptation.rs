//! Γ and Θ̂(0) of the adaptive laws (seed 001 eqs. 3 and 9): given in the file as one
//! number or one per parameter, sized for the robot once its parameter count is known.

use crate::check::Check;
use crate::values::Values;
use hilo_model::error::ConfigError;

/// Where the adaptive estimate Θ̂ starts.
#[derive(Clone, Debug, PartialEq)]
pub enum ThetaHat0 {
    /// Θ̂(0) = fraction · Θ (the seed uses 0.9).
    Fraction(f64),
    /// Explicit values, one per entry of Θ.
    Values(Vec<f64>),
}

/// Adaptation law gains and initial estimate (adaptive controllers).
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptationConfig {
    /// Diagonal of Γ, one entry per parameter (all ≥ 0; 0 = adaptation off).
    pub gamma: Vec<f64>,
    pub theta_hat0: ThetaHat0,
}

impl Default for AdaptationConfig {
    /// Placeholder until [`AdaptationFields::resolve`] sizes it for the robot.
    fn default() -> Self {
        AdaptationConfig {
            gamma: Vec::new(),
            theta_hat0: ThetaHat0::Fraction(SEED_THETA_HAT0_FRACTION),
        }
    }
}

/// Θ̂(0) = 90 % of Θ, as in the seed's experiments.
pub const SEED_THETA_HAT0_FRACTION: f64 = 0.9;

/// The adaptation keys of an adaptive law's `[controller]` table, as written.
pub(crate) struct AdaptationFields<'a> {
    pub gamma: Option<&'a Values>,
    pub theta_hat0: Option<&'a Values>,
    pub theta_hat0_fraction: Option<f64>,
}

impl AdaptationFields<'_> {
    pub fn resolve(&self, n: usize, c: &Check) -> Result<AdaptationConfig, ConfigError> {
        let gamma = sized(
            self.gamma.unwrap_or(&Values::All(1.0)),
            n,
            "controller.gamma",
            c,
        )?;
        // Γ = 0 (adaptation off) is allowed: the degraded-law check of an adaptive
        // scenario. Γ < 0 makes the estimate run away.
        c.gains_non_negative("controller.gamma", &gamma)?;
        let theta_hat0 = match (self.theta_hat0, self.theta_hat0_fraction) {
            (Some(_), Some(_)) => {
                return Err(c.err(
                    "controller.theta_hat0",
                    "give either theta_hat0 or theta_hat0_fraction, not both",
                ))
            }
            (Some(v), None) => {
                let v = sized(v, n, "controller.theta_hat0", c)?;
                c.all_finite("controller.theta_hat0", &v)?;
                ThetaHat0::Values(v)
            }
            (None, f) => {
                let f = f.unwrap_or(SEED_THETA_HAT0_FRACTION);
                c.non_negative("controller.theta_hat0_fraction", f)?;
                ThetaHat0::Fraction(f)
            }
        };
        Ok(AdaptationConfig { gamma, theta_hat0 })
    }
}

fn sized(v: &Values, n: usize, field: &str, c: &Check) -> Result<Vec<f64>, ConfigError> {
    v.for_n(n).ok_or_else(|| {
        c.err(
            field,
            format!(
                "expected {n} values (one per parameter), found {}",
                v.as_slice().len()
            ),
        )
    })
}
