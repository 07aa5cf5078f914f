//! Turbulence textures, made on first use, and the wood material following the parameters.

use super::*;
use bevy::asset::RenderAssetUsages;
use bevy::prelude::*;

/// Turbulence textures for shaders: 2D at three scales (256², R8) and one 3D (64³, R8), made the
/// first time a plugin asks with [`noise_textures`] (about a second of work, so not at start).
#[derive(Resource, Clone)]
pub struct NoiseTextures {
    /// Scales 1, 4 and 16 (features per texture side).
    pub d2: [Handle<Image>; 3],
    pub d3: Handle<Image>,
}

/// The noise textures, made on first use.
pub fn noise_textures(world: &mut World) -> NoiseTextures {
    use bevy::image::{ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
    use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
    if let Some(t) = world.get_resource::<NoiseTextures>() {
        return t.clone();
    }
    let mut images = world.resource_mut::<Assets<Image>>();
    let repeat = || {
        ImageSampler::Descriptor(ImageSamplerDescriptor {
            address_mode_u: ImageAddressMode::Repeat,
            address_mode_v: ImageAddressMode::Repeat,
            address_mode_w: ImageAddressMode::Repeat,
            ..default()
        })
    };
    let mut make = |size: u32, depth: u32, data: Vec<u8>| {
        let dim = if depth > 1 {
            TextureDimension::D3
        } else {
            TextureDimension::D2
        };
        let mut img = Image::new(
            Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: depth,
            },
            dim,
            data,
            TextureFormat::R8Unorm,
            RenderAssetUsages::default(),
        );
        img.sampler = repeat();
        images.add(img)
    };
    let d2 = [1.0, 4.0, 16.0].map(|s| make(256, 1, noise::texture_2d(11, 256, s, 5)));
    let d3 = make(64, 64, noise::texture_3d(12, 64, 2.0, 4));
    let textures = NoiseTextures { d2, d3 };
    world.insert_resource(textures.clone());
    textures
}

/// Where a wooden object's grain axis is.
#[derive(Component)]
pub struct WoodGrain(pub Vec3);

pub(super) fn update_wood(
    params: Res<ProceduralParams>,
    materials: Option<ResMut<Assets<wood::WoodMaterial>>>,
    woods: Query<(&WoodGrain, &MeshMaterial3d<wood::WoodMaterial>)>,
) {
    let Some(mut materials) = materials else {
        return;
    };
    if !params.is_changed() {
        return;
    }
    for (grain, m) in &woods {
        if let Some(mut mat) = materials.get_mut(&m.0) {
            mat.extension.settings = params.wood_settings(grain.0);
        }
    }
}
