//! Scenario files: one TOML file per experiment. The schema, its parsing and its
//! checks are the `hilo-scenario` crate; this module resolves a parsed file into what
//! the roles run: the robot's parameters loaded, a CSV force read, the `[expect]`
//! table parsed against the run summary's paths.

use std::path::Path;

use std::sync::Arc;

use crate::error::Result;
use hilo_model::params::RobotParams;
use hilo_model::rbd::Model as RbdModel;
use hilo_scenario::file::ScenarioFile;
pub use hilo_scenario::values::Joints;

pub use hilo_scenario::adaptation::{AdaptationConfig, ThetaHat0};
pub use hilo_scenario::fallback::{FallbackConfig, SafeTorque};
pub use hilo_scenario::force::{parse_force_csv, ExternalForce};
pub use hilo_scenario::law::{
    AdaptiveJointConfig, AdaptiveTaskConfig, ControllerConfig, ControllerKind, FlPdConfig,
    FlPdForm, ImpedanceConfig, ImpedanceForm, ReferenceModel, SubTask, TaskTerm,
};
pub use hilo_scenario::run::RunConfig;
pub use hilo_scenario::trajectory::TrajectoryConfig;

/// The scenario `cargo run --release` runs when given none.
pub const DEFAULT_SCENARIO_NAME: &str = "fl-pd";
/// Its text, built in so the binary works from any directory.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../scenarios/fl-pd.toml");

#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub name: String,
    /// `[expect]`: checked by `hilo run` at the end of the run (see `expect.rs`).
    pub expect: Vec<crate::expect::Expectation>,
    /// Where it came from (a path, or `<built-in fl-pd>`).
    pub file: String,
    pub description: String,
    /// The seed robot's parameters (unused when [`Self::urdf`] is set).
    pub robot: RobotParams,
    /// `[robot] urdf = …`: the chain loaded from a URDF file; the plant and the laws
    /// then run the generic n-joint algorithms (`hilo_model::rbd`).
    pub urdf: Option<Arc<RbdModel>>,
    /// The URDF file as the scenario names it (resolved against the scenario's folder).
    pub urdf_file: Option<String>,
    pub run: RunConfig,
    /// One entry per joint (4 for the seed robots, n for a URDF robot).
    pub q0: Joints,
    pub qd0: Joints,
    pub controller: ControllerConfig,
    pub trajectory: TrajectoryConfig,
    pub external_force: ExternalForce,
    pub fallback: FallbackConfig,
    /// Deprecation notes (one line each) for outdated spellings the file still uses.
    pub notes: Vec<String>,
}

impl Scenario {
    /// Joints of the robot: 4 for the seed robots, the chain's n for a URDF.
    pub fn n_joints(&self) -> usize {
        self.urdf.as_ref().map_or(4, |m| m.nv())
    }

    /// The robot's name as messages and summaries carry it: the seed robot's kind, or
    /// the URDF's robot name.
    pub fn robot_name(&self) -> String {
        match &self.urdf {
            Some(m) => m.name.clone(),
            None => self.robot.kind().as_str().to_string(),
        }
    }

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
        let text = std::fs::read_to_string(path).map_err(|e| {
            crate::error::HiloError::config(&label, "(file)", format!("cannot read: {e}"))
        })?;
        Scenario::from_toml_str(&text, &label, path.parent())
    }

    /// Parse scenario text. `base_dir` resolves relative parameter and CSV paths.
    pub fn from_toml_str(text: &str, file: &str, base_dir: Option<&Path>) -> Result<Scenario> {
        let mut f = ScenarioFile::parse(text, file)?;
        f.validate_in(file, base_dir)?;
        let robot = f.robot_params(file, base_dir)?;
        let check = hilo_scenario::check::Check { file };
        let external_force = f.external_force.resolve(&check, base_dir)?;
        // [expect]: what must hold at the end (paths checked now, not after the run).
        let expect = match &f.expect {
            Some(t) => crate::expect::parse_table(t, file)?,
            None => Vec::new(),
        };
        let stem = Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(DEFAULT_SCENARIO_NAME);
        Ok(Scenario {
            name: f.name.unwrap_or_else(|| stem.to_string()),
            expect,
            file: file.to_string(),
            description: f.description,
            robot,
            urdf: f.robot.model.clone(),
            urdf_file: f.robot.urdf.clone(),
            run: f.run,
            q0: f.initial.q,
            qd0: f.initial.qd,
            controller: f.controller,
            trajectory: f.trajectory,
            external_force,
            fallback: f.fallback,
            notes: f.notes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_scenario_is_valid() {
        let s = Scenario::default_scenario();
        assert_eq!(s.name, "fl-pd");
        assert_eq!(s.controller.kind(), ControllerKind::FlPd);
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
                "[run]\ncompare_without_subtask = true\n[controller]\nkind = \"adaptive-task\"\n[trajectory]\nkind = \"task-type1\"",
                "field `run.compare_without_subtask`: needs an adaptive-task controller with a sub-task",
            ),
            (
                "[run]\ncompare_without_subtask = true",
                "field `run.compare_without_subtask`: needs an adaptive-task controller",
            ),
            (
                "[controller]\nkind = \"fl-pd\"\ncompare_without_subtask = true",
                "field `controller.compare_without_subtask`: unknown key",
            ),
            (
                "[controller]\nkp = \"stiff\"",
                "field `controller.kp`: expected a number or an array of numbers, found string",
            ),
            (
                "[controller]\nkind = \"adaptive-joint\"\nkd = [1, 1, true, 1]",
                "field `controller.kd[2]`: expected a number, found boolean",
            ),
            (
                "[controller]\nkind = 3",
                "field `controller.kind`: expected a string, found integer",
            ),
            (
                "[controller]\nkind = \"adaptive-task\"\nsubtask_gain = 1\n[trajectory]\nkind = \"task-type1\"",
                "field `controller.subtask_gain`: needs a sub-task",
            ),
            (
                "[controller]\nkind = \"impedance\"\n[trajectory]\nkind = \"task-type1\"",
                "field `trajectory.kind`: controller `impedance` needs a `point` trajectory",
            ),
            (
                "[trajectory]\nkind = \"joint-cosine\"\noffset = [0, 0, 0, 0]\nomega = 1",
                "field `trajectory.omega`: expected an array of numbers, found integer",
            ),
            ("[robot]\nurdf = \"nope.urdf\"", "bad.toml: field `robot.urdf`: nope.urdf: cannot read"),
            (
                "[robot]\nurdf = \"../models/panda.urdf\"\ntip = \"hand\"",
                "field `robot.tip`: ../models/panda.urdf: tip link `hand` does not exist",
            ),
            (
                "[robot]\nurdf = \"../models/panda.urdf\"",
                "field `robot.tip`: ../models/panda.urdf: the tree has several leaves",
            ),
            (
                "[robot]\nurdf = \"../models/panda.urdf\"\ntip = \"panda_hand_tcp\"\n[initial]\nq = [0, 0, 0, 0]",
                "field `initial.q`: expected 7 values, found 4",
            ),
            (
                "[robot]\nurdf = \"../models/ur5.urdf\"\ntip = \"tool0\"\n[controller]\nkind = \"adaptive-joint\"\ngamma = [1, 2]",
                "field `controller.gamma`: expected 60 values",
            ),
            ("[robot]\ntip = \"x\"", "field `robot.tip`: needs `robot.urdf`"),
            (
                "[robot]\nurdf = \"../models/panda.urdf\"\ntip = \"panda_hand_tcp\"\n[controller]\nkind = \"impedance\"\nform = \"seed-eq11\"\n[trajectory]\nkind = \"point\"\nx = [1, 2, 3]",
                "field `controller.form`: `seed-eq11` is the planar arm's study",
            ),
            ("[run]\nsubsteps = -2", "field `run.substeps`: must be an integer ≥ 0, got -2"),
            ("[run]\nlockstep = 1", "field `run.lockstep`: expected true or false, found integer"),
            ("[expect]\n\"nonsense.path\" = \"<= 1\"", "field `expect.nonsense.path`: unknown summary path"),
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
        let ControllerConfig::AdaptiveTask(c) = &s.controller else {
            panic!("{:?}", s.controller)
        };
        assert_eq!(
            c.subtask(),
            SubTask::Linear {
                gain: 0.1,
                a: [1.0, -2.0, -0.9, 1.4]
            }
        );
        let ad = s.controller.adaptation().unwrap();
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
        let ad = q.controller.adaptation().unwrap();
        assert_eq!(
            ad.theta_hat0,
            ThetaHat0::Values(vec![0.5; hilo_model::model::QUANSER4_NP])
        );
    }

    #[test]
    fn compare_without_subtask_is_a_run_setting_and_the_old_spelling_still_works() {
        let law = "[trajectory]\nkind = \"task-type1\"\n[controller]\nkind = \"adaptive-task\"\nsubtask = \"manipulability\"\n";
        let new = Scenario::from_toml_str(
            &format!("[run]\ncompare_without_subtask = true\n{law}"),
            "x.toml",
            None,
        )
        .unwrap();
        assert!(new.run.compare_without_subtask);
        let old = Scenario::from_toml_str(
            &format!("{law}compare_without_subtask = true\n"),
            "x.toml",
            None,
        )
        .unwrap();
        assert_eq!(
            old.notes,
            ["x.toml: field `controller.compare_without_subtask`: deprecated, write `compare_without_subtask = true` under [run]"]
        );
        assert!(new.notes.is_empty());
        assert_eq!(
            Scenario {
                notes: Vec::new(),
                ..old
            },
            new,
            "the deprecated spelling means the same"
        );
        let without = Scenario::from_toml_str(law, "x.toml", None).unwrap();
        assert!(!without.run.compare_without_subtask);
    }

    #[test]
    fn every_committed_scenario_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let text = std::fs::read_to_string(&p).unwrap();
                assert!(
                    !text.contains("[controller]")
                        || !controller_table(&text).contains("compare_without_subtask"),
                    "{}: uses the deprecated spelling",
                    p.display()
                );
                let s = Scenario::load(Some(&p)).unwrap_or_else(|e| panic!("{e}"));
                assert!(s.run.cycles() > 0);
                n += 1;
            }
        }
        assert!(n >= 8, "{n} scenarios");
        let m = Scenario::load(Some(&dir.join("manipulability.toml"))).unwrap();
        assert!(m.run.compare_without_subtask);
    }

    /// The text of the `[controller]` section.
    fn controller_table(text: &str) -> &str {
        let start = text.find("[controller]").unwrap_or(text.len());
        let rest = &text[start..];
        let end = rest[1..].find("\n[").map_or(rest.len(), |i| i + 1);
        &rest[..end]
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
