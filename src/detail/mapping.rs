//! Normal, parallax and steep parallax mapping on the CPU (sections 10.3 and 10.4), the
//! reference of `shaders/detail/room.wgsl`.
//!
//! Tangent space is (T, B, N) = (dS/du, dS/dv, N) as unit vectors (eq. 10.2). Heights are in
//! texture-coordinate units: the relief is `depth_scale * h(u, v)` high, `h` the height map in
//! 0..1, so a relief of 0.04 on a 1 m tile is 4 cm. The rendered surface is the top (h = 1).

use super::heightmap::HeightMap;
use bevy::math::{Vec2, Vec3};

/// How the room's surfaces are drawn (`detail.mode`).
#[derive(bevy::prelude::Reflect, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Mode {
    /// The colour texture, the mesh's own normal.
    Flat,
    /// The normal from the height map by central differences (eq. 10.2-10.3).
    Normal,
    /// Classic parallax: one offset by the height under the fragment (eq. 10.4), then the
    /// normal there.
    Parallax,
    /// Steep parallax: march the tangent-space view ray through the height field (eq. 10.5),
    /// refine between the last two steps, then the normal there.
    #[default]
    Steep,
    /// The number of steep parallax steps as a grey level (steps / max_steps), Part 2's view.
    Steps,
    /// A finely tessellated copy of each surface, its vertices moved in by the height map in
    /// the vertex shader, the normal from the height map.
    Displacement,
}

impl Mode {
    /// The index the shader switches on.
    pub fn index(self) -> u32 {
        match self {
            Mode::Flat => 0,
            Mode::Normal => 1,
            Mode::Parallax => 2,
            Mode::Steep => 3,
            Mode::Steps => 4,
            Mode::Displacement => 5,
        }
    }
}

/// dh/du and dh/dv at `uv` by central differences over one texel (eq. 10.3), of the scaled
/// relief `depth_scale * h`.
pub fn gradient(map: &HeightMap, uv: Vec2, depth_scale: f32) -> Vec2 {
    let delta = 1.0 / map.size as f32;
    let du = map.sample(uv + Vec2::new(delta, 0.0)) - map.sample(uv - Vec2::new(delta, 0.0));
    let dv = map.sample(uv + Vec2::new(0.0, delta)) - map.sample(uv - Vec2::new(0.0, delta));
    Vec2::new(du, dv) * depth_scale / (2.0 * delta)
}

/// The tangent-space normal at `uv` (eq. 10.2 with T = x, B = y, N = z): N - dh/du T - dh/dv B,
/// normalised.
pub fn tangent_normal(map: &HeightMap, uv: Vec2, depth_scale: f32) -> Vec3 {
    let g = gradient(map, uv, depth_scale);
    Vec3::new(-g.x, -g.y, 1.0).normalize()
}

/// Eye-to-fragment direction `d` (unit, world space) into tangent space: (T.d, B.d, N.d).
pub fn to_tangent(d: Vec3, t: Vec3, b: Vec3, n: Vec3) -> Vec3 {
    Vec3::new(t.dot(d), b.dot(d), n.dot(d))
}

/// Classic parallax mapping (eq. 10.4): from the top at `uv`, follow the tangent-space ray
/// `d_ts` (pointing into the surface, z < 0) down by the height missing under `uv`.
pub fn parallax(map: &HeightMap, uv: Vec2, d_ts: Vec3, depth_scale: f32) -> Vec2 {
    let missing = depth_scale * (1.0 - map.sample(uv));
    let t = missing / (-d_ts.z).max(0.05);
    uv + t * Vec2::new(d_ts.x, d_ts.y)
}

/// Where steep parallax mapping ends and how many steps it took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct March {
    pub uv: Vec2,
    /// Steps taken (1 on a flat map: the first step is already below the surface).
    pub steps: u32,
    /// Did the ray reach the height field within `max_steps`?
    pub hit: bool,
}

/// Steep parallax mapping (eq. 10.5): u^{i+1} = u^i + s d_ts from (uv, depth_scale) until the
/// ray's height is below the field's, each step `step_length` texels long; then the crossing
/// between the last two points, where the height difference changes sign.
pub fn steep(
    map: &HeightMap,
    uv: Vec2,
    d_ts: Vec3,
    depth_scale: f32,
    step_length: f32,
    max_steps: u32,
) -> March {
    let d = d_ts.normalize_or(Vec3::NEG_Z);
    let step = d * (step_length.max(0.01) / map.size as f32);
    let mut p = Vec3::new(uv.x, uv.y, depth_scale);
    let height = |p: Vec3| depth_scale * map.sample(Vec2::new(p.x, p.y));
    let mut steps = 0;
    while steps < max_steps && p.z >= height(p) {
        p += step;
        steps += 1;
    }
    let hit = p.z < height(p);
    if !hit || steps == 0 {
        return March {
            uv: Vec2::new(p.x, p.y),
            steps,
            hit,
        };
    }
    // Refinement: the zero of (ray height - field height), linear between the two points.
    let before = p - step;
    let a = before.z - height(before);
    let b = p.z - height(p);
    let w = (a / (a - b)).clamp(0.0, 1.0);
    let q = before + step * w;
    March {
        uv: Vec2::new(q.x, q.y),
        steps,
        hit,
    }
}

/// The steps view's grey level: steps / max_steps.
pub fn steps_grey(steps: u32, max_steps: u32) -> f32 {
    (steps as f32 / max_steps.max(1) as f32).clamp(0.0, 1.0)
}

/// A tangent-space normal map of the height map (rgba8, rgb = n / 2 + 1/2) in the convention
/// of Bevy's and the core G-buffer's normal maps, whose green axis runs against v.
pub fn normal_map_rgba(map: &HeightMap, depth_scale: f32) -> Vec<u8> {
    let n = map.size;
    let mut out = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let uv = Vec2::new((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
            let t = tangent_normal(map, uv, depth_scale);
            let enc = |c: f32| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
            out.extend_from_slice(&[enc(t.x), enc(-t.y), enc(t.z), 255]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::TAU;

    fn from_fn(size: u32, f: impl Fn(f32, f32) -> f32) -> HeightMap {
        let mut heights = Vec::new();
        for y in 0..size {
            for x in 0..size {
                heights.push(f(
                    (x as f32 + 0.5) / size as f32,
                    (y as f32 + 0.5) / size as f32,
                ));
            }
        }
        HeightMap { size, heights }
    }

    #[test]
    fn the_normal_of_a_ramp_leans_against_its_slope() {
        // h = v rising by 1 over the tile (away from the seam, where it wraps).
        let map = from_fn(64, |_, v| v);
        let s = 0.05;
        let n = tangent_normal(&map, Vec2::new(0.3, 0.5), s);
        let want = Vec3::new(0.0, -s, 1.0).normalize();
        assert!(n.distance(want) < 1e-4, "{n} against {want}");
    }

    #[test]
    fn the_normal_of_a_sine_matches_its_derivative() {
        let map = from_fn(256, |u, _| 0.5 + 0.5 * (TAU * u).sin());
        let s = 0.02;
        for i in 0..16 {
            let u = i as f32 / 16.0 + 0.01;
            let n = tangent_normal(&map, Vec2::new(u, 0.5), s);
            let dh = s * 0.5 * TAU * (TAU * u).cos();
            let want = Vec3::new(-dh, 0.0, 1.0).normalize();
            assert!(n.distance(want) < 2e-3, "u {u}: {n} against {want}");
        }
    }

    #[test]
    fn steep_parallax_on_a_flat_map_takes_one_step_and_stays() {
        let map = HeightMap::constant(32, 1.0);
        let d = Vec3::new(0.6, 0.0, -0.8);
        let m = steep(&map, Vec2::new(0.5, 0.5), d, 0.05, 0.5, 64);
        assert_eq!((m.steps, m.hit), (1, true));
        assert!(m.uv.distance(Vec2::new(0.5, 0.5)) < 1e-4);
        assert!((steps_grey(m.steps, 64) - 1.0 / 64.0).abs() < 1e-6);
    }

    #[test]
    fn steep_parallax_finds_the_floor_of_a_pit_where_the_ray_meets_it() {
        // A pit: height 0 for u in 0.25..0.75, 1 elsewhere; a ray at 45 degrees from u = 0.3
        // sinks `depth_scale` and lands that far along u, in the texel the geometry predicts.
        let size = 128;
        let map = from_fn(
            size,
            |u, _| if (0.25..0.75).contains(&u) { 0.0 } else { 1.0 },
        );
        let s = 0.1;
        let d = Vec3::new(1.0, 0.0, -1.0).normalize();
        let m = steep(&map, Vec2::new(0.3, 0.5), d, s, 0.25, 1000);
        assert!(m.hit);
        let texel = (m.uv.x * size as f32).floor() as i32;
        assert_eq!(
            texel,
            ((0.3 + s) * size as f32).floor() as i32,
            "landed at u = {}",
            m.uv.x
        );
        // Steps: the 45-degree ray sinks 0.25/128 * 0.707 a step.
        let expected = (s / (0.25 / size as f32 * d.z.abs())).ceil() as u32;
        assert!(
            m.steps.abs_diff(expected) <= 1,
            "{} steps, about {expected} expected",
            m.steps
        );
        // A wall the ray runs into: from u = 0.7, it meets the pit's far side at u = 0.75.
        let w = steep(&map, Vec2::new(0.7, 0.5), d, s, 0.25, 1000);
        assert!(
            (w.uv.x - 0.75).abs() < 2.0 / size as f32,
            "met the wall at {}",
            w.uv.x
        );
        // Capped: too few steps do not reach the floor.
        let c = steep(&map, Vec2::new(0.3, 0.5), d, s, 0.25, 10);
        assert_eq!((c.steps, c.hit), (10, false));
    }

    #[test]
    fn classic_parallax_shifts_by_the_missing_height() {
        let map = HeightMap::constant(16, 0.5);
        let d = Vec3::new(0.6, 0.0, -0.8);
        let uv = parallax(&map, Vec2::new(0.5, 0.5), d, 0.1);
        // Half the relief (0.05) missing, the ray falls 0.8 per 0.6 along u.
        assert!((uv.x - (0.5 + 0.05 / 0.8 * 0.6)).abs() < 1e-5);
        let flat = HeightMap::constant(16, 1.0);
        assert_eq!(
            parallax(&flat, Vec2::new(0.2, 0.7), d, 0.1),
            Vec2::new(0.2, 0.7)
        );
    }

    #[test]
    fn the_normal_map_flips_green_for_bevy() {
        let map = from_fn(32, |_, v| v);
        let rgba = normal_map_rgba(&map, 0.05);
        let i = ((16 * 32 + 10) * 4) as usize;
        // n.y < 0 (leaning against +v) is stored as green above the middle.
        assert!(rgba[i + 1] > 128 && (rgba[i] as i32 - 128).abs() <= 1);
    }
}
