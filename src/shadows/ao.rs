//! Screen-space ambient occlusion after Alchemy AO, the book's eq. 8.2 (McGuire et al. 2011):
//! for the G-buffer point p with eye-space normal n, N points q_i of the G-buffer near p's
//! pixel give v_i = q_i - p and
//!
//! A(p) = 1 + beta - sigma / N * sum_i max(0, 1 - (|v_i| / R)^2) max(0, v_i / |v_i| . n),
//!
//! raised to the contrast k and kept in [0, 1 + beta] (sigma = k = 1 is eq. 8.2 as printed;
//! the default sigma = 2 is Alchemy AO's own 2 sigma / N with sigma = 1, which makes a right-angled
//! corner clearly darker).
//! The points are read at the offsets of a disc of points (a Vogel spiral, turned by a
//! per-pixel angle) whose window radius is R projected at p's depth: inversely proportional to
//! the distance to the eye, the book's improvement on a fixed `WIN_RADIUS`. Plain math, the CPU
//! reference of `shaders/shadows/ao.wgsl`.

use bevy::math::{IVec2, Vec2, Vec3};
#[cfg(test)]
use bevy::prelude::default;
use std::f32::consts::PI;

/// The golden angle, radians: the turn between successive points of the spiral.
pub const GOLDEN_ANGLE: f32 = 2.399_963_1;

/// The constants of eq. 8.2 and of the sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoSettings {
    /// N, disc points a pixel.
    pub samples: u32,
    /// R, world (eye-space) units.
    pub radius: f32,
    /// The window radius as a multiple of R projected at the pixel's depth.
    pub window_scale: f32,
    /// beta, the small brightening.
    pub bias: f32,
    /// sigma, scaling the occlusion sum.
    pub intensity: f32,
    /// k, the exponent.
    pub contrast: f32,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self {
            samples: 16,
            radius: 1.0,
            window_scale: 1.0,
            bias: 0.02,
            intensity: 2.0,
            contrast: 1.0,
        }
    }
}

/// Disc point `i` of `n` in the unit disc (a Vogel spiral: radius sqrt((i + 1/2) / n), angle i
/// times the golden angle), turned by `turn` radians.
pub fn disc_point(i: u32, n: u32, turn: f32) -> Vec2 {
    let r = ((i as f32 + 0.5) / n.max(1) as f32).sqrt();
    let a = i as f32 * GOLDEN_ANGLE + turn;
    Vec2::new(a.cos(), a.sin()) * r
}

/// The per-pixel turn of the disc (radians), a hash of the pixel's coordinates, the same on
/// the GPU (`ao.wgsl`'s `pixel_turn`).
pub fn pixel_turn(px: IVec2) -> f32 {
    let mut h = (px.x as u32).wrapping_mul(73_856_093) ^ (px.y as u32).wrapping_mul(19_349_663);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 / 16_777_216.0 * 2.0 * PI
}

/// The window radius in pixels of the G-buffer for a point at eye-space depth `-z`: R projected
/// by a perspective with `clip_y` = clip_from_view's (1, 1) (the cotangent of half the vertical
/// field of view) onto a view `height` pixels tall, times `window_scale`.
pub fn window_radius(settings: &AoSettings, z: f32, clip_y: f32, height: f32) -> f32 {
    settings.window_scale * settings.radius * clip_y * height * 0.5 / (-z).max(1e-3)
}

/// One point's share of the occlusion: max(0, 1 - (|v| / R)^2) max(0, v / |v| . n).
pub fn occlusion_term(v: Vec3, n: Vec3, radius: f32) -> f32 {
    let d = v.length();
    if d < 1e-6 {
        return 0.0;
    }
    let fall = (1.0 - (d / radius.max(1e-6)).powi(2)).max(0.0);
    fall * (v / d).dot(n).max(0.0)
}

/// Eq. 8.2 at pixel `px` of a G-buffer `size` pixels large, whose `gbuffer(pixel)` gives the
/// eye-space position and normal of geometry (None for the background, which occludes
/// nothing). The background itself gets 1.
pub fn ambient_occlusion(
    gbuffer: &impl Fn(IVec2) -> Option<(Vec3, Vec3)>,
    px: IVec2,
    size: IVec2,
    clip_y: f32,
    s: &AoSettings,
) -> f32 {
    let Some((p, n)) = gbuffer(px) else {
        return 1.0;
    };
    let win = window_radius(s, p.z, clip_y, size.y as f32);
    let turn = pixel_turn(px);
    let count = s.samples.max(1);
    let mut sum = 0.0;
    for i in 0..count {
        let o = disc_point(i, count, turn) * win;
        let q = (px.as_vec2() + o)
            .round()
            .as_ivec2()
            .clamp(IVec2::ZERO, size - 1);
        if q == px {
            continue;
        }
        if let Some((qp, _)) = gbuffer(q) {
            sum += occlusion_term(qp - p, n, s.radius);
        }
    }
    let a = (1.0 + s.bias - s.intensity * sum / count as f32).clamp(0.0, 1.0 + s.bias);
    a.powf(s.contrast)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at the origin looking down -z at the plane y = -1 (normals +y), with a
    /// perspective of 90 degrees vertically over `size` pixels; optionally a wall x = `wall`
    /// (normals -x) standing on it.
    fn scene(size: IVec2, wall: Option<f32>) -> impl Fn(IVec2) -> Option<(Vec3, Vec3)> {
        move |px: IVec2| {
            let ndc = Vec2::new(
                2.0 * (px.x as f32 + 0.5) / size.x as f32 - 1.0,
                1.0 - 2.0 * (px.y as f32 + 0.5) / size.y as f32,
            );
            let aspect = size.x as f32 / size.y as f32;
            let ray = Vec3::new(ndc.x * aspect, ndc.y, -1.0);
            let mut best: Option<(f32, Vec3)> = None;
            if ray.y < 0.0 {
                best = Some((-1.0 / ray.y, Vec3::Y));
            }
            if let Some(x) = wall
                && ray.x > 0.0
            {
                let t = x / ray.x;
                let hit = ray * t;
                if hit.y >= -1.0 && best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, -Vec3::X));
                }
            }
            best.map(|(t, n)| (ray * t, n))
        }
    }

    #[test]
    fn an_open_plane_is_unoccluded_and_the_inside_of_a_corner_is_darker() {
        let size = IVec2::new(160, 90);
        // R half the camera's height above the floor.
        let s = AoSettings {
            radius: 0.5,
            ..default()
        };
        let plane = scene(size, None);
        // Rows below the horizon: within 0.05 of 1 (1 + beta exactly: nothing occludes).
        for px in [IVec2::new(80, 70), IVec2::new(20, 85), IVec2::new(150, 60)] {
            let a = ambient_occlusion(&plane, px, size, 1.0, &s);
            assert!((a - 1.0).abs() < 0.05, "{px}: {a}");
        }
        // The corner where the wall x = 1 meets the plane, seen at its foot.
        let corner = scene(size, Some(1.0));
        let foot = (0..size.x)
            .map(|x| IVec2::new(x, 80))
            .filter(|p| corner(*p).is_some_and(|(q, n)| n == Vec3::Y && q.x > 0.85))
            .min_by_key(|p| p.x)
            .expect("floor pixels near the wall");
        let a = ambient_occlusion(&corner, foot, size, 1.0, &s);
        let printed = ambient_occlusion(
            &corner,
            foot,
            size,
            1.0,
            &AoSettings {
                intensity: 1.0,
                ..s
            },
        );
        println!("the inside of the corner: A = {a} (eq. 8.2 as printed: {printed})");
        assert!(a < 0.85, "the inside of the corner: {a}");
        assert!(printed < 0.95 && printed > a);
        // Away from the wall the floor is open again.
        let far = ambient_occlusion(&corner, IVec2::new(20, 80), size, 1.0, &s);
        assert!(far > 0.97, "{far}");
    }

    #[test]
    fn the_window_shrinks_with_depth_and_the_disc_stays_in_the_unit_disc() {
        let s = AoSettings {
            radius: 0.5,
            ..default()
        };
        let near = window_radius(&s, -2.0, 1.0, 720.0);
        let far = window_radius(&s, -8.0, 1.0, 720.0);
        assert!((near / far - 4.0).abs() < 1e-4);
        // R = 0.5 at depth 2 in a 90 degree view 720 pixels tall: 0.25 of half the height.
        assert!((near - 90.0).abs() < 1e-3);
        let n = 32;
        let mut mean = Vec2::ZERO;
        for i in 0..n {
            let p = disc_point(i, n, 0.7);
            assert!(p.length() <= 1.0);
            mean += p;
        }
        assert!((mean / n as f32).length() < 0.1, "spread evenly");
        assert!(occlusion_term(Vec3::new(0.0, 0.6, 0.0), Vec3::Y, 0.5) == 0.0);
        assert!((occlusion_term(Vec3::new(0.0, 0.25, 0.0), Vec3::Y, 0.5) - 0.75).abs() < 1e-6);
        assert_eq!(occlusion_term(Vec3::new(0.0, -0.2, 0.0), Vec3::Y, 0.5), 0.0);
    }
}
