//! The interpolated field and its gradient at one point, in one pass.
//!
//! [`VoxelGrid::gradient`] is the book's central difference of the interpolated field, one
//! voxel each way: six trilinear interpolations, plus a seventh for the value. A point moved by
//! one voxel has the same trilinear weights in the next cell, so each gradient component is the
//! trilinear interpolation, with the point's own weights, of the per-voxel central differences.
//! Value and gradient together then read the 32 samples of the 4 x 4 x 4 block around the cell
//! (its eight corners are not needed) and share the weights.
//!
//! The clamping of [`VoxelGrid::interpolate`] (a point is first moved into the domain) is the
//! same as reading the samples with their indices clamped to the domain, since linear
//! interpolation between equal samples is constant: so the block's indices are clamped and the
//! one pass holds at the domain's faces too. The numbers equal the seven interpolations' up to
//! the order of floating-point additions (and `interpolate`'s 1e-6 voxel inset at the top).

use super::grid::VoxelGrid;
use bevy::math::Vec3;

impl VoxelGrid {
    /// The interpolated value and its central-difference gradient at `p` (domain coordinates):
    /// `(self.interpolate(p), self.gradient(p))` in one pass where this grid holds the point's
    /// block (always for a whole grid), by the seven interpolations otherwise.
    #[inline]
    pub fn value_and_gradient(&self, p: Vec3) -> (f32, Vec3) {
        if !p.is_finite() {
            return (self.interpolate(p), self.gradient(p));
        }
        // The floor without a call into libm (x86-64's baseline has no rounding instruction).
        let cell = p.as_ivec3().as_vec3();
        let cell = cell - Vec3::select(cell.cmpgt(p), Vec3::ONE, Vec3::ZERO);
        let (a1, a0) = (p - cell, Vec3::ONE - (p - cell));
        let (sy, sz) = (
            self.dims.x as usize,
            self.dims.x as usize * self.dims.y as usize,
        );
        // Most points: the block lies inside the grid and the domain, no index is clamped.
        let first = cell - Vec3::ONE;
        let last = cell + Vec3::splat(2.0);
        if first.cmpge(self.origin.as_vec3()).all()
            && last.cmplt((self.origin + self.dims).as_vec3()).all()
        {
            let l = first.as_uvec3() - self.origin;
            let base = l.x as usize + sy * l.y as usize + sz * l.z as usize;
            let lines = Interior { base, sy, sz };
            return Block::new(&self.data, lines, a0, a1).value_and_gradient();
        }
        match Clamped::around(self, cell) {
            Some(lines) => Block::new(&self.data, lines, a0, a1).value_and_gradient(),
            None => (self.interpolate(p), self.gradient(p)),
        }
    }
}

/// The block's x-lines: the four samples at block x = 0..4 of row (y, z) (block index 1 and 2
/// along an axis are the cell's own voxels, 0 and 3 its neighbours).
trait Lines {
    fn line(&self, data: &[f32], y: usize, z: usize) -> [f32; 4];
}

/// A block wholly inside: its first sample and the strides; a line is four samples in a row.
struct Interior {
    base: usize,
    sy: usize,
    sz: usize,
}

impl Lines for Interior {
    #[inline(always)]
    fn line(&self, data: &[f32], y: usize, z: usize) -> [f32; 4] {
        // Wrapping: these are in-bounds indices whenever the block is inside (checked by the
        // caller), and the slice below is bounds-checked whatever they are.
        let start = self
            .base
            .wrapping_add(y.wrapping_mul(self.sy))
            .wrapping_add(z.wrapping_mul(self.sz));
        match data.get(start..start.wrapping_add(4)) {
            Some(&[a, b, c, d]) => [a, b, c, d],
            _ => [f32::NAN; 4],
        }
    }
}

/// A block at the domain's faces: offsets along each axis with the indices clamped.
struct Clamped {
    offsets: [[usize; 4]; 3],
}

impl Clamped {
    /// `None` where a clamped index falls outside this grid (a window's edge inside the
    /// domain).
    fn around(grid: &VoxelGrid, cell: Vec3) -> Option<Self> {
        let strides = [
            1,
            grid.dims.x as usize,
            grid.dims.x as usize * grid.dims.y as usize,
        ];
        let mut offsets = [[0usize; 4]; 3];
        for k in 0..3 {
            // Far beyond the domain every index clamps to the same face.
            let c = cell[k].clamp(-4.0, grid.domain[k] as f32 + 4.0) as i64;
            let top = grid.domain[k] as i64 - 1;
            let (origin, dims) = (grid.origin[k] as i64, grid.dims[k] as i64);
            for (t, slot) in offsets[k].iter_mut().enumerate() {
                let local = (c - 1 + t as i64).clamp(0, top.max(0)) - origin;
                if !(0..dims).contains(&local) {
                    return None;
                }
                *slot = local as usize * strides[k];
            }
        }
        Some(Self { offsets })
    }
}

impl Lines for Clamped {
    #[inline(always)]
    fn line(&self, data: &[f32], y: usize, z: usize) -> [f32; 4] {
        let row = self.offsets[1][y] + self.offsets[2][z];
        let at = |x: usize| data.get(row + self.offsets[0][x]).copied();
        match (at(0), at(1), at(2), at(3)) {
            (Some(a), Some(b), Some(c), Some(d)) => [a, b, c, d],
            _ => [f32::NAN; 4],
        }
    }
}

/// The 4 x 4 x 4 samples around the cell holding a point, and the point's weights.
struct Block<'g, L> {
    data: &'g [f32],
    lines: L,
    a0: Vec3,
    a1: Vec3,
}

impl<'g, L: Lines> Block<'g, L> {
    #[inline(always)]
    fn new(data: &'g [f32], lines: L, a0: Vec3, a1: Vec3) -> Self {
        Self {
            data,
            lines,
            a0,
            a1,
        }
    }

    #[inline(always)]
    fn line(&self, y: usize, z: usize) -> [f32; 4] {
        self.lines.line(self.data, y, z)
    }

    /// A line interpolated along x between block x 1 and 2 (the cell).
    #[inline(always)]
    fn mid(&self, l: [f32; 4]) -> f32 {
        self.a0.x * l[1] + self.a1.x * l[2]
    }

    /// The same shifted one voxel up in x minus one voxel down (d/dx, times two).
    #[inline(always)]
    fn dx(&self, l: [f32; 4]) -> f32 {
        self.a0.x * (l[2] - l[0]) + self.a1.x * (l[3] - l[1])
    }

    #[inline(always)]
    fn value_and_gradient(&self) -> (f32, Vec3) {
        let (a0, a1) = (self.a0, self.a1);
        // The cell's four lines (y, z in 1..=2), named by y then z.
        let (l11, l21, l12, l22) = (
            self.line(1, 1),
            self.line(2, 1),
            self.line(1, 2),
            self.line(2, 2),
        );
        let (m11, m21, m12, m22) = (self.mid(l11), self.mid(l21), self.mid(l12), self.mid(l22));
        let value = a0.z * (a0.y * m11 + a1.y * m21) + a1.z * (a0.y * m12 + a1.y * m22);
        let gx = a0.z * (a0.y * self.dx(l11) + a1.y * self.dx(l21))
            + a1.z * (a0.y * self.dx(l12) + a1.y * self.dx(l22));
        // d/dy: the lines at y + 1 minus those at y - 1, in each of the cell's z slices.
        let (m01, m31) = (self.mid(self.line(0, 1)), self.mid(self.line(3, 1)));
        let (m02, m32) = (self.mid(self.line(0, 2)), self.mid(self.line(3, 2)));
        let gy = a0.z * (a0.y * (m21 - m01) + a1.y * (m31 - m11))
            + a1.z * (a0.y * (m22 - m02) + a1.y * (m32 - m12));
        // d/dz: the same across z, in each of the cell's y rows.
        let (m10, m13) = (self.mid(self.line(1, 0)), self.mid(self.line(1, 3)));
        let (m20, m23) = (self.mid(self.line(2, 0)), self.mid(self.line(2, 3)));
        let gz = a0.y * (a0.z * (m12 - m10) + a1.z * (m13 - m11))
            + a1.y * (a0.z * (m22 - m20) + a1.z * (m23 - m21));
        (value, 0.5 * Vec3::new(gx, gy, gz))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::{IVec3, UVec3};

    fn field() -> VoxelGrid {
        VoxelGrid::from_fn(UVec3::new(12, 9, 10), |p| {
            (p.x * 0.7).sin() * 3.0 + p.y * p.z * 0.1 - (p.z * 0.45).cos() * p.x * 0.2
        })
    }

    #[test]
    fn one_pass_agrees_with_seven_interpolations_everywhere() {
        let g = field();
        let w = g.window(IVec3::new(2, 1, 3), IVec3::new(10, 7, 9));
        let (mut fast, mut interior) = (0, 0);
        for i in 0..4000 {
            // Points over the whole domain and a little beyond: blocks inside and clamped.
            let t = i as f32;
            let p = Vec3::new(
                (t * 0.6180339).fract() * 13.0 - 0.5,
                (t * 0.4142135).fract() * 10.0 - 0.5,
                (t * 0.7320508).fract() * 11.0 - 0.5,
            );
            let (v, gr) = g.value_and_gradient(p);
            assert!((v - g.interpolate(p)).abs() < 1e-4, "value at {p}");
            assert!(
                (gr - g.gradient(p)).abs().max_element() < 1e-4,
                "gradient at {p}: {gr} against {}",
                g.gradient(p)
            );
            fast += Clamped::around(&g, p.floor()).is_some() as u32;
            let cell = p.floor();
            interior += (cell.cmpge(Vec3::ONE).all()
                && (cell + 2.0).cmplt(g.domain.as_vec3()).all()) as u32;
            // A window gives the whole grid's numbers where it holds the block.
            if Clamped::around(&w, p.floor()).is_some() {
                let (wv, wg) = w.value_and_gradient(p);
                assert!((wv - v).abs() < 1e-5 && (wg - gr).abs().max_element() < 1e-5);
            }
        }
        assert_eq!(fast, 4000, "the one-pass path ran {fast} times");
        assert!((1000..3000).contains(&interior), "{interior} blocks inside");
        assert!(Clamped::around(&w, Vec3::new(1.0, 4.0, 5.0)).is_none());
    }
}
