//! How the monitor-side messages travel over Zenoh: a 20-byte header, then the bytes of
//! `#[repr(C)]` Copy messages exactly as they sit in shared memory.
//!
//! The header names what follows (kind), carries a hash of the wire crate's versioned
//! type names and sizes (a peer built from another message layout is refused, not
//! misread) and, for a batch, how many states, torques and telemetry samples follow;
//! the body must then be exactly that many messages long. A monitor batch is sent
//! trimmed to the messages it holds: a full 16-joint `MonitorBatch` is 148 KB, while a
//! batch of a paced loop drained every 2 ms holds two cycles.

use std::mem::size_of;

use hilo_wire::messages::{
    MonitorBatch, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg, MONITOR_BATCH,
};
use iceoryx2::prelude::ZeroCopySend;

use crate::pod::{bytes_of, read_into, type_name, Pod};

/// "hilo zenoh monitor feed, version 1" (the loop's frames start `hzf1`: a frame on the
/// wrong key is refused by its magic before anything else).
const MAGIC: [u8; 4] = *b"hzm1";
pub const HEADER_LEN: usize = 20;

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A monitor batch (the plant's tap): states, torques, telemetry.
    Batch = 1,
    Stats = 2,
    /// Latched: the plant's description.
    PlantInfo = 3,
    /// Latched: the last Θ̂ (a telemetry sample).
    Estimate = 4,
}

impl Kind {
    fn from_u8(b: u8) -> Option<Kind> {
        [Kind::Batch, Kind::Stats, Kind::PlantInfo, Kind::Estimate]
            .into_iter()
            .find(|k| *k as u8 == b)
    }
}

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FrameError {
    #[error("frame of {len} bytes: shorter than its {HEADER_LEN}-byte header")]
    Short { len: usize },
    #[error("frame does not start with the hilo feed magic `hzm1`")]
    Magic,
    #[error("frame kind {kind} is unknown")]
    UnknownKind { kind: u8 },
    #[error("frame kind {got:?} where {want:?} was expected")]
    WrongKind { got: Kind, want: Kind },
    #[error("frame of {kind:?} built from other message types (layout hash {got:#010x}, ours {want:#010x}): both ends need the same hilo version")]
    Layout { kind: Kind, got: u32, want: u32 },
    #[error("frame of {kind:?}: {got} body bytes, its header announces {want}")]
    Size { kind: Kind, got: usize, want: usize },
    #[error("batch frame announces {n} messages of one kind, at most {MONITOR_BATCH} fit")]
    Count { n: usize },
}

/// FNV-1a over the type names and sizes a kind is built from.
fn layout_hash(parts: &[(&str, usize)]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for (name, size) in parts {
        for b in name.bytes().chain(size.to_le_bytes()) {
            h ^= b as u32;
            h = h.wrapping_mul(0x0100_0193);
        }
    }
    h
}

fn part<T: ZeroCopySend>() -> (&'static str, usize) {
    (type_name::<T>(), size_of::<T>())
}

fn kind_hash(kind: Kind) -> u32 {
    match kind {
        Kind::Batch => layout_hash(&[
            part::<StateMsg>(),
            part::<TorqueMsg>(),
            part::<TelemetryMsg>(),
        ]),
        Kind::Stats => layout_hash(&[part::<StatsMsg>()]),
        Kind::PlantInfo => layout_hash(&[part::<PlantInfoMsg>()]),
        Kind::Estimate => layout_hash(&[part::<TelemetryMsg>()]),
    }
}

fn header(kind: Kind, counts: [usize; 3]) -> Vec<u8> {
    let mut h = Vec::with_capacity(HEADER_LEN);
    h.extend_from_slice(&MAGIC);
    h.extend_from_slice(&[kind as u8, 0, 0, 0]);
    h.extend_from_slice(&kind_hash(kind).to_le_bytes());
    for c in counts {
        h.extend_from_slice(&(c as u16).to_le_bytes());
    }
    h.extend_from_slice(&[0, 0]);
    h
}

/// The kind of a frame and its message counts, after checking magic and layout.
fn parse_header(frame: &[u8]) -> Result<(Kind, [usize; 3]), FrameError> {
    if frame.len() < HEADER_LEN {
        return Err(FrameError::Short { len: frame.len() });
    }
    if frame[..4] != MAGIC {
        return Err(FrameError::Magic);
    }
    let kind = Kind::from_u8(frame[4]).ok_or(FrameError::UnknownKind { kind: frame[4] })?;
    let got = u32::from_le_bytes(frame[8..12].try_into().expect("4 bytes"));
    let want = kind_hash(kind);
    if got != want {
        return Err(FrameError::Layout { kind, got, want });
    }
    let count = |at: usize| u16::from_le_bytes([frame[at], frame[at + 1]]) as usize;
    Ok((kind, [count(12), count(14), count(16)]))
}

/// The kind a frame says it is (for routing), its header checked.
pub fn kind_of(frame: &[u8]) -> Result<Kind, FrameError> {
    parse_header(frame).map(|(k, _)| k)
}

/// A batch frame: the header, then the batch's states, torques and telemetry.
pub fn encode_batch(b: &MonitorBatch) -> Vec<u8> {
    let (s, t, m) = (b.states(), b.torques(), b.telemetry());
    let mut f = header(Kind::Batch, [s.len(), t.len(), m.len()]);
    f.reserve(size_of_val(s) + size_of_val(t) + size_of_val(m));
    f.extend_from_slice(bytes_of(s));
    f.extend_from_slice(bytes_of(t));
    f.extend_from_slice(bytes_of(m));
    f
}

/// The batch a frame carries, checked: kind, layout, counts and exact length.
pub fn decode_batch(frame: &[u8]) -> Result<Box<MonitorBatch>, FrameError> {
    let (kind, [ns, nt, nm]) = parse_header(frame)?;
    if kind != Kind::Batch {
        return Err(FrameError::WrongKind {
            got: kind,
            want: Kind::Batch,
        });
    }
    if let Some(n) = [ns, nt, nm].into_iter().find(|n| *n > MONITOR_BATCH) {
        return Err(FrameError::Count { n });
    }
    let sizes = [
        ns * size_of::<StateMsg>(),
        nt * size_of::<TorqueMsg>(),
        nm * size_of::<TelemetryMsg>(),
    ];
    let body = &frame[HEADER_LEN..];
    let want = sizes.iter().sum();
    if body.len() != want {
        return Err(FrameError::Size {
            kind,
            got: body.len(),
            want,
        });
    }
    let mut b = Box::new(MonitorBatch::empty());
    let (s, rest) = body.split_at(sizes[0]);
    let (t, m) = rest.split_at(sizes[1]);
    read_into(s, &mut b.state[..ns]);
    read_into(t, &mut b.torque[..nt]);
    read_into(m, &mut b.telemetry[..nm]);
    (b.n_state, b.n_torque, b.n_telemetry) = (ns as u32, nt as u32, nm as u32);
    Ok(b)
}

/// A frame of one message (`stats`, `plant_info`, `estimate`).
pub fn encode_one<T: Pod>(kind: Kind, msg: &T) -> Vec<u8> {
    let mut f = header(kind, [1, 0, 0]);
    f.extend_from_slice(bytes_of(std::slice::from_ref(msg)));
    f
}

/// The message of a one-message frame of `want` kind; `T` must be that kind's type
/// (the callers below pair them).
fn decode_one<T: Pod>(frame: &[u8], want: Kind, zero: T) -> Result<T, FrameError> {
    let (kind, counts) = parse_header(frame)?;
    if kind != want {
        return Err(FrameError::WrongKind { got: kind, want });
    }
    let body = &frame[HEADER_LEN..];
    if counts != [1, 0, 0] || body.len() != size_of::<T>() {
        return Err(FrameError::Size {
            kind,
            got: body.len(),
            want: size_of::<T>(),
        });
    }
    let mut out = [zero];
    read_into(body, &mut out);
    Ok(out[0])
}

pub fn decode_stats(frame: &[u8]) -> Result<StatsMsg, FrameError> {
    let zero = StatsMsg::zeroed(0);
    decode_one(frame, Kind::Stats, zero)
}

pub fn decode_plant_info(frame: &[u8]) -> Result<PlantInfoMsg, FrameError> {
    decode_one(frame, Kind::PlantInfo, PlantInfoMsg::zeroed())
}

pub fn decode_estimate(frame: &[u8]) -> Result<TelemetryMsg, FrameError> {
    decode_one(frame, Kind::Estimate, TelemetryMsg::zeroed())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch(n: usize) -> MonitorBatch {
        let mut b = MonitorBatch::empty();
        for i in 0..n {
            b.state[i].seq = 100 + i as u64;
            b.state[i].q[3] = i as f64 * 0.5;
            b.torque[i].seq = 100 + i as u64;
            b.torque[i].tau[15] = -(i as f64);
        }
        b.telemetry[0].seq = 100;
        b.telemetry[0].theta_hat[7] = 3.25;
        (b.n_state, b.n_torque, b.n_telemetry) = (n as u32, n as u32, 1);
        b
    }

    #[test]
    fn a_batch_round_trips_trimmed_to_what_it_holds() {
        let b = batch(3);
        let f = encode_batch(&b);
        let want = HEADER_LEN
            + 3 * size_of::<StateMsg>()
            + 3 * size_of::<TorqueMsg>()
            + size_of::<TelemetryMsg>();
        assert_eq!(f.len(), want);
        let d = decode_batch(&f).unwrap();
        assert_eq!((d.n_state, d.n_torque, d.n_telemetry), (3, 3, 1));
        assert_eq!(d.states()[2].seq, 102);
        assert_eq!(d.states()[2].q[3], 1.0);
        assert_eq!(d.torques()[2], b.torques()[2]);
        assert_eq!(d.telemetry()[0].theta_hat[7], 3.25);
        assert_eq!(kind_of(&f), Ok(Kind::Batch));
    }

    #[test]
    fn a_wrong_size_is_refused() {
        let f = encode_batch(&batch(2));
        let short = &f[..f.len() - 1];
        assert!(matches!(decode_batch(short), Err(FrameError::Size { .. })));
        let mut long = f.clone();
        long.push(0);
        assert!(matches!(decode_batch(&long), Err(FrameError::Size { .. })));
        assert_eq!(
            decode_batch(&f[..7]).unwrap_err(),
            FrameError::Short { len: 7 }
        );
        let p = encode_one(Kind::PlantInfo, &PlantInfoMsg::zeroed());
        assert!(matches!(
            decode_plant_info(&p[..p.len() - 8]),
            Err(FrameError::Size { .. })
        ));
    }

    #[test]
    fn a_bad_header_is_refused() {
        let f = encode_batch(&batch(1));
        let mut bad = f.clone();
        bad[0] = b'x';
        assert_eq!(decode_batch(&bad).unwrap_err(), FrameError::Magic);
        let mut bad = f.clone();
        bad[4] = 9;
        assert_eq!(
            decode_batch(&bad).unwrap_err(),
            FrameError::UnknownKind { kind: 9 }
        );
        // Another layout (another hilo version's messages).
        let mut bad = f.clone();
        bad[8] ^= 1;
        assert!(matches!(decode_batch(&bad), Err(FrameError::Layout { .. })));
        // More messages announced than a batch holds.
        let mut bad = f.clone();
        bad[12..14].copy_from_slice(&(MONITOR_BATCH as u16 + 1).to_le_bytes());
        assert!(matches!(decode_batch(&bad), Err(FrameError::Count { .. })));
    }

    #[test]
    fn one_message_frames_keep_their_kind() {
        let mut p = PlantInfoMsg::zeroed();
        p.run_id = 42;
        p.theta[13] = 0.125;
        let f = encode_one(Kind::PlantInfo, &p);
        let d = decode_plant_info(&f).unwrap();
        assert_eq!((d.run_id, d.theta[13]), (42, 0.125));
        assert_eq!(
            decode_estimate(&f).unwrap_err(),
            FrameError::WrongKind {
                got: Kind::PlantInfo,
                want: Kind::Estimate
            }
        );
        let mut s = StatsMsg::zeroed(1);
        s.cycles = 7;
        assert_eq!(
            decode_stats(&encode_one(Kind::Stats, &s)).unwrap().cycles,
            7
        );
        // The estimate and the batch share TelemetryMsg, but not their kind's hash input.
        assert_ne!(kind_hash(Kind::Estimate), kind_hash(Kind::Batch));
    }
}
