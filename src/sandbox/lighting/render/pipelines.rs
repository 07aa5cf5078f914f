//! The two pipelines: the G-buffer's (Bevy's mesh bindings, our material table, three targets;
//! a textured variant with the mesh's textures as group 3) and the lighting pass's (one
//! full-screen triangle reading the G-buffer and the term slots).

use super::materials::ROW_BYTES;
use super::textures::GBufferTextureBindGroups;
use crate::sandbox::lighting::gbuffer::{
    DEPTH_FORMAT, GBufferTextures, MATERIAL_FORMAT, NORMAL_FORMAT, POSITION_FORMAT,
};
use crate::sandbox::lighting::style::{LightingShadings, LightingUniform, PHONG_SHADER, Shading};
use crate::sandbox::mesh_pass::{DrawBindGroup, SetDrawBindGroup};
use bevy::core_pipeline::FullscreenShader;
use bevy::mesh::MeshVertexBufferLayoutRef;
use bevy::pbr::{MeshPipeline, MeshPipelineKey, MeshPipelineViewLayoutKey};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::render_resource::binding_types::{
    sampler, storage_buffer_read_only_sized, texture_2d, texture_cube, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::sync_world::MainEntity;

/// The G-buffer pass's shader.
pub const GBUFFER_SHADER: &str = "shaders://sandbox/gbuffer.wgsl";
/// The `sandbox::gbuffer` import module: reading the G-buffer, the dither matrix.
pub const GBUFFER_READ_SHADER: &str = "shaders://sandbox/gbuffer_read.wgsl";
/// The `sandbox::lighting` import module: the lighting pass's bindings and what every shading
/// shares (the core's Phong shading is [`crate::sandbox::lighting::style::PHONG_SHADER`]).
pub const LIGHTING_LIBRARY: &str = "shaders://sandbox/lighting_pass.wgsl";

/// Variant bits of the G-buffer pipeline: textures bound (needs UVs).
pub const TEXTURED: u8 = 1;
/// The normal map replaces the normal (needs tangents).
pub const NORMAL_MAP: u8 = 2;
/// The depth map offsets the UVs (needs tangents).
pub const PARALLAX: u8 = 4;

/// The variant a mesh asks for with its textures, and the one it gets with its attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub wanted: u8,
    pub got: u8,
}

/// Which variant a mesh with `textures` is drawn through, given whether it has UVs and
/// tangents: without UVs no textures at all; without tangents no normal or depth map.
pub fn texture_variant(has_uv: bool, has_tangent: bool, textures: &GBufferTextures) -> Variant {
    let mut wanted = 0;
    if textures.base_color.is_some()
        || textures.normal_map.is_some()
        || textures.depth_map.is_some()
    {
        wanted |= TEXTURED;
    }
    if textures.normal_map.is_some() {
        wanted |= NORMAL_MAP;
    }
    if textures.depth_map.is_some() {
        wanted |= PARALLAX;
    }
    let got = match (has_uv, has_tangent) {
        (false, _) => 0,
        (true, false) => wanted & TEXTURED,
        (true, true) => wanted,
    };
    Variant { wanted, got }
}

/// The G-buffer pipeline: Bevy's mesh bindings, our material table, three targets.
#[derive(Resource)]
pub struct GBufferPipeline {
    pub mesh_pipeline: MeshPipeline,
    pub materials_layout: BindGroupLayoutDescriptor,
    pub textures_layout: BindGroupLayoutDescriptor,
    pub shader: Handle<Shader>,
    /// Held so that `#import sandbox::gbuffer` resolves, here and in chapters' shaders.
    pub library: Handle<Shader>,
}

/// The lighting pipeline's layout (the shading's fragment shader is in its key).
#[derive(Resource)]
pub struct LightingPipeline {
    pub layout: BindGroupLayoutDescriptor,
    pub fullscreen: FullscreenShader,
    /// Held so that `#import sandbox::lighting` resolves, in the core's shading and chapters'.
    pub library: Handle<Shader>,
}

/// The shadings' fragment shaders, by path: the core's Phong, loaded at startup, and each
/// shading a chapter registers, loaded when it is registered ([`extract_shadings`]), so that a
/// camera painted with it need not wait for the file.
#[derive(Resource, Default)]
pub struct LightingShaders(pub HashMap<&'static str, Handle<Shader>>);

impl LightingShaders {
    /// The shader at `path`, loaded now if it was not.
    pub fn get(&mut self, path: &'static str, assets: &AssetServer) -> Handle<Shader> {
        self.0
            .entry(path)
            .or_insert_with(|| assets.load(path))
            .clone()
    }
}

/// Loads the shaders of newly registered shadings.
pub fn extract_shadings(
    shadings: Extract<Res<LightingShadings>>,
    assets: Res<AssetServer>,
    mut shaders: ResMut<LightingShaders>,
) {
    if shadings.is_changed() {
        for name in shadings.names() {
            let (path, _) = shadings.shader(Shading::Registered(name));
            shaders.get(path, &assets);
        }
    }
}

pub fn init_pipelines(
    mut commands: Commands,
    mesh_pipeline: Res<MeshPipeline>,
    fullscreen: Res<FullscreenShader>,
    assets: Res<AssetServer>,
) {
    let materials_layout = BindGroupLayoutDescriptor::new(
        "gbuffer_materials",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::VERTEX_FRAGMENT,
            (
                storage_buffer_read_only_sized(false, std::num::NonZeroU64::new(ROW_BYTES)),
                uniform_buffer::<UVec4>(true),
            ),
        ),
    );
    let filterable = TextureSampleType::Float { filterable: true };
    let textures_layout = BindGroupLayoutDescriptor::new(
        "gbuffer_textures",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(filterable),
                texture_2d(filterable),
                texture_2d(filterable),
                sampler(SamplerBindingType::Filtering),
            ),
        ),
    );
    commands.insert_resource(GBufferPipeline {
        mesh_pipeline: mesh_pipeline.clone(),
        materials_layout,
        textures_layout,
        shader: assets.load(GBUFFER_SHADER),
        library: assets.load(GBUFFER_READ_SHADER),
    });
    let unfilterable = TextureSampleType::Float { filterable: false };
    let layout = BindGroupLayoutDescriptor::new(
        "lighting",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::FRAGMENT,
            (
                texture_2d(unfilterable),
                texture_2d(unfilterable),
                texture_2d(unfilterable),
                uniform_buffer::<LightingUniform>(false),
                texture_2d(unfilterable),
                texture_2d(unfilterable),
                texture_cube(filterable),
                texture_cube(filterable),
                sampler(SamplerBindingType::Filtering),
            ),
        ),
    );
    commands.insert_resource(LightingPipeline {
        layout,
        fullscreen: fullscreen.clone(),
        library: assets.load(LIGHTING_LIBRARY),
    });
    let mut shaders = LightingShaders::default();
    shaders.get(PHONG_SHADER, &assets);
    commands.insert_resource(shaders);
}

/// A G-buffer pipeline variant: Bevy's mesh key and our texture bits.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct GBufferKey {
    pub mesh: MeshPipelineKey,
    pub maps: u8,
}

impl SpecializedMeshPipeline for GBufferPipeline {
    type Key = GBufferKey;

    fn specialize(
        &self,
        key: Self::Key,
        layout: &MeshVertexBufferLayoutRef,
    ) -> Result<RenderPipelineDescriptor, SpecializedMeshPipelineError> {
        // Skinned meshes: joints and weights at locations 2 and 3, Bevy's skinned mesh layout
        // and `SKINNED` (the shader skins as Bevy's does). Morph targets are not applied.
        let mut attributes = vec![
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
        ];
        let mut shader_defs = Vec::new();
        let mesh_layout = bevy::pbr::setup_morph_and_skinning_defs(
            &self.mesh_pipeline.mesh_layouts,
            layout,
            2,
            &key.mesh,
            &mut shader_defs,
            &mut attributes,
            self.mesh_pipeline.skins_use_uniform_buffers,
        );
        let view_layout = self
            .mesh_pipeline
            .get_view_layout(MeshPipelineViewLayoutKey::from(key.mesh));
        let mut layouts = vec![
            view_layout.main_layout.clone(),
            self.materials_layout.clone(),
            mesh_layout,
        ];
        if key.maps & TEXTURED != 0 {
            attributes.push(Mesh::ATTRIBUTE_UV_0.at_shader_location(4));
            shader_defs.push("GBUFFER_TEXTURED".into());
            layouts.push(self.textures_layout.clone());
        }
        if key.maps & (NORMAL_MAP | PARALLAX) != 0 {
            attributes.push(Mesh::ATTRIBUTE_TANGENT.at_shader_location(5));
            shader_defs.push("GBUFFER_TANGENTS".into());
        }
        if key.maps & NORMAL_MAP != 0 {
            shader_defs.push("GBUFFER_NORMAL_MAP".into());
        }
        if key.maps & PARALLAX != 0 {
            shader_defs.push("GBUFFER_PARALLAX".into());
        }
        let vertex = layout.0.get_layout(&attributes)?;
        let target = |format| {
            Some(ColorTargetState {
                format,
                blend: None,
                write_mask: ColorWrites::ALL,
            })
        };
        Ok(RenderPipelineDescriptor {
            label: Some("gbuffer".into()),
            layout: layouts,
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs: shader_defs.clone(),
                buffers: vec![vertex],
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs,
                targets: vec![
                    target(POSITION_FORMAT),
                    target(NORMAL_FORMAT),
                    target(MATERIAL_FORMAT),
                ],
                ..default()
            }),
            primitive: PrimitiveState {
                topology: key.mesh.primitive_topology(),
                strip_index_format: key.mesh.strip_index_format(),
                cull_mode: None,
                ..default()
            },
            // GreaterEqual (reverse Z): after a depth prepass of the same mesh, it still draws.
            depth_stencil: Some(DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(CompareFunction::GreaterEqual),
                stencil: default(),
                bias: default(),
            }),
            ..default()
        })
    }
}

/// A lighting pipeline variant: the view's colour format and sample count, and the shading.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub struct LightingKey {
    pub target: crate::sandbox::fullscreen_pass::FullscreenKey,
    pub shading: Handle<Shader>,
}

impl SpecializedRenderPipeline for LightingPipeline {
    type Key = LightingKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        // No depth: it runs before the forward pass, over the G-buffer's own pixels.
        crate::sandbox::fullscreen_pass::fullscreen_pipeline(
            "lighting",
            &self.layout,
            &self.fullscreen,
            &key.shading,
            key.target,
            None,
        )
    }
}

/// Sets bind group `I`: the item's textures.
pub type SetGBufferTextures<const I: usize> = SetDrawBindGroup<GBufferTextureBindGroups, I>;

impl DrawBindGroup for GBufferTextureBindGroups {
    fn bind_group_for(&self, item: MainEntity) -> Option<(&BindGroup, Option<u32>)> {
        self.0.get(&item).map(|g| (g, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_need_uvs_and_maps_need_tangents() {
        let h = || Some(Handle::<Image>::default());
        let all = GBufferTextures {
            base_color: h(),
            normal_map: h(),
            depth_map: h(),
            ..default()
        };
        assert_eq!(
            texture_variant(true, true, &all),
            Variant { wanted: 7, got: 7 }
        );
        assert_eq!(texture_variant(true, false, &all).got, TEXTURED);
        assert_eq!(texture_variant(false, true, &all).got, 0);
        let colour = GBufferTextures {
            base_color: h(),
            ..default()
        };
        assert_eq!(
            texture_variant(true, false, &colour),
            Variant {
                wanted: TEXTURED,
                got: TEXTURED
            }
        );
        assert_eq!(
            texture_variant(true, true, &GBufferTextures::default()),
            Variant { wanted: 0, got: 0 }
        );
        let normal = GBufferTextures {
            normal_map: h(),
            ..default()
        };
        assert_eq!(
            texture_variant(true, true, &normal).got,
            TEXTURED | NORMAL_MAP
        );
    }
}
