//! Per-frame GPU resources: each G-buffer view's texture views and depth buffer, and each
//! painted view's lighting pipeline and bind group (the G-buffer, the constants, and whatever
//! fills each term slot). The material table's buffer is [`super::materials`].

use super::defaults::LightingDefaults;
use super::painted::PaintedViews;
use super::pipelines::{LightingKey, LightingPipeline, LightingShaders};
use crate::sandbox::fullscreen_pass::FullscreenKey;
use crate::sandbox::lighting::gbuffer::{DEPTH_FORMAT, GBufferTargets};
use crate::sandbox::lighting::style::{LightingUniform, ViewLighting};
use crate::sandbox::lighting::terms::{LightingTerm, LightingTerms, TermFit, TermTexture, fit};
use bevy::platform::collections::{HashMap, HashSet};
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::texture::{CachedTexture, GpuImage, TextureCache};
use bevy::render::view::{ExtractedView, ViewDepthTexture, ViewTarget};

/// A view's G-buffer in the render world: the three targets (Bevy images, so tests and other
/// chapters can read them) and its depth: the view's own depth texture in a painted view
/// (the G-buffer pass writes it, and Bevy's forward pass tests against it), else a depth
/// buffer of the G-buffer's own. Present while the view has [`GBufferTargets`].
#[derive(Component)]
pub struct ViewGBuffer {
    pub position: TextureView,
    pub normal: TextureView,
    pub material: TextureView,
    /// The G-buffer's own depth, used while the view is not painted.
    pub own_depth: CachedTexture,
    /// Painted this frame ([`super::painted::PaintedViews`]).
    pub painted: bool,
}

impl ViewGBuffer {
    /// The depth the G-buffer is drawn with: the view's in a painted view, else its own.
    pub fn depth<'a>(&'a self, view_depth: &'a ViewDepthTexture) -> &'a TextureView {
        if self.painted {
            view_depth.view()
        } else {
            &self.own_depth.default_view
        }
    }
}

/// A painted view's lighting pipeline and bind group.
#[derive(Component)]
pub struct ViewLightingPass {
    pub pipeline: CachedRenderPipelineId,
    pub bind_group: BindGroup,
}

/// Terms a render-world pass computes per view (ambient occlusion at half resolution, say):
/// register the view entity's texture for a slot every frame, before
/// `RenderSystems::PrepareBindGroups` (in `RenderSystems::PrepareResources`, for one). They
/// come before the images of [`LightingTerms`] and last one frame.
#[derive(Resource, Default)]
pub struct ViewTermTextures(HashMap<(Entity, LightingTerm), TextureView>);

impl ViewTermTextures {
    /// Fill `term` in `view` with `texture` this frame.
    pub fn register(&mut self, view: Entity, term: LightingTerm, texture: TextureView) {
        self.0.insert((view, term), texture);
    }
}

pub fn prepare_views(
    mut commands: Commands,
    views: Query<(Entity, &GBufferTargets, &ExtractedCamera, &ExtractedView)>,
    stale: Query<Entity, (With<ViewGBuffer>, Without<GBufferTargets>)>,
    painted: Res<PaintedViews>,
    images: Res<RenderAssets<GpuImage>>,
    mut textures: ResMut<TextureCache>,
    device: Res<RenderDevice>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewGBuffer>();
    }
    for (entity, targets, camera, view) in &views {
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
        commands.entity(entity).insert(ViewGBuffer {
            position: p.texture_view.clone(),
            normal: n.texture_view.clone(),
            material: m.texture_view.clone(),
            own_depth: depth,
            painted: painted.contains(&view.retained_view_entity),
        });
    }
}

/// What fills `term` in `view`: its render-world texture, else the registered image if it
/// fits, else the neutral default.
fn term_view(
    term: LightingTerm,
    view: Entity,
    per_view: &HashMap<(Entity, LightingTerm), TextureView>,
    terms: &LightingTerms,
    images: &RenderAssets<GpuImage>,
    defaults: &LightingDefaults,
    warned: &mut HashSet<(LightingTerm, AssetId<Image>)>,
) -> TextureView {
    let neutral = &defaults.terms[LightingTerm::ALL
        .iter()
        .position(|t| *t == term)
        .unwrap_or(0)];
    if let Some(v) = per_view.get(&(view, term)) {
        return v.clone();
    }
    let Some(handle) = terms.image(term) else {
        return neutral.clone();
    };
    let Some(gpu) = images.get(handle) else {
        return neutral.clone();
    };
    let d = &gpu.texture_descriptor;
    let shape = TermTexture {
        format: d.format,
        dimension: d.dimension,
        size: UVec3::new(d.size.width, d.size.height, d.size.depth_or_array_layers),
        view: gpu
            .texture_view_descriptor
            .as_ref()
            .and_then(|v| v.dimension),
    };
    match fit(term, &shape) {
        TermFit::Bind => gpu.texture_view.clone(),
        TermFit::CubeView => gpu.texture.create_view(&TextureViewDescriptor {
            dimension: Some(TextureViewDimension::Cube),
            ..default()
        }),
        TermFit::Reject(why) => {
            if warned.insert((term, handle.id())) {
                warn!(
                    "lighting: the {} term {:?} ({:?}) is not used: {why}",
                    term.name(),
                    handle.id(),
                    d.format
                );
            }
            neutral.clone()
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub fn prepare_lighting(
    mut commands: Commands,
    views: Query<(Entity, &ViewGBuffer, &ViewTarget, &ViewLighting)>,
    stale: Query<Entity, (With<ViewLightingPass>, Without<ViewLighting>)>,
    pipeline: Option<Res<LightingPipeline>>,
    defaults: Option<Res<LightingDefaults>>,
    mut specialized: ResMut<SpecializedRenderPipelines<LightingPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    terms: Res<LightingTerms>,
    mut per_view: ResMut<ViewTermTextures>,
    images: Res<RenderAssets<GpuImage>>,
    mut uniforms: Local<HashMap<Entity, UniformBuffer<LightingUniform>>>,
    mut warned: Local<HashSet<(LightingTerm, AssetId<Image>)>>,
    assets: Res<AssetServer>,
    mut shaders: ResMut<LightingShaders>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewLightingPass>();
    }
    let registered = std::mem::take(&mut per_view.0);
    let (Some(pipeline), Some(defaults)) = (pipeline, defaults) else {
        return;
    };
    uniforms.retain(|e, _| views.contains(*e));
    for (entity, g, target, lighting) in &views {
        if !g.painted {
            // Still multisampled (its MSAA goes off next frame): drawn forward this frame.
            commands.entity(entity).remove::<ViewLightingPass>();
            continue;
        }
        let shading = shaders.get(lighting.shader, &assets);
        let key = LightingKey {
            target: FullscreenKey::of(target),
            shading,
        };
        let id = specialized.specialize(&cache, &pipeline, key);
        let uniform = uniforms.entry(entity).or_default();
        // A provider's scale goes with its registered image (a view's own texture is unscaled).
        let scale = |t: LightingTerm| {
            if registered.contains_key(&(entity, t)) {
                1.0
            } else {
                terms.scale(t)
            }
        };
        let mut u = lighting.uniform;
        u.irradiance_scale = scale(LightingTerm::Irradiance);
        u.reflection_scale = scale(LightingTerm::Reflection);
        uniform.set(u);
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let [vis, occ, irr, refl] = LightingTerm::ALL.map(|t| {
            term_view(
                t,
                entity,
                &registered,
                &terms,
                &images,
                &defaults,
                &mut warned,
            )
        });
        let bind_group = device.create_bind_group(
            "lighting",
            &cache.get_bind_group_layout(&pipeline.layout),
            &BindGroupEntries::sequential((
                &g.position,
                &g.normal,
                &g.material,
                binding,
                &vis,
                &occ,
                &irr,
                &refl,
                &defaults.cube_sampler,
            )),
        );
        commands.entity(entity).insert(ViewLightingPass {
            pipeline: id,
            bind_group,
        });
    }
}
