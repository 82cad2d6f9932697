//! The bytes of one message on Zenoh: a 16-byte header, then the `#[repr(C)]` payload
//! as it lies in memory. The header names the type (a hash of its pinned, versioned
//! iceoryx2 type name) and its size, so a gateway of another hilo version, or a
//! message put on the wrong key, is refused on receipt instead of misread.

pub use crate::pod::Pod;
use crate::pod::{bytes_of, fnv1a, read_one, type_name};

/// The first four bytes of every frame ("hilo zenoh frame, version 1").
pub const MAGIC: [u8; 4] = *b"hzf1";
/// magic, type hash (u64), payload size (u32): little-endian.
pub const HEADER_LEN: usize = 16;

/// Why a received frame was not published.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("frame of {len} bytes is shorter than its {HEADER_LEN}-byte header")]
    Short { len: usize },
    #[error("frame does not start with the hilo magic (another program on this key?)")]
    Magic,
    #[error("frame carries type {got:#018x}, expected {want:#018x} ({name})")]
    Type { got: u64, want: u64, name: String },
    #[error("frame payload is {got} bytes, {name} is {want}")]
    Size {
        got: usize,
        want: usize,
        name: String,
    },
}

/// The type hash a frame of `T` carries.
pub fn type_hash<T: Pod>() -> u64 {
    fnv1a(type_name::<T>().as_bytes())
}

/// The frame of `msg`: header then payload bytes.
pub fn encode<T: Pod>(msg: &T) -> Vec<u8> {
    let size = std::mem::size_of::<T>();
    let mut out = Vec::with_capacity(HEADER_LEN + size);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&type_hash::<T>().to_le_bytes());
    out.extend_from_slice(&(size as u32).to_le_bytes());
    out.extend_from_slice(bytes_of(std::slice::from_ref(msg)));
    out
}

/// Check a frame's header against `T` and return its payload as a `T`.
pub fn decode<T: Pod>(frame: &[u8]) -> Result<T, FrameError> {
    let name = || type_name::<T>().to_string();
    if frame.len() < HEADER_LEN {
        return Err(FrameError::Short { len: frame.len() });
    }
    if frame[..4] != MAGIC {
        return Err(FrameError::Magic);
    }
    let got = u64::from_le_bytes(frame[4..12].try_into().expect("8 bytes"));
    let want = type_hash::<T>();
    if got != want {
        return Err(FrameError::Type {
            got,
            want,
            name: name(),
        });
    }
    let declared = u32::from_le_bytes(frame[12..16].try_into().expect("4 bytes")) as usize;
    let payload = &frame[HEADER_LEN..];
    let size = std::mem::size_of::<T>();
    if declared != size || payload.len() != size {
        return Err(FrameError::Size {
            got: payload.len().min(declared),
            want: size,
            name: name(),
        });
    }
    Ok(read_one(payload))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_wire::messages::{StateMsg, TorqueMsg};

    #[test]
    fn a_state_survives_its_frame() {
        let mut s = StateMsg::with_joints(4);
        s.seq = 42;
        s.q[3] = -1.25;
        s.t_pub_ns = 123_456_789;
        let f = encode(&s);
        assert_eq!(f.len(), HEADER_LEN + std::mem::size_of::<StateMsg>());
        let back: StateMsg = decode(&f).unwrap();
        assert_eq!(
            (back.seq, back.q[3], back.t_pub_ns, back.n_joints),
            (42, -1.25, 123_456_789, 4)
        );
    }

    #[test]
    fn a_frame_of_another_type_is_refused() {
        let f = encode(&StateMsg::with_joints(4));
        let e = decode::<TorqueMsg>(&f).unwrap_err();
        assert!(matches!(e, FrameError::Type { .. }), "{e}");
        assert!(e.to_string().contains("hilo::Torque/v2"), "{e}");
    }

    #[test]
    fn a_wrong_size_is_refused() {
        let mut f = encode(&TorqueMsg::zeroed());
        f.pop();
        let e = decode::<TorqueMsg>(&f).unwrap_err();
        assert!(matches!(e, FrameError::Size { .. }), "{e}");
        // The header's size field lies: refused too.
        let mut f = encode(&TorqueMsg::zeroed());
        f[12] ^= 1;
        assert!(matches!(
            decode::<TorqueMsg>(&f),
            Err(FrameError::Size { .. })
        ));
    }

    #[test]
    fn short_and_foreign_frames_are_refused() {
        assert!(matches!(
            decode::<TorqueMsg>(&[0; 5]),
            Err(FrameError::Short { len: 5 })
        ));
        let mut f = encode(&TorqueMsg::zeroed());
        f[0] = b'x';
        assert!(matches!(decode::<TorqueMsg>(&f), Err(FrameError::Magic)));
    }

    #[test]
    fn type_hashes_differ_between_messages() {
        assert_ne!(type_hash::<StateMsg>(), type_hash::<TorqueMsg>());
        // FNV-1a's published test vector: the hash is the same on every machine.
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
