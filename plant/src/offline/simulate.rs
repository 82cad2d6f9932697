//! `plant simulate`: offline RK4 integration of the robot to a CSV trajectory, no IPC.

use std::io::Write;

use hilo_model::model::{AnyRobot, RobotModel, Vec4};
use shared::error::{HiloError, Result};

use crate::integrator::rk4_substeps;
use crate::offline::dynamics::load_robot;

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueMode {
    /// τ = 0: free motion (total energy is conserved).
    Zero,
    /// τ = G(q) at the start of each step: gravity compensation (q̇0 = 0 stays put).
    Gravity,
}

#[derive(clap::Args, Debug, Clone)]
#[command(
    about = "Integrate the robot offline (RK4, no IPC) and write a CSV trajectory",
    after_help = "Integrates M(q) qdd + C(q,qd) qd + G(q) = tau with fixed-step RK4 (tau held \
        constant over each step, optionally split into --substeps equal sub-steps) and writes \
        a CSV with header t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,energy: one row every --every steps, \
        t = 0 included. The number of steps is round(duration / dt).\n\n\
        Example: plant simulate --robot planar4 --q0=0.4,0.3,0.3,0.4 --qd0=0,0,0,0 \
        --duration 5 --dt 1e-3 --torque zero --every 10 --out free.csv"
)]
pub struct SimulateArgs {
    /// Robot model: planar4 or quanser4.
    #[arg(long, default_value = "planar4")]
    pub robot: String,
    /// Parameter preset (planar4: table-2.1 … table-2.4; quanser4: qarm) or a TOML file.
    /// Default: table-2.1 for planar4, qarm for quanser4.
    #[arg(long)]
    pub params: Option<String>,
    /// Initial joint angles (rad), four comma-separated numbers (write --q0=-0.1,… for
    /// negative values).
    /// Default: all zero. With --urdf: one number per joint of the chain.
    #[arg(long, allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Initial joint velocities (rad/s), four comma-separated numbers (with --urdf: one
    /// per joint). Default: all zero.
    #[arg(long, allow_hyphen_values = true)]
    pub qd0: Option<String>,
    /// Simulated time (s), > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub duration: f64,
    /// Integration step (s), > 0.
    #[arg(long, allow_hyphen_values = true)]
    pub dt: f64,
    /// Applied torque.
    #[arg(long, value_enum, default_value = "zero")]
    pub torque: TorqueMode,
    /// Write one CSV row every N steps (N ≥ 1).
    #[arg(long, default_value_t = 1)]
    pub every: u64,
    /// RK4 sub-steps per step (K ≥ 1).
    #[arg(long, default_value_t = 1)]
    pub substeps: usize,
    /// Output CSV file.
    #[arg(long)]
    pub out: String,
    /// A URDF file instead of --robot (RK4 on the articulated-body algorithm; CSV header
    /// t,q1..qn,qd1..qdn,energy).
    #[arg(long, conflicts_with = "params")]
    pub urdf: Option<String>,
    /// Tip link of the URDF chain (default: the only leaf).
    #[arg(long, requires = "urdf")]
    pub tip: Option<String>,
}

/// CSV header, exactly.
pub const CSV_HEADER: &str = "t,q1,q2,q3,q4,qd1,qd2,qd3,qd4,energy";

pub fn run(args: &SimulateArgs) -> Result<()> {
    // With --urdf the number of joints is known only once the file is loaded.
    let initial = match args.urdf {
        None => Some((
            parse_vec4("--q0", args.q0.as_deref().unwrap_or("0,0,0,0"))?,
            parse_vec4("--qd0", args.qd0.as_deref().unwrap_or("0,0,0,0"))?,
        )),
        Some(_) => None,
    };
    positive_finite("--duration", args.duration)?;
    positive_finite("--dt", args.dt)?;
    if args.every == 0 {
        return Err(HiloError::Usage("--every must be >= 1, got 0".into()));
    }
    if args.substeps == 0 {
        return Err(HiloError::Usage("--substeps must be >= 1, got 0".into()));
    }
    let steps = (args.duration / args.dt).round();
    if !(1.0..=1e10).contains(&steps) {
        return Err(HiloError::Usage(format!(
            "--duration / --dt gives {steps} steps (expected 1 … 1e10)"
        )));
    }
    let (Some((q0, qd0)), None) = (initial, &args.urdf) else {
        let file = args.urdf.as_deref().unwrap_or_default();
        return crate::offline::urdf_simulate::run(args, file, steps as u64);
    };
    let robot = load_robot(&args.robot, args.params.as_deref())?;
    let file = std::fs::File::create(&args.out).map_err(|source| HiloError::File {
        path: args.out.clone().into(),
        action: "cannot create",
        source,
    })?;
    let mut out = std::io::BufWriter::new(file);
    let plan = Plan {
        q0,
        qd0,
        dt: args.dt,
        steps: steps as u64,
        every: args.every,
        substeps: args.substeps,
        torque: args.torque,
    };
    let result = match &robot {
        AnyRobot::Planar4(r) => simulate(r, &plan, &mut out),
        AnyRobot::Quanser4(r) => simulate(r, &plan, &mut out),
    };
    result
        .and_then(|()| out.flush())
        .map_err(|e| HiloError::file(&args.out, "cannot write", e))
}

struct Plan {
    q0: Vec4,
    qd0: Vec4,
    dt: f64,
    steps: u64,
    every: u64,
    substeps: usize,
    torque: TorqueMode,
}

fn simulate<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    plan: &Plan,
    out: &mut impl Write,
) -> std::io::Result<()> {
    writeln!(out, "{CSV_HEADER}")?;
    let (mut q, mut qd) = (plan.q0, plan.qd0);
    for k in 0..=plan.steps {
        if k % plan.every == 0 {
            let t = k as f64 * plan.dt;
            let e = r.total_energy(&q, &qd);
            writeln!(
                out,
                "{t},{},{},{},{},{},{},{},{},{e}",
                q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3]
            )?;
        }
        if k == plan.steps {
            break;
        }
        let tau = match plan.torque {
            TorqueMode::Zero => Vec4::zeros(),
            TorqueMode::Gravity => r.gravity(&q),
        };
        (q, qd) = rk4_substeps(r, &q, &qd, &tau, plan.dt, plan.substeps);
    }
    Ok(())
}

fn parse_vec4(flag: &str, s: &str) -> Result<Vec4> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        return Err(HiloError::Usage(format!(
            "{flag} expects 4 comma-separated numbers, got {} in `{s}`",
            parts.len()
        )));
    }
    let mut v = Vec4::zeros();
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

fn positive_finite(flag: &str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(HiloError::Usage(format!(
            "{flag} must be a finite number > 0, got {x}"
        )))
    }
}
