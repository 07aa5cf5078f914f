//! The shadow map's render-world side:
//! - the depth pass (span `shadow_map`) in the sun camera's `Core3d` schedule: every caster,
//!   through Bevy's mesh bindings and P_l V_l, into the map;
//! - the visibility pass (span `shadow_visibility`) in the sandbox camera's schedule among the
//!   lighting service's term passes: T S P_l V_l V_e^-1 applied to the G-buffer's eye-space
//!   positions, the biased depth compare through the PCF kernel, the domain test, into the
//!   visibility term;
//! - the map's inset (`shadows.show_map`), drawn over the view after the lighting pass.

use super::shadow_targets::{
    MAP_FORMAT, ShadowCasters, ShadowTargets, SunShadowCamera, VISIBILITY_FORMAT, VisibilityUniform,
};
use crate::sandbox::fullscreen_pass::{
    FullscreenKey, draw_fullscreen, draw_fullscreen_into, fullscreen_pipeline,
};
use crate::sandbox::lighting::LightingSystems;
use crate::sandbox::lighting::render::prepare::ViewGBuffer;
use crate::sandbox::mesh_pass::{
    DrawBindGroup, MeshItem3d, MeshQueue, SetDrawBindGroup, extract_view_phases,
};
use bevy::core_pipeline::core_3d::main_transparent_pass_3d;
use bevy::core_pipeline::{Core3dSystems, FullscreenShader, schedule::Core3d};
use bevy::mesh::MeshVertexBufferLayoutRef;
use bevy::pbr::{
    DrawMesh, MeshPipeline, MeshPipelineKey, MeshPipelineSystems, MeshPipelineViewLayoutKey,
    SetMeshBindGroup, SetMeshViewBindGroup, ViewKeyCache,
};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::extract_resource::ExtractResourcePlugin;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::{
    AddRenderCommand, DrawFunctions, SetItemPipeline, SortedRenderPhasePlugin,
    ViewSortedRenderPhases, sort_phase_system,
};
use bevy::render::render_resource::binding_types::{
    sampler, texture_2d, texture_depth_2d, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::sync_world::MainEntity;
use bevy::render::texture::GpuImage;
use bevy::render::view::{ExtractedView, RetainedViewEntity, ViewTarget};
use bevy::render::{Extract, Render, RenderApp, RenderDebugFlags, RenderStartup, RenderSystems};
use std::collections::HashMap;

pub const MAP_SHADER: &str = "shaders://shadows/shadow_map.wgsl";
pub const VISIBILITY_SHADER: &str = "shaders://shadows/visibility.wgsl";
/// The GPU span of the depth pass.
pub const MAP_SPAN: &str = "shadow_map";
/// The GPU span of the visibility pass.
pub const VISIBILITY_SPAN: &str = "shadow_visibility";

/// Marks the depth pass's phase items.
pub struct ShadowItems;
/// A caster in the depth pass's phase.
pub type Shadow3d = MeshItem3d<ShadowItems>;

/// Draws a caster into the map: Bevy's view and mesh bindings, P_l V_l as group 1.
pub type DrawShadowMap = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetShadowLight<1>,
    SetMeshBindGroup<2>,
    DrawMesh,
);

pub struct ShadowRenderPlugin;

impl Plugin for ShadowRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            ExtractComponentPlugin::<SunShadowCamera>::default(),
            ExtractComponentPlugin::<ShadowTargets>::default(),
            ExtractResourcePlugin::<ShadowCasters>::default(),
            SortedRenderPhasePlugin::<Shadow3d, MeshPipeline>::new(RenderDebugFlags::default()),
        ));
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedMeshPipelines<ShadowMapPipeline>>()
            .init_resource::<SpecializedRenderPipelines<InsetPipeline>>()
            .init_resource::<DrawFunctions<Shadow3d>>()
            .add_render_command::<Shadow3d, DrawShadowMap>()
            .init_resource::<ViewSortedRenderPhases<Shadow3d>>()
            .init_resource::<ShadowCasters>()
            .init_resource::<LightBindGroup>()
            .add_systems(RenderStartup, init_pipelines.after(MeshPipelineSystems))
            .add_systems(ExtractSchedule, extract_phases)
            .add_systems(
                Render,
                (
                    queue_casters.in_set(RenderSystems::QueueMeshes),
                    sort_phase_system::<Shadow3d>.in_set(RenderSystems::PhaseSort),
                    (prepare_light, prepare_visibility).in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(
                Core3d,
                (
                    map_pass
                        .in_set(Core3dSystems::MainPass)
                        .before(LightingSystems::GBuffer),
                    visibility_pass.in_set(LightingSystems::Terms),
                    // On top of everything the view draws.
                    inset_pass
                        .in_set(Core3dSystems::MainPass)
                        .after(main_transparent_pass_3d),
                ),
            );
    }
}

/// The depth pass's pipeline: Bevy's mesh bindings, P_l V_l, depth only.
#[derive(Resource)]
pub struct ShadowMapPipeline {
    mesh_pipeline: MeshPipeline,
    light_layout: BindGroupLayoutDescriptor,
    shader: Handle<Shader>,
}

/// The visibility pass's and the inset's layouts and shader.
#[derive(Resource)]
struct VisibilityPipelines {
    layout: BindGroupLayoutDescriptor,
    visibility: CachedRenderPipelineId,
    sampler: Sampler,
}

/// The inset: the map over the view's colour.
#[derive(Resource)]
pub struct InsetPipeline {
    layout: BindGroupLayoutDescriptor,
    fullscreen: FullscreenShader,
    shader: Handle<Shader>,
}

fn init_pipelines(
    mut commands: Commands,
    mesh_pipeline: Res<MeshPipeline>,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
) {
    let light_layout = BindGroupLayoutDescriptor::new(
        "shadow_light",
        &BindGroupLayoutEntries::single(ShaderStages::VERTEX, uniform_buffer::<Mat4>(false)),
    );
    commands.insert_resource(ShadowMapPipeline {
        mesh_pipeline: mesh_pipeline.clone(),
        light_layout,
        shader: assets.load(MAP_SHADER),
    });
    let unfilterable = TextureSampleType::Float { filterable: false };
    let layout = BindGroupLayoutDescriptor::new(
        "shadow_visibility",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(unfilterable),
                texture_2d(unfilterable),
                uniform_buffer::<VisibilityUniform>(false),
                texture_depth_2d(),
                sampler(SamplerBindingType::Comparison),
            ),
        ),
    );
    let shader: Handle<Shader> = assets.load(VISIBILITY_SHADER);
    let visibility = cache.queue_render_pipeline(RenderPipelineDescriptor {
        label: Some("shadow_visibility".into()),
        layout: vec![layout.clone()],
        vertex: fullscreen.to_vertex_state(),
        fragment: Some(FragmentState {
            shader: shader.clone(),
            entry_point: Some("visibility".into()),
            targets: vec![Some(ColorTargetState {
                format: VISIBILITY_FORMAT,
                blend: None,
                write_mask: ColorWrites::ALL,
            })],
            ..default()
        }),
        ..default()
    });
    // Hardware PCF: the compare's results at the four nearest texels, filtered bilinearly.
    let sampler = device.create_sampler(&SamplerDescriptor {
        label: Some("shadow_compare"),
        address_mode_u: AddressMode::ClampToEdge,
        address_mode_v: AddressMode::ClampToEdge,
        mag_filter: FilterMode::Linear,
        min_filter: FilterMode::Linear,
        compare: Some(CompareFunction::LessEqual),
        ..default()
    });
    commands.insert_resource(VisibilityPipelines {
        layout: layout.clone(),
        visibility,
        sampler,
    });
    commands.insert_resource(InsetPipeline {
        layout,
        fullscreen: fullscreen.clone(),
        shader,
    });
}

impl SpecializedMeshPipeline for ShadowMapPipeline {
    type Key = MeshPipelineKey;

    fn specialize(
        &self,
        key: Self::Key,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        let mut attributes = vec![Mesh::ATTRIBUTE_POSITION.at_shader_location(0)];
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
        let view_layout = self
            .mesh_pipeline
            .get_view_layout(MeshPipelineViewLayoutKey::from(key));
        Ok(RenderPipelineDescriptor {
            label: Some("shadow_map".into()),
            layout: vec![
                view_layout.main_layout.clone(),
                self.light_layout.clone(),
                mesh_layout,
            ],
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs,
                buffers: vec![layout.0.get_layout(&attributes)?],
                ..default()
            },
            fragment: None,
            primitive: PrimitiveState {
                topology: key.primitive_topology(),
                strip_index_format: key.strip_index_format(),
                cull_mode: None,
                ..default()
            },
            depth_stencil: Some(DepthStencilState {
                format: MAP_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(CompareFunction::Less),
                stencil: default(),
                bias: default(),
            }),
            ..default()
        })
    }
}

impl SpecializedRenderPipeline for InsetPipeline {
    type Key = FullscreenKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let mut d = fullscreen_pipeline(
            "shadow_map_inset",
            &self.layout,
            &self.fullscreen,
            &self.shader,
            key,
            None,
        );
        if let Some(f) = d.fragment.as_mut() {
            f.entry_point = Some("inset".into());
        }
        d
    }
}

/// A phase for each active sun camera.
fn extract_phases(
    mut phases: ResMut<ViewSortedRenderPhases<Shadow3d>>,
    cameras: Extract<Query<(Entity, &Camera), With<SunShadowCamera>>>,
    mut live: Local<HashSet<RetainedViewEntity>>,
) {
    extract_view_phases(&mut phases, cameras.iter(), &mut live);
}

/// Every caster into the sun view's phase, this frame only.
fn queue_casters(
    draw_functions: Res<DrawFunctions<Shadow3d>>,
    mut pipelines: ResMut<SpecializedMeshPipelines<ShadowMapPipeline>>,
    pipeline: Res<ShadowMapPipeline>,
    queue: MeshQueue,
    casters: Res<ShadowCasters>,
    mut phases: ResMut<ViewSortedRenderPhases<Shadow3d>>,
    views: Query<&ExtractedView, With<SunShadowCamera>>,
    view_keys: Res<ViewKeyCache>,
) {
    let draw = draw_functions.read().id::<DrawShadowMap>();
    for view in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let view_key = view_keys
            .get(&view.retained_view_entity)
            .copied()
            .unwrap_or(MeshPipelineKey::from_msaa_samples(1));
        for &caster in &casters.casters {
            // As in the G-buffer: meshes whose shaders build their own geometry stay out.
            let Ok(mesh) = queue.mesh(MainEntity::from(caster), true) else {
                continue;
            };
            let Some(id) = queue.specialize(
                &mut pipelines,
                &pipeline,
                mesh.key(view_key),
                &mesh,
                "shadow map",
            ) else {
                continue;
            };
            let centre = queue.centre(&mesh);
            phase.add_transient(Shadow3d::new(
                mesh.main,
                centre,
                id,
                draw,
                mesh.mesh.indexed(),
            ));
        }
    }
}

/// P_l V_l's bind group this frame.
#[derive(Resource, Default)]
pub struct LightBindGroup {
    buffer: UniformBuffer<Mat4>,
    group: Option<BindGroup>,
}

fn prepare_light(
    casters: Res<ShadowCasters>,
    pipeline: Option<Res<ShadowMapPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut light: ResMut<LightBindGroup>,
) {
    let Some(pipeline) = pipeline else { return };
    if casters.map.is_none() {
        light.group = None;
        return;
    }
    let light = light.as_mut();
    light.buffer.set(casters.clip_from_world);
    light.buffer.write_buffer(&device, &queue);
    let Some(binding) = light.buffer.binding() else {
        return;
    };
    light.group = Some(device.create_bind_group(
        "shadow_light",
        &cache.get_bind_group_layout(&pipeline.light_layout),
        &BindGroupEntries::single(binding),
    ));
}

impl DrawBindGroup for LightBindGroup {
    fn bind_group_for(&self, _: MainEntity) -> Option<(&BindGroup, Option<u32>)> {
        self.group.as_ref().map(|g| (g, None))
    }
}

/// Sets bind group `I`: P_l V_l.
pub type SetShadowLight<const I: usize> = SetDrawBindGroup<LightBindGroup, I>;

/// A view's visibility bind group and inset pipeline this frame.
#[derive(Component)]
struct ViewShadow {
    group: BindGroup,
    target: TextureView,
    inset: Option<CachedRenderPipelineId>,
}

#[allow(clippy::too_many_arguments)]
fn prepare_visibility(
    mut commands: Commands,
    views: Query<(Entity, &ShadowTargets, &ViewGBuffer, &ViewTarget)>,
    stale: Query<Entity, (With<ViewShadow>, Without<ShadowTargets>)>,
    pipelines: Option<Res<VisibilityPipelines>>,
    inset: Option<Res<InsetPipeline>>,
    mut specialized: ResMut<SpecializedRenderPipelines<InsetPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    images: Res<RenderAssets<GpuImage>>,
    mut uniforms: Local<HashMap<Entity, UniformBuffer<VisibilityUniform>>>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewShadow>();
    }
    let (Some(pipelines), Some(inset)) = (pipelines, inset) else {
        return;
    };
    uniforms.retain(|e, _| views.contains(*e));
    let layout = cache.get_bind_group_layout(&pipelines.layout);
    for (entity, s, g, target) in &views {
        let (Some(visibility), Some(map)) = (
            images.get(&s.visibility),
            s.map.as_ref().and_then(|m| images.get(m)),
        ) else {
            continue;
        };
        let uniform = uniforms.entry(entity).or_default();
        uniform.set(s.uniform);
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let group = device.create_bind_group(
            "shadow_visibility",
            &layout,
            &BindGroupEntries::sequential((
                &g.position,
                &g.normal,
                binding,
                &map.texture_view,
                &pipelines.sampler,
            )),
        );
        let inset = s
            .show_map
            .then(|| specialized.specialize(&cache, &inset, FullscreenKey::of(target)));
        commands.entity(entity).insert(ViewShadow {
            group,
            target: visibility.texture_view.clone(),
            inset,
        });
    }
}

/// The depth pass: every caster into the map.
fn map_pass(
    world: &World,
    view: ViewQuery<&ExtractedView, With<SunShadowCamera>>,
    phases: Res<ViewSortedRenderPhases<Shadow3d>>,
    casters: Res<ShadowCasters>,
    images: Res<RenderAssets<GpuImage>>,
    mut ctx: RenderContext,
) {
    let view_entity = view.entity();
    let extracted = view.into_inner();
    let (Some(phase), Some(map)) = (
        phases.get(&extracted.retained_view_entity),
        casters.map.as_ref().and_then(|m| images.get(m)),
    ) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(MAP_SPAN),
        color_attachments: &[],
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: &map.texture_view,
            depth_ops: Some(Operations {
                load: LoadOp::Clear(1.0),
                store: StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, MAP_SPAN);
    if let Err(e) = phase.render(&mut pass, world, view_entity) {
        error!("shadow map pass: {e:?}");
    }
    span.end(&mut pass);
}

/// The visibility pass: the shadow factor per pixel into the visibility term.
fn visibility_pass(
    view: ViewQuery<&ViewShadow>,
    pipelines: Option<Res<VisibilityPipelines>>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let s = view.into_inner();
    let Some(pipeline) = pipelines
        .as_ref()
        .and_then(|p| cache.get_render_pipeline(p.visibility))
    else {
        return;
    };
    draw_fullscreen_into(
        &mut ctx,
        VISIBILITY_SPAN,
        &s.target,
        LinearRgba::WHITE,
        pipeline,
        &[(&s.group, &[])],
    );
}

/// The map in the bottom-left corner of the view.
fn inset_pass(
    view: ViewQuery<(&ExtractedCamera, &ViewTarget, &ViewShadow)>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, s) = view.into_inner();
    let Some(pipeline) = s.inset.and_then(|id| cache.get_render_pipeline(id)) else {
        return;
    };
    draw_fullscreen(
        &mut ctx,
        "shadow_map_inset",
        camera,
        target,
        None,
        pipeline,
        &s.group,
    );
}
