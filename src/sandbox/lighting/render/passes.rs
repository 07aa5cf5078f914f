//! The two passes in each view's `Core3d` schedule: the G-buffer pass (every queued mesh into
//! the three targets and our depth buffer) and the lighting pass (one full-screen triangle over
//! the view's colour, depth-tested against the forward pass).

use super::phase::GBuffer3d;
use super::prepare::{ViewGBuffer, ViewLightingPass};
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::render_phase::ViewSortedRenderPhases;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, ViewQuery};
use bevy::render::view::{ExtractedView, ViewDepthTexture, ViewTarget};

/// The G-buffer pass's span name in the overlay and in `--headless` timings.
pub const GBUFFER_PASS: &str = "gbuffer";
/// The lighting pass's span name.
pub const LIGHTING_PASS: &str = "lighting";

/// The G-buffer pass: every queued mesh into the three targets.
pub fn gbuffer_pass(
    world: &World,
    view: ViewQuery<(&ExtractedCamera, &ExtractedView, &ViewGBuffer)>,
    phases: Res<ViewSortedRenderPhases<GBuffer3d>>,
    mut ctx: RenderContext,
) {
    let view_entity = view.entity();
    let (camera, extracted, g) = view.into_inner();
    let Some(phase) = phases.get(&extracted.retained_view_entity) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    fn clear(view: &TextureView, value: LinearRgba) -> Option<RenderPassColorAttachment<'_>> {
        Some(RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Clear(value.into()),
                store: StoreOp::Store,
            },
        })
    }
    // The background: position (0, 0, -1000, 0) as in the book, w = 0 marks it.
    let attachments = [
        clear(&g.position, LinearRgba::new(0.0, 0.0, -1000.0, 0.0)),
        clear(&g.normal, LinearRgba::NONE),
        clear(&g.material, LinearRgba::NONE),
    ];
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(GBUFFER_PASS),
        color_attachments: &attachments,
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: &g.depth.default_view,
            depth_ops: Some(Operations {
                load: LoadOp::Clear(0.0),
                store: StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, GBUFFER_PASS);
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    if let Err(e) = phase.render(&mut pass, world, view_entity) {
        error!("gbuffer pass: {e:?}");
    }
    span.end(&mut pass);
}

/// The lighting pass: one full-screen triangle over the view's colour.
pub fn lighting_pass(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &ViewDepthTexture,
        &ViewLightingPass,
    )>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, depth, lighting) = view.into_inner();
    let Some(pipeline) = cache.get_render_pipeline(lighting.pipeline) else {
        return;
    };
    crate::sandbox::fullscreen_pass::draw_fullscreen(
        &mut ctx,
        LIGHTING_PASS,
        camera,
        target,
        depth,
        pipeline,
        &lighting.bind_group,
    );
}
