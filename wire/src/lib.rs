//! hilo's wire contract: everything a process needs to take part in a hilo loop —
//! the messages, the service names and session, the cycle protocol as state machines,
//! and typed IPC errors. A hardware bridge or a user's controller depends on this
//! crate alone (iceoryx2, serde, thiserror, libc; no CLI, plotting or recording
//! crates).
//!
//! # n joints: fixed arrays and a count, not iceoryx2 slices
//!
//! Every message has one fixed size: joint vectors are `[f64; MAX_JOINTS]` (16) with
//! the valid count in `n_joints`, parameter vectors `[f64; MAX_PARAMS]` (160, ten per
//! link) with `n_theta`. iceoryx2 slices (`publish_subscribe::<[T]>()` with a header)
//! would send only n entries, but a service is then sized by its publisher's
//! `initial_max_slice_len`, a re-allocating publisher changes segment under the
//! subscribers, every message needs a header type and `loan_slice_uninit`, and the
//! monitor batch (an array of whole cycles) could not be one sample. Fixed arrays keep
//! the contract a plain `repr(C)` struct that any language maps field by field (Python
//! `ctypes`), keep `send_copy`, and cost the 4-joint loop copying ~0.5 KB instead of
//! ~0.2 KB per state — measured, not felt, in the round trip (docs/performance.md).
//! Readers use the accessors (`q()`, `tau()`, …: slices of length n) and `check()`
//! (n ≤ `MAX_JOINTS`, finite values); they never see the padding.
//!
//! One exception: the `telemetry` service carries a header and a slice sized to the
//! robot ([`telemetry`]). Nobody answers telemetry, so about a thousand samples can
//! wait in a queue at once, and at 1.8 KB each their spread cost the loop's p99;
//! everyone still reads and writes a fixed [`messages::TelemetryMsg`].

pub mod clock;
pub mod cycle;
pub mod error;
pub mod messages;
pub mod params;
pub mod record;
pub mod session;
pub mod telemetry;

pub use clock::now_ns;
pub use error::{WireError, WireResult};
