//! The cycle protocol as plain state machines: the live loops feed them what they
//! receive and the clock, and do what they answer. No IPC and no clock inside, so
//! every path (handshake, re-send, each torque classification, restart) is unit-tested
//! without processes.
//!
//! One cycle k: the plant publishes state k and waits for the torque answering it
//! (same `seq`, same `run_id`); it takes the first such torque and classifies every
//! other one. Cycle 0 is the handshake: the plant re-sends it until a controller
//! answers, so nobody has to start first. In lockstep the plant re-sends the current
//! state only after a long silence (a restarted controller needs one); paced, the
//! deadline hands the cycle to the fallback instead. The controller answers a re-sent
//! state again from its cache (same torque: a benign repeat for the plant), starts its
//! law afresh on a new `run_id`, and stops on a state flagged `FINAL`.

pub mod controller;
pub mod plant;

pub use controller::{ControllerCycle, Event};
pub use plant::{Liveness, PlantCycle, PlantTiming, Verdict};
