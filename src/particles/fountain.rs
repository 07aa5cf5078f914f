//! The stateless fountain in the world: one mesh of quads (four corners per particle, carrying
//! only the corner and the particle's index) that `shaders/particles/fountain.wgsl` moves, and
//! the material that carries the fountain's constants and the time. Drawn with additive
//! blending after the opaque geometry, depth-tested without depth writes (AlphaMode::Add).

use super::stateless::Fountain;
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};

pub const SHADER: &str = "shaders://particles/fountain.wgsl";

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default)]
pub struct FountainUniform {
    pub origin: Vec4,
    pub gravity: Vec4,
    pub color: Vec4,
    pub speed: f32,
    pub spread: f32,
    pub speed_jitter: f32,
    pub nozzle: f32,
    pub lifetime: f32,
    pub time: f32,
    pub blur: f32,
    pub width: f32,
}

impl FountainUniform {
    pub fn new(f: &Fountain, color: LinearRgba, time: f32, blur: f32, width: f32) -> Self {
        Self {
            origin: f.origin.extend(1.0),
            gravity: f.gravity.extend(0.0),
            color: Vec4::from_array(color.to_f32_array()),
            speed: f.speed,
            spread: f.spread,
            speed_jitter: f.speed_jitter,
            nozzle: f.nozzle,
            lifetime: f.lifetime,
            time,
            blur,
            width,
        }
    }
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct FountainMaterial {
    #[uniform(0)]
    pub fountain: FountainUniform,
}

crate::shader_material!(FountainMaterial, SHADER, AlphaMode::Add, None, [Mesh::ATTRIBUTE_POSITION => 0]);

/// `count` quads: corners (0/1 along, 0/1 across, index). Kept in the render world only.
pub fn particle_mesh(count: u32) -> Mesh {
    let mut pos = Vec::with_capacity(count as usize * 4);
    let mut idx = Vec::with_capacity(count as usize * 6);
    for i in 0..count {
        let id = i as f32;
        pos.extend_from_slice(&[
            [0.0, 0.0, id],
            [1.0, 0.0, id],
            [1.0, 1.0, id],
            [0.0, 1.0, id],
        ]);
        let b = i * 4;
        idx.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, pos)
    .with_inserted_indices(Indices::U32(idx))
}
