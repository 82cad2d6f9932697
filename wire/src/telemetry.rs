//! The `telemetry` service's form on the wire: a fixed header ([`TelemetryHead`]) and
//! the cycle's vectors packed back to back in an iceoryx2 slice of `f64`:
//!
//! | entries | what |
//! | --- | --- |
//! | `n_joints` | `q_des` |
//! | `n_joints` | `joint_err` |
//! | `n_theta` | Θ̂ |
//! | `n_params` | the tunable parameters' values |
//!
//! Why telemetry, alone of the loop's messages, is a slice: the controller publishes
//! one every cycle and nobody answers it, so in a spinning lockstep loop about a
//! thousand samples wait in the plant tap's queue between two of its drains. A fixed
//! 16-joint, 160-parameter sample is 1.8 KB, and a thousand of them spread the
//! controller's writes (and the tap's reads, on the other core) over 1.9 MB and 470
//! pages; sized to a 4-joint robot they are ~0.4 KB. The controller knows its counts
//! when it opens its publisher (`initial_max_slice_len`), and nothing else in a cycle
//! depends on telemetry's size. Everyone who reads telemetry reads a [`TelemetryMsg`]:
//! [`unpack`] fills one from a received sample, [`TelemetryMsg::head`] and
//! [`TelemetryMsg::pack_values`] write one into a loaned one. The estimate service and the monitor batches carry the fixed
//! [`TelemetryMsg`] as before.

use std::mem::MaybeUninit;

use iceoryx2::prelude::ZeroCopySend;

use crate::messages::{MsgError, TelemetryMsg, MAX_JOINTS, MAX_PARAMS};
use crate::params::MAX_TUNABLES;

/// Most values one telemetry sample carries (16 joints, 160 parameters, 16 tunables).
pub const MAX_TELEMETRY_VALUES: usize = 2 * MAX_JOINTS + MAX_PARAMS + MAX_TUNABLES;

/// The `telemetry` service's user header: [`TelemetryMsg`]'s fixed-size fields and the
/// counts that say how the slice after it is split.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("hilo::TelemetryHead/v4")]
#[repr(C)]
pub struct TelemetryHead {
    pub seq: u64,
    pub t_sim: f64,
    /// Entries of Θ̂ in the slice.
    pub n_theta: u32,
    pub task_dim: u32,
    /// Entries of `q_des` and of `joint_err` in the slice.
    pub n_joints: u32,
    /// Entries of the tunables' values in the slice.
    pub n_params: u32,
    pub theta_hat_dot_norm: f64,
    pub manipulability: f64,
    pub compute_ns: u64,
    pub x: [f64; 3],
    pub x_des: [f64; 3],
    pub task_err: [f64; 3],
    pub x_m: [f64; 3],
    pub param_rev: u32,
    pub _reserved: u32,
    pub param_seq: u64,
}

/// Length of the slice for these counts.
pub const fn values_len(n_joints: usize, n_theta: usize, n_params: usize) -> usize {
    2 * n_joints + n_theta + n_params
}

impl TelemetryHead {
    /// Length of the slice this header describes.
    pub fn values_len(&self) -> usize {
        values_len(
            self.n_joints as usize,
            self.n_theta as usize,
            self.n_params as usize,
        )
    }

    /// The counts fit [`TelemetryMsg`]'s capacities and `len` is the slice they describe.
    pub fn check(&self, len: usize) -> Result<(), MsgError> {
        if self.n_joints as usize > MAX_JOINTS {
            return Err(MsgError::TooManyJoints { n: self.n_joints });
        }
        if self.n_theta as usize > MAX_PARAMS {
            return Err(MsgError::TooManyParams { n: self.n_theta });
        }
        if self.n_params as usize > MAX_TUNABLES {
            return Err(MsgError::TooManyTunables { n: self.n_params });
        }
        if len != self.values_len() {
            return Err(MsgError::TelemetryLength {
                expected: self.values_len(),
                got: len,
            });
        }
        Ok(())
    }
}

impl TelemetryMsg {
    /// Length of the slice this sample packs into.
    pub fn packed_len(&self) -> usize {
        values_len(self.n(), self.theta_hat().len(), self.params().len())
    }

    /// The header of this sample's packed form.
    pub fn head(&self) -> TelemetryHead {
        TelemetryHead {
            seq: self.seq,
            t_sim: self.t_sim,
            n_theta: self.theta_hat().len() as u32,
            task_dim: self.task_dim,
            n_joints: self.n() as u32,
            n_params: self.params().len() as u32,
            theta_hat_dot_norm: self.theta_hat_dot_norm,
            manipulability: self.manipulability,
            compute_ns: self.compute_ns,
            x: self.x,
            x_des: self.x_des,
            task_err: self.task_err,
            x_m: self.x_m,
            param_rev: self.param_rev,
            _reserved: 0,
            param_seq: self.param_seq,
        }
    }

    /// Write the vectors to `values` (the slice after [`TelemetryMsg::head`]), whose
    /// length must be [`TelemetryMsg::packed_len`], as a slice loaned with that length
    /// is; false, and nothing written, if it is not.
    pub fn pack_values(&self, values: &mut [MaybeUninit<f64>]) -> bool {
        if values.len() != self.packed_len() {
            return false;
        }
        let parts = [
            self.q_des(),
            self.joint_err(),
            self.theta_hat(),
            self.params(),
        ];
        let mut at = 0;
        for part in parts {
            for (dst, &v) in values[at..at + part.len()].iter_mut().zip(part) {
                dst.write(v);
            }
            at += part.len();
        }
        true
    }
}

/// Fill `out` from a received sample (header and slice): its header fields and the
/// first entries of its arrays, as many as the counts say. Entries past the counts keep
/// what they held, as [`crate::messages::ValidPart`] copies do; readers stop at the
/// counts. Refuses counts past the capacities and a slice of another length.
pub fn unpack(
    head: &TelemetryHead,
    values: &[f64],
    out: &mut TelemetryMsg,
) -> Result<(), MsgError> {
    head.check(values.len())?;
    let (n, n_theta, n_params) = (
        head.n_joints as usize,
        head.n_theta as usize,
        head.n_params as usize,
    );
    let (q_des, rest) = values.split_at(n);
    let (joint_err, rest) = rest.split_at(n);
    let (theta_hat, params) = rest.split_at(n_theta);
    out.seq = head.seq;
    out.t_sim = head.t_sim;
    out.n_theta = head.n_theta;
    out.task_dim = head.task_dim;
    out.n_joints = head.n_joints;
    out._reserved = 0;
    out.theta_hat_dot_norm = head.theta_hat_dot_norm;
    out.manipulability = head.manipulability;
    out.compute_ns = head.compute_ns;
    out.x = head.x;
    out.x_des = head.x_des;
    out.task_err = head.task_err;
    out.q_des[..n].copy_from_slice(q_des);
    out.joint_err[..n].copy_from_slice(joint_err);
    out.theta_hat[..n_theta].copy_from_slice(theta_hat);
    out.x_m = head.x_m;
    out.param_rev = head.param_rev;
    out.n_params = head.n_params;
    out.param_seq = head.param_seq;
    out.params[..n_params].copy_from_slice(params);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, n_theta: usize, n_params: usize) -> TelemetryMsg {
        let mut t = TelemetryMsg::zeroed();
        t.seq = 42;
        t.t_sim = 0.042;
        t.task_dim = 3;
        t.theta_hat_dot_norm = 0.5;
        t.manipulability = 0.25;
        t.compute_ns = 900;
        t.x = [1.0, 2.0, 3.0];
        t.x_des = [4.0, 5.0, 6.0];
        t.task_err = [-3.0, -3.0, -3.0];
        t.x_m = [f64::NAN; 3];
        t.param_rev = 2;
        t.param_seq = 17;
        let q_des: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        let err: Vec<f64> = (0..n).map(|i| -0.01 * i as f64).collect();
        t.set_joints(&q_des, &err);
        t.set_theta_hat(&(0..n_theta).map(|i| 100.0 + i as f64).collect::<Vec<_>>());
        t.set_params(&(0..n_params).map(|i| 1000.0 + i as f64).collect::<Vec<_>>());
        t
    }

    fn packed(t: &TelemetryMsg) -> (TelemetryHead, Vec<f64>) {
        let head = t.head();
        let mut vals = vec![MaybeUninit::new(f64::NAN); t.packed_len()];
        assert!(t.pack_values(&mut vals));
        // SAFETY: `pack_into` wrote every entry (and they started initialised).
        (
            head,
            vals.into_iter()
                .map(|v| unsafe { v.assume_init() })
                .collect(),
        )
    }

    /// Same valid content, compared field by field (NaN-aware: x_m is NaN here).
    fn assert_same(a: &TelemetryMsg, b: &TelemetryMsg) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            (a.seq, a.t_sim, a.task_dim, a.compute_ns),
            (b.seq, b.t_sim, b.task_dim, b.compute_ns)
        );
        assert_eq!(
            (a.theta_hat_dot_norm, a.manipulability),
            (b.theta_hat_dot_norm, b.manipulability)
        );
        assert_eq!((a.x, a.x_des, a.task_err), (b.x, b.x_des, b.task_err));
        assert_eq!(bits(&a.x_m), bits(&b.x_m));
        assert_eq!((a.param_rev, a.param_seq), (b.param_rev, b.param_seq));
        assert_eq!(a.q_des(), b.q_des());
        assert_eq!(a.joint_err(), b.joint_err());
        assert_eq!(a.theta_hat(), b.theta_hat());
        assert_eq!(a.params(), b.params());
    }

    #[test]
    fn a_sample_packs_to_its_counts_and_back() {
        for (n, n_theta, n_params) in [(4, 0, 3), (4, 11, 6), (7, 70, 16), (16, 160, 16), (0, 0, 0)]
        {
            let t = sample(n, n_theta, n_params);
            let (head, vals) = packed(&t);
            assert_eq!(vals.len(), 2 * n + n_theta + n_params);
            assert_eq!(head.values_len(), vals.len());
            // The slice is the four vectors back to back, in that order.
            assert_eq!(&vals[..n], t.q_des());
            assert_eq!(&vals[n..2 * n], t.joint_err());
            assert_eq!(&vals[2 * n..2 * n + n_theta], t.theta_hat());
            assert_eq!(&vals[2 * n + n_theta..], t.params());
            let mut back = TelemetryMsg::zeroed();
            unpack(&head, &vals, &mut back).unwrap();
            assert_same(&t, &back);
        }
    }

    #[test]
    fn pack_refuses_a_slice_of_another_length() {
        let t = sample(4, 11, 6);
        let mut short = vec![MaybeUninit::new(-1.0); t.packed_len() - 1];
        assert!(!t.pack_values(&mut short));
        // SAFETY: initialised above.
        assert!(
            short.iter().all(|v| unsafe { v.assume_init() } == -1.0),
            "nothing written"
        );
    }

    #[test]
    fn unpack_refuses_what_does_not_hold_together() {
        let (head, vals) = packed(&sample(4, 11, 6));
        let mut out = TelemetryMsg::zeroed();
        assert_eq!(
            unpack(&head, &vals[1..], &mut out),
            Err(MsgError::TelemetryLength {
                expected: 25,
                got: 24
            })
        );
        let mut h = head;
        h.n_joints = MAX_JOINTS as u32 + 1;
        assert_eq!(
            unpack(&h, &vals, &mut out),
            Err(MsgError::TooManyJoints { n: 17 })
        );
        let mut h = head;
        h.n_theta = MAX_PARAMS as u32 + 1;
        assert!(matches!(
            unpack(&h, &vals, &mut out),
            Err(MsgError::TooManyParams { .. })
        ));
        let mut h = head;
        h.n_params = MAX_TUNABLES as u32 + 1;
        assert!(matches!(
            unpack(&h, &vals, &mut out),
            Err(MsgError::TooManyTunables { .. })
        ));
        assert_eq!(out.seq, 0, "a refused sample leaves `out` as it was");
    }

    /// The tap reuses a batch's slots: a 4-joint sample unpacked over a 7-joint one
    /// reads as the 4-joint one (the counts rule; stale entries past them are unseen).
    #[test]
    fn unpack_over_a_bigger_sample_reads_as_the_smaller() {
        let mut out = sample(7, 70, 16);
        let small = sample(4, 11, 6);
        let (head, vals) = packed(&small);
        unpack(&head, &vals, &mut out).unwrap();
        assert_same(&small, &out);
    }

    #[test]
    fn the_header_has_no_padding() {
        // seq, t_sim; four counts; two norms, compute_ns; x, x_des, task_err, x_m;
        // param_rev, _reserved; param_seq. The fields' sizes sum to the struct's, so
        // its bytes are all data (Python maps it field by field).
        let fields = 2 * 8 + 4 * 4 + 3 * 8 + 12 * 8 + 2 * 4 + 8;
        assert_eq!(std::mem::size_of::<TelemetryHead>(), fields);
        assert_eq!(std::mem::align_of::<TelemetryHead>(), 8);
    }
}
