//! The textbook Phong material (not `StandardMaterial`): per-vertex (Gouraud) or per-fragment
//! evaluation of eq. 2.14, with the single-pass wireframe drawn in the same fragment shader.
//! Any plugin's mesh can use it once it has been made [`wire_ready`](super::wire::wire_ready)
//! through [`phong_mesh`].

use super::models::MeshData;
use super::wire;
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, MeshVertexAttribute, MeshVertexBufferLayoutRef, PrimitiveTopology};
use bevy::pbr::{MaterialPipeline, MaterialPipelineKey};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError, VertexFormat,
};
use bevy::shader::ShaderRef;

pub const SHADER: &str = "shaders://intro/phong.wgsl";

/// The triangle's next corner (window-space wireframe).
pub const ATTRIBUTE_TRI_NEXT: MeshVertexAttribute =
    MeshVertexAttribute::new("IntroTriNext", 0x1A7_0001, VertexFormat::Float32x3);
/// The triangle's previous corner.
pub const ATTRIBUTE_TRI_PREV: MeshVertexAttribute =
    MeshVertexAttribute::new("IntroTriPrev", 0x1A7_0002, VertexFormat::Float32x3);
/// Which corner (0, 1, 2) of its triangle a vertex is.
pub const ATTRIBUTE_TRI_CORNER: MeshVertexAttribute =
    MeshVertexAttribute::new("IntroTriCorner", 0x1A7_0003, VertexFormat::Float32);

/// Mirrors `struct Phong` in `shaders/intro/phong.wgsl`.
#[derive(Clone, Copy, Debug, ShaderType)]
pub struct PhongUniform {
    /// k_a I_a.
    pub ambient: Vec4,
    /// k_d I_d (the object's colour times the diffuse weight and the light).
    pub diffuse: Vec4,
    /// k_s I_s.
    pub specular: Vec4,
    pub light_position: Vec4,
    pub wire_color: Vec4,
    pub shininess: f32,
    /// 1: per fragment (Phong shading); 0: per vertex (Gouraud).
    pub per_fragment: u32,
    pub wireframe: u32,
    /// Line width in pixels.
    pub line_width: f32,
    pub blinn: u32,
    /// Draw the fill white under the wireframe, as the book's wireframe mode does.
    pub white_fill: u32,
}

#[derive(Asset, TypePath, AsBindGroup, Clone, Debug)]
pub struct PhongMaterial {
    #[uniform(0)]
    pub uniform: PhongUniform,
    /// The object's own colour; `uniform.diffuse` is derived from it.
    pub base_color: LinearRgba,
}

impl PhongMaterial {
    pub fn new(base_color: LinearRgba) -> Self {
        Self {
            uniform: PhongUniform {
                ambient: Vec4::splat(0.05),
                diffuse: base_color.to_vec4(),
                specular: Vec4::splat(0.5),
                light_position: Vec4::new(3.0, 4.0, 3.0, 1.0),
                wire_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
                shininess: 32.0,
                per_fragment: 1,
                wireframe: 0,
                line_width: 1.5,
                blinn: 0,
                white_fill: 0,
            },
            base_color,
        }
    }
}

impl Material for PhongMaterial {
    fn vertex_shader() -> ShaderRef {
        SHADER.into()
    }

    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }

    fn specialize(
        _pipeline: &MaterialPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        layout: &MeshVertexBufferLayoutRef,
        _key: MaterialPipelineKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        let vertex_layout = layout.0.get_layout(&[
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
            ATTRIBUTE_TRI_NEXT.at_shader_location(2),
            ATTRIBUTE_TRI_PREV.at_shader_location(3),
            ATTRIBUTE_TRI_CORNER.at_shader_location(4),
        ])?;
        descriptor.vertex.buffers = vec![vertex_layout];
        // Users' models come with either winding; light both sides instead of culling.
        descriptor.primitive.cull_mode = None;
        Ok(())
    }
}

/// A Bevy mesh with the per-corner attributes the Phong material's wireframe needs.
pub fn phong_mesh(data: &MeshData) -> Mesh {
    let w = wire::wire_ready(&data.positions, &data.normals, &data.indices);
    let n = w.positions.len() as u32;
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, w.positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, w.normals)
    .with_inserted_attribute(ATTRIBUTE_TRI_NEXT, w.next)
    .with_inserted_attribute(ATTRIBUTE_TRI_PREV, w.prev)
    .with_inserted_attribute(ATTRIBUTE_TRI_CORNER, w.corner)
    // Indexed 0..n so the core's ray cast (which reads indices when present) is exercised the
    // same way for every mesh.
    .with_inserted_indices(Indices::U32((0..n).collect()))
}
