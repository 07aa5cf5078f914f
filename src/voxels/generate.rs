//! The cave terrain of section 5.2: a height field from a Gaussian plus turbulence scaled by a
//! Gaussian (eq. 5.2), made volumetric as f = y - h (eq. 5.3; the book's z is our y, up),
//! clamped at +-c (5.4), with caves from k2 |N(s1 p)| added (5.5) and sampled at every voxel
//! (5.6). Generated in z slabs on all cores (section 5.2.1).

use super::grid::{VoxelGrid, voxel_count};
use bevy::math::{UVec3, Vec3};
use noise::{NoiseFn, Perlin};
use std::sync::atomic::{AtomicU32, Ordering};

#[derive(Clone, Debug, PartialEq)]
pub struct CaveSettings {
    pub dims: UVec3,
    /// Ground level h0 added to eq. 5.2 (voxels), so that the plain around the hill lies above
    /// the grid's floor and can be dug into.
    pub base: f32,
    /// Height k0 and width sigma0 of the Gaussian hill (voxels).
    pub k0: f32,
    pub sigma0: f32,
    /// Amplitude k1 and width sigma1 of the Gaussian that scales the turbulence.
    pub k1: f32,
    pub sigma1: f32,
    /// Turbulence frequency s (per voxel) and octaves.
    pub s: f32,
    pub octaves: u32,
    /// Clamp c of eq. 5.4.
    pub c: f32,
    /// Cave amplitude k2 and frequency s1 (per voxel) of eq. 5.5.
    pub k2: f32,
    pub s1: f32,
    pub seed: u32,
}

impl Default for CaveSettings {
    fn default() -> Self {
        Self {
            dims: UVec3::new(512, 64, 512),
            base: 10.0,
            k0: 28.0,
            sigma0: 150.0,
            k1: 30.0,
            sigma1: 300.0,
            s: 0.008,
            octaves: 5,
            c: 2.0,
            k2: 4.5,
            s1: 0.03,
            seed: 5,
        }
    }
}

/// The noise functions of one generation.
pub struct CaveField {
    pub settings: CaveSettings,
    ground: Perlin,
    caves: Perlin,
}

impl CaveField {
    pub fn new(settings: &CaveSettings) -> Self {
        Self {
            settings: settings.clone(),
            ground: Perlin::new(settings.seed),
            caves: Perlin::new(settings.seed.wrapping_mul(2_654_435_761).wrapping_add(1)),
        }
    }

    /// T(q) = sum over octaves of 2^-i |N(2^i q)|, i = 1..octaves.
    fn turbulence(&self, x: f64, z: f64) -> f32 {
        let mut sum = 0.0;
        let mut f = 1.0;
        for _ in 0..self.settings.octaves {
            f *= 2.0;
            sum += self.ground.get([x * f, z * f]).abs() / f;
        }
        sum as f32
    }

    /// h(x, z) of eq. 5.2 (plus the ground level), with x and z in voxels from the centre.
    pub fn height(&self, x: f32, z: f32) -> f32 {
        let s = &self.settings;
        let r2 = x * x + z * z;
        let g0 = (-r2 / (s.sigma0 * s.sigma0).max(1e-6)).exp();
        let g1 = (-r2 / (s.sigma1 * s.sigma1).max(1e-6)).exp();
        let t = self.turbulence((s.s * x) as f64, (s.s * z) as f64);
        s.base + s.k0 * g0 + s.k1 * g1 * t
    }

    /// The centre of the domain in x and z.
    pub fn centre(&self) -> (f32, f32) {
        let d = self.settings.dims;
        ((d.x as f32 - 1.0) / 2.0, (d.z as f32 - 1.0) / 2.0)
    }

    /// f_porous at a voxel, given that column's height: eq. 5.3 to 5.5.
    pub fn value(&self, p: Vec3, h: f32) -> f32 {
        let s = &self.settings;
        let clamped = (p.y - h).clamp(-s.c, s.c);
        if s.k2 == 0.0 {
            return clamped;
        }
        let q = p * s.s1;
        clamped + s.k2 * (self.caves.get([q.x as f64, q.y as f64, q.z as f64]) as f32).abs()
    }
}

/// Samples eq. 5.5 at every voxel, with `threads` threads taking z slabs in turn. `progress`
/// gets the number of finished slabs.
pub fn generate(
    settings: &CaveSettings,
    threads: usize,
    progress: &(dyn Fn(u32) + Sync),
) -> VoxelGrid {
    let never = std::sync::atomic::AtomicBool::new(false);
    generate_cancellable(settings, threads, progress, &never)
        .unwrap_or_else(|| VoxelGrid::filled(settings.dims, 0.0))
}

/// [`generate`], stopping between z slabs once `cancel` is set (then `None`).
pub fn generate_cancellable(
    settings: &CaveSettings,
    threads: usize,
    progress: &(dyn Fn(u32) + Sync),
    cancel: &std::sync::atomic::AtomicBool,
) -> Option<VoxelGrid> {
    let field = CaveField::new(settings);
    let dims = settings.dims;
    let mut grid = VoxelGrid::filled(dims, 0.0);
    grid.bedrock = true;
    let slab = dims.x as usize * dims.y as usize;
    debug_assert_eq!(grid.data.len(), voxel_count(dims));
    let done = AtomicU32::new(0);
    let (cx, cz) = field.centre();
    let fill = |z: u32, out: &mut [f32]| {
        if cancel.load(Ordering::Relaxed) {
            return;
        }
        let mut heights = vec![0.0; dims.x as usize];
        for (x, h) in heights.iter_mut().enumerate() {
            *h = field.height(x as f32 - cx, z as f32 - cz);
        }
        for y in 0..dims.y {
            for x in 0..dims.x {
                let p = Vec3::new(x as f32, y as f32, z as f32);
                out[(x + dims.x * y) as usize] = field.value(p, heights[x as usize]);
            }
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
    };
    let threads = threads.max(1);
    if threads == 1 {
        for (z, out) in grid.data.chunks_mut(slab).enumerate() {
            fill(z as u32, out);
        }
        return (!cancel.load(Ordering::Relaxed)).then_some(grid);
    }
    // Slabs dealt round-robin so every thread gets hills and plains alike.
    let mut per_thread: Vec<Vec<(u32, &mut [f32])>> = (0..threads).map(|_| Vec::new()).collect();
    for (z, out) in grid.data.chunks_mut(slab).enumerate() {
        per_thread[z % threads].push((z as u32, out));
    }
    std::thread::scope(|scope| {
        for work in per_thread {
            let fill = &fill;
            scope.spawn(move || {
                for (z, out) in work {
                    fill(z, out);
                }
            });
        }
    });
    (!cancel.load(Ordering::Relaxed)).then_some(grid)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> CaveSettings {
        CaveSettings {
            dims: UVec3::new(48, 24, 40),
            base: 6.0,
            k0: 8.0,
            sigma0: 20.0,
            k1: 6.0,
            sigma1: 30.0,
            ..CaveSettings::default()
        }
    }

    #[test]
    fn threads_give_the_same_grid() {
        let s = small();
        let one = generate(&s, 1, &|_| {});
        let three = generate(&s, 3, &|_| {});
        assert_eq!(one, three);
        let max_done = AtomicU32::new(0);
        generate(&s, 2, &|d| {
            max_done.fetch_max(d, Ordering::Relaxed);
        });
        assert_eq!(max_done.into_inner(), s.dims.z);
    }

    #[test]
    fn the_field_is_the_clamped_height_difference_plus_caves() {
        let s = small();
        let f = CaveField::new(&s);
        let no_caves = CaveField::new(&CaveSettings {
            k2: 0.0,
            ..s.clone()
        });
        let (cx, cz) = f.centre();
        let h = f.height(0.0, 0.0);
        // The hill's top: base + k0 plus at most k1 of turbulence.
        assert!(h >= s.base + s.k0 && h <= s.base + s.k0 + s.k1, "{h}");
        let g = generate(
            &CaveSettings {
                k2: 0.0,
                ..s.clone()
            },
            2,
            &|_| {},
        );
        let x = cx.round();
        let z = cz.round();
        let h = no_caves.height(x - cx, z - cz);
        for y in 0..s.dims.y {
            let v = g.get(UVec3::new(x as u32, y, z as u32));
            assert_eq!(v, (y as f32 - h).clamp(-s.c, s.c));
        }
        // Caves only ever make the field larger (holes, never floating lumps).
        let caves = generate(&s, 2, &|_| {});
        assert!(caves.data.iter().zip(&g.data).all(|(a, b)| a >= b));
        assert!(
            caves
                .data
                .iter()
                .zip(&g.data)
                .any(|(a, b)| *a > 0.0 && *b < 0.0),
            "no caves at all"
        );
    }

    #[test]
    fn a_cancelled_generation_stops_between_slabs_and_gives_nothing() {
        let s = CaveSettings::default();
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let slabs = AtomicU32::new(0);
        let out = generate_cancellable(
            &s,
            2,
            &|d| {
                slabs.store(d, Ordering::Relaxed);
                if d >= 2 {
                    cancel.store(true, Ordering::Relaxed);
                }
            },
            &cancel,
        );
        assert!(out.is_none());
        let done = slabs.load(Ordering::Relaxed);
        assert!(
            done < s.dims.z / 2,
            "stopped early: {done} of {} slabs",
            s.dims.z
        );
    }
}
