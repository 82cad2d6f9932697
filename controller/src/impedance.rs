//! Impedance control, task-space regulation (seed 001 ch. 2, eqs. 10–11, in the form
//! of docs/design.md §7; the printed eq. 11 inverts the 2×4 Jacobian, see docs/control.md).
//!
//! The controller integrates the reference model
//! `m Ẍ_m + c Ẋ_m + k (X_m − X_eq) = f_ext` (eq. 10, f_ext measured), starting at rest
//! at the initial end-effector position, and makes the end effector follow X_m:
//! `X̃ = X − X_m`, `Ẋ_r = Ẋ_m − λ₁X̃`, `q̇_r = J⁺Ẋ_r`, `q̈_r = J̇⁺Ẋ_r + J⁺Ẍ_r`,
//! `s = q̇ − q̇_r`, `τ = M q̈_r + C q̇_r + G − K s − Jᵀ f_ext`.
//!
//! Closed loop: `M ṡ + C s + K s = 0` (the measured force is compensated, so the
//! compliance is the reference model's, not the arm's), `V = ½ sᵀM s`, `V̇ = −sᵀK s`:
//! s → 0, then `d/dt X̃ = −λ₁X̃` and X → X_m, so the steady deflection under a constant
//! force is `f/k`. The null-space part of q̇_r is zero, so `−K s` damps any
//! null-space motion (the null-space damping).

use nalgebra::{SVector, Vector2};
use shared::model::{RobotModel, Vec4};
use shared::scenario::ReferenceModel;

use crate::law::{finite, ControlError, ControlLaw, LawInput};
use crate::redundancy::pseudo_inverse;

/// Longest step the reference model integrates over at once.
const MAX_STEP_S: f64 = 0.1;

#[derive(Clone, Debug)]
pub struct Impedance<R, const NP: usize> {
    model: R,
    /// The model's Θ: `Y(q, q̇, q̇_r, q̈_r) Θ = M q̈_r + C q̇_r + G` in one pass.
    theta: SVector<f64, NP>,
    ks: Vec4,
    lambda1: f64,
    mass: f64,
    damping: f64,
    stiffness: f64,
    x_eq: Vector2<f64>,
    /// Reference model state X_m, Ẋ_m and the time it is at (None before the first update).
    x_m: Vector2<f64>,
    xd_m: Vector2<f64>,
    t_prev: Option<f64>,
    q_last: Vec4,
}

impl<R: RobotModel<2, NP>, const NP: usize> Impedance<R, NP> {
    pub fn new(
        model: R,
        ks: [f64; 4],
        lambda1: f64,
        reference: &ReferenceModel,
        x_eq: [f64; 2],
    ) -> Self {
        Impedance {
            theta: model.theta(),
            model,
            ks: Vec4::from(ks),
            lambda1,
            mass: reference.mass,
            damping: reference.damping,
            stiffness: reference.stiffness,
            x_eq: Vector2::from(x_eq),
            x_m: Vector2::zeros(),
            xd_m: Vector2::zeros(),
            t_prev: None,
            q_last: Vec4::zeros(),
        }
    }

    /// The reference model's position X_m.
    pub fn model_position(&self) -> Vector2<f64> {
        self.x_m
    }

    /// `Ẍ_m` of eq. 10 at (X_m, Ẋ_m) under force f.
    #[inline]
    fn model_accel(
        &self,
        x_m: &Vector2<f64>,
        xd_m: &Vector2<f64>,
        f: &Vector2<f64>,
    ) -> Vector2<f64> {
        (f - xd_m * self.damping - (x_m - self.x_eq) * self.stiffness) / self.mass
    }
}

impl<R: RobotModel<2, NP>, const NP: usize> ControlLaw for Impedance<R, NP> {
    fn name(&self) -> &'static str {
        "impedance"
    }

    #[inline]
    fn update(&mut self, inp: &LawInput) -> Result<Vec4, ControlError> {
        inp.check()?;
        let (q, qd) = (&inp.q, &inp.qd);
        let f = Vector2::new(inp.f_ext[0], inp.f_ext[1]);
        let x = self.model.forward_kinematics(q);
        // Advance the reference model to t (semi-implicit Euler: exact steady state,
        // stable for dt·√(k/m) < 2).
        let (mut x_m, mut xd_m) = (self.x_m, self.xd_m);
        match self.t_prev {
            Some(tp) if inp.t > tp && inp.t - tp <= MAX_STEP_S => {
                let dt = inp.t - tp;
                xd_m += self.model_accel(&x_m, &xd_m, &f) * dt;
                x_m += xd_m * dt;
            }
            Some(_) => {}
            // Start at rest where the arm is: the model then carries it to X_eq.
            None => {
                x_m = x;
                xd_m = Vector2::zeros();
            }
        }
        let xdd_m = self.model_accel(&x_m, &xd_m, &f);

        let j = self.model.jacobian(q);
        let jd = self.model.jacobian_dot(q, qd);
        let p = pseudo_inverse(&j, &jd).ok_or(ControlError::Singular)?;
        let x_dot = j * qd;
        let x_err = x - x_m;
        let xr_d = xd_m - x_err * self.lambda1;
        let xr_dd = xdd_m - (x_dot - xd_m) * self.lambda1;
        let qr_d = p.jp * xr_d;
        let qr_dd = p.jp_dot * xr_d + p.jp * xr_dd;
        let s = qd - qr_d;
        // M q̈_r + C(q, q̇) q̇_r + G through the regressor: one pass over the shared
        // trigonometry instead of three separate model evaluations.
        let tau = self.model.regressor(q, qd, &qr_d, &qr_dd) * self.theta
            - self.ks.component_mul(&s)
            - j.transpose() * f;
        let tau = finite(tau)?;
        if !(x_m.iter().chain(xd_m.iter()).all(|v| v.is_finite())) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.x_m = x_m;
        self.xd_m = xd_m;
        self.t_prev = Some(inp.t);
        self.q_last = *q;
        Ok(tau)
    }

    fn q_des(&self) -> Vec4 {
        self.q_last
    }
    /// The regulation target X_eq (the task error is the distance to it).
    fn x_des(&self) -> Option<[f64; 3]> {
        Some([self.x_eq[0], self.x_eq[1], 0.0])
    }
}
