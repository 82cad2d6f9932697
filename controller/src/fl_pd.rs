//! Feedback linearisation + PD (seed 001 ch. 2, eq. 13):
//! `τ = M(q)(q̈_d + K_P e + K_D ė) + C(q, q̇) q̇ + G(q)`, `e = q_d − q`.
//!
//! With an exact model the closed loop is `ë + K_D ė + K_P e = 0` for each joint:
//! exponentially stable for any positive diagonal gains.

use shared::model::{RobotModel, Vec4};

use crate::law::{finite, ControlError, ControlLaw, LawInput};
use crate::trajectory::JointTrajectory;

#[derive(Clone, Debug)]
pub struct FlPd<R, const TD: usize, const NP: usize> {
    model: R,
    kp: Vec4,
    kd: Vec4,
    trajectory: JointTrajectory,
    q_des: Vec4,
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> FlPd<R, TD, NP> {
    pub fn new(model: R, kp: [f64; 4], kd: [f64; 4], trajectory: JointTrajectory) -> Self {
        FlPd {
            model,
            kp: Vec4::from(kp),
            kd: Vec4::from(kd),
            trajectory,
            q_des: Vec4::zeros(),
        }
    }
}

impl<R: RobotModel<TD, NP>, const TD: usize, const NP: usize> ControlLaw for FlPd<R, TD, NP> {
    fn name(&self) -> &'static str {
        "fl-pd"
    }

    #[inline]
    fn update(&mut self, x: &LawInput) -> Result<Vec4, ControlError> {
        x.check()?;
        let d = self.trajectory.at(x.t);
        let e = d.q - x.q;
        let ed = d.qd - x.qd;
        self.q_des = d.q;
        // Outer loop: the desired acceleration of the linearised double integrator.
        let v = d.qdd + self.kp.component_mul(&e) + self.kd.component_mul(&ed);
        // Inner loop: M v + C q̇ + G cancels the nonlinear dynamics.
        finite(self.model.inverse_dynamics(&x.q, &x.qd, &v))
    }

    fn q_des(&self) -> Vec4 {
        self.q_des
    }
}
