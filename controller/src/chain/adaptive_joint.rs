//! Slotine–Li adaptive joint-space tracking for an n-joint chain, the law of
//! `crate::adaptive_joint` on the generic regressor `Y(q, q̇, q̇_r, q̈_r)` (n × 10n)
//! and Θ̂ ∈ R^{10n} (per body `[m, m c, I]`, the order of `rbd::Model::parameters`):
//!
//! `e = q_d − q`, `q̇_r = q̇_d + Λe`, `q̈_r = q̈_d + Λė`, `s = ė + Λe`, `Λ = K_D⁻¹K_P`,
//! `τ = Y Θ̂ + K_D s`, `Θ̂̇ = Γ Yᵀ s` (explicit Euler over the states' measured `t`).

// Index loops over the leading n joints mirror the subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

use hilo_model::rbd::{self, Data, Model, MAX_DOF, MAX_PARAMS};
use shared::scenario::{AdaptationConfig, ThetaHat0};

use super::{finite_n, gains, uniform_n, ChainCommand, ChainInput, ChainLaw, ChainTrajectory, Jv};
use crate::adaptation::MAX_STEP_S;
use crate::law::{ControlError, Tunable};

type Params = [f64; MAX_PARAMS];

#[derive(Clone, Debug)]
pub struct AdaptiveJointN {
    model: Model,
    data: Data,
    /// 10 n.
    np: usize,
    lambda: Jv,
    kd: Jv,
    trajectory: ChainTrajectory,
    theta_hat: Params,
    initial: Params,
    gamma: Params,
    /// Γ as configured; `gamma = gamma_scale · gamma0` (`hilo param set gamma_scale=…`).
    gamma0: Params,
    gamma_scale: f64,
    /// Θ̂̇ of the last committed update (integrated at the next one).
    rate: Params,
    t_prev: Option<f64>,
    rate_norm: f64,
    /// q and s of the last update (the Lyapunov function is evaluated at them).
    q_last: Jv,
    s_last: Option<Jv>,
    cmd: ChainCommand,
}

impl AdaptiveJointN {
    pub fn new(
        model: Model,
        kp: &[f64],
        kd: &[f64],
        adaptation: &AdaptationConfig,
        trajectory: ChainTrajectory,
    ) -> Self {
        let n = model.nv();
        let np = 10 * n;
        let theta = model.parameters();
        let mut initial = [0.0; MAX_PARAMS];
        for (i, x) in initial[..np].iter_mut().enumerate() {
            *x = match &adaptation.theta_hat0 {
                ThetaHat0::Fraction(f) => theta[i] * f,
                ThetaHat0::Values(v) => v.get(i).copied().unwrap_or(0.0),
            };
        }
        let mut gamma = [0.0; MAX_PARAMS];
        for (i, g) in gamma[..np].iter_mut().enumerate() {
            *g = adaptation.gamma.get(i).copied().unwrap_or(1.0);
        }
        let (kp, kd) = (gains(kp), gains(kd));
        let mut lambda = [0.0; MAX_DOF];
        for i in 0..n {
            lambda[i] = kp[i] / kd[i];
        }
        AdaptiveJointN {
            data: Data::new(&model),
            model,
            np,
            lambda,
            kd,
            trajectory,
            theta_hat: initial,
            initial,
            gamma,
            gamma0: gamma,
            gamma_scale: 1.0,
            rate: [0.0; MAX_PARAMS],
            t_prev: None,
            rate_norm: 0.0,
            q_last: [0.0; MAX_DOF],
            s_last: None,
            cmd: ChainCommand::default(),
        }
    }

    /// Θ̂ advanced to `t` by one Euler step (not committed).
    #[inline]
    fn predict(&self, t: f64) -> Params {
        let mut th = self.theta_hat;
        if let Some(tp) = self.t_prev {
            if t > tp && t - tp <= MAX_STEP_S {
                for (x, r) in th[..self.np].iter_mut().zip(&self.rate[..self.np]) {
                    *x += r * (t - tp);
                }
            }
        }
        th
    }
}

impl ChainLaw for AdaptiveJointN {
    fn name(&self) -> &'static str {
        "adaptive-joint"
    }
    fn model(&self) -> &Model {
        &self.model
    }

    fn tunables(&self) -> &'static [Tunable] {
        crate::adaptive_joint::TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        let n = self.model.nv();
        match i {
            0 => {
                let mut kp = [0.0; MAX_DOF];
                for j in 0..n {
                    kp[j] = self.lambda[j] * self.kd[j];
                }
                uniform_n(&kp[..n])
            }
            1 => uniform_n(&self.kd[..n]),
            _ => self.gamma_scale,
        }
    }
    /// As the 4-DOF law: Λ = K_D⁻¹K_P, a new K_P changes Λ, a new K_D keeps K_P.
    fn set_param(&mut self, i: usize, v: f64) {
        let n = self.model.nv();
        match i {
            0 => {
                for j in 0..n {
                    self.lambda[j] = v / self.kd[j];
                }
            }
            1 => {
                for j in 0..n {
                    let kp = self.lambda[j] * self.kd[j];
                    self.kd[j] = v;
                    self.lambda[j] = kp / v;
                }
            }
            _ => {
                self.gamma_scale = v;
                for (g, g0) in self.gamma[..self.np]
                    .iter_mut()
                    .zip(&self.gamma0[..self.np])
                {
                    *g = v * g0;
                }
            }
        }
    }

    fn start(&mut self, _initial: &ChainInput) {
        self.theta_hat = self.initial;
        self.rate = [0.0; MAX_PARAMS];
        self.t_prev = None;
        self.rate_norm = 0.0;
        self.s_last = None;
    }

    #[inline]
    fn update(&mut self, x: &ChainInput, _period: f64) -> Result<&ChainCommand, ControlError> {
        x.check()?;
        let (n, np) = (self.model.nv(), self.np);
        let theta_hat = self.predict(x.t);
        let d = self.trajectory.at(x.t);
        let (mut qr_d, mut qr_dd, mut s) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
        for i in 0..n {
            let (e, ed) = (d.q[i] - x.q[i], d.qd[i] - x.qd[i]);
            qr_d[i] = d.qd[i] + self.lambda[i] * e;
            qr_dd[i] = d.qdd[i] + self.lambda[i] * ed;
            s[i] = qr_d[i] - x.qd[i];
        }
        // τ = Y Θ̂ + K_D s and Θ̂̇ = Γ Yᵀ s from the O(n) recursions (Y is never formed).
        let (mut tau, mut rate) = ([0.0; MAX_DOF], [0.0; MAX_PARAMS]);
        rbd::regressor_products(
            &self.model,
            &mut self.data,
            x.q(),
            x.qd(),
            &qr_d[..n],
            &qr_dd[..n],
            &theta_hat[..np],
            &s[..n],
            &mut tau[..n],
            &mut rate[..np],
        );
        for i in 0..n {
            tau[i] += self.kd[i] * s[i];
        }
        finite_n(&tau[..n])?;
        let mut norm2 = 0.0;
        for k in 0..np {
            rate[k] *= self.gamma[k];
            norm2 += rate[k] * rate[k];
        }
        finite_n(&rate[..np])?;
        self.theta_hat = theta_hat;
        self.rate = rate;
        self.t_prev = Some(x.t);
        self.rate_norm = norm2.sqrt();
        self.q_last = x.q;
        self.s_last = Some(s);
        self.cmd = ChainCommand {
            tau,
            q_des: Some(d.q),
            x_des: None,
        };
        Ok(&self.cmd)
    }

    fn lyapunov(&mut self, theta: &[f64]) -> Option<f64> {
        let s = self.s_last?;
        if theta.len() != self.np {
            return None;
        }
        let n = self.model.nv();
        let kinetic = rbd::kinetic_energy(&self.model, &mut self.data, &self.q_last[..n], &s[..n]);
        let mut v = kinetic;
        for k in 0..self.np {
            // Γ_k = 0 entries never change: a constant, and 1/Γ_k is infinite.
            if self.gamma[k] > 0.0 {
                let d = self.theta_hat[k] - theta[k];
                v += 0.5 * d * d / self.gamma[k];
            }
        }
        Some(v)
    }
    fn gamma_max(&self) -> f64 {
        self.gamma[..self.np].iter().fold(0.0f64, |m, g| m.max(*g))
    }
    fn theta_hat(&self) -> &[f64] {
        &self.theta_hat[..self.np]
    }
    fn theta_hat_dot_norm(&self) -> f64 {
        self.rate_norm
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared::scenario::TrajectoryConfig;

    fn panda() -> Model {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/panda.urdf");
        hilo_model::urdf::load_file(p, Some("panda_hand_tcp")).unwrap()
    }

    /// With Θ̂ = Θ the law's τ is `M q̈_r + C q̇_r + G + K_D s` (the reference torque of
    /// the rbd crate, an independent recursion), and Θ̂ moves by Γ Yᵀ s.
    #[test]
    fn torque_is_the_reference_torque_plus_damping() {
        let m = panda();
        let n = m.nv();
        let q0 = [0.1, -0.7, 0.2, -2.0, 0.3, 1.5, 0.6];
        let ad = AdaptationConfig {
            gamma: vec![0.5; 10 * n],
            theta_hat0: ThetaHat0::Fraction(1.0),
        };
        let tr = ChainTrajectory::from_config(&TrajectoryConfig::Hold, &q0);
        let (kp, kd) = ([100.0; 7], [20.0; 7]);
        let mut law = AdaptiveJointN::new(m.clone(), &kp, &kd, &ad, tr);
        let q = [0.15, -0.65, 0.25, -1.9, 0.35, 1.45, 0.65];
        let qd = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
        let x = ChainInput::new(0.0, &q, &qd, [0.0; 3]);
        law.start(&x);
        let tau = law.update(&x, 1e-3).unwrap().tau;
        let lambda = 5.0;
        let mut qr_d = [0.0; 7];
        let mut qr_dd = [0.0; 7];
        let mut s = [0.0; 7];
        for i in 0..n {
            qr_d[i] = lambda * (q0[i] - q[i]);
            qr_dd[i] = -lambda * qd[i];
            s[i] = qr_d[i] - qd[i];
        }
        let mut data = Data::new(&m);
        let r = rbd::reference_torque(&m, &mut data, &q, &qd, &qr_d, &qr_dd).to_vec();
        for i in 0..n {
            let want = r[i] + 20.0 * s[i];
            assert!(
                (tau[i] - want).abs() < 1e-9 * (1.0 + want.abs()),
                "τ{i} {} vs {want}",
                tau[i]
            );
        }
        assert!(law.theta_hat_dot_norm() > 0.0);
    }
}
