//! Fur shells (section 4.4): a stack of slices around the object, each an alpha-tested noise
//! texture. Slice k of n sits k/n of the fur length out and keeps only texels whose random value
//! exceeds k/n, so tufts thin out towards their tips; inner slices are darker, standing in for
//! the light the tufts block. Drawn inner to outer (alpha mask with depth test, so the stack
//! composes correctly in any order, as the book's blended slices need that order).

use super::noise::Lcg;
use bevy::asset::RenderAssetUsages;
use bevy::image::{ImageAddressMode, ImageFilterMode, ImageSampler, ImageSamplerDescriptor};
use bevy::math::Affine2;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};

/// One random value per texel (the tuft cross-sections), deterministic from the seed.
pub fn tuft_values(seed: u32, size: u32) -> Vec<u8> {
    let mut rng = Lcg::new(seed ^ 0x5EED_F00D);
    (0..size * size)
        .map(|_| (rng.next_u32() >> 24) as u8)
        .collect()
}

/// The alpha cutoff of slice k of n: the fraction of tufts that stop below it.
pub fn shell_cutoff(k: u32, n: u32) -> f32 {
    ((k as f32 + 0.5) / n.max(1) as f32).clamp(0.02, 0.98)
}

/// An RGBA image whose alpha is the tuft value; nearest sampling, repeating.
pub fn tuft_image(seed: u32, size: u32) -> Image {
    let values = tuft_values(seed, size);
    let mut data = Vec::with_capacity(values.len() * 4);
    for v in values {
        data.extend_from_slice(&[255, 255, 255, v]);
    }
    let mut image = Image::new(
        Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8Unorm,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        mag_filter: ImageFilterMode::Nearest,
        min_filter: ImageFilterMode::Nearest,
        ..default()
    });
    image
}

/// Settings of a furry object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FurLook {
    pub shells: u32,
    /// Fur length as a fraction of the radius.
    pub length: f32,
    /// Tufts around the sphere (texture repeats).
    pub density: f32,
    pub color: Color,
}

/// Spawns a furry ball of `radius` at `at` (centre), as a parent with one child per shell.
pub fn spawn_fur_ball(
    ctx: &mut crate::sandbox::SceneCtx,
    at: Vec3,
    radius: f32,
    look: FurLook,
    seed: u32,
) -> Entity {
    let image = ctx
        .world
        .resource_mut::<Assets<Image>>()
        .add(tuft_image(seed, 32));
    let sphere = ctx.mesh(Sphere::new(radius).mesh().uv(48, 24));
    let base = look.color.to_linear();
    let skin = ctx.material(StandardMaterial {
        base_color: Color::from(base * 0.35),
        perceptual_roughness: 1.0,
        ..default()
    });
    let mut shells = Vec::with_capacity(look.shells as usize);
    for k in 0..look.shells {
        let t = (k + 1) as f32 / look.shells as f32;
        // Darker near the skin: the tufts shade each other.
        let shade = 0.35 + 0.65 * t;
        let mat = ctx.material(StandardMaterial {
            base_color: Color::from(base * shade),
            base_color_texture: Some(image.clone()),
            alpha_mode: AlphaMode::Mask(shell_cutoff(k, look.shells)),
            uv_transform: Affine2::from_scale(Vec2::new(look.density * 2.0, look.density)),
            perceptual_roughness: 1.0,
            cull_mode: None,
            ..default()
        });
        shells.push((mat, 1.0 + look.length * t));
    }
    let mut root = ctx.spawn((
        Mesh3d(sphere.clone()),
        MeshMaterial3d(skin),
        Transform::from_translation(at),
        Name::new("fur ball"),
    ));
    root.with_children(|c| {
        for (mat, scale) in shells {
            c.spawn((
                Mesh3d(sphere.clone()),
                MeshMaterial3d(mat),
                Transform::from_scale(Vec3::splat(scale)),
                bevy::light::NotShadowCaster,
            ));
        }
    });
    root.id()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tufts_thin_out_towards_the_tips() {
        let v = tuft_values(3, 64);
        assert_eq!(v, tuft_values(3, 64), "deterministic");
        let n = 16;
        let surviving: Vec<usize> = (0..n)
            .map(|k| {
                v.iter()
                    .filter(|&&x| x as f32 / 255.0 >= shell_cutoff(k, n))
                    .count()
            })
            .collect();
        assert!(surviving.windows(2).all(|w| w[0] >= w[1]), "{surviving:?}");
        // Roughly uniform values: about half the tufts reach half the length.
        let half = surviving[n as usize / 2] as f32 / v.len() as f32;
        assert!((half - 0.47).abs() < 0.08, "{half}");
    }
}
