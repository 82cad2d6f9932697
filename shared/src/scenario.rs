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
}

impl ControllerKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            ControllerKind::FlPd => "fl-pd",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    pub kp: [f64; 4],
    pub kd: [f64; 4],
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
    /// Where it came from (a path, or `<built-in fl-pd>`).
    pub file: String,
    pub description: String,
    pub robot: RobotParams,
    pub run: RunConfig,
    pub q0: [f64; 4],
    pub qd0: [f64; 4],
    pub controller: ControllerConfig,
    pub trajectory: TrajectoryConfig,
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
        let mut ctl_f = top.sub("controller", &empty)?;
        let kind_s = ctl_f.str_opt("kind")?.unwrap_or("fl-pd");
        let ckind = match kind_s {
            "fl-pd" => ControllerKind::FlPd,
            other => {
                return Err(ctl_f.err(
                    "kind",
                    format!("unknown controller `{other}` (known: fl-pd)"),
                ))
            }
        };
        let kp = ctl_f.arr_or_scalar::<4>("kp", [100.0; 4])?;
        let kd = ctl_f.arr_or_scalar::<4>("kd", [20.0; 4])?;
        for (i, (p, d)) in kp.iter().zip(&kd).enumerate() {
            if *p <= 0.0 {
                return Err(ctl_f.err(&format!("kp[{i}]"), format!("gain must be > 0, got {p}")));
            }
            if *d <= 0.0 {
                return Err(ctl_f.err(&format!("kd[{i}]"), format!("gain must be > 0, got {d}")));
            }
        }
        ctl_f.finish()?;
        let controller = ControllerConfig {
            kind: ckind,
            kp,
            kd,
        };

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
            other => {
                return Err(tr_f.err(
                    "kind",
                    format!("unknown trajectory `{other}` (known: joint-cosine, hold)"),
                ))
            }
        };
        tr_f.finish()?;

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

        top.finish()?;
        Ok(Scenario {
            name,
            file: file.to_string(),
            description,
            robot,
            run,
            q0,
            qd0,
            controller,
            trajectory,
            fallback,
        })
    }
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
    fn cycles_and_period_follow_rate_and_duration() {
        let s = Scenario::from_toml_str("[run]\nrate_hz = 500\nduration_s = 3", "x.toml", None)
            .unwrap();
        assert_eq!(s.run.cycles(), 1500);
        assert_eq!(s.run.period_ns(), 2_000_000);
        assert_eq!(s.name, "x");
    }
}
