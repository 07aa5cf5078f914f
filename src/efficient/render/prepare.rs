//! The forest's GPU data: the tree's vertex and index buffers (list and strip), the instance
//! records (a storage buffer for `instanced`, a uniform slot per tree for the per-draw
//! strategies), the materials, the CPU culling's draw list; and per view its uniform, the
//! pipelines it needs and the bind groups of the draws and of the culling.

use super::pipelines::{
    CullUniform, ForestKey, ForestPipelines, ForestTarget, ForestViewUniform, MaterialUniform,
};
use super::{ExtractedForest, ForestCamera, VISIBLE_SLACK};
use crate::efficient::Strategy;
use crate::efficient::cull::Frustum;
use crate::efficient::forest::{INSTANCE_BYTES, instance_bytes};
use crate::efficient::lighting::{HdrView, view_light};
use crate::efficient::tree_mesh::vertex_bytes;
use crate::sandbox::fullscreen_pass::FullscreenKey;
use crate::sandbox::lighting::render::prepare::ViewGBuffer;
use bevy::light::{AmbientLight, GlobalAmbientLight};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::storage::GpuShaderBuffer;
use bevy::render::view::{ExtractedView, ViewTarget};

/// The forest's buffers, rebuilt when what they hold changes.
#[derive(Resource, Default)]
pub struct ForestBuffers {
    pub mesh_generation: Option<u64>,
    pub list_vertices: Option<Buffer>,
    pub list_indices: Option<Buffer>,
    pub index_count: u32,
    pub strip_vertices: Option<Buffer>,
    pub strip_count: u32,
    /// `instanced`: every tree's record, 128 bytes each.
    pub instances: Option<(u64, Buffer)>,
    /// Per-draw: one uniform slot per tree (`per_draw_stride` bytes apart) and its bind group.
    pub per_draw: Option<(u64, Buffer, BindGroup)>,
    pub per_draw_stride: u32,
    /// The materials' uniforms and a bind group each.
    pub palette: Vec<Vec3>,
    pub material_groups: Vec<BindGroup>,
    _materials: Option<Buffer>,
    /// The CPU culling's visible trees for `instanced` (shader 1's from `cpu_base1`).
    pub cpu_visible: Option<Buffer>,
    pub cpu_base1: u32,
    pub cpu_counts: [u32; 2],
}

fn align(x: u64, to: u64) -> u64 {
    x.div_ceil(to.max(1)) * to.max(1)
}

pub fn prepare_buffers(
    forest: Option<Res<ExtractedForest>>,
    pipelines: Option<Res<ForestPipelines>>,
    mut buffers: ResMut<ForestBuffers>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    let (Some(f), Some(pipelines)) = (forest, pipelines) else {
        return;
    };
    let b = &mut *buffers;
    let limits = device.limits();
    if b.mesh_generation != Some(f.mesh_generation) {
        let index_bytes: Vec<u8> = f
            .list
            .indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let make = |label, contents: &[u8], usage| {
            device.create_buffer_with_data(&BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        b.list_vertices = Some(make(
            "forest_list_vertices",
            &vertex_bytes(&f.list.vertices),
            BufferUsages::VERTEX,
        ));
        b.list_indices = Some(make(
            "forest_list_indices",
            &index_bytes,
            BufferUsages::INDEX,
        ));
        b.strip_vertices = Some(make(
            "forest_strip_vertices",
            &vertex_bytes(&f.strip),
            BufferUsages::VERTEX,
        ));
        b.index_count = f.list.indices.len() as u32;
        b.strip_count = f.strip.len() as u32;
        b.mesh_generation = Some(f.mesh_generation);
    }
    let per_draw = matches!(f.strategy, Strategy::PerDraw | Strategy::Strip);
    if !per_draw && b.instances.as_ref().map(|i| i.0) != Some(f.generation) {
        let buffer = device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some("forest_instances"),
            contents: &instance_bytes(&f.instances),
            usage: BufferUsages::STORAGE,
        });
        b.instances = Some((f.generation, buffer));
    }
    if per_draw && b.per_draw.as_ref().map(|p| p.0) != Some(f.generation) {
        let stride = align(
            INSTANCE_BYTES as u64,
            limits.min_uniform_buffer_offset_alignment as u64,
        );
        let packed = instance_bytes(&f.instances);
        let mut slots = vec![0u8; (f.instances.len() as u64 * stride).max(stride) as usize];
        for (i, record) in packed.chunks_exact(INSTANCE_BYTES).enumerate() {
            let at = i * stride as usize;
            if let Some(slot) = slots.get_mut(at..at + INSTANCE_BYTES) {
                slot.copy_from_slice(record);
            }
        }
        let buffer = device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some("forest_per_draw"),
            contents: &slots,
            usage: BufferUsages::UNIFORM,
        });
        let group = device.create_bind_group(
            "forest_per_draw",
            &cache.get_bind_group_layout(&pipelines.per_draw_layout),
            &BindGroupEntries::single(BufferBinding {
                buffer: &buffer,
                offset: 0,
                size: std::num::NonZeroU64::new(INSTANCE_BYTES as u64),
            }),
        );
        b.per_draw = Some((f.generation, buffer, group));
        b.per_draw_stride = stride as u32;
    }
    if b.palette != f.palette || b.material_groups.is_empty() {
        let stride = align(16, limits.min_uniform_buffer_offset_alignment as u64);
        let mut bytes = vec![0u8; (f.palette.len().max(1) as u64 * stride) as usize];
        for (k, c) in f.palette.iter().enumerate() {
            let at = k * stride as usize;
            let record = crate::sandbox::gpu_job::data::to_bytes(&MaterialUniform {
                color: c.extend(1.0),
            });
            if let Some(slot) = bytes.get_mut(at..at + record.len()) {
                slot.copy_from_slice(&record);
            }
        }
        let buffer = device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some("forest_materials"),
            contents: &bytes,
            usage: BufferUsages::UNIFORM,
        });
        let layout = cache.get_bind_group_layout(&pipelines.material_layout);
        b.material_groups = (0..f.palette.len().max(1))
            .map(|k| {
                device.create_bind_group(
                    "forest_material",
                    &layout,
                    &BindGroupEntries::single(BufferBinding {
                        buffer: &buffer,
                        offset: k as u64 * stride,
                        size: std::num::NonZeroU64::new(16),
                    }),
                )
            })
            .collect();
        b._materials = Some(buffer);
        b.palette = f.palette.clone();
    }
    if f.strategy == Strategy::Instanced && !f.gpu_culling {
        let words = (limits.min_storage_buffer_offset_alignment / 4).max(1);
        let split = f.split.min(f.draw_list.len() as u32);
        let base1 = align(split as u64, words as u64) as u32;
        let total = base1 + (f.draw_list.len() as u32 - split);
        let need = (total.max(1) as u64 + VISIBLE_SLACK as u64) * 4;
        if b.cpu_visible.as_ref().is_none_or(|v| v.size() < need) {
            b.cpu_visible = Some(device.create_buffer(&BufferDescriptor {
                label: Some("forest_cpu_visible"),
                size: need * 2,
                usage: BufferUsages::STORAGE | BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        let mut words_out = vec![0u32; total as usize];
        for (k, d) in f.draw_list.iter().enumerate() {
            let at = if (k as u32) < split {
                k
            } else {
                base1 as usize + k - split as usize
            };
            if let Some(w) = words_out.get_mut(at) {
                *w = d.tree;
            }
        }
        if let Some(v) = &b.cpu_visible
            && !words_out.is_empty()
        {
            let bytes: Vec<u8> = words_out.iter().flat_map(|w| w.to_le_bytes()).collect();
            queue.write_buffer(v, 0, &bytes);
        }
        b.cpu_base1 = base1;
        b.cpu_counts = [split, f.draw_list.len() as u32 - split];
    }
}

/// A view's share of the forest: its uniform's bind group, the pipelines it draws with (per
/// shader), the bind groups of the instanced draws (per shader) and of the culling.
#[derive(Component)]
pub struct ViewForest {
    pub view_group: BindGroup,
    pub forward: [CachedRenderPipelineId; 2],
    pub gbuffer: Option<[CachedRenderPipelineId; 2]>,
    pub tree_groups: Vec<BindGroup>,
    pub cull_group: Option<BindGroup>,
    /// The indirect draws the culling writes.
    pub args: Option<Buffer>,
    pub cull_count: u32,
}

#[derive(Default)]
pub struct ViewUniforms {
    view: HashMap<Entity, UniformBuffer<ForestViewUniform>>,
    cull: HashMap<Entity, UniformBuffer<CullUniform>>,
}

#[allow(clippy::too_many_arguments)]
pub fn prepare_views(
    mut commands: Commands,
    forest: Option<Res<ExtractedForest>>,
    pipelines: Option<Res<ForestPipelines>>,
    buffers: Res<ForestBuffers>,
    views: Query<
        (
            Entity,
            &ExtractedView,
            &ViewTarget,
            Option<&ViewGBuffer>,
            Option<&ExtractedCamera>,
            Option<&AmbientLight>,
        ),
        With<ForestCamera>,
    >,
    global_ambient: Option<Res<GlobalAmbientLight>>,
    drawn: Query<(Entity, Has<ForestCamera>), With<ViewForest>>,
    mut specialized: ResMut<SpecializedRenderPipelines<ForestPipelines>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    shader_buffers: Res<RenderAssets<GpuShaderBuffer>>,
    mut uniforms: Local<ViewUniforms>,
) {
    // A view keeps its share while it is the forest's (it is replaced below every frame);
    // every view loses it when there is no forest to draw.
    let drawing = forest.is_some() && pipelines.is_some();
    for (e, forest_view) in &drawn {
        if !drawing || !forest_view {
            commands.entity(e).remove::<ViewForest>();
        }
    }
    let (Some(f), Some(p)) = (forest, pipelines) else {
        uniforms.view.clear();
        uniforms.cull.clear();
        return;
    };
    uniforms.view.retain(|e, _| views.contains(*e));
    uniforms.cull.retain(|e, _| views.contains(*e));
    let per_draw = matches!(f.strategy, Strategy::PerDraw | Strategy::Strip);
    let strip =
        f.strategy == Strategy::Strip || (f.strategy == Strategy::Instanced && f.instanced_strip);
    let words = (device.limits().min_storage_buffer_offset_alignment / 4).max(1);
    for (entity, view, target, gbuffer, camera, ambient) in &views {
        let world_from_view = view.world_from_view.to_matrix();
        let clip_from_world = view
            .clip_from_world
            .unwrap_or(view.clip_from_view * world_from_view.inverse());
        let eye = view.world_from_view.translation();
        let hdr = camera.filter(|c| c.hdr).map(|c| {
            let (color, brightness) = match (ambient, global_ambient.as_deref()) {
                (Some(a), _) => (a.color, a.brightness),
                (None, Some(g)) => (g.color, g.brightness),
                (None, None) => (Color::WHITE, 0.0),
            };
            HdrView {
                exposure: c.exposure,
                ambient: color.to_linear().to_vec3() * brightness,
            }
        });
        let light = view_light(f.sun, hdr);
        let uniform = uniforms.view.entry(entity).or_default();
        uniform.set(ForestViewUniform {
            clip_from_world,
            view_from_world: world_from_view.inverse(),
            camera_position: eye.extend(1.0),
            light_direction: f.light_direction.extend(0.0),
            light_color: light.sun.extend(1.0),
            ambient: light.ambient.extend(1.0),
        });
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let view_group = device.create_bind_group(
            "forest_view",
            &cache.get_bind_group_layout(&p.view_layout),
            &BindGroupEntries::single(binding),
        );
        let key = |shader, target| ForestKey {
            per_draw,
            strip,
            shader,
            target,
        };
        let forward_target = ForestTarget::Forward(FullscreenKey::of(target));
        let forward = [0, 1].map(|s| specialized.specialize(&cache, &p, key(s, forward_target)));
        let gbuffer = gbuffer.is_some().then(|| {
            [0, 1].map(|s| specialized.specialize(&cache, &p, key(s, ForestTarget::GBuffer)))
        });
        // The instanced draws' bind groups: every record, and the visible list from where
        // each shader's part starts.
        let mut tree_groups = Vec::new();
        let mut cull_group = None;
        let mut args = None;
        let n = f.instances.len() as u32;
        if let (false, Some((_, instances))) = (per_draw, &buffers.instances) {
            let gpu = if f.gpu_culling {
                match (
                    shader_buffers.get(&f.gpu_visible),
                    shader_buffers.get(&f.gpu_args),
                ) {
                    (Some(v), Some(a)) => Some((v.buffer.clone(), a.buffer.clone())),
                    _ => None,
                }
            } else {
                None
            };
            let (visible, base1) = match (&gpu, &buffers.cpu_visible) {
                (Some((v, _)), _) => (
                    Some(v.clone()),
                    align(f.shader0_trees as u64, words as u64) as u32,
                ),
                (None, Some(v)) if !f.gpu_culling => (Some(v.clone()), buffers.cpu_base1),
                _ => (None, 0),
            };
            if let Some(visible) = visible {
                let layout = cache.get_bind_group_layout(&p.instanced_layout);
                tree_groups = [0u64, base1 as u64 * 4]
                    .into_iter()
                    .map(|offset| {
                        device.create_bind_group(
                            "forest_instances",
                            &layout,
                            &BindGroupEntries::sequential((
                                instances.as_entire_buffer_binding(),
                                BufferBinding {
                                    buffer: &visible,
                                    offset,
                                    size: None,
                                },
                            )),
                        )
                    })
                    .collect();
            }
            if let Some((visible, a)) = gpu {
                let mut frustum = Frustum::from_clip_from_world(&clip_from_world);
                if f.far.is_finite() {
                    frustum.set_far(eye, view.world_from_view.forward().as_vec3(), f.far);
                }
                let cull = uniforms.cull.entry(entity).or_default();
                cull.set(CullUniform {
                    planes: frustum.planes,
                    sphere: f.local_sphere,
                    count: n,
                    base1,
                    index_count: if strip {
                        buffers.strip_count
                    } else {
                        buffers.index_count
                    },
                    _pad: 0,
                    eye_near: f.ring.eye.extend(f.ring.near),
                    far: Vec4::new(f.ring.far.min(f32::MAX), 0.0, 0.0, 0.0),
                });
                cull.write_buffer(&device, &queue);
                if let Some(binding) = cull.binding() {
                    cull_group = Some(device.create_bind_group(
                        "forest_cull",
                        &cache.get_bind_group_layout(&p.cull_layout),
                        &BindGroupEntries::sequential((
                            binding,
                            instances.as_entire_buffer_binding(),
                            visible.as_entire_buffer_binding(),
                            a.as_entire_buffer_binding(),
                        )),
                    ));
                }
                args = Some(a);
            }
        }
        commands.entity(entity).insert(ViewForest {
            view_group,
            forward,
            gbuffer,
            tree_groups,
            cull_group,
            args,
            cull_count: n,
        });
    }
}
