//! Reading and changing the law's settings between cycles (the loop's adapter,
//! `crate::chain::adaptive_task`): the gains `hilo param set` tunes, Γ, and Θ̂̇ for
//! telemetry. Nothing here runs inside `update`.

use super::AdaptiveTaskN;
use crate::subtask_n::SubTaskGains;

impl AdaptiveTaskN {
    /// K (n entries).
    pub fn ks(&self) -> &[f64] {
        &self.ks[..self.n]
    }
    /// One K for every joint.
    pub fn set_ks_all(&mut self, k: f64) {
        self.ks[..self.n].fill(k);
    }
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
    pub fn set_lambda(&mut self, lambda: f64) {
        self.lambda = lambda;
    }
    pub fn kx(&self) -> f64 {
        self.kx
    }
    pub fn set_kx(&mut self, kx: f64) {
        self.kx = kx;
    }
    /// Γ (10n entries).
    pub fn gamma(&self) -> &[f64] {
        &self.gamma[..10 * self.n]
    }
    /// Γ as `scale · gamma0` (`gamma0`: 10n entries).
    pub fn set_gamma_scaled(&mut self, gamma0: &[f64], scale: f64) {
        for (g, g0) in self.gamma[..10 * self.n].iter_mut().zip(gamma0) {
            *g = scale * g0;
        }
    }
    pub fn subtask(&self) -> SubTaskGains {
        self.subtask
    }
    pub fn set_subtask(&mut self, gains: SubTaskGains) {
        self.subtask = gains;
    }
    /// Θ̂̇ of the last committed update (10n entries).
    pub fn theta_hat_rate(&self) -> &[f64] {
        &self.rate[..10 * self.n]
    }
}
