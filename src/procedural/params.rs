//! The chapter's parameters: the tree, the noise, the terrain, wood and fur.

use super::*;
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TreeChoice {
    A,
    B,
    C,
    D,
    E,
    F,
    #[default]
    G,
    H,
    I,
    /// The rules written in the panel's editor.
    Custom,
}

impl TreeChoice {
    pub fn preset(self) -> Option<tree::TreePreset> {
        let name = match self {
            TreeChoice::A => "a",
            TreeChoice::B => "b",
            TreeChoice::C => "c",
            TreeChoice::D => "d",
            TreeChoice::E => "e",
            TreeChoice::F => "f",
            TreeChoice::G => "g",
            TreeChoice::H => "h",
            TreeChoice::I => "i",
            TreeChoice::Custom => return None,
        };
        tree::preset(name)
    }
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NoiseChoice {
    /// The book's sum of random waves.
    #[default]
    Waves,
    /// Perlin lattice noise (the `noise` crate).
    Perlin,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeightRemap {
    #[default]
    Linear,
    Sqrt,
    Square,
    Bias,
    Gain,
}

#[derive(Resource, Reflect, Clone, Debug)]
pub struct ProceduralParams {
    #[reflect(@Help("which tree the palette plants: a preset of Table 1, or the rules in the editor"))]
    pub tree: TreeChoice,
    #[reflect(@ParamRange::new(0.0, 16.0), @Help("derivation depth n (0: the paper's n for the preset)"))]
    pub steps: u32,
    #[reflect(@ParamRange::new(0.001, 0.05), @Help("world units per unit of the string (F(100) is a 100-unit trunk)"))]
    pub scale: f32,
    #[reflect(@ParamRange::new(3.0, 24.0), @Help("sides of each branch cone"))]
    pub sides: u32,
    #[reflect(@ParamRange::new(0.0, 45.0), @Help("random change of every turn and roll, degrees: each planted tree gets its own seed"))]
    pub jitter: f32,
    #[reflect(@Help("the noise N inside the turbulence: random waves or Perlin"))]
    pub noise: NoiseChoice,
    #[reflect(@ParamRange::new(17.0, 1025.0), @Help("terrain grid points per side"))]
    pub terrain_resolution: u32,
    #[reflect(@ParamRange::new(0.002, 0.2), @Help("terrain noise frequency s in T(s p)"))]
    pub terrain_scale: f32,
    #[reflect(@ParamRange::new(1.0, 12.0), @Help("turbulence octaves"))]
    pub octaves: u32,
    #[reflect(@ParamRange::new(1.0, 200.0), @Help("height of turbulence 1"))]
    pub terrain_height: f32,
    #[reflect(@Help("height remap: linear, square root, square, bias or gain (Fig. 4.5, 4.6)"))]
    pub remap: HeightRemap,
    #[reflect(@ParamRange::new(0.05, 0.95), @Help("the a of bias and gain"))]
    pub remap_a: f32,
    #[reflect(@ParamRange::new(-50.0, 100.0), @Help("lowered by this much: what falls below 0 is water"))]
    pub sea_offset: f32,
    #[reflect(@ParamRange::new(0.0, 1000000.0), @Help("noise seed"))]
    pub seed: u32,
    #[reflect(@ParamRange::new(0.0, 20.0), @Help("noise on the height before the colour lookup (exercise part 1)"))]
    pub color_noise: f32,
    #[reflect(@ParamRange::new(0.5, 40.0), @Help("wood: rings per unit from the axis"))]
    pub wood_rings: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("wood: noise warp of the lookup point"))]
    pub wood_warp: f32,
    #[reflect(@ParamRange::new(0.0, 2.0), @Help("wood: turbulence added to the saw-tooth"))]
    pub wood_turbulence: f32,
    #[reflect(@Help("wood: early wood colour"))]
    pub wood_light: Srgba,
    #[reflect(@Help("wood: late wood (ring) colour"))]
    pub wood_dark: Srgba,
    #[reflect(@ParamRange::new(2.0, 64.0), @Help("fur: number of shells"))]
    pub fur_shells: u32,
    #[reflect(@ParamRange::new(0.02, 1.0), @Help("fur: length as a fraction of the radius"))]
    pub fur_length: f32,
    #[reflect(@ParamRange::new(1.0, 64.0), @Help("fur: repeats of the 32x32 tuft texture around the object"))]
    pub fur_density: f32,
    #[reflect(@Help("fur: colour"))]
    pub fur_color: Srgba,
}

impl ProceduralParams {
    pub fn wood_settings(&self, center: Vec3) -> wood::WoodSettings {
        let look = wood::WoodLook {
            rings: self.wood_rings,
            warp: self.wood_warp,
            turbulence: self.wood_turbulence,
        };
        wood::settings(
            &look,
            self.wood_light.into(),
            self.wood_dark.into(),
            self.seed,
            center,
        )
    }

    pub fn terrain_settings(&self) -> terrain::TerrainSettings {
        terrain::TerrainSettings {
            noise: match self.noise {
                NoiseChoice::Waves => terrain::NoiseKind::Waves,
                NoiseChoice::Perlin => terrain::NoiseKind::Perlin,
            },
            resolution: self.terrain_resolution,
            extent: 200.0,
            scale: self.terrain_scale,
            octaves: self.octaves,
            height: self.terrain_height,
            remap: match self.remap {
                HeightRemap::Linear => terrain::Remap::Linear,
                HeightRemap::Sqrt => terrain::Remap::Sqrt,
                HeightRemap::Square => terrain::Remap::Square,
                HeightRemap::Bias => terrain::Remap::Bias(self.remap_a),
                HeightRemap::Gain => terrain::Remap::Gain(self.remap_a),
            },
            sea_offset: self.sea_offset,
            seed: self.seed,
        }
    }
}

impl Default for ProceduralParams {
    fn default() -> Self {
        let t = terrain::TerrainSettings::default();
        Self {
            tree: TreeChoice::G,
            steps: 0,
            scale: 0.012,
            sides: 8,
            jitter: 0.0,
            noise: NoiseChoice::Waves,
            terrain_resolution: t.resolution,
            terrain_scale: t.scale,
            octaves: t.octaves,
            terrain_height: t.height,
            remap: HeightRemap::Linear,
            remap_a: 0.7,
            sea_offset: t.sea_offset,
            seed: t.seed,
            color_noise: 4.0,
            wood_rings: 6.0,
            wood_warp: 0.2,
            wood_turbulence: 0.6,
            wood_light: Srgba::new(0.78, 0.58, 0.36, 1.0),
            wood_dark: Srgba::new(0.42, 0.25, 0.12, 1.0),
            fur_shells: 24,
            fur_length: 0.18,
            fur_density: 5.0,
            fur_color: Srgba::new(0.85, 0.62, 0.32, 1.0),
        }
    }
}
