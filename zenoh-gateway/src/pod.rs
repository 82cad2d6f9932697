//! hilo's messages as bytes: what both Zenoh framings (the loop's gateway and the
//! monitor feed) send, and the one place where those bytes are read back.

use iceoryx2::prelude::ZeroCopySend;

/// A message type whose bytes may cross Zenoh: plain data whose every bit pattern is a
/// valid value (integers, floats and arrays of them) and that has no padding, so its
/// bytes can be sent as they are and read back into a value.
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers, floats and arrays of them,
/// without implicit padding.
pub unsafe trait Pod: Copy + ZeroCopySend + std::fmt::Debug + 'static {}

// SAFETY: all five are `#[repr(C)]` structs of u64/u32/f64/u8 fields and arrays, laid
// out without padding (hilo-wire keeps explicit `_reserved` fields for alignment).
unsafe impl Pod for hilo_wire::messages::StateMsg {}
unsafe impl Pod for hilo_wire::messages::TorqueMsg {}
unsafe impl Pod for hilo_wire::messages::TelemetryMsg {}
unsafe impl Pod for hilo_wire::messages::PlantInfoMsg {}
unsafe impl Pod for hilo_wire::messages::StatsMsg {}

/// The bytes of `items`, as they lie in memory.
pub fn bytes_of<T: Pod>(items: &[T]) -> &[u8] {
    // SAFETY: `T: Pod` has no padding, so every byte of the slice is initialised.
    unsafe { std::slice::from_raw_parts(items.as_ptr().cast::<u8>(), std::mem::size_of_val(items)) }
}

/// The value whose bytes `src` holds (the caller has checked its length).
pub fn read_one<T: Pod>(src: &[u8]) -> T {
    assert_eq!(
        src.len(),
        std::mem::size_of::<T>(),
        "frame size checked by the caller"
    );
    // SAFETY: `src` holds exactly one `T` and every bit pattern is a valid `T` (`Pod`);
    // an unaligned read, since a received buffer has no alignment.
    unsafe { std::ptr::read_unaligned(src.as_ptr().cast::<T>()) }
}

/// Fill `dst` from `src`, which the caller has checked holds exactly `dst`'s size.
pub fn read_into<T: Pod>(src: &[u8], dst: &mut [T]) {
    assert_eq!(
        src.len(),
        std::mem::size_of_val(dst),
        "frame size checked by the caller"
    );
    for (d, bytes) in dst
        .iter_mut()
        .zip(src.chunks_exact(std::mem::size_of::<T>()))
    {
        *d = read_one(bytes);
    }
}

/// The type's name as iceoryx2 compares it (`hilo::State/v3`, …).
pub fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: `type_name` only returns the name the derive pinned; it reads nothing.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// FNV-1a, 64 bit: stable across builds and machines (std's hasher is not).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
