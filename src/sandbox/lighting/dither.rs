//! The G-buffer's dither mask (screen-door transparency, for LoD fading): a mesh with coverage
//! c keeps the pixels whose ordered-dither threshold is below c, about c of them in every 4x4
//! block. `shaders/sandbox/gbuffer_read.wgsl` has the same matrix.

/// The 4x4 Bayer matrix: each value 0..15 once, neighbours far apart in the order.
pub const BAYER4: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];

/// The threshold of pixel (x, y), in (0, 1): (B[y mod 4][x mod 4] + 1/2) / 16.
pub fn dither_threshold(x: u32, y: u32) -> f32 {
    (BAYER4[(y % 4) as usize][(x % 4) as usize] as f32 + 0.5) / 16.0
}

/// A coverage as the G-buffer uses it: clamped to 0..1, 1 where it is not a number.
pub fn clean_coverage(c: f32) -> f32 {
    if c.is_nan() { 1.0 } else { c.clamp(0.0, 1.0) }
}

/// Does a mesh with `coverage` keep pixel (x, y)?
pub fn dither_keeps(coverage: f32, x: u32, y: u32) -> bool {
    clean_coverage(coverage) > dither_threshold(x, y)
}

/// Does a mesh with `coverage` and the complementary mask keep pixel (x, y)? Exactly where
/// [`dither_keeps`] does not: two levels fading at the same coverage cover each pixel once.
pub fn dither_keeps_complement(coverage: f32, x: u32, y: u32) -> bool {
    !dither_keeps(coverage, x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_c_keeps_about_c_of_every_block() {
        let mut seen: Vec<u8> = BAYER4.iter().flatten().copied().collect();
        seen.sort();
        assert_eq!(seen, (0..16).collect::<Vec<u8>>());
        for i in 0..=20 {
            let c = i as f32 / 20.0;
            // Any 4x4 window, aligned or not, holds each threshold once.
            for (ox, oy) in [(0, 0), (1, 3), (6, 9)] {
                let kept = (0..4)
                    .flat_map(|y| (0..4).map(move |x| (x, y)))
                    .filter(|&(x, y)| dither_keeps(c, x + ox, y + oy))
                    .count();
                assert!(
                    (kept as f32 / 16.0 - c).abs() <= 1.0 / 32.0 + 1e-6,
                    "coverage {c}: kept {kept} of 16"
                );
            }
        }
        assert!(!(0..16).any(|i| dither_keeps(0.0, i % 4, i / 4)));
        assert!((0..16).all(|i| dither_keeps(1.0, i % 4, i / 4)));
        assert!(
            (0..16).all(|i| dither_keeps(f32::NAN, i % 4, i / 4)),
            "not a number draws the mesh"
        );
        assert_eq!(clean_coverage(7.0), 1.0);
    }
}
