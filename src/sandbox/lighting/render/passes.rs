//! The two passes in each view's `Core3d` schedule, before Bevy's main opaque pass: the
//! G-buffer pass (every queued mesh into the three targets, with the view's depth in a painted
//! view) and the lighting pass (one full-screen triangle over the view's colour where the
//! G-buffer has geometry; the forward pass then draws the rest, depth-tested against it).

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

/// The G-buffer pass: every queued mesh into the three targets. In a painted view it writes
/// the view's depth (the first pass to, so it clears it; after a depth prepass it keeps what
/// that wrote), in any other view a depth of its own.
pub fn gbuffer_pass(
    world: &World,
    view: ViewQuery<(
        &ExtractedCamera,
        &ExtractedView,
        &ViewGBuffer,
        &ViewDepthTexture,
    )>,
    phases: Res<ViewSortedRenderPhases<GBuffer3d>>,
    mut ctx: RenderContext,
) {
    let view_entity = view.entity();
    let (camera, extracted, g, view_depth) = view.into_inner();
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
        depth_stencil_attachment: Some(if g.painted {
            view_depth.get_attachment(StoreOp::Store)
        } else {
            RenderPassDepthStencilAttachment {
                view: &g.own_depth.default_view,
                depth_ops: Some(Operations {
                    load: LoadOp::Clear(0.0),
                    store: StoreOp::Store,
                }),
                stencil_ops: None,
            }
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

/// A render pass over a view's G-buffer that keeps what the G-buffer pass wrote (the three
/// targets and the G-buffer's depth are loaded, not cleared), for a chapter that draws its own
/// geometry into the G-buffer (the forest of chapter 6, instanced): run it in the view's
/// `Core3d` schedule in `LightingSystems::Geometry` (after [`gbuffer_pass`]). Its pipelines
/// write the targets' formats (`gbuffer::{POSITION_FORMAT, NORMAL_FORMAT, MATERIAL_FORMAT}`)
/// in that order, test `gbuffer::DEPTH_FORMAT` with `CompareFunction::Greater` (reverse Z) and
/// write it, single-sampled. In a painted view that depth is the view's, so what it draws
/// there is not drawn again by the chapter's forward pass ([`ViewGBuffer::painted`]). The
/// caller records its GPU span on the pass.
pub fn begin_gbuffer_overlay<'a>(
    ctx: &'a mut RenderContext,
    g: &'a ViewGBuffer,
    view_depth: &'a ViewDepthTexture,
    label: &'static str,
) -> bevy::render::render_phase::TrackedRenderPass<'a> {
    fn keep(view: &TextureView) -> Option<RenderPassColorAttachment<'_>> {
        Some(RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: Operations {
                load: LoadOp::Load,
                store: StoreOp::Store,
            },
        })
    }
    let attachments = [keep(&g.position), keep(&g.normal), keep(&g.material)];
    ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(label),
        color_attachments: &attachments,
        depth_stencil_attachment: Some(RenderPassDepthStencilAttachment {
            view: g.depth(view_depth),
            depth_ops: Some(Operations {
                load: LoadOp::Load,
                store: StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// The lighting pass: one full-screen triangle over the view's colour (the first pass to
/// write it, so it clears it to the camera's clear colour; the background is left so). It
/// neither tests nor writes depth: the G-buffer's depth is already the view's.
pub fn lighting_pass(
    view: ViewQuery<(&ExtractedCamera, &ViewTarget, &ViewLightingPass)>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (camera, target, lighting) = view.into_inner();
    let Some(pipeline) = cache.get_render_pipeline(lighting.pipeline) else {
        return;
    };
    crate::sandbox::fullscreen_pass::draw_fullscreen(
        &mut ctx,
        LIGHTING_PASS,
        camera,
        target,
        None,
        pipeline,
        &lighting.bind_group,
    );
}
