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
//!
//! The degraded form `no-inertia` (`τ = G − K s − Jᵀ f_ext`: no `M q̈_r + C q̇_r`)
//! exists only so that tests can check that the scenario's expectations notice it.

use hilo_model::model::{RobotModel, Vec4};
use nalgebra::{SVector, Vector2};
use shared::scenario::{ImpedanceForm, ReferenceModel};

use crate::law::{
    finite, uniform, Command, ControlError, ControlLaw, LawInput, Tunable, KS, LAMBDA,
};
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
    form: ImpedanceForm,
    /// Reference model state X_m, Ẋ_m and the time it is at (None before the first
    /// update of a run: `start` clears it, so a new run starts the model afresh).
    x_m: Vector2<f64>,
    xd_m: Vector2<f64>,
    t_prev: Option<f64>,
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
            form: ImpedanceForm::Standard,
            x_m: Vector2::zeros(),
            xd_m: Vector2::zeros(),
            t_prev: None,
        }
    }

    /// The law of `form` (the standard one, or seed 001 eq. 11 read literally).
    pub fn with_form(mut self, form: ImpedanceForm) -> Self {
        self.form = form;
        self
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

    /// X_m after the last update (none before the first update of a run).
    fn reference_model_position(&self) -> Option<[f64; 3]> {
        self.t_prev.map(|_| [self.x_m[0], self.x_m[1], 0.0])
    }

    /// The reference model restarts at rest where the arm is at the next update
    /// (not where the last run left it).
    fn start(&mut self, _initial: &LawInput) {
        self.t_prev = None;
        self.x_m = Vector2::zeros();
        self.xd_m = Vector2::zeros();
    }

    #[inline]
    fn update(&mut self, inp: &LawInput, _period: f64) -> Result<Command, ControlError> {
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
            // Time stood still or jumped back or far ahead without a `start`: hold the
            // model where it is rather than integrate over a gap that is not motion.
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
        let tau = match self.form {
            ImpedanceForm::Standard => {
                let qr_d = p.jp * xr_d;
                let qr_dd = p.jp_dot * xr_d + p.jp * xr_dd;
                let s = qd - qr_d;
                // M q̈_r + C(q, q̇) q̇_r + G through the regressor: one pass over the
                // shared trigonometry instead of three separate model evaluations.
                self.model.regressor(q, qd, &qr_d, &qr_dd) * self.theta
                    - self.ks.component_mul(&s)
                    - j.transpose() * f
            }
            // Degraded: gravity compensation and the same −K s, −Jᵀf; what the arm's
            // inertia does to the tip is left uncompensated.
            ImpedanceForm::NoInertia => {
                let s = qd - p.jp * xr_d;
                self.model.gravity(q) - self.ks.component_mul(&s) - j.transpose() * f
            }
            // Eq. 11 as printed, J⁻¹ read as J⁺ (so `J J⁻¹ Ẋ_r` is Ẋ_r), X_eq constant:
            // `a = J⁺(−(c/m)Ẋ − (k/m)(X − X_eq) + λ₂²X̃ − Ẋ_r)`, `v = J⁺Ẋ_r`,
            // `τ = M a + C v + G`. No K, no force compensation, no null-space damping.
            ImpedanceForm::SeedEq11 { lambda2 } => {
                let inner = -x_dot * (self.damping / self.mass)
                    - (x - self.x_eq) * (self.stiffness / self.mass)
                    + x_err * (lambda2 * lambda2)
                    - xr_d;
                let a = p.jp * inner;
                let v = p.jp * xr_d;
                self.model.regressor(q, qd, &v, &a) * self.theta
            }
        };
        let tau = finite(tau)?;
        if !(x_m.iter().chain(xd_m.iter()).all(|v| v.is_finite())) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.x_m = x_m;
        self.xd_m = xd_m;
        self.t_prev = Some(inp.t);
        Ok(Command {
            tau,
            // Task space: no joint reference. The task reference is the regulation
            // target X_eq (the task error is the distance to it).
            q_des: None,
            x_des: Some([self.x_eq[0], self.x_eq[1], 0.0]),
        })
    }

    /// K, λ₁ and the reference model's k and c (its mass stays: it divides).
    fn tunables(&self) -> &'static [Tunable] {
        TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform(&self.ks),
            1 => self.lambda1,
            2 => self.stiffness,
            _ => self.damping,
        }
    }
    fn set_param(&mut self, i: usize, v: f64) {
        match i {
            0 => self.ks = Vec4::repeat(v),
            1 => self.lambda1 = v,
            2 => self.stiffness = v,
            _ => self.damping = v,
        }
    }
}

/// Shared with the n-joint form (crate::chain::impedance).
pub(crate) const TUNABLES: &[Tunable] = &[
    KS,
    LAMBDA,
    Tunable {
        name: "stiffness",
        unit: "N/m",
        min: 0.0,
        max: 1e5,
    },
    Tunable {
        name: "damping",
        unit: "N·s/m",
        min: 0.0,
        max: 1e4,
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_model::model::Planar4;
    use hilo_model::params::Planar4Params;

    /// The literal eq. 11 at the first update (X_m = X, Ẋ_m = 0, so X̃ = 0 and
    /// Ẋ_r = 0): `a = J⁺(−(c/m)Ẋ − (k/m)(X − X_eq))`, `v = 0`, `τ = M a + C·0 + G`,
    /// assembled here from M and G; and it differs from the standard form.
    #[test]
    fn seed_eq11_form_is_m_a_plus_g_at_the_first_update() {
        let m = Planar4::new(Planar4Params::preset("table-2.3").unwrap());
        let rm = ReferenceModel {
            mass: 2.0,
            damping: 20.0,
            stiffness: 100.0,
        };
        let x_eq = [1.8, 2.6];
        let inp = LawInput {
            t: 0.0,
            q: Vec4::new(0.39, 0.31, 0.29, 0.39),
            qd: Vec4::new(0.1, -0.2, 0.15, 0.05),
            f_ext: [0.0; 3],
        };
        let mut seed = Impedance::new(m.clone(), [10.0; 4], 10.0, &rm, x_eq)
            .with_form(ImpedanceForm::SeedEq11 { lambda2: 3.0 });
        let mut std_law = Impedance::new(m.clone(), [10.0; 4], 10.0, &rm, x_eq);
        seed.start(&inp);
        std_law.start(&inp);
        let tau = seed.update(&inp, 1e-3).unwrap().tau;
        let j = m.jacobian(&inp.q);
        let p = pseudo_inverse(&j, &m.jacobian_dot(&inp.q, &inp.qd)).unwrap();
        let x = m.forward_kinematics(&inp.q);
        let xdot = j * inp.qd;
        let inner = -xdot * (20.0 / 2.0) - (x - Vector2::from(x_eq)) * (100.0 / 2.0);
        let expected = m.mass_matrix(&inp.q) * (p.jp * inner) + m.gravity(&inp.q);
        assert!((tau - expected).amax() < 1e-9, "{tau:?} vs {expected:?}");
        let tau_std = std_law.update(&inp, 1e-3).unwrap().tau;
        assert!((tau - tau_std).amax() > 1e-3);
    }

    /// The degraded form at the first update (X_m = X, Ẋ_m = 0, so Ẋ_r = 0 and s = q̇)
    /// is `G − K q̇ − Jᵀf`; the law publishes X_m once it has one, and X_m starts at X.
    #[test]
    fn no_inertia_form_is_gravity_minus_k_s_and_x_m_is_published() {
        let m = Planar4::new(Planar4Params::preset("table-2.3").unwrap());
        let rm = ReferenceModel {
            mass: 1.0,
            damping: 20.0,
            stiffness: 100.0,
        };
        let inp = LawInput {
            t: 0.0,
            q: Vec4::new(0.39, 0.31, 0.29, 0.39),
            qd: Vec4::new(0.1, -0.2, 0.15, 0.05),
            f_ext: [3.0, -2.0, 0.0],
        };
        let ks = [100.0, 50.0, 20.0, 10.0];
        let mut law = Impedance::new(m.clone(), ks, 10.0, &rm, [1.8, 2.6])
            .with_form(ImpedanceForm::NoInertia);
        law.start(&inp);
        assert_eq!(law.reference_model_position(), None);
        let tau = law.update(&inp, 1e-3).unwrap().tau;
        let f = Vector2::new(3.0, -2.0);
        let expected = m.gravity(&inp.q)
            - Vec4::from(ks).component_mul(&inp.qd)
            - m.jacobian(&inp.q).transpose() * f;
        assert!((tau - expected).amax() < 1e-9, "{tau:?} vs {expected:?}");
        let x = m.forward_kinematics(&inp.q);
        assert_eq!(law.reference_model_position(), Some([x[0], x[1], 0.0]));
    }
}
