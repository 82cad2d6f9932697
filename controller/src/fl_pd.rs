//! Feedback linearisation + PD (seed 001 ch. 2, eq. 13):
//! `τ = M(q)(q̈_d + K_P e + K_D ė) + C(q, q̇) q̇ + G(q)`, `e = q_d − q`.
//!
//! With an exact model the closed loop is `ë + K_D ė + K_P e = 0` for each joint:
//! exponentially stable for any positive diagonal gains.
//!
//! The degraded form `no-inertia` (`τ = K_P e + K_D ė + G(q)`, PD + gravity) exists
//! so that a scenario's expectations can be shown to fail for a law without M and C.

use hilo_model::model::{RobotModel, Vec4};
use shared::scenario::FlPdForm;

use crate::law::{finite, uniform, Command, ControlError, ControlLaw, LawInput, Tunable};
use crate::trajectory::JointTrajectory;

#[derive(Clone, Debug)]
pub struct FlPd<R, const TD: usize, const NP: usize> {
    model: R,
    kp: Vec4,
    kd: Vec4,
    form: FlPdForm,
    trajectory: JointTrajectory,
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> FlPd<R, TD, NP> {
    pub fn new(model: R, kp: [f64; 4], kd: [f64; 4], trajectory: JointTrajectory) -> Self {
        FlPd {
            model,
            kp: Vec4::from(kp),
            kd: Vec4::from(kd),
            form: FlPdForm::Full,
            trajectory,
        }
    }

    /// The law with `form`'s model terms.
    pub fn with_form(mut self, form: FlPdForm) -> Self {
        self.form = form;
        self
    }
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> ControlLaw for FlPd<R, TD, NP> {
    fn name(&self) -> &'static str {
        "fl-pd"
    }

    /// Stateless between cycles: nothing to reset.
    fn start(&mut self, _initial: &LawInput) {}

    #[inline]
    fn update(&mut self, x: &LawInput, _period: f64) -> Result<Command, ControlError> {
        x.check()?;
        let d = self.trajectory.at(x.t);
        let e = d.q - x.q;
        let ed = d.qd - x.qd;
        let pd = self.kp.component_mul(&e) + self.kd.component_mul(&ed);
        let tau = match self.form {
            // Outer loop: the desired acceleration of the linearised double integrator;
            // inner loop: M v + C q̇ + G cancels the nonlinear dynamics.
            FlPdForm::Full => self.model.inverse_dynamics(&x.q, &x.qd, &(d.qdd + pd)),
            FlPdForm::NoInertia => pd + self.model.gravity(&x.q),
        };
        Ok(Command {
            tau: finite(tau)?,
            q_des: Some(d.q),
            x_des: None,
        })
    }

    fn tunables(&self) -> &'static [Tunable] {
        TUNABLES
    }
    fn param(&self, i: usize) -> f64 {
        match i {
            0 => uniform(&self.kp),
            _ => uniform(&self.kd),
        }
    }
    fn set_param(&mut self, i: usize, v: f64) {
        match i {
            0 => self.kp = Vec4::repeat(v),
            _ => self.kd = Vec4::repeat(v),
        }
    }
}

/// K_P and K_D of the outer loop (`ë + K_D ė + K_P e = 0`), every joint.
pub(crate) const TUNABLES: &[Tunable] = &[
    Tunable {
        name: "kp",
        unit: "1/s²",
        min: 0.0,
        max: 1e5,
    },
    Tunable {
        name: "kd",
        unit: "1/s",
        min: 0.0,
        max: 1e3,
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_model::model::Planar4;
    use hilo_model::params::Planar4Params;
    use shared::scenario::TrajectoryConfig;

    /// The full law's τ equals `M v + C q̇ + G` assembled here from the model's
    /// matrices; the degraded one `K_P e + K_D ė + G` — and the two differ.
    #[test]
    fn full_and_degraded_forms_match_their_formulas() {
        let m = Planar4::new(Planar4Params::preset("table-2.4").unwrap());
        let q0 = [0.3, 0.2, 0.1, 0.4];
        let tr = JointTrajectory::from_config(&TrajectoryConfig::Hold, q0);
        let kp = [100.0, 90.0, 80.0, 70.0];
        let kd = [20.0, 19.0, 18.0, 17.0];
        let x = LawInput {
            t: 0.3,
            q: Vec4::new(0.35, 0.1, 0.2, 0.3),
            qd: Vec4::new(0.5, -0.4, 0.3, 0.2),
            f_ext: [0.0; 3],
        };
        let e = Vec4::from(q0) - x.q;
        let ed = -x.qd;
        let pd = Vec4::from(kp).component_mul(&e) + Vec4::from(kd).component_mul(&ed);
        let g = m.gravity(&x.q);
        let full_expected = m.mass_matrix(&x.q) * pd + m.coriolis(&x.q, &x.qd) * x.qd + g;
        let mut full = FlPd::new(m.clone(), kp, kd, tr.clone());
        let mut deg = FlPd::new(m, kp, kd, tr).with_form(FlPdForm::NoInertia);
        let cf = full.update(&x, 1e-3).unwrap();
        let cd = deg.update(&x, 1e-3).unwrap();
        assert!((cf.tau - full_expected).amax() < 1e-9, "{:?}", cf.tau);
        assert!((cd.tau - (pd + g)).amax() < 1e-12);
        assert!((cf.tau - cd.tau).amax() > 1.0);
        assert_eq!(cf.q_des, Some(Vec4::from(q0)));
        assert_eq!(cf.x_des, None);
    }
}
