//! How chapter 7 uses the core's screen-space lighting: while `deferred.mode` is not `off` (and
//! the chapter is on), it paints the sandbox cameras with the style of its parameters.

use super::shading::style_of;
use super::{DeferredParams, ID};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{Painted, paint_cameras};
use bevy::prelude::*;

/// Paints the sandbox cameras with the parameters' style, or stops painting them for `off`.
pub(super) fn request_lighting(
    params: Res<DeferredParams>,
    cameras: Query<(Entity, Option<&Painted>), With<SandboxCamera>>,
    mut commands: Commands,
) {
    let want = style_of(&params);
    paint_cameras(&mut commands, ID, want.as_ref(), cameras);
}

/// Switched off, the chapter leaves the cameras forward-only.
pub(super) fn release_lighting(
    cameras: Query<(Entity, Option<&Painted>), With<SandboxCamera>>,
    mut commands: Commands,
) {
    paint_cameras(&mut commands, ID, None, cameras);
}
