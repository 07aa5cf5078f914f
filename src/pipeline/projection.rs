//! Section 2.2.3: the projections, as the book writes them (to normalized device coordinates
//! in the cube [-1, 1]^3, looking down -z): orthographic (the matrix O), perspective (eq. 2.5),
//! and oblique (parallel rays not orthogonal to the image plane: a shear, then O). Also what
//! wgpu needs on top (its window depth runs 0..1, not -1..1) and reverse Z.

use bevy::math::{Mat4, Vec3, Vec4};

/// The matrix O: the box l..r, b..t, -n..-f (eye space) onto the NDC cube.
pub fn orthographic(l: f32, r: f32, b: f32, t: f32, n: f32, f: f32) -> Mat4 {
    Mat4::from_cols(
        Vec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
        Vec4::new(0.0, 2.0 / (t - b), 0.0, 0.0),
        Vec4::new(0.0, 0.0, -2.0 / (f - n), 0.0),
        Vec4::new(
            -(r + l) / (r - l),
            -(t + b) / (t - b),
            -(f + n) / (f - n),
            1.0,
        ),
    )
}

/// Eq. 2.5: `alpha` the field of view in y (radians), `a` the aspect ratio (width over height),
/// `n` and `f` the near and far planes.
pub fn perspective(alpha: f32, a: f32, n: f32, f: f32) -> Mat4 {
    let cot = 1.0 / (alpha * 0.5).tan();
    Mat4::from_cols(
        Vec4::new(cot / a, 0.0, 0.0, 0.0),
        Vec4::new(0.0, cot, 0.0, 0.0),
        Vec4::new(0.0, 0.0, (n + f) / (n - f), -1.0),
        Vec4::new(0.0, 0.0, 2.0 * n * f / (n - f), 0.0),
    )
}

/// The shear of an oblique projection: a point at eye depth z moves by `strength * -z` in the
/// direction `angle` (radians) in the image plane, so the viewing rays, parallel, meet the
/// image plane obliquely (strength 1 at 45 degrees: cavalier; 0.5 at 63.4: cabinet).
pub fn oblique_shear(angle: f32, strength: f32) -> Mat4 {
    let (s, c) = angle.sin_cos();
    Mat4::from_cols(
        Vec4::X,
        Vec4::Y,
        Vec4::new(-strength * c, -strength * s, 1.0, 0.0),
        Vec4::W,
    )
}

/// An oblique projection: the shear, then O.
pub fn oblique(o: Mat4, angle: f32, strength: f32) -> Mat4 {
    o * oblique_shear(angle, strength)
}

/// From the book's NDC depth (-1..1) to wgpu's clip depth (0..1): z' = (z + w) / 2; with
/// `reverse`, z' = (w - z) / 2, so that the near plane is at 1 and the far at 0.
pub fn to_wgpu_depth(reverse: bool) -> Mat4 {
    let k = if reverse { -0.5 } else { 0.5 };
    Mat4::from_cols(
        Vec4::X,
        Vec4::Y,
        Vec4::new(0.0, 0.0, k, 0.0),
        Vec4::new(0.0, 0.0, 0.5, 1.0),
    )
}

/// Clip coordinates, then the w divide: the point in NDC (`None` behind the eye, w <= 0).
pub fn project(p: Mat4, eye: Vec3) -> Option<Vec3> {
    let c = p * eye.extend(1.0);
    (c.w > 0.0).then(|| c.truncate() / c.w)
}

/// The view volume's eight corners in eye space (the NDC cube's corners taken back through
/// `p`): near plane first, then far, each (-x -y), (x -y), (x y), (-x y).
pub fn frustum_corners(p: Mat4) -> [Vec3; 8] {
    let inv = p.inverse();
    let mut out = [Vec3::ZERO; 8];
    for (i, corner) in out.iter_mut().enumerate() {
        let z = if i < 4 { -1.0 } else { 1.0 };
        let (x, y) = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][i % 4];
        let h = inv * Vec4::new(x, y, z, 1.0);
        *corner = h.truncate() / h.w;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        a.distance(b) < 1e-4
    }

    #[test]
    fn o_maps_the_view_box_corner_r_t_minus_f_to_one_one_one() {
        let o = orthographic(-2.0, 3.0, -1.0, 4.0, 0.5, 10.0);
        assert!(close(
            project(o, Vec3::new(3.0, 4.0, -10.0)).unwrap(),
            Vec3::ONE
        ));
        assert!(close(
            project(o, Vec3::new(-2.0, -1.0, -0.5)).unwrap(),
            Vec3::NEG_ONE
        ));
    }

    #[test]
    fn eq_2_5_maps_the_frustum_onto_the_cube_and_is_glams_gl_perspective() {
        let (alpha, a, n, f) = (60f32.to_radians(), 16.0 / 9.0, 0.5, 50.0);
        let p = perspective(alpha, a, n, f);
        let h = n * (alpha * 0.5).tan();
        assert!(close(
            project(p, Vec3::new(h * a, h, -n)).unwrap(),
            Vec3::new(1.0, 1.0, -1.0)
        ));
        let hf = f * (alpha * 0.5).tan();
        assert!(close(
            project(p, Vec3::new(-hf * a, hf, -f)).unwrap(),
            Vec3::new(-1.0, 1.0, 1.0)
        ));
        let gl = Mat4::perspective_rh_gl(alpha, a, n, f);
        assert!(p.abs_diff_eq(gl, 1e-5), "{p} against {gl}");
        // Depth is far from uniform: the middle of the range is already close to the far end.
        let mid = project(p, Vec3::new(0.0, 0.0, -(n + f) * 0.5)).unwrap().z;
        assert!(mid > 0.95, "{mid}");
        let corners = frustum_corners(p);
        assert!(close(corners[2], Vec3::new(h * a, h, -n)));
        assert!(
            corners[4].distance(Vec3::new(-hf * a, -hf, -f)) < 1e-3,
            "{}",
            corners[4]
        );
    }

    #[test]
    fn an_oblique_projection_has_parallel_rays_that_meet_the_image_plane_obliquely() {
        let o = orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0);
        let p = oblique(o, 45f32.to_radians(), 1.0);
        // Two points on one ray (the direction the shear undoes) land on one spot.
        let ray = Vec3::new(45f32.to_radians().cos(), 45f32.to_radians().sin(), 1.0);
        let a = Vec3::new(0.2, 0.1, -1.0);
        let (pa, pb) = (project(p, a).unwrap(), project(p, a - ray * 3.0).unwrap());
        assert!((pa.truncate() - pb.truncate()).length() < 1e-5);
        assert!(
            ray.truncate().length() > 0.5,
            "not along -z: not orthographic"
        );
        assert_eq!(oblique(o, 0.3, 0.0), o);
    }

    #[test]
    fn wgpu_depth_runs_from_zero_at_near_to_one_at_far_or_back_reversed() {
        let p = perspective(1.0, 1.0, 1.0, 100.0);
        for (reverse, near, far) in [(false, 0.0, 1.0), (true, 1.0, 0.0)] {
            let q = to_wgpu_depth(reverse) * p;
            assert!((project(q, Vec3::new(0.0, 0.0, -1.0)).unwrap().z - near).abs() < 1e-5);
            assert!((project(q, Vec3::new(0.0, 0.0, -100.0)).unwrap().z - far).abs() < 1e-4);
        }
        assert!(
            project(p, Vec3::new(0.0, 0.0, 1.0)).is_none(),
            "behind the eye"
        );
    }
}
