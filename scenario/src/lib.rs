//! Scenario files as serde types: one TOML file per experiment (robot, parameters,
//! rate, duration, law and gains, trajectory, initial state, external force, fallback
//! policy). Parsing checks types and keys; `validate()` checks ranges and the sections
//! against each other. Every error names the file, the dotted field and the reason.

pub mod adaptation;
pub mod check;
pub mod fallback;
pub mod file;
pub mod force;
pub mod law;
pub mod run;
mod serde_error;
pub mod task_vec;
pub mod trajectory;
pub mod values;
