//! `[external_force]`: the end-effector force the plant applies (as `Jᵀ f`) and
//! reports: none, a step, a pulse train, or samples from a CSV file.

use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer};
use serde::Deserialize;

use crate::check::Check;
use hilo_model::error::ConfigError;

/// External end-effector force, N.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum ExternalForce {
    #[default]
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

/// The table as written (a CSV file is read when the scenario is resolved).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum ExternalForceFile {
    None {},
    Step {
        #[serde(default)]
        start_s: f64,
        #[serde(default)]
        end_s: Option<f64>,
        #[serde(deserialize_with = "force_vec")]
        force: [f64; 3],
    },
    PulseTrain {
        #[serde(default)]
        start_s: f64,
        #[serde(default = "one_second")]
        period_s: f64,
        /// Default: half the period.
        #[serde(default)]
        width_s: Option<f64>,
        #[serde(deserialize_with = "force_vec")]
        force: [f64; 3],
    },
    Csv {
        file: String,
    },
}

impl Default for ExternalForceFile {
    fn default() -> Self {
        ExternalForceFile::None {}
    }
}

fn one_second() -> f64 {
    1.0
}

/// A force of 2 (planar: fx, fy) or 3 components.
fn force_vec<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    if !(2..=3).contains(&v.len()) {
        return Err(de::Error::custom(format!(
            "expected 2 or 3 values, found {}",
            v.len()
        )));
    }
    Ok([v[0], v[1], v.get(2).copied().unwrap_or(0.0)])
}

impl ExternalForceFile {
    pub const KINDS: &'static str = "none, step, pulse-train, csv";

    /// Check the ranges and read a CSV file (relative to `base_dir`).
    pub fn resolve(
        &self,
        c: &Check,
        base_dir: Option<&Path>,
    ) -> Result<ExternalForce, ConfigError> {
        let f = |k: &str| format!("external_force.{k}");
        Ok(match self {
            ExternalForceFile::None {} => ExternalForce::None,
            ExternalForceFile::Step {
                start_s,
                end_s,
                force,
            } => {
                c.non_negative(&f("start_s"), *start_s)?;
                c.all_finite(&f("force"), force)?;
                if let Some(e) = end_s {
                    c.finite(&f("end_s"), *e)?;
                    if e <= start_s {
                        return Err(c.err(
                            &f("end_s"),
                            format!("must be > start_s ({start_s}), got {e}"),
                        ));
                    }
                }
                ExternalForce::Step {
                    start_s: *start_s,
                    end_s: *end_s,
                    force: *force,
                }
            }
            ExternalForceFile::PulseTrain {
                start_s,
                period_s,
                width_s,
                force,
            } => {
                c.non_negative(&f("start_s"), *start_s)?;
                c.positive(&f("period_s"), *period_s)?;
                let width_s = width_s.unwrap_or(0.5 * period_s);
                c.positive(&f("width_s"), width_s)?;
                if width_s > *period_s {
                    return Err(c.err(
                        &f("width_s"),
                        format!("must be ≤ period_s ({period_s}), got {width_s}"),
                    ));
                }
                c.all_finite(&f("force"), force)?;
                ExternalForce::PulseTrain {
                    start_s: *start_s,
                    period_s: *period_s,
                    width_s,
                    force: *force,
                }
            }
            ExternalForceFile::Csv { file } => {
                let path = match base_dir {
                    Some(d) if Path::new(file).is_relative() => d.join(file),
                    _ => PathBuf::from(file),
                };
                let label = path.display().to_string();
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| c.err(&f("file"), format!("{label}: cannot read: {e}")))?;
                let samples = parse_force_csv(&text, &label)?;
                ExternalForce::Samples {
                    file: label,
                    samples,
                }
            }
        })
    }
}

/// `t, fx, fy[, fz]` per line; `#` comments, blank lines and one header line allowed;
/// t strictly increasing. Errors name the CSV file and line.
pub fn parse_force_csv(text: &str, file: &str) -> Result<Vec<(f64, [f64; 3])>, ConfigError> {
    let mut out: Vec<(f64, [f64; 3])> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let where_ = format!("line {}", n + 1);
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let Ok(nums) = cells
            .iter()
            .map(|c| c.parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
        else {
            if n == 0 {
                continue; // header
            }
            return Err(ConfigError::new(
                file,
                where_,
                "expected numbers `t, fx, fy[, fz]`",
            ));
        };
        if !(3..=4).contains(&nums.len()) {
            return Err(ConfigError::new(
                file,
                where_,
                format!(
                    "expected 3 or 4 columns (t, fx, fy[, fz]), found {}",
                    nums.len()
                ),
            ));
        }
        if nums.iter().any(|x| !x.is_finite()) {
            return Err(ConfigError::new(file, where_, "values must be finite"));
        }
        if let Some((t_prev, _)) = out.last() {
            if nums[0] <= *t_prev {
                return Err(ConfigError::new(
                    file,
                    where_,
                    format!("time must increase ({} after {t_prev})", nums[0]),
                ));
            }
        }
        out.push((nums[0], [nums[1], nums[2], *nums.get(3).unwrap_or(&0.0)]));
    }
    if out.is_empty() {
        return Err(ConfigError::new(file, "(file)", "no samples"));
    }
    Ok(out)
}
