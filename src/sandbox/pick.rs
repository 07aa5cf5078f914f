//! Ray casts against meshes, in plain math: what the cursor points at.
//!
//! Bevy's own mesh ray cast lives in `bevy_picking`, which this build leaves out; the few
//! functions here are all the spawn palette and selection need.

use bevy::math::{Affine3A, Vec3};

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Ray parameter: the hit is at `origin + t * direction`.
    pub t: f32,
    /// Geometric normal of the hit triangle, in the ray's space, facing the ray.
    pub normal: Vec3,
}

/// Möller–Trumbore ray/triangle intersection, both sides. Returns the ray parameter.
pub fn ray_triangle(origin: Vec3, dir: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
    let e1 = b - a;
    let e2 = c - a;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some(t)
}

/// Slab test. Returns the entry parameter (0 when the origin is inside).
pub fn ray_aabb(origin: Vec3, dir: Vec3, min: Vec3, max: Vec3) -> Option<f32> {
    let inv = dir.recip();
    let t1 = (min - origin) * inv;
    let t2 = (max - origin) * inv;
    let tmin = t1.min(t2).max_element();
    let tmax = t1.max(t2).min_element();
    (tmax >= tmin.max(0.0)).then_some(tmin.max(0.0))
}

/// Where the ray meets the horizontal plane at height `y`, if in front of it.
pub fn ray_plane_y(origin: Vec3, dir: Vec3, y: f32) -> Option<f32> {
    if dir.y.abs() < 1e-9 {
        return None;
    }
    let t = (y - origin.y) / dir.y;
    (t > 0.0).then_some(t)
}

/// Nearest hit of a ray with a triangle list given by positions and optional indices.
pub fn ray_mesh(
    origin: Vec3,
    dir: Vec3,
    positions: &[[f32; 3]],
    indices: Option<&[u32]>,
) -> Option<RayHit> {
    let mut best: Option<RayHit> = None;
    let mut test = |a: Vec3, b: Vec3, c: Vec3| {
        if let Some(t) = ray_triangle(origin, dir, a, b, c)
            && best.is_none_or(|h| t < h.t)
        {
            let mut n = (b - a).cross(c - a).normalize_or_zero();
            if n.dot(dir) > 0.0 {
                n = -n;
            }
            best = Some(RayHit { t, normal: n });
        }
    };
    let p = |i: usize| Vec3::from_array(positions[i]);
    match indices {
        Some(idx) => {
            for tri in idx.chunks_exact(3) {
                let (i, j, k) = (tri[0] as usize, tri[1] as usize, tri[2] as usize);
                if i < positions.len() && j < positions.len() && k < positions.len() {
                    test(p(i), p(j), p(k));
                }
            }
        }
        None => {
            for tri in positions.chunks_exact(3) {
                test(
                    Vec3::from_array(tri[0]),
                    Vec3::from_array(tri[1]),
                    Vec3::from_array(tri[2]),
                );
            }
        }
    }
    best
}

/// A ray/mesh test in world space, for a mesh placed by `to_world`. Returns the world-space
/// distance along the (normalised) ray and the world-space normal.
pub fn ray_mesh_world(
    origin: Vec3,
    dir: Vec3,
    to_world: &Affine3A,
    bounds: (Vec3, Vec3),
    positions: &[[f32; 3]],
    indices: Option<&[u32]>,
) -> Option<RayHit> {
    let to_local = to_world.inverse();
    let lo = to_local.transform_point3(origin);
    // Not normalised on purpose: the parameter t then means the same along both rays.
    let ld = to_local.transform_vector3(dir);
    ray_aabb(lo, ld, bounds.0, bounds.1)?;
    let hit = ray_mesh(lo, ld, positions, indices)?;
    // Normals transform by the inverse transpose.
    let n = to_local.matrix3.transpose() * hit.normal;
    Some(RayHit {
        t: hit.t,
        normal: n.normalize_or_zero(),
    })
}

/// Where a ray enters a box given in the space that `to_world` places, with the face's normal,
/// both in world space (the distance along the normalised world ray). A ray starting inside
/// hits at 0, facing back along the ray.
pub fn ray_box_world(
    origin: Vec3,
    dir: Vec3,
    to_world: &Affine3A,
    min: Vec3,
    max: Vec3,
) -> Option<RayHit> {
    let to_local = to_world.inverse();
    let lo = to_local.transform_point3(origin);
    // Not normalised, as in `ray_mesh_world`: t means the same along both rays.
    let ld = to_local.transform_vector3(dir);
    let t = ray_aabb(lo, ld, min, max)?;
    if t <= 0.0 {
        return Some(RayHit {
            t: 0.0,
            normal: -dir,
        });
    }
    // The face entered is the one whose slab the ray crossed last.
    let inv = ld.recip();
    let t1 = (min - lo) * inv;
    let t2 = (max - lo) * inv;
    let near = t1.min(t2);
    let axis = if near.x >= near.y && near.x >= near.z {
        0
    } else if near.y >= near.z {
        1
    } else {
        2
    };
    let mut n = Vec3::ZERO;
    n[axis] = -ld[axis].signum();
    let n = to_local.matrix3.transpose() * n;
    Some(RayHit {
        t,
        normal: n.normalize_or_zero(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Quat;

    #[test]
    fn triangle_hit_and_miss() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let t = ray_triangle(Vec3::new(0.2, 0.2, 5.0), Vec3::NEG_Z, a, b, c).unwrap();
        assert!((t - 5.0).abs() < 1e-6);
        assert!(ray_triangle(Vec3::new(0.8, 0.8, 5.0), Vec3::NEG_Z, a, b, c).is_none());
        assert!(
            ray_triangle(Vec3::new(0.2, 0.2, 5.0), Vec3::Z, a, b, c).is_none(),
            "behind"
        );
    }

    #[test]
    fn aabb_and_plane() {
        let t = ray_aabb(
            Vec3::new(0.0, 0.0, -5.0),
            Vec3::Z,
            Vec3::splat(-1.0),
            Vec3::ONE,
        )
        .unwrap();
        assert!((t - 4.0).abs() < 1e-6);
        assert!(
            ray_aabb(
                Vec3::new(3.0, 0.0, -5.0),
                Vec3::Z,
                Vec3::splat(-1.0),
                Vec3::ONE
            )
            .is_none()
        );
        let t = ray_plane_y(
            Vec3::new(0.0, 10.0, 0.0),
            Vec3::new(0.0, -1.0, 1.0).normalize(),
            0.0,
        )
        .unwrap();
        assert!((t - 10.0 * 2f32.sqrt()).abs() < 1e-4);
        assert!(ray_plane_y(Vec3::new(0.0, 10.0, 0.0), Vec3::Y, 0.0).is_none());
    }

    #[test]
    fn nearest_of_two_quads_in_world_space() {
        // Two unit quads at z = 0 and z = -1, indexed; moved by a transform.
        let positions = [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [-1.0, -1.0, -1.0],
            [1.0, -1.0, -1.0],
            [1.0, 1.0, -1.0],
            [-1.0, 1.0, -1.0],
        ];
        let indices = [0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7];
        let to_world = Affine3A::from_scale_rotation_translation(
            Vec3::splat(2.0),
            Quat::from_rotation_y(std::f32::consts::PI),
            Vec3::new(0.0, 0.0, -10.0),
        );
        let bounds = (Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 0.0));
        let hit = ray_mesh_world(
            Vec3::ZERO,
            Vec3::NEG_Z,
            &to_world,
            bounds,
            &positions,
            Some(&indices),
        )
        .unwrap();
        // Rotated by pi, the z = -1 quad faces the origin at world z = -8.
        assert!((hit.t - 8.0).abs() < 1e-4, "t = {}", hit.t);
        assert!(hit.normal.abs_diff_eq(Vec3::Z, 1e-4), "{:?}", hit.normal);
    }

    #[test]
    fn a_moved_box_is_entered_through_the_face_the_ray_meets() {
        let to_world = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 1.0, 1.0),
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::new(0.0, 0.0, -10.0),
        );
        // The unit box scaled 2x in its own x, then turned: z from -11 to -9, x from -0.5 to 0.5.
        let hit = ray_box_world(
            Vec3::ZERO,
            Vec3::NEG_Z,
            &to_world,
            Vec3::splat(-0.5),
            Vec3::splat(0.5),
        )
        .unwrap();
        assert!((hit.t - 9.0).abs() < 1e-4, "t = {}", hit.t);
        assert!(hit.normal.abs_diff_eq(Vec3::Z, 1e-4), "{:?}", hit.normal);
        let beside = ray_box_world(
            Vec3::new(0.7, 0.0, 0.0),
            Vec3::NEG_Z,
            &to_world,
            Vec3::splat(-0.5),
            Vec3::splat(0.5),
        );
        assert!(beside.is_none(), "{beside:?}");
        let inside = ray_box_world(
            Vec3::new(0.0, 0.0, -10.0),
            Vec3::X,
            &to_world,
            Vec3::splat(-0.5),
            Vec3::splat(0.5),
        )
        .unwrap();
        assert_eq!(inside.t, 0.0);
    }
}
