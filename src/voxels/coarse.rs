//! Level of detail for the voxel meshes: a brick meshed from every `step`-th voxel of the
//! field (`voxels.lod`), for a quarter (step 2) or a sixteenth (step 4) of the triangles.
//!
//! The coarse field is the fine one point-sampled: coarse voxel `c` holds fine voxel `c *
//! step`, over a coarse domain whose last voxel is the last fine voxel on a multiple of
//! `step`. Brick `b` of `size` fine voxels is coarse brick `b` of `size / step` coarse voxels,
//! so bricks keep their indices; they are meshed by the same surface nets on the coarse
//! samples and scaled back to fine voxel units. Neighbouring coarse bricks read the same
//! samples, so they still meet without cracks.

use super::grid::VoxelGrid;
use bevy::math::{IVec3, UVec3};

/// The coarse domain of a fine one at `step`.
pub fn coarse_domain(domain: UVec3, step: u32) -> UVec3 {
    (domain.max(UVec3::ONE) - UVec3::ONE) / step.max(1) + UVec3::ONE
}

/// The coarse voxels `[lo, hi]` (inclusive, coarse coordinates, clamped to the coarse domain)
/// sampled from `fine`, which must hold the fine voxels at `lo * step ..= hi * step`.
pub fn sample(fine: &VoxelGrid, step: u32, lo: IVec3, hi: IVec3) -> VoxelGrid {
    let step = step.max(1);
    let domain = coarse_domain(fine.domain, step);
    let lo = lo.max(IVec3::ZERO).as_uvec3();
    let hi = hi
        .min(domain.as_ivec3() - IVec3::ONE)
        .max(lo.as_ivec3())
        .as_uvec3();
    let dims = hi + UVec3::ONE - lo;
    let mut data = Vec::with_capacity(super::grid::voxel_count(dims));
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                data.push(fine.get(UVec3::new(x, y, z) * step));
            }
        }
    }
    VoxelGrid {
        domain,
        origin: lo,
        dims,
        data,
        bedrock: fine.bedrock,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec3;

    #[test]
    fn coarse_voxels_are_the_fine_ones_on_multiples_of_the_step() {
        let fine = VoxelGrid::from_fn(UVec3::new(33, 9, 20), |p| p.x + 100.0 * p.y - 7.0 * p.z);
        assert_eq!(coarse_domain(fine.domain, 2), UVec3::new(17, 5, 10));
        assert_eq!(coarse_domain(fine.domain, 4), UVec3::new(9, 3, 5));
        let c = sample(&fine, 2, IVec3::splat(-3), IVec3::splat(100));
        assert!(c.is_whole());
        for (x, y, z) in [(0, 0, 0), (16, 4, 9), (5, 2, 3)] {
            let v = UVec3::new(x, y, z);
            assert_eq!(c.get(v), fine.get(v * 2));
        }
        // A window of the coarse grid, from a window of the fine one.
        let fw = fine.window(IVec3::new(4, 0, 2), IVec3::new(20, 8, 12));
        let cw = sample(&fw, 2, IVec3::new(2, 0, 1), IVec3::new(10, 4, 6));
        assert_eq!(cw.origin, UVec3::new(2, 0, 1));
        assert_eq!(cw.get(UVec3::new(7, 3, 5)), c.get(UVec3::new(7, 3, 5)));
        assert_eq!(
            cw.interpolate(Vec3::new(7.5, 2.25, 4.5)),
            c.interpolate(Vec3::new(7.5, 2.25, 4.5))
        );
    }
}
