//! Section 2.3: rasterization and the interpolation of attributes. Signed areas and
//! barycentric coordinates (eq. 2.8), linear interpolation in window space (eq. 2.9), the
//! perspective-correct interpolation (eq. 2.10) and the weight in clip coordinates that it
//! amounts to (eq. 2.11), and a small CPU rasterizer of a checkered quad in either mode: the
//! reference that the GPU's pictures of Fig. 2.19 are compared with.

use bevy::math::{Mat4, Vec2, Vec3};

/// How attributes are interpolated across a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Eq. 2.10: divided by w at the vertices, the result by the interpolated 1/w.
    Perspective,
    /// Eq. 2.9 in window space: what WGSL's `@interpolate(linear)` does (Fig. 2.19, right).
    Affine,
}

/// The signed area of the triangle `p0 p1 p2`: positive when counter-clockwise.
pub fn signed_area(p0: Vec2, p1: Vec2, p2: Vec2) -> f32 {
    0.5 * (p1 - p0).perp_dot(p2 - p0)
}

/// Eq. 2.8: the barycentric coordinates of `q` in `p0 p1 p2` (they sum to 1; all positive
/// inside). `None` for a triangle without area.
pub fn barycentric(q: Vec2, p0: Vec2, p1: Vec2, p2: Vec2) -> Option<Vec3> {
    let a = signed_area(p0, p1, p2);
    if a.abs() < 1e-12 {
        return None;
    }
    Some(
        Vec3::new(
            signed_area(q, p1, p2),
            signed_area(p0, q, p2),
            signed_area(p0, p1, q),
        ) / a,
    )
}

/// Is `q` inside (or on the edge of) the triangle whose barycentric coordinates these are?
pub fn inside(b: Vec3) -> bool {
    b.min_element() >= 0.0
}

/// Eq. 2.9: `b0 f0 + b1 f1 + b2 f2`.
pub fn interpolate<T>(b: Vec3, f: [T; 3]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    f[0] * b.x + f[1] * b.y + f[2] * b.z
}

/// Eq. 2.10: the perspective-correct interpolation, with the vertices' clip w.
pub fn interpolate_perspective<T>(b: Vec3, f: [T; 3], w: [f32; 3]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let k = Vec3::new(b.x / w[0], b.y / w[1], b.z / w[2]);
    let sum = k.x + k.y + k.z;
    interpolate(k / sum, f)
}

/// Eq. 2.11: the weight `beta` in clip coordinates of the point whose weight in NDC (window
/// space) is `alpha`, between ends of clip w `w0` and `w1`.
pub fn clip_weight(alpha: f32, w0: f32, w1: f32) -> f32 {
    alpha * w0 / (w1 - alpha * (w1 - w0))
}

/// A quad to rasterize: its corners in world space (counter-clockwise), their texture
/// coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Quad {
    pub corners: [Vec3; 4],
    pub uv: [Vec2; 4],
}

/// The checkerboard of `checks` x `checks` squares at texture coordinates `uv`: 1 or 0.
pub fn checker(uv: Vec2, checks: f32) -> f32 {
    let c = (uv * checks).floor();
    if (c.x + c.y).rem_euclid(2.0) < 0.5 {
        1.0
    } else {
        0.0
    }
}

/// Rasterizes `quad` seen through `clip_from_world` into a `w` x `h` image of the checker's
/// values (`None` where the quad does not cover the pixel's centre), with the attribute
/// interpolated as `mode` says. Rows from the top, as images are stored.
pub fn rasterize_quad(
    quad: &Quad,
    clip_from_world: Mat4,
    w: u32,
    h: u32,
    checks: f32,
    mode: Interpolation,
) -> Vec<Option<f32>> {
    let clip: Vec<_> = quad
        .corners
        .iter()
        .map(|c| clip_from_world * c.extend(1.0))
        .collect();
    // Eq. 2.7, with y down for the image's rows.
    let window: Vec<Vec2> = clip
        .iter()
        .map(|c| {
            let n = c.truncate() / c.w;
            Vec2::new(w as f32 * (n.x + 1.0) * 0.5, h as f32 * (1.0 - n.y) * 0.5)
        })
        .collect();
    let mut out = vec![None; (w * h) as usize];
    for tri in [[0, 1, 2], [0, 2, 3]] {
        let p = tri.map(|i| window[i]);
        let ws = tri.map(|i| clip[i].w);
        let uv = tri.map(|i| quad.uv[i]);
        if ws.iter().any(|w| *w <= 0.0) {
            continue;
        }
        let lo = p[0].min(p[1]).min(p[2]).max(Vec2::ZERO).floor();
        let hi = p[0]
            .max(p[1])
            .max(p[2])
            .min(Vec2::new(w as f32, h as f32))
            .ceil();
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                // Pixel centres are at the half-integers (section 2.3.1).
                let q = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let Some(b) = barycentric(q, p[0], p[1], p[2]) else {
                    continue;
                };
                if !inside(b) {
                    continue;
                }
                let t = match mode {
                    Interpolation::Affine => interpolate(b, uv),
                    Interpolation::Perspective => interpolate_perspective(b, uv, ws),
                };
                out[(y * w + x) as usize] = Some(checker(t, checks));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barycentric_coordinates_sum_to_one_and_are_negative_outside() {
        let (p0, p1, p2) = (Vec2::ZERO, Vec2::new(4.0, 0.0), Vec2::new(0.0, 4.0));
        assert!(signed_area(p0, p1, p2) > 0.0);
        assert!(signed_area(p0, p2, p1) < 0.0);
        let b = barycentric(Vec2::new(1.0, 1.0), p0, p1, p2).unwrap();
        assert!((b - Vec3::new(0.5, 0.25, 0.25)).length() < 1e-6);
        assert!(inside(b));
        let out = barycentric(Vec2::new(3.0, 3.0), p0, p1, p2).unwrap();
        assert!(!inside(out));
        assert!((out.x + out.y + out.z - 1.0).abs() < 1e-6);
        assert_eq!(barycentric(Vec2::ONE, p0, p0, p1), None);
        assert_eq!(interpolate(b, [1.0, 0.0, 0.0]), 0.5);
    }

    #[test]
    fn eq_2_10_is_eq_2_11s_weight_in_clip_space() {
        // A segment from w0 = 1 to w1 = 4: the window-space midpoint is a quarter of the way
        // in clip (eye) space, nearer the eye.
        let (w0, w1) = (1.0, 4.0);
        let beta = clip_weight(0.5, w0, w1);
        assert!((beta - 0.2).abs() < 1e-6, "{beta}");
        let f = interpolate_perspective(Vec3::new(0.5, 0.5, 0.0), [0.0, 1.0, 0.0], [w0, w1, 1.0]);
        assert!((f - beta).abs() < 1e-6);
        // Equal w: no difference between the two.
        let b = Vec3::new(0.2, 0.3, 0.5);
        assert!(
            (interpolate_perspective(b, [1.0, 2.0, 3.0], [2.0; 3])
                - interpolate(b, [1.0, 2.0, 3.0]))
            .abs()
                < 1e-6
        );
    }

    #[test]
    fn a_plane_at_a_grazing_angle_differs_between_the_two_modes_only_where_w_varies() {
        let quad = Quad {
            corners: [
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, -9.0),
                Vec3::new(-1.0, 0.0, -9.0),
            ],
            uv: [
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ],
        };
        let view = Mat4::look_at_rh(Vec3::new(0.0, 1.0, 2.5), Vec3::new(0.0, 0.0, -2.0), Vec3::Y);
        let p = Mat4::perspective_rh(1.0, 1.0, 0.1, 50.0) * view;
        let a = rasterize_quad(&quad, p, 64, 64, 8.0, Interpolation::Affine);
        let q = rasterize_quad(&quad, p, 64, 64, 8.0, Interpolation::Perspective);
        let covered = a.iter().filter(|v| v.is_some()).count();
        assert!(covered > 500, "{covered}");
        assert_eq!(
            covered,
            q.iter().filter(|v| v.is_some()).count(),
            "the same pixels"
        );
        let differ = a.iter().zip(&q).filter(|(x, y)| x != y).count();
        assert!(differ > covered / 10, "{differ} of {covered}");
        // Seen head on (w the same at every corner: an orthographic view), the two agree.
        let o = Mat4::orthographic_rh(-2.0, 2.0, -2.0, 2.0, 0.1, 50.0)
            * Mat4::look_at_rh(
                Vec3::new(0.0, 5.0, -4.0),
                Vec3::new(0.0, 0.0, -4.0),
                Vec3::NEG_Z,
            );
        assert_eq!(
            rasterize_quad(&quad, o, 32, 32, 8.0, Interpolation::Affine),
            rasterize_quad(&quad, o, 32, 32, 8.0, Interpolation::Perspective)
        );
    }
}
