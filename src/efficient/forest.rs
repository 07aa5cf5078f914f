//! The forest laid out from a seed (exercise part 1, the appendix's `draw_trees` grown up):
//! N trees on a jittered grid whose side grows with the square root of N (so the density
//! stays the same), each with its own position, rotation about the vertical, non-uniform
//! scale, material (a colour of a seeded palette) and shader; and each tree's per-instance
//! record, the matrix, its normal matrix (inverse transpose) and colour, as the shaders read it.

use crate::sandbox::random::random;
use bevy::math::{Mat3, Mat4, Quat, Vec3, Vec4};
use bevy::render::render_resource::ShaderType;

/// Where one tree stands and how it looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub position: Vec3,
    /// Rotation about +Y, radians.
    pub yaw: f32,
    pub scale: Vec3,
    /// Index into the palette (and the material bind group of `per_draw`).
    pub material: u32,
    /// 0 or 1: which of the two shaders draws it (state sorting).
    pub shader: u32,
}

/// The forest's square side for `n` trees `spacing` apart on average.
pub fn extent(n: u32, spacing: f32) -> f32 {
    (n.max(1) as f32).sqrt() * spacing
}

/// `n` trees on a jittered grid centred on the origin, `spacing` apart on average; materials
/// drawn from `materials`, shaders from `shaders` (1 or 2), all from `seed`.
pub fn layout(n: u32, spacing: f32, seed: u32, materials: u32, shaders: u32) -> Vec<Placement> {
    let side = (n.max(1) as f32).sqrt().ceil() as u32;
    let half = side as f32 * spacing * 0.5;
    let salt = seed.wrapping_mul(0x9e37_79b9);
    let mut out = Vec::with_capacity(n as usize);
    for i in 0..n {
        // Each tree's own draws: random(id, k) is the core's hash, the same on the GPU.
        let r = |k: u32| random(i.wrapping_add(salt), k);
        let (gx, gz) = (i % side, i / side);
        let jx = r(0) * 0.8 + 0.1;
        let jz = r(1) * 0.8 + 0.1;
        let size = 0.7 + 0.7 * r(2);
        let squat = 0.8 + 0.45 * r(3);
        out.push(Placement {
            position: Vec3::new(
                (gx as f32 + jx) * spacing - half,
                0.0,
                (gz as f32 + jz) * spacing - half,
            ),
            yaw: r(4) * std::f32::consts::TAU,
            scale: Vec3::new(size * squat, size, size * squat),
            material: (r(5) * materials.max(1) as f32) as u32 % materials.max(1),
            shader: if shaders > 1 && r(6) < 0.5 { 1 } else { 0 },
        });
    }
    out
}

/// The palette: `k` greens and autumn colours from `seed` (linear RGB).
pub fn palette(k: u32, seed: u32) -> Vec<Vec3> {
    (0..k.max(1))
        .map(|i| {
            let r = |j: u32| random(i.wrapping_add(seed.wrapping_mul(0x85eb_ca6b)), 16 + j);
            // Mostly greens, every fourth a yellow or a rust.
            let (h0, h1) = if i % 4 == 3 {
                (0.05, 0.14)
            } else {
                (0.22, 0.40)
            };
            let h = h0 + (h1 - h0) * r(0);
            let s = 0.45 + 0.35 * r(1);
            let v = 0.35 + 0.35 * r(2);
            hsv(h, s, v)
        })
        .collect()
}

fn hsv(h: f32, s: f32, v: f32) -> Vec3 {
    let k = |n: f32| {
        let k = (n + h * 6.0) % 6.0;
        v - v * s * k.min(4.0 - k).clamp(0.0, 1.0)
    };
    // sRGB-encoded hue wheel, then to linear.
    let c = Vec3::new(k(5.0), k(3.0), k(1.0));
    Vec3::new(c.x.powf(2.2), c.y.powf(2.2), c.z.powf(2.2))
}

/// One tree as the shaders read it (`shaders/efficient/tree.wgsl`'s `Instance`, 128 bytes):
/// the model matrix, its normal matrix (the inverse transpose of its upper 3x3, so normals
/// stay perpendicular under non-uniform scales), the colour (rgb) and the shader (a).
#[derive(ShaderType, Clone, Copy, Debug, PartialEq, Default)]
pub struct TreeInstance {
    pub model: Mat4,
    pub normal: Mat3,
    pub color: Vec4,
}

pub const INSTANCE_BYTES: usize = 128;

impl Placement {
    pub fn model(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(
            self.scale,
            Quat::from_rotation_y(self.yaw),
            self.position,
        )
    }

    pub fn instance(&self, palette: &[Vec3]) -> TreeInstance {
        let model = self.model();
        let color = palette
            .get(self.material as usize)
            .copied()
            .unwrap_or(Vec3::splat(0.5));
        TreeInstance {
            model,
            normal: normal_matrix(&model),
            color: color.extend(self.shader as f32),
        }
    }

    /// The bounding sphere in the world (xyz centre, w radius) of a tree whose own sphere is
    /// `(centre, radius)`.
    pub fn sphere(&self, centre: Vec3, radius: f32) -> Vec4 {
        self.model()
            .transform_point3(centre)
            .extend(radius * self.scale.max_element())
    }
}

/// The inverse transpose of the upper 3x3 of `model`.
pub fn normal_matrix(model: &Mat4) -> Mat3 {
    Mat3::from_mat4(*model).inverse().transpose()
}

/// Every tree's record as the storage buffer holds them, 128 bytes each.
pub fn instance_bytes(instances: &[TreeInstance]) -> Vec<u8> {
    crate::sandbox::gpu_job::data::to_bytes(&instances.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_repeatable_spread_over_its_extent_and_dense_as_asked() {
        let a = layout(10_000, 4.0, 7, 8, 2);
        assert_eq!(a, layout(10_000, 4.0, 7, 8, 2));
        assert_ne!(a, layout(10_000, 4.0, 8, 8, 2));
        let half = extent(10_000, 4.0) * 0.5;
        assert!(
            a.iter()
                .all(|p| p.position.x.abs() <= half && p.position.z.abs() <= half)
        );
        // Every material and both shaders are used.
        for m in 0..8 {
            assert!(a.iter().any(|p| p.material == m));
        }
        assert!(a.iter().any(|p| p.shader == 1) && a.iter().any(|p| p.shader == 0));
        assert!(layout(100, 4.0, 7, 8, 1).iter().all(|p| p.shader == 0));
        // No two trees on top of each other: the jitter stays inside each cell.
        assert!(
            a.windows(2)
                .all(|w| w[0].position.distance(w[1].position) > 0.3)
        );
    }

    #[test]
    fn an_instance_round_trips_through_the_shader_layout() {
        let p = Placement {
            position: Vec3::new(3.0, 1.0, -2.0),
            yaw: 0.7,
            scale: Vec3::new(2.0, 0.5, 1.0),
            material: 1,
            shader: 1,
        };
        let inst = p.instance(&[Vec3::ZERO, Vec3::new(0.2, 0.5, 0.1)]);
        let bytes = instance_bytes(&[inst, inst]);
        assert_eq!(bytes.len(), 2 * INSTANCE_BYTES);
        assert_eq!(TreeInstance::min_size().get() as usize, INSTANCE_BYTES);
        let back: TreeInstance =
            crate::sandbox::gpu_job::data::from_bytes(&bytes[INSTANCE_BYTES..]).unwrap();
        assert_eq!(back, inst);
        // The WGSL struct's offsets: model at 0, the normal matrix's columns at 64, 80, 96
        // (16-byte strides), the colour at 112.
        let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        assert_eq!(f(48), 3.0);
        assert_eq!(f(52), 1.0);
        assert_eq!(f(64), inst.normal.x_axis.x);
        assert_eq!(f(80), inst.normal.y_axis.x);
        assert_eq!(f(96), inst.normal.z_axis.x);
        assert_eq!((f(112), f(116), f(124)), (0.2, 0.5, 1.0));
    }

    #[test]
    fn the_normal_matrix_keeps_normals_perpendicular_under_non_uniform_scale() {
        let p = Placement {
            position: Vec3::ZERO,
            yaw: 0.3,
            scale: Vec3::new(3.0, 1.0, 0.5),
            material: 0,
            shader: 0,
        };
        let m = p.model();
        let nm = normal_matrix(&m);
        // A surface's tangent t and normal n: after the map, M t stays perpendicular to N n,
        // which it would not with M itself.
        let t = Vec3::new(1.0, 1.0, 0.0).normalize();
        let n = Vec3::new(1.0, -1.0, 0.0).normalize();
        let mt = m.transform_vector3(t);
        assert!((nm * n).dot(mt).abs() < 1e-5);
        assert!(m.transform_vector3(n).dot(mt).abs() > 0.1);
    }

    #[test]
    fn a_tree_sphere_holds_its_scaled_tree() {
        let cones = super::super::tree_mesh::own_tree();
        let (c, r) = super::super::tree_mesh::bounding_sphere(&cones);
        for p in layout(50, 4.0, 3, 4, 1) {
            let s = p.sphere(c, r);
            let m = p.model();
            for v in super::super::tree_mesh::list(&cones, 8).vertices {
                let w = m.transform_point3(Vec3::from(v.position));
                assert!(w.distance(s.truncate()) <= s.w + 1e-3);
            }
        }
    }
}
