//! `plant simulate --urdf FILE [--tip LINK]`: offline RK4 on ABA for a chain of n
//! joints, CSV `t,q1..qn,qd1..qdn,energy`. The step itself ([`rk4_step`]) works on
//! fixed-capacity arrays, so a live plant can call it per cycle without allocating.

use std::io::Write;

use hilo_model::rbd::{self, Data, Model, MAX_DOF};
use shared::error::{HiloError, Result};

use crate::offline::simulate::{SimulateArgs, TorqueMode};
use crate::offline::urdf_dynamics::load_urdf;

/// Joint-space state of up to [`MAX_DOF`] joints (only the first n entries are used).
pub type State = [f64; MAX_DOF];

/// One classical RK4 step of `q̈ = ABA(q, q̇, τ)` with τ held over the step. `None` if
/// the accelerations are not finite (then the caller keeps its state).
pub fn rk4_step(
    model: &Model,
    data: &mut Data,
    q: &State,
    qd: &State,
    tau: &State,
    dt: f64,
) -> Option<(State, State)> {
    let n = model.nv();
    let acc = |data: &mut Data, q: &State, qd: &State| -> Option<State> {
        let a = rbd::aba(model, data, &q[..n], &qd[..n], &tau[..n]);
        let mut out = [0.0; MAX_DOF];
        out[..n].copy_from_slice(a);
        out[..n].iter().all(|x| x.is_finite()).then_some(out)
    };
    let step = |x: &State, s: f64, d: &State| {
        let mut out = *x;
        for i in 0..n {
            out[i] += s * d[i];
        }
        out
    };
    let k1v = acc(data, q, qd)?;
    let (q2, qd2) = (step(q, dt / 2.0, qd), step(qd, dt / 2.0, &k1v));
    let k2v = acc(data, &q2, &qd2)?;
    let (q3, qd3) = (step(q, dt / 2.0, &qd2), step(qd, dt / 2.0, &k2v));
    let k3v = acc(data, &q3, &qd3)?;
    let (q4, qd4) = (step(q, dt, &qd3), step(qd, dt, &k3v));
    let k4v = acc(data, &q4, &qd4)?;
    let (mut qn, mut qdn) = (*q, *qd);
    for i in 0..n {
        qn[i] += dt / 6.0 * (qd[i] + 2.0 * qd2[i] + 2.0 * qd3[i] + qd4[i]);
        qdn[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
    Some((qn, qdn))
}

fn parse_state(flag: &str, s: &str, n: usize) -> Result<State> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(HiloError::Usage(format!(
            "{flag} expects {n} comma-separated numbers (one per joint), got {} in `{s}`",
            parts.len()
        )));
    }
    let mut v = [0.0; MAX_DOF];
    for (i, p) in parts.iter().enumerate() {
        let x: f64 = p.parse().map_err(|_| {
            HiloError::Usage(format!("{flag}: element {} `{p}` is not a number", i + 1))
        })?;
        if !x.is_finite() {
            return Err(HiloError::Usage(format!(
                "{flag}: element {} `{p}` is not finite",
                i + 1
            )));
        }
        v[i] = x;
    }
    Ok(v)
}

/// Runs the simulation described by `args` (already checked for duration, dt, every,
/// substeps) on the URDF chain.
pub fn run(args: &SimulateArgs, file: &str, steps: u64) -> Result<()> {
    let model = load_urdf(file, args.tip.as_deref())?;
    let n = model.nv();
    let zeros = vec!["0"; n].join(",");
    let mut q = parse_state("--q0", args.q0.as_deref().unwrap_or(&zeros), n)?;
    let mut qd = parse_state("--qd0", args.qd0.as_deref().unwrap_or(&zeros), n)?;
    let mut data = Data::new(&model);
    let f = std::fs::File::create(&args.out).map_err(|source| HiloError::File {
        path: args.out.clone().into(),
        action: "cannot create",
        source,
    })?;
    let mut out = std::io::BufWriter::new(f);
    let io = |e: std::io::Error| HiloError::file(&args.out, "cannot write", e);
    let header: Vec<String> = std::iter::once("t".to_string())
        .chain((1..=n).map(|i| format!("q{i}")))
        .chain((1..=n).map(|i| format!("qd{i}")))
        .chain(std::iter::once("energy".to_string()))
        .collect();
    writeln!(out, "{}", header.join(",")).map_err(io)?;
    let h = args.dt / args.substeps as f64;
    for k in 0..=steps {
        if k % args.every == 0 {
            let e = rbd::kinetic_energy(&model, &mut data, &q[..n], &qd[..n])
                + rbd::potential_energy(&model, &mut data, &q[..n]);
            let mut row = format!("{}", k as f64 * args.dt);
            for x in q[..n].iter().chain(&qd[..n]) {
                row += &format!(",{x}");
            }
            writeln!(out, "{row},{e}").map_err(io)?;
        }
        if k == steps {
            break;
        }
        let mut tau = [0.0; MAX_DOF];
        if args.torque == TorqueMode::Gravity {
            tau[..n].copy_from_slice(rbd::generalized_gravity(&model, &mut data, &q[..n]));
        }
        for _ in 0..args.substeps {
            match rk4_step(&model, &mut data, &q, &qd, &tau, h) {
                Some((a, b)) => (q, qd) = (a, b),
                None => break,
            }
        }
    }
    out.flush().map_err(io)
}
