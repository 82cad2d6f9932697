//! Configure time: from a scenario to a concrete (model, law) pair, statically
//! dispatched. Callers pass a [`LawVisitor`], which is monomorphised for each robot
//! and law, so the loop itself never goes through a vtable.

use shared::error::{HiloError, Result};
use shared::model::{Planar4, Quanser4, RobotModel, Vec4};
use shared::params::RobotParams;
use shared::scenario::{ControllerKind, Scenario, TrajectoryConfig};

use crate::adaptive_joint::AdaptiveJoint;
use crate::adaptive_task::AdaptiveTask;
use crate::fl_pd::FlPd;
use crate::impedance::Impedance;
use crate::law::ControlLaw;
use crate::redundancy::SubTaskLaw;
use crate::task_trajectory::TaskTrajectory;
use crate::trajectory::JointTrajectory;

/// Options that are not in the scenario file.
#[derive(Clone, Copy, Debug)]
pub struct BuildOptions {
    /// `false`: Ψ = 0 (the comparison run of the manipulability experiment).
    pub subtask: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions { subtask: true }
    }
}

/// What to do with the configured law.
pub trait LawVisitor {
    type Out;
    fn visit<R, L, const TD: usize, const NP: usize>(self, model: R, law: L) -> Self::Out
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw;
}

/// Build the scenario's law on its robot and hand both to `v`.
pub fn with_law<V: LawVisitor>(sc: &Scenario, opts: BuildOptions, v: V) -> Result<V::Out> {
    let c = &sc.controller;
    let joint = JointTrajectory::from_config(&sc.trajectory, sc.q0);
    let missing = |what: &str| {
        HiloError::config(
            &sc.file,
            "controller",
            format!("controller `{}` needs {what}", c.kind.as_str()),
        )
    };
    match (&sc.robot, c.kind) {
        (RobotParams::Planar4(p), kind) => {
            let m = Planar4::new(p.clone());
            match kind {
                ControllerKind::FlPd => Ok(v.visit(m.clone(), FlPd::new(m, c.kp, c.kd, joint))),
                ControllerKind::AdaptiveJoint => {
                    let ad = c
                        .adaptation
                        .as_ref()
                        .ok_or_else(|| missing("[adaptation]"))?;
                    Ok(v.visit(m.clone(), AdaptiveJoint::new(m, c.kp, c.kd, ad, joint)))
                }
                ControllerKind::AdaptiveTask => {
                    let ad = c
                        .adaptation
                        .as_ref()
                        .ok_or_else(|| missing("[adaptation]"))?;
                    let x0 = m.forward_kinematics(&Vec4::from(sc.q0));
                    let tr = TaskTrajectory::from_config(&sc.trajectory, [x0[0], x0[1]])
                        .ok_or_else(|| missing("a task-space trajectory"))?;
                    let mut law = AdaptiveTask::new(
                        m.clone(),
                        c.ks,
                        c.lambda,
                        c.kx,
                        SubTaskLaw::from_config(&c.subtask),
                        ad,
                        tr,
                    );
                    law.set_subtask_enabled(opts.subtask);
                    Ok(v.visit(m, law))
                }
                ControllerKind::Impedance => {
                    let rm = c
                        .reference_model
                        .as_ref()
                        .ok_or_else(|| missing("a reference model"))?;
                    let TrajectoryConfig::Point { x } = sc.trajectory else {
                        return Err(missing("a `point` trajectory (X_eq)"));
                    };
                    Ok(v.visit(m.clone(), Impedance::new(m, c.ks, c.lambda, rm, x)))
                }
            }
        }
        (RobotParams::Quanser4(p), kind) => {
            let m = Quanser4::new(p.clone());
            match kind {
                ControllerKind::FlPd => Ok(v.visit(m.clone(), FlPd::new(m, c.kp, c.kd, joint))),
                ControllerKind::AdaptiveJoint => {
                    let ad = c
                        .adaptation
                        .as_ref()
                        .ok_or_else(|| missing("[adaptation]"))?;
                    Ok(v.visit(m.clone(), AdaptiveJoint::new(m, c.kp, c.kd, ad, joint)))
                }
                // The scenario validation rejects these (the arm is not redundant).
                ControllerKind::AdaptiveTask | ControllerKind::Impedance => {
                    Err(missing("the redundant planar4 arm"))
                }
            }
        }
    }
}
