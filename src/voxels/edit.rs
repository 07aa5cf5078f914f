//! Interactive editing (section 5.3): find the surface under the cursor by marching the ray
//! through the field (steps, then bisection), and change the voxels around it by eq. 5.8:
//! G <- alpha g + (1 - alpha) G with alpha = ss(R, R - T, |p - p0|), where g is a constant
//! material m (add or subtract, 5.3.1) or the scaled 3x3x3 mean (smooth, 5.3.2).

use super::grid::{VoxelGrid, smooth_step};
use super::mesher::Bricks;
use bevy::math::{IVec3, UVec3, Vec3};
use std::collections::HashSet;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// g = -m: material grows.
    Add,
    /// g = +m: material is dug away.
    Subtract,
    /// g = s/27 times the sum over the 3x3x3 neighbourhood.
    Smooth,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brush {
    pub tool: Tool,
    /// R, voxels.
    pub radius: f32,
    /// T, voxels: the width of the transition region inside R.
    pub transition: f32,
    /// m > 0, the magnitude of the material constant.
    pub material: f32,
    /// s in [0, 1] of the smoothing filter.
    pub smooth_scale: f32,
}

/// What one application changed: the voxels of its region before, for undo.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    pub before: VoxelGrid,
}

impl Change {
    pub fn bytes(&self) -> usize {
        self.before.data.len() * 4
    }
}

/// The falloff alpha of eq. 5.8 at distance `d` from the centre (a hard edge when T = 0).
pub fn falloff(brush: &Brush, d: f32) -> f32 {
    let r = brush.radius.max(0.0);
    let t = brush.transition.clamp(0.0, r);
    if t == 0.0 {
        return if d <= r { 1.0 } else { 0.0 };
    }
    smooth_step(r, r - t, d)
}

/// Applies the brush at `centre` (voxel coordinates). Returns the change (for undo) and adds
/// to `dirty` every brick whose mesh reads a voxel whose value changed; `None` when nothing
/// changed.
pub fn apply(
    grid: &mut VoxelGrid,
    bricks: &Bricks,
    centre: Vec3,
    brush: &Brush,
    dirty: &mut HashSet<UVec3>,
) -> Option<Change> {
    debug_assert!(grid.is_whole());
    let r = brush.radius.max(0.0);
    let lo = (centre - Vec3::splat(r)).ceil().as_ivec3().max(IVec3::ZERO);
    let hi = (centre + Vec3::splat(r))
        .floor()
        .as_ivec3()
        .min(grid.domain.as_ivec3() - IVec3::ONE);
    if lo.cmpgt(hi).any() {
        return None;
    }
    let before = grid.window(lo, hi);
    // The smoothing reads one voxel around the region, from the values before this step.
    let source = if brush.tool == Tool::Smooth {
        Some(grid.window(lo - IVec3::ONE, hi + IVec3::ONE))
    } else {
        None
    };
    let top = grid.domain.as_ivec3() - IVec3::ONE;
    let mut changed = false;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let p = IVec3::new(x, y, z);
                let alpha = falloff(brush, p.as_vec3().distance(centre));
                if alpha <= 0.0 {
                    continue;
                }
                let g = match brush.tool {
                    Tool::Add => -brush.material,
                    Tool::Subtract => brush.material,
                    Tool::Smooth => {
                        let src = source.as_ref().expect("made for smoothing");
                        let mut sum = 0.0;
                        for dz in -1..=1 {
                            for dy in -1..=1 {
                                for dx in -1..=1 {
                                    let q = (p + IVec3::new(dx, dy, dz)).clamp(IVec3::ZERO, top);
                                    sum += src.get(q.as_uvec3());
                                }
                            }
                        }
                        brush.smooth_scale / 27.0 * sum
                    }
                };
                let v = p.as_uvec3();
                let old = grid.get(v);
                let new = alpha * g + (1.0 - alpha) * old;
                if new != old {
                    grid.set(v, new);
                    bricks.readers_of(v, dirty);
                    changed = true;
                }
            }
        }
    }
    changed.then_some(Change { before })
}

/// Puts a change's voxels back; adds the bricks that read them to `dirty`.
pub fn revert(grid: &mut VoxelGrid, bricks: &Bricks, change: &Change, dirty: &mut HashSet<UVec3>) {
    let w = &change.before;
    for z in 0..w.dims.z {
        for y in 0..w.dims.y {
            for x in 0..w.dims.x {
                let v = w.origin + UVec3::new(x, y, z);
                let old = w.get(v);
                if grid.get(v) != old {
                    grid.set(v, old);
                    bricks.readers_of(v, dirty);
                }
            }
        }
    }
}

/// Where a ray (voxel coordinates) first meets the surface inside the domain: steps of `step`
/// voxels until the field is <= 0, then bisection between the last two samples.
pub fn ray_march(grid: &VoxelGrid, origin: Vec3, dir: Vec3, step: f32) -> Option<Vec3> {
    let dir = dir.try_normalize()?;
    let (t0, t1) = ray_box(origin, dir, Vec3::ZERO, grid.domain.as_vec3() - Vec3::ONE)?;
    let step = step.max(0.01);
    let mut prev = t0;
    if grid.interpolate(origin + dir * t0) <= 0.0 {
        return Some(origin + dir * t0);
    }
    let mut t = t0;
    while t < t1 {
        t = (t + step).min(t1);
        if grid.interpolate(origin + dir * t) <= 0.0 {
            let (mut a, mut b) = (prev, t);
            for _ in 0..20 {
                let m = 0.5 * (a + b);
                if grid.interpolate(origin + dir * m) <= 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(origin + dir * b);
        }
        prev = t;
    }
    None
}

/// The ray's parameter range inside the box, if it meets it ahead.
fn ray_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> Option<(f32, f32)> {
    let inv = d.recip();
    let a = (lo - o) * inv;
    let b = (hi - o) * inv;
    let t0 = a.min(b).max_element().max(0.0);
    let t1 = a.max(b).min_element();
    (t0 <= t1).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(dims: UVec3, level: f32) -> VoxelGrid {
        VoxelGrid::from_fn(dims, |p| (p.y - level).clamp(-2.0, 2.0))
    }

    #[test]
    fn the_ray_finds_the_ground_to_within_a_hundredth() {
        let g = flat(UVec3::new(40, 20, 40), 7.3);
        let hit = ray_march(
            &g,
            Vec3::new(-10.0, 30.0, -5.0),
            Vec3::new(1.0, -1.0, 0.8),
            0.5,
        )
        .unwrap();
        assert!((hit.y - 7.3).abs() < 0.01, "{hit}");
        assert!(ray_march(&g, Vec3::new(5.0, 30.0, 5.0), Vec3::Y, 0.5).is_none());
        assert!(ray_march(&g, Vec3::new(-5.0, 30.0, 5.0), -Vec3::X, 0.5).is_none());
    }

    #[test]
    fn add_subtract_and_smooth_follow_eq_5_8() {
        let dims = UVec3::new(40, 24, 40);
        let bricks = Bricks::new(dims, 16);
        let mut g = flat(dims, 10.0);
        let centre = Vec3::new(20.0, 10.0, 20.0);
        let brush = Brush {
            tool: Tool::Add,
            radius: 5.0,
            transition: 2.0,
            material: 2.0,
            smooth_scale: 1.0,
        };
        let mut dirty = HashSet::new();
        let before = g.clone();
        apply(&mut g, &bricks, centre, &brush, &mut dirty).unwrap();
        // Full effect inside R - T, a blend in the transition, none beyond R.
        assert_eq!(g.get(UVec3::new(20, 12, 20)), -2.0);
        let v = UVec3::new(24, 12, 20); // d = sqrt(16 + 4) = 4.47
        let a = falloff(&brush, 20f32.sqrt());
        assert!(a > 0.0 && a < 1.0);
        assert!((g.get(v) - (a * -2.0 + (1.0 - a) * before.get(v))).abs() < 1e-6);
        assert_eq!(
            g.get(UVec3::new(26, 12, 20)),
            before.get(UVec3::new(26, 12, 20))
        );
        let sub = Brush {
            tool: Tool::Subtract,
            ..brush
        };
        apply(&mut g, &bricks, centre, &sub, &mut dirty).unwrap();
        assert_eq!(g.get(UVec3::new(20, 8, 20)), 2.0);
        // Smoothing a linear ramp leaves it alone (the mean of a linear function is its centre
        // value); the step at a clamp is rounded.
        let mut ramp = VoxelGrid::from_fn(dims, |p| p.y - 10.0);
        let orig = ramp.clone();
        let smooth = Brush {
            tool: Tool::Smooth,
            ..brush
        };
        apply(&mut ramp, &bricks, centre, &smooth, &mut dirty);
        for (a, b) in ramp.data.iter().zip(&orig.data) {
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn an_edit_changes_nothing_outside_its_sphere_and_dirties_exactly_the_readers() {
        let dims = UVec3::new(100, 40, 70);
        let bricks = Bricks::new(dims, 32);
        for (centre, r) in [
            (Vec3::new(31.6, 18.2, 33.0), 8.0),
            (Vec3::new(64.2, 20.5, 10.0), 4.0),
            (Vec3::new(2.0, 18.0, 69.0), 6.0),
        ] {
            let mut g = flat(dims, 18.0);
            let before = g.clone();
            let brush = Brush {
                tool: Tool::Subtract,
                radius: r,
                transition: 2.0,
                material: 2.0,
                smooth_scale: 1.0,
            };
            let mut dirty = HashSet::new();
            let change = apply(&mut g, &bricks, centre, &brush, &mut dirty).unwrap();
            let mut changed = Vec::new();
            for z in 0..dims.z {
                for y in 0..dims.y {
                    for x in 0..dims.x {
                        let v = UVec3::new(x, y, z);
                        if g.get(v) != before.get(v) {
                            assert!(
                                v.as_vec3().distance(centre) < r,
                                "voxel {v} changed, {r} from {centre}"
                            );
                            changed.push(v);
                        }
                    }
                }
            }
            assert!(!changed.is_empty());
            let readers: HashSet<UVec3> = bricks
                .all()
                .filter(|&b| {
                    let (lo, hi) = bricks.reads(b);
                    changed
                        .iter()
                        .any(|v| v.as_ivec3().cmpge(lo).all() && v.as_ivec3().cmple(hi).all())
                })
                .collect();
            assert_eq!(dirty, readers);
            // Every brick whose mesh changed is dirty.
            for b in bricks.all() {
                if bricks.mesh(&g, b) != bricks.mesh(&before, b) {
                    assert!(dirty.contains(&b), "brick {b} changed but is not dirty");
                }
            }
            let mut undo_dirty = HashSet::new();
            revert(&mut g, &bricks, &change, &mut undo_dirty);
            assert_eq!(g, before);
            assert_eq!(undo_dirty, dirty);
        }
    }
}
