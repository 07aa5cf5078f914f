//! The terrain LoD in the world (scene `terrain_lod`): the field and its quadtree made in the
//! background (progress and Cancel in the panel), then each frame the chunks the eye needs
//! chosen by [`chunked::select`], meshed on the task pool as they are first wanted (a node is
//! split only once its four children are meshed, so nothing is ever missing), shown, and the
//! ones not chosen hidden.

use super::chunked::{self, ChunkMesh, Eye, Field, NodeId, Tree};
use super::panel::small;
use super::params::{DetailParams, LodView};
use super::terrain_field;
use crate::sandbox::SceneCtx;
use crate::sandbox::background::{self, Cancel};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::GBufferColor;
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::tasks::{Task, block_on, futures_lite::future};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

pub const CHUNK_SHADER: &str = "shaders://detail/chunk.wgsl";
/// The field's noise seed.
pub const SEED: u32 = 7;
/// Quads along a chunk's side.
pub const CHUNK: u32 = 32;
/// Chunks meshed at once at most.
const MESHING_AT_ONCE: usize = 48;
/// Chunks kept meshed at most; past it the longest unused go.
const KEEP: usize = 3000;

#[derive(ShaderType, Clone, Copy, Debug, Default, Reflect, PartialEq)]
pub struct ChunkUniform {
    /// Towards the sun (xyz); 1 in w for the levels view.
    pub light: Vec4,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct ChunkMaterial {
    #[uniform(0)]
    pub settings: ChunkUniform,
}

impl Material for ChunkMaterial {
    fn fragment_shader() -> bevy::shader::ShaderRef {
        CHUNK_SHADER.into()
    }
}

/// The scene's root: while one exists the terrain LoD runs.
#[derive(Component)]
pub struct TerrainLodRoot;

/// The coarse preview shown while the field is being made (hidden once it is there).
#[derive(Component)]
pub struct Placeholder;

/// A meshed chunk.
#[derive(Component, Clone, Copy, Debug)]
pub struct TerrainChunk(pub NodeId);

/// The `Busy` id while the field is made and the chunks the view wants are meshed (headless
/// captures and the soak's warm-up wait for it, so they show the field, not the preview).
pub const BUSY: &str = "terrain_lod";

/// The field and tree being made, on a thread of their own: seconds of work on every core that
/// must not hold up the task pools (Bevy compiles pipelines on them). Dropped unfinished (the
/// scene left, the app closed), it cancels the work and waits the moment the thread takes to
/// see that, so nothing goes on computing for an app that is gone.
pub struct GenerationJob {
    /// `None` once joined.
    pub thread: Option<std::thread::JoinHandle<Result<(Field, Tree), String>>>,
    pub rows: Arc<AtomicU32>,
    pub total: u32,
    pub cancel: Cancel,
    pub started: std::time::Instant,
}

impl GenerationJob {
    fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }
}

impl Drop for GenerationJob {
    fn drop(&mut self) {
        if let Some(t) = self.thread.take() {
            self.cancel.cancel();
            let _ = t.join();
        }
    }
}

pub struct Chunk {
    pub entity: Option<Entity>,
    pub triangles: u32,
    pub last_used: u64,
}

/// What the terrain LoD drew this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TerrainStats {
    pub chunks: u32,
    pub triangles: u64,
    pub full_triangles: u64,
    pub finest_level: u8,
    pub coarsest_level: u8,
    pub meshing: u32,
    pub meshed: u32,
    /// The largest projected error of a drawn chunk, pixels.
    pub worst_pixels: f32,
}

#[derive(Resource, Default)]
pub struct TerrainLod {
    /// What the field was made from (k, height).
    pub key: Option<(u32, u32)>,
    pub job: Option<GenerationJob>,
    pub field: Option<Arc<Field>>,
    pub tree: Option<Arc<Tree>>,
    /// Seconds the last field and tree took.
    pub made_in: Option<f32>,
    pub chunks: HashMap<NodeId, Chunk>,
    pub meshing: HashMap<NodeId, Task<ChunkMesh>>,
    /// The skirts the meshes were made with.
    pub skirts: bool,
    pub drawn: Vec<NodeId>,
    pub stats: TerrainStats,
    pub frame: u64,
    pub material: Option<Handle<ChunkMaterial>>,
    /// Chunks the view wants are still being meshed (or not yet started).
    pub pending: bool,
}

impl TerrainLod {
    fn forget_chunks(&mut self, commands: &mut Commands) {
        for (_, c) in self.chunks.drain() {
            if let Some(e) = c.entity {
                commands.entity(e).despawn();
            }
        }
        self.meshing.clear();
        self.drawn.clear();
    }
}

pub(super) fn build_terrain_scene(ctx: &mut SceneCtx) {
    ctx.sun(9000.0);
    // Busy from the start: the field's job begins on the next update.
    ctx.world
        .resource_mut::<crate::sandbox::Busy>()
        .0
        .insert(BUSY);
    ctx.spawn((
        TerrainLodRoot,
        Transform::default(),
        Name::new("terrain LoD"),
    ));
    // While the field is made: a coarse copy of it (129 x 129 samples, made now).
    let p = ctx.world.resource::<DetailParams>().clone();
    let preview = terrain_field::preview(p.terrain_k, p.terrain_height, SEED);
    let has_render = ctx.world.get_resource::<Assets<ChunkMaterial>>().is_some()
        && ctx.world.get_resource::<Assets<Mesh>>().is_some();
    if let Some(tree) = chunked::build(&preview, 128, |_| true).filter(|_| has_render) {
        let range = tree.ranges[0][0];
        let mesh = ctx.mesh(to_mesh(&chunked::chunk_mesh(
            &preview,
            &tree,
            NodeId::ROOT,
            0.0,
            range,
        )));
        let material = ctx
            .world
            .resource_mut::<Assets<ChunkMaterial>>()
            .add(ChunkMaterial {
                settings: ChunkUniform {
                    light: Vec4::new(0.4, 1.0, 0.3, 0.0),
                },
            });
        ctx.world.resource_mut::<TerrainLod>().material = Some(material.clone());
        ctx.spawn((
            Placeholder,
            Mesh3d(mesh),
            MeshMaterial3d(material),
            Transform::default(),
            crate::sandbox::HiddenBy::default(),
            Name::new("terrain preview"),
        ));
    }
    let far = 12_000.0;
    let mut cameras = ctx
        .world
        .query_filtered::<&mut Projection, With<SandboxCamera>>();
    for mut p in cameras.iter_mut(ctx.world) {
        if let Projection::Perspective(pp) = &mut *p
            && pp.far < far
        {
            pp.far = far;
        }
    }
    ctx.set_view(view_low());
}

/// Low over the field, looking across it to the horizon.
pub fn view_low() -> crate::sandbox::camera::View {
    crate::sandbox::camera::View {
        focus: Vec3::new(0.0, 260.0, -400.0),
        yaw: 0.3,
        pitch: 0.12,
        distance: 500.0,
    }
}

/// High above, the whole field in view.
pub fn view_high() -> crate::sandbox::camera::View {
    crate::sandbox::camera::View {
        focus: Vec3::new(0.0, 100.0, 0.0),
        yaw: 0.3,
        pitch: 0.9,
        distance: 3600.0,
    }
}

/// Starts making the field and tree when the scene is up and their settings changed; takes
/// the result when it is done.
pub(super) fn generate(
    mut lod: ResMut<TerrainLod>,
    params: Res<DetailParams>,
    roots: Query<(), With<TerrainLodRoot>>,
    mut placeholders: Query<&mut crate::sandbox::HiddenBy, With<Placeholder>>,
    mut commands: Commands,
    mut toasts: ResMut<crate::sandbox::toast::Toasts>,
) {
    if roots.is_empty() {
        if lod.field.is_some() || lod.job.is_some() || !lod.chunks.is_empty() {
            if let Some(j) = lod.job.take() {
                j.cancel.cancel();
            }
            lod.forget_chunks(&mut commands);
            lod.field = None;
            lod.tree = None;
            lod.key = None;
        }
        return;
    }
    let ready = lod.field.is_some();
    for mut v in &mut placeholders {
        crate::sandbox::set_hidden(&mut v, super::ID, ready);
    }
    if let Some(mut job) = lod.job.take() {
        if !job.is_finished() {
            lod.job = Some(job);
            return;
        }
        let secs = job.started.elapsed().as_secs_f32();
        let failed = |why: String| {
            format!(
                "the terrain LoD's field failed: an internal error ({why}); nothing was changed"
            )
        };
        let result = match job.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(p)) => Err(failed(background::panic_message(p.as_ref()))),
            None => Err(failed("the work was already taken".into())),
        };
        match result {
            Ok((field, tree)) => {
                lod.forget_chunks(&mut commands);
                lod.field = Some(Arc::new(field));
                lod.tree = Some(Arc::new(tree));
                lod.made_in = Some(secs);
            }
            Err(e) => toasts.push(e),
        }
        return;
    }
    let key = (
        params.terrain_k.clamp(10, 13),
        params.terrain_height.clamp(1.0, 5000.0) as u32,
    );
    if lod.key == Some(key) {
        return;
    }
    lod.key = Some(key);
    let rows = Arc::new(AtomicU32::new(0));
    let cancel = Cancel::default();
    let (r, c) = (rows.clone(), cancel.clone());
    let n = (1u32 << key.0) + 1;
    lod.job = Some(GenerationJob {
        thread: Some(std::thread::spawn(move || {
            background::guarded_result("the terrain LoD's field", || {
                let field = terrain_field::generate(key.0, key.1 as f32, SEED, &r, c.flag())
                    .ok_or_else(|| background::cancelled("the terrain LoD's field"))?;
                // The tree's error pass counts as a second half of rows.
                let total = field.n;
                let tree = chunked::build(&field, CHUNK, |f| {
                    r.store(total + (f * total as f32) as u32, Ordering::Relaxed);
                    !c.is_cancelled()
                })
                .ok_or_else(|| background::cancelled("the terrain LoD's field"))?;
                Ok((field, tree))
            })
        })),
        rows,
        total: 2 * n,
        cancel,
        started: std::time::Instant::now(),
    });
}

/// Keeps [`BUSY`] while the scene is up with its chapter on and the field is being made or the
/// chunks the view wants are being meshed. Not in the chapter's set: switched off mid-work, the
/// chapter stops being busy.
pub(super) fn mark_busy(
    lod: Res<TerrainLod>,
    registry: Res<crate::sandbox::Registry>,
    roots: Query<(), With<TerrainLodRoot>>,
    mut busy: ResMut<crate::sandbox::Busy>,
) {
    let working = registry.is_enabled(super::ID)
        && !roots.is_empty()
        && (lod.job.is_some() || (lod.field.is_some() && lod.pending));
    if working != busy.0.contains(BUSY) {
        if working {
            busy.0.insert(BUSY);
        } else {
            busy.0.remove(BUSY);
        }
    }
}

/// The chunk's mesh as a Bevy mesh: uv 0 is (level, height 0..1), uv 1 the grid coordinate.
pub fn to_mesh(m: &ChunkMesh) -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, m.uvs.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_1, m.grid.clone())
    .with_inserted_indices(Indices::U32(m.indices.clone()))
}

/// Each frame: choose the chunks, mesh the wanted ones in the background, show the chosen.
#[allow(clippy::too_many_arguments)]
pub(super) fn refine(
    mut lod: ResMut<TerrainLod>,
    params: Res<DetailParams>,
    cameras: Query<(&GlobalTransform, &Camera, &Projection), With<SandboxCamera>>,
    mut visibility: Query<&mut crate::sandbox::HiddenBy, With<TerrainChunk>>,
    mut meshes: Option<ResMut<Assets<Mesh>>>,
    mut materials: Option<ResMut<Assets<ChunkMaterial>>>,
    suns: Query<&GlobalTransform, With<crate::sandbox::scene::Sun>>,
    mut commands: Commands,
) {
    let (Some(field), Some(tree)) = (lod.field.clone(), lod.tree.clone()) else {
        return;
    };
    lod.frame += 1;
    let frame = lod.frame;
    if lod.skirts != params.skirts {
        lod.forget_chunks(&mut commands);
        lod.skirts = params.skirts;
    }
    // The material: made once, its light and view kept up to date.
    if let Some(materials) = materials.as_mut() {
        let towards = suns
            .iter()
            .next()
            .map_or(Vec3::new(0.4, 1.0, 0.3), |t| -t.forward().as_vec3());
        let want = ChunkUniform {
            light: towards.extend(if params.lod_view == LodView::Levels {
                1.0
            } else {
                0.0
            }),
        };
        match lod.material.clone() {
            None => {
                lod.material = Some(materials.add(ChunkMaterial { settings: want }));
            }
            Some(h) => {
                if materials.get(&h).is_some_and(|m| m.settings != want)
                    && let Some(mut m) = materials.get_mut(&h)
                {
                    m.settings = want;
                }
            }
        }
    }
    // Finished meshes become (hidden) chunks.
    let finished: Vec<(NodeId, ChunkMesh)> = lod
        .meshing
        .iter_mut()
        .filter_map(|(id, t)| block_on(future::poll_once(t)).map(|m| (*id, m)))
        .collect();
    for (id, m) in finished {
        lod.meshing.remove(&id);
        let entity = meshes.as_mut().map(|meshes| {
            let mut e = commands.spawn((
                TerrainChunk(id),
                Mesh3d(meshes.add(to_mesh(&m))),
                Transform::default(),
                crate::sandbox::OwnedBy(super::ID),
                crate::sandbox::HiddenBy::chapter(super::ID),
                GBufferColor {
                    color: LinearRgba::rgb(0.35, 0.42, 0.25),
                    specular: 0.05,
                },
                Name::new(format!("chunk {}:{},{}", id.level, id.x, id.y)),
            ));
            if let Some(material) = &lod.material {
                e.insert(MeshMaterial3d(material.clone()));
            }
            e.id()
        });
        lod.chunks.insert(
            id,
            Chunk {
                entity,
                triangles: m.surface_triangles,
                last_used: frame,
            },
        );
    }
    let Some((t, camera, projection)) = cameras.iter().next() else {
        // No eye, nothing to wait for.
        lod.pending = false;
        return;
    };
    let fov = match projection {
        Projection::Perspective(p) => p.fov,
        _ => 0.8,
    };
    let height = camera
        .physical_viewport_size()
        .map_or(720.0, |s| s.y.max(1) as f32);
    let eye = Eye::new(t.translation(), fov, height);
    let mut wanted = Vec::new();
    let chunks = &lod.chunks;
    let drawn = chunked::select(
        &tree,
        &field,
        &eye,
        params.pixel_error,
        &|id| chunks.contains_key(&id),
        &mut wanted,
    );
    lod.pending = !wanted.is_empty() || !lod.meshing.is_empty();
    // Mesh what is wanted, nearest levels first, a few at a time.
    wanted.sort_by_key(|id| id.level);
    let skirts = params.skirts;
    let range = tree
        .ranges
        .first()
        .and_then(|r| r.first())
        .copied()
        .unwrap_or((0.0, 1.0));
    for id in wanted {
        if lod.meshing.len() >= MESHING_AT_ONCE {
            break;
        }
        if lod.meshing.contains_key(&id) {
            continue;
        }
        let (f, tr) = (field.clone(), tree.clone());
        let task =
            bevy::tasks::AsyncComputeTaskPool::get_or_init(Default::default).spawn(async move {
                let skirt = if skirts {
                    chunked::skirt_depth(&tr, &f, id)
                } else {
                    0.0
                };
                let mut m = chunked::chunk_mesh(&f, &tr, id, skirt, range);
                if !skirts {
                    m.indices.truncate(m.surface_triangles as usize * 3);
                }
                m
            });
        lod.meshing.insert(id, task);
    }
    // Show the chosen, hide the rest.
    let mut stats = TerrainStats {
        full_triangles: chunked::full_triangles(&field),
        finest_level: 0,
        coarsest_level: u8::MAX,
        meshing: lod.meshing.len() as u32,
        meshed: lod.chunks.len() as u32,
        ..default()
    };
    let chosen: std::collections::HashSet<NodeId> = drawn.iter().copied().collect();
    for (id, c) in lod.chunks.iter_mut() {
        let show = chosen.contains(id);
        if show {
            c.last_used = frame;
            stats.chunks += 1;
            stats.triangles += c.triangles as u64;
            stats.finest_level = stats.finest_level.max(id.level);
            stats.coarsest_level = stats.coarsest_level.min(id.level);
            stats.worst_pixels = stats.worst_pixels.max(eye.projected(&tree, &field, *id));
        }
        if let Some(mut v) = c.entity.and_then(|e| visibility.get_mut(e).ok()) {
            crate::sandbox::set_hidden(&mut v, super::ID, !show);
        }
    }
    if stats.coarsest_level == u8::MAX {
        stats.coarsest_level = 0;
    }
    // Keep memory bounded: the chunks unused longest go.
    if lod.chunks.len() > KEEP {
        let mut old: Vec<(u64, NodeId)> = lod
            .chunks
            .iter()
            .filter(|(id, _)| !chosen.contains(id) && id.level > 0)
            .map(|(id, c)| (c.last_used, *id))
            .collect();
        old.sort();
        for (_, id) in old.into_iter().take(lod.chunks.len() - KEEP) {
            if let Some(c) = lod.chunks.remove(&id)
                && let Some(e) = c.entity
            {
                commands.entity(e).despawn();
            }
        }
    }
    lod.drawn = drawn;
    lod.stats = stats;
}

/// The panel's lines: the progress of the field, then what is drawn.
pub fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let lod = world.resource::<TerrainLod>();
    if let Some(job) = &lod.job {
        let done = job.rows.load(Ordering::Relaxed) as f32 / job.total.max(1) as f32;
        let cancel = job.cancel.clone();
        ui.horizontal(|ui| {
            ui.add(
                bevy_egui::egui::ProgressBar::new(done.clamp(0.0, 1.0))
                    .desired_width(150.0)
                    .text("field and quadtree ..."),
            );
            if ui
                .button("Cancel")
                .on_hover_text("stop making the field; nothing is changed")
                .clicked()
            {
                cancel.cancel();
            }
        });
        return;
    }
    let Some(field) = &lod.field else {
        return;
    };
    let s = lod.stats;
    small(
        ui,
        format!(
            "terrain {}x{} samples{}",
            field.n,
            field.n,
            lod.made_in
                .map_or(String::new(), |t| format!(", made in {t:.1} s"))
        ),
    );
    small(
        ui,
        format!(
            "chunks drawn {} (levels {} to {}), triangles {} of {} at full resolution ({:.2}%)",
            s.chunks,
            s.coarsest_level,
            s.finest_level,
            s.triangles,
            s.full_triangles,
            100.0 * s.triangles as f64 / s.full_triangles.max(1) as f64
        ),
    );
    small(
        ui,
        format!(
            "worst projected error {:.2} px; meshed {}, meshing {}",
            s.worst_pixels, s.meshed, s.meshing
        ),
    );
}
