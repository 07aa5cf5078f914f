//! The ambient occlusion's render-world side: two full-screen passes per view with
//! [`AoTargets`], in the view's `Core3d` schedule among the lighting service's term passes
//! (after the G-buffer pass, before the lighting pass): eq. 8.2 from the G-buffer into the raw
//! AO image (span `ao`), then the depth-aware blur into the blurred one (span `ao_blur`).

use super::ao_targets::{AO_FORMAT, AoTargets, AoUniform};
use crate::sandbox::lighting::LightingSystems;
use crate::sandbox::lighting::render::prepare::ViewGBuffer;
use bevy::core_pipeline::{FullscreenShader, schedule::Core3d};
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::{texture_2d, uniform_buffer};
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::texture::GpuImage;
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};
use std::collections::HashMap;

pub const SHADER: &str = "shaders://shadows/ao.wgsl";
/// The GPU span of eq. 8.2's pass.
pub const AO_SPAN: &str = "ao";
/// The GPU span of the blur.
pub const BLUR_SPAN: &str = "ao_blur";

#[derive(Resource)]
struct AoPipelines {
    layout: BindGroupLayoutDescriptor,
    occlusion: CachedRenderPipelineId,
    blur: CachedRenderPipelineId,
}

/// A view's bind groups this frame: eq. 8.2 (binding the blurred image where the blur reads
/// the raw one, unused) and the blur.
#[derive(Component)]
struct ViewAo {
    occlusion: BindGroup,
    blur: BindGroup,
    raw: TextureView,
    blurred: TextureView,
}

pub struct AoRenderPlugin;

impl Plugin for AoRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<AoTargets>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .add_systems(RenderStartup, init_pipelines)
            .add_systems(Render, prepare_ao.in_set(RenderSystems::PrepareBindGroups))
            .add_systems(Core3d, ao_passes.in_set(LightingSystems::Terms));
    }
}

fn init_pipelines(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
    cache: Res<PipelineCache>,
) {
    let unfilterable = TextureSampleType::Float { filterable: false };
    let layout = BindGroupLayoutDescriptor::new(
        "ao",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(unfilterable),
                texture_2d(unfilterable),
                uniform_buffer::<AoUniform>(false),
                texture_2d(unfilterable),
            ),
        ),
    );
    let shader: Handle<Shader> = assets.load(SHADER);
    let pipeline = |entry: &'static str| RenderPipelineDescriptor {
        label: Some(format!("ao_{entry}").into()),
        layout: vec![layout.clone()],
        vertex: fullscreen.to_vertex_state(),
        fragment: Some(FragmentState {
            shader: shader.clone(),
            entry_point: Some(entry.into()),
            targets: vec![Some(ColorTargetState {
                format: AO_FORMAT,
                blend: None,
                write_mask: ColorWrites::ALL,
            })],
            ..default()
        }),
        ..default()
    };
    let occlusion = cache.queue_render_pipeline(pipeline("occlusion"));
    let blur = cache.queue_render_pipeline(pipeline("blur"));
    commands.insert_resource(AoPipelines {
        layout,
        occlusion,
        blur,
    });
}

#[allow(clippy::too_many_arguments)]
fn prepare_ao(
    mut commands: Commands,
    views: Query<(Entity, &AoTargets, &ViewGBuffer)>,
    stale: Query<Entity, (With<ViewAo>, Without<AoTargets>)>,
    pipelines: Option<Res<AoPipelines>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    images: Res<RenderAssets<GpuImage>>,
    mut uniforms: Local<HashMap<Entity, UniformBuffer<AoUniform>>>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewAo>();
    }
    let Some(pipelines) = pipelines else { return };
    uniforms.retain(|e, _| views.contains(*e));
    let layout = cache.get_bind_group_layout(&pipelines.layout);
    for (entity, ao, g) in &views {
        let (Some(raw), Some(blurred)) = (images.get(&ao.raw), images.get(&ao.blurred)) else {
            continue;
        };
        let uniform = uniforms.entry(entity).or_default();
        uniform.set(ao.uniform);
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let group = |read: &TextureView| {
            device.create_bind_group(
                "ao",
                &layout,
                &BindGroupEntries::sequential((&g.position, &g.normal, binding.clone(), read)),
            )
        };
        commands.entity(entity).insert(ViewAo {
            occlusion: group(&blurred.texture_view),
            blur: group(&raw.texture_view),
            raw: raw.texture_view.clone(),
            blurred: blurred.texture_view.clone(),
        });
    }
}

fn ao_passes(
    view: ViewQuery<&ViewAo>,
    pipelines: Option<Res<AoPipelines>>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let ao = view.into_inner();
    let Some(pipelines) = pipelines else { return };
    let (Some(occlusion), Some(blur)) = (
        cache.get_render_pipeline(pipelines.occlusion),
        cache.get_render_pipeline(pipelines.blur),
    ) else {
        return;
    };
    for (span, pipeline, group, target) in [
        (AO_SPAN, occlusion, &ao.occlusion, &ao.raw),
        (BLUR_SPAN, blur, &ao.blur, &ao.blurred),
    ] {
        crate::sandbox::fullscreen_pass::draw_fullscreen_into(
            &mut ctx,
            span,
            target,
            LinearRgba::WHITE,
            pipeline,
            &[(group, &[])],
        );
    }
}
