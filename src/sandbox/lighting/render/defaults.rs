//! The 1x1 textures bound where nothing else is: the neutral term of each slot, and the
//! defaults of a textured mesh's missing maps; and the two samplers.

use crate::sandbox::lighting::terms::{LightingTerm, TermSpace};
use bevy::prelude::*;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};

/// Default textures and samplers of the G-buffer and the lighting pass.
#[derive(Resource)]
pub struct LightingDefaults {
    /// The neutral texture of each term slot, in [`LightingTerm::ALL`] order.
    pub terms: [TextureView; 4],
    /// Base colour: white.
    pub white: TextureView,
    /// Normal map: the unperturbed normal (0, 0, 1).
    pub flat_normal: TextureView,
    /// Depth map: 0, no parallax.
    pub black: TextureView,
    /// Linear, repeating: a mesh's textures.
    pub material_sampler: Sampler,
    /// Linear, clamped: the cube terms.
    pub cube_sampler: Sampler,
}

fn texel(device: &RenderDevice, queue: &RenderQueue, rgba: [u8; 4], cube: bool) -> TextureView {
    let layers = if cube { 6 } else { 1 };
    let data: Vec<u8> = (0..layers).flat_map(|_| rgba).collect();
    let texture = device.create_texture_with_data(
        queue,
        &TextureDescriptor {
            label: Some("lighting_default"),
            size: Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: TextureDimension::D2,
            format: TextureFormat::Rgba8Unorm,
            usage: TextureUsages::TEXTURE_BINDING | TextureUsages::COPY_DST,
            view_formats: &[],
        },
        TextureDataOrder::default(),
        &data,
    );
    texture.create_view(&TextureViewDescriptor {
        dimension: Some(if cube {
            TextureViewDimension::Cube
        } else {
            TextureViewDimension::D2
        }),
        ..default()
    })
}

pub fn init_defaults(mut commands: Commands, device: Res<RenderDevice>, queue: Res<RenderQueue>) {
    let terms = LightingTerm::ALL.map(|t| {
        texel(
            &device,
            &queue,
            t.neutral_texel(),
            t.space() == TermSpace::Cube,
        )
    });
    let linear = |address| SamplerDescriptor {
        address_mode_u: address,
        address_mode_v: address,
        address_mode_w: address,
        mag_filter: FilterMode::Linear,
        min_filter: FilterMode::Linear,
        mipmap_filter: MipmapFilterMode::Linear,
        ..default()
    };
    commands.insert_resource(LightingDefaults {
        terms,
        white: texel(&device, &queue, [255; 4], false),
        flat_normal: texel(&device, &queue, [128, 128, 255, 255], false),
        black: texel(&device, &queue, [0, 0, 0, 255], false),
        material_sampler: device.create_sampler(&linear(AddressMode::Repeat)),
        cube_sampler: device.create_sampler(&linear(AddressMode::ClampToEdge)),
    });
}
