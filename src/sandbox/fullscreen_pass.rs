//! One full-screen triangle over a view's colour, tested against the view's depth or not:
//! the pipeline descriptor and the pass, shared by the core's lighting pass and the chapters'
//! full-screen passes (the sky's background). Render-world code, used only with a render app.

use bevy::core_pipeline::FullscreenShader;
use bevy::core_pipeline::core_3d::CORE_3D_DEPTH_FORMAT;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::render_resource::*;
use bevy::render::renderer::RenderContext;
use bevy::render::view::{ViewDepthTexture, ViewTarget};

/// A variant of a full-screen pipeline: the view's colour format and sample count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FullscreenKey {
    pub format: TextureFormat,
    pub samples: u32,
}

impl FullscreenKey {
    /// The key of a view's colour target.
    pub fn of(target: &ViewTarget) -> Self {
        Self {
            format: target.main_texture_format(),
            samples: target
                .sampled_main_texture()
                .map_or(1, |t| t.sample_count()),
        }
    }
}

/// A full-screen triangle drawing `shader`'s `fragment` into the view's colour (no blending),
/// depth-tested by `depth_compare` against the view's depth (reverse Z) without writing it, or
/// with no depth at all (`None`).
pub fn fullscreen_pipeline(
    label: &'static str,
    layout: &BindGroupLayoutDescriptor,
    fullscreen: &FullscreenShader,
    shader: &Handle<Shader>,
    key: FullscreenKey,
    depth_compare: Option<CompareFunction>,
) -> RenderPipelineDescriptor {
    RenderPipelineDescriptor {
        label: Some(label.into()),
        layout: vec![layout.clone()],
        vertex: fullscreen.to_vertex_state(),
        fragment: Some(FragmentState {
            shader: shader.clone(),
            targets: vec![Some(ColorTargetState {
                format: key.format,
                blend: None,
                write_mask: ColorWrites::ALL,
            })],
            ..default()
        }),
        multisample: MultisampleState {
            count: key.samples,
            ..default()
        },
        depth_stencil: depth_compare.map(|compare| DepthStencilState {
            format: CORE_3D_DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(compare),
            stencil: default(),
            bias: default(),
        }),
        ..default()
    }
}

/// Draws the full-screen triangle with `pipeline` and bind group 0 over the view's colour (and
/// depth, for a pipeline that tests it), in the camera's viewport, recording the GPU span
/// `span`.
pub fn draw_fullscreen(
    ctx: &mut RenderContext,
    span: &'static str,
    camera: &ExtractedCamera,
    target: &ViewTarget,
    depth: Option<&ViewDepthTexture>,
    pipeline: &RenderPipeline,
    bind_group: &BindGroup,
) {
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(span),
        color_attachments: &[Some(target.get_color_attachment())],
        depth_stencil_attachment: depth.map(|d| d.get_attachment(StoreOp::Store)),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let recording = diagnostics.pass_span(&mut pass, span);
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    pass.set_render_pipeline(pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.draw(0..3, 0..1);
    recording.end(&mut pass);
}

/// Draws the full-screen triangle with `pipeline` and `bind_groups` (groups 0, 1, ... with
/// their dynamic offsets) into `target` alone (a screen-space term, say), cleared to `clear`
/// first, recording the GPU span `span`.
pub fn draw_fullscreen_into(
    ctx: &mut RenderContext,
    span: &'static str,
    target: &TextureView,
    clear: LinearRgba,
    pipeline: &RenderPipeline,
    bind_groups: &[(&BindGroup, &[u32])],
) {
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(span),
        color_attachments: &[Some(RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(clear.into()),
                store: StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let recording = diagnostics.pass_span(&mut pass, span);
    pass.set_render_pipeline(pipeline);
    for (i, (group, offsets)) in bind_groups.iter().enumerate() {
        pass.set_bind_group(i, group, offsets);
    }
    pass.draw(0..3, 0..1);
    recording.end(&mut pass);
}
