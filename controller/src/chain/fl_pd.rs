//! Feedback linearisation + PD for an n-joint chain:
//! `τ = M(q)(q̈_d + K_P e + K_D ė) + C(q, q̇) q̇ + G(q)`, computed as one RNEA pass
//! at the outer loop's acceleration (RNEA's velocity terms are `C q̇` for any
//! factorisation of C, so this is the law exactly, without forming M or C).
//! `degrade = "no-inertia"`: `τ = K_P e + K_D ė + G(q)`, as the 4-DOF law.

// Index loops over the leading n joints mirror the subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

use hilo_model::rbd::{self, Data, Model, MAX_DOF};
use shared::scenario::FlPdForm;

use super::{finite_n, gains, uniform_n, ChainCommand, ChainInput, ChainLaw, ChainTrajectory, Jv};
use crate::law::{ControlError, Tunable};

#[derive(Clone, Debug)]
pub struct FlPdN {
    model: Model,
    data: Data,
    kp: Jv,
    kd: Jv,
    form: FlPdForm,
    trajectory: ChainTrajectory,
    cmd: ChainCommand,
}

impl FlPdN {
    /// `kp`, `kd`: one gain per joint of `model`.
    pub fn new(model: Model, kp: &[f64], kd: &[f64], trajectory: ChainTrajectory) -> Self {
        FlPdN {
            data: Data::new(&model),
            model,
            kp: gains(kp),
            kd: gains(kd),
            form: FlPdForm::Full,
            trajectory,
            cmd: ChainCommand::default(),
        }
    }

    /// The law with `form`'s model terms.
    pub fn with_form(mut self, form: FlPdForm) -> Self {
        self.form = form;
        self
    }
}

impl ChainLaw for FlPdN {
    fn name(&self) -> &'static str {
        "fl-pd"
    }
    fn model(&self) -> &Model {
        &self.model
    }
    /// Stateless between cycles.
    fn start(&mut self, _initial: &ChainInput) {}

    fn tunables(&self) -> &'static [Tunable] {
        crate::fl_pd::TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        let n = self.model.nv();
        uniform_n(if i == 0 { &self.kp[..n] } else { &self.kd[..n] })
    }
    fn set_param(&mut self, i: usize, v: f64) {
        let n = self.model.nv();
        let gains = if i == 0 { &mut self.kp } else { &mut self.kd };
        gains[..n].fill(v);
    }

    #[inline]
    fn update(&mut self, x: &ChainInput, _period: f64) -> Result<&ChainCommand, ControlError> {
        x.check()?;
        let n = self.model.nv();
        let d = self.trajectory.at(x.t);
        let mut pd = [0.0; MAX_DOF];
        for i in 0..n {
            pd[i] = self.kp[i] * (d.q[i] - x.q[i]) + self.kd[i] * (d.qd[i] - x.qd[i]);
        }
        let mut tau = [0.0; MAX_DOF];
        match self.form {
            FlPdForm::Full => {
                let mut a = [0.0; MAX_DOF];
                for i in 0..n {
                    a[i] = d.qdd[i] + pd[i];
                }
                let t = rbd::rnea(&self.model, &mut self.data, x.q(), x.qd(), &a[..n]);
                tau[..n].copy_from_slice(t);
            }
            FlPdForm::NoInertia => {
                let g = rbd::generalized_gravity(&self.model, &mut self.data, x.q());
                for i in 0..n {
                    tau[i] = pd[i] + g[i];
                }
            }
        }
        finite_n(&tau[..n])?;
        self.cmd = ChainCommand {
            tau,
            q_des: Some(d.q),
            x_des: None,
        };
        Ok(&self.cmd)
    }
}
