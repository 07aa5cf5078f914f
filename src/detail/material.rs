//! The room's material: one Bevy `Material` whose shader (`shaders/detail/room.wgsl`) does every
//! mapping mode, and the GPU images of a surface (colour with its mipmaps, the height map, and
//! for the core's G-buffer a normal map and a depth map made from the same height map).

use super::heightmap::{HeightMap, Surface};
use super::mapping;
use bevy::asset::RenderAssetUsages;
use bevy::image::{ImageAddressMode, ImageFilterMode, ImageSampler, ImageSamplerDescriptor};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, Extent3d, ShaderType, TextureDimension, TextureFormat,
};

pub const ROOM_SHADER: &str = "shaders://detail/room.wgsl";

/// The shader's constants (the panel's values, the light).
#[derive(ShaderType, Clone, Copy, Debug, Default, Reflect, PartialEq)]
pub struct RoomUniform {
    /// The point light: world position (xyz) and strength (w).
    pub light: Vec4,
    /// depth_scale, step_length (texels), texels a side of the height map, max_steps.
    pub march: Vec4,
    /// The mode's index, then unused.
    pub mode: Vec4,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct RoomMaterial {
    #[uniform(0)]
    pub settings: RoomUniform,
    #[texture(1)]
    #[sampler(2)]
    pub color: Handle<Image>,
    #[texture(3)]
    pub height: Handle<Image>,
}

impl Material for RoomMaterial {
    fn vertex_shader() -> bevy::shader::ShaderRef {
        ROOM_SHADER.into()
    }
    fn fragment_shader() -> bevy::shader::ShaderRef {
        ROOM_SHADER.into()
    }
}

/// Repeat addressing, trilinear and anisotropic filtering: the maps tile over the walls, and
/// the mipmaps are the textures' own LoD (section 10.3).
pub fn tiling_sampler() -> ImageSampler {
    ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        address_mode_w: ImageAddressMode::Repeat,
        mag_filter: ImageFilterMode::Linear,
        min_filter: ImageFilterMode::Linear,
        mipmap_filter: ImageFilterMode::Linear,
        anisotropy_clamp: 8,
        ..default()
    })
}

/// A square image of one level with the tiling sampler.
fn tiling_image(size: u32, data: Vec<u8>, format: TextureFormat) -> Image {
    let mut image = Image::new(
        Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        format,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.sampler = tiling_sampler();
    image
}

fn srgb_byte(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// The colour texture, sRGB, with its full mip chain (each level the mean of four texels of the
/// one above, in linear light).
pub fn color_image(surface: &Surface) -> Image {
    let mut size = surface.height.size;
    let mut level: Vec<Vec3> = surface.color.clone();
    let mut data = Vec::new();
    let mut levels = 0;
    loop {
        data.extend(
            level
                .iter()
                .flat_map(|c| [srgb_byte(c.x), srgb_byte(c.y), srgb_byte(c.z), 255]),
        );
        levels += 1;
        if size == 1 || size % 2 == 1 {
            break;
        }
        let half = size / 2;
        let at = |x: u32, y: u32| level[(y * size + x) as usize];
        level = (0..half * half)
            .map(|k| {
                let (x, y) = (k % half * 2, k / half * 2);
                (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) / 4.0
            })
            .collect();
        size = half;
    }
    let mut image = tiling_image(
        surface.height.size,
        data[..(surface.height.size as usize).pow(2) * 4].to_vec(),
        TextureFormat::Rgba8UnormSrgb,
    );
    // The levels follow the first in the data, as Bevy uploads a mip chain.
    image.data = Some(data);
    image.texture_descriptor.mip_level_count = levels;
    image
}

/// An f32 in 0..1 (or a little past) as IEEE half-precision bits.
pub fn f16_bits(v: f32) -> u16 {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 65_000.0)
    };
    if v < 6.1e-5 {
        // Subnormal: v / 2^-24.
        return (v / 5.960_464_5e-8).round() as u16;
    }
    let bits = v.to_bits();
    let exp = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mant = (bits >> 13) & 0x3ff;
    let round = (bits >> 12) & 1;
    (((exp as u32) << 10 | mant) + round) as u16
}

fn r16f_image(size: u32, values: impl Iterator<Item = f32>) -> Image {
    let data = values.flat_map(|v| f16_bits(v).to_le_bytes()).collect();
    tiling_image(size, data, TextureFormat::R16Float)
}

/// The height map as the shader samples it (r16f, 1 at the surface).
pub fn height_image(map: &HeightMap) -> Image {
    r16f_image(map.size, map.heights.iter().copied())
}

/// The depth map of the core G-buffer's parallax (r16f, 0 at the surface, 1 deepest).
pub fn depth_image(map: &HeightMap) -> Image {
    r16f_image(map.size, map.heights.iter().map(|h| 1.0 - h))
}

/// The tangent-space normal map of the core G-buffer (rgba8, linear), by eq. 10.2-10.3.
pub fn normal_image(map: &HeightMap, depth_scale: f32) -> Image {
    tiling_image(
        map.size,
        mapping::normal_map_rgba(map, depth_scale),
        TextureFormat::Rgba8Unorm,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn half_to_f32(h: u16) -> f32 {
        let e = ((h >> 10) & 0x1f) as i32;
        let m = (h & 0x3ff) as f32;
        if e == 0 {
            m * 5.960_464_5e-8
        } else {
            (1.0 + m / 1024.0) * 2f32.powi(e - 15)
        }
    }

    #[test]
    fn halves_round_trip_the_heights() {
        for i in 0..=1000 {
            let v = i as f32 / 1000.0;
            assert!(
                (half_to_f32(f16_bits(v)) - v).abs() <= v * 1e-3 + 1e-6,
                "{v}"
            );
        }
        assert_eq!(f16_bits(1.0), 0x3c00);
        assert_eq!(f16_bits(f32::NAN), 0);
    }

    #[test]
    fn the_colour_image_has_its_mip_chain() {
        let s = super::super::heightmap::generate(super::super::heightmap::Pattern::Tiles, 64, 1);
        let img = color_image(&s);
        assert_eq!(img.texture_descriptor.mip_level_count, 7);
        let bytes: usize = (0..7).map(|l| (64usize >> l).pow(2) * 4).sum();
        assert_eq!(img.data.as_ref().map(|d| d.len()), Some(bytes));
    }
}
