//! The sky scene: the core's default scene under the sky, which it switches on.

use super::ID;
use crate::sandbox::camera::View;
use crate::sandbox::{Registry, SceneCtx, scene};
use bevy::prelude::*;

pub(super) fn build_sky_scene(ctx: &mut SceneCtx) {
    ctx.world.resource_mut::<Registry>().set_enabled(ID, true);
    scene::include_scene(ctx, "default");
    ctx.set_view(View {
        focus: Vec3::new(0.0, 1.0, 0.0),
        yaw: 0.4,
        pitch: 0.05,
        distance: 14.0,
    });
}

/// The composed scenes' sky: switched on, the afternoon sun moving through the day (a day in
/// ten minutes; `sky.time_lapse` stops it).
pub(super) fn build_sky_part(ctx: &mut SceneCtx, _site: &crate::sandbox::placement::Site) {
    ctx.world.resource_mut::<Registry>().set_enabled(ID, true);
    if let Some(mut p) = ctx.world.get_resource_mut::<super::SkyParams>() {
        p.time = 15.0;
        p.time_lapse = true;
        p.day_seconds = 600.0;
    }
}
