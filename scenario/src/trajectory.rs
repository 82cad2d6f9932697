//! `[trajectory]`: the reference the law tracks, joint or task space (`kind = "…"`).

use std::f64::consts::{FRAC_PI_2, PI};

use serde::Deserialize;

use crate::task_vec::TaskVec;
use crate::values::{joint_list, Joints};

use crate::check::{Check, Checked};

// JointCosine holds four fixed-capacity per-joint lists (≈ 600 bytes): read once at
// configure time and kept by value so the laws copy it without allocating; the size
// difference to the other variants costs nothing that matters.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(from = "TrajectoryFile")]
pub enum TrajectoryConfig {
    /// `q_d,i(t) = offset_i + amplitude_i cos(omega_i t + phase_i)` (seed eqs. 7, 12).
    JointCosine {
        offset: Joints,
        amplitude: Joints,
        omega: Joints,
        phase: Joints,
    },
    /// Hold the initial configuration.
    #[default]
    Hold,
    /// Task space: `x_d,i(t) = offset_i + amplitude_i cos(omega_i t + phase_i)`;
    /// the seed's Type 1 and Type 2 (2.1.1, eq. 1) are presets of this. Planar
    /// (x, y) on planar4, spatial (x, y, z) on a URDF robot's tip.
    TaskCosine {
        offset: TaskVec,
        amplitude: TaskVec,
        omega: TaskVec,
        phase: TaskVec,
        /// Blend from the initial end-effector position onto the curve over this
        /// long (quintic, s; 0 = start on the curve's error directly).
        approach_s: f64,
    },
    /// Task space: a constant point (impedance regulation: X_eq), 2 or 3 entries as
    /// `TaskCosine`.
    Point { x: TaskVec },
}

/// The table as written; `task-type1`/`task-type2` name the seed's curves.
#[allow(clippy::large_enum_variant)] // as TrajectoryConfig: parsed once
#[derive(Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
enum TrajectoryFile {
    JointCosine {
        #[serde(deserialize_with = "joint_list")]
        offset: Joints,
        #[serde(default, deserialize_with = "joint_list")]
        amplitude: Joints,
        #[serde(default, deserialize_with = "joint_list")]
        omega: Joints,
        #[serde(default, deserialize_with = "joint_list")]
        phase: Joints,
    },
    Hold {},
    TaskType1 {
        #[serde(default)]
        approach_s: f64,
    },
    TaskType2 {
        #[serde(default)]
        approach_s: f64,
    },
    /// An absent amplitude, omega or phase is zeros of offset's length.
    TaskCosine {
        offset: TaskVec,
        #[serde(default)]
        amplitude: Option<TaskVec>,
        #[serde(default)]
        omega: Option<TaskVec>,
        #[serde(default)]
        phase: Option<TaskVec>,
        #[serde(default)]
        approach_s: f64,
    },
    Point {
        x: TaskVec,
    },
}

impl From<TrajectoryFile> for TrajectoryConfig {
    fn from(f: TrajectoryFile) -> Self {
        let with_approach = |t: TrajectoryConfig, s: f64| match t {
            TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                ..
            } => TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                approach_s: s,
            },
            other => other,
        };
        match f {
            TrajectoryFile::JointCosine {
                offset,
                amplitude,
                omega,
                phase,
            } => TrajectoryConfig::JointCosine {
                offset,
                amplitude,
                omega,
                phase,
            },
            TrajectoryFile::Hold {} => TrajectoryConfig::Hold,
            TrajectoryFile::TaskType1 { approach_s } => {
                with_approach(TrajectoryConfig::task_type1(), approach_s)
            }
            TrajectoryFile::TaskType2 { approach_s } => {
                with_approach(TrajectoryConfig::task_type2(), approach_s)
            }
            TrajectoryFile::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                approach_s,
            } => {
                let zeros = TaskVec::zeros(offset.dim());
                TrajectoryConfig::TaskCosine {
                    offset,
                    amplitude: amplitude.unwrap_or(zeros),
                    omega: omega.unwrap_or(zeros),
                    phase: phase.unwrap_or(zeros),
                    approach_s,
                }
            }
            TrajectoryFile::Point { x } => TrajectoryConfig::Point { x },
        }
    }
}

impl TrajectoryConfig {
    /// The `kind` values, for the "unknown trajectory" message.
    pub const KINDS: &'static str =
        "joint-cosine, hold, task-type1, task-type2, task-cosine, point";

    pub fn is_task_space(&self) -> bool {
        matches!(
            self,
            TrajectoryConfig::TaskCosine { .. } | TrajectoryConfig::Point { .. }
        )
    }

    /// Seed 001 2.1.1 eq. 1, Type 1: x = 1 + 0.3 cos(πt), y = 3 + 0.3 sin(πt).
    pub fn task_type1() -> Self {
        TrajectoryConfig::TaskCosine {
            offset: [1.0, 3.0].into(),
            amplitude: [0.3, 0.3].into(),
            omega: [PI, PI].into(),
            phase: [0.0, -FRAC_PI_2].into(),
            approach_s: 0.0,
        }
    }

    /// Seed 001 2.1.1 eq. 1, Type 2: x = 1 + cos(0.2πt), y = 3.1 + 0.2 sin(πt).
    pub fn task_type2() -> Self {
        TrajectoryConfig::TaskCosine {
            offset: [1.0, 3.1].into(),
            amplitude: [1.0, 0.2].into(),
            omega: [0.2 * PI, PI].into(),
            phase: [0.0, -FRAC_PI_2].into(),
            approach_s: 0.0,
        }
    }

    /// A joint-space trajectory's lists fixed to the robot's `n` joints.
    pub fn size_for(&mut self, n: usize, c: &Check) -> Checked {
        if let TrajectoryConfig::JointCosine {
            offset,
            amplitude,
            omega,
            phase,
        } = self
        {
            offset.size_for(n, "trajectory.offset", c)?;
            amplitude.size_for(n, "trajectory.amplitude", c)?;
            omega.size_for(n, "trajectory.omega", c)?;
            phase.size_for(n, "trajectory.phase", c)?;
        }
        Ok(())
    }

    pub fn validate(&self, c: &Check) -> Checked {
        let f = |k: &str| format!("trajectory.{k}");
        match self {
            TrajectoryConfig::JointCosine {
                offset,
                amplitude,
                omega,
                phase,
            } => {
                c.all_finite(&f("offset"), offset.as_slice())?;
                c.all_finite(&f("amplitude"), amplitude.as_slice())?;
                c.all_finite(&f("omega"), omega.as_slice())?;
                c.all_finite(&f("phase"), phase.as_slice())
            }
            TrajectoryConfig::Hold => Ok(()),
            TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                approach_s,
            } => {
                c.all_finite(&f("offset"), offset.as_slice())?;
                for (k, v) in [("amplitude", amplitude), ("omega", omega), ("phase", phase)] {
                    if v.dim() != offset.dim() {
                        return Err(c.err(
                            &f(k),
                            format!(
                                "expected {} values (as `offset`), found {}",
                                offset.dim(),
                                v.dim()
                            ),
                        ));
                    }
                    c.all_finite(&f(k), v.as_slice())?;
                }
                c.non_negative(&f("approach_s"), *approach_s)
            }
            TrajectoryConfig::Point { x } => c.all_finite(&f("x"), x.as_slice()),
        }
    }

    /// A task-space trajectory's dimension and the field that sets it (`offset` or
    /// `x`); `None` for a joint-space one.
    pub fn task_dim(&self) -> Option<(usize, &'static str)> {
        match self {
            TrajectoryConfig::TaskCosine { offset, .. } => {
                Some((offset.dim(), "trajectory.offset"))
            }
            TrajectoryConfig::Point { x } => Some((x.dim(), "trajectory.x")),
            TrajectoryConfig::JointCosine { .. } | TrajectoryConfig::Hold => None,
        }
    }
}
