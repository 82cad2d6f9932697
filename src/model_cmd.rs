//! `hilo model urdf`: write a seed robot's URDF from a parameter preset or file, so the
//! generic URDF path (plant, viewers, Pinocchio) can run the same robot as the closed
//! forms.

use hilo_model::params::{RobotKind, RobotParams};
use hilo_model::urdf::seed::seed_urdf;
use shared::error::{HiloError, Result};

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
            shared::say!("hilo: error: {e}");
            e.exit_code()
        }
    }
}
