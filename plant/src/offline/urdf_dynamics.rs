//! `plant dynamics --urdf FILE [--tip LINK]`: the JSON-lines contract of
//! `plant dynamics --robot`, for any chain of n joints: input `{"q","qd","qdd"}` with n
//! entries each; output `tau`, `M` (n×n), `cqd`, `g`, `x_ee` (tip origin, root frame),
//! `J` (6×n: vx vy vz ωx ωy ωz), `Y` (n×10n, `Y(q,q̇,q̇,q̈)`), `theta` (10n), all
//! row-major.

use std::io::{BufRead, Write};

use hilo_model::rbd::{self, Data, Model};
use serde::Deserialize;

use crate::offline::dynamics::OutputLine;
use shared::error::{HiloError, Result};

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct InputLine {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// Loads a URDF chain, as a one-line configuration error naming file, element, reason.
pub fn load_urdf(file: &str, tip: Option<&str>) -> Result<Model> {
    hilo_model::urdf::load_file(file, tip).map_err(|e| HiloError::Usage(e.to_string()))
}

pub fn run(file: &str, tip: Option<&str>) -> Result<()> {
    let model = load_urdf(file, tip)?;
    let mut data = Data::new(&model);
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let input = parse_line(&line, i + 1, model.nv())?;
        let result = evaluate(&model, &mut data, &input);
        let text = serde_json::to_string(&result).map_err(|source| HiloError::Encode {
            what: "the result",
            source,
        })?;
        writeln!(out, "{text}")?;
        out.flush()?;
    }
    Ok(())
}

fn parse_line(line: &str, number: usize, n: usize) -> Result<InputLine> {
    let input: InputLine = serde_json::from_str(line).map_err(|e| HiloError::Input {
        line: number,
        reason: format!(
            "expected {{\"q\":[{n} numbers],\"qd\":[{n} numbers],\"qdd\":[{n} numbers]}}: {e}"
        ),
    })?;
    for (name, v) in [("q", &input.q), ("qd", &input.qd), ("qdd", &input.qdd)] {
        if v.len() != n {
            return Err(HiloError::Input {
                line: number,
                reason: format!("`{name}` has {} entries, the chain has {n} joints", v.len()),
            });
        }
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(HiloError::Input {
                line: number,
                reason: format!("`{name}[{k}]` is not a finite number"),
            });
        }
    }
    Ok(input)
}

fn evaluate(model: &Model, data: &mut Data, input: &InputLine) -> OutputLine {
    let n = model.nv();
    let (q, qd, qdd) = (&input.q[..], &input.qd[..], &input.qdd[..]);
    let tau = rbd::rnea(model, data, q, qd, qdd).to_vec();
    let g = rbd::generalized_gravity(model, data, q).to_vec();
    let cqd = rbd::coriolis_times(model, data, q, qd, qd).to_vec();
    rbd::crba(model, data, q);
    let m = (0..n * n).map(|k| data.m[(k / n, k % n)]).collect();
    rbd::tip_jacobian(model, data, q);
    let j = (0..6 * n).map(|k| data.j[(k / n, k % n)]).collect();
    let x_ee = data.o_m_tip.p.iter().copied().collect();
    rbd::regressor(model, data, q, qd, qd, qdd);
    let np = 10 * n;
    let y = (0..n * np).map(|k| data.y[(k / np, k % np)]).collect();
    OutputLine {
        tau,
        m,
        cqd,
        g,
        x_ee,
        j,
        y,
        theta: model.parameters(),
    }
}
