//! The G-buffer's render phase: one sorted phase per view with G-buffer targets, queued with
//! every visible mesh that has positions and normals (front to back), through the plain or the
//! textured pipeline variant.

use super::materials::SetGBufferMaterials;
use super::pipelines::{GBufferKey, GBufferPipeline, SetGBufferTextures, texture_variant};
use super::textures::ExtractedGBufferTextures;
use crate::sandbox::lighting::gbuffer::GBufferTargets;
use crate::sandbox::mesh_pass::{MeshItem3d, MeshQueue, NotQueued, extract_view_phases};
use bevy::pbr::{DrawMesh, SetMeshBindGroup, SetMeshViewBindGroup, ViewKeyCache};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::camera::{DirtySpecializations, PendingQueues};
use bevy::render::render_phase::{DrawFunctions, SetItemPipeline, ViewSortedRenderPhases};
use bevy::render::render_resource::SpecializedMeshPipelines;
use bevy::render::sync_world::MainEntity;
use bevy::render::view::{ExtractedView, RenderVisibleEntities, RetainedViewEntity};

/// Draws a mesh into the G-buffer: Bevy's view and mesh bindings, our material table.
pub type DrawGBuffer = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetGBufferMaterials<1>,
    SetMeshBindGroup<2>,
    DrawMesh,
);
/// The textured variant: the mesh's textures as group 3.
pub type DrawGBufferTextured = (
    SetItemPipeline,
    SetMeshViewBindGroup<0>,
    SetGBufferMaterials<1>,
    SetMeshBindGroup<2>,
    SetGBufferTextures<3>,
    DrawMesh,
);

/// The G-buffer phase's items.
pub type GBuffer3d = MeshItem3d<GBufferItems>;

/// Marks [`MeshItem3d`]s of the G-buffer phase.
pub struct GBufferItems;

/// Views whose G-buffer phase is new and not yet filled: every visible mesh is queued in them
/// once (the meshes were visible before, so Bevy's change lists do not name them).
#[derive(Resource, Default)]
pub struct FreshGBufferViews(pub HashSet<RetainedViewEntity>);

/// A phase for each active camera with G-buffer targets; none without.
pub fn extract_phases(
    mut phases: ResMut<ViewSortedRenderPhases<GBuffer3d>>,
    mut fresh: ResMut<FreshGBufferViews>,
    cameras: Extract<Query<(Entity, &Camera), With<GBufferTargets>>>,
    mut live: Local<HashSet<RetainedViewEntity>>,
) {
    fresh
        .0
        .extend(extract_view_phases(&mut phases, cameras.iter(), &mut live));
    fresh.0.retain(|view| live.contains(view));
}

/// Meshes waiting for their render data, per view.
#[derive(Default, Deref, DerefMut, Resource)]
pub struct PendingGBufferQueues(pub PendingQueues);

/// Queues what changed (or everything, in a fresh view) into each view's G-buffer phase.
#[allow(clippy::too_many_arguments)]
pub fn queue_gbuffer(
    draw_functions: Res<DrawFunctions<GBuffer3d>>,
    mut pipelines: ResMut<SpecializedMeshPipelines<GBufferPipeline>>,
    pipeline: Res<GBufferPipeline>,
    queue: MeshQueue,
    mut phases: ResMut<ViewSortedRenderPhases<GBuffer3d>>,
    views: Query<(&ExtractedView, &RenderVisibleEntities)>,
    view_keys: Res<ViewKeyCache>,
    dirty: Res<DirtySpecializations>,
    mut fresh: ResMut<FreshGBufferViews>,
    textures: Res<ExtractedGBufferTextures>,
    mut pending: ResMut<PendingGBufferQueues>,
    forward_only: Query<(), With<crate::sandbox::ForwardOnly>>,
    mut warned: Local<HashSet<MainEntity>>,
) {
    let plain = draw_functions.read().id::<DrawGBuffer>();
    let textured = draw_functions.read().id::<DrawGBufferTextured>();
    for (view, visible) in &views {
        let Some(phase) = phases.get_mut(&view.retained_view_entity) else {
            continue;
        };
        let Some(&view_key) = view_keys.get(&view.retained_view_entity) else {
            continue;
        };
        let Some(meshes) = visible.get::<Mesh3d>() else {
            continue;
        };
        let queues = pending.prepare_for_new_frame(view.retained_view_entity);
        let to_queue: Vec<(Entity, MainEntity)> = if fresh.0.remove(&view.retained_view_entity) {
            phase.clear();
            meshes.iter_visible().map(|(e, m)| (*e, *m)).collect()
        } else {
            for &main_entity in dirty.iter_to_dequeue(view.retained_view_entity, meshes) {
                phase.remove(Entity::PLACEHOLDER, main_entity);
            }
            let mut v: Vec<(Entity, MainEntity)> = dirty
                .iter_to_queue(view.retained_view_entity, meshes, &queues.prev_frame)
                .map(|(e, m)| (*e, *m))
                .collect();
            // Meshes whose textures came, went or changed take another pipeline variant.
            for main_entity in &textures.changed {
                phase.remove(Entity::PLACEHOLDER, *main_entity);
                if let Some((e, m)) = meshes.iter_visible().find(|(_, m)| *m == main_entity) {
                    v.push((*e, *m));
                }
            }
            v
        };
        for (render_entity, visible_entity) in to_queue {
            if forward_only.contains(render_entity) {
                continue;
            }
            // Meshes whose shaders build their own geometry (no normals: particles) are left to
            // the forward pass.
            let mesh = match queue.mesh(visible_entity, true) {
                Ok(mesh) => mesh,
                Err(NotQueued::Pending) => {
                    queues.current_frame.insert((render_entity, visible_entity));
                    continue;
                }
                Err(NotQueued::Skip) => continue,
            };
            let layout = &mesh.mesh.layout.0;
            let maps = textures.map.get(&visible_entity).map_or(0, |t| {
                let bits = texture_variant(layout.contains(Mesh::ATTRIBUTE_UV_0), layout.contains(Mesh::ATTRIBUTE_TANGENT), t);
                if bits.wanted != bits.got && warned.insert(visible_entity) {
                    warn!("G-buffer: mesh {visible_entity:?} lacks {} for its textures; drawn without them", if bits.got == 0 { "UVs" } else { "tangents" });
                }
                bits.got
            });
            let key = GBufferKey {
                mesh: mesh.key(view_key),
                maps,
            };
            let Some(id) = queue.specialize(&mut pipelines, &pipeline, key, &mesh, "gbuffer")
            else {
                continue;
            };
            let centre = queue.centre(&mesh);
            phase.add_retained(GBuffer3d::new(
                visible_entity,
                centre,
                id,
                if maps == 0 { plain } else { textured },
                mesh.mesh.indexed(),
            ));
        }
    }
}
