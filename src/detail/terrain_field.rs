//! The large height field the terrain LoD is shown on: (2^k + 1)^2 samples a metre apart of
//! fractal Perlin noise with ridges (the kind of terrain chapter 4 makes, at 4097 x 4097 and
//! more), made on every core, row by row, with progress and a cancel flag.

use super::chunked::Field;
use noise::{NoiseFn, Perlin};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// The height at (x, z) metres: eight octaves, the lower ones ridged, scaled to `height`.
pub fn height_at(perlin: &Perlin, x: f64, z: f64, height: f32) -> f32 {
    let mut f = 1.0 / 1400.0;
    let mut a = 1.0;
    let mut sum = 0.0;
    let mut norm = 0.0;
    for octave in 0..8 {
        let n = perlin.get([x * f, z * f, octave as f64 * 7.31]);
        let v = if octave < 3 { 1.0 - 2.0 * n.abs() } else { n };
        sum += a * v;
        norm += a;
        a *= 0.5;
        f *= 2.03;
    }
    let h = (sum / norm * 0.5 + 0.5).clamp(0.0, 1.0);
    (h * h * height as f64) as f32
}

/// A coarse copy of the field of 2^k + 1 samples: 129 samples a side over the same square, made
/// at once (a few milliseconds), shown while the real one is being made.
pub fn preview(k: u32, height: f32, seed: u32) -> Field {
    let k = k.clamp(7, 13);
    let spacing = (1u32 << (k - 7)) as f64;
    let n = 129u32;
    let half = 64.0 * spacing;
    let perlin = Perlin::new(seed);
    let heights = (0..n * n)
        .map(|s| {
            let (i, j) = ((s % n) as f64, (s / n) as f64);
            height_at(&perlin, i * spacing - half, j * spacing - half, height)
        })
        .collect();
    Field {
        n,
        spacing: spacing as f32,
        heights,
    }
}

/// The field at 2^k + 1 samples a side, or `None` when cancelled. `done` counts finished rows.
pub fn generate(
    k: u32,
    height: f32,
    seed: u32,
    done: &AtomicU32,
    cancel: &AtomicBool,
) -> Option<Field> {
    let n = (1u32 << k.clamp(4, 13)) + 1;
    let perlin = Perlin::new(seed);
    let threads = std::thread::available_parallelism()
        .map_or(2, |t| t.get())
        .min(16);
    let mut heights = vec![0.0f32; (n * n) as usize];
    let half = (n - 1) as f64 / 2.0;
    let rows_per = (n as usize).div_ceil(threads);
    std::thread::scope(|s| {
        for (c, chunk) in heights.chunks_mut(rows_per * n as usize).enumerate() {
            let perlin = &perlin;
            s.spawn(move || {
                for (r, row) in chunk.chunks_mut(n as usize).enumerate() {
                    if cancel.load(Ordering::Relaxed) {
                        return;
                    }
                    let j = (c * rows_per + r) as f64;
                    for (i, h) in row.iter_mut().enumerate() {
                        *h = height_at(perlin, i as f64 - half, j - half, height);
                    }
                    done.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
    });
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    Some(Field {
        n,
        spacing: 1.0,
        heights,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_has_its_samples_and_stops_when_cancelled() {
        let done = AtomicU32::new(0);
        let f = generate(6, 100.0, 3, &done, &AtomicBool::new(false)).unwrap();
        assert_eq!(f.n, 65);
        assert_eq!(f.heights.len(), 65 * 65);
        assert_eq!(done.load(Ordering::Relaxed), 65);
        assert!(f.heights.iter().all(|h| (0.0..=100.0).contains(h)));
        let spread = f.heights.iter().cloned().fold(f32::MIN, f32::max)
            - f.heights.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread > 1.0, "not flat: {spread}");
        assert!(generate(6, 100.0, 3, &AtomicU32::new(0), &AtomicBool::new(true)).is_none());
        // The preview samples the same terrain, coarser.
        let full = generate(8, 100.0, 3, &AtomicU32::new(0), &AtomicBool::new(false)).unwrap();
        let p = preview(8, 100.0, 3);
        assert_eq!((p.n, p.spacing), (129, 2.0));
        assert_eq!(p.at(10, 20), full.at(20, 40));
    }
}
