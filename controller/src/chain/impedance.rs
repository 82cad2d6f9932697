//! Impedance control of an n-joint chain on a 3-D tip position task: the law of
//! [`crate::impedance`] (seed 001 ch. 2, eqs. 10–11, in the standard form of
//! docs/control.md) with the first three rows of the tip Jacobian.
//!
//! The reference model `m Ẍ_m + c Ẋ_m + k (X_m − X_eq) = f_ext` (eq. 10, f_ext the
//! plant's measured tip force) starts at rest at the tip, and the tip follows it:
//! `X̃ = X − X_m`, `Ẋ_r = Ẋ_m − λX̃`, `q̇_r = J⁺Ẋ_r`, `q̈_r = J̇⁺Ẋ_r + J⁺Ẍ_r`,
//! `s = q̇ − q̇_r`, `τ = M q̈_r + C q̇_r + G − K s − Jᵀf_ext`, with `J⁺ = Jᵀ(JJᵀ)⁻¹`.
//!
//! Closed loop `M ṡ + C s + K s = 0`: s → 0, then `d/dt X̃ = −λX̃`, so X → X_m and a
//! constant force deflects the tip by f/k (the reference model's compliance).
//! Redundancy (n > 3): q̇_r has no null-space part, so `N s = N q̇` and `−K s` damps
//! every self-motion (`N = 1 − J⁺J`); the posture in the null space is held where
//! the damping stops it, not driven anywhere (docs/control.md says why).
//!
//! `degrade = "no-inertia"` (`τ = G − K s − Jᵀf_ext`) exists so tests can check that
//! a scenario's expectations notice the missing `M q̈_r + C q̇_r`.

// Index loops over the leading n joints mirror the subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

use hilo_model::rbd::spatial::Vec3;
use hilo_model::rbd::{self, Data, Hessian, Model, MAX_DOF};
use shared::scenario::{ImpedanceForm, ReferenceModel};

use super::{finite_n, gains, uniform_n, ChainCommand, ChainInput, ChainLaw, Jv};
use crate::law::{ControlError, Tunable};

/// `det(JJᵀ)` at or below this is singular (w ≤ 1e-6 m²): no pseudo-inverse.
const SINGULAR_DET: f64 = 1e-12;
/// Longest step the reference model integrates over at once (as the 4-DOF law).
const MAX_STEP_S: f64 = 0.1;

/// The two forms an n-joint chain runs (the literal eq. 11 is a 4-DOF study only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainImpedanceForm {
    Standard,
    NoInertia,
}

impl ChainImpedanceForm {
    /// `None` for the literal eq. 11.
    pub fn from_form(form: ImpedanceForm) -> Option<Self> {
        match form {
            ImpedanceForm::Standard => Some(Self::Standard),
            ImpedanceForm::NoInertia => Some(Self::NoInertia),
            ImpedanceForm::SeedEq11 { .. } => None,
        }
    }
}

/// The reference model's state (None before the first update of a run).
#[derive(Clone, Copy, Debug)]
struct ModelState {
    x: Vec3,
    xd: Vec3,
    t: f64,
}

#[derive(Clone, Debug)]
pub struct ImpedanceN {
    model: Model,
    data: Data,
    hs: Hessian,
    ks: Jv,
    lambda: f64,
    mass: f64,
    damping: f64,
    stiffness: f64,
    x_eq: Vec3,
    form: ChainImpedanceForm,
    state: Option<ModelState>,
    cmd: ChainCommand,
}

impl ImpedanceN {
    /// `ks`: one gain per joint of `model`; `x_eq`: the regulated tip point (root frame).
    pub fn new(
        model: Model,
        ks: &[f64],
        lambda: f64,
        reference: &ReferenceModel,
        x_eq: [f64; 3],
    ) -> Self {
        // A task-space law has no joint reference: "absent", never a fake 0.
        let cmd = ChainCommand {
            x_des: Some(x_eq),
            ..ChainCommand::default()
        };
        ImpedanceN {
            data: Data::new(&model),
            hs: Hessian::new(&model),
            model,
            ks: gains(ks),
            lambda,
            mass: reference.mass,
            damping: reference.damping,
            stiffness: reference.stiffness,
            x_eq: Vec3::from(x_eq),
            form: ChainImpedanceForm::Standard,
            state: None,
            cmd,
        }
    }

    pub fn with_form(mut self, form: ChainImpedanceForm) -> Self {
        self.form = form;
        self
    }

    /// `Ẍ_m` of eq. 10 at (X_m, Ẋ_m) under force f.
    #[inline]
    fn model_accel(&self, x_m: &Vec3, xd_m: &Vec3, f: &Vec3) -> Vec3 {
        (f - xd_m * self.damping - (x_m - self.x_eq) * self.stiffness) / self.mass
    }

    /// The reference model advanced to `t` from its last state (semi-implicit Euler:
    /// exact steady state, stable for dt·√(k/m) < 2), or at rest at the tip `x` on the
    /// first update of a run.
    fn advance_model(&self, t: f64, x: Vec3, f: &Vec3) -> ModelState {
        match self.state {
            Some(s) if t > s.t && t - s.t <= MAX_STEP_S => {
                let dt = t - s.t;
                let xd = s.xd + self.model_accel(&s.x, &s.xd, f) * dt;
                ModelState {
                    x: s.x + xd * dt,
                    xd,
                    t,
                }
            }
            // Time stood still, jumped back or far ahead without a `start`: hold the
            // model rather than integrate over a gap that is not motion.
            Some(s) => ModelState { t, ..s },
            None => ModelState {
                x,
                xd: Vec3::zeros(),
                t,
            },
        }
    }
}

impl ChainLaw for ImpedanceN {
    fn name(&self) -> &'static str {
        "impedance"
    }
    fn model(&self) -> &Model {
        &self.model
    }
    /// The reference model restarts at rest where the arm is at the next update.
    fn start(&mut self, _initial: &ChainInput) {
        self.state = None;
    }
    fn reference_model_position(&self) -> Option<[f64; 3]> {
        self.state.map(|s| s.x.into())
    }

    fn tunables(&self) -> &'static [Tunable] {
        crate::impedance::TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform_n(&self.ks[..self.model.nv()]),
            1 => self.lambda,
            2 => self.stiffness,
            _ => self.damping,
        }
    }
    fn set_param(&mut self, i: usize, v: f64) {
        let n = self.model.nv();
        match i {
            0 => self.ks[..n].fill(v),
            1 => self.lambda = v,
            2 => self.stiffness = v,
            _ => self.damping = v,
        }
    }

    #[inline]
    fn update(&mut self, x: &ChainInput, _period: f64) -> Result<&ChainCommand, ControlError> {
        let n = self.model.nv();
        if x.n != n {
            return Err(ControlError::WrongLength);
        }
        x.check()?;
        let (q, qd) = (x.q(), x.qd());
        let f = Vec3::from(x.f_ext);
        rbd::position_jacobian(&self.model, &mut self.data, q, qd, &mut self.hs);
        if !rbd::pseudo_inverse(&mut self.hs, SINGULAR_DET) {
            return Err(ControlError::Singular);
        }
        let (p, p_dot) = (self.hs.p, self.hs.p_dot);
        let m = self.advance_model(x.t, p, &f);
        let xdd_m = self.model_accel(&m.x, &m.xd, &f);
        let xr_d = m.xd - (p - m.x) * self.lambda;
        let xr_dd = xdd_m - (p_dot - m.xd) * self.lambda;
        let (mut qr_d, mut qr_dd, mut s) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
        for j in 0..n {
            qr_d[j] = self.hs.jpinv[j].dot(&xr_d);
            qr_dd[j] = self.hs.jpinv_dot[j].dot(&xr_d) + self.hs.jpinv[j].dot(&xr_dd);
            s[j] = qd[j] - qr_d[j];
        }
        let mut tau = [0.0; MAX_DOF];
        let model_terms = match self.form {
            // M q̈_r + C(q, q̇) q̇_r + G in one recursive pass.
            ChainImpedanceForm::Standard => {
                rbd::reference_torque(&self.model, &mut self.data, q, qd, &qr_d[..n], &qr_dd[..n])
            }
            ChainImpedanceForm::NoInertia => {
                rbd::generalized_gravity(&self.model, &mut self.data, q)
            }
        };
        tau[..n].copy_from_slice(model_terms);
        for j in 0..n {
            tau[j] -= self.ks[j] * s[j] + self.hs.jp[j].dot(&f);
        }
        finite_n(&tau[..n])?;
        if !m.x.iter().chain(m.xd.iter()).all(|v| v.is_finite()) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.state = Some(m);
        self.cmd.tau = tau;
        Ok(&self.cmd)
    }
}
