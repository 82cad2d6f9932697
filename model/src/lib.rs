//! Robot models (constant, Pinocchio-style) and the physical parameter sets they are
//! built from: presets, parameter files and their validation; URDF loading and the
//! generic rigid-body algorithms (`rbd`) for any serial chain.

pub mod error;
pub mod model;
pub mod params;
pub mod rbd;
pub mod urdf;
