//! A scenario file as written: the serde schema of the whole file, how its text is
//! parsed (errors naming file and dotted key), and the checks across sections.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::check::{Check, Checked};
use crate::fallback::FallbackConfig;
use crate::force::ExternalForceFile;
use crate::law::{ControllerConfig, ControllerKind, ImpedanceForm};
use crate::run::RunConfig;
use crate::serde_error::{from_serde, TAGGED};
use crate::trajectory::TrajectoryConfig;
use crate::values::{joint_list, Joints};
use hilo_model::error::{ConfigError, ParamsError};
use hilo_model::model::{PLANAR4_NP, QUANSER4_NP};
use hilo_model::params::{RobotKind, RobotParams};
use hilo_model::rbd::Model as RbdModel;

#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Default: the file's stem.
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub robot: RobotSection,
    #[serde(default)]
    pub run: RunConfig,
    #[serde(default)]
    pub initial: Initial,
    #[serde(default)]
    pub controller: ControllerConfig,
    #[serde(default)]
    pub trajectory: TrajectoryConfig,
    #[serde(default)]
    pub external_force: ExternalForceFile,
    #[serde(default)]
    pub fallback: FallbackConfig,
    /// `[expect]`, parsed by the expectation language (paths of the run summary).
    #[serde(default)]
    pub expect: Option<toml::Table>,
    /// One line per outdated spelling the file still uses (see `move_deprecated`).
    #[serde(skip)]
    pub notes: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    #[serde(default = "planar4")]
    pub name: RobotKind,
    /// A preset name, a parameter file path or an inline table (default: the robot's
    /// first preset, `table-2.1` / `qarm`).
    #[serde(default)]
    pub params: Option<toml::Value>,
    /// A URDF file (relative to the scenario file) instead of a seed robot: the chain
    /// from its root to `tip` ([`hilo_model::urdf`]).
    #[serde(default)]
    pub urdf: Option<String>,
    /// The chain's tip link (default: the URDF's only leaf).
    #[serde(default)]
    pub tip: Option<String>,
    /// The loaded chain (set by [`ScenarioFile::validate_in`]).
    #[serde(skip)]
    pub model: Option<std::sync::Arc<RbdModel>>,
}

fn planar4() -> RobotKind {
    RobotKind::Planar4
}

impl Default for RobotSection {
    fn default() -> Self {
        RobotSection {
            name: RobotKind::Planar4,
            params: None,
            urdf: None,
            tip: None,
            model: None,
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    #[serde(default, deserialize_with = "joint_list")]
    pub q: Joints,
    #[serde(default, deserialize_with = "joint_list")]
    pub qd: Joints,
}

/// Where the parameter count Θ of each robot comes from.
pub fn n_params(kind: RobotKind) -> usize {
    match kind {
        RobotKind::Planar4 => PLANAR4_NP,
        RobotKind::Quanser4 => QUANSER4_NP,
    }
}

impl ScenarioFile {
    /// Parse scenario text. `file` names it in errors. Checks types and keys only;
    /// [`Self::validate`] checks ranges and the sections against each other.
    pub fn parse(text: &str, file: &str) -> Result<ScenarioFile, ConfigError> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let where_ = e
                .span()
                .map(|s| {
                    let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                    format!("line {line}")
                })
                .unwrap_or_else(|| "(syntax)".into());
            ConfigError::new(file, where_, format!("invalid TOML: {}", e.message()))
        })?;
        for (section, _) in TAGGED {
            retag(&mut table, section, file)?;
        }
        let mut parsed: ScenarioFile = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| from_serde(file, e))?;
        parsed.move_deprecated(file);
        Ok(parsed)
    }

    /// `controller.compare_without_subtask` is now `run.compare_without_subtask` (a
    /// launcher instruction); the old spelling still works, with a note in `notes`
    /// (printed once by `hilo run`, not by each role that reads the file).
    fn move_deprecated(&mut self, file: &str) {
        if let ControllerConfig::AdaptiveTask(a) = &mut self.controller {
            if let Some(v) = a.compare_without_subtask.take() {
                self.notes.push(format!(
                    "{file}: field `controller.compare_without_subtask`: deprecated, \
                     write `compare_without_subtask = {v}` under [run]"
                ));
                self.run.compare_without_subtask |= v;
            }
        }
    }

    /// Range checks of every section, Γ and Θ̂(0) sized for the robot, and the checks
    /// across sections (a law and its reference in the same space, on a robot that
    /// can do it).
    pub fn validate(&mut self, file: &str) -> Checked {
        self.validate_in(file, None)
    }

    /// As [`Self::validate`], first loading `robot.urdf` (relative to `base_dir`) so
    /// that every per-joint list is checked against the chain's joint count.
    pub fn validate_in(&mut self, file: &str, base_dir: Option<&Path>) -> Checked {
        let c = Check { file };
        self.load_urdf(&c, base_dir)?;
        let n = self.n_joints();
        self.run.validate(&c)?;
        self.initial.q.size_for(n, "initial.q", &c)?;
        self.initial.qd.size_for(n, "initial.qd", &c)?;
        c.all_finite("initial.q", self.initial.q.as_slice())?;
        c.all_finite("initial.qd", self.initial.qd.as_slice())?;
        self.controller.size_for(n, &c)?;
        self.controller.resolve(self.n_params(), &c)?;
        self.trajectory.size_for(n, &c)?;
        self.trajectory.validate(&c)?;
        self.fallback.size_for(n, &c)?;
        self.fallback.validate(&c)?;
        self.check_combination(&c)
    }

    /// Joints of the scenario's robot (4 for the seed robots).
    pub fn n_joints(&self) -> usize {
        self.robot.model.as_ref().map_or(4, |m| m.nv())
    }

    /// Length of the robot's Θ (10 per body for a URDF chain).
    pub fn n_params(&self) -> usize {
        match &self.robot.model {
            Some(m) => 10 * m.nv(),
            None => n_params(self.robot.name),
        }
    }

    /// `robot.urdf` and `robot.tip`: the chain, once (a URDF robot has no `name` or
    /// `params`: its parameters are in the file).
    fn load_urdf(&mut self, c: &Check, base_dir: Option<&Path>) -> Checked {
        let Some(spec) = &self.robot.urdf else {
            if self.robot.tip.is_some() {
                return Err(c.err(
                    "robot.tip",
                    "needs `robot.urdf` (a seed robot has no tip to choose)",
                ));
            }
            return Ok(());
        };
        if self.robot.model.is_some() {
            return Ok(());
        }
        if self.robot.params.is_some() {
            return Err(c.err(
                "robot.params",
                "a URDF robot's parameters are in its file: give `urdf` or `params`, not both",
            ));
        }
        let path = match base_dir {
            Some(dir) if Path::new(spec).is_relative() => dir.join(spec),
            _ => PathBuf::from(spec),
        };
        let model = hilo_model::urdf::load_file(&path, self.robot.tip.as_deref()).map_err(|e| {
            let field = match e {
                hilo_model::urdf::UrdfError::NoSuchTip { .. }
                | hilo_model::urdf::UrdfError::SeveralLeaves { .. } => "robot.tip",
                _ => "robot.urdf",
            };
            c.err(field, e.to_string())
        })?;
        self.robot.model = Some(std::sync::Arc::new(model));
        Ok(())
    }

    fn check_combination(&self, c: &Check) -> Checked {
        let kind = self.controller.kind();
        if kind.is_task_space() != self.trajectory.is_task_space() {
            let want = if kind.is_task_space() {
                "a task-space trajectory (task-type1, task-type2, task-cosine, point)"
            } else {
                "a joint-space trajectory (joint-cosine, hold)"
            };
            return Err(c.err(
                "trajectory.kind",
                format!("controller `{}` needs {want}", kind.as_str()),
            ));
        }
        if let ControllerConfig::Impedance(_) = self.controller {
            if !matches!(self.trajectory, TrajectoryConfig::Point { .. }) {
                return Err(c.err(
                    "trajectory.kind",
                    "controller `impedance` needs a `point` trajectory (X_eq)",
                ));
            }
        }
        if self.robot.model.is_some()
            && !matches!(
                kind,
                ControllerKind::FlPd
                    | ControllerKind::AdaptiveJoint
                    | ControllerKind::Impedance
                    | ControllerKind::AdaptiveTask
                    | ControllerKind::Command
            )
        {
            return Err(c.err(
                "controller.kind",
                format!(
                    "controller `{}` does not run on a URDF robot (fl-pd, adaptive-joint, adaptive-task, impedance or an external command do)",
                    kind.as_str()
                ),
            ));
        }
        if let ControllerConfig::Impedance(i) = &self.controller {
            if self.robot.model.is_some() && matches!(i.form(), ImpedanceForm::SeedEq11 { .. }) {
                return Err(c.err(
                    "controller.form",
                    "`seed-eq11` is the planar arm's study of the printed eq. 11; a URDF robot runs `standard`",
                ));
            }
        }
        self.check_task_dim(c)?;
        if kind.is_task_space()
            && self.robot.model.is_none()
            && self.robot.name != RobotKind::Planar4
        {
            // The Quanser arm is not redundant for a position task (docs/models.md).
            return Err(c.err(
                "controller.kind",
                format!(
                    "controller `{}` is for the redundant planar4 arm, not {}",
                    kind.as_str(),
                    self.robot.name.as_str()
                ),
            ));
        }
        let has_subtask = match &self.controller {
            ControllerConfig::AdaptiveTask(a) => {
                a.check_robot(self.robot.model.is_some(), c)?;
                a.has_subtask()
            }
            _ => false,
        };
        if self.run.compare_without_subtask && !has_subtask {
            return Err(c.err(
                "run.compare_without_subtask",
                "needs an adaptive-task controller with a sub-task to compare against (set `controller.subtask`)",
            ));
        }
        Ok(())
    }

    /// A task trajectory is the tip position: planar (x, y) on planar4, spatial
    /// (x, y, z) on a URDF robot.
    fn check_task_dim(&self, c: &Check) -> Checked {
        let Some((dim, field)) = self.trajectory.task_dim() else {
            return Ok(());
        };
        let (want, robot) = match self.robot.model {
            Some(_) => (3, "a URDF robot's tip position is (x, y, z)"),
            None => (2, "the planar arm's task is (x, y)"),
        };
        if dim == want {
            return Ok(());
        }
        Err(c.err(
            field,
            format!("expected {want} values, found {dim} ({robot})"),
        ))
    }

    /// The robot's parameters: `robot.params` as a preset name, a file (relative to
    /// `base_dir`) or an inline table.
    pub fn robot_params(
        &self,
        file: &str,
        base_dir: Option<&Path>,
    ) -> Result<RobotParams, ConfigError> {
        let kind = self.robot.name;
        let here = |e: ParamsError| e.into_config(file, "robot.params");
        match &self.robot.params {
            None => RobotParams::load(kind, kind.default_preset()).map_err(here),
            Some(toml::Value::String(spec)) => {
                RobotParams::load(kind, &resolve_param_spec(spec, base_dir)).map_err(here)
            }
            Some(toml::Value::Table(t)) => RobotParams::from_table(kind, t, file, "robot.params."),
            Some(other) => Err(ConfigError::new(
                file,
                "robot.params",
                format!(
                    "expected a preset name, a file path or a table, found {}",
                    other.type_str()
                ),
            )),
        }
    }
}

/// serde's externally tagged enums are spelt `{ variant = { fields } }`; the file
/// spells them `kind = "variant"` beside the fields. Rewrite one into the other
/// (`kind` may be left out: the enum's default variant) so that every key inside a
/// variant keeps its full path in error messages, which serde's internally tagged
/// enums (buffered) would lose.
fn retag(table: &mut toml::Table, section: &str, file: &str) -> Result<(), ConfigError> {
    let Some(toml::Value::Table(t)) = table.get_mut(section) else {
        return Ok(()); // absent (default) or not a table (serde names the type)
    };
    let kind = match t.remove("kind") {
        None if t.is_empty() => {
            table.remove(section);
            return Ok(());
        }
        // `[controller] command = [...]` needs no `kind`.
        None if section == "controller" && t.contains_key("command") => "command".to_string(),
        None => default_kind(section).to_string(),
        Some(toml::Value::String(k)) => k,
        Some(other) => {
            return Err(ConfigError::new(
                file,
                format!("{section}.kind"),
                format!("expected a string, found {}", other.type_str()),
            ))
        }
    };
    let fields = std::mem::take(t);
    t.insert(kind, toml::Value::Table(fields));
    Ok(())
}

fn default_kind(section: &str) -> &'static str {
    match section {
        "controller" => "fl-pd",
        "trajectory" => "hold",
        _ => "none",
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

    fn parsed(text: &str) -> Result<ScenarioFile, ConfigError> {
        let mut f = ScenarioFile::parse(text, "t.toml")?;
        f.validate("t.toml")?;
        Ok(f)
    }

    #[test]
    fn an_empty_file_is_fl_pd_holding_on_planar4() {
        let f = parsed("").unwrap();
        // The default law, its per-joint gains sized for planar4's four joints.
        let mut law = ControllerConfig::default();
        law.size_for(4, &Check { file: "t.toml" }).unwrap();
        law.resolve(PLANAR4_NP, &Check { file: "t.toml" }).unwrap();
        assert_eq!(f.controller, law);
        assert_eq!(f.trajectory, TrajectoryConfig::Hold);
        assert_eq!(f.robot.name, RobotKind::Planar4);
        assert_eq!(f.run, RunConfig::default());
        // A section without `kind` is its default variant, with its keys checked.
        let f = parsed("[controller]\nkp = 50").unwrap();
        let ControllerConfig::FlPd(g) = f.controller else {
            panic!("{:?}", f.controller)
        };
        assert_eq!((g.kp.four(), g.kd.four()), ([50.0; 4], [20.0; 4]));
    }

    #[test]
    fn adaptation_is_sized_for_the_robot() {
        let f = parsed(
            "[robot]\nname = \"quanser4\"\n[controller]\nkind = \"adaptive-joint\"\ngamma = 0.5",
        )
        .unwrap();
        let ad = f.controller.adaptation().unwrap();
        assert_eq!(ad.gamma, vec![0.5; QUANSER4_NP]);
        let e = parsed("[controller]\nkind = \"adaptive-joint\"\ntheta_hat0 = [1, 2]").unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("t.toml: field `controller.theta_hat0`: expected {PLANAR4_NP} values (one per parameter), found 2")
        );
    }

    #[test]
    fn keys_inside_a_law_keep_their_full_path() {
        let e = parsed("[controller]\nkind = \"impedance\"\nmodel_mass = [1]\n[trajectory]\nkind = \"point\"\nx = [1, 2]")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `controller.model_mass`: expected a number, found array"
        );
        let e = parsed("[controller]\nkind = \"magic\"").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `controller.kind`: unknown controller `magic` (known: fl-pd, adaptive-joint, adaptive-task, impedance, command)"
        );
    }

    #[test]
    fn task_trajectories_are_planar_or_spatial_as_written() {
        use crate::task_vec::TaskVec;
        let cos3 = "[trajectory]\nkind = \"task-cosine\"\noffset = [0.4, 0, 0.5]\namplitude = [0.1, 0.1, 0.05]";
        let f = ScenarioFile::parse(cos3, "t.toml").unwrap();
        let TrajectoryConfig::TaskCosine {
            offset,
            amplitude,
            omega,
            ..
        } = f.trajectory
        else {
            panic!("{:?}", f.trajectory)
        };
        assert_eq!(offset.three(), [0.4, 0.0, 0.5]);
        assert_eq!(amplitude.three(), [0.1, 0.1, 0.05]);
        // An absent list is zeros of offset's length.
        assert_eq!(omega, TaskVec::zeros(3));
        let f =
            ScenarioFile::parse("[trajectory]\nkind = \"point\"\nx = [1, 2, 3]", "t.toml").unwrap();
        assert_eq!(
            f.trajectory,
            TrajectoryConfig::Point {
                x: [1.0, 2.0, 3.0].into()
            }
        );
        // The planar arm's task is (x, y): a 3-D one names the field.
        let e = parsed(
            "[controller]\nkind = \"impedance\"\n[trajectory]\nkind = \"point\"\nx = [1, 2, 3]",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `trajectory.x`: expected 2 values, found 3 (the planar arm's task is (x, y))"
        );
        let e = parsed(&format!("[controller]\nkind = \"adaptive-task\"\n{cos3}")).unwrap_err();
        assert!(
            e.to_string()
                .contains("field `trajectory.offset`: expected 2 values, found 3"),
            "{e}"
        );
        // Lists of one curve have one length; 1 or 4 entries are no task vector.
        let e = parsed("[controller]\nkind = \"adaptive-task\"\n[trajectory]\nkind = \"task-cosine\"\noffset = [1, 2]\nomega = [1, 1, 1]")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `trajectory.omega`: expected 2 values (as `offset`), found 3"
        );
        let e = parsed("[trajectory]\nkind = \"point\"\nx = [1, 2, 3, 4]").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `trajectory.x`: expected 2 or 3 values, found 4"
        );
    }

    #[test]
    fn law_options_and_their_unknown_values() {
        use crate::law::{FlPdForm, ImpedanceForm, TaskTerm};
        let f = parsed("[controller]\nkind = \"fl-pd\"\ndegrade = \"no-inertia\"").unwrap();
        let ControllerConfig::FlPd(g) = &f.controller else {
            panic!("fl-pd")
        };
        assert_eq!(g.form(), FlPdForm::NoInertia);
        let e = parsed("[controller]\nkind = \"fl-pd\"\ndegrade = \"x\"").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `controller.degrade`: unknown degraded form `x` (known: no-inertia)"
        );
        let f = parsed("[controller]\nkind = \"adaptive-task\"\ntask_term = \"seed\"\nkr = 5\n[trajectory]\nkind = \"task-type1\"").unwrap();
        let ControllerConfig::AdaptiveTask(a) = &f.controller else {
            panic!("adaptive-task")
        };
        assert_eq!(a.task_term(), TaskTerm::Seed { kr: 5.0, kj: 10.0 });
        let e = parsed("[controller]\nkind = \"adaptive-task\"\ntask_term = \"x\"").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `controller.task_term`: unknown task term `x` (known: kx, seed, seed-as-printed)"
        );
        let f = parsed("[controller]\nkind = \"impedance\"\nform = \"seed-eq11\"\n[trajectory]\nkind = \"point\"\nx = [1, 2]").unwrap();
        let ControllerConfig::Impedance(i) = &f.controller else {
            panic!("impedance")
        };
        assert_eq!(i.form(), ImpedanceForm::SeedEq11 { lambda2: 1.0 });
        let e = parsed("[controller]\nkind = \"impedance\"\nform = \"x\"").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.toml: field `controller.form`: unknown impedance form `x` (known: standard, seed-eq11)"
        );
        let imp = "[controller]\nkind = \"impedance\"\ndegrade = \"no-inertia\"\n";
        let pt = "[trajectory]\nkind = \"point\"\nx = [1, 2]";
        let f = parsed(&format!("{imp}{pt}")).unwrap();
        let ControllerConfig::Impedance(i) = &f.controller else {
            panic!("impedance")
        };
        assert_eq!(i.form(), ImpedanceForm::NoInertia);
        let e = parsed(&format!("{imp}form = \"seed-eq11\"\n{pt}")).unwrap_err();
        assert!(
            e.to_string()
                .contains("field `controller.degrade`: degrades the standard form only"),
            "{e}"
        );
    }
}
