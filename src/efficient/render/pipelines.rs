//! The forest's pipelines: one WGSL file (`shaders/efficient/tree.wgsl`) specialised by how a
//! tree's data arrives (per draw or instanced), the topology (list or strip), the shader
//! (Phong or hemisphere) and the target (the view's colour, or the core's G-buffer); and the
//! culling compute pipelines (`shaders/efficient/cull.wgsl`).

use super::super::forest::TreeInstance;
use crate::sandbox::fullscreen_pass::FullscreenKey;
use crate::sandbox::lighting::gbuffer::{
    DEPTH_FORMAT, MATERIAL_FORMAT, NORMAL_FORMAT, POSITION_FORMAT,
};
use bevy::core_pipeline::core_3d::CORE_3D_DEPTH_FORMAT;
use bevy::mesh::VertexBufferLayout;
use bevy::prelude::*;
use bevy::render::render_resource::binding_types::{
    storage_buffer_read_only_sized, storage_buffer_sized, uniform_buffer, uniform_buffer_sized,
};
use bevy::render::render_resource::*;
use bevy::shader::Shader;
use std::num::NonZeroU64;

pub const SHADER: &str = "shaders://efficient/tree.wgsl";
pub const CULL_SHADER: &str = "shaders://efficient/cull.wgsl";
/// The module both import (`efficient::instance`): kept loaded so the imports resolve.
pub const INSTANCE_MODULE: &str = "shaders://efficient/instance.wgsl";

/// The per-view uniform of every forest pipeline.
#[derive(ShaderType, Clone, Copy, Debug, Default)]
pub struct ForestViewUniform {
    pub clip_from_world: Mat4,
    pub view_from_world: Mat4,
    pub camera_position: Vec4,
    pub light_direction: Vec4,
    pub light_color: Vec4,
    pub ambient: Vec4,
}

/// The culling pass's uniform.
#[derive(ShaderType, Clone, Copy, Debug, Default)]
pub struct CullUniform {
    pub planes: [Vec4; 6],
    pub sphere: Vec4,
    pub count: u32,
    pub base1: u32,
    pub index_count: u32,
    pub _pad: u32,
    /// The core's tree hand-off: xyz the eye, w the near radius (trees nearer are another
    /// chapter's); x of `far` the far radius (trees that far and further too).
    pub eye_near: Vec4,
    pub far: Vec4,
}

/// A material of the per-draw strategies: its colour (a bind group each).
#[derive(ShaderType, Clone, Copy, Debug, Default)]
pub struct MaterialUniform {
    pub color: Vec4,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ForestTarget {
    /// The view's colour (its format and samples) and Bevy's depth.
    Forward(FullscreenKey),
    /// The core's three G-buffer targets and its depth.
    GBuffer,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ForestKey {
    pub per_draw: bool,
    pub strip: bool,
    /// 0: Phong, 1: hemisphere.
    pub shader: u32,
    pub target: ForestTarget,
}

#[derive(Resource)]
pub struct ForestPipelines {
    pub view_layout: BindGroupLayoutDescriptor,
    pub instanced_layout: BindGroupLayoutDescriptor,
    pub per_draw_layout: BindGroupLayoutDescriptor,
    pub material_layout: BindGroupLayoutDescriptor,
    pub cull_layout: BindGroupLayoutDescriptor,
    pub shader: Handle<Shader>,
    pub _instance_module: Handle<Shader>,
    /// `reset`, then `cull_trees`.
    pub cull: [CachedComputePipelineId; 2],
}

pub fn init_pipelines(mut commands: Commands, assets: Res<AssetServer>, cache: Res<PipelineCache>) {
    let instance_size = NonZeroU64::new(TreeInstance::min_size().get());
    let view_layout = BindGroupLayoutDescriptor::new(
        "forest_view",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX_FRAGMENT,
            uniform_buffer::<ForestViewUniform>(false),
        ),
    );
    let instanced_layout = BindGroupLayoutDescriptor::new(
        "forest_instances",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::VERTEX,
            (
                storage_buffer_read_only_sized(false, None),
                storage_buffer_read_only_sized(false, None),
            ),
        ),
    );
    let per_draw_layout = BindGroupLayoutDescriptor::new(
        "forest_per_draw",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX,
            uniform_buffer_sized(true, instance_size),
        ),
    );
    let material_layout = BindGroupLayoutDescriptor::new(
        "forest_material",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX,
            uniform_buffer::<MaterialUniform>(false),
        ),
    );
    let cull_layout = BindGroupLayoutDescriptor::new(
        "forest_cull",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                uniform_buffer::<CullUniform>(false),
                storage_buffer_read_only_sized(false, None),
                storage_buffer_sized(false, None),
                storage_buffer_sized(false, None),
            ),
        ),
    );
    let cull_shader: Handle<Shader> = assets.load(CULL_SHADER);
    let cull = ["reset", "cull_trees"].map(|entry| {
        cache.queue_compute_pipeline(ComputePipelineDescriptor {
            label: Some(format!("forest_{entry}").into()),
            layout: vec![cull_layout.clone()],
            shader: cull_shader.clone(),
            entry_point: Some(entry.into()),
            ..default()
        })
    });
    commands.insert_resource(ForestPipelines {
        view_layout,
        instanced_layout,
        per_draw_layout,
        material_layout,
        cull_layout,
        shader: assets.load(SHADER),
        _instance_module: assets.load(INSTANCE_MODULE),
        cull,
    });
}

/// The interleaved vertex record of `tree_mesh::TreeVertex`.
fn vertex_layout() -> VertexBufferLayout {
    VertexBufferLayout {
        array_stride: super::super::tree_mesh::VERTEX_BYTES as u64,
        step_mode: VertexStepMode::Vertex,
        attributes: vec![
            VertexAttribute {
                format: VertexFormat::Float32x3,
                offset: 0,
                shader_location: 0,
            },
            VertexAttribute {
                format: VertexFormat::Float32x3,
                offset: 12,
                shader_location: 1,
            },
            VertexAttribute {
                format: VertexFormat::Unorm8x4,
                offset: 24,
                shader_location: 2,
            },
        ],
    }
}

impl SpecializedRenderPipeline for ForestPipelines {
    type Key = ForestKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let mut defs: Vec<bevy::shader::ShaderDefVal> = Vec::new();
        let mut layout = vec![self.view_layout.clone()];
        if key.per_draw {
            defs.push("PER_DRAW".into());
            layout.push(self.per_draw_layout.clone());
            layout.push(self.material_layout.clone());
        } else {
            layout.push(self.instanced_layout.clone());
        }
        if key.shader == 1 {
            defs.push("HEMISPHERE".into());
        }
        let target = |format| {
            Some(ColorTargetState {
                format,
                blend: None,
                write_mask: ColorWrites::ALL,
            })
        };
        let (targets, depth, samples) = match key.target {
            ForestTarget::Forward(view) => (
                vec![target(view.format)],
                DepthStencilState {
                    format: CORE_3D_DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(CompareFunction::GreaterEqual),
                    stencil: default(),
                    bias: default(),
                },
                view.samples,
            ),
            ForestTarget::GBuffer => {
                defs.push("GBUFFER".into());
                (
                    vec![
                        target(POSITION_FORMAT),
                        target(NORMAL_FORMAT),
                        target(MATERIAL_FORMAT),
                    ],
                    DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(true),
                        depth_compare: Some(CompareFunction::Greater),
                        stencil: default(),
                        bias: default(),
                    },
                    1,
                )
            }
        };
        RenderPipelineDescriptor {
            label: Some(
                format!(
                    "forest_{}_{}_{}",
                    if key.per_draw {
                        "per_draw"
                    } else {
                        "instanced"
                    },
                    if key.strip { "strip" } else { "list" },
                    key.shader
                )
                .into(),
            ),
            layout,
            vertex: VertexState {
                shader: self.shader.clone(),
                shader_defs: defs.clone(),
                buffers: vec![vertex_layout()],
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                shader_defs: defs,
                targets,
                ..default()
            }),
            primitive: PrimitiveState {
                topology: if key.strip {
                    PrimitiveTopology::TriangleStrip
                } else {
                    PrimitiveTopology::TriangleList
                },
                cull_mode: None,
                ..default()
            },
            depth_stencil: Some(depth),
            multisample: MultisampleState {
                count: samples,
                ..default()
            },
            ..default()
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_forest_shaders_compose_with_their_modules() {
        crate::sandbox::shader_library::compose::assert_compose(
            &[
                "sandbox/common.wgsl",
                "sandbox/phong.wgsl",
                "efficient/instance.wgsl",
            ],
            &["efficient/cull.wgsl", "efficient/tree.wgsl"],
        );
    }
}
