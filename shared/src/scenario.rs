//! Scenario files: one TOML file per experiment (robot, parameters, rate, duration,
//! controller and gains, trajectory, initial state, fault policy). Validated like
//! parameter files: every error names the file, the dotted field and the reason.

use std::path::{Path, PathBuf};

use crate::error::{HiloError, Result};
use crate::fields::Fields;
use crate::params::{RobotKind, RobotParams};

/// The scenario `cargo run --release` runs when given none.
pub const DEFAULT_SCENARIO_NAME: &str = "fl-pd";
/// Its text, built in so the binary works from any directory.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../scenarios/fl-pd.toml");

#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Loop rate, Hz (> 0, ≤ 100 kHz).
    pub rate_hz: f64,
    /// Run length, s (> 0).
    pub duration_s: f64,
    /// RK4 sub-steps per control period (≥ 1).
    pub substeps: u32,
    /// No pacing: the plant waits for each torque (deterministic).
    pub lockstep: bool,
    /// Torque deadline as a fraction of the period (0 < D/T ≤ 1; default ½).
    pub deadline_fraction: f64,
    /// How long before each tick the plant stops sleeping and starts spinning, µs.
    pub spin_margin_us: f64,
}

impl RunConfig {
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }
    pub fn cycles(&self) -> u64 {
        (self.duration_s * self.rate_hz).round() as u64
    }
}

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
}

impl ControllerKind {
    pub const ALL: &'static str = "fl-pd, adaptive-joint, adaptive-task, impedance";

    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::FlPd => "fl-pd",
            ControllerKind::AdaptiveJoint => "adaptive-joint",
            ControllerKind::AdaptiveTask => "adaptive-task",
            ControllerKind::Impedance => "impedance",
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

/// Where the adaptive estimate Θ̂ starts.
#[derive(Clone, Debug, PartialEq)]
pub enum ThetaHat0 {
    /// Θ̂(0) = fraction · Θ (the seed uses 0.9).
    Fraction(f64),
    /// Explicit values, one per entry of Θ.
    Values(Vec<f64>),
}

/// Adaptation law gains and initial estimate (adaptive controllers).
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptationConfig {
    /// Diagonal of Γ, one entry per parameter (all > 0).
    pub gamma: Vec<f64>,
    pub theta_hat0: ThetaHat0,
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

/// Impedance: which law (`form`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ImpedanceForm {
    /// The form of docs/control.md (tip follows the reference model exactly).
    #[default]
    Standard,
    /// Seed 001 eq. 11 read literally (J⁻¹ as J⁺, `JJ⁻¹ = JJ⁺ = I`), with its λ₂.
    /// `form = "seed-eq11"`, `lambda2`.
    SeedEq11 { lambda2: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    /// FL+PD: K_P. Adaptive joint: K_P of eq. 8 (Λ = K_D⁻¹ K_P).
    pub kp: [f64; 4],
    /// FL+PD: K_D. Adaptive joint: K_D of eq. 8 (the gain on s).
    pub kd: [f64; 4],
    /// Task-space laws: gain K on the joint-space sliding variable s.
    pub ks: [f64; 4],
    /// Task-space laws: λ of eq. 2 (adaptive task) or λ₁ of eq. 11 (impedance), 1/s.
    pub lambda: f64,
    /// Adaptive task: optional task-space stiffness through Jᵀ (N/m; 0 = off).
    pub kx: f64,
    pub subtask: SubTask,
    /// Manipulability experiment: the launcher runs the loop again with Ψ = 0.
    pub compare_without_subtask: bool,
    /// Adaptive laws only.
    pub adaptation: Option<AdaptationConfig>,
    /// Impedance only.
    pub reference_model: Option<ReferenceModel>,
    /// fl-pd only: `degrade` (default: the full law).
    pub fl_pd_form: FlPdForm,
    /// Adaptive task only: `task_term`, `kr`, `kj` (default `k_x Jᵀe`).
    pub task_term: TaskTerm,
    /// Impedance only: `form`, `lambda2` (default: the standard form).
    pub impedance_form: ImpedanceForm,
}

/// External end-effector force the plant applies (as `Jᵀ f`) and reports, N.
#[derive(Clone, Debug, PartialEq)]
pub enum ExternalForce {
    None,
    /// `force` from `start_s` on (until `end_s`, if given).
    Step {
        start_s: f64,
        end_s: Option<f64>,
        force: [f64; 3],
    },
    /// `force` during the first `width_s` of every `period_s`, from `start_s` on.
    PulseTrain {
        start_s: f64,
        period_s: f64,
        width_s: f64,
        force: [f64; 3],
    },
    /// Samples `(t, f)` from a CSV file (`t, fx, fy[, fz]`), linearly interpolated,
    /// held constant before the first and after the last sample.
    Samples {
        file: String,
        samples: Vec<(f64, [f64; 3])>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum TrajectoryConfig {
    /// `q_d,i(t) = offset_i + amplitude_i cos(omega_i t + phase_i)` (seed eqs. 7, 12).
    JointCosine {
        offset: [f64; 4],
        amplitude: [f64; 4],
        omega: [f64; 4],
        phase: [f64; 4],
    },
    /// Hold the initial configuration.
    Hold,
    /// Task space: `x_d,i(t) = offset_i + amplitude_i cos(omega_i t + phase_i)`;
    /// the seed's Type 1 and Type 2 (2.1.1, eq. 1) are presets of this.
    TaskCosine {
        offset: [f64; 2],
        amplitude: [f64; 2],
        omega: [f64; 2],
        phase: [f64; 2],
        /// Blend from the initial end-effector position onto the curve over this
        /// long (quintic, s; 0 = start on the curve's error directly).
        approach_s: f64,
    },
    /// Task space: a constant point (impedance regulation: X_eq).
    Point { x: [f64; 2] },
}

impl TrajectoryConfig {
    pub fn is_task_space(&self) -> bool {
        matches!(
            self,
            TrajectoryConfig::TaskCosine { .. } | TrajectoryConfig::Point { .. }
        )
    }

    /// Seed 001 2.1.1 eq. 1, Type 1: x = 1 + 0.3 cos(πt), y = 3 + 0.3 sin(πt).
    pub fn task_type1() -> Self {
        use std::f64::consts::{FRAC_PI_2, PI};
        TrajectoryConfig::TaskCosine {
            offset: [1.0, 3.0],
            amplitude: [0.3, 0.3],
            omega: [PI, PI],
            phase: [0.0, -FRAC_PI_2],
            approach_s: 0.0,
        }
    }

    /// Seed 001 2.1.1 eq. 1, Type 2: x = 1 + cos(0.2πt), y = 3.1 + 0.2 sin(πt).
    pub fn task_type2() -> Self {
        use std::f64::consts::{FRAC_PI_2, PI};
        TrajectoryConfig::TaskCosine {
            offset: [1.0, 3.1],
            amplitude: [1.0, 0.2],
            omega: [0.2 * PI, PI],
            phase: [0.0, -FRAC_PI_2],
            approach_s: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafeTorque {
    /// Gravity compensation plus joint damping.
    GravityDamping,
    /// Zero torque.
    Zero,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FallbackConfig {
    /// Hold the last good torque for at most this many cycles, then the safe torque.
    pub hold_cycles: u64,
    pub safe: SafeTorque,
    /// Joint damping of the safe torque, N·m·s/rad.
    pub damping: [f64; 4],
    /// Per-joint |τ| limit, N·m; a larger torque is rejected.
    pub torque_limit: [f64; 4],
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// `[expect]`: checked by `hilo run` at the end of the run (see `expect.rs`).
    pub expect: Vec<crate::expect::Expectation>,
    /// Where it came from (a path, or `<built-in fl-pd>`).
    pub file: String,
    pub description: String,
    pub robot: RobotParams,
    pub run: RunConfig,
    pub q0: [f64; 4],
    pub qd0: [f64; 4],
    pub controller: ControllerConfig,
    pub trajectory: TrajectoryConfig,
    pub external_force: ExternalForce,
    pub fallback: FallbackConfig,
}

impl Scenario {
    /// The built-in default scenario (`scenarios/fl-pd.toml`).
    pub fn default_scenario() -> Scenario {
        Scenario::from_toml_str(DEFAULT_SCENARIO_TOML, "<built-in fl-pd>", None)
            .expect("the built-in scenario is valid (checked by a test)")
    }

    /// Load a scenario file; `None` gives the default scenario.
    pub fn load(path: Option<&Path>) -> Result<Scenario> {
        let Some(path) = path else {
            return Ok(Scenario::default_scenario());
        };
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| HiloError::config(&label, "(file)", format!("cannot read: {e}")))?;
        Scenario::from_toml_str(&text, &label, path.parent())
    }

    /// Parse scenario text. `base_dir` resolves relative parameter-file paths.
    pub fn from_toml_str(text: &str, file: &str, base_dir: Option<&Path>) -> Result<Scenario> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let where_ = e
                .span()
                .map(|s| {
                    let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                    format!("line {line}")
                })
                .unwrap_or_else(|| "(syntax)".into());
            HiloError::config(file, where_, format!("invalid TOML: {}", e.message()))
        })?;
        let empty = toml::Table::new();
        let mut top = Fields::new(file, "", &table);

        let stem = Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(DEFAULT_SCENARIO_NAME);
        let name = top.str_opt("name")?.unwrap_or(stem).to_string();
        let description = top.str_opt("description")?.unwrap_or("").to_string();

        // [robot]
        let mut robot_f = top.sub("robot", &empty)?;
        let robot_name = robot_f.str_opt("name")?.unwrap_or("planar4");
        let kind: RobotKind = robot_name
            .parse()
            .map_err(|e: HiloError| robot_f.err("name", e.to_string()))?;
        let robot = match robot_f.raw("params") {
            None => RobotParams::load(kind, default_preset(kind))
                .map_err(|e| robot_f.err("params", e.to_string()))?,
            Some(toml::Value::String(spec)) => {
                let resolved = resolve_param_spec(spec, base_dir);
                RobotParams::load(kind, &resolved).map_err(|e| match e {
                    // An error inside the parameter file already names that file and field.
                    HiloError::Config { .. } if resolved.ends_with(".toml") => e,
                    other => robot_f.err("params", other.to_string()),
                })?
            }
            Some(toml::Value::Table(t)) => {
                RobotParams::from_table(kind, t, file, &robot_f.path("params."))?
            }
            Some(other) => {
                return Err(robot_f.err(
                    "params",
                    format!(
                        "expected a preset name, a file path or a table, found {}",
                        other.type_str()
                    ),
                ))
            }
        };
        robot_f.finish()?;

        // [run]
        let mut run_f = top.sub("run", &empty)?;
        let rate_hz = run_f.positive_or("rate_hz", 1000.0)?;
        if rate_hz > 100_000.0 {
            return Err(run_f.err(
                "rate_hz",
                format!("{rate_hz} Hz is above the supported 100 kHz"),
            ));
        }
        let duration_s = run_f.positive_or("duration_s", 10.0)?;
        let substeps = run_f.u64_or("substeps", 1)?;
        if substeps == 0 || substeps > 1000 {
            return Err(run_f.err("substeps", format!("must be 1..=1000, got {substeps}")));
        }
        let lockstep = run_f.bool_or("lockstep", false)?;
        let deadline_fraction = run_f.positive_or("deadline_fraction", 0.5)?;
        if deadline_fraction > 1.0 {
            return Err(run_f.err(
                "deadline_fraction",
                format!("must be in (0, 1], got {deadline_fraction}"),
            ));
        }
        let spin_margin_us = run_f.f64_or("spin_margin_us", 150.0)?;
        if spin_margin_us < 0.0 {
            return Err(run_f.err("spin_margin_us", "must be ≥ 0"));
        }
        run_f.finish()?;
        let run = RunConfig {
            rate_hz,
            duration_s,
            substeps: substeps as u32,
            lockstep,
            deadline_fraction,
            spin_margin_us,
        };

        // [initial]
        let mut init_f = top.sub("initial", &empty)?;
        let q0 = init_f.arr_or::<4>("q", [0.0; 4])?;
        let qd0 = init_f.arr_or::<4>("qd", [0.0; 4])?;
        init_f.finish()?;

        // [controller]
        let n_params = match robot.kind() {
            RobotKind::Planar4 => crate::model::PLANAR4_NP,
            RobotKind::Quanser4 => crate::model::QUANSER4_NP,
        };
        let mut ctl_f = top.sub("controller", &empty)?;
        let controller = controller_config(&mut ctl_f, n_params)?;
        ctl_f.finish()?;

        // [trajectory]
        let mut tr_f = top.sub("trajectory", &empty)?;
        let trajectory = match tr_f.str_opt("kind")?.unwrap_or("hold") {
            "joint-cosine" => {
                let offset = tr_f
                    .arr_opt::<4>("offset")?
                    .ok_or_else(|| tr_f.err("offset", "missing"))?;
                let amplitude = tr_f.arr_or::<4>("amplitude", [0.0; 4])?;
                let omega = tr_f.arr_or::<4>("omega", [0.0; 4])?;
                let phase = tr_f.arr_or::<4>("phase", [0.0; 4])?;
                TrajectoryConfig::JointCosine {
                    offset,
                    amplitude,
                    omega,
                    phase,
                }
            }
            "hold" => TrajectoryConfig::Hold,
            kind @ ("task-type1" | "task-type2" | "task-cosine") => {
                let mut t = match kind {
                    "task-type1" => TrajectoryConfig::task_type1(),
                    "task-type2" => TrajectoryConfig::task_type2(),
                    _ => TrajectoryConfig::TaskCosine {
                        offset: tr_f
                            .arr_opt::<2>("offset")?
                            .ok_or_else(|| tr_f.err("offset", "missing"))?,
                        amplitude: tr_f.arr_or::<2>("amplitude", [0.0; 2])?,
                        omega: tr_f.arr_or::<2>("omega", [0.0; 2])?,
                        phase: tr_f.arr_or::<2>("phase", [0.0; 2])?,
                        approach_s: 0.0,
                    },
                };
                if let TrajectoryConfig::TaskCosine { approach_s, .. } = &mut t {
                    *approach_s = tr_f.f64_or("approach_s", 0.0)?;
                    if *approach_s < 0.0 {
                        return Err(tr_f.err("approach_s", format!("must be ≥ 0, got {approach_s}")));
                    }
                }
                t
            }
            "point" => TrajectoryConfig::Point {
                x: tr_f
                    .arr_opt::<2>("x")?
                    .ok_or_else(|| tr_f.err("x", "missing"))?,
            },
            other => {
                return Err(tr_f.err(
                    "kind",
                    format!(
                        "unknown trajectory `{other}` (known: joint-cosine, hold, task-type1, task-type2, task-cosine, point)"
                    ),
                ))
            }
        };
        // A law and its reference must live in the same space.
        if controller.kind.is_task_space() != trajectory.is_task_space() {
            let want = if controller.kind.is_task_space() {
                "a task-space trajectory (task-type1, task-type2, task-cosine, point)"
            } else {
                "a joint-space trajectory (joint-cosine, hold)"
            };
            return Err(tr_f.err(
                "kind",
                format!("controller `{}` needs {want}", controller.kind.as_str()),
            ));
        }
        tr_f.finish()?;
        if controller.kind.is_task_space() && robot.kind() != RobotKind::Planar4 {
            // The Quanser arm is not redundant for a position task (seed-errata.md).
            return Err(HiloError::config(
                file,
                "controller.kind",
                format!(
                    "controller `{}` is for the redundant planar4 arm, not {}",
                    controller.kind.as_str(),
                    robot.kind().as_str()
                ),
            ));
        }

        // [external_force]
        let mut ef_f = top.sub("external_force", &empty)?;
        let external_force = external_force_config(&mut ef_f, base_dir)?;
        ef_f.finish()?;

        // [fallback]
        let mut fb_f = top.sub("fallback", &empty)?;
        let hold_cycles = fb_f.u64_or("hold_cycles", 5)?;
        let safe = match fb_f.str_opt("safe")?.unwrap_or("gravity-damping") {
            "gravity-damping" => SafeTorque::GravityDamping,
            "zero" => SafeTorque::Zero,
            other => {
                return Err(fb_f.err(
                    "safe",
                    format!("unknown safe torque `{other}` (known: gravity-damping, zero)"),
                ))
            }
        };
        let damping = fb_f.arr_or_scalar::<4>("damping", [2.0; 4])?;
        if let Some(i) = damping.iter().position(|d| *d < 0.0) {
            return Err(fb_f.err(&format!("damping[{i}]"), "must be ≥ 0"));
        }
        let torque_limit = fb_f.arr_or_scalar::<4>("torque_limit", [10_000.0; 4])?;
        if let Some(i) = torque_limit.iter().position(|d| *d <= 0.0) {
            return Err(fb_f.err(&format!("torque_limit[{i}]"), "must be > 0"));
        }
        fb_f.finish()?;
        let fallback = FallbackConfig {
            hold_cycles,
            safe,
            damping,
            torque_limit,
        };

        // [expect]: what must hold at the end (paths checked now, not after the run).
        let expect = match top.table_opt("expect")? {
            Some(t) => crate::expect::parse_table(t, file)?,
            None => Vec::new(),
        };

        top.finish()?;
        Ok(Scenario {
            expect,
            name,
            file: file.to_string(),
            description,
            robot,
            run,
            q0,
            qd0,
            controller,
            trajectory,
            external_force,
            fallback,
        })
    }
}

/// `[controller]`: only the keys of the chosen kind are read, so a gain that the
/// kind does not use is reported as an unknown key rather than silently ignored.
fn controller_config(f: &mut Fields, n_params: usize) -> Result<ControllerConfig> {
    let kind_s = f.str_opt("kind")?.unwrap_or("fl-pd");
    let kind = match kind_s {
        "fl-pd" => ControllerKind::FlPd,
        "adaptive-joint" => ControllerKind::AdaptiveJoint,
        "adaptive-task" => ControllerKind::AdaptiveTask,
        "impedance" => ControllerKind::Impedance,
        other => {
            return Err(f.err(
                "kind",
                format!(
                    "unknown controller `{other}` (known: {})",
                    ControllerKind::ALL
                ),
            ))
        }
    };
    let mut c = ControllerConfig {
        kind,
        kp: [100.0; 4],
        kd: [20.0; 4],
        ks: [20.0; 4],
        lambda: 5.0,
        kx: 0.0,
        subtask: SubTask::None,
        compare_without_subtask: false,
        adaptation: None,
        reference_model: None,
        fl_pd_form: FlPdForm::Full,
        task_term: TaskTerm::Kx,
        impedance_form: ImpedanceForm::Standard,
    };
    let positive4 = |f: &mut Fields, key: &str, default: [f64; 4]| -> Result<[f64; 4]> {
        let v = f.arr_or_scalar::<4>(key, default)?;
        if let Some(i) = v.iter().position(|g| *g <= 0.0) {
            return Err(f.err(
                &format!("{key}[{i}]"),
                format!("gain must be > 0, got {}", v[i]),
            ));
        }
        Ok(v)
    };
    match kind {
        ControllerKind::FlPd | ControllerKind::AdaptiveJoint => {
            c.kp = positive4(f, "kp", c.kp)?;
            c.kd = positive4(f, "kd", c.kd)?;
        }
        ControllerKind::AdaptiveTask | ControllerKind::Impedance => {
            c.ks = positive4(f, "ks", c.ks)?;
            c.lambda = f.positive_or("lambda", c.lambda)?;
        }
    }
    // fl-pd: `degrade = "no-inertia"` (PD + gravity), for degraded-law checks.
    if kind == ControllerKind::FlPd {
        c.fl_pd_form = match f.str_opt("degrade")? {
            None => FlPdForm::Full,
            Some("no-inertia") => FlPdForm::NoInertia,
            Some(other) => {
                return Err(f.err(
                    "degrade",
                    format!("unknown degraded form `{other}` (known: no-inertia)"),
                ))
            }
        };
    }
    if kind == ControllerKind::AdaptiveTask {
        c.kx = f.f64_or("kx", 0.0)?;
        if c.kx < 0.0 {
            return Err(f.err("kx", format!("must be ≥ 0, got {}", c.kx)));
        }
        c.subtask = match f.str_opt("subtask")?.unwrap_or("none") {
            "none" => SubTask::None,
            "eq4" | "linear" => SubTask::Linear {
                gain: f.f64_or("subtask_gain", 0.1)?,
                a: f.arr_or::<4>("subtask_a", [1.0, -2.0, -0.9, 1.4])?,
            },
            "manipulability" => SubTask::Manipulability {
                gain: f.f64_or("subtask_gain", 1.0)?,
            },
            other => {
                return Err(f.err(
                    "subtask",
                    format!("unknown sub-task `{other}` (known: none, eq4, manipulability)"),
                ))
            }
        };
        if let SubTask::Linear { gain, .. } | SubTask::Manipulability { gain } = &c.subtask {
            if *gain < 0.0 {
                return Err(f.err("subtask_gain", format!("must be ≥ 0, got {gain}")));
            }
        }
        // The seed's task term (seed 001 eq. 2) as an option.
        let seed_gains = |f: &mut Fields| -> Result<(f64, f64)> {
            Ok((f.positive_or("kr", 10.0)?, f.positive_or("kj", 10.0)?))
        };
        c.task_term = match f.str_opt("task_term")? {
            None | Some("kx") => TaskTerm::Kx,
            Some("seed") => {
                let (kr, kj) = seed_gains(f)?;
                TaskTerm::Seed { kr, kj }
            }
            Some("seed-as-printed") => {
                let (kr, kj) = seed_gains(f)?;
                TaskTerm::SeedAsPrinted { kr, kj }
            }
            Some(other) => {
                return Err(f.err(
                    "task_term",
                    format!("unknown task term `{other}` (known: kx, seed, seed-as-printed)"),
                ))
            }
        };
        c.compare_without_subtask = f.bool_or("compare_without_subtask", false)?;
        if c.compare_without_subtask && c.subtask == SubTask::None {
            return Err(f.err(
                "compare_without_subtask",
                "needs a sub-task to compare against (set `subtask`)",
            ));
        }
    }
    if kind.is_adaptive() {
        let gamma = vec_or_scalar(f, "gamma", n_params, 1.0)?;
        // Γ = 0 (adaptation off) is allowed: the degraded-law check of an adaptive
        // scenario. Γ < 0 makes the estimate run away.
        if let Some(i) = gamma.iter().position(|g| *g < 0.0) {
            return Err(f.err(
                &format!("gamma[{i}]"),
                format!("gain must be ≥ 0, got {}", gamma[i]),
            ));
        }
        let theta_hat0 = match (f.has("theta_hat0"), f.has("theta_hat0_fraction")) {
            (true, true) => {
                return Err(f.err(
                    "theta_hat0",
                    "give either theta_hat0 or theta_hat0_fraction, not both",
                ))
            }
            (true, false) => ThetaHat0::Values(vec_or_scalar(f, "theta_hat0", n_params, 0.0)?),
            (false, _) => {
                let frac = f.f64_or("theta_hat0_fraction", 0.9)?;
                if frac < 0.0 {
                    return Err(f.err("theta_hat0_fraction", format!("must be ≥ 0, got {frac}")));
                }
                ThetaHat0::Fraction(frac)
            }
        };
        c.adaptation = Some(AdaptationConfig { gamma, theta_hat0 });
    }
    if kind == ControllerKind::Impedance {
        let mass = f.positive_or("model_mass", 1.0)?;
        let damping = f.positive_or("model_damping", 20.0)?;
        let stiffness = f.positive_or("model_stiffness", 100.0)?;
        c.reference_model = Some(ReferenceModel {
            mass,
            damping,
            stiffness,
        });
        // The literal eq. 11 as an option.
        c.impedance_form = match f.str_opt("form")? {
            None | Some("standard") => ImpedanceForm::Standard,
            Some("seed-eq11") => ImpedanceForm::SeedEq11 {
                lambda2: f.positive_or("lambda2", 1.0)?,
            },
            Some(other) => {
                return Err(f.err(
                    "form",
                    format!("unknown impedance form `{other}` (known: standard, seed-eq11)"),
                ))
            }
        };
    }
    Ok(c)
}

/// A list of exactly `n` finite numbers, or one number for all of them.
fn vec_or_scalar(f: &mut Fields, key: &str, n: usize, default: f64) -> Result<Vec<f64>> {
    match f.raw(key) {
        None => Ok(vec![default; n]),
        Some(toml::Value::Array(items)) => {
            if items.len() != n {
                return Err(f.err(
                    key,
                    format!(
                        "expected {n} values (one per parameter), found {}",
                        items.len()
                    ),
                ));
            }
            items
                .iter()
                .enumerate()
                .map(|(i, v)| number(f, &format!("{key}[{i}]"), v))
                .collect()
        }
        Some(v) => Ok(vec![number(f, key, v)?; n]),
    }
}

fn number(f: &Fields, key: &str, v: &toml::Value) -> Result<f64> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(f.err(
                key,
                format!("expected a number, found {}", other.type_str()),
            ))
        }
    };
    if !x.is_finite() {
        return Err(f.err(key, "must be a finite number"));
    }
    Ok(x)
}

/// A force of 2 (planar: fx, fy) or 3 components.
fn force_vec(f: &mut Fields, key: &str) -> Result<[f64; 3]> {
    let Some(v) = f.raw(key) else {
        return Err(f.err(key, "missing"));
    };
    let toml::Value::Array(items) = v else {
        return Err(f.err(
            key,
            format!("expected [fx, fy] or [fx, fy, fz], found {}", v.type_str()),
        ));
    };
    if !(2..=3).contains(&items.len()) {
        return Err(f.err(
            key,
            format!("expected 2 or 3 values, found {}", items.len()),
        ));
    }
    let mut out = [0.0; 3];
    for (i, item) in items.iter().enumerate() {
        out[i] = number(f, &format!("{key}[{i}]"), item)?;
    }
    Ok(out)
}

fn external_force_config(f: &mut Fields, base_dir: Option<&Path>) -> Result<ExternalForce> {
    let nonneg = |f: &mut Fields, key: &str| -> Result<f64> {
        let v = f.f64_or(key, 0.0)?;
        if v < 0.0 {
            return Err(f.err(key, format!("must be ≥ 0, got {v}")));
        }
        Ok(v)
    };
    Ok(match f.str_opt("kind")?.unwrap_or("none") {
        "none" => ExternalForce::None,
        "step" => {
            let start_s = nonneg(f, "start_s")?;
            let end_s = f.f64_opt("end_s")?;
            if let Some(e) = end_s {
                if e <= start_s {
                    return Err(f.err("end_s", format!("must be > start_s ({start_s}), got {e}")));
                }
            }
            ExternalForce::Step {
                start_s,
                end_s,
                force: force_vec(f, "force")?,
            }
        }
        "pulse-train" => {
            let start_s = nonneg(f, "start_s")?;
            let period_s = f.positive_or("period_s", 1.0)?;
            let width_s = f.positive_or("width_s", 0.5 * period_s)?;
            if width_s > period_s {
                return Err(f.err(
                    "width_s",
                    format!("must be ≤ period_s ({period_s}), got {width_s}"),
                ));
            }
            ExternalForce::PulseTrain {
                start_s,
                period_s,
                width_s,
                force: force_vec(f, "force")?,
            }
        }
        "csv" => {
            let spec = f.str_req("file")?;
            let path = match base_dir {
                Some(d) if Path::new(spec).is_relative() => d.join(spec),
                _ => PathBuf::from(spec),
            };
            let label = path.display().to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| f.err("file", format!("{label}: cannot read: {e}")))?;
            let samples = parse_force_csv(&text, &label)?;
            ExternalForce::Samples {
                file: label,
                samples,
            }
        }
        other => {
            return Err(f.err(
                "kind",
                format!("unknown external force `{other}` (known: none, step, pulse-train, csv)"),
            ))
        }
    })
}

/// `t, fx, fy[, fz]` per line; `#` comments, blank lines and one header line allowed;
/// t strictly increasing. Errors name the CSV file and line.
pub fn parse_force_csv(text: &str, file: &str) -> Result<Vec<(f64, [f64; 3])>> {
    let mut out: Vec<(f64, [f64; 3])> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let nums: std::result::Result<Vec<f64>, _> =
            cells.iter().map(|c| c.parse::<f64>()).collect();
        let where_ = format!("line {}", n + 1);
        let Ok(nums) = nums else {
            if out.is_empty() && cells.iter().any(|c| c.parse::<f64>().is_err()) && n == 0 {
                continue; // header
            }
            return Err(HiloError::config(
                file,
                where_,
                "expected numbers `t, fx, fy[, fz]`",
            ));
        };
        if !(3..=4).contains(&nums.len()) {
            return Err(HiloError::config(
                file,
                where_,
                format!(
                    "expected 3 or 4 columns (t, fx, fy[, fz]), found {}",
                    nums.len()
                ),
            ));
        }
        if nums.iter().any(|x| !x.is_finite()) {
            return Err(HiloError::config(file, where_, "values must be finite"));
        }
        if let Some((t_prev, _)) = out.last() {
            if nums[0] <= *t_prev {
                return Err(HiloError::config(
                    file,
                    where_,
                    format!("time must increase ({} after {t_prev})", nums[0]),
                ));
            }
        }
        out.push((nums[0], [nums[1], nums[2], *nums.get(3).unwrap_or(&0.0)]));
    }
    if out.is_empty() {
        return Err(HiloError::config(file, "(file)", "no samples"));
    }
    Ok(out)
}

fn default_preset(kind: RobotKind) -> &'static str {
    match kind {
        RobotKind::Planar4 => "table-2.1",
        RobotKind::Quanser4 => "qarm",
    }
}

/// A parameter spec that looks like a relative file path is taken relative to the
/// scenario file's folder; preset names pass through.
fn resolve_param_spec(spec: &str, base_dir: Option<&Path>) -> String {
    let p = Path::new(spec);
    if spec.ends_with(".toml") && p.is_relative() {
        if let Some(dir) = base_dir {
            let joined: PathBuf = dir.join(p);
            return joined.display().to_string();
        }
    }
    spec.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_scenario_is_valid() {
        let s = Scenario::default_scenario();
        assert_eq!(s.name, "fl-pd");
        assert_eq!(s.controller.kind, ControllerKind::FlPd);
        assert!(s.run.cycles() > 0);
    }

    fn err_of(text: &str) -> String {
        Scenario::from_toml_str(text, "bad.toml", None)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn bad_scenarios_name_file_field_and_reason() {
        let cases: &[(&str, &str)] = &[
            (
                "[run]\nrate_hz = -5",
                "bad.toml: field `run.rate_hz`: must be > 0",
            ),
            ("[run]\nrate_hz = 0", "field `run.rate_hz`: must be > 0"),
            (
                "[run]\nduration_s = \"long\"",
                "field `run.duration_s`: expected a number, found string",
            ),
            ("[run]\nrate_hz = 1e6", "field `run.rate_hz`"),
            ("[run]\nsubsteps = 0", "field `run.substeps`"),
            (
                "[run]\ndeadline_fraction = 2.0",
                "field `run.deadline_fraction`",
            ),
            ("[run]\nratehz = 5", "field `run.ratehz`: unknown key"),
            ("colour = 1", "field `colour`: unknown key"),
            (
                "[robot]\nname = \"scara\"",
                "field `robot.name`: unknown robot `scara`",
            ),
            ("[robot]\nparams = \"table-9\"", "field `robot.params`"),
            (
                "[robot]\nparams = 3",
                "field `robot.params`: expected a preset name",
            ),
            (
                "[initial]\nq = [1, 2, 3]",
                "field `initial.q`: expected 4 values, found 3",
            ),
            (
                "[initial]\nq = [1, 2, \"x\", 4]",
                "field `initial.q[2]`: expected a number",
            ),
            (
                "[initial]\nqd = [1, 2, nan, 4]",
                "field `initial.qd[2]`: must be a finite number",
            ),
            (
                "[controller]\nkind = \"magic\"",
                "field `controller.kind`: unknown controller `magic`",
            ),
            (
                "[controller]\nkp = [1, 1, -1, 1]",
                "field `controller.kp[2]`: gain must be > 0",
            ),
            (
                "[controller]\nkd = 0",
                "field `controller.kd[0]`: gain must be > 0",
            ),
            (
                "[trajectory]\nkind = \"joint-cosine\"",
                "field `trajectory.offset`: missing",
            ),
            (
                "[trajectory]\nkind = \"spiral\"",
                "field `trajectory.kind`: unknown trajectory",
            ),
            ("[fallback]\nsafe = \"pray\"", "field `fallback.safe`"),
            (
                "[fallback]\ntorque_limit = [1, 0, 1, 1]",
                "field `fallback.torque_limit[1]`",
            ),
            (
                "[run\nrate_hz = 5",
                "bad.toml: field `line 1`: invalid TOML",
            ),
            ("run = 5", "field `run`: expected a table, found integer"),
            (
                "[controller]\nkind = \"adaptive-joint\"\ngamma = [1, 2]",
                "field `controller.gamma`: expected 14 values",
            ),
            (
                "[controller]\nkind = \"adaptive-joint\"\ngamma = [1, 1, 1, 1, 1, 1, 1, -1, 1, 1, 1, 1, 1, 1]",
                "field `controller.gamma[7]`: gain must be ≥ 0",
            ),
            (
                "[controller]\nkind = \"adaptive-joint\"\ntheta_hat0 = 1\ntheta_hat0_fraction = 0.9",
                "field `controller.theta_hat0`: give either",
            ),
            (
                "[controller]\nkind = \"adaptive-joint\"\ntheta_hat0_fraction = -1",
                "field `controller.theta_hat0_fraction`: must be ≥ 0",
            ),
            (
                "[controller]\nkind = \"fl-pd\"\ngamma = 1",
                "field `controller.gamma`: unknown key",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\nkp = 1\n[trajectory]\nkind = \"task-type1\"",
                "field `controller.kp`: unknown key",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\nsubtask = \"dance\"",
                "field `controller.subtask`: unknown sub-task",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\ncompare_without_subtask = true",
                "field `controller.compare_without_subtask`: needs a sub-task",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\nlambda = 0",
                "field `controller.lambda`: must be > 0",
            ),
            (
                "[controller]\nkind = \"impedance\"\nmodel_stiffness = -3\n[trajectory]\nkind = \"point\"\nx = [1, 2]",
                "field `controller.model_stiffness`: must be > 0",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"",
                "field `trajectory.kind`: controller `adaptive-task` needs a task-space trajectory",
            ),
            (
                "[trajectory]\nkind = \"task-type1\"",
                "field `trajectory.kind`: controller `fl-pd` needs a joint-space trajectory",
            ),
            (
                "[robot]\nname = \"quanser4\"\n[controller]\nkind = \"impedance\"\n[trajectory]\nkind = \"point\"\nx = [1, 2]",
                "field `controller.kind`: controller `impedance` is for the redundant planar4 arm",
            ),
            (
                "[controller]\nkind = \"impedance\"\n[trajectory]\nkind = \"point\"",
                "field `trajectory.x`: missing",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\n[trajectory]\nkind = \"task-cosine\"\noffset = [1, 2, 3]",
                "field `trajectory.offset`: expected 2 values",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\n[trajectory]\nkind = \"task-type2\"\napproach_s = -1",
                "field `trajectory.approach_s`: must be ≥ 0",
            ),
            (
                "[external_force]\nkind = \"wind\"",
                "field `external_force.kind`: unknown external force",
            ),
            (
                "[external_force]\nkind = \"step\"",
                "field `external_force.force`: missing",
            ),
            (
                "[external_force]\nkind = \"step\"\nforce = [1]",
                "field `external_force.force`: expected 2 or 3 values",
            ),
            (
                "[external_force]\nkind = \"step\"\nforce = [1, 2]\nstart_s = 2\nend_s = 1",
                "field `external_force.end_s`: must be > start_s",
            ),
            (
                "[external_force]\nkind = \"pulse-train\"\nforce = [1, 2]\nperiod_s = 1\nwidth_s = 2",
                "field `external_force.width_s`: must be ≤ period_s",
            ),
            (
                "[external_force]\nkind = \"csv\"\nfile = \"/nonexistent/f.csv\"",
                "field `external_force.file`: /nonexistent/f.csv: cannot read",
            ),
            (
                "[external_force]\nkind = \"step\"\nforce = [1, 2]\ncolour = 3",
                "field `external_force.colour`: unknown key",
            ),
        ];
        for (text, want) in cases {
            let got = err_of(text);
            assert!(
                got.contains(want),
                "input {text:?}\n  got:  {got}\n  want: {want}"
            );
            assert!(!got.contains('\n'), "error must be one line: {got:?}");
        }
    }

    #[test]
    fn force_csv_is_parsed_and_its_errors_name_the_line() {
        let ok = parse_force_csv(
            "t, fx, fy\n0, 0, 0\n1.5, 2, -1 # push\n\n2, 0, 0, 3\n",
            "f.csv",
        )
        .unwrap();
        assert_eq!(
            ok,
            vec![
                (0.0, [0.0; 3]),
                (1.5, [2.0, -1.0, 0.0]),
                (2.0, [0.0, 0.0, 3.0])
            ]
        );
        let cases: &[(&str, &str)] = &[
            (
                "0, 1, 2\n0, 1, 2",
                "f.csv: field `line 2`: time must increase",
            ),
            ("0, 1\n", "f.csv: field `line 1`: expected 3 or 4 columns"),
            (
                "0, 1, 2\n1, x, 2",
                "f.csv: field `line 2`: expected numbers",
            ),
            ("# nothing\n", "f.csv: field `(file)`: no samples"),
        ];
        for (text, want) in cases {
            let got = parse_force_csv(text, "f.csv").unwrap_err().to_string();
            assert!(got.contains(want), "{text:?}: got {got}, want {want}");
        }
    }

    #[test]
    fn seed_task_trajectories_and_new_controllers_parse() {
        let s = Scenario::from_toml_str(
            "[controller]\nkind = \"adaptive-task\"\nsubtask = \"eq4\"\ngamma = 2\n[trajectory]\nkind = \"task-type1\"\n[external_force]\nkind = \"step\"\nforce = [1, 2]",
            "x.toml",
            None,
        )
        .unwrap();
        assert_eq!(s.trajectory, TrajectoryConfig::task_type1());
        assert_eq!(
            s.controller.subtask,
            SubTask::Linear {
                gain: 0.1,
                a: [1.0, -2.0, -0.9, 1.4]
            }
        );
        let ad = s.controller.adaptation.unwrap();
        assert_eq!(ad.gamma, vec![2.0; 14]);
        assert_eq!(ad.theta_hat0, ThetaHat0::Fraction(0.9));
        assert_eq!(
            s.external_force,
            ExternalForce::Step {
                start_s: 0.0,
                end_s: None,
                force: [1.0, 2.0, 0.0]
            }
        );
        let q = Scenario::from_toml_str(
            "[robot]\nname = \"quanser4\"\n[controller]\nkind = \"adaptive-joint\"\ntheta_hat0 = 0.5",
            "q.toml",
            None,
        )
        .unwrap();
        let ad = q.controller.adaptation.unwrap();
        assert_eq!(
            ad.theta_hat0,
            ThetaHat0::Values(vec![0.5; crate::model::QUANSER4_NP])
        );
    }

    #[test]
    fn cycles_and_period_follow_rate_and_duration() {
        let s = Scenario::from_toml_str("[run]\nrate_hz = 500\nduration_s = 3", "x.toml", None)
            .unwrap();
        assert_eq!(s.run.cycles(), 1500);
        assert_eq!(s.run.period_ns(), 2_000_000);
        assert_eq!(s.name, "x");
    }
}
