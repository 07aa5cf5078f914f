//! The background pass: one full-screen triangle per camera showing the sky (see
//! [`super::background`]), in each view's `Core3d` schedule after the opaque pass, where the
//! forward pass left the far plane; the latitude-longitude views are drawn over everything,
//! after the transparent pass. Its GPU span is `sky_background`. Added only with a render app.

use super::background::{Background, world_from_clip_rotation};
use crate::sandbox::fullscreen_pass::{FullscreenKey, draw_fullscreen, fullscreen_pipeline};
use bevy::core_pipeline::core_3d::{main_opaque_pass_3d, main_transparent_pass_3d};
use bevy::core_pipeline::{Core3dSystems, FullscreenShader, schedule::Core3d};
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::{sampler, texture_cube, uniform_buffer};
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::texture::GpuImage;
use bevy::render::view::{ExtractedView, ViewDepthTexture, ViewTarget};
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};
use std::collections::HashMap;

pub const SHADER: &str = "shaders://sky/background.wgsl";
/// The pass's GPU span.
pub const SPAN: &str = "sky_background";

/// On a camera that shows the sky behind its scene (put on the sandbox's cameras while the
/// chapter is on).
#[derive(Component, Clone, Copy, Debug, Default, ExtractComponent)]
pub struct SkyBackgroundView;

/// The cubes and what to show, for the render world (present while the chapter is on).
#[derive(Resource, Clone, Debug, PartialEq, ExtractResource)]
pub struct SkyBackgroundSource {
    pub sky: Handle<Image>,
    pub irradiance: Handle<Image>,
    pub show: Background,
    /// Over the whole view in latitude-longitude layout.
    pub lat_long: bool,
}

/// `background.wgsl`'s `Background`.
#[derive(Clone, Copy, ShaderType, Default)]
struct BackgroundUniform {
    world_from_clip: Mat4,
    viewport: Vec4,
    flags: Vec4,
}

#[derive(Resource)]
struct BackgroundPipeline {
    layout: BindGroupLayoutDescriptor,
    fullscreen: FullscreenShader,
    shader: Handle<Shader>,
    sampler: Sampler,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct BackgroundKey {
    view: FullscreenKey,
    /// Over everything (no depth test).
    cover: bool,
}

impl SpecializedRenderPipeline for BackgroundPipeline {
    type Key = BackgroundKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        // Behind the scene: where the forward pass's depth is still the far plane (reverse Z: 0).
        fullscreen_pipeline(
            "sky_background",
            &self.layout,
            &self.fullscreen,
            &self.shader,
            key.view,
            Some(if key.cover {
                CompareFunction::Always
            } else {
                CompareFunction::GreaterEqual
            }),
        )
    }
}

/// A view's pipeline and bind group this frame.
#[derive(Component)]
struct ViewBackground {
    pipeline: CachedRenderPipelineId,
    bind_group: BindGroup,
    cover: bool,
}

pub struct SkyBackgroundPlugin;

impl Plugin for SkyBackgroundPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((
            ExtractComponentPlugin::<SkyBackgroundView>::default(),
            ExtractResourcePlugin::<SkyBackgroundSource>::default(),
        ));
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedRenderPipelines<BackgroundPipeline>>()
            .add_systems(RenderStartup, init_pipeline)
            .add_systems(
                Render,
                prepare_backgrounds.in_set(RenderSystems::PrepareBindGroups),
            )
            .add_systems(
                Core3d,
                (
                    background_pass::<false>
                        .after(main_opaque_pass_3d)
                        .before(main_transparent_pass_3d),
                    background_pass::<true>.after(main_transparent_pass_3d),
                )
                    .in_set(Core3dSystems::MainPass),
            );
    }
}

fn init_pipeline(
    mut commands: Commands,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
    device: Res<RenderDevice>,
) {
    let filterable = TextureSampleType::Float { filterable: true };
    let layout = BindGroupLayoutDescriptor::new(
        "sky_background",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                uniform_buffer::<BackgroundUniform>(false),
                texture_cube(filterable),
                texture_cube(filterable),
                sampler(SamplerBindingType::Filtering),
            ),
        ),
    );
    commands.insert_resource(BackgroundPipeline {
        layout,
        fullscreen: fullscreen.clone(),
        shader: assets.load(SHADER),
        sampler: device.create_sampler(&SamplerDescriptor {
            label: Some("sky_background"),
            mag_filter: FilterMode::Linear,
            min_filter: FilterMode::Linear,
            ..default()
        }),
    });
}

#[allow(clippy::too_many_arguments)]
fn prepare_backgrounds(
    mut commands: Commands,
    views: Query<(Entity, &ExtractedView, &ViewTarget), With<SkyBackgroundView>>,
    stale: Query<Entity, (With<ViewBackground>, Without<SkyBackgroundView>)>,
    source: Option<Res<SkyBackgroundSource>>,
    pipeline: Option<Res<BackgroundPipeline>>,
    mut specialized: ResMut<SpecializedRenderPipelines<BackgroundPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    images: Res<RenderAssets<GpuImage>>,
    mut uniforms: Local<HashMap<Entity, UniformBuffer<BackgroundUniform>>>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewBackground>();
    }
    let (Some(source), Some(pipeline)) = (source, pipeline) else {
        for (e, ..) in &views {
            commands.entity(e).remove::<ViewBackground>();
        }
        return;
    };
    let (Some(sky), Some(irradiance)) = (images.get(&source.sky), images.get(&source.irradiance))
    else {
        return;
    };
    uniforms.retain(|e, _| views.contains(*e));
    let cover = source.lat_long;
    for (entity, view, target) in &views {
        let key = BackgroundKey {
            view: FullscreenKey::of(target),
            cover,
        };
        let id = specialized.specialize(&cache, &pipeline, key);
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let uniform = uniforms.entry(entity).or_default();
        uniform.set(BackgroundUniform {
            world_from_clip: world_from_clip_rotation(
                view.clip_from_view,
                view.world_from_view.rotation(),
            ),
            viewport: view.viewport.as_vec4(),
            flags: Vec4::new(
                flag(source.show == Background::Irradiance),
                flag(cover),
                0.0,
                0.0,
            ),
        });
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let bind_group = device.create_bind_group(
            "sky_background",
            &cache.get_bind_group_layout(&pipeline.layout),
            &BindGroupEntries::sequential((
                binding,
                &sky.texture_view,
                &irradiance.texture_view,
                &pipeline.sampler,
            )),
        );
        commands.entity(entity).insert(ViewBackground {
            pipeline: id,
            bind_group,
            cover,
        });
    }
}

/// The pass: behind the scene (`COVER` false, before the transparent pass) or over the view
/// (`COVER` true, after it), whichever the view's background asks for.
fn background_pass<const COVER: bool>(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &ViewDepthTexture,
        &ViewBackground,
    )>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, depth, background) = view.into_inner();
    if background.cover != COVER {
        return;
    }
    let Some(pipeline) = cache.get_render_pipeline(background.pipeline) else {
        return;
    };
    draw_fullscreen(
        &mut ctx,
        SPAN,
        camera,
        target,
        Some(depth),
        pipeline,
        &background.bind_group,
    );
}
