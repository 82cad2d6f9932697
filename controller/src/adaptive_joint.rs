//! Adaptive joint-space tracking, Slotine–Li (seed 001 ch. 2, eqs. 8–9, in the form of
//! docs/design.md §7):
//!
//! `e = q_d − q`, `q̇_r = q̇_d + Λe`, `q̈_r = q̈_d + Λė`, `s = q̇_r − q̇ = ė + Λe`,
//! `τ = Y(q, q̇, q̇_r, q̈_r) Θ̂ + K_D s`, `Θ̂̇ = Γ Yᵀ s`, with `Λ = K_D⁻¹ K_P` as in the
//! seed (so `K_D s = K_P e + K_D ė`, the seed's PD term).
//!
//! Closed loop: `M ṡ + C s + K_D s = −Y Θ̃` (Θ̃ = Θ̂ − Θ); `V = ½ sᵀM s + ½ Θ̃ᵀΓ⁻¹Θ̃`
//! gives `V̇ = −sᵀK_D s` (Ṁ − 2C skew), so s → 0 (Barbalat) and then e → 0.

use hilo_model::model::{RobotModel, Vec4};
use nalgebra::SVector;
use shared::scenario::AdaptationConfig;

use crate::adaptation::{all_finite, Estimate};
use crate::law::{
    finite, uniform, Command, ControlError, ControlLaw, LawInput, Tunable, GAMMA_SCALE,
};
use crate::trajectory::JointTrajectory;

#[derive(Clone, Debug)]
pub struct AdaptiveJoint<R, const TD: usize, const NP: usize> {
    model: R,
    lambda: Vec4,
    kd: Vec4,
    trajectory: JointTrajectory,
    estimate: Estimate<NP>,
    rate_norm: f64,
    /// q and s of the last update (the Lyapunov function is evaluated at them).
    q_last: Vec4,
    s_last: Option<Vec4>,
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> AdaptiveJoint<R, TD, NP> {
    pub fn new(
        model: R,
        kp: [f64; 4],
        kd: [f64; 4],
        adaptation: &AdaptationConfig,
        trajectory: JointTrajectory,
    ) -> Self {
        let kp = Vec4::from(kp);
        let kd = Vec4::from(kd);
        let estimate = Estimate::new(&model, adaptation);
        AdaptiveJoint {
            model,
            lambda: kp.component_div(&kd),
            kd,
            trajectory,
            estimate,
            rate_norm: 0.0,
            q_last: Vec4::zeros(),
            s_last: None,
        }
    }

    pub fn estimate(&self) -> &SVector<f64, NP> {
        self.estimate.theta_hat()
    }
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> ControlLaw
    for AdaptiveJoint<R, TD, NP>
{
    fn name(&self) -> &'static str {
        "adaptive-joint"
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
        let d = self.trajectory.at(x.t);
        let e = d.q - x.q;
        let ed = d.qd - x.qd;
        let qr_d = d.qd + self.lambda.component_mul(&e);
        let qr_dd = d.qdd + self.lambda.component_mul(&ed);
        let s = qr_d - x.qd;
        let y = self.model.regressor(&x.q, &x.qd, &qr_d, &qr_dd);
        let tau = finite(y * theta_hat + self.kd.component_mul(&s))?;
        let rate = self.estimate.rate_of(&y, &s, 1.0);
        if !all_finite(&rate) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.estimate.commit(x.t, theta_hat, rate);
        self.rate_norm = rate.norm();
        self.q_last = x.q;
        self.s_last = Some(s);
        Ok(Command {
            tau,
            q_des: Some(d.q),
            x_des: None,
        })
    }

    /// `½ sᵀM(q)s + ½ Θ̃ᵀΓ⁻¹Θ̃` at the last update.
    fn lyapunov(&self, theta: &[f64]) -> Option<f64> {
        let s = self.s_last?;
        let kinetic = 0.5 * s.dot(&(self.model.mass_matrix(&self.q_last) * s));
        Some(kinetic + self.estimate.lyapunov_term(theta)?)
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

    fn tunables(&self) -> &'static [Tunable] {
        TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform(&self.lambda.component_mul(&self.kd)),
            1 => uniform(&self.kd),
            _ => self.estimate.gamma_scale(),
        }
    }
    /// The law keeps Λ = K_D⁻¹K_P: a new K_P changes Λ, a new K_D keeps K_P.
    fn set_param(&mut self, i: usize, v: f64) {
        match i {
            0 => self.lambda = Vec4::repeat(v).component_div(&self.kd),
            1 => {
                let kp = self.lambda.component_mul(&self.kd);
                self.kd = Vec4::repeat(v);
                self.lambda = kp.component_div(&self.kd);
            }
            _ => self.estimate.set_gamma_scale(v),
        }
    }
}

/// K_P, K_D of eq. 8 (every joint; K_D > 0, Λ divides by it) and the Γ scale.
pub(crate) const TUNABLES: &[Tunable] = &[
    Tunable {
        name: "kp",
        unit: "N·m/rad",
        min: 0.0,
        max: 1e5,
    },
    Tunable {
        name: "kd",
        unit: "N·m·s/rad",
        min: 1e-3,
        max: 1e4,
    },
    GAMMA_SCALE,
];
