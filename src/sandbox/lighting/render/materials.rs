//! The G-buffer's material table in the render world: a copy of the main world's rows, kept
//! by taking only the rows written since the last frame, and uploaded row by row into a
//! storage buffer that the G-buffer shader indexes by the row its mesh's tag carries
//! ([`crate::sandbox::lighting::gbuffer::row_tag`]); the table is as long as the meshes, not
//! the largest entity index. Beside it, the rows of the meshes drawn one by one
//! ([`RowPerDraw`]), one at each dynamic offset of a uniform buffer (offset 0: none, read the
//! tag), set with each draw.

use super::pipelines::GBufferPipeline;
use super::prepare::ViewGBuffer;
use crate::sandbox::lighting::gbuffer::{
    DEFAULT_COLOR, DEFAULT_EXTRAS, GBufferMaterials, RowPerDraw,
};
use crate::sandbox::mesh_pass::{DrawBindGroup, SetDrawBindGroup};
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderDevice, RenderQueue};
use bevy::render::sync_world::MainEntity;

/// Bytes of a row of the material table: colour and extras.
pub const ROW_BYTES: u64 = 32;

/// The row a draw reads at offset 0 of the per-draw rows: none (the shader reads the tag).
pub const NO_DRAW_ROW: u32 = u32::MAX;

/// The material table in the render world: a copy of the main world's rows (only the rows
/// written since are copied, [`GBufferMaterials::changed_since`]), which mesh has which row,
/// and the GPU buffer (a row every [`ROW_BYTES`]).
#[derive(Resource, Default)]
pub struct MaterialsBuffer {
    rows: Vec<[Vec4; 2]>,
    owners: Vec<Option<MainEntity>>,
    by_entity: HashMap<MainEntity, u32>,
    /// Rows to upload.
    dirty: Vec<u32>,
    seen: u64,
    epoch: u64,
    pub buffer: Option<Buffer>,
    /// Rows the buffer holds.
    pub capacity: usize,
    pub bind_group: Option<BindGroup>,
    /// The two buffers the bind group holds, so it is made again only when one is new.
    bound: Option<(BufferId, BufferId)>,
    /// Rows uploaded, in all (for tests and the curious).
    pub uploaded: u64,
    /// The meshes whose row goes with their draws ([`RowPerDraw`]), this frame.
    pub per_draw: Vec<MainEntity>,
    /// Their rows (x), one at each dynamic offset; offset 0 holds [`NO_DRAW_ROW`].
    draw_rows: DynamicUniformBuffer<UVec4>,
    /// The dynamic offset of each of them.
    offsets: HashMap<MainEntity, u32>,
}

impl MaterialsBuffer {
    /// Takes the rows `table` wrote since the last call.
    pub fn take_changes(&mut self, table: &GBufferMaterials) {
        if table.epoch() != self.epoch {
            self.rows.clear();
            self.owners.clear();
            self.by_entity.clear();
            self.dirty.clear();
            self.seen = 0;
            self.epoch = table.epoch();
        }
        if table.generation() == self.seen {
            return;
        }
        for (row, color, extras, owner) in table.changed_since(self.seen) {
            let i = row as usize;
            if self.rows.len() <= i {
                self.rows.resize(i + 1, [DEFAULT_COLOR, DEFAULT_EXTRAS]);
                self.owners.resize(i + 1, None);
            }
            if let Some(old) = self.owners[i].take() {
                self.by_entity.remove(&old);
            }
            let owner = owner.map(MainEntity::from);
            if let Some(e) = owner {
                self.by_entity.insert(e, row);
            }
            self.owners[i] = owner;
            self.rows[i] = [color, extras];
            self.dirty.push(row);
        }
        self.seen = table.generation();
    }

    /// The row of the mesh `entity` (row 0, the default, for a mesh without one).
    pub fn row_of(&self, entity: MainEntity) -> u32 {
        self.by_entity.get(&entity).copied().unwrap_or(0)
    }

    /// Rows the copy holds.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Row `i`'s bytes as the shader reads them (the default past the end).
    fn row_bytes(&self, i: usize) -> [u8; ROW_BYTES as usize] {
        let [c, x] = self
            .rows
            .get(i)
            .copied()
            .unwrap_or([DEFAULT_COLOR, DEFAULT_EXTRAS]);
        let mut out = [0; ROW_BYTES as usize];
        for (k, v) in c.to_array().into_iter().chain(x.to_array()).enumerate() {
            out[k * 4..k * 4 + 4].copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// The whole buffer's contents for `capacity` rows (the default past the copy's end).
    pub fn all_bytes(&self, capacity: usize) -> Vec<u8> {
        (0..capacity).flat_map(|i| self.row_bytes(i)).collect()
    }

    /// Uploads what changed: everything into a new buffer when the table outgrew the old one,
    /// else only the rows written since; and this frame's per-draw rows. The bind group of both
    /// is made again only when either buffer is new.
    pub fn upload(&mut self, device: &RenderDevice, queue: &RenderQueue, layout: &BindGroupLayout) {
        self.upload_rows(device, queue);
        self.draw_rows.clear();
        self.offsets.clear();
        self.draw_rows.push(&UVec4::splat(NO_DRAW_ROW));
        let rows: Vec<(MainEntity, u32)> = self
            .per_draw
            .iter()
            .map(|e| (*e, self.row_of(*e)))
            .collect();
        for (e, row) in rows {
            let offset = self.draw_rows.push(&UVec4::new(row, 0, 0, 0));
            self.offsets.insert(e, offset);
        }
        self.draw_rows.write_buffer(device, queue);
        let (Some(rows), Some(draw_rows)) = (&self.buffer, self.draw_rows.buffer()) else {
            return;
        };
        let ids = (rows.id(), draw_rows.id());
        if self.bind_group.is_some() && self.bound == Some(ids) {
            return;
        }
        self.bound = Some(ids);
        let Some(draw_rows) = self.draw_rows.binding() else {
            return;
        };
        self.bind_group = Some(device.create_bind_group(
            "gbuffer_materials",
            layout,
            &BindGroupEntries::sequential((rows.as_entire_buffer_binding(), draw_rows)),
        ));
    }

    fn upload_rows(&mut self, device: &RenderDevice, queue: &RenderQueue) {
        let needed = self.rows.len().max(1);
        if self.buffer.is_none() || self.capacity < needed {
            let capacity = needed.next_power_of_two().max(64);
            let buffer = device.create_buffer(&BufferDescriptor {
                label: Some("gbuffer_materials"),
                size: capacity as u64 * ROW_BYTES,
                usage: BufferUsages::STORAGE | BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            queue.write_buffer(&buffer, 0, &self.all_bytes(capacity));
            self.buffer = Some(buffer);
            self.capacity = capacity;
            self.uploaded += needed as u64;
            self.dirty.clear();
            return;
        }
        let Some(buffer) = &self.buffer else { return };
        let mut dirty = std::mem::take(&mut self.dirty);
        dirty.sort_unstable();
        dirty.dedup();
        for row in &dirty {
            queue.write_buffer(
                buffer,
                *row as u64 * ROW_BYTES,
                &self.row_bytes(*row as usize),
            );
        }
        self.uploaded += dirty.len() as u64;
    }

    /// The dynamic offset of `item`'s per-draw row (0, none, for a mesh whose tag has it).
    pub fn draw_offset(&self, item: MainEntity) -> u32 {
        if self.offsets.is_empty() {
            return 0;
        }
        self.offsets.get(&item).copied().unwrap_or(0)
    }
}

/// Sets bind group `I`: the material table.
pub type SetGBufferMaterials<const I: usize> = SetDrawBindGroup<MaterialsBuffer, I>;

impl DrawBindGroup for MaterialsBuffer {
    fn bind_group_for(&self, item: MainEntity) -> Option<(&BindGroup, Option<u32>)> {
        self.bind_group
            .as_ref()
            .map(|g| (g, Some(self.draw_offset(item))))
    }
}

/// Copies the rows the main world wrote since the last frame, and which meshes' rows go with
/// their draws.
pub fn extract_materials(
    table: Extract<Res<GBufferMaterials>>,
    per_draw: Extract<Query<Entity, With<RowPerDraw>>>,
    mut materials: ResMut<MaterialsBuffer>,
) {
    materials.take_changes(&table);
    materials.per_draw.clear();
    materials
        .per_draw
        .extend(per_draw.iter().map(MainEntity::from));
}

/// Uploads the table's changes while some view has a G-buffer.
pub fn prepare_materials(
    gbuffer: Option<Res<GBufferPipeline>>,
    cache: Res<PipelineCache>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut materials: ResMut<MaterialsBuffer>,
    views: Query<(), With<ViewGBuffer>>,
) {
    let Some(gbuffer) = gbuffer else { return };
    if views.is_empty() {
        return;
    }
    let layout = cache.get_bind_group_layout(&gbuffer.materials_layout);
    materials.upload(&device, &queue, &layout);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_copy_takes_only_the_rows_written_since_and_follows_their_owners() {
        let mut world = World::new();
        let [a, b, c] = [(); 3].map(|_| world.spawn_empty().id());
        let mut table = GBufferMaterials::default();
        let mut copy = MaterialsBuffer::default();
        let red = Vec4::new(1.0, 0.0, 0.0, 0.5);
        for e in [a, b] {
            table.allocate(e);
        }
        table.write(a, red, DEFAULT_EXTRAS);
        table.commit();
        copy.take_changes(&table);
        assert_eq!(copy.len(), 3, "row 0 and a row each");
        assert_eq!(copy.dirty.len(), 3);
        assert_eq!(copy.row_of(MainEntity::from(a)), table.row_of(a).unwrap());
        assert_eq!(copy.row_of(MainEntity::from(c)), 0, "no row: the default");
        let bytes = copy.all_bytes(4);
        assert_eq!(bytes.len(), 4 * ROW_BYTES as usize);
        let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let ra = table.row_of(a).unwrap() as usize * ROW_BYTES as usize;
        assert_eq!([f(ra), f(ra + 12), f(ra + 16)], [1.0, 0.5, 1.0]);
        assert_eq!(
            f(3 * ROW_BYTES as usize),
            DEFAULT_COLOR.x,
            "rows past the end hold the default"
        );
        // Nothing written: nothing taken.
        copy.dirty.clear();
        table.write(a, red, DEFAULT_EXTRAS);
        table.commit();
        copy.take_changes(&table);
        assert!(
            copy.dirty.is_empty(),
            "writing the same values changes nothing"
        );
        // b goes and c takes its row: one row changes hands, only it is taken.
        let rb = table.row_of(b).unwrap();
        table.release(b);
        table.allocate(c);
        table.commit();
        assert_eq!(table.row_of(c), Some(rb), "the freed row is reused");
        copy.take_changes(&table);
        assert_eq!(copy.dirty, vec![rb]);
        assert_eq!(copy.row_of(MainEntity::from(b)), 0);
        assert_eq!(copy.row_of(MainEntity::from(c)), rb);
        // Cleared: the copy starts again.
        table.clear();
        copy.take_changes(&table);
        assert!(copy.is_empty());
        assert_eq!(copy.row_of(MainEntity::from(a)), 0);
    }
}
