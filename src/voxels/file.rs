#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]
//! Saving and loading a voxel world: a small binary format with a checksum, written
//! atomically (a temporary file, then a rename), read back with a message for every way a
//! file can be wrong.
//!
//! Layout, little-endian: the 8 bytes `HORTGVX1`; the dimensions x, y, z as u32; flags as
//! u32 (bit 0: bedrock below the floor); the values as f32, x fastest, then y, then z; an
//! FNV-1a 64-bit hash of the flags and the values.

use super::grid::{VoxelGrid, voxel_count};
use bevy::math::UVec3;
use std::path::Path;

pub const MAGIC: &[u8; 8] = b"HORTGVX1";
/// The largest world a file may hold: 1024 x 128 x 1024 voxels (512 MiB).
pub const MAX_VOXELS: usize = 1024 * 128 * 1024;
/// The largest size along each axis a file may give (x, y up, z), as the panel allows.
pub const MAX_DIMS: UVec3 = UVec3::new(1024, 128, 1024);

pub fn encode(grid: &VoxelGrid) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 12 + grid.data.len() * 4 + 8);
    out.extend_from_slice(MAGIC);
    for d in grid.dims.to_array() {
        out.extend_from_slice(&d.to_le_bytes());
    }
    let start = out.len();
    out.extend_from_slice(&u32::from(grid.bedrock).to_le_bytes());
    for v in &grid.data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let hash = fnv1a(out.get(start..).unwrap_or_default());
    out.extend_from_slice(&hash.to_le_bytes());
    out
}

pub fn decode(bytes: &[u8]) -> Result<VoxelGrid, String> {
    const HEADER: usize = 8 + 12 + 4;
    if bytes.len() < HEADER + 8 {
        return Err(format!(
            "{} bytes is too short for a voxel world (header {HEADER} bytes, hash 8)",
            bytes.len()
        ));
    }
    if bytes.get(..8) != Some(&MAGIC[..]) {
        return Err("not a voxel world: it does not start with HORTGVX1".into());
    }
    // Little-endian words at a byte offset (0 past the end: the lengths are checked first).
    let u = |i: usize| {
        bytes
            .get(i..i + 4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map_or(0, u32::from_le_bytes)
    };
    let dims = UVec3::new(u(8), u(12), u(16));
    let n = voxel_count(dims);
    if dims.min_element() < 2 || dims.cmpgt(MAX_DIMS).any() || n > MAX_VOXELS {
        return Err(format!(
            "dimensions {}x{}x{} are out of range (each at least 2, at most {}x{}x{})",
            dims.x, dims.y, dims.z, MAX_DIMS.x, MAX_DIMS.y, MAX_DIMS.z
        ));
    }
    let expected = HEADER + n * 4 + 8;
    if bytes.len() != expected {
        return Err(format!(
            "the file is {} bytes but a {}x{}x{} world takes {expected}: truncated or mismatched",
            bytes.len(),
            dims.x,
            dims.y,
            dims.z
        ));
    }
    let end = HEADER + n * 4;
    let stored = bytes
        .get(end..)
        .and_then(|b| <[u8; 8]>::try_from(b).ok())
        .map(u64::from_le_bytes);
    let hashed = bytes.get(20..end).map(fnv1a);
    if stored.is_none() || hashed != stored {
        return Err("the checksum does not match: the file is corrupt".into());
    }
    let flags = u(20);
    if flags > 1 {
        return Err(format!(
            "unknown flags {flags:#x} (this version knows bit 0, bedrock)"
        ));
    }
    let payload = bytes.get(HEADER..end).unwrap_or_default();
    let mut data = Vec::with_capacity(n);
    for (i, c) in payload.chunks_exact(4).enumerate() {
        let Ok(word) = <[u8; 4]>::try_from(c) else {
            continue;
        };
        let v = f32::from_le_bytes(word);
        if !v.is_finite() {
            return Err(format!("voxel {i} holds {v}, not a finite number"));
        }
        data.push(v);
    }
    Ok(VoxelGrid {
        domain: dims,
        origin: UVec3::ZERO,
        dims,
        data,
        bedrock: flags & 1 == 1,
    })
}

pub fn save(path: &Path, grid: &VoxelGrid) -> Result<(), String> {
    crate::sandbox::bookmarks::write_atomic(path, &encode(grid))
        .map_err(|e| format!("could not write {}: {e}", path.display()))
}

pub fn load(path: &Path) -> Result<VoxelGrid, String> {
    // The length first: a file larger than the largest world is refused unread.
    let most = (24 + MAX_VOXELS * 4 + 8) as u64;
    if let Ok(meta) = std::fs::metadata(path)
        && meta.len() > most
    {
        return Err(format!(
            "{}: {} bytes is more than the largest voxel world ({most} bytes)",
            path.display(),
            meta.len()
        ));
    }
    let bytes =
        std::fs::read(path).map_err(|e| format!("could not read {}: {e}", path.display()))?;
    decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec3;

    #[test]
    fn crafted_dimensions_that_overflow_or_exceed_an_axis_are_refused() {
        // 32 bytes: the magic, dimensions whose product wraps a u64, flags, a hash.
        for dims in [
            [u32::MAX, u32::MAX, u32::MAX],
            [0x8000_0000, 0x8000_0000, 4],
            [4096, 2, 2],
            [2, 129, 2],
        ] {
            let mut b = MAGIC.to_vec();
            for d in dims {
                b.extend_from_slice(&d.to_le_bytes());
            }
            b.extend_from_slice(&[0u8; 12]);
            let e = decode(&b).unwrap_err();
            assert!(e.contains("out of range"), "{dims:?}: {e}");
        }
        assert_eq!(voxel_count(UVec3::splat(u32::MAX)), usize::MAX);
    }

    #[test]
    fn worlds_round_trip_and_bad_files_say_what_is_wrong() {
        let mut g = VoxelGrid::from_fn(UVec3::new(5, 4, 3), |p: Vec3| p.x - p.y * 0.5 + p.z * 0.25);
        assert_eq!(decode(&encode(&g)).unwrap(), g);
        g.bedrock = true;
        let bytes = encode(&g);
        assert_eq!(decode(&bytes).unwrap(), g);
        assert!(
            decode(&bytes[..bytes.len() - 1])
                .unwrap_err()
                .contains("truncated or mismatched")
        );
        let mut flipped = bytes.clone();
        flipped[40] ^= 0x10;
        assert!(decode(&flipped).unwrap_err().contains("corrupt"));
        assert!(
            decode(b"PNG\0\0\0\0\0 and more bytes than that")
                .unwrap_err()
                .contains("not a voxel world")
        );
        let mut huge = bytes.clone();
        huge[8..12].copy_from_slice(&100_000_000u32.to_le_bytes());
        assert!(decode(&huge).unwrap_err().contains("out of range"));
    }
}
