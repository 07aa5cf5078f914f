//! Point clouds in the world: the palette's point-cloud object (a sampled torus knot of a
//! ring), its points in a storage buffer drawn by `shaders/particles/points.wgsl`, and the
//! count n = k / d^2 updated from the camera's distance every frame (shown in the panel).

use super::points::{self, Point};
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::{Help, ParamRange};
use bevy::camera::visibility::NoFrustumCulling;
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::render::storage::ShaderBuffer;

pub const SHADER: &str = "shaders://particles/points.wgsl";

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default)]
pub struct CloudUniform {
    pub color: Vec4,
    pub light: Vec4,
    pub visible: u32,
    pub total: u32,
    pub size: f32,
    pub _pad: f32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct PointCloudMaterial {
    #[uniform(0)]
    pub cloud: CloudUniform,
    #[storage(1, read_only, visibility(vertex))]
    pub points: Handle<ShaderBuffer>,
}

crate::shader_material!(PointCloudMaterial, SHADER, AlphaMode::Opaque, None, [Mesh::ATTRIBUTE_POSITION => 0]);

/// The point cloud's knobs: sub-section "point cloud" of the chapter's panel (`particles.cloud_k`).
#[derive(Resource, Reflect, Clone, Debug)]
pub struct CloudParams {
    #[reflect(@ParamRange::new(1000.0, 2000000.0), @Help("points sampled on a new point-cloud object"))]
    pub cloud_points: u32,
    #[reflect(@ParamRange::new(1.0, 400.0), @Help("point cloud: all points are drawn nearer than sqrt(k); n = k total / d^2 beyond"))]
    pub cloud_k: f32,
    #[reflect(@ParamRange::new(0.002, 0.1), @Help("point cloud: splat radius with all points drawn (it grows as fewer are)"))]
    pub cloud_splat: f32,
    #[reflect(@Help("point cloud colour"))]
    pub cloud_color: Srgba,
}

impl Default for CloudParams {
    fn default() -> Self {
        Self {
            cloud_points: 100_000,
            cloud_k: 25.0,
            cloud_splat: 0.012,
            cloud_color: Srgba::new(0.85, 0.55, 0.3, 1.0),
        }
    }
}

/// A point-sampled object: all its points, and how many are drawn now.
#[derive(Component, Debug, Clone)]
pub struct PointCloud {
    pub total: u32,
    pub visible: u32,
    pub distance: f32,
}

/// The object sampled: a torus (ring 1, tube 0.35), as a stand-in for the book's trees.
pub fn sample_object(n: u32) -> Vec<Point> {
    let mesh = Torus::new(0.65, 1.35)
        .mesh()
        .minor_resolution(48)
        .major_resolution(96)
        .build();
    let pos: Vec<[f32; 3]> = mesh
        .attribute(Mesh::ATTRIBUTE_POSITION)
        .and_then(|a| a.as_float3())
        .map(<[_]>::to_vec)
        .unwrap_or_default();
    let nor: Vec<[f32; 3]> = mesh
        .attribute(Mesh::ATTRIBUTE_NORMAL)
        .and_then(|a| a.as_float3())
        .map(<[_]>::to_vec)
        .unwrap_or_default();
    let idx: Vec<u32> = match mesh.indices() {
        Some(bevy::mesh::Indices::U32(i)) => i.clone(),
        Some(bevy::mesh::Indices::U16(i)) => i.iter().map(|&x| x as u32).collect(),
        None => Vec::new(),
    };
    points::sample_surface(&pos, &nor, &idx, n, 11)
}

pub fn spawn_cloud(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<CloudParams>()
        .cloned()
        .unwrap_or_default();
    let n = p.cloud_points;
    let centre = at + Vec3::Y * 1.1;
    let entity = ctx
        .spawn((
            Transform::from_translation(centre).with_rotation(Quat::from_rotation_x(1.2)),
            Visibility::default(),
            PointCloud {
                total: n,
                visible: n,
                distance: 0.0,
            },
            // The sampled torus (ring 1.35, tube 0.65) in its own plane: its points live in
            // the render world.
            crate::sandbox::spawn::PickShape::cuboid(Vec3::ZERO, Vec3::new(2.0, 0.65, 2.0)),
            Name::new("point cloud"),
        ))
        .id();
    let has_renderer = ctx
        .world
        .get_resource::<Assets<PointCloudMaterial>>()
        .is_some()
        && ctx.world.get_resource::<Assets<ShaderBuffer>>().is_some();
    if has_renderer {
        let bytes: Vec<u8> = sample_object(n)
            .iter()
            .flat_map(|q| {
                [
                    q.pos.x, q.pos.y, q.pos.z, 1.0, q.normal.x, q.normal.y, q.normal.z, 0.0,
                ]
            })
            .flat_map(f32::to_le_bytes)
            .collect();
        let buffer = ctx
            .world
            .resource_mut::<Assets<ShaderBuffer>>()
            .add(ShaderBuffer::new(
                &bytes,
                bevy::asset::RenderAssetUsages::RENDER_WORLD,
            ));
        let material =
            ctx.world
                .resource_mut::<Assets<PointCloudMaterial>>()
                .add(PointCloudMaterial {
                    cloud: CloudUniform::default(),
                    points: buffer,
                });
        let mesh = ctx.mesh(super::fountain::particle_mesh(n));
        ctx.world.entity_mut(entity).insert((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            NoFrustumCulling,
        ));
    }
    entity
}

/// n = k / d^2 from the camera's distance, into each cloud's material.
pub(super) fn update_clouds(
    params: Res<CloudParams>,
    camera: Query<&GlobalTransform, With<SandboxCamera>>,
    mut clouds: Query<(
        &GlobalTransform,
        &mut PointCloud,
        Option<&MeshMaterial3d<PointCloudMaterial>>,
    )>,
    materials: Option<ResMut<Assets<PointCloudMaterial>>>,
) {
    let Ok(cam) = camera.single() else { return };
    let mut materials = materials;
    for (t, mut c, mat) in &mut clouds {
        let d = t.translation().distance(cam.translation());
        let visible = points::visible_count(c.total, d, params.cloud_k * c.total as f32, 64);
        c.visible = visible;
        c.distance = d;
        if let (Some(m), Some(mats)) = (mat, materials.as_mut())
            && let Some(mut m) = mats.get_mut(&m.0)
        {
            let color = LinearRgba::from(params.cloud_color);
            m.cloud = CloudUniform {
                color: Vec4::new(color.red, color.green, color.blue, 1.0),
                light: Vec4::new(0.4, 1.0, 0.3, 0.0),
                visible,
                total: c.total,
                size: params.cloud_splat,
                _pad: 0.0,
            };
        }
    }
}

/// The panel line: each cloud's n.
pub fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let mut q = world.query::<&PointCloud>();
    for c in q.iter(world) {
        ui.small(format!(
            "point cloud: n = {} of {} drawn at {:.1} units",
            c.visible, c.total, c.distance
        ));
    }
}
