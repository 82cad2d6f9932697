//! Configure time: from a scenario to a concrete (model, law) pair, statically
//! dispatched. Callers pass a [`LawVisitor`], which is monomorphised for each robot
//! and law, so the loop itself never goes through a vtable.

use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::RobotParams;
use shared::error::{HiloError, Result};
use shared::scenario::{
    AdaptationConfig, AdaptiveTaskConfig, ControllerConfig as Law, FlPdForm, ImpedanceConfig,
    Scenario, SubTask, ThetaHat0, TrajectoryConfig,
};

use hilo_model::rbd::{self, Data, Model};

use crate::adaptive_joint::AdaptiveJoint;
use crate::adaptive_task::AdaptiveTask;
use crate::adaptive_task_n::{AdaptiveTaskN, AdaptiveTaskNConfig};
use crate::chain::{
    AdaptiveJointN, AdaptiveTaskChain, ChainImpedanceForm, ChainTaskTrajectory, ChainTrajectory,
    FlPdN, ImpedanceN,
};
use crate::fl_pd::FlPd;
use crate::impedance::Impedance;
use crate::law::ControlLaw;
use crate::redundancy::SubTaskLaw;
use crate::subtask_n::SubTaskGains;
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

/// Build the scenario's law on its robot and hand both to `v`. The scenario's
/// validation guarantees the combinations (a task-space law on planar4 with a
/// task-space trajectory, impedance with a point), so this is a match on the law.
pub fn with_law<V: LawVisitor>(sc: &Scenario, opts: BuildOptions, v: V) -> Result<V::Out> {
    if sc.urdf.is_some() {
        return Err(HiloError::config(
            &sc.file,
            "robot.urdf",
            "a URDF robot runs the n-joint laws (build::chain_law), not the 4-DOF ones",
        ));
    }
    let joint = || JointTrajectory::from_config(&sc.trajectory, sc.q0.four());
    match (&sc.robot, &sc.controller) {
        (RobotParams::Planar4(p), Law::FlPd(g)) => Ok(joint_space_law(
            Planar4::new(p.clone()),
            g.kp.four(),
            g.kd.four(),
            None,
            g.form(),
            joint(),
            v,
        )),
        (RobotParams::Quanser4(p), Law::FlPd(g)) => Ok(joint_space_law(
            Quanser4::new(p.clone()),
            g.kp.four(),
            g.kd.four(),
            None,
            g.form(),
            joint(),
            v,
        )),
        (RobotParams::Planar4(p), Law::AdaptiveJoint(g)) => {
            let m = Planar4::new(p.clone());
            Ok(joint_space_law(
                m,
                g.kp.four(),
                g.kd.four(),
                Some(&g.adaptation),
                FlPdForm::Full,
                joint(),
                v,
            ))
        }
        (RobotParams::Quanser4(p), Law::AdaptiveJoint(g)) => {
            let m = Quanser4::new(p.clone());
            Ok(joint_space_law(
                m,
                g.kp.four(),
                g.kd.four(),
                Some(&g.adaptation),
                FlPdForm::Full,
                joint(),
                v,
            ))
        }
        (RobotParams::Planar4(p), Law::AdaptiveTask(c)) => {
            let m = Planar4::new(p.clone());
            let x0 = m.forward_kinematics(&Vec4::from(sc.q0.four()));
            let tr = TaskTrajectory::from_config(&sc.trajectory, [x0[0], x0[1]])
                .ok_or_else(|| unsupported(sc))?;
            let subtask = SubTaskLaw::from_config(&c.subtask());
            let mut law = AdaptiveTask::new(
                m.clone(),
                c.ks.four(),
                c.lambda,
                c.kx,
                subtask,
                &c.adaptation,
                tr,
            )
            .with_task_term(c.task_term());
            law.set_subtask_enabled(opts.subtask);
            Ok(v.visit(m, law))
        }
        (RobotParams::Planar4(p), Law::Impedance(c)) => {
            let m = Planar4::new(p.clone());
            let TrajectoryConfig::Point { x } = sc.trajectory else {
                return Err(unsupported(sc));
            };
            let law = Impedance::new(
                m.clone(),
                c.ks.four(),
                c.lambda,
                &c.reference_model(),
                x.two(),
            )
            .with_form(c.form());
            Ok(v.visit(m, law))
        }
        (RobotParams::Quanser4(_), Law::AdaptiveTask(_) | Law::Impedance(_)) => {
            Err(unsupported(sc))
        }
        (_, Law::Command(_)) => Err(HiloError::config(
            &sc.file,
            "controller.command",
            "this scenario's controller is an external process, not a built-in law: \
             start it (or let `hilo run`/`hilo test` start it) instead of `hilo controller`",
        )),
    }
}

/// The n-joint laws a URDF robot runs (the variants are statically dispatched by
/// whoever matches on them).
// Every variant is large (each law owns its ~30 kB rbd workspace); the value is built
// and moved once, at configure time.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum ChainLaws {
    FlPd(FlPdN),
    AdaptiveJoint(AdaptiveJointN),
    Impedance(ImpedanceN),
    AdaptiveTask(AdaptiveTaskChain),
}

/// The scenario's law on its URDF chain; `Ok(None)` for a seed robot.
pub fn chain_law(sc: &Scenario, opts: BuildOptions) -> Result<Option<ChainLaws>> {
    let Some(model) = &sc.urdf else {
        return Ok(None);
    };
    let model: &Model = model;
    let tr = || ChainTrajectory::from_config(&sc.trajectory, sc.q0.as_slice());
    match &sc.controller {
        Law::FlPd(g) => Ok(Some(ChainLaws::FlPd(
            FlPdN::new(model.clone(), g.kp.as_slice(), g.kd.as_slice(), tr()).with_form(g.form()),
        ))),
        Law::AdaptiveJoint(g) => Ok(Some(ChainLaws::AdaptiveJoint(AdaptiveJointN::new(
            model.clone(),
            g.kp.as_slice(),
            g.kd.as_slice(),
            &g.adaptation,
            tr(),
        )))),
        Law::Impedance(c) => chain_impedance(sc, model, c).map(|l| Some(ChainLaws::Impedance(l))),
        Law::AdaptiveTask(c) => {
            let mut law = adaptive_task_chain(sc, model, c)?;
            law.set_subtask_enabled(opts.subtask);
            Ok(Some(ChainLaws::AdaptiveTask(law)))
        }
        Law::Command(_) => Err(HiloError::config(
            &sc.file,
            "controller.command",
            "this scenario's controller is an external process, not a built-in law: \
             start it (or let `hilo run`/`hilo test` start it) instead of `hilo controller`",
        )),
    }
}

/// The n-joint impedance law on the scenario's 3-D point.
fn chain_impedance(sc: &Scenario, model: &Model, c: &ImpedanceConfig) -> Result<ImpedanceN> {
    let TrajectoryConfig::Point { x } = sc.trajectory else {
        return Err(unsupported(sc));
    };
    let form = ChainImpedanceForm::from_form(c.form()).ok_or_else(|| {
        HiloError::config(
            &sc.file,
            "controller.form",
            "`seed-eq11` is the 4-DOF study of the printed eq. 11; a URDF chain runs `standard`",
        )
    })?;
    Ok(ImpedanceN::new(
        model.clone(),
        c.ks.as_slice(),
        c.lambda,
        &c.reference_model(),
        x.three(),
    )
    .with_form(form))
}

/// adaptive-task on a URDF chain: the n-joint law (Θ̂ ∈ R^{10n}) on the scenario's
/// 3-D tip curve, entered from the tip at q(0).
fn adaptive_task_chain(
    sc: &Scenario,
    model: &Model,
    c: &AdaptiveTaskConfig,
) -> Result<AdaptiveTaskChain> {
    let theta = model.parameters();
    let theta_hat0 = match &c.adaptation.theta_hat0 {
        ThetaHat0::Fraction(f) => theta.iter().map(|t| t * f).collect(),
        ThetaHat0::Values(v) => v.clone(),
    };
    let manipulability = match c.subtask() {
        SubTask::Manipulability { gain } => gain,
        SubTask::None | SubTask::Linear { .. } => 0.0,
    };
    let cfg = AdaptiveTaskNConfig {
        ks: c.ks.as_slice().to_vec(),
        lambda: c.lambda,
        kx: c.kx,
        gamma: c.adaptation.gamma.clone(),
        theta_hat0,
        subtask: SubTaskGains {
            manipulability,
            joint_limits: c.joint_limit_gain(),
        },
    };
    let law = AdaptiveTaskN::new(model.clone(), &cfg)
        .map_err(|e| HiloError::config(&sc.file, "controller", e.to_string()))?;
    let mut data = Data::new(model);
    rbd::forward_kinematics(model, &mut data, sc.q0.as_slice());
    let x0: [f64; 3] = data.o_m_tip.p.into();
    let tr = ChainTaskTrajectory::from_config(&sc.trajectory, x0).ok_or_else(|| unsupported(sc))?;
    Ok(AdaptiveTaskChain::new(law, tr))
}

/// A combination the scenario's checks reject, reached by a scenario built in code.
fn unsupported(sc: &Scenario) -> HiloError {
    HiloError::config(
        &sc.file,
        "controller.kind",
        format!(
            "controller `{}` does not run with this robot and trajectory",
            sc.controller.kind().as_str()
        ),
    )
}

/// The joint-space laws, which every robot supports: adaptive-joint when given its
/// adaptation settings, fl-pd (in `form`) otherwise.
fn joint_space_law<V, R, const TD: usize, const NP: usize>(
    m: R,
    kp: [f64; 4],
    kd: [f64; 4],
    adaptation: Option<&AdaptationConfig>,
    form: FlPdForm,
    joint: JointTrajectory,
    v: V,
) -> V::Out
where
    V: LawVisitor,
    R: RobotModel<TD, NP> + Clone,
{
    match adaptation {
        Some(ad) => v.visit(m.clone(), AdaptiveJoint::new(m, kp, kd, ad, joint)),
        None => v.visit(m.clone(), FlPd::new(m, kp, kd, joint).with_form(form)),
    }
}
