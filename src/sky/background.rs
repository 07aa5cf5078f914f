//! The sky as the background (the book's Part 1): each pixel's eye ray in world space from the
//! inverse of the projection times the view's rotation, looked up in a cube; and the
//! latitude-longitude layout of Fig. 9.5 and 9.6. Plain math, the CPU reference of
//! `shaders/sky/background.wgsl`; the pass itself is [`super::background_render`].

use bevy::math::{Mat4, Quat, Vec2, Vec3, Vec4};
use bevy::prelude::*;
use std::f32::consts::PI;

/// Which cube the background shows (`sky.background`): the sky, or the irradiance (Part 2
/// recommends it as the background while debugging it); `sky.lat_long` shows it over the whole
/// view in latitude-longitude layout instead (Fig. 9.5, 9.6).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Background {
    #[default]
    Sky,
    Irradiance,
}

/// The inverse of the projection times the view's rotation (`ss_proj_view_inv` of the book,
/// without the view's translation): clip space to world directions from the eye.
pub fn world_from_clip_rotation(clip_from_view: Mat4, view_rotation: Quat) -> Mat4 {
    (clip_from_view * Mat4::from_quat(view_rotation.inverse())).inverse()
}

/// Pixel `px` (from the top left, its centre at +0.5) of a view of `size` pixels in normalized
/// device coordinates (y up).
pub fn pixel_to_ndc(px: Vec2, size: Vec2) -> Vec2 {
    let uv = (px + 0.5) / size.max(Vec2::ONE);
    Vec2::new(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y)
}

/// The world-space eye ray through `ndc`: the difference of the points at the far (z = 0,
/// reverse Z, at infinity for Bevy's perspective) and near (z = 1) planes, taken
/// homogeneously so that a far point at infinity works and an orthographic view gives its
/// forward axis everywhere.
pub fn eye_ray(world_from_clip: Mat4, ndc: Vec2) -> Vec3 {
    let far = world_from_clip * Vec4::new(ndc.x, ndc.y, 0.0, 1.0);
    let near = world_from_clip * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
    (far.truncate() * near.w - near.truncate() * far.w).normalize_or(Vec3::NEG_Z)
}

/// The direction at `uv` (0..1, from the top left) of a latitude-longitude image: across,
/// the azimuth from north clockwise (north, east, south, west, north); down, from the zenith
/// to the nadir. North is -z and east +x.
pub fn lat_long_direction(uv: Vec2) -> Vec3 {
    let azimuth = 2.0 * PI * uv.x;
    let theta = PI * uv.y.clamp(0.0, 1.0);
    Vec3::new(
        theta.sin() * azimuth.sin(),
        theta.cos(),
        -theta.sin() * azimuth.cos(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(looking: Vec3) -> (Mat4, Quat) {
        let t = Transform::from_xyz(3.0, 2.0, 5.0).looking_to(looking, Vec3::Y);
        let p = Mat4::perspective_infinite_reverse_rh(0.8, 16.0 / 9.0, 0.1);
        (world_from_clip_rotation(p, t.rotation), t.rotation)
    }

    #[test]
    fn the_centre_pixel_looks_along_the_cameras_forward_vector() {
        for looking in [
            Vec3::NEG_Z,
            Vec3::new(0.4, -0.3, 0.8),
            Vec3::new(-1.0, 0.6, 0.1),
        ] {
            let (m, rotation) = camera(looking);
            let size = Vec2::new(1280.0, 720.0);
            let centre = pixel_to_ndc(size / 2.0 - 0.5, size);
            assert!(centre.length() < 1e-6);
            let d = eye_ray(m, centre);
            let forward = rotation * Vec3::NEG_Z;
            assert!(d.distance(forward) < 1e-5, "{d} vs {forward}");
            assert!(forward.distance(looking.normalize()) < 1e-5);
            // The top right corner is up and to the right of forward.
            let corner = eye_ray(m, Vec2::ONE);
            let right = rotation * Vec3::X;
            let up = rotation * Vec3::Y;
            assert!(corner.dot(right) > 0.1 && corner.dot(up) > 0.1, "{corner}");
        }
        // Orthographic: forward everywhere.
        let t = Transform::default().looking_to(Vec3::new(1.0, -1.0, 0.0), Vec3::Y);
        let o = Mat4::orthographic_rh(-4.0, 4.0, -3.0, 3.0, 100.0, 0.1);
        let m = world_from_clip_rotation(o, t.rotation);
        for ndc in [Vec2::ZERO, Vec2::new(0.9, -0.7)] {
            assert!(eye_ray(m, ndc).distance(t.rotation * Vec3::NEG_Z) < 1e-5);
        }
    }

    #[test]
    fn the_lat_long_image_has_the_zenith_on_top_and_the_compass_across() {
        assert!(lat_long_direction(Vec2::new(0.3, 0.0)).distance(Vec3::Y) < 1e-6);
        assert!(lat_long_direction(Vec2::new(0.7, 1.0)).distance(Vec3::NEG_Y) < 1e-6);
        let horizon = |u: f32| lat_long_direction(Vec2::new(u, 0.5));
        assert!(horizon(0.0).distance(Vec3::NEG_Z) < 1e-6, "north");
        assert!(horizon(0.25).distance(Vec3::X) < 1e-6, "east");
        assert!(horizon(0.5).distance(Vec3::Z) < 1e-6, "south");
        assert!(horizon(0.75).distance(Vec3::NEG_X) < 1e-6, "west");
    }
}
