//! The main-world half of the G-buffer: the targets on the sandbox camera (Bevy images sized to
//! its target, so anyone can read them back or bind them), every mesh's material in a table
//! indexed by the mesh's [`MeshTag`], and the shading pass's constants: the lights in eye space
//! and the panel's values.

use super::{DeferredParams, Mode};
use crate::sandbox::camera::SandboxCamera;
use bevy::mesh::MeshTag;
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::extract_resource::ExtractResource;
use bevy::render::render_resource::{ShaderType, TextureFormat, TextureUsages};

/// The G-buffer of a view: eye-space position (rgba16f, w = 1 where there is geometry, the
/// background (0, 0, -1000, 0)), eye-space normal (rgba16f), material (rgba8: diffuse colour,
/// specular coefficient). Present on the sandbox camera while a deferred mode is on; chapters 8
/// and 9 read the same images.
#[derive(Component, Clone, ExtractComponent)]
pub struct GBufferTargets {
    pub position: Handle<Image>,
    pub normal: Handle<Image>,
    pub material: Handle<Image>,
    pub size: UVec2,
    pub shading: ShadingUniform,
}

/// The material of a mesh in the G-buffer, when it should not come from its `StandardMaterial`
/// (or it has none): diffuse colour and specular coefficient.
#[derive(Component, Clone, Copy, Debug)]
pub struct GBufferColor {
    pub color: LinearRgba,
    pub specular: f32,
}

/// Row i: the material of the meshes tagged i (row 0 is the default for meshes with neither a
/// `StandardMaterial` nor a [`GBufferColor`]).
#[derive(Resource, Clone, ExtractResource, Default)]
pub struct GBufferMaterials {
    pub colors: Vec<Vec4>,
    pub generation: u64,
}

/// The core's ground (its grid shader has no base colour): a pale sand.
pub const GROUND_COLOR: Vec4 = Vec4::new(0.78, 0.74, 0.62, 0.05);

/// The default colour of a mesh that says nothing about its material.
pub const DEFAULT_COLOR: Vec4 = Vec4::new(0.7, 0.7, 0.7, 0.2);

#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct ShadingUniform {
    /// The camera's projection: the shading pass writes each pixel's depth from the G-buffer
    /// and tests it against the forward pass's, so forward-only objects in front stay.
    pub clip_from_view: Mat4,
    pub directional: [Vec4; 4],
    pub points: [Vec4; 4],
    pub warm: Vec4,
    pub cool: Vec4,
    pub mode: u32,
    pub bands: u32,
    pub directional_count: u32,
    pub point_count: u32,
    pub depth_edges: u32,
    pub normal_edges: u32,
    pub edge_width: u32,
    pub _pad0: u32,
    pub ambient: f32,
    pub shininess: f32,
    pub highlight_threshold: f32,
    pub highlight: f32,
    pub alpha: f32,
    pub beta: f32,
    pub depth_threshold: f32,
    pub normal_threshold: f32,
    pub edge_darkness: f32,
    pub depth_range: f32,
    pub _pad1: f32,
    pub _pad2: f32,
}

/// A G-buffer image of this size and format (readable back: COPY_SRC).
fn target(images: &mut Assets<Image>, size: UVec2, format: TextureFormat) -> Handle<Image> {
    let mut image = Image::new_target_texture(size.x, size.y, format, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    images.add(image)
}

/// Keeps the camera's G-buffer sized to its target while a mode is on; drops it when off.
pub(super) fn update_targets(world: &mut World) {
    let params = world.resource::<DeferredParams>().clone();
    let mut q =
        world.query_filtered::<(Entity, &Camera, Option<&GBufferTargets>), With<SandboxCamera>>();
    let cams: Vec<(Entity, Option<UVec2>, Option<UVec2>)> = q
        .iter(world)
        .map(|(e, c, t)| (e, c.physical_target_size(), t.map(|t| t.size)))
        .collect();
    let shading = shading_uniform(world, &params);
    for (e, size, have) in cams {
        if params.mode == Mode::Off {
            if have.is_some() {
                world.entity_mut(e).remove::<GBufferTargets>();
            }
            continue;
        }
        let Some(size) = size.filter(|s| s.x > 0 && s.y > 0) else {
            continue;
        };
        if have == Some(size) {
            if let Some(mut t) = world.get_mut::<GBufferTargets>(e) {
                if t.shading != shading {
                    t.shading = shading;
                }
            }
            continue;
        }
        let mut images = world.resource_mut::<Assets<Image>>();
        let t = GBufferTargets {
            position: target(&mut images, size, super::render::POSITION_FORMAT),
            normal: target(&mut images, size, super::render::NORMAL_FORMAT),
            material: target(&mut images, size, super::render::MATERIAL_FORMAT),
            size,
            shading,
        };
        world.entity_mut(e).insert(t);
    }
}

/// Tags every mesh with its entity's index and writes its material into that row of the table.
pub(super) fn tag_meshes(
    mut commands: Commands,
    untagged: Query<Entity, (With<Mesh3d>, Without<MeshTag>)>,
    tagged: Query<
        (
            Entity,
            &MeshTag,
            Option<&MeshMaterial3d<StandardMaterial>>,
            Option<&GBufferColor>,
            Has<crate::sandbox::scene::Ground>,
        ),
        With<Mesh3d>,
    >,
    materials: Res<Assets<StandardMaterial>>,
    mut table: ResMut<GBufferMaterials>,
    params: Res<DeferredParams>,
) {
    // Nothing to keep up to date while the G-buffer is off.
    if params.mode == Mode::Off {
        return;
    }
    for e in &untagged {
        commands.entity(e).insert(MeshTag(e.index_u32()));
    }
    let mut colors = vec![DEFAULT_COLOR];
    for (e, tag, std, own, ground) in &tagged {
        // A tag that is not ours (some other use of MeshTag) is left alone.
        if tag.0 != e.index_u32() {
            continue;
        }
        let c = if ground && own.is_none() {
            GROUND_COLOR
        } else if let Some(own) = own {
            Vec4::new(own.color.red, own.color.green, own.color.blue, own.specular)
        } else if let Some(m) = std.and_then(|m| materials.get(&m.0)) {
            let c = LinearRgba::from(m.base_color);
            // The book keeps one specular coefficient: smoother surfaces shine more.
            Vec4::new(
                c.red,
                c.green,
                c.blue,
                (1.0 - m.perceptual_roughness).clamp(0.0, 1.0) * 0.8 + 0.1,
            )
        } else {
            DEFAULT_COLOR
        };
        let i = tag.0 as usize;
        if colors.len() <= i {
            colors.resize(i + 1, DEFAULT_COLOR);
        }
        colors[i] = c;
    }
    if table.colors != colors {
        table.colors = colors;
        table.generation += 1;
    }
}

/// The panel's values and the scene's lights in the camera's eye space.
pub fn shading_uniform(world: &mut World, p: &DeferredParams) -> ShadingUniform {
    let mut q = world.query_filtered::<(&GlobalTransform, &Camera), With<SandboxCamera>>();
    let (view_from_world, clip_from_view) = q
        .iter(world)
        .next()
        .map(|(t, c)| (t.affine().inverse(), c.clip_from_view()))
        .unwrap_or_default();
    let mut directional = [Vec4::ZERO; 4];
    let mut n_dir = 0;
    let mut q = world.query::<(&DirectionalLight, &GlobalTransform)>();
    for (l, t) in q.iter(world) {
        if n_dir < 4 {
            // Towards the light: against the direction it shines (its forward).
            let towards = view_from_world
                .transform_vector3(-t.forward().as_vec3())
                .normalize_or_zero();
            directional[n_dir] = towards.extend(l.illuminance / 8000.0 * p.light_scale);
            n_dir += 1;
        }
    }
    let mut points = [Vec4::ZERO; 4];
    let mut n_pt = 0;
    let mut q = world.query::<(&PointLight, &GlobalTransform)>();
    for (l, t) in q.iter(world) {
        if n_pt < 4 {
            points[n_pt] = view_from_world
                .transform_point3(t.translation())
                .extend(l.intensity / 100_000.0 * p.light_scale);
            n_pt += 1;
        }
    }
    let warm = LinearRgba::from(p.k_warm);
    let cool = LinearRgba::from(p.k_cold);
    ShadingUniform {
        clip_from_view,
        directional,
        points,
        warm: Vec4::new(warm.red, warm.green, warm.blue, 1.0),
        cool: Vec4::new(cool.red, cool.green, cool.blue, 1.0),
        mode: p.mode as u32,
        bands: p.toon_bands,
        directional_count: n_dir as u32,
        point_count: n_pt as u32,
        depth_edges: p.depth_edges as u32,
        normal_edges: p.normal_edges as u32,
        edge_width: p.edge_width,
        _pad0: 0,
        ambient: p.ambient,
        shininess: p.shininess,
        highlight_threshold: p.highlight_threshold,
        highlight: p.highlight,
        alpha: p.gooch_alpha,
        beta: p.gooch_beta,
        depth_threshold: p.depth_threshold,
        normal_threshold: p.normal_threshold,
        edge_darkness: p.edge_darkness,
        depth_range: p.depth_range,
        _pad1: 0.0,
        _pad2: 0.0,
    }
}
