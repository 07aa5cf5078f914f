//! Which voxels of a box are inside, one bit a voxel, and the faces between inside and
//! outside found a row of 64 voxels at a time.
//!
//! The mesher needs, for every inside voxel of its box, which of its six neighbours are
//! outside. Held as bits along x, a row's faces towards -x and +x are the row and its shifts,
//! and those towards -y, +y, -z, +z the row and its neighbouring rows: a few word operations
//! per 64 voxels where a test per voxel and neighbour would take six reads each.

use super::grid::VoxelGrid;
use bevy::math::IVec3;

/// Inside or not for a box of voxels, `n.x` bits a row, rows in y, then z.
pub struct Occupancy {
    /// The box's first voxel, in domain coordinates.
    pub first: IVec3,
    pub n: IVec3,
    words: usize,
    bits: Vec<u64>,
}

/// A face of an inside voxel: the voxel and the axis and side of its outside neighbour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Face {
    pub voxel: IVec3,
    pub axis: usize,
    pub sign: i32,
}

/// Bit i set where sample i (at most 64) is inside; eight at a time, with constant shifts, so
/// the compiler can compare them together.
#[inline]
fn pack(samples: &[f32]) -> u64 {
    let mut word = 0u64;
    let mut eights = samples.chunks_exact(8);
    for (k, c) in eights.by_ref().enumerate() {
        let byte = (c[0] <= 0.0) as u64
            | ((c[1] <= 0.0) as u64) << 1
            | ((c[2] <= 0.0) as u64) << 2
            | ((c[3] <= 0.0) as u64) << 3
            | ((c[4] <= 0.0) as u64) << 4
            | ((c[5] <= 0.0) as u64) << 5
            | ((c[6] <= 0.0) as u64) << 6
            | ((c[7] <= 0.0) as u64) << 7;
        word |= byte << (8 * (k & 7));
    }
    let done = samples.len() - eights.remainder().len();
    for (b, &v) in eights.remainder().iter().enumerate() {
        word |= ((v <= 0.0) as u64) << ((done + b) & 63);
    }
    word
}

/// ORs the 64 bits of `word` into `row` from bit `at` on (bits past the row's end dropped).
#[inline]
fn or_bits(row: &mut [u64], at: usize, word: u64) {
    let (w, shift) = (at / 64, at % 64);
    if let Some(slot) = row.get_mut(w) {
        *slot |= word << shift;
    }
    if shift > 0
        && let Some(slot) = row.get_mut(w + 1)
    {
        *slot |= word >> (64 - shift);
    }
}

/// Sets `count` bits of `row` from bit `at` on.
fn set_ones(row: &mut [u64], at: usize, count: usize) {
    for i in at..at + count {
        if let Some(slot) = row.get_mut(i / 64) {
            *slot |= 1 << (i % 64);
        }
    }
}

impl Occupancy {
    /// Reads `grid.inside` for the `n` voxels from `first`; rows that lie in the domain are
    /// read straight from the samples.
    pub fn read(grid: &VoxelGrid, first: IVec3, n: IVec3) -> Self {
        let n = n.max(IVec3::ZERO);
        let words = (n.x as usize).div_ceil(64);
        let rows = n.y as usize * n.z as usize;
        let mut bits = vec![0u64; words * rows];
        let domain = grid.domain.as_ivec3();
        for z in 0..n.z {
            for y in 0..n.y {
                let row = &mut bits[(y + n.y * z) as usize * words..][..words];
                let start = first + IVec3::new(0, y, z);
                // The part of the row inside the domain along x; beyond it is outside.
                let (x0, x1) = (start.x.max(0), (start.x + n.x).min(domain.x));
                let columns_in = start.z >= 0 && start.z < domain.z && x0 < x1;
                if !columns_in || start.y >= domain.y {
                    continue;
                }
                let offset = (x0 - start.x) as usize;
                if start.y < 0 {
                    // Below the floor: bedrock or nothing.
                    if grid.bedrock {
                        set_ones(row, offset, (x1 - x0) as usize);
                    }
                    continue;
                }
                let (a, b) = (
                    IVec3::new(x0, start.y, start.z),
                    IVec3::new(x1 - 1, start.y, start.z),
                );
                if grid.holds(a.as_uvec3()) && grid.holds(b.as_uvec3()) {
                    let i = grid.index(a.as_uvec3());
                    let samples = &grid.data[i..i + (x1 - x0) as usize];
                    for (w, chunk) in samples.chunks(64).enumerate() {
                        or_bits(row, offset + 64 * w, pack(chunk));
                    }
                } else {
                    // A window's edge inside the domain: what `inside` says (it asserts that
                    // the window holds the voxel).
                    for x in 0..n.x {
                        if grid.inside(start + IVec3::new(x, 0, 0)) {
                            row[x as usize / 64] |= 1 << (x % 64);
                        }
                    }
                }
            }
        }
        Self {
            first,
            n,
            words,
            bits,
        }
    }

    fn row(&self, y: i32, z: i32) -> &[u64] {
        &self.bits[(y + self.n.y * z) as usize * self.words..][..self.words]
    }

    /// Every face of the inside voxels not on the box's border (the border is only read), in
    /// the order z, y, x, then axis x, y, z, each with -1 before +1.
    pub fn faces(&self, mut emit: impl FnMut(Face)) {
        let n = self.n;
        if n.x < 3 || n.y < 3 || n.z < 3 {
            return;
        }
        let words = self.words;
        // Bits 1 ..= n.x - 2 of a row: the voxels whose faces are emitted.
        let interior = |w: usize| {
            let lo = w * 64;
            let mut m = u64::MAX;
            if lo == 0 {
                m &= !1;
            }
            let last = (n.x - 2) as usize;
            if last < lo + 63 {
                m &= if last < lo {
                    0
                } else {
                    u64::MAX >> (63 - (last - lo))
                };
            }
            m
        };
        for z in 1..n.z - 1 {
            for y in 1..n.y - 1 {
                let s = self.row(y, z);
                let (below, above) = (self.row(y - 1, z), self.row(y + 1, z));
                let (back, front) = (self.row(y, z - 1), self.row(y, z + 1));
                for w in 0..words {
                    let here = s[w] & interior(w);
                    if here == 0 {
                        continue;
                    }
                    // Bit x of `left` is voxel x - 1, of `right` voxel x + 1.
                    let left = s[w] << 1 | if w > 0 { s[w - 1] >> 63 } else { 0 };
                    let right = s[w] >> 1 | if w + 1 < words { s[w + 1] << 63 } else { 0 };
                    let open = [
                        here & !left,
                        here & !right,
                        here & !below[w],
                        here & !above[w],
                        here & !back[w],
                        here & !front[w],
                    ];
                    let mut any = open.iter().fold(0, |a, m| a | m);
                    while any != 0 {
                        let b = any.trailing_zeros();
                        any &= any - 1;
                        let voxel = self.first + IVec3::new((w * 64) as i32 + b as i32, y, z);
                        for (f, m) in open.iter().enumerate() {
                            if m >> b & 1 == 1 {
                                emit(Face {
                                    voxel,
                                    axis: f / 2,
                                    sign: if f % 2 == 0 { -1 } else { 1 },
                                });
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::{UVec3, Vec3};

    /// The faces by testing every voxel's six neighbours, in the same order.
    fn faces_one_by_one(grid: &VoxelGrid, first: IVec3, n: IVec3) -> Vec<Face> {
        let mut out = Vec::new();
        for z in 1..n.z - 1 {
            for y in 1..n.y - 1 {
                for x in 1..n.x - 1 {
                    let a = first + IVec3::new(x, y, z);
                    if !grid.inside(a) {
                        continue;
                    }
                    for axis in 0..3 {
                        for sign in [-1, 1] {
                            if !grid.inside(a + IVec3::AXES[axis] * sign) {
                                out.push(Face {
                                    voxel: a,
                                    axis,
                                    sign,
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn faces_by_rows_of_bits_are_the_faces_voxel_by_voxel() {
        // Rows of 1 to 150 voxels (one, two and three words), boxes beyond the domain's faces
        // (with and without bedrock), and a window.
        let c = Vec3::new(70.3, 9.2, 8.7);
        let mut g = VoxelGrid::from_fn(UVec3::new(150, 20, 18), |p| {
            (p - c).length() - 8.0 + (p.x * 0.3).sin() * 3.0
        });
        for bedrock in [false, true] {
            g.bedrock = bedrock;
            for (first, n) in [
                (IVec3::new(-1, -1, -1), IVec3::new(152, 22, 20)),
                (IVec3::new(40, 2, 3), IVec3::new(66, 10, 9)),
                (IVec3::new(68, 0, 0), IVec3::new(3, 10, 9)),
                (IVec3::new(5, -1, 4), IVec3::new(129, 8, 8)),
            ] {
                let mut bits = Vec::new();
                Occupancy::read(&g, first, n).faces(|f| bits.push(f));
                let slow = faces_one_by_one(&g, first, n);
                assert!(!slow.is_empty());
                assert_eq!(bits, slow, "box {first} + {n}, bedrock {bedrock}");
            }
        }
        let w = g.window(IVec3::new(30, 0, 0), IVec3::new(110, 19, 17));
        let (first, n) = (IVec3::new(34, 2, 2), IVec3::new(70, 14, 12));
        let mut bits = Vec::new();
        Occupancy::read(&w, first, n).faces(|f| bits.push(f));
        assert_eq!(bits, faces_one_by_one(&g, first, n));
    }
}
