//! Tunable parameters on the wire: the request a `hilo param` client sends to the
//! controller and the controller's answer (`hilo/<session>/params`, request-response).
//!
//! Request-response, not a blackboard: every change needs an answer of its own (the
//! cycle it took effect at, or why it was refused), a blackboard has exactly one
//! writer and no answer, and a refusal must leave the law's values as they were — so
//! the controller is the one that validates and applies, and says what it did.
//! Both messages are fixed-size `repr(C)` like every hilo message, so neither side
//! allocates to send or receive one.

use iceoryx2::prelude::ZeroCopySend;

use crate::messages::{get_str, put_str};

/// Most tunable parameters a law declares (and a request or telemetry carries).
pub const MAX_TUNABLES: usize = 16;
/// Bytes of a parameter name (NUL-padded UTF-8).
pub const PARAM_NAME_LEN: usize = 24;
/// Bytes of a parameter's unit.
pub const PARAM_UNIT_LEN: usize = 16;
/// Bytes of a refusal's reason.
pub const PARAM_REASON_LEN: usize = 160;

/// `ParamRequest::op`.
pub mod op {
    /// List the declarations and current values.
    pub const LIST: u32 = 1;
    /// Set `n` parameters (all or none).
    pub const SET: u32 = 2;
}

/// `ParamResponse::status`.
pub mod status {
    /// Listed, or every change applied.
    pub const OK: u32 = 0;
    /// Nothing changed; `reason` says why.
    pub const REFUSED: u32 = 1;
}

/// Client → controller.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::ParamRequest/v1")]
#[repr(C)]
pub struct ParamRequest {
    pub op: u32,
    /// Entries of `names` / `values` in use (`SET`).
    pub n: u32,
    pub names: [[u8; PARAM_NAME_LEN]; MAX_TUNABLES],
    pub values: [f64; MAX_TUNABLES],
}

/// Controller → client: the declarations with their current values (after the change,
/// if one was applied), and for a `SET` the cycle it took effect at.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("hilo::ParamResponse/v1")]
#[repr(C)]
pub struct ParamResponse {
    pub status: u32,
    /// Declared parameters (entries in use of the arrays below).
    pub n: u32,
    /// Changes applied so far by this controller process (the telemetry's `param_rev`).
    pub rev: u64,
    /// `SET` applied: the first cycle (state seq) computed with the new values.
    pub effective_seq: u64,
    /// Cycles the controller has computed so far (when it answered).
    pub cycles: u64,
    pub names: [[u8; PARAM_NAME_LEN]; MAX_TUNABLES],
    pub units: [[u8; PARAM_UNIT_LEN]; MAX_TUNABLES],
    pub min: [f64; MAX_TUNABLES],
    pub max: [f64; MAX_TUNABLES],
    pub default: [f64; MAX_TUNABLES],
    pub current: [f64; MAX_TUNABLES],
    /// `REFUSED`: one line, e.g. ``kp = 1e9: out of range [0, 10000]``.
    pub reason: [u8; PARAM_REASON_LEN],
}

impl ParamRequest {
    pub fn list() -> Self {
        ParamRequest {
            op: op::LIST,
            n: 0,
            names: [[0; PARAM_NAME_LEN]; MAX_TUNABLES],
            values: [0.0; MAX_TUNABLES],
        }
    }

    /// A `SET` of `(name, value)` pairs; `None` if there are more than [`MAX_TUNABLES`].
    pub fn set(pairs: &[(&str, f64)]) -> Option<Self> {
        if pairs.len() > MAX_TUNABLES {
            return None;
        }
        let mut r = Self::list();
        r.op = op::SET;
        r.n = pairs.len() as u32;
        for (i, (name, v)) in pairs.iter().enumerate() {
            put_str(&mut r.names[i], name);
            r.values[i] = *v;
        }
        Some(r)
    }

    /// The name of entry `i` as bytes up to the first NUL (no allocation).
    pub fn name(&self, i: usize) -> &[u8] {
        trim_nul(&self.names[i.min(MAX_TUNABLES - 1)])
    }

    /// Entries in use (a corrupt `n` is clamped).
    pub fn len(&self) -> usize {
        (self.n as usize).min(MAX_TUNABLES)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The bytes of a NUL-padded field before the first NUL.
pub fn trim_nul(b: &[u8]) -> &[u8] {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    &b[..end]
}

/// One declared parameter as a `LIST` answer carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamEntry {
    pub name: String,
    pub unit: String,
    pub min: f64,
    pub max: f64,
    pub default: f64,
    pub current: f64,
}

impl ParamResponse {
    pub fn zeroed() -> Self {
        ParamResponse {
            status: status::OK,
            n: 0,
            rev: 0,
            effective_seq: 0,
            cycles: 0,
            names: [[0; PARAM_NAME_LEN]; MAX_TUNABLES],
            units: [[0; PARAM_UNIT_LEN]; MAX_TUNABLES],
            min: [0.0; MAX_TUNABLES],
            max: [0.0; MAX_TUNABLES],
            default: [0.0; MAX_TUNABLES],
            current: [0.0; MAX_TUNABLES],
            reason: [0; PARAM_REASON_LEN],
        }
    }

    /// The declarations, for printing (the client side; allocates).
    pub fn entries(&self) -> Vec<ParamEntry> {
        (0..(self.n as usize).min(MAX_TUNABLES))
            .map(|i| ParamEntry {
                name: get_str(&self.names[i]),
                unit: get_str(&self.units[i]),
                min: self.min[i],
                max: self.max[i],
                default: self.default[i],
                current: self.current[i],
            })
            .collect()
    }

    pub fn reason(&self) -> String {
        get_str(&self.reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_layouts_are_pinned() {
        // SAFETY: type_name only returns a static string.
        unsafe {
            assert_eq!(ParamRequest::type_name(), "hilo::ParamRequest/v1");
            assert_eq!(ParamResponse::type_name(), "hilo::ParamResponse/v1");
        }
        // If one of these fails you changed a layout: bump the type name's /vN.
        assert_eq!(std::mem::size_of::<ParamRequest>(), 8 + 16 * 24 + 16 * 8);
        assert_eq!(
            std::mem::size_of::<ParamResponse>(),
            32 + 16 * 24 + 16 * 16 + 4 * 16 * 8 + 160
        );
    }

    #[test]
    fn a_set_request_carries_its_pairs_and_refuses_too_many() {
        let r = ParamRequest::set(&[("kp", 120.0), ("kd", 20.0)]).unwrap();
        assert_eq!((r.op, r.len()), (op::SET, 2));
        assert_eq!((r.name(0), r.values[0]), (&b"kp"[..], 120.0));
        assert_eq!((r.name(1), r.values[1]), (&b"kd"[..], 20.0));
        let many: Vec<(&str, f64)> = (0..17).map(|_| ("x", 1.0)).collect();
        assert!(ParamRequest::set(&many).is_none());
    }
}
