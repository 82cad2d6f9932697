//! Generic rigid-body algorithms for a serial chain of n ≤ [`MAX_DOF`] joints, after
//! Pinocchio: a constant [`Model`], a preallocated [`Data`], and free functions
//! `algo(&model, &mut data, q, v, …)` that never allocate. Results live in `data` (the
//! leading n entries of its fixed-capacity arrays); the functions also return them as
//! slices for convenience.
//!
//! Conventions: the root link's frame is the world frame, gravity is (0, 0, −9.81)
//! there; body i is the link moved by joint i, with every link rigidly attached to it
//! merged in; twists are `[v; ω]` in body frames.

pub mod aba;
pub mod coriolis;
pub mod crba;
pub mod data;
pub mod energy;
pub mod fk;
pub mod hessian;
pub mod jacobian;
pub mod manipulability;
pub mod model;
pub mod regressor;
pub mod regressor_products;
pub mod rnea;
pub mod spatial;
pub mod subspace;

pub use aba::aba;
pub use coriolis::{coriolis_matrix, coriolis_times, reference_torque};
pub use crba::crba;
pub use data::{Data, MAX_PARAMS};
pub use energy::{kinetic_energy, potential_energy};
pub use fk::{forward_kinematics, frame_placement};
pub use hessian::{
    manipulability_gradient, position_hessian, position_jacobian, pseudo_inverse, Hessian,
    Manipulability,
};
pub use jacobian::{jacobian_time_variation, tip_jacobian};
pub use manipulability::manipulability_gradient_from_jacobian;
pub use model::{Frame, Joint, JointKind, JointLimits, Model, Shape, Visual, GRAVITY, MAX_DOF};
pub use regressor::regressor;
pub use regressor_products::{regressor_products, regressor_times, regressor_transpose_times};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea};
