//! The sky's irradiance E_sky(n) = integral over the hemisphere of L_sky(w) (n . w) dw (eq. 9.4)
//! by Monte Carlo: cosine-weighted directions (eq. 9.5-9.7) drawn with a linear congruential
//! generator per texel, so the estimator is pi / N times the sum of the radiances (eq. 9.8),
//! refined progressively: E_(m+1) = (E_new + m E_m) / (m + 1) over passes. The CPU reference
//! of the irradiance cube map; the texel directions are eq. 9.1's, in the GPU's face order.

use bevy::math::DVec3;
use std::f64::consts::PI;

/// The cube's faces in the order GPUs store them (+x, -x, +y, -y, +z, -z).
pub const FACES: usize = 6;

/// The direction (unit) of texel (i, j) of `face` in a cube of `res` x `res` faces: eq. 9.1,
/// a_k + u_k (2 (i + 1/2) / res - 1) + b_k (2 (j + 1/2) / res - 1), taken at the texel's
/// centre, with each face's major axis a_k and the axes of its columns and rows as the GPU
/// samples them (rows run downwards).
pub fn texel_direction(face: usize, i: u32, j: u32, res: u32) -> DVec3 {
    let res = res.max(1) as f64;
    let u = 2.0 * (i as f64 + 0.5) / res - 1.0;
    let v = 2.0 * (j as f64 + 0.5) / res - 1.0;
    let d = match face {
        0 => DVec3::new(1.0, -v, -u),
        1 => DVec3::new(-1.0, -v, u),
        2 => DVec3::new(u, 1.0, v),
        3 => DVec3::new(u, -1.0, -v),
        4 => DVec3::new(u, -v, 1.0),
        _ => DVec3::new(-u, -v, -1.0),
    };
    d.normalize()
}

/// The linear congruential generator of the book's integrator (Numerical Recipes' constants
/// 1664525 and 1013904223, modulo 2^32), one per texel.
#[derive(Clone, Copy, Debug)]
pub struct Lcg(pub u32);

impl Lcg {
    /// The generator of texel `index` in the pass that starts after `before` samples a texel,
    /// each with its own seed (`shaders/sky/model.wgsl`'s `lcg_for_texel`).
    pub fn for_texel(index: u32, before: u32) -> Self {
        let mut l = Lcg(index
            .wrapping_mul(9781)
            .wrapping_add(before.wrapping_mul(6271))
            ^ 0x9e37_79b9);
        l.next_u32();
        l
    }

    pub fn next_u32(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        self.0
    }

    /// A uniform number in [0, 1): the top 24 bits, as the GPU's f32 takes them.
    pub fn rnd(&mut self) -> f64 {
        (self.next_u32() >> 8) as f64 / 16_777_216.0
    }
}

/// A cosine-weighted direction around the unit normal `n` from two uniform numbers: eq. 9.5
/// (theta = acos sqrt(1 - xi1), phi = 2 pi xi2), eq. 9.6 in the normal's frame, and eq. 9.7,
/// Frisvad's basis without normalisation (for n_z near -1, where it divides by zero, the basis
/// of the mirrored normal).
pub fn cosine_sample(n: DVec3, xi1: f64, xi2: f64) -> DVec3 {
    let theta = (1.0 - xi1).max(0.0).sqrt().acos();
    let phi = 2.0 * PI * xi2;
    let (x, y, z) = (
        phi.cos() * theta.sin(),
        phi.sin() * theta.sin(),
        theta.cos(),
    );
    let (b1, b2) = if n.z < -0.999_999 {
        (DVec3::new(0.0, -1.0, 0.0), DVec3::new(-1.0, 0.0, 0.0))
    } else {
        let a = 1.0 / (1.0 + n.z);
        let b = -n.x * n.y * a;
        (
            DVec3::new(1.0 - n.x * n.x * a, b, -n.x),
            DVec3::new(b, 1.0 - n.y * n.y * a, -n.y),
        )
    };
    x * b1 + y * b2 + z * n
}

/// Eq. 9.8: pi / N times the sum of the radiances in N cosine-weighted directions about `n`.
pub fn estimate(sky: &impl Fn(DVec3) -> DVec3, n: DVec3, samples: u32, rng: &mut Lcg) -> DVec3 {
    let samples = samples.max(1);
    let mut sum = DVec3::ZERO;
    for _ in 0..samples {
        let (a, b) = (rng.rnd(), rng.rnd());
        sum += sky(cosine_sample(n, a, b));
    }
    sum * PI / samples as f64
}

/// An irradiance cube map refined pass by pass (the running average of the book's ping-pong).
#[derive(Clone, Debug, PartialEq)]
pub struct IrradianceMap {
    pub res: u32,
    /// Per face, row-major texels.
    pub texels: Vec<DVec3>,
    /// Samples a texel averaged so far (m).
    pub samples: u32,
    /// Samples per texel per pass.
    pub samples_per_pass: u32,
}

impl IrradianceMap {
    pub fn new(res: u32, samples_per_pass: u32) -> Self {
        let res = res.clamp(1, 256);
        Self {
            res,
            texels: vec![DVec3::ZERO; FACES * (res * res) as usize],
            samples: 0,
            samples_per_pass: samples_per_pass.max(1),
        }
    }

    /// Samples per texel so far.
    pub fn samples(&self) -> u64 {
        self.samples as u64
    }

    /// Restarts (the sky changed).
    pub fn restart(&mut self) {
        self.samples = 0;
        self.texels.fill(DVec3::ZERO);
    }

    /// One pass of `samples_per_pass` samples a texel.
    pub fn refine(&mut self, sky: &impl Fn(DVec3) -> DVec3) {
        self.refine_by(sky, self.samples_per_pass);
    }

    /// One pass of `n` samples a texel: a new estimate per texel, averaged in by its weight,
    /// E_(m+n) = (n E_new + m E_m) / (m + n).
    pub fn refine_by(&mut self, sky: &impl Fn(DVec3) -> DVec3, n: u32) {
        let n = n.max(1);
        let res = self.res;
        let m = self.samples as f64;
        let k = n as f64;
        for face in 0..FACES {
            for j in 0..res {
                for i in 0..res {
                    let index = (face as u32 * res + j) * res + i;
                    let dir = texel_direction(face, i, j, res);
                    let mut rng = Lcg::for_texel(index, self.samples);
                    let new = estimate(sky, dir, n, &mut rng);
                    let t = &mut self.texels[index as usize];
                    *t = (new * k + *t * m) / (m + k);
                }
            }
        }
        self.samples += n;
    }

    /// The texel whose direction is nearest `dir`.
    pub fn lookup(&self, dir: DVec3) -> DVec3 {
        let d = dir.try_normalize().unwrap_or(DVec3::Y);
        let a = d.abs();
        let (face, u, v) = if a.x >= a.y && a.x >= a.z {
            if d.x > 0.0 {
                (0, -d.z / a.x, -d.y / a.x)
            } else {
                (1, d.z / a.x, -d.y / a.x)
            }
        } else if a.y >= a.z {
            if d.y > 0.0 {
                (2, d.x / a.y, d.z / a.y)
            } else {
                (3, d.x / a.y, -d.z / a.y)
            }
        } else if d.z > 0.0 {
            (4, d.x / a.z, -d.y / a.z)
        } else {
            (5, -d.x / a.z, -d.y / a.z)
        };
        let to = |c: f64| (((c + 1.0) / 2.0 * self.res as f64) as u32).min(self.res - 1);
        let index = (face * self.res + to(v)) * self.res + to(u);
        self.texels[index as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_directions_point_along_their_faces_and_lookup_finds_them_again() {
        let map = IrradianceMap {
            texels: (0..6 * 16).map(|k| DVec3::splat(k as f64)).collect(),
            ..IrradianceMap::new(4, 1)
        };
        let axes = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        for (face, axis) in axes.iter().enumerate() {
            for j in 0..4 {
                for i in 0..4 {
                    let d = texel_direction(face, i, j, 4);
                    assert!(d.dot(*axis) > 0.5);
                    let k = (face as u32 * 4 + j) * 4 + i;
                    assert_eq!(map.lookup(d), DVec3::splat(k as f64), "face {face} {i} {j}");
                }
            }
        }
    }

    #[test]
    fn cosine_samples_are_unit_on_the_hemisphere_with_mean_cosine_two_thirds() {
        let mut rng = Lcg(7);
        for n in [
            DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(0.3, -0.5, 0.81).normalize(),
        ] {
            let mut mean = 0.0;
            for _ in 0..20_000 {
                let w = cosine_sample(n, rng.rnd(), rng.rnd());
                assert!((w.length() - 1.0).abs() < 1e-9);
                assert!(w.dot(n) >= -1e-12);
                mean += w.dot(n);
            }
            // E[cos theta] under pdf cos/pi is 2/3.
            mean /= 20_000.0;
            assert!((mean - 2.0 / 3.0).abs() < 0.01, "{n:?}: {mean}");
        }
    }

    #[test]
    fn a_constant_sky_converges_to_pi_times_its_radiance() {
        let sky = |_: DVec3| DVec3::new(1.0, 2.0, 0.5);
        let mut map = IrradianceMap::new(4, 8);
        map.refine(&sky);
        for t in &map.texels {
            assert!((*t - sky(DVec3::Y) * PI).abs().max_element() < 1e-9);
        }
    }

    /// L = 1 above the horizon, 0 below: E(n) = pi (1 + n_y) / 2 exactly (a plane tilted by
    /// beta from up sees (1 + cos beta) / 2 of the hemisphere's cosine-weighted sky). Upward
    /// texels get more than downward ones, and the mean error over the map falls as the
    /// samples grow (about as 1 / sqrt(N)).
    #[test]
    fn a_sky_bright_above_gives_more_to_upward_normals_and_the_error_falls_with_samples() {
        let sky = |w: DVec3| DVec3::splat(if w.y > 0.0 { 1.0 } else { 0.0 });
        let mut map = IrradianceMap::new(8, 16);
        let error = |m: &IrradianceMap| {
            let mut sum = 0.0;
            for face in 0..FACES {
                for j in 0..m.res {
                    for i in 0..m.res {
                        let n = texel_direction(face, i, j, m.res);
                        let want = PI * (1.0 + n.y) / 2.0;
                        sum += (m.lookup(n).x - want).abs() / PI;
                    }
                }
            }
            sum / (FACES as u32 * m.res * m.res) as f64
        };
        let mut errors = Vec::new();
        for passes in [1, 4, 16, 64] {
            while map.samples < passes * 16 {
                map.refine(&sky);
            }
            errors.push((map.samples(), error(&map)));
        }
        println!("mean |E - E_exact| / pi by samples per texel: {errors:?}");
        assert!(map.lookup(DVec3::Y).x > 0.99 * PI);
        assert!(map.lookup(-DVec3::Y).x < 0.01 * PI);
        assert!(map.lookup(DVec3::new(0.0, 0.5, 1.0)).x > map.lookup(DVec3::new(0.0, -0.5, 1.0)).x);
        let (first, last) = (errors[0].1, errors[3].1);
        assert!(last < first / 4.0, "{errors:?}");
        assert!(last < 0.015, "{errors:?}");
    }
}
