//! The render-world half of the screen-space lighting service, added only when a render app
//! exists: the G-buffer phase, pipelines, per-frame resources, the two passes, and which views
//! are painted (their deferred meshes kept out of Bevy's forward pass).

pub mod defaults;
pub mod materials;
pub mod painted;
pub mod passes;
pub mod phase;
pub mod pipelines;
pub mod prepare;
pub mod textures;

use super::LightingSystems;
use super::gbuffer::GBufferTargets;
use super::style::ViewLighting;
use super::terms::LightingTerms;
use bevy::core_pipeline::core_3d::main_opaque_pass_3d;
use bevy::core_pipeline::{Core3dSystems, schedule::Core3d};
use bevy::pbr::{MeshPipeline, MeshPipelineSystems};
use bevy::prelude::*;
use bevy::render::camera::DirtySpecializationSystems;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::extract_resource::ExtractResourcePlugin;
use bevy::render::render_phase::{
    AddRenderCommand, DrawFunctions, SortedRenderPhasePlugin, ViewSortedRenderPhases,
    sort_phase_system,
};
use bevy::render::render_resource::{SpecializedMeshPipelines, SpecializedRenderPipelines};
use bevy::render::{Render, RenderApp, RenderDebugFlags, RenderStartup, RenderSystems};
use materials::MaterialsBuffer;
use painted::PaintedViews;
use phase::{DrawGBuffer, DrawGBufferTextured, FreshGBufferViews, GBuffer3d, PendingGBufferQueues};
use pipelines::{GBufferPipeline, LightingPipeline};
use prepare::ViewTermTextures;
use textures::{ExtractedGBufferTextures, GBufferTextureBindGroups};

pub struct LightingRenderPlugin;

impl Plugin for LightingRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            ExtractComponentPlugin::<GBufferTargets>::default(),
            ExtractComponentPlugin::<ViewLighting>::default(),
            ExtractComponentPlugin::<crate::sandbox::ForwardOnly>::default(),
            ExtractResourcePlugin::<LightingTerms>::default(),
            SortedRenderPhasePlugin::<GBuffer3d, MeshPipeline>::new(RenderDebugFlags::default()),
        ));
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedMeshPipelines<GBufferPipeline>>()
            .init_resource::<SpecializedRenderPipelines<LightingPipeline>>()
            .init_resource::<DrawFunctions<GBuffer3d>>()
            .add_render_command::<GBuffer3d, DrawGBuffer>()
            .add_render_command::<GBuffer3d, DrawGBufferTextured>()
            .init_resource::<ViewSortedRenderPhases<GBuffer3d>>()
            .init_resource::<PendingGBufferQueues>()
            .init_resource::<FreshGBufferViews>()
            .init_resource::<MaterialsBuffer>()
            .init_resource::<ExtractedGBufferTextures>()
            .init_resource::<GBufferTextureBindGroups>()
            .init_resource::<ViewTermTextures>()
            .init_resource::<PaintedViews>()
            .init_resource::<LightingTerms>()
            .init_resource::<pipelines::LightingShaders>()
            .add_systems(
                RenderStartup,
                (
                    pipelines::init_pipelines.after(MeshPipelineSystems),
                    defaults::init_defaults,
                ),
            )
            .add_systems(
                ExtractSchedule,
                (
                    phase::extract_phases,
                    materials::extract_materials,
                    pipelines::extract_shadings,
                    textures::extract_textures,
                    painted::extract_painted_views
                        .in_set(DirtySpecializationSystems::CheckForChanges),
                ),
            )
            .add_systems(
                Render,
                (
                    phase::queue_gbuffer.in_set(RenderSystems::QueueMeshes),
                    painted::withhold_from_forward
                        .in_set(RenderSystems::QueueMeshes)
                        .after(phase::queue_gbuffer)
                        .after(bevy::pbr::queue_material_meshes),
                    sort_phase_system::<GBuffer3d>.in_set(RenderSystems::PhaseSort),
                    prepare::prepare_views.in_set(RenderSystems::PrepareResources),
                    (
                        materials::prepare_materials,
                        textures::prepare_texture_bind_groups,
                        prepare::prepare_lighting,
                    )
                        .in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .configure_sets(
                Core3d,
                (
                    LightingSystems::GBuffer,
                    LightingSystems::Geometry,
                    LightingSystems::Terms,
                    LightingSystems::Lighting,
                )
                    .chain()
                    .before(main_opaque_pass_3d)
                    .in_set(Core3dSystems::MainPass),
            )
            .add_systems(
                Core3d,
                (
                    passes::gbuffer_pass.in_set(LightingSystems::GBuffer),
                    passes::lighting_pass.in_set(LightingSystems::Lighting),
                ),
            );
    }
}
