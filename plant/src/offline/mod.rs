//! Offline tools: no IPC, just the model (`plant dynamics`, `plant simulate`).

pub mod dynamics;
pub mod simulate;
pub mod urdf_dynamics;
pub mod urdf_simulate;
