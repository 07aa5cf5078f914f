//! The sky cube map: eq. 9.1's texel directions (in the GPU's face order, see
//! [`super::irradiance::texel_direction`]) looked up in the sky model, as linear colours in
//! screen units (kcd/m^2 times the exposure, dimmed at night). Below the horizon, where the
//! model has no ground, a ground of a third of the horizon's light in an earth tone.

use super::irradiance::{FACES, texel_direction};
use super::preetham::Sky;
use bevy::math::DVec3;

/// The ground's colour against the horizon's light: an earth tone of about the same
/// luminance (0.2126 r + 0.7152 g + 0.0722 b = 1.01).
pub const GROUND_TINT: DVec3 = DVec3::new(1.15, 1.0, 0.72);

/// The sky's radiance in `dir` in screen units (`scale` per kcd/m^2), with the ground below.
pub fn sky_radiance(sky: &Sky, dir: DVec3, scale: f64) -> DVec3 {
    let d = dir.try_normalize().unwrap_or(DVec3::Y);
    if d.y >= 0.0 {
        sky.radiance(d) * scale
    } else {
        let horizon = DVec3::new(d.x, 0.0, d.z)
            .try_normalize()
            .unwrap_or(DVec3::X);
        sky.radiance(horizon + DVec3::Y * 0.01) * GROUND_TINT * scale / 3.0
    }
}

/// A sky to make cubes of.
#[derive(Clone, Debug, PartialEq)]
pub enum SkySource {
    /// Preetham's sky, so many screen units per kcd/m^2 (the exposure, dimmed at night).
    Preetham(Sky, f64),
    /// The same radiance in every direction (the furnace test: the irradiance is pi times it).
    Uniform(f64),
}

impl SkySource {
    /// The radiance towards `dir` in screen units.
    pub fn radiance(&self, dir: DVec3) -> DVec3 {
        match self {
            SkySource::Preetham(sky, scale) => sky_radiance(sky, dir, *scale),
            SkySource::Uniform(l) => DVec3::splat(*l),
        }
    }
}

/// The six faces, `res` x `res` each, row-major, face after face.
pub fn faces(source: &SkySource, res: u32) -> Vec<DVec3> {
    let res = res.clamp(1, 1024);
    let mut out = Vec::with_capacity(FACES * (res * res) as usize);
    for face in 0..FACES {
        for j in 0..res {
            for i in 0..res {
                out.push(source.radiance(texel_direction(face, i, j, res)));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec3;

    #[test]
    fn the_top_face_is_the_sky_and_the_bottom_the_darker_ground() {
        let sky = Sky::new(2.5, Vec3::new(0.3, 0.6, -0.5));
        let faces = faces(&SkySource::Preetham(sky.clone(), 0.1), 8);
        assert_eq!(faces.len(), 6 * 64);
        let uniform = super::faces(&SkySource::Uniform(0.5), 8);
        assert!(uniform.iter().all(|c| *c == DVec3::splat(0.5)));
        let mean = |face: usize| faces[face * 64..(face + 1) * 64].iter().sum::<DVec3>() / 64.0;
        let (top, bottom) = (mean(2), mean(3));
        assert!(top.y > bottom.y, "{top:?} {bottom:?}");
        assert!(
            faces
                .iter()
                .all(|c| c.is_finite() && c.min_element() >= 0.0)
        );
        // The zenith texel of the top face is the zenith's value.
        let z = sky_radiance(&sky, DVec3::Y, 0.1);
        assert!((z - sky.radiance(DVec3::Y) * 0.1).length() < 1e-12);
    }
}
