//! Section 2.5.1: the mipmap pyramid made by box filtering (each texel of level k + 1 the mean
//! of the 2 x 2 it covers in level k, down to one texel), bilinear interpolation (eq. 2.15), and
//! a pixel's footprint in texture space (Fig. 2.23): the level trilinear filtering picks, and
//! how stretched the footprint is, which anisotropic filtering samples along.

use bevy::math::Vec2;

/// One level of an RGBA8 mipmap pyramid.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// The pyramid from `base` down to 1 x 1. The book's pyramid needs power-of-two sizes; a side
/// that is odd is halved down (its last row or column averaged into the one before).
pub fn mip_chain(base: Level) -> Vec<Level> {
    let mut out = vec![base];
    loop {
        let last = out.last().unwrap();
        if last.width == 1 && last.height == 1 {
            return out;
        }
        let next = halve(last);
        out.push(next);
    }
}

/// The number of levels of a `w` x `h` pyramid: floor(log2(max side)) + 1.
pub fn level_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

fn halve(l: &Level) -> Level {
    let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
    let mut rgba = vec![0u8; (w * h * 4) as usize];
    for y in 0..h {
        for x in 0..w {
            // The texels of the level above this one covers (a 1-wide side covers itself).
            let xs = span(x, l.width, w);
            let ys = span(y, l.height, h);
            for c in 0..4 {
                let mut sum = 0u32;
                let mut n = 0u32;
                for sy in ys.clone() {
                    for sx in xs.clone() {
                        sum += l.rgba[((sy * l.width + sx) * 4 + c) as usize] as u32;
                        n += 1;
                    }
                }
                rgba[((y * w + x) * 4 + c) as usize] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    Level {
        width: w,
        height: h,
        rgba,
    }
}

/// The source texels of texel `i` of a side halved from `from` to `to`.
fn span(i: u32, from: u32, to: u32) -> std::ops::Range<u32> {
    if from == to {
        return i..i + 1;
    }
    let start = i * 2;
    let end = if i == to - 1 { from } else { start + 2 };
    start..end
}

/// Eq. 2.15: between the corner values f0 (0, 0), f1 (1, 0), f2 (0, 1), f3 (1, 1), at weights
/// `alpha` (x) and `beta` (y).
pub fn bilinear(f: [f32; 4], alpha: f32, beta: f32) -> f32 {
    (1.0 - beta) * ((1.0 - alpha) * f[0] + alpha * f[1])
        + beta * ((1.0 - alpha) * f[2] + alpha * f[3])
}

/// A pixel's footprint in texture space: the texel-space derivatives of its texture coordinates
/// along the screen's x and y (the quadrilateral of Fig. 2.23 is spanned by them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub dx: Vec2,
    pub dy: Vec2,
}

impl Footprint {
    /// The footprint of a pixel whose texture coordinates (0..1) change by `duv_dx`, `duv_dy`
    /// per pixel, on a texture of `size` texels.
    pub fn new(duv_dx: Vec2, duv_dy: Vec2, size: Vec2) -> Self {
        Self {
            dx: duv_dx * size,
            dy: duv_dy * size,
        }
    }

    /// The longer and the shorter side, in texels.
    pub fn axes(&self) -> (f32, f32) {
        let (a, b) = (self.dx.length(), self.dy.length());
        (a.max(b), a.min(b))
    }

    /// The level of detail trilinear filtering samples: log2 of the longer side (0: level 0,
    /// texel per pixel; below 0: magnified).
    pub fn lod(&self) -> f32 {
        self.axes().0.max(1e-8).log2()
    }

    /// How many samples anisotropic filtering takes along the longer side, at most
    /// `max_anisotropy`, and the finer level it takes them in (the shorter side's, or coarser
    /// when the samples run out).
    pub fn anisotropic(&self, max_anisotropy: u32) -> (u32, f32) {
        let (major, minor) = self.axes();
        let ratio = (major / minor.max(1e-8)).clamp(1.0, max_anisotropy.max(1) as f32);
        (
            (ratio.ceil() as u32).max(1),
            (major / ratio).max(1e-8).log2(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Level {
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba.extend_from_slice(&f(x, y));
            }
        }
        Level {
            width: w,
            height: h,
            rgba,
        }
    }

    #[test]
    fn each_level_is_the_mean_of_the_four_texels_it_covers_down_to_one() {
        let checker = level(8, 8, |x, y| {
            if (x + y) % 2 == 0 {
                [255; 4]
            } else {
                [0, 0, 0, 255]
            }
        });
        let chain = mip_chain(checker);
        assert_eq!(chain.len(), 4);
        assert_eq!(level_count(8, 8), 4);
        for l in &chain[1..] {
            assert!(
                l.rgba.chunks(4).all(|p| p == [128, 128, 128, 255]),
                "{:?}",
                l.rgba
            );
        }
        // 128 x 64: two texels at the level before the top, averaged to the one top texel.
        let wide = level(4, 2, |x, _| {
            if x < 2 {
                [200, 0, 0, 255]
            } else {
                [0, 0, 100, 255]
            }
        });
        let chain = mip_chain(wide);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(4, 2), (2, 1), (1, 1)]);
        assert_eq!(chain[1].rgba, vec![200, 0, 0, 255, 0, 0, 100, 255]);
        assert_eq!(chain[2].rgba, vec![100, 0, 50, 255]);
        assert_eq!(level_count(128, 64), 8);
        // An odd side still ends at 1 x 1, every texel counted.
        let odd = mip_chain(level(3, 1, |x, _| [x as u8 * 30, 0, 0, 0]));
        assert_eq!(odd.last().unwrap().rgba[0], 30);
    }

    #[test]
    fn bilinear_is_three_linear_interpolations() {
        let f = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(bilinear(f, 0.0, 0.0), 0.0);
        assert_eq!(bilinear(f, 1.0, 1.0), 3.0);
        assert_eq!(bilinear(f, 0.5, 0.5), 1.5);
        assert_eq!(bilinear(f, 0.25, 0.0), 0.25);
    }

    #[test]
    fn a_stretched_footprint_picks_a_coarse_level_and_anisotropy_a_finer_one() {
        // A pixel covering 1 texel across and 8 along: trilinear picks level 3 (blurred),
        // 8 anisotropic samples at level 0.
        let f = Footprint::new(
            Vec2::new(1.0 / 256.0, 0.0),
            Vec2::new(0.0, 8.0 / 256.0),
            Vec2::splat(256.0),
        );
        assert!((f.lod() - 3.0).abs() < 1e-5);
        assert_eq!(f.anisotropic(16), (8, 0.0));
        let (n, lod) = f.anisotropic(4);
        assert_eq!(n, 4);
        assert!(
            (lod - 1.0).abs() < 1e-5,
            "four samples: each covers two texels"
        );
        let square = Footprint::new(
            Vec2::new(0.5 / 256.0, 0.0),
            Vec2::new(0.0, 0.5 / 256.0),
            Vec2::splat(256.0),
        );
        assert!((square.lod() + 1.0).abs() < 1e-5, "magnified");
        assert_eq!(square.anisotropic(16).0, 1);
    }
}
