//! The voxel grid as a sampled scalar field (section 5.1): values at integer grid points,
//! negative inside, positive outside; trilinear interpolation and central-difference
//! gradients, both clamped to the domain the way the book's `interpolate` is.
//!
//! A grid can also be a window onto a larger domain (`origin` > 0, `dims` < `domain`): the
//! mesher works on such copies off the main thread, and every sample is addressed in the
//! domain's coordinates, so a window gives exactly the numbers the whole grid gives.

use bevy::math::{IVec3, UVec3, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub struct VoxelGrid {
    /// Size of the whole domain, in voxels.
    pub domain: UVec3,
    /// First voxel held here, in domain coordinates.
    pub origin: UVec3,
    /// Voxels held here.
    pub dims: UVec3,
    /// `dims.x * dims.y * dims.z` values, x fastest, then y (up), then z.
    pub data: Vec<f32>,
    /// Below the floor is solid rock rather than empty space (terrains).
    pub bedrock: bool,
}

impl VoxelGrid {
    /// A whole domain filled with `value`.
    pub fn filled(dims: UVec3, value: f32) -> Self {
        Self {
            domain: dims,
            origin: UVec3::ZERO,
            dims,
            data: vec![value; voxel_count(dims)],
            bedrock: false,
        }
    }

    /// A whole domain sampled from `f` at every grid point.
    pub fn from_fn(dims: UVec3, f: impl Fn(Vec3) -> f32) -> Self {
        let mut g = Self::filled(dims, 0.0);
        for z in 0..dims.z {
            for y in 0..dims.y {
                for x in 0..dims.x {
                    let i = g.index(UVec3::new(x, y, z));
                    g.data[i] = f(Vec3::new(x as f32, y as f32, z as f32));
                }
            }
        }
        g
    }

    pub fn is_whole(&self) -> bool {
        self.origin == UVec3::ZERO && self.dims == self.domain
    }

    /// Index of a domain voxel held here.
    #[inline(always)]
    pub fn index(&self, p: UVec3) -> usize {
        debug_assert!(
            self.holds(p),
            "voxel {p} outside the window {}+{}",
            self.origin,
            self.dims
        );
        let l = p - self.origin;
        (l.x + self.dims.x * (l.y + self.dims.y * l.z)) as usize
    }

    #[inline(always)]
    pub fn holds(&self, p: UVec3) -> bool {
        p.cmpge(self.origin).all() && p.cmplt(self.origin + self.dims).all()
    }

    #[inline(always)]
    pub fn in_domain(&self, p: IVec3) -> bool {
        p.cmpge(IVec3::ZERO).all() && p.cmplt(self.domain.as_ivec3()).all()
    }

    #[inline(always)]
    pub fn get(&self, p: UVec3) -> f32 {
        self.data[self.index(p)]
    }

    #[inline]
    pub fn set(&mut self, p: UVec3, v: f32) {
        let i = self.index(p);
        self.data[i] = v;
    }

    /// Is the voxel inside (value <= 0)? Beyond the domain is outside, so the surface closes
    /// at its faces; with `bedrock`, below the floor is inside instead, so caves that reach
    /// the floor get a floor and the terrain has no bottom face.
    #[inline(always)]
    pub fn inside(&self, p: IVec3) -> bool {
        if self.in_domain(p) {
            return self.get(p.as_uvec3()) <= 0.0;
        }
        self.bedrock
            && p.y < 0
            && p.x >= 0
            && p.z >= 0
            && p.x < self.domain.x as i32
            && p.z < self.domain.z as i32
    }

    /// Trilinear interpolation at a point in domain coordinates, projected into the domain
    /// first (to `dims - (1 + 1e-6)` at the top, so the eight corners exist).
    pub fn interpolate(&self, p: Vec3) -> f32 {
        let (a0, a1, d, _) = self.cell(p);
        let x00 = a0.x * d[0] + a1.x * d[1];
        let x10 = a0.x * d[2] + a1.x * d[3];
        let x01 = a0.x * d[4] + a1.x * d[5];
        let x11 = a0.x * d[6] + a1.x * d[7];
        let y0 = a0.y * x00 + a1.y * x10;
        let y1 = a0.y * x01 + a1.y * x11;
        a0.z * y0 + a1.z * y1
    }

    /// The trilinear cell holding `p`: [`Self::interpolate`]'s value there and the exact
    /// gradient of that interpolant (zero along an axis where `p` lies beyond the domain, since
    /// `interpolate` is constant there). Eight samples, where [`Self::gradient`]'s central
    /// differences read 32.
    #[inline]
    pub fn cell_field(&self, p: Vec3) -> (f32, Vec3) {
        let (a0, a1, d, free) = self.cell(p);
        let [d000, d100, d010, d110, d001, d101, d011, d111] = d;
        let x00 = a0.x * d000 + a1.x * d100;
        let x10 = a0.x * d010 + a1.x * d110;
        let x01 = a0.x * d001 + a1.x * d101;
        let x11 = a0.x * d011 + a1.x * d111;
        let y0 = a0.y * x00 + a1.y * x10;
        let y1 = a0.y * x01 + a1.y * x11;
        let value = a0.z * y0 + a1.z * y1;
        let ex0 = a0.y * (d100 - d000) + a1.y * (d110 - d010);
        let ex1 = a0.y * (d101 - d001) + a1.y * (d111 - d011);
        let g = Vec3::new(
            a0.z * ex0 + a1.z * ex1,
            a0.z * (x10 - x00) + a1.z * (x11 - x01),
            y1 - y0,
        );
        (value, Vec3::select(free, g, Vec3::ZERO))
    }

    /// The cell of `p` once projected into the domain: the weights `1 - a` and `a`, the eight
    /// samples (x fastest, then y, then z; repeated along an axis one voxel thick), and which
    /// axes `p` was inside the domain along.
    #[inline(always)]
    fn cell(&self, p: Vec3) -> (Vec3, Vec3, [f32; 8], bevy::math::BVec3) {
        let top = (self.domain.as_vec3() - Vec3::splat(1.0 + 1e-6)).max(Vec3::ZERO);
        let q = p.max(Vec3::ZERO).min(top);
        let free = p.cmpge(Vec3::ZERO) & p.cmple(top);
        // q >= 0 here, so truncation is the floor.
        let po = q.as_uvec3();
        let a1 = q - po.as_vec3();
        // The cell's eight values from one index and three strides (0 along an axis one voxel
        // thick).
        let hi = (po + UVec3::ONE).min(self.domain - UVec3::ONE);
        debug_assert!(
            self.holds(po) && self.holds(hi),
            "cell {po} outside the window {}+{}",
            self.origin,
            self.dims
        );
        let i = self.index(po);
        let sx = (hi.x - po.x) as usize;
        let sy = (hi.y - po.y) as usize * self.dims.x as usize;
        let sz = (hi.z - po.z) as usize * self.dims.x as usize * self.dims.y as usize;
        let d = &self.data[i..=i + sx + sy + sz];
        let samples = [
            d[0],
            d[sx],
            d[sy],
            d[sx + sy],
            d[sz],
            d[sx + sz],
            d[sy + sz],
            d[sx + sy + sz],
        ];
        (Vec3::ONE - a1, a1, samples, free)
    }

    /// [`Self::cell_field`] at corner `c`'s centre `c - 0.5`, where the cell (voxels `c - 1` to
    /// `c`) lies in the domain and this grid: the mean of the eight samples and of the four edge
    /// differences along each axis. `None` at the domain's faces and a window's.
    #[inline]
    pub fn corner_field(&self, c: UVec3) -> Option<(f32, Vec3)> {
        if c.cmpeq(UVec3::ZERO).any()
            || c.cmpge(self.domain).any()
            || c.cmple(self.origin).any()
            || c.cmpge(self.origin + self.dims).any()
        {
            return None;
        }
        let l = c - UVec3::ONE - self.origin;
        let (sy, sz) = (
            self.dims.x as usize,
            self.dims.x as usize * self.dims.y as usize,
        );
        let i = l.x as usize + sy * l.y as usize + sz * l.z as usize;
        let d = &self.data[i..i + sz + sy + 2];
        let (d000, d100, d010, d110) = (d[0], d[1], d[sy], d[sy + 1]);
        let (d001, d101, d011, d111) = (d[sz], d[sz + 1], d[sz + sy], d[sz + sy + 1]);
        let (x0, x1) = (d000 + d010 + d001 + d011, d100 + d110 + d101 + d111);
        let (y0, y1) = (d000 + d100 + d001 + d101, d010 + d110 + d011 + d111);
        let (z0, z1) = (d000 + d100 + d010 + d110, d001 + d101 + d011 + d111);
        Some((
            0.125 * (x0 + x1),
            0.25 * Vec3::new(x1 - x0, y1 - y0, z1 - z0),
        ))
    }

    /// The gradient by central differences of the interpolated field, one voxel each way (the
    /// book's `grad`).
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let f = |d: Vec3| self.interpolate(p + d) - self.interpolate(p - d);
        0.5 * Vec3::new(f(Vec3::X), f(Vec3::Y), f(Vec3::Z))
    }

    /// A copy of the voxels in `[lo, hi]` (inclusive, clamped to the domain), addressed in
    /// domain coordinates.
    pub fn window(&self, lo: IVec3, hi: IVec3) -> VoxelGrid {
        let lo = lo.max(IVec3::ZERO).as_uvec3();
        let hi = hi.min(self.domain.as_ivec3() - IVec3::ONE).as_uvec3();
        let dims = hi + UVec3::ONE - lo;
        let mut data = Vec::with_capacity(voxel_count(dims));
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                let start = self.index(UVec3::new(lo.x, y, z));
                data.extend_from_slice(&self.data[start..start + dims.x as usize]);
            }
        }
        VoxelGrid {
            domain: self.domain,
            origin: lo,
            dims,
            data,
            bedrock: self.bedrock,
        }
    }
}

/// The top surface seen from above, every `step` voxels in x and z: `n` x `n` heights in voxel
/// units (n = the shorter side / step), each where the first column crossing from outside to
/// inside lies (linear between the two samples), or `floor` where the column is empty. Column
/// (i, j) is at voxel (i * step, j * step); row-major in z.
pub fn top_surface(grid: &VoxelGrid, step: u32, floor: f32) -> (u32, Vec<f32>) {
    let step = step.max(1);
    let d = grid.domain;
    if !grid.is_whole() || d.y == 0 {
        return (0, Vec::new());
    }
    let n = d.x.min(d.z) / step;
    let mut out = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i * step, j * step);
            let mut h = floor;
            let mut above = f32::INFINITY;
            for y in (0..d.y).rev() {
                let v = grid.get(UVec3::new(x, y, z));
                if v <= 0.0 {
                    // Between y (inside, v) and y + 1 (outside, above) the field crosses 0.
                    h = if above.is_finite() && above > v {
                        y as f32 + v / (v - above)
                    } else {
                        y as f32
                    };
                    break;
                }
                above = v;
            }
            out.push(h);
        }
    }
    (n, out)
}

pub fn voxel_count(dims: UVec3) -> usize {
    // Saturating: dimensions read from a file may be anything, and their product must not
    // wrap past a size check.
    (dims.x as usize)
        .saturating_mul(dims.y as usize)
        .saturating_mul(dims.z as usize)
}

/// The smooth step of eq. 5.7, with the range test of the book's pseudocode. `a == b` is the
/// limit of an increasing step: 1 from `a` on.
pub fn smooth_step(a: f32, b: f32, x: f32) -> f32 {
    let d = b - a;
    if d == 0.0 {
        return if x >= a { 1.0 } else { 0.0 };
    }
    let t = (x - a) / d;
    if t < 0.0 {
        0.0
    } else if t > 1.0 {
        1.0
    } else {
        t * t * (3.0 - 2.0 * t)
    }
}

/// Pushes a point onto the zero isosurface by eq. 5.10: two iterations, each move at most one
/// voxel (the book's `push_to_surface`).
pub fn push_to_surface(grid: &VoxelGrid, p: Vec3) -> Vec3 {
    push_with_gradient(grid, p).0
}

/// [`push_to_surface`], also returning the gradient of the last iteration and the length of
/// its move: when that move is small the gradient serves as the normal at the result.
pub fn push_with_gradient(grid: &VoxelGrid, p: Vec3) -> (Vec3, Vec3, f32) {
    push_by(p, |q| grid.value_and_gradient(q))
}

/// [`push_with_gradient`] with the field's value and gradient from `field`.
#[inline]
pub fn push_by(p: Vec3, field: impl Fn(Vec3) -> (f32, Vec3)) -> (Vec3, Vec3, f32) {
    push_from(p, field(p), field)
}

/// [`push_by`] where the field at the start, `first`, is known.
#[inline]
pub fn push_from(
    mut p: Vec3,
    first: (f32, Vec3),
    field: impl Fn(Vec3) -> (f32, Vec3),
) -> (Vec3, Vec3, f32) {
    const MAX_DIST: f32 = 1.0;
    let mut g = Vec3::ZERO;
    let mut moved = 0.0;
    for i in 0..2 {
        let value;
        (value, g) = if i == 0 { first } else { field(p) };
        let sl = g.length_squared();
        if sl < 1e-12 {
            moved = 0.0;
            break;
        }
        // The move is g value / |g|^2, its length |value| / |g|: one square root and one
        // division, independent of each other, and a second division only for a capped move.
        let t = value / sl;
        let norm = sl.sqrt();
        let len = t.abs() * norm;
        moved = len.min(MAX_DIST);
        p -= if len > MAX_DIST {
            g * (MAX_DIST.copysign(t) / norm)
        } else {
            g * t
        };
    }
    (p, g, moved)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_top_surface_of_a_slab_is_where_the_field_crosses_zero() {
        // Inside below y = 5.25 (v = y - 5.25), an empty column where x >= 6.
        let g = VoxelGrid::from_fn(UVec3::new(8, 10, 8), |p| {
            if p.x >= 6.0 { 1.0 } else { p.y - 5.25 }
        });
        let (n, h) = top_surface(&g, 2, -1.0);
        assert_eq!(n, 4);
        for j in 0..4 {
            for i in 0..3 {
                assert!(
                    (h[j * 4 + i] - 5.25).abs() < 1e-5,
                    "{i},{j}: {}",
                    h[j * 4 + i]
                );
            }
            assert_eq!(h[j * 4 + 3], -1.0);
        }
    }

    use super::*;

    fn ramp() -> VoxelGrid {
        // f = x + 2y + 3z: trilinear interpolation reproduces it exactly.
        VoxelGrid::from_fn(UVec3::new(5, 6, 7), |p| p.x + 2.0 * p.y + 3.0 * p.z)
    }

    #[test]
    fn the_cell_gradient_is_the_derivative_of_the_interpolation() {
        let g = VoxelGrid::from_fn(UVec3::new(9, 7, 8), |p| {
            (p.x * 0.7).sin() * 3.0 + p.y * p.z * 0.2 - (p.z * 1.3).cos()
        });
        let mut worst = 0.0f32;
        for k in 0..2000 {
            let t = k as f32;
            // Inside cells, away from their faces (where the gradient jumps), and beyond the
            // domain along some axes.
            let p = Vec3::new(
                (t * 0.37).fract() * 10.0 - 1.0,
                (t * 0.61).fract() * 8.0 - 0.5,
                (t * 0.83).fract() * 9.0 - 0.5,
            );
            let f = p.fract();
            if f.min_element() < 0.01 || f.max_element() > 0.99 {
                continue;
            }
            let (v, grad) = g.cell_field(p);
            assert!((v - g.interpolate(p)).abs() < 1e-5);
            let h = 1e-3;
            for a in 0..3 {
                let e = Vec3::AXES[a] * h;
                let num = (g.interpolate(p + e) - g.interpolate(p - e)) / (2.0 * h);
                worst = worst.max((num - grad[a]).abs());
            }
        }
        assert!(worst < 2e-2, "{worst}");
        // At a corner's centre, the shortcut gives the same.
        for c in [
            UVec3::new(1, 1, 1),
            UVec3::new(4, 3, 5),
            UVec3::new(8, 6, 7),
        ] {
            let (v, gr) = g.corner_field(c).unwrap();
            let (w, h) = g.cell_field(c.as_vec3() - Vec3::splat(0.5));
            assert!((v - w).abs() < 1e-5 && gr.distance(h) < 1e-5, "{c}");
        }
        assert!(g.corner_field(UVec3::new(0, 3, 3)).is_none());
        assert!(g.corner_field(UVec3::new(9, 3, 3)).is_none());
        let w = g.window(IVec3::new(2, 0, 0), IVec3::new(8, 6, 7));
        assert!(w.corner_field(UVec3::new(2, 3, 3)).is_none());
        assert_eq!(
            w.corner_field(UVec3::new(3, 3, 3)),
            g.corner_field(UVec3::new(3, 3, 3))
        );
        // A linear field: the cell gradient is its slope wherever the point is in the domain.
        let r = ramp();
        assert!(
            r.cell_field(Vec3::new(1.3, 2.6, 3.9))
                .1
                .distance(Vec3::new(1.0, 2.0, 3.0))
                < 1e-4
        );
        // Beyond the domain in x: no slope along x.
        assert_eq!(r.cell_field(Vec3::new(-2.0, 2.6, 3.9)).1.x, 0.0);
    }

    #[test]
    fn interpolation_is_exact_for_a_linear_field_and_clamped_outside() {
        let g = ramp();
        let p = Vec3::new(1.25, 2.5, 3.75);
        assert!((g.interpolate(p) - (1.25 + 5.0 + 11.25)).abs() < 1e-4);
        // Outside: projected into the domain.
        assert!((g.interpolate(Vec3::new(-3.0, 0.0, 0.0)) - 0.0).abs() < 1e-4);
        let top = g.interpolate(Vec3::new(100.0, 100.0, 100.0));
        assert!((top - (4.0 + 10.0 + 18.0)).abs() < 1e-3, "{top}");
        assert_eq!(
            g.gradient(Vec3::new(2.0, 2.0, 3.0)),
            Vec3::new(1.0, 2.0, 3.0)
        );
    }

    #[test]
    fn a_window_samples_like_the_whole() {
        let g = VoxelGrid::from_fn(UVec3::new(9, 8, 7), |p| (p.x * 0.7).sin() + p.y * p.z * 0.1);
        let w = g.window(IVec3::new(2, 1, 1), IVec3::new(7, 6, 5));
        assert_eq!(w.origin, UVec3::new(2, 1, 1));
        for p in [Vec3::new(3.3, 2.2, 2.9), Vec3::new(5.9, 4.1, 3.5)] {
            assert_eq!(w.interpolate(p), g.interpolate(p));
            assert_eq!(w.gradient(p), g.gradient(p));
        }
    }

    #[test]
    fn smooth_step_matches_eq_5_7() {
        assert_eq!(smooth_step(0.0, 1.0, -1.0), 0.0);
        assert_eq!(smooth_step(0.0, 1.0, 2.0), 1.0);
        assert!((smooth_step(0.0, 1.0, 0.25) - (3.0 * 0.0625 - 2.0 * 0.015625)).abs() < 1e-6);
        // Reversed ends, as the edit uses them: 1 inside R - T, 0 beyond R.
        assert_eq!(smooth_step(8.0, 6.0, 5.0), 1.0);
        assert_eq!(smooth_step(8.0, 6.0, 9.0), 0.0);
        assert_eq!(smooth_step(8.0, 6.0, 7.0), 0.5);
        assert_eq!(smooth_step(8.0, 8.0, 7.9), 0.0);
    }

    #[test]
    fn pushing_lands_on_a_sphere() {
        let c = Vec3::splat(10.0);
        let g = VoxelGrid::from_fn(UVec3::splat(21), |p| p.distance(c) - 6.0);
        let p = push_to_surface(&g, Vec3::new(10.5, 15.5, 11.5));
        // On the interpolated field's zero set, which is within trilinear interpolation's
        // error (about h^2 / 8r) of the true sphere.
        assert!(g.interpolate(p).abs() < 1e-3, "{}", g.interpolate(p));
        assert!((p.distance(c) - 6.0).abs() < 0.05, "{}", p.distance(c));
    }
}
