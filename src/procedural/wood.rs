//! Wood (Fig. 4.7): a saw-tooth of the distance from the trunk's axis, its lookup point warped
//! by noise, turbulence added to the value, mapped to two browns. `wood` below is the CPU
//! reference of `shaders/procedural/wood.wgsl` (which evaluates it relative to the material's
//! `center`); [`WoodMaterial`] is the material any plugin can put on its meshes.

use super::noise::{WaveNoise, turbulence};
use bevy::math::{Vec3, Vec4};
use bevy::pbr::{ExtendedMaterial, MaterialExtension};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::shader::ShaderRef;

pub const SHADER: &str = "shaders://procedural/wood.wgsl";
pub const WAVES: usize = 16;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WoodLook {
    /// Rings per unit of distance from the axis.
    pub rings: f32,
    /// How far noise moves the lookup point (units).
    pub warp: f32,
    /// Weight of the turbulence added to the saw-tooth.
    pub turbulence: f32,
}

/// The saw-tooth value in [0, 1) (plus turbulence) at a point, with the axis along y.
pub fn wood(look: &WoodLook, noise: &WaveNoise, p: Vec3) -> f32 {
    let warped =
        p + Vec3::new(noise.sample3(p * 8.0), 0.0, noise.sample3(p * 8.0 + 17.0)) * look.warp;
    let r = Vec3::new(warped.x, 0.0, warped.z).length();
    let saw = (r * look.rings).fract();
    saw + look.turbulence * turbulence(|q| noise.sample3(q), p * 4.0, 4)
}

/// Mirrors `WoodSettings` in the shader.
#[derive(Clone, Copy, Debug, ShaderType, Reflect)]
pub struct WoodSettings {
    pub waves: [Vec4; WAVES],
    pub light: Vec4,
    pub dark: Vec4,
    /// The trunk's axis runs along y through this world point.
    pub center: Vec4,
    pub rings: f32,
    pub warp: f32,
    pub turbulence: f32,
    pub _pad: f32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct WoodExtension {
    #[uniform(100)]
    pub settings: WoodSettings,
}

impl MaterialExtension for WoodExtension {
    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }
    fn deferred_fragment_shader() -> ShaderRef {
        SHADER.into()
    }
}

pub type WoodMaterial = ExtendedMaterial<StandardMaterial, WoodExtension>;

/// The wood settings for a look, its colours (linear), a seed and the world point the grain's
/// axis passes through (the grain is fixed in the world, cut from one big trunk).
pub fn settings(
    look: &WoodLook,
    light: LinearRgba,
    dark: LinearRgba,
    seed: u32,
    center: Vec3,
) -> WoodSettings {
    let waves = WaveNoise::new(seed, WAVES, 0.5, 3).packed();
    WoodSettings {
        waves,
        light: light.to_vec4(),
        dark: dark.to_vec4(),
        center: center.extend(1.0),
        rings: look.rings,
        warp: look.warp,
        turbulence: look.turbulence,
        _pad: 0.0,
    }
}

pub fn material(s: WoodSettings) -> WoodMaterial {
    ExtendedMaterial {
        base: StandardMaterial {
            base_color: Color::WHITE,
            perceptual_roughness: 0.7,
            ..default()
        },
        extension: WoodExtension { settings: s },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_are_a_saw_tooth_of_the_radius() {
        let n = WaveNoise::new(1, WAVES, 0.5, 3);
        let plain = WoodLook {
            rings: 4.0,
            warp: 0.0,
            turbulence: 0.0,
        };
        // Without warp and turbulence: fract(4 r), the same on every ray from the axis.
        for r in [0.1f32, 0.3, 0.61, 0.9] {
            let a = wood(&plain, &n, Vec3::new(r, 0.2, 0.0));
            let b = wood(&plain, &n, Vec3::new(0.0, -0.7, r));
            assert!((a - (4.0 * r).fract()).abs() < 1e-5 && (a - b).abs() < 1e-5);
        }
        // Warp and turbulence change it, deterministically.
        let rough = WoodLook {
            rings: 4.0,
            warp: 0.2,
            turbulence: 0.3,
        };
        let p = Vec3::new(0.4, 0.1, 0.2);
        assert_ne!(wood(&rough, &n, p), wood(&plain, &n, p));
        assert_eq!(wood(&rough, &n, p), wood(&rough, &n, p));
        assert!((0.0..1.3).contains(&wood(&rough, &n, p)));
    }
}
