//! The water's two extra cameras under their own names in the GPU timings: a span around each
//! one's whole run of the `Core3d` schedule, `water_refraction_camera` and
//! `water_reflection_camera` (Bevy names every camera's passes alike, so without these the
//! extra cameras' work hides in the main camera's `main_opaque_pass_3d`). Like the core's
//! `sun_shadows` span, both halves run on the schedule's own thread, where Bevy's recorder pairs
//! a span's end with the last span that thread opened.

use super::render::WaterCamera;
use crate::sandbox::shadow_span::{begin_shadow_span, end_shadow_span};
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::ecs::system::NonSendMarker;
use bevy::pbr::{EARLY_SHADOW_PASS, early_gpu_preprocess, per_view_shadow_pass, unpack_bins};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_component::ExtractComponentPlugin;
use bevy::render::renderer::{RenderContext, ViewQuery};

pub const REFRACTION_SPAN: &str = "water_refraction_camera";
pub const REFLECTION_SPAN: &str = "water_reflection_camera";

pub struct WaterCameraSpansPlugin;

impl Plugin for WaterCameraSpansPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<WaterCamera>::default());
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render_app.add_systems(
            Core3d,
            (
                begin_camera_span
                    .before(unpack_bins)
                    .before(early_gpu_preprocess)
                    .before(begin_shadow_span)
                    .before(per_view_shadow_pass::<EARLY_SHADOW_PASS>)
                    .before(Core3dSystems::Prepass),
                end_camera_span
                    .after(Core3dSystems::PostProcess)
                    .after(end_shadow_span)
                    .after(per_view_shadow_pass::<EARLY_SHADOW_PASS>),
            ),
        );
    }
}

fn span_name(kind: WaterCamera) -> &'static str {
    match kind {
        WaterCamera::Refraction => REFRACTION_SPAN,
        WaterCamera::Reflection => REFLECTION_SPAN,
    }
}

fn begin_camera_span(
    view: ViewQuery<&WaterCamera>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    let name = span_name(*view.into_inner());
    if let Some(d) = ctx.diagnostic_recorder() {
        d.begin_time_span(ctx.command_encoder(), name.into());
    }
}

fn end_camera_span(
    _view: ViewQuery<&WaterCamera>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    if let Some(d) = ctx.diagnostic_recorder() {
        d.end_time_span(ctx.command_encoder());
    }
}
