//! Textured meshes in the render world: their [`GBufferTextures`] by main entity (and which of
//! them changed this frame, so the phase re-specializes them), and one bind group each, built
//! every frame with the defaults standing in for images not loaded yet or of the wrong kind.

use super::defaults::LightingDefaults;
use super::phase::GBuffer3d;
use super::pipelines::GBufferPipeline;
use crate::sandbox::lighting::gbuffer::GBufferTextures;
use bevy::platform::collections::{HashMap, HashSet};
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::ViewSortedRenderPhases;
use bevy::render::render_resource::*;
use bevy::render::renderer::RenderDevice;
use bevy::render::sync_world::MainEntity;
use bevy::render::texture::GpuImage;

/// Every mesh's [`GBufferTextures`], and the meshes whose textures came, went or changed in
/// this frame's extraction.
#[derive(Resource, Default)]
pub struct ExtractedGBufferTextures {
    pub map: HashMap<MainEntity, GBufferTextures>,
    pub changed: Vec<MainEntity>,
}

pub fn extract_textures(
    mut out: ResMut<ExtractedGBufferTextures>,
    meshes: Extract<Query<(Entity, &GBufferTextures)>>,
) {
    let new: HashMap<MainEntity, GBufferTextures> = meshes
        .iter()
        .map(|(e, t)| (MainEntity::from(e), t.clone()))
        .collect();
    let mut changed: Vec<MainEntity> = new
        .iter()
        .filter(|(e, t)| out.map.get(*e) != Some(*t))
        .map(|(e, _)| *e)
        .collect();
    changed.extend(out.map.keys().filter(|e| !new.contains_key(*e)).copied());
    out.changed = changed;
    out.map = new;
}

/// The bind group of each textured mesh (group 3 of the textured variant).
#[derive(Resource, Default)]
pub struct GBufferTextureBindGroups(pub HashMap<MainEntity, BindGroup>);

/// Can an image be sampled as a mesh's texture (a filterable 2D colour texture of one layer)?
pub fn is_material_texture(
    format: TextureFormat,
    dimension: TextureDimension,
    layers: u32,
) -> bool {
    format.sample_type(None, None) == Some(TextureSampleType::Float { filterable: true })
        && dimension == TextureDimension::D2
        && layers == 1
}

#[allow(clippy::too_many_arguments)]
pub fn prepare_texture_bind_groups(
    textures: Res<ExtractedGBufferTextures>,
    images: Res<RenderAssets<GpuImage>>,
    defaults: Option<Res<LightingDefaults>>,
    pipeline: Option<Res<GBufferPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    phases: Res<ViewSortedRenderPhases<GBuffer3d>>,
    mut groups: ResMut<GBufferTextureBindGroups>,
    mut warned: Local<HashSet<AssetId<Image>>>,
) {
    groups.0.clear();
    let (Some(defaults), Some(pipeline)) = (defaults, pipeline) else {
        return;
    };
    if textures.map.is_empty() || phases.is_empty() {
        return;
    }
    let layout = cache.get_bind_group_layout(&pipeline.textures_layout);
    for (entity, t) in &textures.map {
        let mut pick = |h: &Option<Handle<Image>>, default: &TextureView| -> TextureView {
            let Some(h) = h else { return default.clone() };
            let Some(gpu) = images.get(h) else {
                return default.clone();
            };
            let d = &gpu.texture_descriptor;
            if is_material_texture(d.format, d.dimension, d.size.depth_or_array_layers)
                && gpu
                    .texture_view_descriptor
                    .as_ref()
                    .and_then(|v| v.dimension)
                    .is_none_or(|v| v == TextureViewDimension::D2)
            {
                gpu.texture_view.clone()
            } else {
                if warned.insert(h.id()) {
                    warn!(
                        "G-buffer: texture {:?} is not a filterable 2D colour image ({:?}); its default is used",
                        h.id(),
                        d.format
                    );
                }
                default.clone()
            }
        };
        let base = pick(&t.base_color, &defaults.white);
        let normal = pick(&t.normal_map, &defaults.flat_normal);
        let depth = pick(&t.depth_map, &defaults.black);
        let group = device.create_bind_group(
            "gbuffer_textures",
            &layout,
            &BindGroupEntries::sequential((&base, &normal, &depth, &defaults.material_sampler)),
        );
        groups.0.insert(*entity, group);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_filterable_2d_colour_images_are_material_textures() {
        assert!(is_material_texture(
            TextureFormat::Rgba8UnormSrgb,
            TextureDimension::D2,
            1
        ));
        assert!(is_material_texture(
            TextureFormat::Rgba16Float,
            TextureDimension::D2,
            1
        ));
        assert!(!is_material_texture(
            TextureFormat::R32Float,
            TextureDimension::D2,
            1
        ));
        assert!(!is_material_texture(
            TextureFormat::Rgba8Unorm,
            TextureDimension::D2,
            6
        ));
        assert!(!is_material_texture(
            TextureFormat::Rgba8Uint,
            TextureDimension::D2,
            1
        ));
        assert!(!is_material_texture(
            TextureFormat::Rgba8Unorm,
            TextureDimension::D3,
            1
        ));
    }
}
