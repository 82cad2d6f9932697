//! URDF → [`crate::rbd::Model`]: a serial chain from the root link to a tip link.
//!
//! Supported: revolute, continuous (q is the angle, no position limit), prismatic and
//! fixed joints, axes in any direction, joint and inertial origins with rpy, mass and
//! the full inertia tensor. Off-chain joints are locked at 0 and merged (see
//! [`build`]'s locking rule). Meshes and collision geometry are ignored; box, cylinder
//! and sphere visuals are kept for drawing. Gravity is 9.81 m/s² along −z of the root.

mod build;
pub mod error;
mod parse;
pub mod seed;

use std::path::Path;

pub use error::UrdfError;

use crate::rbd::Model;

/// Loads the chain from the URDF file at `path` to `tip` (default: the only leaf).
pub fn load_file(path: impl AsRef<Path>, tip: Option<&str>) -> Result<Model, UrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Io {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    from_str(&text, &file, tip)
}

/// Loads the chain from URDF text; `file` names the source in errors.
pub fn from_str(text: &str, file: &str, tip: Option<&str>) -> Result<Model, UrdfError> {
    let raw = parse::parse(file, text)?;
    build::build(file, raw, tip)
}
