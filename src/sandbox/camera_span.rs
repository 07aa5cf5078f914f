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

/// On a timed camera that skips this frame on purpose (it renders every few frames, its image
/// kept in between): it is not idle, so its timings stay (the cost of a frame it renders).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct Resting;

pub struct CameraSpanPlugin;

impl Plugin for CameraSpanPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<TimedCamera>::default())
            .add_systems(First, forget_idle_cameras);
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

/// A camera that does not render (switched off with its chapter, or gone, as a portrait
/// camera once done) leaves the timings with what nests in its span: the history of every span
/// under its name is emptied each frame it is idle, before the render world's measurements
/// arrive.
fn forget_idle_cameras(
    cameras: Query<(&TimedCamera, &Camera, Has<Resting>)>,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
    mut seen: Local<std::collections::HashSet<&'static str>>,
) {
    let Some(mut store) = store else { return };
    let mut running = std::collections::HashSet::new();
    for (t, camera, resting) in &cameras {
        seen.insert(t.0);
        if camera.is_active || resting {
            running.insert(t.0);
        }
    }
    let idle: Vec<&str> = seen.difference(&running).copied().collect();
    if idle.is_empty() {
        return;
    }
    for d in store.bypass_change_detection().iter_mut() {
        let Some(rest) = d.path().as_str().strip_prefix("render/") else {
            continue;
        };
        let first = rest.split('/').next().unwrap_or(rest);
        if idle.contains(&first) && d.history_len() > 0 {
            d.clear_history();
        }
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
