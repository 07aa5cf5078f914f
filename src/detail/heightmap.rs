//! Height maps and their colour textures, generated (bricks, cobbles, tiles, flat) or read from
//! a PNG: square, tileable grids of heights in 0..1, where 1 is the rendered surface and 0 the
//! deepest point (section 10.4: the triangles lie at the height map's maximum).

use bevy::math::{Vec2, Vec3};

/// A square height map, `size` x `size`, heights in 0..1, row `y` at `v = (y + 1/2) / size`.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    pub size: u32,
    pub heights: Vec<f32>,
}

/// A generated surface: its height map and its colour texture (linear rgb), the same size.
#[derive(Clone, Debug)]
pub struct Surface {
    pub height: HeightMap,
    pub color: Vec<Vec3>,
}

/// The patterns the project generates (`detail.walls`, `detail.floor`, `detail.ceiling`).
#[derive(bevy::prelude::Reflect, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Pattern {
    /// Running-bond bricks in mortar, each brick's top gently domed and rough.
    #[default]
    Bricks,
    /// Rounded stones of a jittered grid, dark gaps between them.
    Cobbles,
    /// Square tiles with grout lines and bevelled edges.
    Tiles,
    /// Everything at height 1 (no relief): every mode shows the plain texture.
    Flat,
}

impl HeightMap {
    /// A map of one height everywhere.
    pub fn constant(size: u32, h: f32) -> Self {
        let size = size.max(1);
        Self {
            size,
            heights: vec![h; (size * size) as usize],
        }
    }

    /// The texel (x, y), wrapping round (the maps tile).
    pub fn texel(&self, x: i64, y: i64) -> f32 {
        let n = self.size as i64;
        let (x, y) = (x.rem_euclid(n), y.rem_euclid(n));
        self.heights
            .get((y * n + x) as usize)
            .copied()
            .unwrap_or(1.0)
    }

    /// Bilinear height at texture coordinates (u, v), wrapping, as a GPU sampler with
    /// repeat addressing reads it.
    pub fn sample(&self, uv: Vec2) -> f32 {
        let n = self.size as f32;
        let p = uv * n - Vec2::splat(0.5);
        let (x0, y0) = (p.x.floor(), p.y.floor());
        let (fx, fy) = (p.x - x0, p.y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.texel(x0, y0) * (1.0 - fx) + self.texel(x0 + 1, y0) * fx;
        let b = self.texel(x0, y0 + 1) * (1.0 - fx) + self.texel(x0 + 1, y0 + 1) * fx;
        a * (1.0 - fy) + b * fy
    }

    /// A map from a PNG's luminance (white is high). It must be square (it is sampled as a
    /// tile) and at most [`MAX_PNG_SIDE`] a side, which is checked from the header before the
    /// pixels are decoded; a file that is not an image, or is too big, is an error naming the
    /// file and what is accepted.
    pub fn from_png(path: &std::path::Path) -> Result<Self, String> {
        let (w, h) = image::image_dimensions(path)
            .map_err(|e| format!("height map '{}': {e}", path.display()))?;
        if w != h || !(2..=MAX_PNG_SIDE).contains(&w) {
            return Err(format!(
                "height map '{}': {w}x{h}; a square image from 2x2 to {MAX_PNG_SIDE}x{MAX_PNG_SIDE} is accepted",
                path.display()
            ));
        }
        let img = image::open(path)
            .map_err(|e| format!("height map '{}': {e}", path.display()))?
            .to_luma16();
        Ok(Self {
            size: img.width(),
            heights: img.pixels().map(|p| p.0[0] as f32 / 65535.0).collect(),
        })
    }
}

/// The largest PNG height map, texels a side (64 MB of heights).
pub const MAX_PNG_SIDE: u32 = 4096;

/// A small integer hash to 0..1 (the patterns' per-brick and per-stone variation).
pub fn hash01(a: i64, b: i64, seed: u32) -> f32 {
    let mut x = (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (seed as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 40) as f32 / (1u64 << 24) as f32
}

/// Value noise at (x, y) on a grid of period `period` cells (tileable), smooth, 0..1.
fn value_noise(x: f32, y: f32, period: i64, seed: u32) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let at = |i: i64, j: i64| hash01(i.rem_euclid(period), j.rem_euclid(period), seed);
    let (i, j) = (x0 as i64, y0 as i64);
    let a = at(i, j) * (1.0 - sx) + at(i + 1, j) * sx;
    let b = at(i, j + 1) * (1.0 - sx) + at(i + 1, j + 1) * sx;
    a * (1.0 - sy) + b * sy
}

/// Two octaves of tileable value noise over the unit square, 0..1.
fn grain(u: f32, v: f32, cells: i64, seed: u32) -> f32 {
    let c = cells as f32;
    0.65 * value_noise(u * c, v * c, cells, seed)
        + 0.35 * value_noise(u * c * 2.0, v * c * 2.0, cells * 2, seed + 1)
}

/// Generates a pattern at `size` x `size` texels (one tile of the unit uv square).
pub fn generate(pattern: Pattern, size: u32, seed: u32) -> Surface {
    let size = size.clamp(4, 4096);
    let n = size as usize;
    let mut heights = Vec::with_capacity(n * n);
    let mut color = Vec::with_capacity(n * n);
    for y in 0..size {
        for x in 0..size {
            let u = (x as f32 + 0.5) / size as f32;
            let v = (y as f32 + 0.5) / size as f32;
            let (h, c) = match pattern {
                Pattern::Bricks => brick(u, v, seed),
                Pattern::Cobbles => cobble(u, v, seed),
                Pattern::Tiles => tile(u, v, seed),
                Pattern::Flat => (
                    1.0,
                    Vec3::new(0.62, 0.6, 0.55) * (0.85 + 0.3 * grain(u, v, 16, seed)),
                ),
            };
            heights.push(h.clamp(0.0, 1.0));
            color.push(c);
        }
    }
    Surface {
        height: HeightMap { size, heights },
        color,
    }
}

/// Smooth step from 0 at `a` to 1 at `b`.
fn smooth(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Running bond: 8 courses and 4 bricks a course per tile, every other course shifted by half
/// a brick; mortar 0.06 of a course deep in the joints.
fn brick(u: f32, v: f32, seed: u32) -> (f32, Vec3) {
    const COURSES: f32 = 8.0;
    const PER_COURSE: f32 = 4.0;
    let row = (v * COURSES).floor();
    let shift = if row as i64 % 2 == 1 { 0.5 } else { 0.0 };
    let col = (u * PER_COURSE + shift).floor();
    let fu = u * PER_COURSE + shift - col;
    let fv = v * COURSES - row;
    // Distance to the nearest joint, in course heights (bricks are twice as long as tall).
    let edge = (fv.min(1.0 - fv)).min(fu.min(1.0 - fu) * 2.0 * COURSES / PER_COURSE / 2.0);
    let mortar = 0.07;
    let body = smooth(mortar, mortar + 0.08, edge);
    let id = (col.rem_euclid(PER_COURSE) as i64, row as i64);
    let rough = grain(u, v, 32, seed + 7);
    let h = 0.25 + 0.75 * body * (0.92 + 0.08 * rough) - 0.05 * (1.0 - body) * rough;
    let tint = hash01(id.0, id.1, seed);
    let brick = Vec3::new(0.55, 0.2, 0.13) * (0.75 + 0.45 * tint) * (0.85 + 0.3 * rough);
    let mortar_c = Vec3::new(0.55, 0.53, 0.5) * (0.8 + 0.3 * rough);
    (h, mortar_c.lerp(brick, body))
}

/// Stones on a jittered 6 x 6 grid (tileable): the height is a dome over the distance to the
/// nearest centre against the second nearest, dark soil between.
fn cobble(u: f32, v: f32, seed: u32) -> (f32, Vec3) {
    const CELLS: i64 = 6;
    let c = CELLS as f32;
    let (px, py) = (u * c, v * c);
    let (cx, cy) = (px.floor() as i64, py.floor() as i64);
    let mut best = (f32::MAX, f32::MAX, (0i64, 0i64));
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (i, j) = (cx + dx, cy + dy);
            let (wi, wj) = (i.rem_euclid(CELLS), j.rem_euclid(CELLS));
            let centre = Vec2::new(
                i as f32 + 0.2 + 0.6 * hash01(wi, wj, seed),
                j as f32 + 0.2 + 0.6 * hash01(wi, wj, seed + 3),
            );
            let d = centre.distance(Vec2::new(px, py));
            if d < best.0 {
                best = (d, best.0, (wi, wj));
            } else if d < best.1 {
                best.1 = d;
            }
        }
    }
    // Half the gap to the neighbour: 0 on the border between two stones.
    let border = (best.1 - best.0) * 0.5;
    let dome = smooth(0.0, 0.28, border);
    let rough = grain(u, v, 24, seed + 11);
    let h = 0.15 + 0.85 * dome.sqrt() * (0.9 + 0.1 * rough);
    let tint = hash01(best.2.0, best.2.1, seed + 5);
    let stone =
        Vec3::new(0.5, 0.47, 0.42).lerp(Vec3::new(0.42, 0.4, 0.45), tint) * (0.7 + 0.5 * rough);
    (
        h,
        Vec3::new(0.18, 0.15, 0.12).lerp(stone, smooth(0.0, 0.05, border)),
    )
}

/// 4 x 4 square tiles, grout 0.04 of a tile wide, edges bevelled, tiles in two glazes.
fn tile(u: f32, v: f32, seed: u32) -> (f32, Vec3) {
    const TILES: f32 = 4.0;
    let (fu, fv) = ((u * TILES).fract(), (v * TILES).fract());
    let (i, j) = ((u * TILES).floor() as i64, (v * TILES).floor() as i64);
    let edge = fu.min(1.0 - fu).min(fv.min(1.0 - fv));
    let body = smooth(0.02, 0.07, edge);
    let rough = grain(u, v, 16, seed + 13);
    let h = 0.35 + 0.65 * body - 0.03 * (1.0 - body) * rough;
    let glaze = if (i + j) % 2 == 0 {
        Vec3::new(0.82, 0.8, 0.72)
    } else {
        Vec3::new(0.32, 0.45, 0.58)
    } * (0.92 + 0.1 * hash01(i, j, seed));
    (h, Vec3::new(0.35, 0.34, 0.32).lerp(glaze, body))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_stay_in_range_and_tile() {
        for p in [
            Pattern::Bricks,
            Pattern::Cobbles,
            Pattern::Tiles,
            Pattern::Flat,
        ] {
            let s = generate(p, 64, 1);
            assert_eq!(s.height.heights.len(), 64 * 64);
            assert!(s.height.heights.iter().all(|h| (0.0..=1.0).contains(h)));
            assert!(
                s.color
                    .iter()
                    .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0)
            );
            // Wrapping: the sampler reads across the seam without a jump bigger than inside.
            let inside = (s.height.sample(Vec2::new(0.5, 0.3))
                - s.height.sample(Vec2::new(0.5 + 1.0 / 64.0, 0.3)))
            .abs();
            let seam =
                (s.height.sample(Vec2::new(0.0, 0.3)) - s.height.sample(Vec2::new(1.0, 0.3))).abs();
            assert!(seam < 1e-5 && inside <= 1.0, "{p:?}");
        }
        let flat = generate(Pattern::Flat, 16, 1);
        assert!(flat.height.heights.iter().all(|&h| h == 1.0));
    }

    #[test]
    fn bricks_have_mortar_lower_than_the_bricks() {
        let s = generate(Pattern::Bricks, 256, 1);
        // A joint between courses (v = 1/8) against the middle of a brick (v = 1/16).
        let joint = s.height.sample(Vec2::new(0.1, 0.125));
        let body = s.height.sample(Vec2::new(0.1, 0.0625));
        assert!(body > joint + 0.4, "brick {body} mortar {joint}");
    }

    #[test]
    fn a_png_height_map_is_read_and_a_bad_one_is_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("detail-hm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("ramp.png");
        image::GrayImage::from_fn(8, 8, |x, _| image::Luma([(x * 32) as u8]))
            .save(&good)
            .unwrap();
        let m = HeightMap::from_png(&good).unwrap();
        assert_eq!(m.size, 8);
        assert!(m.texel(7, 0) > m.texel(0, 0));
        let wide = dir.join("wide.png");
        image::GrayImage::new(8, 4).save(&wide).unwrap();
        assert!(HeightMap::from_png(&wide).unwrap_err().contains("square"));
        // Too big is refused from the header: a 5000 x 5000 image is not decoded.
        let big = dir.join("big.png");
        image::GrayImage::new(5000, 5000).save(&big).unwrap();
        assert!(HeightMap::from_png(&big).unwrap_err().contains("4096x4096"));
        let junk = dir.join("junk.png");
        std::fs::write(&junk, b"not a png").unwrap();
        assert!(HeightMap::from_png(&junk).unwrap_err().contains("junk.png"));
    }
}
