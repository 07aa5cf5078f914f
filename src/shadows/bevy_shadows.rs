//! Bevy's cascaded shadow maps as the lighting pass's visibility term (`shadows.method=bevy`),
//! so that the A/B against ours compares the shadows alone, in the same lighting: one
//! full-screen pass (span `bevy_shadow_visibility`) among the lighting service's term passes
//! that binds Bevy's mesh view bind group and evaluates Bevy's own `fetch_directional_shadow`
//! (its cascades, its biases, the view's `ShadowFilteringMethod`) at each G-buffer pixel. Bevy's
//! shadow passes themselves run in Bevy's light views and record no GPU span in 0.19.1.

use super::shadow_targets::{ShadowTargets, VISIBILITY_FORMAT};
use crate::sandbox::fullscreen_pass::draw_fullscreen_into;
use crate::sandbox::lighting::LightingSystems;
use crate::sandbox::lighting::render::prepare::ViewGBuffer;
use bevy::core_pipeline::{FullscreenShader, schedule::Core3d};
use bevy::pbr::{
    MeshPipeline, MeshPipelineKey, MeshPipelineSystems, MeshPipelineViewLayoutKey,
    MeshViewBindGroup, ViewKeyCache,
};
use bevy::prelude::*;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::texture_2d;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, ViewQuery};
use bevy::render::texture::GpuImage;
use bevy::render::view::ExtractedView;
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};

pub const SHADER: &str = "shaders://shadows/bevy_visibility.wgsl";
/// The GPU span of the pass.
pub const BEVY_VISIBILITY_SPAN: &str = "bevy_shadow_visibility";

pub struct BevyShadowsPlugin;

impl Plugin for BevyShadowsPlugin {
    fn build(&self, app: &mut App) {
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedRenderPipelines<BevyVisibilityPipeline>>()
            .add_systems(RenderStartup, init_pipeline.after(MeshPipelineSystems))
            .add_systems(Render, prepare.in_set(RenderSystems::PrepareBindGroups))
            .add_systems(Core3d, pass.in_set(LightingSystems::Terms));
    }
}

#[derive(Resource)]
pub struct BevyVisibilityPipeline {
    mesh_pipeline: MeshPipeline,
    gbuffer_layout: BindGroupLayoutDescriptor,
    fullscreen: FullscreenShader,
    shader: Handle<Shader>,
}

/// A variant: the view's bind group layout and its shadow filtering.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct BevyVisibilityKey {
    layout: MeshPipelineViewLayoutKey,
    filter: MeshPipelineKey,
}

fn init_pipeline(
    mut commands: Commands,
    mesh_pipeline: Res<MeshPipeline>,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
) {
    let unfilterable = TextureSampleType::Float { filterable: false };
    commands.insert_resource(BevyVisibilityPipeline {
        mesh_pipeline: mesh_pipeline.clone(),
        gbuffer_layout: BindGroupLayoutDescriptor::new(
            "bevy_shadow_visibility",
            &BindGroupLayoutEntries::sequential(
                ShaderStages::FRAGMENT,
                (texture_2d(unfilterable), texture_2d(unfilterable)),
            ),
        ),
        fullscreen: fullscreen.clone(),
        shader: assets.load(SHADER),
    });
}

impl SpecializedRenderPipeline for BevyVisibilityPipeline {
    type Key = BevyVisibilityKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let filter = if key.filter == MeshPipelineKey::SHADOW_FILTER_METHOD_GAUSSIAN {
            "SHADOW_FILTER_METHOD_GAUSSIAN"
        } else if key.filter == MeshPipelineKey::SHADOW_FILTER_METHOD_TEMPORAL {
            "SHADOW_FILTER_METHOD_TEMPORAL"
        } else {
            "SHADOW_FILTER_METHOD_HARDWARE_2X2"
        };
        let view_layout = self.mesh_pipeline.get_view_layout(key.layout);
        RenderPipelineDescriptor {
            label: Some("bevy_shadow_visibility".into()),
            layout: vec![view_layout.main_layout.clone(), self.gbuffer_layout.clone()],
            vertex: self.fullscreen.to_vertex_state(),
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs: vec![filter.into()],
                entry_point: Some("visibility".into()),
                targets: vec![Some(ColorTargetState {
                    format: VISIBILITY_FORMAT,
                    blend: None,
                    write_mask: ColorWrites::ALL,
                })],
            }),
            ..default()
        }
    }
}

/// A view's pipeline and G-buffer bind group this frame.
#[derive(Component)]
struct ViewBevyShadows {
    pipeline: CachedRenderPipelineId,
    group: BindGroup,
    target: TextureView,
}

#[allow(clippy::too_many_arguments)]
fn prepare(
    mut commands: Commands,
    views: Query<(Entity, &ExtractedView, &ShadowTargets, &ViewGBuffer)>,
    stale: Query<Entity, With<ViewBevyShadows>>,
    pipeline: Option<Res<BevyVisibilityPipeline>>,
    mut specialized: ResMut<SpecializedRenderPipelines<BevyVisibilityPipeline>>,
    view_keys: Res<ViewKeyCache>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    images: Res<RenderAssets<GpuImage>>,
) {
    for e in &stale {
        if !views.get(e).is_ok_and(|v| v.2.map.is_none()) {
            commands.entity(e).remove::<ViewBevyShadows>();
        }
    }
    let Some(pipeline) = pipeline else { return };
    for (entity, view, s, g) in &views {
        if s.map.is_some() {
            continue;
        }
        let (Some(&view_key), Some(visibility)) = (
            view_keys.get(&view.retained_view_entity),
            images.get(&s.visibility),
        ) else {
            continue;
        };
        let key = BevyVisibilityKey {
            layout: MeshPipelineViewLayoutKey::from(view_key),
            filter: view_key.intersection(MeshPipelineKey::SHADOW_FILTER_METHOD_RESERVED_BITS),
        };
        let group = device.create_bind_group(
            "bevy_shadow_visibility",
            &cache.get_bind_group_layout(&pipeline.gbuffer_layout),
            &BindGroupEntries::sequential((&g.position, &g.normal)),
        );
        commands.entity(entity).insert(ViewBevyShadows {
            pipeline: specialized.specialize(&cache, &pipeline, key),
            group,
            target: visibility.texture_view.clone(),
        });
    }
}

fn pass(
    view: ViewQuery<(&ViewBevyShadows, &MeshViewBindGroup)>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (s, mesh_view) = view.into_inner();
    let Some(pipeline) = cache.get_render_pipeline(s.pipeline) else {
        return;
    };
    draw_fullscreen_into(
        &mut ctx,
        BEVY_VISIBILITY_SPAN,
        &s.target,
        LinearRgba::WHITE,
        pipeline,
        &[(&mesh_view.main, &mesh_view.main_offsets), (&s.group, &[])],
    );
}
