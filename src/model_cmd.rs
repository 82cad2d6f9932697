//! `hilo model urdf`: write a seed robot's URDF from a parameter preset or file, so the
//! generic URDF path (plant, viewers, Pinocchio) can run the same robot as the closed
//! forms.

use hilo_model::urdf::seed::{planar4_urdf, quanser4_urdf, Planar4Urdf, Quanser4Urdf};
use shared::error::{HiloError, Result};
use shared::params::{RobotKind, RobotParams};

#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    #[command(subcommand)]
    pub command: ModelCommand,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum ModelCommand {
    /// Write the URDF of a seed robot (planar4's plane is turned upright so gravity is −z).
    Urdf(UrdfArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct UrdfArgs {
    /// Robot: planar4 or quanser4.
    #[arg(long)]
    pub robot: String,
    /// Parameter preset (planar4: table-2.1 … table-2.4; quanser4: qarm) or a TOML file.
    /// Default: table-2.1 for planar4, qarm for quanser4.
    #[arg(long)]
    pub params: Option<String>,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<String>,
}

/// The URDF text of a seed robot's parameter set.
pub fn seed_urdf(params: &RobotParams, name: &str) -> String {
    match params {
        RobotParams::Planar4(p) => planar4_urdf(
            &Planar4Urdf {
                l: p.l,
                lc: p.lc,
                m: p.m,
                inertia: p.inertia,
            },
            name,
        ),
        RobotParams::Quanser4(p) => quanser4_urdf(
            &Quanser4Urdf {
                lambda1: p.lambda1,
                lambda_c1: p.lambda_c1,
                lambda2: p.lambda2,
                lambda_c2: p.lambda_c2,
                lambda3: p.lambda3,
                lambda_c3: p.lambda_c3,
                lambda_c4: p.lambda_c4,
                m1: p.m1,
                m2: p.m2,
                m3: p.m3,
                m4: p.m4,
                m_l: p.m_l,
                i1a: p.i1a,
                i2a: p.i2a,
                i2l: p.i2l,
                i3a: p.i3a,
                i3l: p.i3l,
                i4a: p.i4a,
                i4l: p.i4l,
            },
            name,
        ),
    }
}

fn urdf(args: &UrdfArgs) -> Result<()> {
    let kind: RobotKind = args.robot.parse()?;
    let spec = args.params.as_deref().unwrap_or(kind.default_preset());
    let params = RobotParams::load(kind, spec)?;
    // A preset name is the robot's name; of a parameter file keep only the stem.
    let name = match spec.strip_suffix(".toml") {
        Some(path) => std::path::Path::new(path)
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| spec.to_string()),
        None => spec.to_string(),
    };
    let text = seed_urdf(&params, &name);
    match &args.out {
        Some(path) => std::fs::write(path, text).map_err(|source| HiloError::File {
            path: path.into(),
            action: "cannot write",
            source,
        }),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

pub fn run(args: &ModelArgs) -> i32 {
    let result = match &args.command {
        ModelCommand::Urdf(a) => urdf(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("hilo: error: {e}");
            e.exit_code()
        }
    }
}
