//! `plant dynamics`: evaluate the robot model on JSON lines from stdin.
//!
//! One output line per input line, flushed immediately, so the tool works as a pipe
//! coprocess (e.g. from a Python reference generator or a notebook).

use std::io::{BufRead, Write};

use hilo_model::model::{AnyRobot, RobotModel, Vec4};
use hilo_model::params::{RobotKind, RobotParams};
use serde::{Deserialize, Serialize};
use shared::error::{HiloError, Result};

#[derive(clap::Args, Debug, Clone)]
#[command(
    about = "Evaluate the robot model on JSON lines from stdin",
    after_help = "Reads one JSON object per line on stdin, {\"q\":[4],\"qd\":[4],\"qdd\":[4]}, and \
        writes one JSON object per line on stdout with:\n  \
        tau   inverse dynamics M qdd + C(q,qd) qd + G\n  \
        M     mass matrix, row-major (16)\n  \
        cqd   C(q,qd) qd\n  \
        g     gravity torque G(q)\n  \
        x_ee  end-effector position (planar4: x, y; quanser4: x, y, z)\n  \
        J     Jacobian, row-major (2x4 or 3x4)\n  \
        Y     regressor Y(q,qd,qd,qdd), row-major (4xP), with Y theta = tau\n  \
        theta the true parameter vector (P = 14 planar4, 9 quanser4)\n\
        Blank lines are skipped. A malformed line stops the tool with an error naming its \
        line number (exit code 2)."
)]
pub struct DynamicsArgs {
    /// Robot model: planar4 or quanser4.
    #[arg(long, default_value = "planar4")]
    pub robot: String,
    /// Parameter preset (planar4: table-2.1 … table-2.4; quanser4: qarm) or a TOML file.
    /// Default: table-2.1 for planar4, qarm for quanser4.
    #[arg(long)]
    pub params: Option<String>,
    /// A URDF file instead of --robot: the chain from its root link to --tip, n joints
    /// (then q, qd, qdd have n entries, M is n×n, J 6×n, Y n×10n).
    #[arg(long, conflicts_with = "params")]
    pub urdf: Option<String>,
    /// Tip link of the URDF chain (default: the only leaf).
    #[arg(long, requires = "urdf")]
    pub tip: Option<String>,
}

/// One input line.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct InputLine {
    q: [f64; 4],
    qd: [f64; 4],
    qdd: [f64; 4],
}

/// One output line (the same contract for `--robot` and `--urdf`: matrices row-major).
#[derive(Serialize, Debug)]
#[serde(rename_all = "snake_case")]
pub(crate) struct OutputLine {
    pub(crate) tau: Vec<f64>,
    #[serde(rename = "M")]
    pub(crate) m: Vec<f64>,
    pub(crate) cqd: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) x_ee: Vec<f64>,
    #[serde(rename = "J")]
    pub(crate) j: Vec<f64>,
    #[serde(rename = "Y")]
    pub(crate) y: Vec<f64>,
    pub(crate) theta: Vec<f64>,
}

pub fn run(args: &DynamicsArgs) -> Result<()> {
    if let Some(file) = &args.urdf {
        return crate::offline::urdf_dynamics::run(file, args.tip.as_deref());
    }
    let robot = load_robot(&args.robot, args.params.as_deref())?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let input = parse_line(&line, i + 1)?;
        let result = match &robot {
            AnyRobot::Planar4(r) => evaluate(r, &input),
            AnyRobot::Quanser4(r) => evaluate(r, &input),
        };
        let text = serde_json::to_string(&result).map_err(|source| HiloError::Encode {
            what: "the result",
            source,
        })?;
        writeln!(out, "{text}")?;
        out.flush()?;
    }
    Ok(())
}

/// `--robot` and `--params` to a model (shared with `plant simulate`).
pub fn load_robot(robot: &str, params: Option<&str>) -> Result<AnyRobot> {
    let kind: RobotKind = robot.parse()?;
    let params = RobotParams::load(kind, params.unwrap_or(kind.default_preset()))?;
    Ok(AnyRobot::from_params(&params))
}

fn parse_line(line: &str, number: usize) -> Result<InputLine> {
    let input: InputLine = serde_json::from_str(line).map_err(|e| HiloError::Input {
        line: number,
        reason: format!(
            "expected {{\"q\":[4 numbers],\"qd\":[4 numbers],\"qdd\":[4 numbers]}}: {e}"
        ),
    })?;
    for (name, v) in [("q", &input.q), ("qd", &input.qd), ("qdd", &input.qdd)] {
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(HiloError::Input {
                line: number,
                reason: format!("`{name}[{k}]` is not a finite number"),
            });
        }
    }
    Ok(input)
}

fn evaluate<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    input: &InputLine,
) -> OutputLine {
    let q = Vec4::from(input.q);
    let qd = Vec4::from(input.qd);
    let qdd = Vec4::from(input.qdd);
    let m = r.mass_matrix(&q);
    let cqd = r.coriolis(&q, &qd) * qd;
    let row_major = |rows: usize, cols: usize, at: &dyn Fn(usize, usize) -> f64| {
        (0..rows)
            .flat_map(|i| (0..cols).map(move |j| (i, j)))
            .map(|(i, j)| at(i, j))
            .collect::<Vec<f64>>()
    };
    let j = r.jacobian(&q);
    let y = r.regressor(&q, &qd, &qd, &qdd);
    OutputLine {
        tau: r.inverse_dynamics(&q, &qd, &qdd).iter().copied().collect(),
        m: row_major(4, 4, &|i, k| m[(i, k)]),
        cqd: cqd.iter().copied().collect(),
        g: r.gravity(&q).iter().copied().collect(),
        x_ee: r.forward_kinematics(&q).iter().copied().collect(),
        j: row_major(TD, 4, &|i, k| j[(i, k)]),
        y: row_major(4, NP, &|i, k| y[(i, k)]),
        theta: r.theta().iter().copied().collect(),
    }
}
