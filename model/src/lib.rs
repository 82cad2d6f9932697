//! Robot models (constant, Pinocchio-style) and the physical parameter sets they are
//! built from: presets, parameter files and their validation.

pub mod error;
pub mod model;
pub mod params;
