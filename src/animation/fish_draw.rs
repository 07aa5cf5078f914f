//! Drawing a school instanced: the fish template is an ordinary mesh (vertex buffer 0), and the
//! school's current state buffer, the one the compute pass just wrote, is bound as a second
//! vertex buffer stepped per instance (x, z of position and velocity). One indexed draw with
//! `count` instances. The pipeline is Bevy's mesh pipeline with our shader
//! (`shaders/animation/fish.wgsl`) and one more bind group, the school's look. Queued anew
//! every frame (transient phase items) into each view that Bevy found the school's basin in
//! (its `Aabb`, kept by `school::fit_bounds`), and not at all while the chapter is off.

use super::fish::FishLook;
use crate::sandbox::gpu_job::ChapterSwitches;
use crate::sandbox::mesh_pass::MeshQueue;
use bevy::core_pipeline::core_3d::{Transparent3d, TransparentSortingInfo3d};
use bevy::ecs::query::QueryItem;
use bevy::ecs::system::{SystemParamItem, lifetimeless::*};
use bevy::mesh::{MeshVertexBufferLayoutRef, VertexBufferLayout};
use bevy::pbr::{
    MeshPipeline, MeshPipelineKey, MeshPipelineSystems, RenderMeshInstances, SetMeshBindGroup,
    SetMeshViewBindGroup, SetMeshViewBindingArrayBindGroup, ViewKeyCache,
};
use bevy::prelude::*;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::mesh::allocator::MeshAllocator;
use bevy::render::mesh::{RenderMesh, RenderMeshBufferInfo};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::{
    AddRenderCommand, DrawFunctions, PhaseItem, PhaseItemExtraIndex, RenderCommand,
    RenderCommandResult, SetItemPipeline, TrackedRenderPass, ViewSortedRenderPhases,
};
use bevy::render::render_resource::binding_types::uniform_buffer;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::storage::{GpuShaderBuffer, ShaderBuffer};
use bevy::render::sync_component::SyncComponent;
use bevy::render::sync_world::MainEntity;
use bevy::render::view::ExtractedView;
use bevy::render::view::RenderVisibleEntities;
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};

pub const SHADER: &str = "shaders://animation/fish.wgsl";

/// On a school's draw entity (with the template as its `Mesh3d`): what to draw this frame.
#[derive(Component, Clone, Debug)]
pub struct FishInstances {
    /// The state buffer that holds the latest step (x, z of position, then of velocity).
    pub state: Handle<ShaderBuffer>,
    pub count: u32,
    pub look: FishLook,
}

impl SyncComponent for FishInstances {
    type Target = Self;
}

impl ExtractComponent for FishInstances {
    type QueryData = &'static FishInstances;
    type QueryFilter = ();
    type Out = Self;

    fn extract_component(item: QueryItem<'_, '_, Self::QueryData>) -> Option<Self> {
        Some(item.clone())
    }
}

pub struct FishDrawPlugin;

impl Plugin for FishDrawPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<FishInstances>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .add_render_command::<Transparent3d, DrawFish>()
            .init_resource::<SpecializedMeshPipelines<FishPipeline>>()
            .add_systems(RenderStartup, init_pipeline.after(MeshPipelineSystems))
            .add_systems(
                Render,
                (
                    queue_fish.in_set(RenderSystems::QueueMeshes),
                    prepare_fish.in_set(RenderSystems::PrepareBindGroups),
                ),
            );
    }
}

#[derive(Resource)]
pub struct FishPipeline {
    shader: Handle<Shader>,
    mesh_pipeline: MeshPipeline,
    look_layout: BindGroupLayoutDescriptor,
}

fn init_pipeline(
    mut commands: Commands,
    assets: Res<AssetServer>,
    mesh_pipeline: Res<MeshPipeline>,
) {
    let look_layout = BindGroupLayoutDescriptor::new(
        "fish_look",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX_FRAGMENT,
            uniform_buffer::<FishLook>(false),
        ),
    );
    commands.insert_resource(FishPipeline {
        shader: assets.load(SHADER),
        mesh_pipeline: mesh_pipeline.clone(),
        look_layout,
    });
}

impl SpecializedMeshPipeline for FishPipeline {
    type Key = MeshPipelineKey;

    fn specialize(
        &self,
        key: Self::Key,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        let mut d = self.mesh_pipeline.specialize(key, layout)?;
        d.label = Some("fish_instanced".into());
        d.vertex.shader = self.shader.clone();
        // Per instance: one fish's state, 16 bytes.
        d.vertex.buffers.push(VertexBufferLayout {
            array_stride: 16,
            step_mode: VertexStepMode::Instance,
            attributes: vec![VertexAttribute {
                format: VertexFormat::Float32x4,
                offset: 0,
                shader_location: 5,
            }],
        });
        if let Some(f) = d.fragment.as_mut() {
            f.shader = self.shader.clone();
        }
        d.layout.truncate(3);
        d.layout.push(self.look_layout.clone());
        d.primitive.cull_mode = None;
        Ok(d)
    }
}

type DrawFish = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetMeshViewBindingArrayBindGroup<1>,
    SetMeshBindGroup<2>,
    SetFishLook<3>,
    DrawFishInstanced,
);

#[allow(clippy::too_many_arguments)]
fn queue_fish(
    draw_functions: Res<DrawFunctions<Transparent3d>>,
    pipeline: Res<FishPipeline>,
    mut pipelines: ResMut<SpecializedMeshPipelines<FishPipeline>>,
    queue: MeshQueue,
    schools: Query<(Entity, &MainEntity), With<FishInstances>>,
    mut phases: ResMut<ViewSortedRenderPhases<Transparent3d>>,
    views: Query<(&ExtractedView, &RenderVisibleEntities)>,
    view_keys: Res<ViewKeyCache>,
    switches: Option<Res<ChapterSwitches>>,
) {
    if switches.is_some_and(|s| !s.is_on(super::ID)) {
        return;
    }
    let draw = draw_functions.read().id::<DrawFish>();
    for (view, visible) in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let Some(&view_key) = view_keys.get(&view.retained_view_entity) else {
            continue;
        };
        let visible = visible.get::<Mesh3d>();
        for (entity, main_entity) in &schools {
            // Only where Bevy found the school's basin in view (its frustum and layers). By main
            // entity: Bevy 0.19's `entity_pair_is_visible` binary-searches a list sorted by
            // main entity on the (render, main) pair, and missed the school here.
            let seen = visible.is_some_and(|v| v.iter_visible().any(|(_, m)| m == main_entity));
            if !seen {
                continue;
            }
            let Ok(mesh) = queue.mesh(*main_entity, false) else {
                continue;
            };
            let key = mesh.topology_key(view_key);
            let Some(id) = queue.specialize(&mut pipelines, &pipeline, key, &mesh, "fish pipeline")
            else {
                continue;
            };
            phase.add_transient(Transparent3d {
                sorting_info: TransparentSortingInfo3d::Sorted {
                    mesh_center: Vec3::ZERO,
                    depth_bias: 0.0,
                },
                entity: (entity, *main_entity),
                pipeline: id,
                draw_function: draw,
                distance: 0.0,
                batch_range: 0..1,
                extra_index: PhaseItemExtraIndex::None,
                indexed: mesh.mesh.indexed(),
            });
        }
    }
}

/// The school's look uniform and bind group, and its state buffer for this frame.
#[derive(Component)]
pub struct FishGpu {
    bind_group: BindGroup,
    _uniform: UniformBuffer<FishLook>,
    state: Buffer,
    count: u32,
}

#[allow(clippy::too_many_arguments)]
fn prepare_fish(
    mut commands: Commands,
    schools: Query<(Entity, &FishInstances)>,
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    pipeline: Res<FishPipeline>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    switches: Option<Res<ChapterSwitches>>,
) {
    if switches.is_some_and(|s| !s.is_on(super::ID)) {
        return;
    }
    for (entity, school) in &schools {
        let Some(state) = buffers.get(&school.state) else {
            continue;
        };
        let mut uniform = UniformBuffer::default();
        uniform.set(school.look);
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let bind_group = device.create_bind_group(
            "fish_look",
            &cache.get_bind_group_layout(&pipeline.look_layout),
            &BindGroupEntries::single(binding),
        );
        commands.entity(entity).insert(FishGpu {
            bind_group,
            _uniform: uniform,
            state: state.buffer.clone(),
            count: school.count,
        });
    }
}

pub struct SetFishLook<const I: usize>;

impl<P: PhaseItem, const I: usize> RenderCommand<P> for SetFishLook<I> {
    type Param = ();
    type ViewQuery = ();
    type ItemQuery = Read<FishGpu>;

    fn render<'w>(
        _: &P,
        _: (),
        gpu: Option<&'w FishGpu>,
        _: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some(gpu) = gpu else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, &gpu.bind_group, &[]);
        RenderCommandResult::Success
    }
}

/// The template's indices once, `count` instances, the state as the instance buffer.
pub struct DrawFishInstanced;

impl<P: PhaseItem> RenderCommand<P> for DrawFishInstanced {
    type Param = (
        SRes<RenderAssets<RenderMesh>>,
        SRes<RenderMeshInstances>,
        SRes<MeshAllocator>,
    );
    type ViewQuery = ();
    type ItemQuery = Read<FishGpu>;

    fn render<'w>(
        item: &P,
        _: (),
        gpu: Option<&'w FishGpu>,
        (meshes, instances, allocator): SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let allocator = allocator.into_inner();
        let Some(instance) = instances.render_mesh_queue_data(item.main_entity()) else {
            return RenderCommandResult::Skip;
        };
        let Some(mesh) = meshes.into_inner().get(instance.mesh_asset_id()) else {
            return RenderCommandResult::Skip;
        };
        let Some(gpu) = gpu else {
            return RenderCommandResult::Skip;
        };
        let Some(vertices) = allocator.mesh_vertex_slice(&instance.mesh_asset_id()) else {
            return RenderCommandResult::Skip;
        };
        pass.set_vertex_buffer(0, vertices.buffer.slice(..));
        pass.set_vertex_buffer(1, gpu.state.slice(..));
        match &mesh.buffer_info {
            RenderMeshBufferInfo::Indexed {
                index_format,
                count,
            } => {
                let Some(indices) = allocator.mesh_index_slice(&instance.mesh_asset_id()) else {
                    return RenderCommandResult::Skip;
                };
                pass.set_index_buffer(indices.buffer.slice(..), *index_format);
                pass.draw_indexed(
                    indices.range.start..(indices.range.start + count),
                    vertices.range.start as i32,
                    0..gpu.count,
                );
            }
            RenderMeshBufferInfo::NonIndexed => pass.draw(vertices.range, 0..gpu.count),
        }
        RenderCommandResult::Success
    }
}
