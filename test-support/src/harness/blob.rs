//! The serialized FMU state's frame as the runtime documents it
//! (`runtime/src/snapshot.rs`), written from that definition: a 30-byte
//! header (magic 8, version 2, the FMI 2.0 GUID or FMI 3.0 instantiation
//! token 16, payload length 4), the payload, and an FNV-1a 64 checksum of
//! everything before it (8 bytes, little-endian).

pub const HEADER: usize = 30;
pub const CHECKSUM: usize = 8;

/// FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Replaces the trailing checksum with the right one for the bytes
/// before it.
pub fn reseal(blob: &mut [u8]) {
    let n = blob.len() - CHECKSUM;
    let sum = fnv1a(&blob[..n]);
    blob[n..].copy_from_slice(&sum.to_le_bytes());
}
