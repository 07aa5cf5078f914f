//! View-frustum culling with bounding spheres (section 6.4): the six planes of the frustum
//! from the clip-from-world matrix, and the conservative test that drops a sphere entirely
//! outside any one plane. The CPU path of the forest; `shaders/efficient/cull.wgsl` is the
//! same test on the GPU, which the tests compare with this one.

use bevy::math::{Mat4, Vec3, Vec4};

/// Six planes (xyz the inward unit normal, w the offset: inside where `n . p + w >= 0`).
/// A plane the projection does not have (the far plane of Bevy's infinite reverse-Z
/// perspective) is (0, 0, 0, 1), which keeps everything.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    pub planes: [Vec4; 6],
}

impl Frustum {
    /// From a clip-from-world matrix with depth in 0..1 (wgpu's clip space, reverse Z or not):
    /// left, right, bottom, top, and the two depth planes `z >= 0`, `z <= w`.
    pub fn from_clip_from_world(m: &Mat4) -> Self {
        let r = [m.row(0), m.row(1), m.row(2), m.row(3)];
        let raw = [
            r[3] + r[0],
            r[3] - r[0],
            r[3] + r[1],
            r[3] - r[1],
            r[2],
            r[3] - r[2],
        ];
        Self {
            planes: raw.map(|p| {
                let len = p.truncate().length();
                if len > 1e-6 { p / len } else { Vec4::W }
            }),
        }
    }

    /// Puts the far plane `far` along `forward` from `eye` (Bevy culls at its projection's
    /// `far`, though its infinite projection draws everything in front).
    pub fn set_far(&mut self, eye: Vec3, forward: Vec3, far: f32) {
        let f = forward.normalize_or(Vec3::NEG_Z);
        self.planes[4] = (-f).extend(f.dot(eye) + far);
    }

    /// Does the sphere (xyz centre, w radius) touch the frustum? Conservative: a sphere near a
    /// corner outside may pass, one that passes is never cut.
    pub fn touches(&self, sphere: Vec4) -> bool {
        let c = sphere.truncate().extend(1.0);
        self.planes.iter().all(|p| p.dot(c) >= -sphere.w)
    }

    /// The indices of the spheres that touch the frustum, in order.
    pub fn visible(&self, spheres: &[Vec4]) -> Vec<u32> {
        let mut out = Vec::with_capacity(spheres.len() / 2);
        out.extend(
            spheres
                .iter()
                .enumerate()
                .filter(|(_, s)| self.touches(**s))
                .map(|(i, _)| i as u32),
        );
        out
    }

    /// [`Frustum::visible`] on `threads` threads, in chunks; the same indices in the same order.
    pub fn visible_parallel(&self, spheres: &[Vec4], threads: usize) -> Vec<u32> {
        let threads = threads.max(1);
        if threads == 1 || spheres.len() < 20_000 {
            return self.visible(spheres);
        }
        let chunk = spheres.len().div_ceil(threads);
        let parts: Vec<Vec<u32>> = std::thread::scope(|s| {
            let handles: Vec<_> = spheres
                .chunks(chunk)
                .enumerate()
                .map(|(k, part)| {
                    s.spawn(move || {
                        let base = (k * chunk) as u32;
                        let mut v = self.visible(part);
                        for i in &mut v {
                            *i += base;
                        }
                        v
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_default())
                .collect()
        });
        parts.concat()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::math::Vec4Swizzles;

    /// Bevy's camera: infinite reverse-Z perspective, looking down -Z from the origin.
    fn camera(fov: f32, aspect: f32) -> Mat4 {
        Mat4::perspective_infinite_reverse_rh(fov, aspect, 0.1)
    }

    #[test]
    fn a_sphere_is_kept_exactly_when_it_touches_the_frustum() {
        let f = Frustum::from_clip_from_world(&camera(1.0, 1.5));
        assert!(f.touches(Vec4::new(0.0, 0.0, -10.0, 1.0)));
        assert!(!f.touches(Vec4::new(0.0, 0.0, 10.0, 1.0)), "behind");
        // The left plane through the origin: half the horizontal field of view.
        let half = (0.5f32).tan() * 1.5; // x/z at the edge
        let edge = Vec3::new(-half, 0.0, -1.0).normalize() * 20.0;
        let out = Vec3::new(-1.0, 0.0, half).normalize(); // outward from the left plane
        let d = 0.5;
        assert!(
            f.touches((edge + out * (d - 0.01)).extend(d)),
            "just touching"
        );
        assert!(
            !f.touches((edge + out * (d + 0.01)).extend(d)),
            "just outside"
        );
        // Far away but in front: the infinite projection has no far plane.
        assert!(f.touches(Vec4::new(0.0, 0.0, -1.0e6, 1.0)));
        // A far plane where asked.
        let mut g = f;
        g.set_far(Vec3::ZERO, Vec3::NEG_Z, 100.0);
        assert!(g.touches(Vec4::new(0.0, 0.0, -100.5, 1.0)));
        assert!(!g.touches(Vec4::new(0.0, 0.0, -101.5, 1.0)));
        // The near plane at 0.1.
        assert!(!f.touches(Vec4::new(0.0, 0.0, -0.05, 0.01)));
        assert!(f.touches(Vec4::new(0.0, 0.0, -0.05, 0.06)));
    }

    #[test]
    fn culling_keeps_the_spheres_a_brute_force_point_test_sees() {
        // A camera looking into a grid of small spheres: a sphere with its centre inside the
        // frustum is kept; one whose every sample point is far outside every plane is dropped.
        let view = Mat4::look_at_rh(Vec3::new(0.0, 5.0, 20.0), Vec3::ZERO, Vec3::Y);
        let m = camera(0.8, 16.0 / 9.0) * view;
        let f = Frustum::from_clip_from_world(&m);
        let spheres: Vec<Vec4> = (0..40)
            .flat_map(|i| {
                (0..40).map(move |j| Vec4::new(i as f32 - 20.0, 0.0, j as f32 - 30.0, 0.2))
            })
            .collect();
        let kept = f.visible(&spheres);
        assert!(!kept.is_empty() && kept.len() < spheres.len());
        for (i, s) in spheres.iter().enumerate() {
            let clip = m * s.xyz().extend(1.0);
            let inside = clip.w > 0.0
                && clip.x.abs() <= clip.w
                && clip.y.abs() <= clip.w
                && clip.z >= 0.0
                && clip.z <= clip.w;
            if inside {
                assert!(kept.contains(&(i as u32)), "centre inside: {s}");
            }
        }
        assert_eq!(f.visible_parallel(&spheres, 3), kept);
    }

    #[test]
    fn the_parallel_cull_matches_the_serial_one_on_a_large_forest() {
        let m = camera(1.0, 1.0)
            * Mat4::look_at_rh(
                Vec3::new(0.0, 30.0, 0.0),
                Vec3::new(50.0, 0.0, 50.0),
                Vec3::Y,
            );
        let f = Frustum::from_clip_from_world(&m);
        let spheres: Vec<Vec4> = (0..100_000)
            .map(|i| Vec4::new((i % 300) as f32 - 150.0, 0.0, (i / 300) as f32 - 150.0, 1.5))
            .collect();
        assert_eq!(f.visible_parallel(&spheres, 4), f.visible(&spheres));
    }
}
