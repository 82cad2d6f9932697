//! Configure time: from a scenario to a concrete (model, law) pair, statically
//! dispatched. Callers pass a [`LawVisitor`], which is monomorphised for each robot
//! and law, so the loop itself never goes through a vtable.

use shared::error::{HiloError, Result};
use shared::model::{Planar4, Quanser4, RobotModel, Vec4};
use shared::params::RobotParams;
use shared::scenario::{AdaptationConfig, ControllerKind, Scenario, TrajectoryConfig};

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
        L: ControlLaw + Clone;
}

/// Build the scenario's law on its robot and hand both to `v`.
pub fn with_law<V: LawVisitor>(sc: &Scenario, opts: BuildOptions, v: V) -> Result<V::Out> {
    let c = &sc.controller;
    let joint = JointTrajectory::from_config(&sc.trajectory, sc.q0);
    let missing = |what: &str| needs(sc, what);
    // The adaptive laws need their [adaptation]; fl-pd and impedance have none.
    let adaptation = match c.kind {
        ControllerKind::AdaptiveJoint | ControllerKind::AdaptiveTask => Some(
            c.adaptation
                .as_ref()
                .ok_or_else(|| missing("[adaptation]"))?,
        ),
        _ => None,
    };
    match (&sc.robot, c.kind) {
        (RobotParams::Planar4(p), ControllerKind::FlPd | ControllerKind::AdaptiveJoint) => Ok(
            joint_space_law(sc, Planar4::new(p.clone()), joint, adaptation, v),
        ),
        (RobotParams::Quanser4(p), ControllerKind::FlPd | ControllerKind::AdaptiveJoint) => Ok(
            joint_space_law(sc, Quanser4::new(p.clone()), joint, adaptation, v),
        ),
        (RobotParams::Planar4(p), ControllerKind::AdaptiveTask) => {
            let m = Planar4::new(p.clone());
            let ad = adaptation.ok_or_else(|| missing("[adaptation]"))?;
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
            )
            .with_task_term(c.task_term);
            law.set_subtask_enabled(opts.subtask);
            Ok(v.visit(m, law))
        }
        (RobotParams::Planar4(p), ControllerKind::Impedance) => {
            let m = Planar4::new(p.clone());
            let rm = c
                .reference_model
                .as_ref()
                .ok_or_else(|| missing("a reference model"))?;
            let TrajectoryConfig::Point { x } = sc.trajectory else {
                return Err(missing("a `point` trajectory (X_eq)"));
            };
            let law = Impedance::new(m.clone(), c.ks, c.lambda, rm, x).with_form(c.impedance_form);
            Ok(v.visit(m, law))
        }
        // The scenario validation rejects these (the arm is not redundant).
        (RobotParams::Quanser4(_), ControllerKind::AdaptiveTask | ControllerKind::Impedance) => {
            Err(missing("the redundant planar4 arm"))
        }
    }
}

/// The configuration error "controller `kind` needs `what`".
fn needs(sc: &Scenario, what: &str) -> HiloError {
    HiloError::config(
        &sc.file,
        "controller",
        format!("controller `{}` needs {what}", sc.controller.kind.as_str()),
    )
}

/// The joint-space laws, which every robot supports: adaptive-joint when given its
/// adaptation settings, fl-pd otherwise.
fn joint_space_law<V, R, const TD: usize, const NP: usize>(
    sc: &Scenario,
    m: R,
    joint: JointTrajectory,
    adaptation: Option<&AdaptationConfig>,
    v: V,
) -> V::Out
where
    V: LawVisitor,
    R: RobotModel<TD, NP> + Clone,
{
    let c = &sc.controller;
    match adaptation {
        Some(ad) => v.visit(m.clone(), AdaptiveJoint::new(m, c.kp, c.kd, ad, joint)),
        None => v.visit(
            m.clone(),
            FlPd::new(m, c.kp, c.kd, joint).with_form(c.fl_pd_form),
        ),
    }
}
