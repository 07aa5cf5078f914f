//! Extra cameras under their own names in the GPU timings: a chapter puts [`TimedCamera`] with
//! a name on a camera of its own (the water's reflection and refraction, the shadow chapter's
//! sun camera, the impostors' portrait cameras), and the core opens a GPU span of that name
//! around the camera's whole run of the `Core3d` schedule. Bevy names every camera's passes
//! alike, so without it an extra camera's work hides in the main camera's
//! `main_opaque_pass_3d`; its passes inside still carry Bevy's names, merged with the main
//! camera's. Like the `sun_shadows` span, both halves run on the schedule's own thread, where
//! Bevy's recorder pairs a span's end with the last span that thread opened.

use super::shadow_span::{begin_shadow_span, close_span, end_shadow_span, open_span};
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::ecs::system::NonSendMarker;
use bevy::pbr::{EARLY_SHADOW_PASS, early_gpu_preprocess, per_view_shadow_pass, unpack_bins};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::renderer::{RenderContext, ViewQuery};

/// On an extra camera: the name its GPU time shows under (`--timings`, the overlay, benches).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, ExtractComponent)]
pub struct TimedCamera(pub &'static str);

pub struct CameraSpanPlugin;

impl Plugin for CameraSpanPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<TimedCamera>::default());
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

fn begin_camera_span(
    view: ViewQuery<&TimedCamera>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    open_span(&mut ctx, view.into_inner().0);
}

fn end_camera_span(
    _view: ViewQuery<&TimedCamera>,
    mut ctx: RenderContext,
    _same_thread: NonSendMarker,
) {
    close_span(&mut ctx);
}
