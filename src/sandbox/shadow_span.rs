//! A GPU span around Bevy's shadow maps of each view (the sun's cascades), `sun_shadows`, so
//! their cost shows in the overlay, `--timings` and `sandbox bench` beside every other pass.
//! Bevy 0.19 records none of its own: its `per_view_shadow_pass` is a system in the view's
//! `Core3d` schedule, so two systems of ours, just before and just after it, open and close a
//! time span on the frame's command encoder. Views whose lights cast no shadow maps get none.

use bevy::core_pipeline::schedule::Core3d;
use bevy::ecs::system::NonSendMarker;
use bevy::pbr::{
    EARLY_SHADOW_PASS, ViewLightEntities, early_gpu_preprocess,
    early_prepass_build_indirect_parameters, per_view_shadow_pass, unpack_bins,
};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::renderer::{RenderContext, ViewQuery};

/// The span's name.
pub const SUN_SHADOWS_SPAN: &str = "sun_shadows";

pub struct ShadowSpanPlugin;

impl Plugin for ShadowSpanPlugin {
    fn build(&self, app: &mut App) {
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Core3d,
            (
                // After the GPU preprocessing that comes before it, so that their spans stay
                // out of this one.
                begin_shadow_span
                    .after(unpack_bins)
                    .after(early_gpu_preprocess)
                    .after(early_prepass_build_indirect_parameters)
                    .before(per_view_shadow_pass::<EARLY_SHADOW_PASS>),
                end_shadow_span.after(per_view_shadow_pass::<EARLY_SHADOW_PASS>),
            ),
        );
    }
}

/// Both halves on the thread that runs the schedule (`NonSendMarker`): Bevy's recorder pairs a
/// span's end with the last span its own thread opened, so a begin and an end on two threads
/// of the pool close the wrong span, and the recorder panics (it did when the window closed).
pub fn begin_shadow_span(
    view: ViewQuery<&ViewLightEntities>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    if !view.into_inner().lights.is_empty() {
        open_span(&mut ctx, SUN_SHADOWS_SPAN);
    }
}

pub fn end_shadow_span(
    view: ViewQuery<&ViewLightEntities>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    if !view.into_inner().lights.is_empty() {
        close_span(&mut ctx);
    }
}

/// Opens a GPU time span named `name` in this system's encoder (where diagnostics are on). Call
/// from a system with `NonSendMarker`, and close it from another such system.
pub(crate) fn open_span(ctx: &mut RenderContext, name: &'static str) {
    if let Some(d) = ctx.diagnostic_recorder() {
        d.begin_time_span(ctx.command_encoder(), name.into());
    }
}

/// Closes the span [`open_span`] opened last on this thread.
pub(crate) fn close_span(ctx: &mut RenderContext) {
    if let Some(d) = ctx.diagnostic_recorder() {
        d.end_time_span(ctx.command_encoder());
    }
}
