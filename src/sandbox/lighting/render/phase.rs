//! The G-buffer's render phase: one sorted phase per view with G-buffer targets, queued with
//! every visible mesh that has positions and normals (front to back), through the plain or the
//! textured pipeline variant.

use super::pipelines::{GBufferKey, GBufferPipeline, texture_variant};
use super::textures::ExtractedGBufferTextures;
use crate::sandbox::lighting::gbuffer::GBufferTargets;
use bevy::core_pipeline::core_3d::TransparentSortingInfo3d;
use bevy::ecs::entity::EntityHash;
use bevy::math::FloatOrd;
use bevy::pbr::{
    DrawMesh, MeshInputUniform, MeshPipelineKey, MeshUniform, RenderMeshInstances,
    SetMeshBindGroup, SetMeshViewBindGroup, ViewKeyCache,
};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::batching::gpu_preprocessing::BatchedInstanceBuffers;
use bevy::render::camera::{DirtySpecializations, PendingQueues};
use bevy::render::mesh::RenderMesh;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::{
    CachedRenderPipelinePhaseItem, DrawFunctionId, DrawFunctions, PhaseItem, PhaseItemExtraIndex,
    SetItemPipeline, SortedPhaseItem, ViewSortedRenderPhases,
};
use bevy::render::render_resource::{
    CachedRenderPipelineId, PipelineCache, SpecializedMeshPipelines,
};
use bevy::render::sync_world::MainEntity;
use bevy::render::view::{ExtractedView, RenderVisibleEntities, RetainedViewEntity};
use indexmap::IndexMap;
use std::marker::PhantomData;
use std::ops::Range;

use super::pipelines::{SetGBufferMaterials, SetGBufferTextures};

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

/// A mesh in a sorted phase of our own, front to back: the G-buffer's, or a chapter's mesh
/// pass (`K` tells the phases apart, so each has its own batches and mesh bind groups).
pub struct MeshItem3d<K: Send + Sync + 'static> {
    pub sorting_info: TransparentSortingInfo3d,
    pub distance: FloatOrd,
    pub entity: (Entity, MainEntity),
    pub pipeline: CachedRenderPipelineId,
    pub draw_function: DrawFunctionId,
    pub batch_range: Range<u32>,
    pub extra_index: PhaseItemExtraIndex,
    pub indexed: bool,
    pub kind: PhantomData<fn() -> K>,
}

impl<K: Send + Sync + 'static> MeshItem3d<K> {
    /// The mesh `main_entity`, its world-space centre `centre` (the sort key).
    pub fn new(
        main_entity: MainEntity,
        centre: Vec3,
        pipeline: CachedRenderPipelineId,
        draw_function: DrawFunctionId,
        indexed: bool,
    ) -> Self {
        Self {
            sorting_info: TransparentSortingInfo3d::Sorted {
                mesh_center: centre,
                depth_bias: 0.0,
            },
            distance: FloatOrd(0.0),
            entity: (Entity::PLACEHOLDER, main_entity),
            pipeline,
            draw_function,
            batch_range: 0..1,
            extra_index: PhaseItemExtraIndex::None,
            indexed,
            kind: PhantomData,
        }
    }
}

impl<K: Send + Sync + 'static> PhaseItem for MeshItem3d<K> {
    fn entity(&self) -> Entity {
        self.entity.0
    }
    fn main_entity(&self) -> MainEntity {
        self.entity.1
    }
    fn draw_function(&self) -> DrawFunctionId {
        self.draw_function
    }
    fn batch_range(&self) -> &Range<u32> {
        &self.batch_range
    }
    fn batch_range_mut(&mut self) -> &mut Range<u32> {
        &mut self.batch_range
    }
    fn extra_index(&self) -> PhaseItemExtraIndex {
        self.extra_index.clone()
    }
    fn batch_range_and_extra_index_mut(&mut self) -> (&mut Range<u32>, &mut PhaseItemExtraIndex) {
        (&mut self.batch_range, &mut self.extra_index)
    }
}

impl<K: Send + Sync + 'static> SortedPhaseItem for MeshItem3d<K> {
    type SortKey = FloatOrd;
    fn sort_key(&self) -> Self::SortKey {
        self.distance
    }
    fn sort(items: &mut IndexMap<(Entity, MainEntity), Self, EntityHash>) {
        items.sort_by_key(|_, item: &Self| item.distance);
    }
    fn recalculate_sort_keys(
        items: &mut IndexMap<(Entity, MainEntity), Self, EntityHash>,
        view: &ExtractedView,
    ) {
        let rangefinder = view.rangefinder3d();
        for item in items.values_mut() {
            // Front to back: the nearest first, so the depth test rejects early.
            item.distance = FloatOrd(-item.sorting_info.sort_distance(&rangefinder));
        }
    }
    fn indexed(&self) -> bool {
        self.indexed
    }
}

impl<K: Send + Sync + 'static> CachedRenderPipelinePhaseItem for MeshItem3d<K> {
    fn cached_pipeline(&self) -> CachedRenderPipelineId {
        self.pipeline
    }
}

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
    live.clear();
    for (main_entity, camera) in &cameras {
        if !camera.is_active {
            continue;
        }
        let view = super::painted::main_view(main_entity);
        if phases.get(&view).is_none() {
            fresh.0.insert(view);
        }
        phases.prepare_for_new_frame(view);
        live.insert(view);
    }
    phases.retain(|view, _| live.contains(view));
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
    cache: Res<PipelineCache>,
    pipeline: Res<GBufferPipeline>,
    render_meshes: Res<RenderAssets<RenderMesh>>,
    instances: Res<RenderMeshInstances>,
    batched: Option<Res<BatchedInstanceBuffers<MeshUniform, MeshInputUniform>>>,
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
            let Some(instance) = instances.render_mesh_queue_data(visible_entity) else {
                queues.current_frame.insert((render_entity, visible_entity));
                continue;
            };
            let Some(mesh) = render_meshes.get(instance.mesh_asset_id()) else {
                continue;
            };
            // Meshes whose shaders build their own geometry (no normals: particles) are left to
            // the forward pass.
            if !mesh.layout.0.contains(Mesh::ATTRIBUTE_NORMAL) {
                continue;
            }
            let maps = textures.map.get(&visible_entity).map_or(0, |t| {
                let bits = texture_variant(mesh.layout.0.contains(Mesh::ATTRIBUTE_UV_0), mesh.layout.0.contains(Mesh::ATTRIBUTE_TANGENT), t);
                if bits.wanted != bits.got && warned.insert(visible_entity) {
                    warn!("G-buffer: mesh {visible_entity:?} lacks {} for its textures; drawn without them", if bits.got == 0 { "UVs" } else { "tangents" });
                }
                bits.got
            });
            let mesh_key = view_key
                | MeshPipelineKey::from_bits_retain(mesh.key_bits.bits())
                | MeshPipelineKey::from_primitive_topology_and_strip_index(
                    mesh.primitive_topology(),
                    mesh.index_format(),
                );
            let id = match pipelines.specialize(
                &cache,
                &pipeline,
                GBufferKey {
                    mesh: mesh_key,
                    maps,
                },
                &mesh.layout,
            ) {
                Ok(id) => id,
                Err(e) => {
                    error!("gbuffer: {e}");
                    continue;
                }
            };
            let centre = bevy::pbr::get_mesh_instance_world_from_local(
                visible_entity,
                instance.current_uniform_index,
                &instances,
                batched.as_deref(),
            )
            .transform_point3(mesh.aabb_center);
            phase.add_retained(GBuffer3d::new(
                visible_entity,
                centre,
                id,
                if maps == 0 { plain } else { textured },
                mesh.indexed(),
            ));
        }
    }
}
