//! Adaptive task-space tracking with redundancy resolution (seed 001 ch. 2,
//! eqs. 2–6, in the standard form of docs/design.md §7; the printed eq. 2 drops ẋ_d and
//! writes J for J⁺, see docs/control.md):
//!
//! `e = x_d − x`, `u = ẋ_d + λe`, `q̇_r = J⁺u + NΨ`, `q̈_r = d/dt q̇_r` (analytic),
//! `s = q̇ − q̇_r`, `τ = Y(q, q̇, q̇_r, q̈_r) Θ̂ − K s + k_x Jᵀe`, `Θ̂̇ = −Γ Yᵀ s`.
//!
//! Closed loop `M ṡ + C s + K s = Y Θ̃ + k_x Jᵀe` with `ė = −λe − J s`;
//! `V = ½ sᵀM s + ½ Θ̃ᵀΓ⁻¹Θ̃ + ½ k_x eᵀe` gives `V̇ = −sᵀK s − λ k_x eᵀe ≤ 0` (the
//! Jᵀe cross terms cancel), so s → 0, then `ė = −λe` in the limit: e → 0. The
//! null-space motion follows Ψ only through q̇_r, so the task error is unaffected.

use hilo_model::model::{RobotModel, Vec4};
use nalgebra::{SVector, Vector2};
use shared::scenario::{AdaptationConfig, TaskTerm};

use crate::adaptation::{all_finite, Estimate};
use crate::law::{
    finite, uniform, Command, ControlError, ControlLaw, LawInput, Tunable, GAMMA_SCALE, KS, LAMBDA,
};
use crate::redundancy::{joint_reference, pseudo_inverse, SubTaskLaw};
use crate::task_trajectory::TaskTrajectory;

/// The pieces of one evaluation of the reference, exposed for tests.
#[derive(Clone, Copy, Debug)]
pub struct TaskReference {
    pub e: Vector2<f64>,
    /// `ė = ẋ_d − J q̇`.
    pub e_dot: Vector2<f64>,
    pub qr_d: Vec4,
    pub qr_dd: Vec4,
    pub x_des: Vector2<f64>,
}

#[derive(Clone, Debug)]
pub struct AdaptiveTask<R, const NP: usize> {
    model: R,
    ks: Vec4,
    lambda: f64,
    kx: f64,
    task_term: TaskTerm,
    subtask: SubTaskLaw,
    subtask_enabled: bool,
    trajectory: TaskTrajectory,
    estimate: Estimate<NP>,
    rate_norm: f64,
    /// q, s and e of the last update (the Lyapunov function is evaluated at them).
    q_last: Vec4,
    s_last: Option<(Vec4, Vector2<f64>)>,
}

impl<R: RobotModel<2, NP>, const NP: usize> AdaptiveTask<R, NP> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: R,
        ks: [f64; 4],
        lambda: f64,
        kx: f64,
        subtask: SubTaskLaw,
        adaptation: &AdaptationConfig,
        trajectory: TaskTrajectory,
    ) -> Self {
        let estimate = Estimate::new(&model, adaptation);
        AdaptiveTask {
            model,
            ks: Vec4::from(ks),
            lambda,
            kx,
            task_term: TaskTerm::Kx,
            subtask,
            subtask_enabled: true,
            trajectory,
            estimate,
            rate_norm: 0.0,
            q_last: Vec4::zeros(),
            s_last: None,
        }
    }

    /// Add the seed's task term (seed 001 eq. 2) to τ (besides `k_x Jᵀe`, if k_x > 0).
    pub fn with_task_term(mut self, term: TaskTerm) -> Self {
        self.task_term = term;
        self
    }

    /// `Jᵀτ̄`, `τ̄ = K_r r − K_J ė`, `r = −λe + Jq̇` (seed 001 eq. 2), and the sign it
    /// enters τ with (0 when the option is off).
    #[inline]
    fn seed_task_term(&self, q: &Vec4, qd: &Vec4, r: &TaskReference) -> Vec4 {
        let (kr, kj, sign) = match self.task_term {
            TaskTerm::Kx => return Vec4::zeros(),
            TaskTerm::Seed { kr, kj } => (kr, kj, -1.0),
            TaskTerm::SeedAsPrinted { kr, kj } => (kr, kj, 1.0),
        };
        let j = self.model.jacobian(q);
        let rr = j * qd - r.e * self.lambda;
        let tau_bar = rr * kr - r.e_dot * kj;
        j.transpose() * tau_bar * sign
    }

    /// Switch the sub-task off (Ψ = 0): the comparison run of the manipulability
    /// experiment.
    pub fn set_subtask_enabled(&mut self, on: bool) {
        self.subtask_enabled = on;
    }

    pub fn estimate(&self) -> &SVector<f64, NP> {
        self.estimate.theta_hat()
    }

    /// `q̇_r`, `q̈_r` and the task error at (t, q, q̇).
    #[inline]
    pub fn reference(&self, t: f64, q: &Vec4, qd: &Vec4) -> Result<TaskReference, ControlError> {
        let x = self.model.forward_kinematics(q);
        let j = self.model.jacobian(q);
        let jd = self.model.jacobian_dot(q, qd);
        let p = pseudo_inverse(&j, &jd).ok_or(ControlError::Singular)?;
        let d = self.trajectory.at(t);
        let e = d.x - x;
        let e_dot = d.xd - j * qd;
        let u = d.xd + e * self.lambda;
        let u_dot = d.xdd + e_dot * self.lambda;
        let (psi, psi_dot) = if self.subtask_enabled {
            self.subtask.eval(q, qd, &j, &jd)
        } else {
            (Vec4::zeros(), Vec4::zeros())
        };
        let (qr_d, qr_dd) = joint_reference(&p, &u, &u_dot, &psi, &psi_dot);
        Ok(TaskReference {
            e,
            e_dot,
            qr_d,
            qr_dd,
            x_des: d.x,
        })
    }
}

impl<R: RobotModel<2, NP>, const NP: usize> ControlLaw for AdaptiveTask<R, NP> {
    fn name(&self) -> &'static str {
        "adaptive-task"
    }

    fn start(&mut self, _initial: &LawInput) {
        self.estimate.reset();
        self.rate_norm = 0.0;
        self.s_last = None;
    }

    #[inline]
    fn update(&mut self, x: &LawInput, _period: f64) -> Result<Command, ControlError> {
        x.check()?;
        let theta_hat = self.estimate.predict(x.t);
        let r = self.reference(x.t, &x.q, &x.qd)?;
        let s = x.qd - r.qr_d;
        let y = self.model.regressor(&x.q, &x.qd, &r.qr_d, &r.qr_dd);
        let mut tau = y * theta_hat - self.ks.component_mul(&s);
        if self.kx > 0.0 {
            tau += self.model.jacobian(&x.q).transpose() * (r.e * self.kx);
        }
        tau += self.seed_task_term(&x.q, &x.qd, &r);
        let tau = finite(tau)?;
        let rate = self.estimate.rate_of(&y, &s, -1.0);
        if !all_finite(&rate) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.estimate.commit(x.t, theta_hat, rate);
        self.rate_norm = rate.norm();
        self.q_last = x.q;
        self.s_last = Some((s, r.e));
        Ok(Command {
            tau,
            // A task-space law has no joint reference.
            q_des: None,
            x_des: Some([r.x_des[0], r.x_des[1], 0.0]),
        })
    }

    /// `½ sᵀM(q)s + ½ Θ̃ᵀΓ⁻¹Θ̃ + ½ k_x eᵀe` at the last update.
    fn lyapunov(&self, theta: &[f64]) -> Option<f64> {
        let (s, e) = self.s_last?;
        let kinetic = 0.5 * s.dot(&(self.model.mass_matrix(&self.q_last) * s));
        let task = 0.5 * self.kx * e.dot(&e);
        Some(kinetic + task + self.estimate.lyapunov_term(theta)?)
    }
    fn gamma_max(&self) -> f64 {
        self.estimate.gamma_max()
    }
    fn theta_hat(&self) -> &[f64] {
        self.estimate.theta_hat().as_slice()
    }
    fn theta_hat_dot_norm(&self) -> f64 {
        self.rate_norm
    }

    /// K, λ, k_x, the Γ scale, and the sub-task gain when there is a sub-task.
    fn tunables(&self) -> &'static [Tunable] {
        match self.subtask.gain() {
            Some(_) => TUNABLES,
            None => &TUNABLES[..4],
        }
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform(&self.ks),
            1 => self.lambda,
            2 => self.kx,
            3 => self.estimate.gamma_scale(),
            _ => self.subtask.gain().unwrap_or(f64::NAN),
        }
    }
    fn set_param(&mut self, i: usize, v: f64) {
        match i {
            0 => self.ks = Vec4::repeat(v),
            1 => self.lambda = v,
            2 => self.kx = v,
            3 => self.estimate.set_gamma_scale(v),
            _ => self.subtask.set_gain(v),
        }
    }
}

pub(crate) const TUNABLES: &[Tunable] = &[
    KS,
    LAMBDA,
    // k_x of the task term `k_x Jᵀe`.
    Tunable {
        name: "kx",
        unit: "N/m",
        min: 0.0,
        max: 1e5,
    },
    GAMMA_SCALE,
    // k of Ψ (rad/s per unit of the sub-task's gradient).
    Tunable {
        name: "subtask_gain",
        unit: "1",
        min: 0.0,
        max: 100.0,
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_model::model::Planar4;
    use hilo_model::params::Planar4Params;
    use shared::scenario::{AdaptationConfig, ThetaHat0, TrajectoryConfig};

    fn law(subtask: SubTaskLaw) -> AdaptiveTask<Planar4, 14> {
        let m = Planar4::new(Planar4Params::preset("table-2.1").unwrap());
        let ad = AdaptationConfig {
            gamma: vec![1.0; 14],
            theta_hat0: ThetaHat0::Fraction(0.9),
        };
        let tr = TaskTrajectory::from_config(&TrajectoryConfig::task_type2(), [0.0; 2]).unwrap();
        AdaptiveTask::new(m, [10.0; 4], 3.0, 0.0, subtask, &ad, tr)
    }

    /// The seed's task term: the two options differ from the default law by exactly
    /// ∓Jᵀ(K_r(Jq̇ − λe) − K_J(ẋ_d − Jq̇)), assembled here from J and the trajectory.
    #[test]
    fn seed_task_term_adds_minus_or_plus_jt_tau_bar() {
        let (kr, kj) = (7.0, 3.0);
        let q = Vec4::new(0.4, 0.3, 0.3, 0.4);
        let qd = Vec4::new(0.2, -0.1, 0.3, 0.1);
        let x = LawInput {
            t: 0.7,
            q,
            qd,
            f_ext: [0.0; 3],
        };
        let base = law(SubTaskLaw::None).update(&x, 1e-3).unwrap().tau;
        let m = Planar4::new(Planar4Params::preset("table-2.1").unwrap());
        let j = m.jacobian(&q);
        let tr = TaskTrajectory::from_config(&TrajectoryConfig::task_type2(), [0.0; 2]).unwrap();
        let d = tr.at(0.7);
        let xe = m.forward_kinematics(&q);
        let e = d.x - Vector2::new(xe[0], xe[1]);
        let ed = d.xd - j * qd;
        let tau_bar = (j * qd - e * 3.0) * kr - ed * kj;
        let jt = j.transpose() * tau_bar;
        for (term, sign) in [
            (TaskTerm::Seed { kr, kj }, -1.0),
            (TaskTerm::SeedAsPrinted { kr, kj }, 1.0),
        ] {
            let tau = law(SubTaskLaw::None)
                .with_task_term(term)
                .update(&x, 1e-3)
                .unwrap()
                .tau;
            assert!(((tau - base) - jt * sign).amax() < 1e-9, "{term:?}");
        }
        assert!(jt.amax() > 1.0, "the term is not negligible here: {jt:?}");
    }

    /// q̈_r (analytic: J̇, d/dt J⁺, Ṅ, Ψ̇) equals the time derivative of q̇_r along a
    /// joint path, for each sub-task.
    #[test]
    fn qr_ddot_is_the_derivative_of_qr_dot_along_the_motion() {
        let path = |t: f64| {
            (
                Vec4::new(
                    0.4 + 0.3 * t.sin(),
                    0.3 + 0.2 * t,
                    0.5 - 0.1 * t * t,
                    0.2 * t.cos(),
                ),
                Vec4::new(0.3 * t.cos(), 0.2, -0.2 * t, -0.2 * t.sin()),
            )
        };
        for sub in [
            SubTaskLaw::None,
            SubTaskLaw::Linear {
                gain: 0.1,
                a: Vec4::new(1.0, -2.0, -0.9, 1.4),
            },
            SubTaskLaw::Manipulability { gain: 2.0 },
        ] {
            let l = law(sub);
            let at = |t: f64| {
                let (q, qd) = path(t);
                l.reference(t, &q, &qd).unwrap()
            };
            let h = 1e-6;
            for k in 0..12 {
                let t = 0.25 * k as f64;
                let fd = (at(t + h).qr_d - at(t - h).qr_d) / (2.0 * h);
                let an = at(t).qr_dd;
                assert!(
                    (fd - an).amax() < 1e-5,
                    "{sub:?} t={t}: fd {fd:?} vs {an:?}"
                );
            }
        }
    }
}
