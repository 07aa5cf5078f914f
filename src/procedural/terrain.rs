//! Terrain from turbulence on a grid (section 4.3): heights h = H · remap(T(s p)) - sea offset,
//! generated row-parallel on all cores, and a mesh with normals from central differences.

use super::noise::{self, WaveNoise};
use bevy::math::{Vec2, Vec3};

/// How the turbulence value is shaped before it becomes a height (Fig. 4.5, 4.6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Remap {
    Linear,
    Sqrt,
    Square,
    Bias(f32),
    Gain(f32),
}

impl Remap {
    pub fn apply(self, x: f32) -> f32 {
        let x = x.clamp(0.0, 1.0);
        match self {
            Remap::Linear => x,
            Remap::Sqrt => x.sqrt(),
            Remap::Square => x * x,
            Remap::Bias(a) => noise::bias(a, x),
            Remap::Gain(a) => noise::gain(a, x),
        }
    }
}

/// Which noise N the turbulence sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseKind {
    /// The book's sum of random waves (section 4.2.2).
    Waves,
    /// Perlin's lattice noise (section 4.2.1), from the `noise` crate.
    Perlin,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TerrainSettings {
    pub noise: NoiseKind,
    /// Grid points per side.
    pub resolution: u32,
    /// World size of a side.
    pub extent: f32,
    /// Noise frequency: turbulence is sampled at `scale * p`.
    pub scale: f32,
    pub octaves: u32,
    /// Height of turbulence 1.
    pub height: f32,
    pub remap: Remap,
    /// Subtracted after scaling, so that the lowest parts lie under water (h < 0).
    pub sea_offset: f32,
    pub seed: u32,
}

impl Default for TerrainSettings {
    fn default() -> Self {
        Self {
            noise: NoiseKind::Waves,
            resolution: 256,
            extent: 200.0,
            scale: 0.02,
            octaves: 6,
            height: 80.0,
            remap: Remap::Linear,
            sea_offset: 6.0,
            seed: 1,
        }
    }
}

/// A height field: `resolution²` heights, row-major, rows along +z.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    pub resolution: u32,
    pub extent: f32,
    pub heights: Vec<f32>,
}

impl HeightField {
    pub fn spacing(&self) -> f32 {
        self.extent / (self.resolution.max(2) - 1) as f32
    }

    /// World x, z of grid point (i, j).
    pub fn point(&self, i: u32, j: u32) -> Vec2 {
        let s = self.spacing();
        Vec2::new(
            i as f32 * s - 0.5 * self.extent,
            j as f32 * s - 0.5 * self.extent,
        )
    }

    pub fn at(&self, i: u32, j: u32) -> f32 {
        let n = self.resolution;
        self.heights[(j.min(n - 1) * n + i.min(n - 1)) as usize]
    }

    /// Normal by central differences (one-sided at the border).
    pub fn normal(&self, i: u32, j: u32) -> Vec3 {
        let n = self.resolution;
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let (j0, j1) = (j.saturating_sub(1), (j + 1).min(n - 1));
        let s = self.spacing();
        let dx = (self.at(i1, j) - self.at(i0, j)) / ((i1 - i0).max(1) as f32 * s);
        let dz = (self.at(i, j1) - self.at(i, j0)) / ((j1 - j0).max(1) as f32 * s);
        Vec3::new(-dx, 1.0, -dz).normalize()
    }
}

/// Generates the height field with `threads` workers (1 for the single-thread benchmark),
/// calling `progress(rows_done, rows_total)` as rows finish.
pub fn generate(
    settings: &TerrainSettings,
    threads: usize,
    progress: &(dyn Fn(u32, u32) + Sync),
) -> HeightField {
    let never = std::sync::atomic::AtomicBool::new(false);
    generate_cancellable(settings, threads, progress, &never).unwrap_or(HeightField {
        resolution: 0,
        extent: settings.extent,
        heights: Vec::new(),
    })
}

/// [`generate`], stopping between rows once `cancel` is set (then `None`).
pub fn generate_cancellable(
    settings: &TerrainSettings,
    threads: usize,
    progress: &(dyn Fn(u32, u32) + Sync),
    cancel: &std::sync::atomic::AtomicBool,
) -> Option<HeightField> {
    let n = settings.resolution.max(2);
    let waves = WaveNoise::new(settings.seed, 48, 0.5, 2);
    let perlin = ::noise::Perlin::new(settings.seed);
    let sample = |q: Vec3| -> f32 {
        match settings.noise {
            NoiseKind::Waves => waves.sample3(q),
            // Scaled to the wave noise's typical amplitude (the mean of 48 sines is small) and
            // feature size (waves of |f| in [0.5, 1] repeat every 6 to 12 units; Perlin's lattice
            // is 1 unit), so the same terrain settings suit both.
            NoiseKind::Perlin => {
                let q = q * 0.15;
                0.3 * ::noise::NoiseFn::<f64, 3>::get(&perlin, [q.x as f64, q.y as f64, q.z as f64])
                    as f32
            }
        }
    };
    let mut heights = vec![0.0f32; (n * n) as usize];
    let template = HeightField {
        resolution: n,
        extent: settings.extent,
        heights: Vec::new(),
    };
    let done = std::sync::atomic::AtomicU32::new(0);
    let rows_per_chunk = n.div_ceil(threads.max(1) as u32 * 4).max(1);
    let work = |j0: u32, rows: &mut [f32]| {
        for (dj, row) in rows.chunks_mut(n as usize).enumerate() {
            if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return;
            }
            let j = j0 + dj as u32;
            for (i, h) in row.iter_mut().enumerate() {
                let p = template.point(i as u32, j) * settings.scale;
                let t = noise::turbulence(sample, p.extend(0.0), settings.octaves);
                // Turbulence of this noise rarely exceeds 0.5; stretch it to use the range.
                *h = settings.height * settings.remap.apply(2.0 * t) - settings.sea_offset;
            }
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(d, n);
        }
    };
    if threads <= 1 {
        work(0, &mut heights);
    } else {
        let chunks: Vec<(u32, &mut [f32])> = heights
            .chunks_mut((rows_per_chunk * n) as usize)
            .enumerate()
            .map(|(k, c)| (k as u32 * rows_per_chunk, c))
            .collect();
        let queue = std::sync::Mutex::new(chunks);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| {
                    loop {
                        let next = queue.lock().unwrap().pop();
                        match next {
                            Some((j0, rows)) => work(j0, rows),
                            None => break,
                        }
                    }
                });
            }
        });
    }
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return None;
    }
    Some(HeightField {
        resolution: n,
        extent: settings.extent,
        heights,
    })
}

/// The height field as an indexed grid mesh (positions, normals, indices).
pub fn mesh(field: &HeightField) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let n = field.resolution;
    let mut positions = Vec::with_capacity((n * n) as usize);
    let mut normals = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let p = field.point(i, j);
            positions.push([p.x, field.at(i, j), p.y]);
            normals.push(field.normal(i, j).to_array());
        }
    }
    let mut indices = Vec::with_capacity(((n - 1) * (n - 1) * 6) as usize);
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            let (b, c, d) = (a + 1, a + n, a + n + 1);
            // Counter-clockwise seen from above (+y).
            indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    (positions, normals, indices)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> TerrainSettings {
        TerrainSettings {
            resolution: 65,
            extent: 64.0,
            ..Default::default()
        }
    }

    #[test]
    fn parallel_equals_serial_and_is_deterministic() {
        let s = small();
        let a = generate(&s, 1, &|_, _| {});
        let b = generate(&s, 3, &|_, _| {});
        assert_eq!(a, b);
        let c = generate(
            &TerrainSettings {
                seed: 2,
                ..s.clone()
            },
            2,
            &|_, _| {},
        );
        assert_ne!(a, c);
        let p1 = generate(
            &TerrainSettings {
                noise: NoiseKind::Perlin,
                ..s.clone()
            },
            1,
            &|_, _| {},
        );
        let p2 = generate(
            &TerrainSettings {
                noise: NoiseKind::Perlin,
                ..s
            },
            2,
            &|_, _| {},
        );
        assert_eq!(p1, p2);
        assert_ne!(p1, a);
        assert!(p1.heights.iter().any(|h| *h > 0.0));
    }

    #[test]
    fn a_cancelled_generation_stops_and_gives_nothing() {
        let s = TerrainSettings::default();
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let rows = std::sync::atomic::AtomicU32::new(0);
        let out = generate_cancellable(
            &s,
            2,
            &|d, _| {
                rows.store(d, std::sync::atomic::Ordering::Relaxed);
                if d >= 3 {
                    cancel.store(true, std::sync::atomic::Ordering::Relaxed);
                }
            },
            &cancel,
        );
        assert!(out.is_none());
        let done = rows.load(std::sync::atomic::Ordering::Relaxed);
        assert!(
            done < s.resolution / 2,
            "stopped early: {done} of {} rows",
            s.resolution
        );
        let never = std::sync::atomic::AtomicBool::new(false);
        assert!(generate_cancellable(&s, 2, &|_, _| {}, &never).is_some());
    }

    #[test]
    fn heights_stay_in_the_remapped_range_and_progress_reaches_the_end() {
        let s = small();
        let last = std::sync::atomic::AtomicU32::new(0);
        let f = generate(&s, 2, &|d, n| {
            assert!(d <= n);
            last.fetch_max(d, std::sync::atomic::Ordering::Relaxed);
        });
        assert_eq!(last.into_inner(), s.resolution);
        assert!(
            f.heights
                .iter()
                .all(|h| *h >= -s.sea_offset - 1e-4 && *h <= s.height - s.sea_offset + 1e-4)
        );
        assert!(
            f.heights.iter().any(|h| *h < 0.0) && f.heights.iter().any(|h| *h > 0.0),
            "land and water"
        );
    }

    #[test]
    fn remaps_shape_as_the_book_says() {
        for x in [0.1f32, 0.4, 0.9] {
            assert!(Remap::Sqrt.apply(x) >= x && Remap::Square.apply(x) <= x);
        }
        assert!((Remap::Bias(0.3).apply(0.5) - 0.3).abs() < 1e-6);
        assert!((Remap::Gain(0.3).apply(0.5) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn normals_of_a_slope_by_central_differences() {
        // h = 0.5 x: the normal is (-0.5, 1, 0) normalised, everywhere.
        let n = 9;
        let mut f = HeightField {
            resolution: n,
            extent: 8.0,
            heights: vec![0.0; (n * n) as usize],
        };
        for j in 0..n {
            for i in 0..n {
                f.heights[(j * n + i) as usize] = 0.5 * f.point(i, j).x;
            }
        }
        let want = Vec3::new(-0.5, 1.0, 0.0).normalize();
        for (i, j) in [(0, 0), (4, 4), (8, 3)] {
            assert!(f.normal(i, j).abs_diff_eq(want, 1e-5));
        }
        let (p, nrm, idx) = mesh(&f);
        assert_eq!(p.len(), 81);
        assert_eq!(nrm.len(), 81);
        assert_eq!(idx.len(), 8 * 8 * 6);
    }
}
