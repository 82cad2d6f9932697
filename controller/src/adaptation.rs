//! The parameter estimate Θ̂ and its update law `Θ̂̇ = ±Γ Yᵀ s` (seed 001 eqs. 3, 9),
//! integrated by explicit Euler with the period measured from the states' `t_sim`
//! (so a skipped state integrates over the real gap, not a nominal period).

use hilo_model::model::{RobotModel, Vec4};
use nalgebra::SVector;
use shared::scenario::{AdaptationConfig, ThetaHat0};

use nalgebra::SMatrix;

/// Longest step the estimate integrates over at once; a longer gap (a new plant run,
/// a paused loop) restarts the integration instead of jumping.
pub(crate) const MAX_STEP_S: f64 = 0.1;

#[derive(Clone, Debug)]
pub struct Estimate<const NP: usize> {
    theta_hat: SVector<f64, NP>,
    /// Θ̂(0) as configured: where `reset` puts the estimate back.
    initial: SVector<f64, NP>,
    gamma: SVector<f64, NP>,
    /// Γ as configured; `gamma` is it times the tunable `gamma_scale`.
    gamma_configured: SVector<f64, NP>,
    gamma_scale: f64,
    /// Θ̂̇ of the last committed update (integrated at the next one).
    rate: SVector<f64, NP>,
    t_prev: Option<f64>,
}

impl<const NP: usize> Estimate<NP> {
    /// Θ̂(0) from the configuration (fraction of the true Θ, or explicit values).
    pub fn new<R: RobotModel<TD, NP>, const TD: usize>(model: &R, cfg: &AdaptationConfig) -> Self {
        let theta = model.theta();
        let theta_hat = match &cfg.theta_hat0 {
            ThetaHat0::Fraction(f) => theta * *f,
            ThetaHat0::Values(v) => SVector::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0)),
        };
        let gamma = SVector::from_fn(|i, _| cfg.gamma.get(i).copied().unwrap_or(1.0));
        Estimate {
            theta_hat,
            initial: theta_hat,
            gamma,
            gamma_configured: gamma,
            gamma_scale: 1.0,
            rate: SVector::zeros(),
            t_prev: None,
        }
    }

    /// A new run: Θ̂ back to Θ̂(0), nothing left to integrate.
    #[inline]
    pub fn reset(&mut self) {
        self.theta_hat = self.initial;
        self.rate = SVector::zeros();
        self.t_prev = None;
    }

    /// `½ Θ̃ᵀΓ⁻¹Θ̃` with Θ̃ = Θ̂ − Θ. Entries with Γᵢ = 0 are left out: their Θ̃ᵢ never
    /// changes, so they add a constant, and 1/Γᵢ is infinite. `None` if `theta` is not
    /// NP long.
    pub fn lyapunov_term(&self, theta: &[f64]) -> Option<f64> {
        (theta.len() == NP).then(|| {
            let mut v = 0.0;
            for ((g, th), t) in self.gamma.iter().zip(self.theta_hat.iter()).zip(theta) {
                if *g > 0.0 {
                    v += 0.5 * (th - t) * (th - t) / g;
                }
            }
            v
        })
    }

    /// Γ = scale · Γ as configured (the tunable `gamma_scale`; Θ̂ is kept, only its
    /// rate from the next cycle on changes).
    pub fn set_gamma_scale(&mut self, scale: f64) {
        self.gamma_scale = scale;
        self.gamma = self.gamma_configured * scale;
    }
    pub fn gamma_scale(&self) -> f64 {
        self.gamma_scale
    }

    /// Γ's largest entry (the Θ̃ bound implied by V uses it).
    pub fn gamma_max(&self) -> f64 {
        self.gamma.iter().fold(0.0f64, |m, g| m.max(*g))
    }

    /// Θ̂ advanced to time `t` by one Euler step (not committed).
    #[inline]
    pub fn predict(&self, t: f64) -> SVector<f64, NP> {
        match self.t_prev {
            Some(tp) if t > tp && t - tp <= MAX_STEP_S => self.theta_hat + self.rate * (t - tp),
            _ => self.theta_hat,
        }
    }

    /// `sign · Γ Yᵀ s`.
    #[inline]
    pub fn rate_of(&self, y: &SMatrix<f64, 4, NP>, s: &Vec4, sign: f64) -> SVector<f64, NP> {
        (y.transpose() * s).component_mul(&self.gamma) * sign
    }

    /// Accept this cycle's Θ̂ and Θ̂̇ (only once everything came out finite).
    #[inline]
    pub fn commit(&mut self, t: f64, theta_hat: SVector<f64, NP>, rate: SVector<f64, NP>) {
        self.theta_hat = theta_hat;
        self.rate = rate;
        self.t_prev = Some(t);
    }

    pub fn theta_hat(&self) -> &SVector<f64, NP> {
        &self.theta_hat
    }
    pub fn rate(&self) -> &SVector<f64, NP> {
        &self.rate
    }
}

/// True if every entry is finite.
#[inline]
pub fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}
