//! The render-world half of chapter 7: a G-buffer phase that queues every visible mesh with
//! positions and normals for each deferred view, its pass (three render targets and a depth
//! buffer of our own, in the `Core3d` schedule after the main opaque pass), and the full-screen
//! shading pass that writes the view's colour where the G-buffer holds geometry.

use super::gbuffer::{GBufferMaterials, GBufferTargets, ShadingUniform};
use bevy::core_pipeline::core_3d::{
    TransparentSortingInfo3d, main_opaque_pass_3d, main_transparent_pass_3d,
};
use bevy::core_pipeline::{Core3dSystems, FullscreenShader, schedule::Core3d};
use bevy::ecs::entity::EntityHash;
use bevy::ecs::system::{SystemParamItem, lifetimeless::SRes};
use bevy::math::FloatOrd;
use bevy::mesh::MeshVertexBufferLayoutRef;
use bevy::pbr::{
    DrawMesh, MeshInputUniform, MeshPipeline, MeshPipelineKey, MeshPipelineSystems,
    MeshPipelineViewLayoutKey, MeshUniform, RenderMeshInstances, SetMeshBindGroup,
    SetMeshViewBindGroup, ViewKeyCache,
};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::batching::gpu_preprocessing::{
    BatchedInstanceBuffers, batch_and_prepare_sorted_render_phase,
};
use bevy::render::camera::{DirtySpecializations, ExtractedCamera, PendingQueues};
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::extract_resource::ExtractResourcePlugin;
use bevy::render::mesh::RenderMesh;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::{
    AddRenderCommand, CachedRenderPipelinePhaseItem, DrawFunctionId, DrawFunctions, PhaseItem,
    PhaseItemExtraIndex, RenderCommand, RenderCommandResult, SetItemPipeline, SortedPhaseItem,
    SortedRenderPhasePlugin, TrackedRenderPass, ViewSortedRenderPhases, sort_phase_system,
};
use bevy::render::render_resource::binding_types::{
    storage_buffer_read_only_sized, texture_2d, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::sync_world::MainEntity;
use bevy::render::texture::{CachedTexture, GpuImage, TextureCache};
use bevy::render::view::{
    ExtractedView, RenderVisibleEntities, RetainedViewEntity, ViewDepthTexture, ViewTarget,
};
use bevy::render::{Extract, Render, RenderApp, RenderDebugFlags, RenderStartup, RenderSystems};
use indexmap::IndexMap;
use std::ops::Range;

pub const GBUFFER_SHADER: &str = "shaders://deferred/gbuffer.wgsl";
pub const SHADING_SHADER: &str = "shaders://deferred/shading.wgsl";
pub const POSITION_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
pub const NORMAL_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
pub const MATERIAL_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
pub const DEPTH_FORMAT: TextureFormat = TextureFormat::Depth32Float;

pub struct DeferredRenderPlugin;

impl Plugin for DeferredRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            ExtractComponentPlugin::<GBufferTargets>::default(),
            ExtractComponentPlugin::<crate::sandbox::ForwardOnly>::default(),
            ExtractResourcePlugin::<GBufferMaterials>::default(),
            SortedRenderPhasePlugin::<GBuffer3d, MeshPipeline>::new(RenderDebugFlags::default()),
        ));
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedMeshPipelines<GBufferPipeline>>()
            .init_resource::<SpecializedRenderPipelines<ShadingPipeline>>()
            .init_resource::<DrawFunctions<GBuffer3d>>()
            .add_render_command::<GBuffer3d, DrawGBuffer>()
            .init_resource::<ViewSortedRenderPhases<GBuffer3d>>()
            .init_resource::<PendingGBufferQueues>()
            .init_resource::<MaterialsBuffer>()
            .add_systems(RenderStartup, init_pipelines.after(MeshPipelineSystems))
            .add_systems(ExtractSchedule, extract_phases)
            .add_systems(
                Render,
                (
                    queue_gbuffer.in_set(RenderSystems::QueueMeshes),
                    sort_phase_system::<GBuffer3d>.in_set(RenderSystems::PhaseSort),
                    batch_and_prepare_sorted_render_phase::<GBuffer3d, MeshPipeline>
                        .in_set(RenderSystems::PrepareResources),
                    prepare_views.in_set(RenderSystems::PrepareResources),
                    prepare_bind_groups.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(
                Core3d,
                (gbuffer_pass, shading_pass)
                    .chain()
                    .after(main_opaque_pass_3d)
                    .before(main_transparent_pass_3d)
                    .in_set(Core3dSystems::MainPass),
            );
    }
}

/// The G-buffer pipeline: Bevy's mesh bindings, our material table, three targets.
#[derive(Resource)]
pub struct GBufferPipeline {
    mesh_pipeline: MeshPipeline,
    materials_layout: BindGroupLayoutDescriptor,
    shader: Handle<Shader>,
}

#[derive(Resource)]
pub struct ShadingPipeline {
    layout: BindGroupLayoutDescriptor,
    fullscreen: FullscreenShader,
    shader: Handle<Shader>,
}

fn init_pipelines(
    mut commands: Commands,
    mesh_pipeline: Res<MeshPipeline>,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
) {
    let materials_layout = BindGroupLayoutDescriptor::new(
        "gbuffer_materials",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX_FRAGMENT,
            storage_buffer_read_only_sized(false, None),
        ),
    );
    commands.insert_resource(GBufferPipeline {
        mesh_pipeline: mesh_pipeline.clone(),
        materials_layout,
        shader: assets.load(GBUFFER_SHADER),
    });
    let layout = BindGroupLayoutDescriptor::new(
        "deferred_shading",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(TextureSampleType::Float { filterable: false }),
                texture_2d(TextureSampleType::Float { filterable: false }),
                texture_2d(TextureSampleType::Float { filterable: false }),
                uniform_buffer::<ShadingUniform>(false),
            ),
        ),
    );
    commands.insert_resource(ShadingPipeline {
        layout,
        fullscreen: fullscreen.clone(),
        shader: assets.load(SHADING_SHADER),
    });
}

impl SpecializedMeshPipeline for GBufferPipeline {
    type Key = MeshPipelineKey;

    fn specialize(
        &self,
        key: Self::Key,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        // Skinned meshes: joints and weights at locations 2 and 3, Bevy's skinned mesh layout
        // and `SKINNED` (the shader skins as Bevy's does). Morph targets are not applied.
        let mut attributes = vec![
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
        ];
        let mut shader_defs = Vec::new();
        let mesh_layout = bevy::pbr::setup_morph_and_skinning_defs(
            &self.mesh_pipeline.mesh_layouts,
            layout,
            2,
            &key,
            &mut shader_defs,
            &mut attributes,
            self.mesh_pipeline.skins_use_uniform_buffers,
        );
        let vertex = layout.0.get_layout(&attributes)?;
        let view_layout = self
            .mesh_pipeline
            .get_view_layout(MeshPipelineViewLayoutKey::from(key));
        let target = |format| {
            Some(ColorTargetState {
                format,
                blend: None,
                write_mask: ColorWrites::ALL,
            })
        };
        Ok(RenderPipelineDescriptor {
            label: Some("gbuffer".into()),
            layout: vec![
                view_layout.main_layout.clone(),
                self.materials_layout.clone(),
                mesh_layout,
            ],
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs: shader_defs.clone(),
                buffers: vec![vertex],
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs,
                targets: vec![
                    target(POSITION_FORMAT),
                    target(NORMAL_FORMAT),
                    target(MATERIAL_FORMAT),
                ],
                ..default()
            }),
            primitive: PrimitiveState {
                topology: key.primitive_topology(),
                strip_index_format: key.strip_index_format(),
                cull_mode: None,
                ..default()
            },
            depth_stencil: Some(DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(CompareFunction::Greater),
                stencil: default(),
                bias: default(),
            }),
            ..default()
        })
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ShadingKey {
    format: TextureFormat,
    samples: u32,
}

impl SpecializedRenderPipeline for ShadingPipeline {
    type Key = ShadingKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        RenderPipelineDescriptor {
            label: Some("deferred_shading".into()),
            layout: vec![self.layout.clone()],
            vertex: self.fullscreen.to_vertex_state(),
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                targets: vec![Some(ColorTargetState {
                    format: key.format,
                    blend: None,
                    write_mask: ColorWrites::ALL,
                })],
                ..default()
            }),
            multisample: MultisampleState {
                count: key.samples,
                ..default()
            },
            // Tested against the forward pass's depth (reverse Z), not written.
            depth_stencil: Some(DepthStencilState {
                format: bevy::core_pipeline::core_3d::CORE_3D_DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(CompareFunction::GreaterEqual),
                stencil: default(),
                bias: default(),
            }),
            ..default()
        }
    }
}

/// Sets bind group 1: the material table.
pub struct SetGBufferMaterials<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for SetGBufferMaterials<I> {
    type Param = SRes<MaterialsBuffer>;
    type ViewQuery = ();
    type ItemQuery = ();

    fn render<'w>(
        _: &P,
        _: (),
        _: Option<()>,
        materials: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some(group) = materials.into_inner().bind_group.as_ref() else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, group, &[]);
        RenderCommandResult::Success
    }
}

type DrawGBuffer = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetGBufferMaterials<1>,
    SetMeshBindGroup<2>,
    DrawMesh,
);

/// A mesh in the G-buffer phase (sorted front to back).
pub struct GBuffer3d {
    pub sorting_info: TransparentSortingInfo3d,
    pub distance: FloatOrd,
    pub entity: (Entity, MainEntity),
    pub pipeline: CachedRenderPipelineId,
    pub draw_function: DrawFunctionId,
    pub batch_range: Range<u32>,
    pub extra_index: PhaseItemExtraIndex,
    pub indexed: bool,
}

impl PhaseItem for GBuffer3d {
    fn entity(&self) -> Entity {
        self.entity.0
    }
    fn main_entity(&self) -> MainEntity {
        self.entity.1
    }
    fn draw_function(&self) -> DrawFunctionId {
        self.draw_function
    }
    fn batch_range(&self) -> &Range<u32> {
        &self.batch_range
    }
    fn batch_range_mut(&mut self) -> &mut Range<u32> {
        &mut self.batch_range
    }
    fn extra_index(&self) -> PhaseItemExtraIndex {
        self.extra_index.clone()
    }
    fn batch_range_and_extra_index_mut(&mut self) -> (&mut Range<u32>, &mut PhaseItemExtraIndex) {
        (&mut self.batch_range, &mut self.extra_index)
    }
}

impl SortedPhaseItem for GBuffer3d {
    type SortKey = FloatOrd;
    fn sort_key(&self) -> Self::SortKey {
        self.distance
    }
    fn sort(items: &mut IndexMap<(Entity, MainEntity), GBuffer3d, EntityHash>) {
        items.sort_by_key(|_, item: &GBuffer3d| item.distance);
    }
    fn recalculate_sort_keys(
        items: &mut IndexMap<(Entity, MainEntity), Self, EntityHash>,
        view: &ExtractedView,
    ) {
        let rangefinder = view.rangefinder3d();
        for item in items.values_mut() {
            // Front to back: the nearest first, so the depth test rejects early.
            item.distance = FloatOrd(-item.sorting_info.sort_distance(&rangefinder));
        }
    }
    fn indexed(&self) -> bool {
        self.indexed
    }
}

impl CachedRenderPipelinePhaseItem for GBuffer3d {
    fn cached_pipeline(&self) -> CachedRenderPipelineId {
        self.pipeline
    }
}

/// A phase for each camera with G-buffer targets.
fn extract_phases(
    mut phases: ResMut<ViewSortedRenderPhases<GBuffer3d>>,
    cameras: Extract<Query<(Entity, &Camera), With<GBufferTargets>>>,
    mut live: Local<HashSet<RetainedViewEntity>>,
) {
    live.clear();
    for (main_entity, camera) in &cameras {
        if !camera.is_active {
            continue;
        }
        let view = RetainedViewEntity::new(main_entity.into(), None, 0);
        phases.prepare_for_new_frame(view);
        live.insert(view);
    }
    phases.retain(|view, _| live.contains(view));
}

#[derive(Default, Deref, DerefMut, Resource)]
pub struct PendingGBufferQueues(pub PendingQueues);

#[allow(clippy::too_many_arguments)]
fn queue_gbuffer(
    draw_functions: Res<DrawFunctions<GBuffer3d>>,
    mut pipelines: ResMut<SpecializedMeshPipelines<GBufferPipeline>>,
    cache: Res<PipelineCache>,
    pipeline: Res<GBufferPipeline>,
    render_meshes: Res<RenderAssets<RenderMesh>>,
    instances: Res<RenderMeshInstances>,
    batched: Option<Res<BatchedInstanceBuffers<MeshUniform, MeshInputUniform>>>,
    mut phases: ResMut<ViewSortedRenderPhases<GBuffer3d>>,
    views: Query<(&ExtractedView, &RenderVisibleEntities)>,
    view_keys: Res<ViewKeyCache>,
    dirty: Res<DirtySpecializations>,
    mut pending: ResMut<PendingGBufferQueues>,
    forward_only: Query<(), With<crate::sandbox::ForwardOnly>>,
) {
    let draw = draw_functions.read().id::<DrawGBuffer>();
    for (view, visible) in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let Some(&view_key) = view_keys.get(&view.retained_view_entity) else {
            continue;
        };
        let Some(meshes) = visible.get::<Mesh3d>() else {
            continue;
        };
        let queues = pending.prepare_for_new_frame(view.retained_view_entity);
        for &main_entity in dirty.iter_to_dequeue(view.retained_view_entity, meshes) {
            phase.remove(Entity::PLACEHOLDER, main_entity);
        }
        for (render_entity, visible_entity) in
            dirty.iter_to_queue(view.retained_view_entity, meshes, &queues.prev_frame)
        {
            if forward_only.contains(*render_entity) {
                continue;
            }
            let Some(instance) = instances.render_mesh_queue_data(*visible_entity) else {
                queues
                    .current_frame
                    .insert((*render_entity, *visible_entity));
                continue;
            };
            let Some(mesh) = render_meshes.get(instance.mesh_asset_id()) else {
                continue;
            };
            // Meshes whose shaders build their own geometry (no normals: particles) are left to
            // the forward pass.
            if !mesh.layout.0.contains(Mesh::ATTRIBUTE_NORMAL) {
                continue;
            }
            let key = view_key
                | MeshPipelineKey::from_bits_retain(mesh.key_bits.bits())
                | MeshPipelineKey::from_primitive_topology_and_strip_index(
                    mesh.primitive_topology(),
                    mesh.index_format(),
                );
            let id = match pipelines.specialize(&cache, &pipeline, key, &mesh.layout) {
                Ok(id) => id,
                Err(e) => {
                    error!("gbuffer: {e}");
                    continue;
                }
            };
            let centre = bevy::pbr::get_mesh_instance_world_from_local(
                *visible_entity,
                instance.current_uniform_index,
                &instances,
                batched.as_deref(),
            )
            .transform_point3(mesh.aabb_center);
            phase.add_retained(GBuffer3d {
                sorting_info: TransparentSortingInfo3d::Sorted {
                    mesh_center: centre,
                    depth_bias: 0.0,
                },
                distance: FloatOrd(0.0),
                entity: (Entity::PLACEHOLDER, *visible_entity),
                pipeline: id,
                draw_function: draw,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: mesh.indexed(),
            });
        }
    }
}

/// The material table on the GPU and its bind group.
#[derive(Resource, Default)]
pub struct MaterialsBuffer {
    buffer: Option<Buffer>,
    len: usize,
    generation: u64,
    bind_group: Option<BindGroup>,
}

/// A deferred view's G-buffer in the render world: the three targets (Bevy images, so tests
/// and other chapters can read them) and our depth buffer.
#[derive(Component)]
pub struct ViewGBuffer {
    pub position: TextureView,
    pub normal: TextureView,
    pub material: TextureView,
    pub depth: CachedTexture,
    pub shading: UniformBuffer<ShadingUniform>,
}

#[derive(Component)]
pub struct ViewShading {
    pub pipeline: CachedRenderPipelineId,
    pub bind_group: BindGroup,
}

fn prepare_views(
    mut commands: Commands,
    views: Query<(Entity, &GBufferTargets, &ExtractedCamera)>,
    images: Res<RenderAssets<GpuImage>>,
    mut textures: ResMut<TextureCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    for (entity, targets, camera) in &views {
        let (Some(p), Some(n), Some(m)) = (
            images.get(&targets.position),
            images.get(&targets.normal),
            images.get(&targets.material),
        ) else {
            continue;
        };
        let Some(size) = camera.physical_target_size else {
            continue;
        };
        if p.texture.width() != size.x || p.texture.height() != size.y {
            continue;
        }
        let depth = textures.get(
            &device,
            TextureDescriptor {
                label: Some("gbuffer_depth"),
                size: Extent3d {
                    width: size.x,
                    height: size.y,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            },
        );
        let mut shading = UniformBuffer::from(targets.shading);
        shading.write_buffer(&device, &queue);
        commands.entity(entity).insert(ViewGBuffer {
            position: p.texture_view.clone(),
            normal: n.texture_view.clone(),
            material: m.texture_view.clone(),
            depth,
            shading,
        });
    }
}

#[allow(clippy::too_many_arguments)]
fn prepare_bind_groups(
    mut commands: Commands,
    views: Query<(Entity, &ViewGBuffer, &ViewTarget)>,
    shading: Res<ShadingPipeline>,
    gbuffer: Res<GBufferPipeline>,
    mut specialized: ResMut<SpecializedRenderPipelines<ShadingPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    table: Res<GBufferMaterials>,
    mut materials: ResMut<MaterialsBuffer>,
) {
    // The material table: rewritten when it changed, regrown when it outgrew its buffer.
    if materials.generation != table.generation || materials.buffer.is_none() {
        let bytes: Vec<u8> = table
            .colors
            .iter()
            .flat_map(|c| c.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let bytes = if bytes.is_empty() {
            vec![0u8; 16]
        } else {
            bytes
        };
        if materials.buffer.is_none() || materials.len < bytes.len() {
            let buffer = device.create_buffer(&BufferDescriptor {
                label: Some("gbuffer_materials"),
                size: (bytes.len() as u64).next_power_of_two().max(16),
                usage: BufferUsages::STORAGE | BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            materials.len = buffer.size() as usize;
            materials.bind_group = Some(device.create_bind_group(
                "gbuffer_materials",
                &cache.get_bind_group_layout(&gbuffer.materials_layout),
                &BindGroupEntries::single(buffer.as_entire_buffer_binding()),
            ));
            materials.buffer = Some(buffer);
        }
        // Rows past the table's end read as the default (row 0 is the default colour).
        let mut padded = bytes.clone();
        while padded.len() < materials.len {
            padded.extend_from_slice(&bytes[..16]);
        }
        queue.write_buffer(materials.buffer.as_ref().unwrap(), 0, &padded);
        materials.generation = table.generation;
    }
    for (entity, g, target) in &views {
        let key = ShadingKey {
            format: target.main_texture_format(),
            samples: target
                .sampled_main_texture()
                .map_or(1, |t| t.sample_count()),
        };
        let pipeline = specialized.specialize(&cache, &shading, key);
        let Some(uniform) = g.shading.binding() else {
            continue;
        };
        let bind_group = device.create_bind_group(
            "deferred_shading",
            &cache.get_bind_group_layout(&shading.layout),
            &BindGroupEntries::sequential((&g.position, &g.normal, &g.material, uniform)),
        );
        commands.entity(entity).insert(ViewShading {
            pipeline,
            bind_group,
        });
    }
}

/// The G-buffer pass: every queued mesh into the three targets.
fn gbuffer_pass(
    world: &World,
    view: ViewQuery<(&ExtractedCamera, &ExtractedView, &ViewGBuffer)>,
    phases: Res<ViewSortedRenderPhases<GBuffer3d>>,
    mut ctx: RenderContext,
) {
    let view_entity = view.entity();
    let (camera, extracted, g) = view.into_inner();
    let Some(phase) = phases.get(&extracted.retained_view_entity) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    fn clear(view: &TextureView, value: LinearRgba) -> Option<RenderPassColorAttachment<'_>> {
        Some(RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(value.into()),
                store: StoreOp::Store,
            },
        })
    }
    // The background: position (0, 0, -1000, 0) as in the book, w = 0 marks it.
    let attachments = [
        clear(&g.position, LinearRgba::new(0.0, 0.0, -1000.0, 0.0)),
        clear(&g.normal, LinearRgba::NONE),
        clear(&g.material, LinearRgba::NONE),
    ];
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some("deferred_gbuffer"),
        color_attachments: &attachments,
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: &g.depth.default_view,
            depth_ops: Some(Operations {
                load: LoadOp::Clear(0.0),
                store: StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, "deferred_gbuffer");
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    if let Err(e) = phase.render(&mut pass, world, view_entity) {
        error!("gbuffer pass: {e:?}");
    }
    span.end(&mut pass);
}

/// The shading pass: one full-screen triangle over the view's colour.
fn shading_pass(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &ViewDepthTexture,
        &ViewShading,
    )>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, depth, shading) = view.into_inner();
    let Some(pipeline) = cache.get_render_pipeline(shading.pipeline) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some("deferred_shading"),
        color_attachments: &[Some(target.get_color_attachment())],
        depth_stencil_attachment: Some(depth.get_attachment(StoreOp::Store)),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, "deferred_shading");
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    pass.set_render_pipeline(pipeline);
    pass.set_bind_group(0, &shading.bind_group, &[]);
    pass.draw(0..3, 0..1);
    span.end(&mut pass);
}
