//! What the live plant simulates, behind one trait so the cycle loop (plant/src/live.rs)
//! is the same for every robot: [`SeedPhysics`] is the seed robots' closed-form model
//! with the 4-DOF fallback and RK4 (numbers unchanged), [`ChainPhysics`] a URDF chain
//! of n joints on the generic algorithms (ABA in RK4), with the URDF's effort limits
//! as torque limits and its position and velocity limits enforced after every sub-step
//! (plant/src/joint_limits.rs). Both are allocation-free
//! per cycle and statically dispatched.

use hilo_model::model::{RobotModel, Vec4, NDOF};
use hilo_model::rbd::{self, Data, Model, MAX_DOF};
use shared::scenario::{FallbackConfig, SafeTorque, Scenario};

use crate::external_force::joint_torque;
use crate::fallback::{validate, Applied, Fallback, Fault};
use crate::integrator::rk4_substeps;
use crate::joint_limits::{JointLimits, LimitCycles};
use crate::offline::urdf_simulate::{rk4_step, State};

/// How the fallback ended up this cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Not the controller's torque.
    pub fallback: bool,
    /// The safe torque (hold time exhausted).
    pub safe_mode: bool,
}

pub trait Physics {
    fn name(&self) -> &str;
    fn n(&self) -> usize;
    fn task_dim(&self) -> usize;
    /// The true Θ (configure time).
    fn theta(&self) -> Vec<f64>;
    fn q(&self) -> &[f64];
    fn qd(&self) -> &[f64];
    /// The torque integrated over the last interval.
    fn tau_prev(&self) -> &[f64];
    /// Control periods in which a joint limit acted (the seed robots have none).
    fn limit_cycles(&self) -> LimitCycles {
        LimitCycles::default()
    }
    /// Check a controller torque of `n()` entries against the policy; a good one is
    /// kept for [`Self::advance`].
    fn check(&mut self, tau: &[f64]) -> Result<(), Fault>;
    /// Apply the fallback policy (`Ok`: the torque [`Self::check`] kept) plus the
    /// environment's Jᵀf, and integrate over `dt` in `substeps` RK4 steps.
    fn advance(
        &mut self,
        input: Result<(), Fault>,
        f_ext: &[f64; 3],
        dt: f64,
        substeps: usize,
    ) -> Outcome;
}

/// A seed robot: exactly the 4-DOF plant's physics (`TD`, `NP`: the model's task
/// dimension and parameter count).
pub struct SeedPhysics<R, const TD: usize, const NP: usize> {
    model: R,
    q: Vec4,
    qd: Vec4,
    tau_prev: Vec4,
    fb: Fallback,
    checked: Vec4,
}

impl<R, const TD: usize, const NP: usize> SeedPhysics<R, TD, NP> {
    pub fn new(model: R, sc: &Scenario) -> Self {
        SeedPhysics {
            model,
            q: Vec4::from(sc.q0.four()),
            qd: Vec4::from(sc.qd0.four()),
            tau_prev: Vec4::zeros(),
            fb: Fallback::new(sc.fallback.clone(), sc.run.dt()),
            checked: Vec4::zeros(),
        }
    }
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> Physics for SeedPhysics<R, TD, NP> {
    fn name(&self) -> &str {
        self.model.name()
    }
    fn n(&self) -> usize {
        NDOF
    }
    fn task_dim(&self) -> usize {
        TD
    }
    fn theta(&self) -> Vec<f64> {
        self.model.theta().iter().copied().collect()
    }
    fn q(&self) -> &[f64] {
        self.q.as_slice()
    }
    fn qd(&self) -> &[f64] {
        self.qd.as_slice()
    }
    fn tau_prev(&self) -> &[f64] {
        self.tau_prev.as_slice()
    }
    fn check(&mut self, tau: &[f64]) -> Result<(), Fault> {
        let tau = <&[f64; NDOF]>::try_from(tau).map_err(|_| Fault::NonFinite)?;
        self.checked = validate(tau, &self.fb.limits())?;
        Ok(())
    }
    fn advance(
        &mut self,
        input: Result<(), Fault>,
        f_ext: &[f64; 3],
        dt: f64,
        substeps: usize,
    ) -> Outcome {
        let Applied {
            tau,
            fallback,
            safe_mode,
        } = self
            .fb
            .apply(input.map(|()| self.checked), &self.model, &self.q, &self.qd);
        // The controller's torque passed validation; the environment's Jᵀ f is physics.
        let tau_total = tau + joint_torque(&self.model, &self.q, f_ext);
        let (qn, qdn) = rk4_substeps(&self.model, &self.q, &self.qd, &tau_total, dt, substeps);
        self.q = qn;
        self.qd = qdn;
        self.tau_prev = tau;
        Outcome {
            fallback,
            safe_mode,
        }
    }
}

/// Largest fraction of a joint's velocity the held safe damping removes per period
/// (as the 4-DOF fallback: plant/src/fallback.rs explains why the cap).
const SAFE_DAMPING_PER_PERIOD: f64 = 0.5;

/// A URDF chain of n joints.
pub struct ChainPhysics {
    model: Model,
    data: Data,
    n: usize,
    q: State,
    qd: State,
    tau_prev: State,
    checked: State,
    /// Per joint: the smaller of `fallback.torque_limit` and the URDF's effort limit.
    limit: State,
    damping: State,
    joint_limits: JointLimits,
    cfg: FallbackConfig,
    period_s: f64,
    last_good: State,
    have_good: bool,
    bad_streak: u64,
}

impl ChainPhysics {
    pub fn new(model: Model, sc: &Scenario) -> Self {
        let n = model.nv();
        let fill = |xs: &[f64]| {
            let mut v = [0.0; MAX_DOF];
            v[..n].copy_from_slice(&xs[..n]);
            v
        };
        let mut limit = fill(sc.fallback.torque_limit.as_slice());
        for (l, j) in limit.iter_mut().zip(&model.joints) {
            if j.limits.effort.is_finite() && j.limits.effort > 0.0 {
                *l = l.min(j.limits.effort);
            }
        }
        ChainPhysics {
            data: Data::new(&model),
            n,
            q: fill(sc.q0.as_slice()),
            qd: fill(sc.qd0.as_slice()),
            tau_prev: [0.0; MAX_DOF],
            checked: [0.0; MAX_DOF],
            limit,
            damping: fill(sc.fallback.damping.as_slice()),
            joint_limits: JointLimits::new(&model),
            cfg: sc.fallback.clone(),
            period_s: sc.run.dt(),
            last_good: [0.0; MAX_DOF],
            have_good: false,
            bad_streak: 0,
            model,
        }
    }

    /// The 4-DOF fallback's state machine: hold the last good torque for
    /// `hold_cycles`, then the safe torque.
    fn apply(&mut self, input: Result<(), Fault>) -> (State, Outcome) {
        match input {
            Ok(()) => {
                self.last_good = self.checked;
                self.have_good = true;
                self.bad_streak = 0;
                let o = Outcome {
                    fallback: false,
                    safe_mode: false,
                };
                (self.checked, o)
            }
            Err(_) => {
                self.bad_streak += 1;
                if self.have_good && self.bad_streak <= self.cfg.hold_cycles {
                    let o = Outcome {
                        fallback: true,
                        safe_mode: false,
                    };
                    (self.last_good, o)
                } else {
                    let o = Outcome {
                        fallback: true,
                        safe_mode: true,
                    };
                    (self.safe_torque(), o)
                }
            }
        }
    }

    /// Gravity compensation plus damping capped at ½·M_ii/T, or zero.
    fn safe_torque(&mut self) -> State {
        let n = self.n;
        let mut tau = [0.0; MAX_DOF];
        if self.cfg.safe == SafeTorque::Zero {
            return tau;
        }
        rbd::crba(&self.model, &mut self.data, &self.q[..n]);
        let mut cap = [0.0; MAX_DOF];
        for (i, c) in cap[..n].iter_mut().enumerate() {
            *c = SAFE_DAMPING_PER_PERIOD * self.data.m[(i, i)] / self.period_s;
        }
        let g = rbd::generalized_gravity(&self.model, &mut self.data, &self.q[..n]);
        for i in 0..n {
            tau[i] = g[i] - self.damping[i].min(cap[i]) * self.qd[i];
        }
        tau
    }
}

impl Physics for ChainPhysics {
    fn name(&self) -> &str {
        &self.model.name
    }
    fn n(&self) -> usize {
        self.n
    }
    fn task_dim(&self) -> usize {
        3
    }
    fn theta(&self) -> Vec<f64> {
        self.model.parameters()
    }
    fn q(&self) -> &[f64] {
        &self.q[..self.n]
    }
    fn qd(&self) -> &[f64] {
        &self.qd[..self.n]
    }
    fn tau_prev(&self) -> &[f64] {
        &self.tau_prev[..self.n]
    }
    fn limit_cycles(&self) -> LimitCycles {
        self.joint_limits.cycles()
    }
    fn check(&mut self, tau: &[f64]) -> Result<(), Fault> {
        if tau.len() != self.n {
            return Err(Fault::NonFinite);
        }
        for (i, t) in tau.iter().enumerate() {
            if !t.is_finite() {
                return Err(Fault::NonFinite);
            }
            if t.abs() > self.limit[i] {
                return Err(Fault::OverLimit);
            }
            self.checked[i] = *t;
        }
        Ok(())
    }
    fn advance(
        &mut self,
        input: Result<(), Fault>,
        f_ext: &[f64; 3],
        dt: f64,
        substeps: usize,
    ) -> Outcome {
        let n = self.n;
        let (tau, outcome) = self.apply(input);
        let mut total = tau;
        if f_ext.iter().any(|f| *f != 0.0) {
            // Jᵀ f with the tip Jacobian's linear rows (the force acts at the tip).
            rbd::tip_jacobian(&self.model, &mut self.data, &self.q[..n]);
            for (i, t) in total[..n].iter_mut().enumerate() {
                *t += (0..3).map(|r| self.data.j[(r, i)] * f_ext[r]).sum::<f64>();
            }
        }
        let h = dt / substeps.max(1) as f64;
        for _ in 0..substeps.max(1) {
            let (q0, qd0) = (self.q, self.qd);
            match rk4_step(&self.model, &mut self.data, &q0, &qd0, &total, h) {
                Some((q, qd)) => (self.q, self.qd) = (q, qd),
                None => break,
            }
            self.joint_limits
                .enforce(&q0, &qd0, h, &mut self.q, &mut self.qd);
        }
        self.joint_limits.end_period();
        self.tau_prev = tau;
        outcome
    }
}
