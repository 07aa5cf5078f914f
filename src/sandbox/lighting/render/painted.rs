//! Which views the lighting pass paints this frame, and what that changes in Bevy's forward
//! pass: in a painted view the meshes the G-buffer pass writes are kept out of Bevy's opaque
//! and alpha-mask phases, so they are drawn once (into the G-buffer, with the view's depth)
//! rather than twice (section 7.1.3: only the pixels that appear are shaded).
//!
//! A view is painted while its camera has [`GBufferTargets`] and [`ViewLighting`] and renders
//! without MSAA: the G-buffer holds one sample per pixel (anti-aliasing and deferred shading
//! do not mix, section 7.1.3), so the main world turns a painted camera's
//! MSAA off ([`crate::sandbox::camera::apply_msaa`]), and a view still multisampled (the one
//! frame before that lands) is drawn forward as if it were not painted.

use super::phase::GBuffer3d;
use crate::sandbox::lighting::gbuffer::GBufferTargets;
use crate::sandbox::lighting::style::ViewLighting;
use crate::sandbox::mesh_pass::main_view;
use bevy::core_pipeline::core_3d::{AlphaMask3d, Opaque3d};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::camera::DirtySpecializations;
use bevy::render::render_phase::{ViewBinnedRenderPhases, ViewSortedRenderPhases};
use bevy::render::view::RetainedViewEntity;

/// The views painted this frame (render world), by their retained view entity.
#[derive(Resource, Default, Debug, Clone)]
pub struct PaintedViews(pub HashSet<RetainedViewEntity>);

impl PaintedViews {
    /// Is `view` painted this frame?
    pub fn contains(&self, view: &RetainedViewEntity) -> bool {
        self.0.contains(view)
    }
}

/// Finds the painted views; a view that stops being painted has all its meshes queued again
/// in Bevy's phases (they were withheld from them).
pub fn extract_painted_views(
    mut painted: ResMut<PaintedViews>,
    mut dirty: ResMut<DirtySpecializations>,
    cameras: Extract<Query<(Entity, &Camera, &Msaa), (With<GBufferTargets>, With<ViewLighting>)>>,
) {
    let now: HashSet<RetainedViewEntity> = cameras
        .iter()
        .filter(|(_, camera, msaa)| camera.is_active && **msaa == Msaa::Off)
        .map(|(e, _, _)| main_view(e))
        .collect();
    for gone in painted.0.difference(&now) {
        dirty.views.insert(*gone);
    }
    painted.0 = now;
}

/// In each painted view, takes what the G-buffer phase holds out of Bevy's opaque and
/// alpha-mask phases (after both are queued). Bevy's phases are retained: a mesh Bevy queues
/// again (it changed) is taken out again the same frame.
pub fn withhold_from_forward(
    painted: Res<PaintedViews>,
    gbuffer: Res<ViewSortedRenderPhases<GBuffer3d>>,
    mut opaque: ResMut<ViewBinnedRenderPhases<Opaque3d>>,
    mut alpha_mask: ResMut<ViewBinnedRenderPhases<AlphaMask3d>>,
) {
    for view in painted.0.iter() {
        let Some(g) = gbuffer.get(view) else {
            continue;
        };
        if let Some(phase) = opaque.get_mut(view) {
            for (_, main_entity) in g.items.keys() {
                phase.remove(*main_entity);
            }
        }
        if let Some(phase) = alpha_mask.get_mut(view) {
            for (_, main_entity) in g.items.keys() {
                phase.remove(*main_entity);
            }
        }
    }
}
