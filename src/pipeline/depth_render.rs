//! The depth scene's pass (added only with a render app): the two cubes, after Bevy's passes,
//! into the view's colour with a depth buffer of our own in the chosen format, cleared to the
//! far plane (1, or 0 reversed) and tested with `LessEqual` (`GreaterEqual` reversed) or not at
//! all. No culling, so without the test the faces drawn last win (Fig. 2.13: a cube's back
//! faces over its front ones, the blue cube over the red). The cube's corners come from the
//! vertex index; the red cube is drawn first, so where the buffer cannot tell the two depths
//! apart the blue one passes the test too and shows through (Fig. 2.14). Its GPU span is
//! `pipeline_depth`.

use super::depth_scene::{DepthDemoView, DepthFormatChoice};
use crate::sandbox::fullscreen_pass::FullscreenKey;
use bevy::core_pipeline::core_3d::main_transparent_pass_3d;
use bevy::core_pipeline::{Core3dSystems, schedule::Core3d};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::render_resource::binding_types::uniform_buffer;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::view::ViewTarget;
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};

pub const SHADER: &str = "shaders://pipeline/depth.wgsl";
/// The pass's GPU span.
pub const SPAN: &str = "pipeline_depth";

/// `depth.wgsl`'s `Demo`.
#[derive(Clone, Copy, ShaderType, Default)]
struct DemoUniform {
    clip_from_world: Mat4,
    world_from_local: [Mat4; 2],
    colour: [Vec4; 2],
    light: Vec4,
}

/// The wgpu format of a choice.
pub fn texture_format(choice: DepthFormatChoice) -> TextureFormat {
    match choice {
        DepthFormatChoice::Depth16 => TextureFormat::Depth16Unorm,
        DepthFormatChoice::Depth24 => TextureFormat::Depth24Plus,
        DepthFormatChoice::Depth32f => TextureFormat::Depth32Float,
    }
}

#[derive(Resource)]
struct DepthPipeline {
    layout: BindGroupLayoutDescriptor,
    shader: Handle<Shader>,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
struct DepthKey {
    view: FullscreenKey,
    format: TextureFormat,
    reverse: bool,
    test: bool,
}

impl SpecializedRenderPipeline for DepthPipeline {
    type Key = DepthKey;

    fn specialize(&self, key: Self::Key) -> RenderPipelineDescriptor {
        let compare = match (key.test, key.reverse) {
            (false, _) => CompareFunction::Always,
            (true, false) => CompareFunction::LessEqual,
            (true, true) => CompareFunction::GreaterEqual,
        };
        RenderPipelineDescriptor {
            label: Some("pipeline_depth".into()),
            layout: vec![self.layout.clone()],
            vertex: VertexState {
                shader: self.shader.clone(),
                entry_point: Some("vertex".into()),
                ..default()
            },
            fragment: Some(FragmentState {
                shader: self.shader.clone(),
                entry_point: Some("fragment".into()),
                targets: vec![Some(ColorTargetState {
                    format: key.view.format,
                    blend: None,
                    write_mask: ColorWrites::ALL,
                })],
                ..default()
            }),
            primitive: PrimitiveState {
                cull_mode: None,
                ..default()
            },
            depth_stencil: Some(DepthStencilState {
                format: key.format,
                depth_write_enabled: Some(key.test),
                depth_compare: Some(compare),
                stencil: default(),
                bias: default(),
            }),
            multisample: MultisampleState {
                count: key.view.samples,
                ..default()
            },
            ..default()
        }
    }
}

/// A view's pass this frame: its pipeline, bind group, depth buffer and the value it clears to.
#[derive(Component)]
struct ViewDepthDemo {
    pipeline: CachedRenderPipelineId,
    bind_group: BindGroup,
    depth: TextureView,
    clear: f32,
}

pub struct DepthDemoRenderPlugin;

impl Plugin for DepthDemoRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<DepthDemoView>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedRenderPipelines<DepthPipeline>>()
            .add_systems(RenderStartup, init_pipeline)
            .add_systems(Render, prepare.in_set(RenderSystems::PrepareBindGroups))
            .add_systems(
                Core3d,
                depth_pass
                    .after(main_transparent_pass_3d)
                    .in_set(Core3dSystems::MainPass),
            );
    }
}

fn init_pipeline(mut commands: Commands, assets: Res<AssetServer>) {
    let layout = BindGroupLayoutDescriptor::new(
        "pipeline_depth",
        &BindGroupLayoutEntries::single(
            ShaderStages::VERTEX_FRAGMENT,
            uniform_buffer::<DemoUniform>(false),
        ),
    );
    commands.insert_resource(DepthPipeline {
        layout,
        shader: assets.load(SHADER),
    });
}

/// A view's depth buffer: its size, samples and format, and the texture.
struct DepthBuffer {
    key: (UVec2, u32, TextureFormat),
    view: TextureView,
}

#[allow(clippy::too_many_arguments)]
fn prepare(
    mut commands: Commands,
    views: Query<(Entity, &ViewTarget, &DepthDemoView)>,
    stale: Query<Entity, (With<ViewDepthDemo>, Without<DepthDemoView>)>,
    pipeline: Option<Res<DepthPipeline>>,
    mut specialized: ResMut<SpecializedRenderPipelines<DepthPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut buffers: Local<HashMap<Entity, DepthBuffer>>,
    mut uniforms: Local<HashMap<Entity, UniformBuffer<DemoUniform>>>,
) {
    for e in &stale {
        commands.entity(e).remove::<ViewDepthDemo>();
    }
    buffers.retain(|e, _| views.contains(*e));
    uniforms.retain(|e, _| views.contains(*e));
    let Some(pipeline) = pipeline else { return };
    for (entity, target, demo) in &views {
        let view_key = FullscreenKey::of(target);
        let format = texture_format(demo.format);
        let size = target.main_texture().size();
        let key = (
            UVec2::new(size.width, size.height),
            view_key.samples,
            format,
        );
        let buffer = buffers.entry(entity).or_insert_with(|| DepthBuffer {
            key: (UVec2::ZERO, 0, format),
            view: depth_texture(&device, key),
        });
        if buffer.key != key {
            *buffer = DepthBuffer {
                key,
                view: depth_texture(&device, key),
            };
        }
        let id = specialized.specialize(
            &cache,
            &pipeline,
            DepthKey {
                view: view_key,
                format,
                reverse: demo.reverse,
                test: demo.test,
            },
        );
        let uniform = uniforms.entry(entity).or_default();
        uniform.set(DemoUniform {
            clip_from_world: demo.clip_from_world,
            world_from_local: demo.cubes.map(|c| c.0),
            colour: demo.cubes.map(|c| c.1),
            light: demo.light.extend(0.0),
        });
        uniform.write_buffer(&device, &queue);
        let Some(binding) = uniform.binding() else {
            continue;
        };
        let bind_group = device.create_bind_group(
            "pipeline_depth",
            &cache.get_bind_group_layout(&pipeline.layout),
            &BindGroupEntries::single(binding),
        );
        commands.entity(entity).insert(ViewDepthDemo {
            pipeline: id,
            bind_group,
            depth: buffer.view.clone(),
            clear: if demo.reverse { 0.0 } else { 1.0 },
        });
    }
}

fn depth_texture(
    device: &RenderDevice,
    (size, samples, format): (UVec2, u32, TextureFormat),
) -> TextureView {
    let texture = device.create_texture(&TextureDescriptor {
        label: Some("pipeline_depth"),
        size: Extent3d {
            width: size.x.max(1),
            height: size.y.max(1),
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples.max(1),
        dimension: TextureDimension::D2,
        format,
        usage: TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    texture.create_view(&TextureViewDescriptor::default())
}

fn depth_pass(
    view: ViewQuery<(&ExtractedCamera, &ViewTarget, &ViewDepthDemo)>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, demo) = view.into_inner();
    let Some(pipeline) = cache.get_render_pipeline(demo.pipeline) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(SPAN),
        color_attachments: &[Some(target.get_color_attachment())],
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: &demo.depth,
            depth_ops: Some(Operations {
                load: LoadOp::Clear(demo.clear),
                store: StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, SPAN);
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    pass.set_render_pipeline(pipeline);
    pass.set_bind_group(0, &demo.bind_group, &[]);
    pass.draw(0..36, 0..2);
    span.end(&mut pass);
}
