//! The n-joint adaptive task-space law with redundancy resolution
//! ([`crate::adaptive_task_n`], seed 001 eqs. 2–6 on a 3-D tip task) in the loop: its
//! reference is a tip curve ([`ChainTaskTrajectory`]), its command the torque and the
//! tip target (no joint reference: `q_des = None`, the 4-DOF task laws' convention).

// Index loops over the leading n joints mirror the subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

use hilo_model::rbd::{self, Model, MAX_DOF, MAX_PARAMS};

use super::{uniform_n, ChainCommand, ChainInput, ChainLaw, ChainTaskTrajectory, Jv};
use crate::adaptive_task_n::{AdaptiveTaskN, TaskPoint};
use crate::law::{ControlError, Tunable};
use crate::subtask_n::SubTaskGains;

#[derive(Clone, Debug)]
pub struct AdaptiveTaskChain {
    law: AdaptiveTaskN,
    trajectory: ChainTaskTrajectory,
    /// Γ as configured (10n); the law's Γ is `gamma_scale · gamma0`.
    gamma0: [f64; MAX_PARAMS],
    gamma_scale: f64,
    /// The sub-task gains as configured (before `set_subtask_enabled`).
    subtask: SubTaskGains,
    rate_norm: f64,
    /// q of the last update (V is evaluated there, with the law's last s and e).
    q_last: Option<Jv>,
    /// A workspace for V's kinetic energy, off the hot path.
    data: rbd::Data,
    cmd: ChainCommand,
}

impl AdaptiveTaskChain {
    /// `law` as configured (its Γ is the `gamma_scale = 1` value).
    pub fn new(law: AdaptiveTaskN, trajectory: ChainTaskTrajectory) -> Self {
        let mut gamma0 = [0.0; MAX_PARAMS];
        gamma0[..law.gamma().len()].copy_from_slice(law.gamma());
        AdaptiveTaskChain {
            data: rbd::Data::new(law.model()),
            gamma0,
            gamma_scale: 1.0,
            subtask: law.subtask(),
            rate_norm: 0.0,
            q_last: None,
            cmd: ChainCommand::default(),
            trajectory,
            law,
        }
    }

    /// Ψ = 0 when off: the comparison run of the sub-task experiments.
    pub fn set_subtask_enabled(&mut self, on: bool) {
        self.law.set_subtask_enabled(on);
    }

    /// The tip target at `t`.
    pub fn target(&self, t: f64) -> TaskPoint {
        self.trajectory.at(t)
    }

    fn np(&self) -> usize {
        10 * self.law.model().nv()
    }
}

/// As the 4-DOF adaptive-task: K, λ, k_x, the Γ scale, and the manipulability
/// sub-task's gain when it has one.
fn tunables(subtask: SubTaskGains) -> &'static [Tunable] {
    let all = crate::adaptive_task::TUNABLES;
    if subtask.manipulability > 0.0 {
        all
    } else {
        &all[..4]
    }
}

impl ChainLaw for AdaptiveTaskChain {
    fn name(&self) -> &'static str {
        "adaptive-task"
    }
    fn model(&self) -> &Model {
        self.law.model()
    }

    fn start(&mut self, _initial: &ChainInput) {
        self.law.start();
        self.rate_norm = 0.0;
        self.q_last = None;
    }

    #[inline]
    fn update(&mut self, x: &ChainInput, _period: f64) -> Result<&ChainCommand, ControlError> {
        x.check()?;
        let target = self.trajectory.at(x.t);
        let tau = self.law.update(x.t, x.q(), x.qd(), &target)?;
        let mut cmd = ChainCommand {
            tau: [0.0; MAX_DOF],
            q_des: None,
            x_des: Some(target.x),
        };
        cmd.tau[..tau.len()].copy_from_slice(tau);
        self.cmd = cmd;
        self.rate_norm = self
            .law
            .theta_hat_rate()
            .iter()
            .map(|r| r * r)
            .sum::<f64>()
            .sqrt();
        self.q_last = Some(x.q);
        Ok(&self.cmd)
    }

    fn theta_hat(&self) -> &[f64] {
        self.law.theta_hat()
    }
    fn theta_hat_dot_norm(&self) -> f64 {
        self.rate_norm
    }

    /// `V = ½ sᵀM(q)s + ½ Θ̃ᵀΓ⁻¹Θ̃ + ½ k_x eᵀe`: `V̇ = −sᵀKs − λk_x eᵀe ≤ 0` (the
    /// 4-DOF law's function, docs/control.md).
    fn lyapunov(&mut self, theta: &[f64]) -> Option<f64> {
        let q = self.q_last?;
        let np = self.np();
        if theta.len() != np {
            return None;
        }
        let n = self.law.model().nv();
        let last = *self.law.last();
        let kinetic = rbd::kinetic_energy(self.law.model(), &mut self.data, &q[..n], &last.s[..n]);
        let task = 0.5 * self.law.kx() * last.e.iter().map(|e| e * e).sum::<f64>();
        let mut v = kinetic + task;
        for ((th, t), g) in self.law.theta_hat().iter().zip(theta).zip(self.law.gamma()) {
            // Γ_k = 0 entries never change: a constant, and 1/Γ_k is infinite.
            if *g > 0.0 {
                v += 0.5 * (th - t) * (th - t) / g;
            }
        }
        Some(v)
    }
    fn gamma_max(&self) -> f64 {
        self.law.gamma().iter().fold(0.0f64, |m, g| m.max(*g))
    }

    fn tunables(&self) -> &'static [Tunable] {
        tunables(self.subtask)
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform_n(self.law.ks()),
            1 => self.law.lambda(),
            2 => self.law.kx(),
            3 => self.gamma_scale,
            _ => self.law.subtask().manipulability,
        }
    }
    fn set_param(&mut self, i: usize, v: f64) {
        match i {
            0 => self.law.set_ks_all(v),
            1 => self.law.set_lambda(v),
            2 => self.law.set_kx(v),
            3 => {
                self.gamma_scale = v;
                let np = self.np();
                self.law.set_gamma_scaled(&self.gamma0[..np], v);
            }
            _ => {
                let mut g = self.law.subtask();
                g.manipulability = v;
                self.law.set_subtask(g);
            }
        }
    }
}
