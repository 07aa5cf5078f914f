//! Random numbers and noise (sections 4.1 to 4.3): a linear congruential generator, the book's
//! noise made of random waves with band-limited frequency vectors, Perlin's turbulence, and
//! bias and gain. Everything is deterministic from a seed.

use bevy::math::{Vec2, Vec3};

/// X_i = (b X_{i-1} + c) mod m, with m = 2^32 implied by wrapping (Knuth's constants from
/// Numerical Recipes). Floats come from the high bits, which are the more random ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lcg {
    pub state: u32,
}

impl Lcg {
    pub const B: u32 = 1_664_525;
    pub const C: u32 = 1_013_904_223;

    pub fn new(seed: u32) -> Self {
        Self { state: seed }
    }

    pub fn next_u32(&mut self) -> u32 {
        self.state = self.state.wrapping_mul(Self::B).wrapping_add(Self::C);
        self.state
    }

    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 / (1u32 << 24) as f32
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }
}

/// The sum of N sine waves sin(f · p) over random frequency vectors with min_len <= |f| <= 1
/// (rejection sampling in the unit square or cube), scaled by 1/N: band-limited, repeatable.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveNoise {
    pub freqs: Vec<Vec3>,
    /// Random phases so that the origin is not special (all waves would be 0 there).
    pub phases: Vec<f32>,
}

impl WaveNoise {
    /// `n` waves in 2 (`dims = 2`, z = 0) or 3 dimensions; frequencies between `min_len` and 1.
    pub fn new(seed: u32, n: usize, min_len: f32, dims: u32) -> Self {
        let mut rng = Lcg::new(seed);
        let mut freqs = Vec::with_capacity(n);
        let mut phases = Vec::with_capacity(n);
        while freqs.len() < n {
            let z = if dims >= 3 { rng.range(-1.0, 1.0) } else { 0.0 };
            let f = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), z);
            let len = f.length();
            if len <= 1.0 && len >= min_len {
                freqs.push(f);
                phases.push(rng.range(0.0, std::f32::consts::TAU));
            }
        }
        Self { freqs, phases }
    }

    /// In [-1, 1] (the mean of sines), usually well inside it.
    pub fn sample3(&self, p: Vec3) -> f32 {
        let n = self.freqs.len().max(1) as f32;
        self.freqs
            .iter()
            .zip(&self.phases)
            .map(|(f, ph)| (f.dot(p) + ph).sin())
            .sum::<f32>()
            / n
    }

    pub fn sample2(&self, p: Vec2) -> f32 {
        self.sample3(p.extend(0.0))
    }

    /// The first `N` waves as shader uniforms: frequency in xyz (z = 0 for 2D noise), phase in w.
    /// The WGSL side evaluates `sin(dot(w.xyz, p) + w.w)`, the same sum as [`Self::sample3`].
    pub fn packed<const N: usize>(&self) -> [bevy::math::Vec4; N] {
        std::array::from_fn(|k| match (self.freqs.get(k), self.phases.get(k)) {
            (Some(f), Some(ph)) => f.extend(*ph),
            _ => bevy::math::Vec4::ZERO,
        })
    }
}

/// T(p) = Σ_{i=1..octaves} 2^-i |N(2^i p)|: Perlin's turbulence, in [0, 1).
pub fn turbulence(noise: impl Fn(Vec3) -> f32, p: Vec3, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..octaves {
        scale *= 2.0;
        sum += noise(p * scale).abs() / scale;
    }
    sum
}

/// bias_a(x) = x^(-ln a / ln 2): bias(0.5) = a. For x in [0, 1].
pub fn bias(a: f32, x: f32) -> f32 {
    x.max(0.0).powf(-a.ln() / std::f32::consts::LN_2)
}

/// gain_a(x): the two halves of bias mirrored, pushing values towards the middle or the ends.
pub fn gain(a: f32, x: f32) -> f32 {
    if x < 0.5 {
        0.5 * bias(a, 2.0 * x)
    } else {
        1.0 - 0.5 * bias(a, 2.0 - 2.0 * x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lcg_is_the_textbook_recurrence_and_repeatable() {
        let mut a = Lcg::new(7);
        let x1 = a.next_u32();
        assert_eq!(x1, 7u32.wrapping_mul(Lcg::B).wrapping_add(Lcg::C));
        let mut b = Lcg::new(7);
        let sa: Vec<f32> = (0..100).map(|_| a.next_f32()).collect();
        b.next_u32();
        let sb: Vec<f32> = (0..100).map(|_| b.next_f32()).collect();
        assert_eq!(sa, sb);
        assert!(sa.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = sa.iter().sum::<f32>() / 100.0;
        assert!((mean - 0.5).abs() < 0.1, "{mean}");
    }

    #[test]
    fn wave_noise_is_deterministic_band_limited_and_in_range() {
        let n = WaveNoise::new(42, 64, 0.5, 3);
        assert_eq!(n, WaveNoise::new(42, 64, 0.5, 3));
        assert_ne!(n, WaveNoise::new(43, 64, 0.5, 3));
        assert!(n.freqs.iter().all(|f| (0.5..=1.0).contains(&f.length())));
        let mut lo = f32::MAX;
        let mut hi = f32::MIN;
        let mut sum = 0.0;
        let count = 20_000;
        let mut rng = Lcg::new(1);
        for _ in 0..count {
            let p = Vec3::new(
                rng.range(-100.0, 100.0),
                rng.range(-100.0, 100.0),
                rng.range(-100.0, 100.0),
            );
            let v = n.sample3(p);
            lo = lo.min(v);
            hi = hi.max(v);
            sum += v;
        }
        assert!(lo >= -1.0 && hi <= 1.0);
        assert!((sum / count as f32).abs() < 0.02, "mean near 0");
        assert!(hi - lo > 0.3, "it varies: {lo}..{hi}");
    }

    #[test]
    fn packed_waves_evaluate_to_the_same_noise() {
        let n = WaveNoise::new(9, 16, 0.5, 3);
        let w: [bevy::math::Vec4; 16] = n.packed();
        let p = Vec3::new(0.3, -1.2, 2.5);
        let shader_sum = w
            .iter()
            .map(|w| (w.truncate().dot(p) + w.w).sin())
            .sum::<f32>()
            / 16.0;
        assert!((shader_sum - n.sample3(p)).abs() < 1e-6);
    }

    #[test]
    fn turbulence_adds_octaves_of_halving_weight() {
        let n = WaveNoise::new(3, 32, 0.5, 2);
        let f = |p: Vec3| n.sample3(p);
        let p = Vec3::new(1.3, -2.7, 0.0);
        let t1 = turbulence(f, p, 1);
        assert!((t1 - 0.5 * n.sample3(p * 2.0).abs()).abs() < 1e-6);
        let t5 = turbulence(f, p, 5);
        let t6 = turbulence(f, p, 6);
        assert!(t6 >= t5 && t6 - t5 <= 1.0 / 64.0 + 1e-6);
        assert!((0.0..1.0).contains(&t6));
    }

    #[test]
    fn bias_and_gain_fix_the_middle_and_the_ends() {
        for a in [0.2, 0.5, 0.8] {
            assert!((bias(a, 0.5) - a).abs() < 1e-6);
            assert_eq!(bias(a, 0.0), 0.0);
            assert!((bias(a, 1.0) - 1.0).abs() < 1e-6);
            assert!((gain(a, 0.5) - 0.5).abs() < 1e-6);
            assert!((gain(a, 0.25) - 0.5 * a).abs() < 1e-6);
        }
        // bias(0.5) is the identity.
        assert!((bias(0.5, 0.3) - 0.3).abs() < 1e-6);
    }
}

/// Turbulence sampled on a `size`² grid over one period of `1/scale` units, into bytes in 0..=255:
/// a 2D noise texture for shaders (row-major, one channel).
pub fn texture_2d(seed: u32, size: u32, scale: f32, octaves: u32) -> Vec<u8> {
    let n = WaveNoise::new(seed, 48, 0.5, 2);
    let mut out = Vec::with_capacity((size * size) as usize);
    for j in 0..size {
        for i in 0..size {
            let p = Vec3::new(i as f32, j as f32, 0.0) * (scale / size as f32) * 64.0;
            out.push(to_byte(2.0 * turbulence(|q| n.sample3(q), p, octaves)));
        }
    }
    out
}

/// The same in 3D: `size`³ bytes, x fastest, then y, then z.
pub fn texture_3d(seed: u32, size: u32, scale: f32, octaves: u32) -> Vec<u8> {
    let n = WaveNoise::new(seed, 48, 0.5, 3);
    let mut out = Vec::with_capacity((size * size * size) as usize);
    for k in 0..size {
        for j in 0..size {
            for i in 0..size {
                let p = Vec3::new(i as f32, j as f32, k as f32) * (scale / size as f32) * 64.0;
                out.push(to_byte(2.0 * turbulence(|q| n.sample3(q), p, octaves)));
            }
        }
    }
    out
}

fn to_byte(x: f32) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[cfg(test)]
mod texture_tests {
    use super::*;

    #[test]
    fn textures_are_deterministic_and_use_the_range() {
        let a = texture_2d(5, 64, 1.0, 4);
        assert_eq!(a.len(), 64 * 64);
        assert_eq!(a, texture_2d(5, 64, 1.0, 4));
        let (lo, hi) = (a.iter().min().unwrap(), a.iter().max().unwrap());
        assert!(*lo < 40 && *hi > 120, "{lo}..{hi}");
        let b = texture_3d(5, 16, 1.0, 3);
        assert_eq!(b.len(), 16 * 16 * 16);
        // Finer scale: more variation between neighbouring texels.
        let rough = |t: &[u8]| {
            t.windows(2)
                .map(|w| (w[0] as i32 - w[1] as i32).abs())
                .sum::<i32>()
        };
        assert!(rough(&texture_2d(5, 64, 4.0, 4)) > rough(&a));
    }
}
