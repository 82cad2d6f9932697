//! The adaptive task-space law with redundancy resolution for any serial arm of n ≤ 16
//! joints on the rigid-body model (`hilo_model::rbd`): the 4-DOF law of
//! [`crate::adaptive_task`] (seed 001 ch. 2, eqs. 2–6, in the corrected form of
//! docs/control.md) on a 3-D position task, null space of dimension n − 3:
//!
//! `e = x_d − x`, `u = ẋ_d + λe`, `q̇_r = J⁺u + NΨ`, `q̈_r = J̇⁺u + J⁺u̇ + ṄΨ + NΨ̇`,
//! `s = q̇ − q̇_r`, `τ = Y(q, q̇, q̇_r, q̈_r) Θ̂ − K s + k_x Jᵀe`, `Θ̂̇ = −Γ Yᵀ s`,
//!
//! J the first three rows of the tip Jacobian, `J⁺ = Jᵀ(JJᵀ)⁻¹`, `N = 1 − J⁺J`,
//! Θ̂ ∈ R^{10n} the standard inertial parameters of `Model::parameters`, Ψ the
//! sub-tasks of [`crate::subtask_n`]. The same Lyapunov argument holds
//! (`V̇ = −sᵀKs − λk_x eᵀe`), so Ψ shapes only the null-space motion.
//!
//! N is never formed: `NΨ = Ψ − J⁺(JΨ)` and `ṄΨ = −J̇⁺(JΨ) − J⁺(J̇Ψ)` cost O(n), so
//! `q̇_r,ⱼ = J⁺ⱼ·(u − JΨ) + Ψⱼ` and `q̈_r,ⱼ = J̇⁺ⱼ·(u − JΨ) + J⁺ⱼ·(u̇ − J̇Ψ − JΨ̇) + Ψ̇ⱼ`.
//!
//! The API is on slices; everything is allocated by [`AdaptiveTaskN::new`], and
//! [`AdaptiveTaskN::update`] neither allocates nor panics (wrong lengths and
//! non-finite numbers are [`ControlError`]s, the state then unchanged).

use hilo_model::rbd::spatial::Vec3;
use hilo_model::rbd::{self, Data, Hessian, Model, MAX_DOF, MAX_PARAMS};

use crate::law::ControlError;

mod access;
use crate::subtask_n::{JointRangeCost, SubTaskGains};

/// `det(JJᵀ)` at or below this is singular (w ≤ 1e-6 m²): no pseudo-inverse.
const SINGULAR_DET: f64 = 1e-12;
/// Longest gap the estimate integrates over (as [`crate::adaptation`]).
const MAX_STEP_S: f64 = 0.1;

/// Desired tip position, velocity and acceleration in the root frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskPoint {
    pub x: [f64; 3],
    pub xd: [f64; 3],
    pub xdd: [f64; 3],
}

/// Gains and the estimate's start. Lengths: `ks` n, `gamma` and `theta_hat0` 10n.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveTaskNConfig {
    pub ks: Vec<f64>,
    pub lambda: f64,
    pub kx: f64,
    pub gamma: Vec<f64>,
    pub theta_hat0: Vec<f64>,
    pub subtask: SubTaskGains,
}

/// A configuration that does not fit the model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("adaptive-task-n: {field} has {got} entries, the model needs {want}")]
    Length {
        field: &'static str,
        got: usize,
        want: usize,
    },
    #[error("adaptive-task-n: the model has {0} joints; a 3-D task needs 3 to {MAX_DOF}")]
    Joints(usize),
    #[error("adaptive-task-n: {0} must be finite and ≥ 0")]
    Gain(&'static str),
}

/// What the last update computed (for tests and telemetry).
#[derive(Clone, Copy, Debug, Default)]
pub struct LastUpdate {
    pub e: [f64; 3],
    /// Manipulability at q (computed whether or not the sub-task uses it).
    pub w: f64,
    pub qr_d: [f64; MAX_DOF],
    pub qr_dd: [f64; MAX_DOF],
    pub s: [f64; MAX_DOF],
}

#[derive(Clone, Debug)]
pub struct AdaptiveTaskN {
    model: Model,
    data: Data,
    hs: Hessian,
    limits: JointRangeCost,
    n: usize,
    ks: [f64; MAX_DOF],
    lambda: f64,
    kx: f64,
    subtask: SubTaskGains,
    subtask_enabled: bool,
    gamma: [f64; MAX_PARAMS],
    initial: [f64; MAX_PARAMS],
    theta_hat: [f64; MAX_PARAMS],
    /// Θ̂̇ of the last committed update (integrated at the next one).
    rate: [f64; MAX_PARAMS],
    t_prev: Option<f64>,
    tau: [f64; MAX_DOF],
    last: LastUpdate,
}

fn copy_checked<const N: usize>(
    field: &'static str,
    v: &[f64],
    want: usize,
) -> Result<[f64; N], ConfigError> {
    if v.len() != want {
        return Err(ConfigError::Length {
            field,
            got: v.len(),
            want,
        });
    }
    let mut a = [0.0; N];
    a[..want].copy_from_slice(v);
    Ok(a)
}

impl AdaptiveTaskN {
    pub fn new(model: Model, cfg: &AdaptiveTaskNConfig) -> Result<Self, ConfigError> {
        let n = model.nv();
        if !(3..=MAX_DOF).contains(&n) {
            return Err(ConfigError::Joints(n));
        }
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        for (name, ok) in [
            ("lambda", nonneg(cfg.lambda)),
            ("kx", nonneg(cfg.kx)),
            ("ks", cfg.ks.iter().all(|k| nonneg(*k))),
            ("gamma", cfg.gamma.iter().all(|g| nonneg(*g))),
            ("subtask.manipulability", nonneg(cfg.subtask.manipulability)),
            ("subtask.joint_limits", nonneg(cfg.subtask.joint_limits)),
        ] {
            if !ok {
                return Err(ConfigError::Gain(name));
            }
        }
        let initial = copy_checked("theta_hat0", &cfg.theta_hat0, 10 * n)?;
        Ok(AdaptiveTaskN {
            data: Data::new(&model),
            hs: Hessian::new(&model),
            limits: JointRangeCost::new(&model),
            n,
            ks: copy_checked("ks", &cfg.ks, n)?,
            lambda: cfg.lambda,
            kx: cfg.kx,
            subtask: cfg.subtask,
            subtask_enabled: true,
            gamma: copy_checked("gamma", &cfg.gamma, 10 * n)?,
            initial,
            theta_hat: initial,
            rate: [0.0; MAX_PARAMS],
            t_prev: None,
            tau: [0.0; MAX_DOF],
            last: LastUpdate::default(),
            model,
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Ψ = 0 when off: the comparison run of the sub-task experiments.
    pub fn set_subtask_enabled(&mut self, on: bool) {
        self.subtask_enabled = on;
    }

    /// A new run: Θ̂ back to Θ̂(0), nothing left to integrate.
    pub fn start(&mut self) {
        self.theta_hat = self.initial;
        self.rate = [0.0; MAX_PARAMS];
        self.t_prev = None;
    }

    pub fn theta_hat(&self) -> &[f64] {
        &self.theta_hat[..10 * self.n]
    }

    pub fn last(&self) -> &LastUpdate {
        &self.last
    }

    /// `(q̇_r, q̈_r)` into `last`, from the kinematics at (q, q̇) and the target;
    /// `Err(Singular)` where JJᵀ is not invertible.
    fn reference(&mut self, q: &[f64], qd: &[f64], target: &TaskPoint) -> Result<(), ControlError> {
        let n = self.n;
        let want_w = self.subtask_enabled && self.subtask.manipulability > 0.0;
        // The gradient needs only J_p, J̇_p and J⁺ (rbd::manipulability, O(n)), not the
        // n² Hessian columns.
        rbd::position_jacobian(&self.model, &mut self.data, q, qd, &mut self.hs);
        if !rbd::pseudo_inverse(&mut self.hs, SINGULAR_DET) {
            return Err(ControlError::Singular);
        }
        let hs = &self.hs;
        let (mut psi, mut psi_d) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        self.last.w = hs.det.sqrt();
        if want_w {
            let k = self.subtask.manipulability;
            rbd::manipulability_gradient_from_jacobian(hs, &mut psi[..n], &mut psi_d[..n]);
            for i in 0..n {
                psi[i] *= k;
                psi_d[i] *= k;
            }
        }
        if self.subtask_enabled && self.subtask.joint_limits > 0.0 {
            let k = -self.subtask.joint_limits;
            self.limits
                .add_gradient(q, qd, k, &mut psi[..n], &mut psi_d[..n]);
        }
        let xd = Vec3::from(target.xd);
        let e = Vec3::from(target.x) - hs.p;
        let e_dot = xd - hs.p_dot;
        let u = xd + e * self.lambda;
        let u_dot = Vec3::from(target.xdd) + e_dot * self.lambda;
        // JΨ, J̇Ψ, JΨ̇.
        let (mut j_psi, mut jd_psi, mut j_psid) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        for i in 0..n {
            j_psi += hs.jp[i] * psi[i];
            jd_psi += hs.jp_dot[i] * psi[i];
            j_psid += hs.jp[i] * psi_d[i];
        }
        let a = u - j_psi;
        let b = u_dot - jd_psi - j_psid;
        for i in 0..n {
            self.last.qr_d[i] = hs.jpinv[i].dot(&a) + psi[i];
            self.last.qr_dd[i] = hs.jpinv_dot[i].dot(&a) + hs.jpinv[i].dot(&b) + psi_d[i];
        }
        self.last.e = e.into();
        Ok(())
    }

    /// The joint torque for state (t, q, q̇) and target; advances Θ̂.
    pub fn update(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        target: &TaskPoint,
    ) -> Result<&[f64], ControlError> {
        let n = self.n;
        if q.len() != n || qd.len() != n {
            return Err(ControlError::WrongLength);
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(t.is_finite()
            && finite(q)
            && finite(qd)
            && finite(&target.x)
            && finite(&target.xd)
            && finite(&target.xdd))
        {
            return Err(ControlError::NonFiniteInput);
        }
        let np = 10 * n;
        let mut theta = self.theta_hat;
        if let Some(tp) = self.t_prev {
            if t > tp && t - tp <= MAX_STEP_S {
                for (th, r) in theta[..np].iter_mut().zip(&self.rate[..np]) {
                    *th += r * (t - tp);
                }
            }
        }
        self.reference(q, qd, target)?;
        let last = &mut self.last;
        for ((s, v), r) in last.s.iter_mut().zip(qd).zip(&last.qr_d) {
            *s = v - r;
        }
        // τ = Y Θ̂ − K s + k_x Jᵀe and Θ̂̇ = −Γ Yᵀ s, with Y Θ̂ and Yᵀ s from the O(n)
        // recursions (Y itself is never formed).
        let (mut tau, mut rate) = ([0.0; MAX_DOF], [0.0; MAX_PARAMS]);
        rbd::regressor_products(
            &self.model,
            &mut self.data,
            q,
            qd,
            &last.qr_d[..n],
            &last.qr_dd[..n],
            &theta[..np],
            &last.s[..n],
            &mut tau[..n],
            &mut rate[..np],
        );
        let e = Vec3::from(last.e) * self.kx;
        for (i, t) in tau[..n].iter_mut().enumerate() {
            *t += -self.ks[i] * last.s[i] + self.hs.jp[i].dot(&e);
        }
        for (r, g) in rate[..np].iter_mut().zip(&self.gamma[..np]) {
            *r *= -g;
        }
        if !(finite(&tau[..n]) && finite(&rate[..np])) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.theta_hat = theta;
        self.rate = rate;
        self.t_prev = Some(t);
        self.tau = tau;
        Ok(&self.tau[..n])
    }
}
