//! Mesh passes of our own, the render kit beside [`super::fullscreen_pass`]: the sorted phase
//! item ([`MeshItem3d`]), a phase for each camera that draws one ([`extract_view_phases`]),
//! what queueing a mesh takes ([`MeshQueue`]: its render data, its pipeline key, its centre),
//! and the draw command that sets a bind group of ours ([`SetDrawBindGroup`]). The G-buffer, the shadow map and the fish draw queue their meshes through it.
//! Render-world code, used only with a render app.

use bevy::core_pipeline::core_3d::TransparentSortingInfo3d;
use bevy::ecs::entity::EntityHash;
use bevy::ecs::system::SystemParam;
use bevy::ecs::system::{SystemParamItem, lifetimeless::SRes};
use bevy::math::FloatOrd;
use bevy::pbr::{MeshInputUniform, MeshPipelineKey, MeshUniform, RenderMeshInstances};
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use bevy::render::batching::gpu_preprocessing::BatchedInstanceBuffers;
use bevy::render::mesh::RenderMesh;
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_phase::{
    CachedRenderPipelinePhaseItem, DrawFunctionId, InputUniformIndex, PhaseItem,
    PhaseItemExtraIndex, RenderCommand, RenderCommandResult, SortedPhaseItem, TrackedRenderPass,
    ViewSortedRenderPhases,
};
use bevy::render::render_resource::BindGroup;
use bevy::render::render_resource::{
    CachedRenderPipelineId, PipelineCache, SpecializedMeshPipeline, SpecializedMeshPipelines,
};
use bevy::render::sync_world::MainEntity;
use bevy::render::view::{ExtractedView, RetainedViewEntity};
use indexmap::IndexMap;
use std::marker::PhantomData;
use std::ops::Range;

/// The retained view entity of a camera's main view (the one Bevy's phases key it by).
pub fn main_view(camera: Entity) -> RetainedViewEntity {
    RetainedViewEntity::new(MainEntity::from(camera), None, 0)
}

/// Keeps a phase of `I` for each of `cameras` that is active, and drops the phases of views
/// gone. Returns the views whose phase is new this frame.
pub fn extract_view_phases<'a, I: SortedPhaseItem>(
    phases: &mut ViewSortedRenderPhases<I>,
    cameras: impl IntoIterator<Item = (Entity, &'a Camera)>,
    live: &mut HashSet<RetainedViewEntity>,
) -> Vec<RetainedViewEntity> {
    live.clear();
    let mut fresh = Vec::new();
    for (main_entity, camera) in cameras {
        if !camera.is_active {
            continue;
        }
        let view = main_view(main_entity);
        if phases.get(&view).is_none() {
            fresh.push(view);
        }
        phases.prepare_for_new_frame(view);
        live.insert(view);
    }
    phases.retain(|view, _| live.contains(view));
    fresh
}

/// What a mesh pass reads to queue a mesh.
#[derive(SystemParam)]
pub struct MeshQueue<'w> {
    pub meshes: Res<'w, RenderAssets<RenderMesh>>,
    pub instances: Res<'w, RenderMeshInstances>,
    pub batched: Option<Res<'w, BatchedInstanceBuffers<MeshUniform, MeshInputUniform>>>,
    pub cache: Res<'w, PipelineCache>,
}

/// Why a mesh could not be queued this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NotQueued {
    /// Its render data is not there yet: try again next frame.
    Pending,
    /// It is not a mesh this pass draws (no mesh asset, or no normals where they are needed).
    Skip,
}

/// A mesh found for queueing.
pub struct QueuedMesh<'a> {
    pub main: MainEntity,
    pub mesh: &'a RenderMesh,
    uniform_index: InputUniformIndex,
}

impl<'w> MeshQueue<'w> {
    /// The mesh of `main`, if it is ready; with `needs_normals`, only a mesh that has normals
    /// (meshes whose shaders build their own geometry, the particles, have none).
    pub fn mesh(&self, main: MainEntity, needs_normals: bool) -> Result<QueuedMesh<'_>, NotQueued> {
        let instance = self
            .instances
            .render_mesh_queue_data(main)
            .ok_or(NotQueued::Pending)?;
        let mesh = self
            .meshes
            .get(instance.mesh_asset_id())
            .ok_or(NotQueued::Skip)?;
        if needs_normals && !mesh.layout.0.contains(Mesh::ATTRIBUTE_NORMAL) {
            return Err(NotQueued::Skip);
        }
        Ok(QueuedMesh {
            main,
            mesh,
            uniform_index: instance.current_uniform_index,
        })
    }

    /// The mesh's world-space centre (of its bounding box), the sort key of a sorted phase.
    pub fn centre(&self, q: &QueuedMesh) -> Vec3 {
        bevy::pbr::get_mesh_instance_world_from_local(
            q.main,
            q.uniform_index,
            &self.instances,
            self.batched.as_deref(),
        )
        .transform_point3(q.mesh.aabb_center)
    }

    /// The pipeline of `key` for the mesh, or `None` with the error logged under `pass`.
    pub fn specialize<S: SpecializedMeshPipeline>(
        &self,
        pipelines: &mut SpecializedMeshPipelines<S>,
        pipeline: &S,
        key: S::Key,
        q: &QueuedMesh,
        pass: &str,
    ) -> Option<CachedRenderPipelineId> {
        match pipelines.specialize(&self.cache, pipeline, key, &q.mesh.layout) {
            Ok(id) => Some(id),
            Err(e) => {
                error!("{pass}: {e}");
                None
            }
        }
    }
}

impl QueuedMesh<'_> {
    /// The view's key with the mesh's topology (the key of a pipeline that ignores the mesh's
    /// other bits).
    pub fn topology_key(&self, view_key: MeshPipelineKey) -> MeshPipelineKey {
        view_key
            | MeshPipelineKey::from_primitive_topology_and_strip_index(
                self.mesh.primitive_topology(),
                self.mesh.index_format(),
            )
    }

    /// The view's key with the mesh's own bits (skinning, morph targets) and its topology.
    pub fn key(&self, view_key: MeshPipelineKey) -> MeshPipelineKey {
        self.topology_key(view_key) | MeshPipelineKey::from_bits_retain(self.mesh.key_bits.bits())
    }
}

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

/// A render-world resource holding the bind group a draw sets: the same for every draw (a
/// chapter's per-frame constants), one per mesh (its textures), or one at a per-mesh dynamic
/// offset (its row of a table).
pub trait DrawBindGroup: Resource {
    /// The bind group a draw of the mesh `item` sets, with its dynamic offset if it has one.
    fn bind_group_for(&self, item: MainEntity) -> Option<(&BindGroup, Option<u32>)>;
}

/// Sets bind group `I` from `R` for the item's mesh; skips the item while `R` has none for it.
pub struct SetDrawBindGroup<R, const I: usize>(PhantomData<R>);

impl<P: PhaseItem, R: DrawBindGroup, const I: usize> RenderCommand<P> for SetDrawBindGroup<R, I> {
    type Param = SRes<R>;
    type ViewQuery = ();
    type ItemQuery = ();

    fn render<'w>(
        item: &P,
        _: (),
        _: Option<()>,
        resource: SystemParamItem<'w, '_, Self::Param>,
        pass: &mut TrackedRenderPass<'w>,
    ) -> RenderCommandResult {
        let Some((group, offset)) = resource.into_inner().bind_group_for(item.main_entity()) else {
            return RenderCommandResult::Skip;
        };
        pass.set_bind_group(I, group, offset.as_slice());
        RenderCommandResult::Success
    }
}
