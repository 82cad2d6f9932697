//! Physical parameter sets of the two robots: presets, TOML overrides, validation.
//!
//! A parameter set is either a preset name (`table-2.1` … `table-2.4` for planar4, from
//! the seed 001 Tables 2.1–2.4; `qarm` / `default` for quanser4) or a TOML table that may
//! start from a preset (`preset = "table-2.3"`) and override any subset of fields, or
//! name no preset and give every field (a forgotten field is an error, never a silent
//! preset value). Every error is one line naming the file, the field (with index for
//! arrays) and the reason.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, ParamsError};

/// Which robot model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotKind {
    Planar4,
    Quanser4,
}

impl RobotKind {
    pub fn as_str(self) -> &'static str {
        match self {
            RobotKind::Planar4 => "planar4",
            RobotKind::Quanser4 => "quanser4",
        }
    }
    /// Names accepted by [`RobotParams::preset`] for this robot.
    pub fn presets(self) -> &'static [&'static str] {
        match self {
            RobotKind::Planar4 => PLANAR4_PRESETS,
            RobotKind::Quanser4 => QUANSER4_PRESETS,
        }
    }
    /// The preset used when no `--params` is given.
    pub fn default_preset(self) -> &'static str {
        self.presets()[0]
    }
}

impl FromStr for RobotKind {
    type Err = ParamsError;
    fn from_str(s: &str) -> Result<Self, ParamsError> {
        match s {
            "planar4" => Ok(RobotKind::Planar4),
            "quanser4" => Ok(RobotKind::Quanser4),
            _ => Err(ParamsError::UnknownRobot(s.to_string())),
        }
    }
}

impl fmt::Display for RobotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Planar 4-link arm (seed 001): link lengths `l`, centre-of-mass distances `lc` (from
/// the link's proximal joint), masses `m`, and moments of inertia `I` about the CoM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planar4Params {
    pub l: [f64; 4],
    pub lc: [f64; 4],
    pub m: [f64; 4],
    #[serde(rename = "I")]
    pub inertia: [f64; 4],
}

/// Quanser 4-DOF arm (seed 000), symbols as in the seed and the physical chain of
/// docs/models.md "Errata": `λ1` base height, `λ2` upper arm, `λ3` forearm; `λc1` from the
/// top of link 1, `λc2` from the elbow end of link 2, `λc3` from the elbow, `λc4` from the
/// tip; `*A` axial and `*L` lateral moments of inertia about the CoM; `m_L` payload.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quanser4Params {
    pub lambda1: f64,
    pub lambda_c1: f64,
    pub lambda2: f64,
    pub lambda_c2: f64,
    pub lambda3: f64,
    pub lambda_c3: f64,
    pub lambda_c4: f64,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    pub m4: f64,
    #[serde(rename = "m_L")]
    pub m_l: f64,
    #[serde(rename = "I1A")]
    pub i1a: f64,
    #[serde(rename = "I2A")]
    pub i2a: f64,
    #[serde(rename = "I2L")]
    pub i2l: f64,
    #[serde(rename = "I3A")]
    pub i3a: f64,
    #[serde(rename = "I3L")]
    pub i3l: f64,
    #[serde(rename = "I4A")]
    pub i4a: f64,
    #[serde(rename = "I4L")]
    pub i4l: f64,
}

/// A parameter set of either robot.
#[derive(Clone, Debug, PartialEq)]
pub enum RobotParams {
    Planar4(Planar4Params),
    Quanser4(Quanser4Params),
}

pub const PLANAR4_PRESETS: &[&str] = &["table-2.1", "table-2.2", "table-2.3", "table-2.4"];
pub const QUANSER4_PRESETS: &[&str] = &["qarm", "default"];

/// QArm joint limits (rad), `[min, max]` per joint: base ±170°, shoulder ±85°,
/// elbow −95…+75°, wrist ±160° (published QArm kinematics, see docs/models.md).
pub const QARM_JOINT_LIMITS: [[f64; 2]; 4] = {
    const D: f64 = std::f64::consts::PI / 180.0;
    [
        [-170.0 * D, 170.0 * D],
        [-85.0 * D, 85.0 * D],
        [-95.0 * D, 75.0 * D],
        [-160.0 * D, 160.0 * D],
    ]
};

impl Planar4Params {
    /// Seed 001 Tables 2.1–2.4 with the default `lc = l/2` (the tables give no CoM).
    pub fn preset(name: &str) -> Option<Self> {
        let (l, m, inertia) = match name {
            "table-2.1" => (
                [1.05, 0.96, 0.94, 0.92],
                [3.0, 1.75, 1.02, 0.98],
                [0.12, 0.07, 0.04, 0.03],
            ),
            "table-2.2" => (
                [0.95, 1.1, 0.49, 0.88],
                [1.1, 0.87, 0.56, 0.77],
                [0.12, 0.17, 0.15, 0.19],
            ),
            "table-2.3" => (
                [1.08, 0.98, 0.94, 0.92],
                [3.12, 1.85, 1.02, 0.98],
                [0.12, 0.07, 0.04, 0.03],
            ),
            "table-2.4" => (
                [0.95, 1.1, 0.49, 0.88],
                [1.1, 0.87, 0.56, 0.77],
                [0.12, 0.17, 0.14, 0.19],
            ),
            _ => return None,
        };
        Some(Planar4Params {
            l,
            lc: l.map(|x| x / 2.0),
            m,
            inertia,
        })
    }
}

impl Default for Planar4Params {
    fn default() -> Self {
        Self::preset("table-2.1").expect("built-in preset")
    }
}

impl Quanser4Params {
    /// `qarm` (alias `default`): the published QArm kinematics (base height 0.14 m, upper
    /// arm 0.35 m, forearm 0.25 m; the 0.05 m elbow offset is not modelled) with masses and
    /// inertias of our choice (uniform rods/cylinders), documented in docs/models.md.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "qarm" | "default" => Some(Quanser4Params {
                lambda1: 0.14,
                lambda_c1: 0.07,
                lambda2: 0.35,
                lambda_c2: 0.175,
                lambda3: 0.25,
                lambda_c3: 0.125,
                lambda_c4: 0.05,
                m1: 1.0,
                m2: 0.6,
                m3: 0.4,
                m4: 0.15,
                m_l: 0.1,
                i1a: 1.8e-3,
                i2a: 2.7e-4,
                i2l: 6.26e-3,
                i3a: 1.25e-4,
                i3l: 2.15e-3,
                i4a: 6.75e-5,
                i4l: 1.6e-4,
            }),
            _ => None,
        }
    }
}

impl Default for Quanser4Params {
    fn default() -> Self {
        Self::preset("qarm").expect("built-in preset")
    }
}

impl RobotParams {
    pub fn kind(&self) -> RobotKind {
        match self {
            RobotParams::Planar4(_) => RobotKind::Planar4,
            RobotParams::Quanser4(_) => RobotKind::Quanser4,
        }
    }

    /// A built-in preset, or `None` if `name` is not one of `kind.presets()`.
    pub fn preset(kind: RobotKind, name: &str) -> Option<RobotParams> {
        match kind {
            RobotKind::Planar4 => Planar4Params::preset(name).map(RobotParams::Planar4),
            RobotKind::Quanser4 => Quanser4Params::preset(name).map(RobotParams::Quanser4),
        }
    }

    /// The default preset of `kind` (`table-2.1` / `qarm`).
    pub fn default_for(kind: RobotKind) -> RobotParams {
        Self::preset(kind, kind.default_preset()).expect("built-in preset")
    }

    /// `spec` is a preset name or a path to a TOML parameter file. It is a file if its
    /// name ends in `.toml` or a file of that name exists; otherwise it must be a preset.
    pub fn load(kind: RobotKind, spec: &str) -> Result<RobotParams, ParamsError> {
        if spec.ends_with(".toml") || Path::new(spec).is_file() {
            let text = std::fs::read_to_string(spec).map_err(|source| ParamsError::Read {
                file: spec.to_string(),
                source,
            })?;
            let table: toml::Table =
                toml::from_str(&text).map_err(|source| ParamsError::Syntax {
                    file: spec.to_string(),
                    source,
                })?;
            return Ok(Self::from_table(kind, &table, spec, "")?);
        }
        Self::preset(kind, spec).ok_or_else(|| ParamsError::UnknownPreset {
            robot: kind.as_str(),
            name: spec.to_string(),
            known: kind.presets().join(", "),
        })
    }

    /// Build from a TOML table (a whole parameter file, or a table embedded in a scenario
    /// file): `preset` then overrides of any subset, or no `preset` and every field;
    /// validated. Errors name `file` and the field as `field_prefix` + key (e.g. prefix
    /// `robot.params.`).
    pub fn from_table(
        kind: RobotKind,
        table: &toml::Table,
        file: &str,
        field_prefix: &str,
    ) -> Result<RobotParams, ConfigError> {
        let ctx = Ctx {
            file,
            prefix: field_prefix,
        };
        let preset = match table.get("preset") {
            // Without a preset the table is the whole model: a forgotten field must not
            // quietly take a seed table's value. Every field is then set from the table,
            // so which preset the overrides start from does not matter.
            None => {
                require_all(table, kind, &ctx)?;
                kind.default_preset().to_string()
            }
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => {
                return Err(ctx.err(
                    "preset",
                    format!("expected a preset name (string), found {}", v.type_str()),
                ))
            }
        };
        let base = Self::preset(kind, &preset).ok_or_else(|| {
            ctx.err(
                "preset",
                format!(
                    "unknown {kind} preset `{preset}` (known: {})",
                    kind.presets().join(", ")
                ),
            )
        })?;
        match base {
            RobotParams::Planar4(p) => planar4_from_table(p, table, &ctx).map(RobotParams::Planar4),
            RobotParams::Quanser4(p) => {
                quanser4_from_table(p, table, &ctx).map(RobotParams::Quanser4)
            }
        }
    }

    /// Check an already-built parameter set (e.g. one constructed in code). `file` names
    /// where it came from for the error message.
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        let ctx = Ctx { file, prefix: "" };
        match self {
            RobotParams::Planar4(p) => validate_planar4(p, &ctx),
            RobotParams::Quanser4(p) => validate_quanser4(p, &ctx),
        }
    }
}

/// Where a table came from, for error messages.
struct Ctx<'a> {
    file: &'a str,
    prefix: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: &str, reason: impl Into<String>) -> ConfigError {
        ConfigError::new(self.file, format!("{}{field}", self.prefix), reason)
    }
}

const PLANAR4_KEYS: &[&str] = &["preset", "l", "lc", "m", "I"];
const QUANSER4_KEYS: &[&str] = &[
    "preset",
    "lambda1",
    "lambda_c1",
    "lambda2",
    "lambda_c2",
    "lambda3",
    "lambda_c3",
    "lambda_c4",
    "m1",
    "m2",
    "m3",
    "m4",
    "m_L",
    "I1A",
    "I2A",
    "I2L",
    "I3A",
    "I3L",
    "I4A",
    "I4L",
];

fn keys_of(kind: RobotKind) -> &'static [&'static str] {
    match kind {
        RobotKind::Planar4 => PLANAR4_KEYS,
        RobotKind::Quanser4 => QUANSER4_KEYS,
    }
}

/// A table without `preset` must give every field (unknown keys are reported first,
/// so a misspelt field reads as misspelt rather than as missing).
fn require_all(table: &toml::Table, kind: RobotKind, ctx: &Ctx) -> Result<(), ConfigError> {
    let keys = keys_of(kind);
    check_keys(table, keys, ctx)?;
    match keys[1..].iter().find(|k| !table.contains_key(**k)) {
        Some(k) => Err(ctx.err(k, "missing (no preset given, so every field is required)")),
        None => Ok(()),
    }
}

fn check_keys(table: &toml::Table, known: &[&str], ctx: &Ctx) -> Result<(), ConfigError> {
    for key in table.keys() {
        if !known.contains(&key.as_str()) {
            return Err(ctx.err(
                key,
                format!("unknown key (expected one of: {})", known.join(", ")),
            ));
        }
    }
    Ok(())
}

/// A TOML number (integer or float) as f64; type errors name the field.
fn number(v: &toml::Value, field: &str, ctx: &Ctx) -> Result<f64, ConfigError> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => Err(ctx.err(
            field,
            format!("expected a number, found {}", other.type_str()),
        )),
    }
}

fn array4(v: &toml::Value, key: &str, ctx: &Ctx) -> Result<[f64; 4], ConfigError> {
    let arr = match v {
        toml::Value::Array(a) => a,
        other => {
            return Err(ctx.err(
                key,
                format!("expected an array of 4 numbers, found {}", other.type_str()),
            ))
        }
    };
    if arr.len() != 4 {
        return Err(ctx.err(
            key,
            format!(
                "expected an array of 4 numbers, found {} elements",
                arr.len()
            ),
        ));
    }
    let mut out = [0.0; 4];
    for (i, x) in arr.iter().enumerate() {
        out[i] = number(x, &format!("{key}[{i}]"), ctx)?;
    }
    Ok(out)
}

fn planar4_from_table(
    mut p: Planar4Params,
    table: &toml::Table,
    ctx: &Ctx,
) -> Result<Planar4Params, ConfigError> {
    check_keys(table, keys_of(RobotKind::Planar4), ctx)?;
    if let Some(v) = table.get("l") {
        p.l = array4(v, "l", ctx)?;
        // The tables give no CoM distance: a new `l` without `lc` keeps lc = l/2.
        p.lc = p.l.map(|x| x / 2.0);
    }
    if let Some(v) = table.get("lc") {
        p.lc = array4(v, "lc", ctx)?;
    }
    if let Some(v) = table.get("m") {
        p.m = array4(v, "m", ctx)?;
    }
    if let Some(v) = table.get("I") {
        p.inertia = array4(v, "I", ctx)?;
    }
    validate_planar4(&p, ctx)?;
    Ok(p)
}

fn finite(x: f64, field: &str, ctx: &Ctx) -> Result<(), ConfigError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ctx.err(field, format!("must be a finite number, got {x}")))
    }
}

fn positive(x: f64, field: &str, what: &str, ctx: &Ctx) -> Result<(), ConfigError> {
    finite(x, field, ctx)?;
    if x > 0.0 {
        Ok(())
    } else {
        Err(ctx.err(field, format!("{what} must be > 0, got {x}")))
    }
}

fn validate_planar4(p: &Planar4Params, ctx: &Ctx) -> Result<(), ConfigError> {
    for i in 0..4 {
        positive(
            p.l[i],
            &format!("l[{i}]"),
            &format!("length of link {}", i + 1),
            ctx,
        )?;
        positive(
            p.lc[i],
            &format!("lc[{i}]"),
            &format!("centre-of-mass distance of link {}", i + 1),
            ctx,
        )?;
        positive(
            p.m[i],
            &format!("m[{i}]"),
            &format!("mass of link {}", i + 1),
            ctx,
        )?;
        positive(
            p.inertia[i],
            &format!("I[{i}]"),
            &format!("moment of inertia of link {}", i + 1),
            ctx,
        )?;
    }
    for i in 0..4 {
        if p.lc[i] > p.l[i] {
            return Err(ctx.err(
                &format!("lc[{i}]"),
                format!(
                    "centre-of-mass distance of link {} must satisfy 0 < lc <= l = {}, got {}",
                    i + 1,
                    p.l[i],
                    p.lc[i]
                ),
            ));
        }
    }
    Ok(())
}

fn quanser4_fields(p: &mut Quanser4Params) -> [(&'static str, &'static str, &mut f64); 19] {
    [
        ("lambda1", "base height", &mut p.lambda1),
        ("lambda_c1", "centre-of-mass distance", &mut p.lambda_c1),
        ("lambda2", "upper-arm length", &mut p.lambda2),
        ("lambda_c2", "centre-of-mass distance", &mut p.lambda_c2),
        ("lambda3", "forearm length", &mut p.lambda3),
        ("lambda_c3", "centre-of-mass distance", &mut p.lambda_c3),
        ("lambda_c4", "centre-of-mass distance", &mut p.lambda_c4),
        ("m1", "mass", &mut p.m1),
        ("m2", "mass", &mut p.m2),
        ("m3", "mass", &mut p.m3),
        ("m4", "mass", &mut p.m4),
        ("m_L", "payload mass", &mut p.m_l),
        ("I1A", "moment of inertia", &mut p.i1a),
        ("I2A", "moment of inertia", &mut p.i2a),
        ("I2L", "moment of inertia", &mut p.i2l),
        ("I3A", "moment of inertia", &mut p.i3a),
        ("I3L", "moment of inertia", &mut p.i3l),
        ("I4A", "moment of inertia", &mut p.i4a),
        ("I4L", "moment of inertia", &mut p.i4l),
    ]
}

fn quanser4_from_table(
    mut p: Quanser4Params,
    table: &toml::Table,
    ctx: &Ctx,
) -> Result<Quanser4Params, ConfigError> {
    check_keys(table, keys_of(RobotKind::Quanser4), ctx)?;
    for (key, _, slot) in quanser4_fields(&mut p) {
        if let Some(v) = table.get(key) {
            *slot = number(v, key, ctx)?;
        }
    }
    validate_quanser4(&p, ctx)?;
    Ok(p)
}

fn validate_quanser4(p: &Quanser4Params, ctx: &Ctx) -> Result<(), ConfigError> {
    let mut copy = p.clone();
    for (key, what, slot) in quanser4_fields(&mut copy) {
        positive(*slot, key, what, ctx)?;
    }
    // CoM distances lie on their link (errata chain: λc1 on link 1, λc2 on the upper
    // arm, λc3 and λc4 on the forearm of length λ3).
    let checks = [
        ("lambda_c1", p.lambda_c1, "lambda1", p.lambda1),
        ("lambda_c2", p.lambda_c2, "lambda2", p.lambda2),
        ("lambda_c3", p.lambda_c3, "lambda3", p.lambda3),
        ("lambda_c4", p.lambda_c4, "lambda3", p.lambda3),
    ];
    for (key, lc, lkey, l) in checks {
        if lc > l {
            return Err(ctx.err(
                key,
                format!("centre-of-mass distance must satisfy 0 < {key} <= {lkey} = {l}, got {lc}"),
            ));
        }
    }
    Ok(())
}
