//! The main-world half of the G-buffer: the targets on each camera that wants one (Bevy images
//! sized to its target, so anyone can read them back or bind them), every mesh's material in a table
//! of rows (each mesh's row is its [`GBufferRow`], the core's own component, carried to the
//! shader by a `MeshTag` marked as ours, [`row_tag`], or with each draw of a mesh tagged by
//! someone else, [`RowPerDraw`]; a row is rewritten only when what it holds changed), the components through which a mesh says what it puts in
//! the G-buffer, and the lighting constants on the camera.

use super::dither::clean_coverage;
use super::requests::{LightingRequests, Painted};
use super::style::{LightingShadings, ViewLighting, eye_lights, lighting_uniform};
use crate::sandbox::camera::SandboxCamera;
use bevy::mesh::MeshTag;
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::batching::NoAutomaticBatching;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::render_resource::{TextureFormat, TextureUsages};

/// Target 0: eye-space position, w = 1 on geometry; the background is (0, 0, -1000, 0).
pub const POSITION_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
/// Target 1: eye-space unit normal facing the eye, w = 1; the background is 0.
pub const NORMAL_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
/// Target 2: diffuse colour (rgb) and the specular coefficient (a).
pub const MATERIAL_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// The G-buffer pass's own depth buffer (reverse Z, as Bevy's).
pub const DEPTH_FORMAT: TextureFormat = TextureFormat::Depth32Float;

/// The G-buffer of a view: eye-space position, eye-space normal and material (see the formats
/// above). On the sandbox cameras while a reader asks for it, and on every painted camera.
#[derive(Component, Clone, ExtractComponent)]
pub struct GBufferTargets {
    pub position: Handle<Image>,
    pub normal: Handle<Image>,
    pub material: Handle<Image>,
    pub size: UVec2,
}

/// The material of a mesh in the G-buffer, when it should not come from its `StandardMaterial`
/// (or it has none): diffuse colour and specular coefficient.
#[derive(Component, Clone, Copy, Debug)]
pub struct GBufferColor {
    pub color: LinearRgba,
    pub specular: f32,
}

/// Per-pixel inputs of a mesh from textures, drawn through the G-buffer's textured pipeline
/// variant (the mesh needs UVs; the normal and depth maps need tangents too, e.g.
/// `Mesh::with_generated_tangents`; without them the G-buffer falls back to what it can do):
/// - `base_color` multiplies the mesh's colour (an sRGB image is decoded as it is sampled);
/// - `normal_map` is a tangent-space normal map (linear rgb = n / 2 + 1/2, +z out of the
///   surface, Bevy's and glTF's convention), replacing the interpolated normal;
/// - `depth_map` offsets the UVs by parallax occlusion mapping (red: 0 at the surface, 1
///   deepest, Bevy's convention), `parallax_depth_scale` deep, in `parallax_layers` steps.
///
/// Such meshes are drawn one by one (`NoAutomaticBatching`), since each has its own textures.
#[derive(Component, Clone, Debug, PartialEq)]
#[require(bevy::render::batching::NoAutomaticBatching)]
pub struct GBufferTextures {
    pub base_color: Option<Handle<Image>>,
    pub normal_map: Option<Handle<Image>>,
    pub depth_map: Option<Handle<Image>>,
    pub parallax_depth_scale: f32,
    pub parallax_layers: u32,
}

impl Default for GBufferTextures {
    fn default() -> Self {
        Self {
            base_color: None,
            normal_map: None,
            depth_map: None,
            parallax_depth_scale: 0.05,
            parallax_layers: 16,
        }
    }
}

/// Screen-door transparency of a mesh in the G-buffer (LoD fading): coverage 0..1; the G-buffer
/// keeps the pixels whose ordered-dither threshold is below it ([`super::dither`]). The mask
/// applies to the G-buffer only; what the mesh draws in Bevy's forward pass is its own affair.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct GBufferCoverage(pub f32);

/// With [`GBufferCoverage`]: the mesh keeps exactly the pixels that coverage would drop (the
/// complementary mask), so two meshes at the same coverage, one with this and one without,
/// cover every pixel once between them: a dithered cross-fade between two levels of detail.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GBufferCoverageComplement;

/// A mesh's row in the G-buffer's material table, given by the core while the G-buffer is
/// wanted (and taken back, with the row, when it is not, or the mesh goes).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GBufferRow(pub u32);

/// The bit that marks a `MeshTag` as the G-buffer's: the shader reads a row only from a tag
/// with it. Bevy's per-instance tag is how a row reaches the shader with draws still batched
/// (it is the one value of Bevy's per-instance data that is ours to set); the row itself is
/// [`GBufferRow`]. A mesh that carries someone else's tag keeps it and is [`RowPerDraw`].
pub const ROW_TAG: u32 = 1 << 31;

/// On a mesh whose `MeshTag` is someone else's: its row reaches the G-buffer's shader with each
/// of its draws (a dynamic offset into a table of such rows) instead of in the tag, so it is
/// drawn one by one. The core turns its batching off (`NoAutomaticBatching`) and, if the core
/// was the one that did (`batching_off`), on again when the mesh stops being one.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowPerDraw {
    pub batching_off: bool,
}

/// Is `tag` one the core put on a mesh?
pub fn is_row_tag(tag: &MeshTag) -> bool {
    tag.0 & ROW_TAG != 0
}

/// The `MeshTag` that carries `row` to the G-buffer's shader.
pub fn row_tag(row: u32) -> MeshTag {
    MeshTag(ROW_TAG | row)
}

/// The G-buffer's material table, a row per mesh ([`GBufferRow`]; row 0 is the default for a
/// draw whose mesh has no row yet). A row's colour is rgb and the specular coefficient; its
/// extras are (coverage, parallax depth scale, parallax layers, 1 for the complementary
/// dither mask and 0 for the plain one). Rows are reused when meshes go, and each remembers
/// the generation it was last written in, so the render world uploads only what changed.
#[derive(Resource, Clone, Default, Debug)]
pub struct GBufferMaterials {
    colors: Vec<Vec4>,
    extras: Vec<Vec4>,
    owners: Vec<Option<Entity>>,
    written: Vec<u64>,
    by_entity: HashMap<Entity, u32>,
    free: Vec<u32>,
    generation: u64,
    /// Counts [`Self::clear`]s: a reader's copy from another epoch starts again.
    epoch: u64,
    dirty: bool,
}

impl GBufferMaterials {
    /// Rows in use or free, with row 0; 0 while the table is cleared.
    pub fn len(&self) -> usize {
        self.colors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.colors.is_empty()
    }

    /// Meshes with a row.
    pub fn meshes(&self) -> usize {
        self.by_entity.len()
    }

    /// `entity`'s row.
    pub fn row_of(&self, entity: Entity) -> Option<u32> {
        self.by_entity.get(&entity).copied()
    }

    /// Row `row`: colour and extras.
    pub fn row(&self, row: u32) -> Option<(Vec4, Vec4)> {
        let i = row as usize;
        Some((*self.colors.get(i)?, *self.extras.get(i)?))
    }

    /// `entity`'s colour and extras.
    pub fn of(&self, entity: Entity) -> Option<(Vec4, Vec4)> {
        self.row(self.row_of(entity)?)
    }

    /// Goes up by one after a frame in which any row changed.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// The rows written after `generation`: row, colour, extras, owner.
    pub fn changed_since(
        &self,
        generation: u64,
    ) -> impl Iterator<Item = (u32, Vec4, Vec4, Option<Entity>)> + '_ {
        self.written
            .iter()
            .enumerate()
            .filter(move |(_, w)| **w > generation)
            .map(|(i, _)| (i as u32, self.colors[i], self.extras[i], self.owners[i]))
    }

    fn touch(&mut self, row: usize) {
        self.written[row] = self.generation + 1;
        self.dirty = true;
    }

    /// A row for `entity` (its own if it has one), holding the default until written.
    pub fn allocate(&mut self, entity: Entity) -> u32 {
        if let Some(row) = self.row_of(entity) {
            return row;
        }
        if self.colors.is_empty() {
            self.colors.push(DEFAULT_COLOR);
            self.extras.push(DEFAULT_EXTRAS);
            self.owners.push(None);
            self.written.push(0);
            self.touch(0);
        }
        let row = match self.free.pop() {
            Some(row) => row,
            None => {
                self.colors.push(DEFAULT_COLOR);
                self.extras.push(DEFAULT_EXTRAS);
                self.owners.push(None);
                self.written.push(0);
                (self.colors.len() - 1) as u32
            }
        };
        let i = row as usize;
        (self.colors[i], self.extras[i], self.owners[i]) =
            (DEFAULT_COLOR, DEFAULT_EXTRAS, Some(entity));
        self.by_entity.insert(entity, row);
        self.touch(i);
        row
    }

    /// Writes `entity`'s row (nothing if it has none, or the row already holds this).
    pub fn write(&mut self, entity: Entity, color: Vec4, extras: Vec4) {
        let Some(row) = self.row_of(entity) else {
            return;
        };
        let i = row as usize;
        if self.colors[i] != color || self.extras[i] != extras {
            (self.colors[i], self.extras[i]) = (color, extras);
            self.touch(i);
        }
    }

    /// `entity` no longer has a row; the row is free for another mesh.
    pub fn release(&mut self, entity: Entity) {
        let Some(row) = self.by_entity.remove(&entity) else {
            return;
        };
        let i = row as usize;
        (self.colors[i], self.extras[i], self.owners[i]) = (DEFAULT_COLOR, DEFAULT_EXTRAS, None);
        self.free.push(row);
        self.touch(i);
    }

    /// Empties the table (nobody wants the G-buffer).
    pub fn clear(&mut self) {
        let epoch = self.epoch + 1;
        let generation = self.generation + 1;
        *self = Self {
            epoch,
            generation,
            ..default()
        };
    }

    /// Ends a frame's writes: the generation goes up if any row changed.
    pub fn commit(&mut self) {
        if self.dirty {
            self.generation += 1;
            self.dirty = false;
        }
    }
}

/// The core's ground (its grid shader has no base colour): a pale sand.
pub const GROUND_COLOR: Vec4 = Vec4::new(0.78, 0.74, 0.62, 0.05);

/// The default colour of a mesh that says nothing about its material.
pub const DEFAULT_COLOR: Vec4 = Vec4::new(0.7, 0.7, 0.7, 0.2);

/// The extras of a mesh that says nothing: fully covered, no parallax.
pub const DEFAULT_EXTRAS: Vec4 = Vec4::new(1.0, 0.0, 0.0, 0.0);

/// A G-buffer image of this size and format (readable back: COPY_SRC).
fn target(images: &mut Assets<Image>, size: UVec2, format: TextureFormat) -> Handle<Image> {
    let mut image = Image::new_target_texture(size.x, size.y, format, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    images.add(image)
}

/// Keeps each camera's G-buffer sized to its target while it is wanted there (a reader asks,
/// for the sandbox cameras; the camera is [`Painted`]), and the lighting constants of a
/// painted camera on it, from its own transform, projection and style; drops both when not.
pub(super) fn update_targets(world: &mut World) {
    let readers = world.resource::<LightingRequests>().gbuffer_wanted();
    let mut q = world.query::<(&DirectionalLight, &GlobalTransform)>();
    let dirs: Vec<(Vec3, f32)> = q
        .iter(world)
        .map(|(l, t)| (t.forward().as_vec3(), l.illuminance))
        .collect();
    let mut q = world.query::<(&PointLight, &GlobalTransform)>();
    let pts: Vec<(Vec3, f32)> = q
        .iter(world)
        .map(|(l, t)| (t.translation(), l.intensity))
        .collect();
    /// A camera: its target's size, its G-buffer's size, its lighting constants now and as
    /// they should be, whether it wants a G-buffer.
    type Cam = (
        Entity,
        Option<UVec2>,
        Option<UVec2>,
        Option<ViewLighting>,
        Option<ViewLighting>,
        bool,
    );
    let mut q = world.query::<(
        Entity,
        &Camera,
        &GlobalTransform,
        Option<&Painted>,
        Option<&GBufferTargets>,
        Option<&ViewLighting>,
        Has<SandboxCamera>,
    )>();
    // Another camera painted renders without MSAA, and gets back what it had when it is not.
    let mut q_msaa = world.query_filtered::<
        (Entity, &Msaa, Option<&MsaaBeforePainting>, Has<Painted>),
        Without<SandboxCamera>,
    >();
    let msaa: Vec<(Entity, Msaa, Option<Msaa>, bool)> = q_msaa
        .iter(world)
        .map(|(e, m, before, painted)| (e, *m, before.map(|b| b.0), painted))
        .collect();
    for (e, now, before, painted) in msaa {
        match (painted, before) {
            (true, None) if now != Msaa::Off => {
                world
                    .entity_mut(e)
                    .insert((MsaaBeforePainting(now), Msaa::Off));
            }
            (false, Some(before)) => {
                world
                    .entity_mut(e)
                    .insert(before)
                    .remove::<MsaaBeforePainting>();
            }
            _ => {}
        }
    }
    let shadings = world.resource::<LightingShadings>();
    let cams: Vec<Cam> = q
        .iter(world)
        .map(|(e, c, t, painted, have, lit, sandbox)| {
            let new = painted.map(|p| {
                let world_from_view = t.affine();
                let (shader, registered) = shadings.shader(p.style.shading);
                if !registered {
                    warn_once!(
                        "lighting: {:?} (painted by {}) is not a registered shading ({:?}); painting Phong",
                        p.style.shading,
                        p.by,
                        shadings.names()
                    );
                }
                ViewLighting {
                    uniform: lighting_uniform(
                        &p.style,
                        world_from_view,
                        c.clip_from_view(),
                        &eye_lights(
                            world_from_view.inverse(),
                            dirs.clone(),
                            pts.clone(),
                            p.style.light_scale,
                        ),
                    ),
                    shader,
                }
            });
            let wanted = painted.is_some() || (readers && sandbox);
            (
                e,
                c.physical_target_size(),
                have.map(|t| t.size),
                lit.copied(),
                new,
                wanted,
            )
        })
        .collect();
    for (e, size, have, lit, lighting, wanted) in cams {
        match (lighting, lit) {
            (Some(new), Some(old)) if new == old => {}
            (Some(new), _) => {
                world.entity_mut(e).insert(new);
            }
            (None, Some(_)) => {
                world.entity_mut(e).remove::<ViewLighting>();
            }
            (None, None) => {}
        }
        if !wanted {
            if have.is_some() {
                world.entity_mut(e).remove::<GBufferTargets>();
            }
            continue;
        }
        let Some(size) = size.filter(|s| s.x > 0 && s.y > 0) else {
            continue;
        };
        if have == Some(size) {
            continue;
        }
        let mut images = world.resource_mut::<Assets<Image>>();
        let t = GBufferTargets {
            position: target(&mut images, size, POSITION_FORMAT),
            normal: target(&mut images, size, NORMAL_FORMAT),
            material: target(&mut images, size, MATERIAL_FORMAT),
            size,
        };
        world.entity_mut(e).insert(t);
    }
}

/// On a painted camera other than the sandbox cameras (whose MSAA the core sets from
/// `sandbox.msaa`): the MSAA it had before it was painted.
#[derive(Component, Clone, Copy, Debug)]
pub struct MsaaBeforePainting(pub Msaa);

/// The G-buffer is wanted somewhere: a reader asks, or a camera is painted (a run condition).
pub fn gbuffer_wanted(requests: Res<LightingRequests>, painted: Query<(), With<Painted>>) -> bool {
    requests.gbuffer_wanted() || !painted.is_empty()
}

/// What a mesh puts in its row.
type RowSource<'a> = (
    Option<&'a MeshMaterial3d<StandardMaterial>>,
    Option<&'a GBufferColor>,
    Option<&'a GBufferCoverage>,
    Option<&'a GBufferTextures>,
    Has<crate::sandbox::scene::Ground>,
    Has<GBufferCoverageComplement>,
);

/// A mesh's colour and extras, from its components and its `StandardMaterial` (the default
/// colour while that is not loaded).
fn row_contents(
    (std, own, coverage, textures, ground, complement): bevy::ecs::query::QueryItem<
        '_,
        '_,
        RowSource,
    >,
    materials: &Assets<StandardMaterial>,
) -> (Vec4, Vec4) {
    let c = if ground && own.is_none() {
        GROUND_COLOR
    } else if let Some(own) = own {
        Vec4::new(own.color.red, own.color.green, own.color.blue, own.specular)
    } else if let Some(m) = std.and_then(|m| materials.get(&m.0)) {
        let c = LinearRgba::from(m.base_color);
        // The book keeps one specular coefficient: smoother surfaces shine more.
        Vec4::new(
            c.red,
            c.green,
            c.blue,
            (1.0 - m.perceptual_roughness).clamp(0.0, 1.0) * 0.8 + 0.1,
        )
    } else {
        DEFAULT_COLOR
    };
    let (scale, layers) = textures.map_or((0.0, 0.0), |t| {
        (
            t.parallax_depth_scale.clamp(0.0, 1.0),
            t.parallax_layers.clamp(1, 128) as f32,
        )
    });
    let x = Vec4::new(
        coverage.map_or(1.0, |c| clean_coverage(c.0)),
        if scale.is_nan() { 0.0 } else { scale },
        layers,
        if complement { 1.0 } else { 0.0 },
    );
    (c, x)
}

/// What changed in a mesh's row sources since the last run.
type RowChanged = Or<(
    Changed<MeshMaterial3d<StandardMaterial>>,
    Changed<GBufferColor>,
    Changed<GBufferCoverage>,
    Changed<GBufferTextures>,
    Added<crate::sandbox::scene::Ground>,
    Added<GBufferCoverageComplement>,
)>;

/// Components whose removal changes a mesh's row.
type RowLosses<'w, 's> = (
    RemovedComponents<'w, 's, GBufferColor>,
    RemovedComponents<'w, 's, GBufferCoverage>,
    RemovedComponents<'w, 's, GBufferTextures>,
    RemovedComponents<'w, 's, GBufferCoverageComplement>,
    RemovedComponents<'w, 's, crate::sandbox::scene::Ground>,
);

/// Keeps the material table (only while the G-buffer is wanted): a row for every new mesh,
/// rewritten for the meshes whose sources changed (their components, or their material
/// asset), freed for the meshes that went; a mesh's row goes in the tag the core gives it, or
/// with its draws while it has a tag of someone else's ([`RowPerDraw`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn update_rows(
    mut commands: Commands,
    new: Query<
        (
            Entity,
            RowSource,
            Option<&MeshTag>,
            Has<NoAutomaticBatching>,
        ),
        (With<Mesh3d>, Without<GBufferRow>),
    >,
    changed: Query<(Entity, RowSource), (With<GBufferRow>, RowChanged)>,
    rows: Query<(Entity, RowSource), With<GBufferRow>>,
    unmeshed: Query<RowHolder, (With<GBufferRow>, Without<Mesh3d>)>,
    retagged: Query<RetaggedRow, (Changed<MeshTag>, With<GBufferRow>)>,
    untagged: Query<(&GBufferRow, &RowPerDraw, Has<GBufferTextures>), Without<MeshTag>>,
    mut gone: RemovedComponents<GBufferRow>,
    mut tags_gone: RemovedComponents<MeshTag>,
    mut lost: RowLosses,
    mut events: MessageReader<AssetEvent<StandardMaterial>>,
    materials: Res<Assets<StandardMaterial>>,
    mut table: ResMut<GBufferMaterials>,
) {
    for e in gone.read() {
        if !rows.contains(e) {
            table.release(e);
        }
    }
    for holder in &unmeshed {
        table.release(holder.0);
        give_back_row(&mut commands, holder);
    }
    for (e, source, tag, unbatched) in &new {
        let row = table.allocate(e);
        let (c, x) = row_contents(source, &materials);
        table.write(e, c, x);
        let mut entity = commands.entity(e);
        entity.insert(GBufferRow(row));
        match tag {
            Some(tag) if !is_row_tag(tag) => per_draw(&mut entity, unbatched),
            _ => {
                entity.insert(row_tag(row));
            }
        }
    }
    // Someone tagged a mesh that had the core's tag: its row goes with its draws from now on.
    for (e, tag, per, unbatched) in &retagged {
        if !is_row_tag(tag) && per.is_none() {
            per_draw(&mut commands.entity(e), unbatched);
        }
    }
    // Someone's tag went: the mesh takes the core's tag again, and its batching back.
    for e in tags_gone.read() {
        if let Ok((row, per, textured)) = untagged.get(e) {
            let mut entity = commands.entity(e);
            entity.insert(row_tag(row.0)).remove::<RowPerDraw>();
            // A textured mesh is drawn one by one anyway.
            if per.batching_off && !textured {
                entity.remove::<NoAutomaticBatching>();
            }
        }
    }
    for (e, source) in &changed {
        let (c, x) = row_contents(source, &materials);
        table.write(e, c, x);
    }
    let (a, b, c, d, g) = &mut lost;
    let lost: Vec<Entity> = a
        .read()
        .chain(b.read())
        .chain(c.read())
        .chain(d.read())
        .chain(g.read())
        .collect();
    for e in lost {
        if let Ok((e, source)) = rows.get(e) {
            let (c, x) = row_contents(source, &materials);
            table.write(e, c, x);
        }
    }
    let assets: Vec<AssetId<StandardMaterial>> = events
        .read()
        .filter_map(|event| match event {
            AssetEvent::Added { id }
            | AssetEvent::Modified { id }
            | AssetEvent::LoadedWithDependencies { id } => Some(*id),
            _ => None,
        })
        .collect();
    if !assets.is_empty() {
        for (e, source) in &rows {
            if source.0.is_some_and(|m| assets.contains(&m.0.id())) {
                let (c, x) = row_contents(source, &materials);
                table.write(e, c, x);
            }
        }
    }
    table.commit();
}

/// Nobody wants the G-buffer: the rows are taken back and the table emptied (it is not kept up
/// to date meanwhile).
pub(super) fn clear_rows(
    mut commands: Commands,
    rows: Query<RowHolder, With<GBufferRow>>,
    mut table: ResMut<GBufferMaterials>,
) {
    for holder in &rows {
        give_back_row(&mut commands, holder);
    }
    if !table.is_empty() {
        table.clear();
    }
}

/// A mesh with a row: its tag, whether its row goes with its draws, whether it is textured.
type RowHolder = (
    Entity,
    Option<&'static MeshTag>,
    Option<&'static RowPerDraw>,
    Has<GBufferTextures>,
);

/// A mesh with a row whose tag changed.
type RetaggedRow = (
    Entity,
    &'static MeshTag,
    Option<&'static RowPerDraw>,
    Has<NoAutomaticBatching>,
);

/// The mesh's row goes with its draws: drawn one by one (batching off, unless it already was).
fn per_draw(entity: &mut EntityCommands, unbatched: bool) {
    entity.insert(RowPerDraw {
        batching_off: !unbatched,
    });
    if !unbatched {
        entity.insert(NoAutomaticBatching);
    }
}

/// Takes a mesh's row back: the row, the core's tag, and what [`per_draw`] changed.
fn give_back_row(
    commands: &mut Commands,
    (e, tag, per, textured): (Entity, Option<&MeshTag>, Option<&RowPerDraw>, bool),
) {
    let mut entity = commands.entity(e);
    entity.remove::<GBufferRow>();
    if tag.is_some_and(is_row_tag) {
        entity.remove::<MeshTag>();
    }
    if let Some(per) = per {
        entity.remove::<RowPerDraw>();
        if per.batching_off && !textured {
            entity.remove::<NoAutomaticBatching>();
        }
    }
}
