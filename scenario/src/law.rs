//! `[controller]`: which law runs and its settings, one variant per law, spelt
//! `kind = "fl-pd"` (… `adaptive-joint`, `adaptive-task`, `impedance`) in the file.
//!
//! A setting of another law is an unknown key (`deny_unknown_fields`), never silently
//! ignored. To give a law a new setting, add one field (with its `#[serde(default)]`)
//! to that law's struct below, its range check to `ControllerConfig::resolve` (or the
//! law's `validate`), and read it in `controller/src/build.rs`.

use serde::Deserialize;

use crate::adaptation::{AdaptationConfig, AdaptationFields};
use crate::check::{Check, Checked};
use crate::values::Joints;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerKind {
    /// Feedback linearisation + PD (seed 001 ch. 2, eq. 13).
    FlPd,
    /// Adaptive joint-space tracking, Slotine–Li (eqs. 8–9).
    AdaptiveJoint,
    /// Adaptive task-space tracking with redundancy resolution (eqs. 2–6).
    AdaptiveTask,
    /// Impedance control, task-space regulation (eqs. 10–11).
    Impedance,
    /// Any process, started from `command` (docs/sdk.md): no built-in gains.
    Command,
}

impl ControllerKind {
    pub const ALL: &'static str = "fl-pd, adaptive-joint, adaptive-task, impedance, command";

    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::FlPd => "fl-pd",
            ControllerKind::AdaptiveJoint => "adaptive-joint",
            ControllerKind::AdaptiveTask => "adaptive-task",
            ControllerKind::Impedance => "impedance",
            ControllerKind::Command => "command",
        }
    }
    /// Task-space laws (need a task trajectory and the redundant planar arm).
    pub fn is_task_space(&self) -> bool {
        matches!(
            self,
            ControllerKind::AdaptiveTask | ControllerKind::Impedance
        )
    }
    pub fn is_adaptive(&self) -> bool {
        matches!(
            self,
            ControllerKind::AdaptiveJoint | ControllerKind::AdaptiveTask
        )
    }
}

/// The law and its settings. In the file the variant is the `kind` key (see
/// `file.rs`, which spells the table the way serde's externally tagged enums expect).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerConfig {
    FlPd(FlPdConfig),
    AdaptiveJoint(AdaptiveJointConfig),
    AdaptiveTask(AdaptiveTaskConfig),
    Impedance(ImpedanceConfig),
    /// `command = ["prog", "arg", …]`: the controller is that process (docs/sdk.md).
    Command(CommandConfig),
}

/// A controller run as a process of its own. The launcher starts
/// `command… --session S --wait W [--lockstep] [--duration D] [--rate R] SCENARIO`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CommandConfig {
    /// Program and its own arguments. A relative program path with a `/` is resolved
    /// against the scenario file's directory, a bare name on PATH; `python`/`python3`
    /// is replaced by `$HILO_PYTHON` when that is set.
    pub command: Vec<String>,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::FlPd(FlPdConfig::default())
    }
}

fn some_exactly<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 4]>, D::Error> {
    crate::values::exactly(d).map(Some)
}

fn joints_100() -> Joints {
    Joints::all(100.0)
}
fn joints_20() -> Joints {
    Joints::all(20.0)
}
fn lambda_5() -> f64 {
    5.0
}

/// `fl-pd`: τ = M(q)(q̈_d + K_P e + K_D ė) + C q̇ + G (eq. 13).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlPdConfig {
    #[serde(default = "joints_100")]
    pub kp: Joints,
    #[serde(default = "joints_20")]
    pub kd: Joints,
    /// `degrade = "no-inertia"` (absent: the full law), for degraded-law checks.
    #[serde(default)]
    degrade: Option<DegradeKind>,
}

impl Default for FlPdConfig {
    fn default() -> Self {
        FlPdConfig {
            kp: joints_100(),
            kd: joints_20(),
            degrade: None,
        }
    }
}

/// The values of fl-pd's and impedance's `degrade`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum DegradeKind {
    NoInertia,
}

/// fl-pd's model terms (`degrade`): the full law, or a degraded one for checking that
/// the scenario's expectations notice a broken controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FlPdForm {
    /// `τ = M(q)(q̈_d + K_P e + K_D ė) + C(q, q̇) q̇ + G(q)` (seed 001 eq. 13).
    #[default]
    Full,
    /// `degrade = "no-inertia"`: M and C dropped, `τ = K_P e + K_D ė + G(q)` (PD +
    /// gravity compensation).
    NoInertia,
}

impl FlPdConfig {
    pub fn form(&self) -> FlPdForm {
        match self.degrade {
            None => FlPdForm::Full,
            Some(DegradeKind::NoInertia) => FlPdForm::NoInertia,
        }
    }
}

/// Adaptive task: the task-space term added to τ (`task_term`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum TaskTerm {
    /// `k_x Jᵀe` (`kx`; the default, keeps the Lyapunov argument).
    #[default]
    Kx,
    /// The seed's `Jᵀτ̄`, `τ̄ = K_r r − K_J ė`, `r = −λe + Jq̇` (seed 001 eq. 2), with the
    /// sign that follows from the seed's overall sign of τ (`τ += −Jᵀτ̄`: the seed
    /// writes `τ = −YΘ̂ + Ks + Jᵀτ̄`, the negative of the torque `YΘ̂ − Ks` its eq. 3
    /// needs). `task_term = "seed"`.
    Seed { kr: f64, kj: f64 },
    /// The same term with the sign as printed next to the corrected `YΘ̂ − Ks`
    /// (`τ += +Jᵀτ̄`). `task_term = "seed-as-printed"`.
    SeedAsPrinted { kr: f64, kj: f64 },
}

/// The values of adaptive-task's `task_term`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum TaskTermKind {
    #[default]
    Kx,
    Seed,
    SeedAsPrinted,
}

/// Impedance: which law (`form`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ImpedanceForm {
    /// The form of docs/control.md (tip follows the reference model exactly).
    #[default]
    Standard,
    /// Seed 001 eq. 11 read literally (J⁻¹ as J⁺, `JJ⁻¹ = JJ⁺ = I`), with its λ₂.
    /// `form = "seed-eq11"`, `lambda2`.
    SeedEq11 { lambda2: f64 },
    /// `degrade = "no-inertia"`: the standard form without its model terms
    /// `M q̈_r + C q̇_r`, `τ = G − K s − Jᵀ f_ext` (a degraded law, for checking that
    /// the scenario's expectations notice it).
    NoInertia,
}

/// The values of impedance's `form`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
enum ImpedanceFormKind {
    #[default]
    #[serde(rename = "standard")]
    Standard,
    #[serde(rename = "seed-eq11")]
    SeedEq11,
}

/// `adaptive-joint`: K_P, K_D of eq. 8 (Λ = K_D⁻¹ K_P) and the adaptation of eq. 9.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveJointConfig {
    #[serde(default = "joints_100")]
    pub kp: Joints,
    #[serde(default = "joints_20")]
    pub kd: Joints,
    #[serde(default)]
    gamma: Option<crate::values::Values>,
    #[serde(default)]
    theta_hat0: Option<crate::values::Values>,
    #[serde(default)]
    theta_hat0_fraction: Option<f64>,
    /// Γ and Θ̂(0) for this robot, set by [`ControllerConfig::resolve`].
    #[serde(skip)]
    pub adaptation: AdaptationConfig,
}

/// Which Ψ(q) the redundancy resolution projects into the null space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SubTaskKind {
    #[default]
    None,
    /// Ψ = −gain · a aᵀ q (seed eq. 4); `linear` is the same.
    #[serde(alias = "linear")]
    Eq4,
    /// Ψ = gain · ∇_q w (eqs. 5–6).
    Manipulability,
}

/// `adaptive-task`: gain K on s, λ of eq. 2, optional task stiffness k_x, the
/// sub-task Ψ and the adaptation of eq. 3.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveTaskConfig {
    /// K on s, one per joint (or one number for all).
    #[serde(default = "joints_20")]
    pub ks: Joints,
    #[serde(default = "lambda_5")]
    pub lambda: f64,
    /// Task-space stiffness through Jᵀ, N/m (0 = off).
    #[serde(default)]
    pub kx: f64,
    #[serde(default)]
    pub subtask: SubTaskKind,
    #[serde(default)]
    subtask_gain: Option<f64>,
    #[serde(default, deserialize_with = "some_exactly")]
    subtask_a: Option<[f64; 4]>,
    /// k_l of the joint-range cost, `Ψ −= k_l ∇H` (URDF robots: their joint limits).
    #[serde(default)]
    joint_limit_gain: Option<f64>,
    #[serde(default)]
    gamma: Option<crate::values::Values>,
    #[serde(default)]
    theta_hat0: Option<crate::values::Values>,
    #[serde(default)]
    theta_hat0_fraction: Option<f64>,
    /// `task_term`: `kx` (default), `seed` or `seed-as-printed` (the last two with
    /// `kr`, `kj`, > 0, default 10 each).
    #[serde(default)]
    task_term: TaskTermKind,
    #[serde(default)]
    kr: Option<f64>,
    #[serde(default)]
    kj: Option<f64>,
    /// The old place of `run.compare_without_subtask` (still read; see `file.rs`).
    #[serde(default)]
    pub(crate) compare_without_subtask: Option<bool>,
    /// Γ and Θ̂(0) for this robot, set by [`ControllerConfig::resolve`].
    #[serde(skip)]
    pub adaptation: AdaptationConfig,
}

/// `impedance`: gain K on s, λ₁ of eq. 11 and the reference model of eq. 10.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceConfig {
    /// K on s, one per joint (or one number for all).
    #[serde(default = "joints_20")]
    pub ks: Joints,
    #[serde(default = "lambda_5")]
    pub lambda: f64,
    #[serde(default = "model_mass")]
    pub model_mass: f64,
    #[serde(default = "model_damping")]
    pub model_damping: f64,
    #[serde(default = "model_stiffness")]
    pub model_stiffness: f64,
    /// `form`: `standard` (default) or `seed-eq11` (with `lambda2`, > 0, default 1).
    #[serde(default)]
    form: ImpedanceFormKind,
    #[serde(default)]
    lambda2: Option<f64>,
    /// `degrade = "no-inertia"` (absent: the full law), for degraded-law checks.
    #[serde(default)]
    degrade: Option<DegradeKind>,
}

fn model_mass() -> f64 {
    1.0
}
fn model_damping() -> f64 {
    20.0
}
fn model_stiffness() -> f64 {
    100.0
}

/// The redundancy-resolution sub-task Ψ(q) projected into the null space.
#[derive(Clone, Debug, PartialEq)]
pub enum SubTask {
    /// Ψ = 0.
    None,
    /// Ψ = −gain · a aᵀ q (seed eq. 4: gain 0.1, a = [1, −2, −0.9, 1.4]).
    Linear { gain: f64, a: [f64; 4] },
    /// Ψ = gain · ∇_q w, w = √det(J Jᵀ) (eqs. 5–6; the sign that increases w).
    Manipulability { gain: f64 },
}

/// The impedance reference model `m Ẍ_m + c Ẋ_m + k (X_m − X_eq) = f_ext` (eq. 10).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceModel {
    pub mass: f64,
    pub damping: f64,
    pub stiffness: f64,
}

impl AdaptiveTaskConfig {
    /// Ψ with the seed's defaults: eq. 4's gain 0.1 and a, or gain 1 for ∇w.
    pub fn subtask(&self) -> SubTask {
        match self.subtask {
            SubTaskKind::None => SubTask::None,
            SubTaskKind::Eq4 => SubTask::Linear {
                gain: self.subtask_gain.unwrap_or(0.1),
                a: self.subtask_a.unwrap_or([1.0, -2.0, -0.9, 1.4]),
            },
            SubTaskKind::Manipulability => SubTask::Manipulability {
                gain: self.subtask_gain.unwrap_or(1.0),
            },
        }
    }

    /// k_l of the joint-range sub-task (0: off).
    pub fn joint_limit_gain(&self) -> f64 {
        self.joint_limit_gain.unwrap_or(0.0)
    }

    /// Whether Ψ has a term (what `run.compare_without_subtask` switches off).
    pub fn has_subtask(&self) -> bool {
        self.subtask() != SubTask::None || self.joint_limit_gain() > 0.0
    }

    /// The settings only the planar arm's law has, or only a URDF robot's (`urdf`:
    /// the scenario's robot is a URDF chain).
    pub fn check_robot(&self, urdf: bool, c: &Check) -> Checked {
        if urdf {
            if self.subtask == SubTaskKind::Eq4 {
                return Err(c.err(
                    "controller.subtask",
                    "`eq4` is the planar arm's Ψ (its a has 4 entries); a URDF robot has `manipulability`",
                ));
            }
            if self.task_term != TaskTermKind::Kx {
                return Err(c.err(
                    "controller.task_term",
                    "a URDF robot's law has the `kx` task term only",
                ));
            }
        } else if self.joint_limit_gain.is_some() {
            return Err(c.err(
                "controller.joint_limit_gain",
                "is for a URDF robot (the cost of its joint limits)",
            ));
        }
        Ok(())
    }

    /// The task-space term, with the seed term's default gains (10 each).
    pub fn task_term(&self) -> TaskTerm {
        let kr = self.kr.unwrap_or(10.0);
        let kj = self.kj.unwrap_or(10.0);
        match self.task_term {
            TaskTermKind::Kx => TaskTerm::Kx,
            TaskTermKind::Seed => TaskTerm::Seed { kr, kj },
            TaskTermKind::SeedAsPrinted => TaskTerm::SeedAsPrinted { kr, kj },
        }
    }

    fn validate(&self, c: &Check) -> Checked {
        c.gains("controller.ks", self.ks.as_slice())?;
        c.positive("controller.lambda", self.lambda)?;
        c.non_negative("controller.kx", self.kx)?;
        if let Some(k) = self.joint_limit_gain {
            c.non_negative("controller.joint_limit_gain", k)?;
        }
        for (key, v) in [("controller.kr", self.kr), ("controller.kj", self.kj)] {
            if let Some(v) = v {
                if self.task_term == TaskTermKind::Kx {
                    return Err(c.err(
                        key,
                        "is for `task_term = \"seed\"` or `\"seed-as-printed\"` only",
                    ));
                }
                c.positive(key, v)?;
            }
        }
        if let Some(g) = self.subtask_gain {
            if self.subtask == SubTaskKind::None {
                return Err(c.err(
                    "controller.subtask_gain",
                    "needs a sub-task (set `subtask`)",
                ));
            }
            c.non_negative("controller.subtask_gain", g)?;
        }
        if let Some(a) = &self.subtask_a {
            if self.subtask != SubTaskKind::Eq4 {
                return Err(c.err("controller.subtask_a", "is for `subtask = \"eq4\"` only"));
            }
            c.all_finite("controller.subtask_a", a)?;
        }
        Ok(())
    }
}

impl ImpedanceConfig {
    pub fn reference_model(&self) -> ReferenceModel {
        ReferenceModel {
            mass: self.model_mass,
            damping: self.model_damping,
            stiffness: self.model_stiffness,
        }
    }

    /// The law's form, with the literal eq. 11's default λ₂ = 1.
    pub fn form(&self) -> ImpedanceForm {
        match self.form {
            ImpedanceFormKind::Standard if self.degrade == Some(DegradeKind::NoInertia) => {
                ImpedanceForm::NoInertia
            }
            ImpedanceFormKind::Standard => ImpedanceForm::Standard,
            ImpedanceFormKind::SeedEq11 => ImpedanceForm::SeedEq11 {
                lambda2: self.lambda2.unwrap_or(1.0),
            },
        }
    }

    fn validate(&self, c: &Check) -> Checked {
        c.gains("controller.ks", self.ks.as_slice())?;
        c.positive("controller.lambda", self.lambda)?;
        if let Some(l2) = self.lambda2 {
            if self.form != ImpedanceFormKind::SeedEq11 {
                return Err(c.err("controller.lambda2", "is for `form = \"seed-eq11\"` only"));
            }
            c.positive("controller.lambda2", l2)?;
        }
        if self.degrade.is_some() && self.form != ImpedanceFormKind::Standard {
            return Err(c.err(
                "controller.degrade",
                "degrades the standard form only (drop `form`)",
            ));
        }
        c.positive("controller.model_mass", self.model_mass)?;
        c.positive("controller.model_damping", self.model_damping)?;
        c.positive("controller.model_stiffness", self.model_stiffness)
    }
}

impl ControllerConfig {
    pub fn kind(&self) -> ControllerKind {
        match self {
            ControllerConfig::FlPd(_) => ControllerKind::FlPd,
            ControllerConfig::AdaptiveJoint(_) => ControllerKind::AdaptiveJoint,
            ControllerConfig::AdaptiveTask(_) => ControllerKind::AdaptiveTask,
            ControllerConfig::Impedance(_) => ControllerKind::Impedance,
            ControllerConfig::Command(_) => ControllerKind::Command,
        }
    }

    /// The adaptive laws' Γ and Θ̂(0) (`None` for the others).
    pub fn adaptation(&self) -> Option<&AdaptationConfig> {
        match self {
            ControllerConfig::AdaptiveJoint(a) => Some(&a.adaptation),
            ControllerConfig::AdaptiveTask(a) => Some(&a.adaptation),
            _ => None,
        }
    }

    /// As [`Self::adaptation`], to change where Θ̂ starts (e.g. `--resume`).
    pub fn adaptation_mut(&mut self) -> Option<&mut AdaptationConfig> {
        match self {
            ControllerConfig::AdaptiveJoint(a) => Some(&mut a.adaptation),
            ControllerConfig::AdaptiveTask(a) => Some(&mut a.adaptation),
            _ => None,
        }
    }

    /// The per-joint gains (joint-space laws' K_P, K_D, adaptive-task's K) fixed to
    /// the robot's `n` joints.
    pub fn size_for(&mut self, n: usize, c: &Check) -> Checked {
        let (kp, kd) = match self {
            ControllerConfig::FlPd(g) => (&mut g.kp, &mut g.kd),
            ControllerConfig::AdaptiveJoint(a) => (&mut a.kp, &mut a.kd),
            ControllerConfig::AdaptiveTask(a) => return a.ks.size_for(n, "controller.ks", c),
            ControllerConfig::Impedance(i) => return i.ks.size_for(n, "controller.ks", c),
            _ => return Ok(()),
        };
        kp.size_for(n, "controller.kp", c)?;
        kd.size_for(n, "controller.kd", c)
    }

    /// Range checks, then Γ and Θ̂(0) sized for a robot with `n_params` parameters.
    pub fn resolve(&mut self, n_params: usize, c: &Check) -> Checked {
        match self {
            ControllerConfig::FlPd(g) => {
                c.gains("controller.kp", g.kp.as_slice())?;
                c.gains("controller.kd", g.kd.as_slice())
            }
            ControllerConfig::AdaptiveJoint(a) => {
                c.gains("controller.kp", a.kp.as_slice())?;
                c.gains("controller.kd", a.kd.as_slice())?;
                let fields = AdaptationFields {
                    gamma: a.gamma.as_ref(),
                    theta_hat0: a.theta_hat0.as_ref(),
                    theta_hat0_fraction: a.theta_hat0_fraction,
                };
                a.adaptation = fields.resolve(n_params, c)?;
                Ok(())
            }
            ControllerConfig::AdaptiveTask(a) => {
                a.validate(c)?;
                let fields = AdaptationFields {
                    gamma: a.gamma.as_ref(),
                    theta_hat0: a.theta_hat0.as_ref(),
                    theta_hat0_fraction: a.theta_hat0_fraction,
                };
                a.adaptation = fields.resolve(n_params, c)?;
                Ok(())
            }
            ControllerConfig::Impedance(i) => i.validate(c),
            ControllerConfig::Command(cmd) => match cmd.command.first() {
                Some(p) if !p.trim().is_empty() => Ok(()),
                _ => Err(c.err(
                    "controller.command",
                    "expected a program and its arguments, found an empty list",
                )),
            },
        }
    }
}
