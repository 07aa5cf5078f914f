//! The voxel world in the ECS: the grid and its brick entities, the background jobs that
//! generate, load, save and re-mesh it, edits and undo. A frame never waits for a job: each is
//! polled once per frame and its result applied when it is ready.

use super::edit::{self, Brush, Change, Tool};
use super::file;
use super::generate::{self, CaveSettings};
use super::grid::VoxelGrid;
use super::mesher::{self, Bricks, SurfaceMesh};
use super::{ID, VoxelParams};
use crate::sandbox::{Busy, background, toast};
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::tasks::{Task, block_on, futures_lite::future};
use std::collections::{HashMap, HashSet, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

/// World units per voxel.
pub const VOXEL_SIZE: f32 = 0.5;
pub const BRICK: u32 = 32;
/// Undo keeps at most this many strokes and this many bytes of old voxels.
pub const UNDO_STROKES: usize = 64;
pub const UNDO_BYTES: usize = 256 << 20;

/// Marks the entity whose children are the brick meshes; its transform places the grid.
#[derive(Component)]
pub struct VoxelTerrain;

/// One brick's mesh.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct VoxelBrick(pub UVec3);

/// Apply a brush at a world point (the tool's parameters from [`VoxelParams`]).
#[derive(Message, Debug, Clone, Copy)]
pub struct VoxelEdit {
    pub at: Vec3,
    pub tool: Tool,
}

/// Undo the last stroke.
#[derive(Message, Debug, Clone, Copy)]
pub struct VoxelUndo;

#[derive(Message, Debug, Clone)]
pub enum VoxelFile {
    Save(PathBuf),
    Load(PathBuf),
}

/// Generate the terrain anew from the parameters (what was edited is lost).
#[derive(Message, Debug, Clone, Copy)]
pub struct VoxelGenerate;

/// What the last jobs took, for the panel.
#[derive(Debug, Default, Clone)]
pub struct VoxelStats {
    pub generate_seconds: f32,
    pub mesh_all_seconds: f32,
    pub bricks_with_surface: usize,
    pub triangles: usize,
    /// From the first edit a re-mesh carries to its meshes in the world, milliseconds.
    pub last_edit_latency_ms: Option<f32>,
    pub last_remesh_bricks: usize,
}

struct WholeJob {
    task: Task<Result<Whole, String>>,
    progress: Arc<AtomicU32>,
    cancel: background::Cancel,
    total: u32,
    what: &'static str,
}

/// A whole new grid and the meshes of all its bricks.
struct Whole {
    grid: VoxelGrid,
    meshes: Vec<(UVec3, SurfaceMesh)>,
    generate_seconds: f32,
    mesh_seconds: f32,
    settings: Option<CaveSettings>,
    note: String,
    /// The step and gradient it was meshed with.
    step: u32,
    central: bool,
}

struct RemeshJob {
    task: Task<Result<Vec<(UVec3, SurfaceMesh)>, String>>,
    first_edit: Option<Instant>,
}

#[derive(Resource, Default)]
pub struct VoxelWorld {
    pub grid: Option<VoxelGrid>,
    pub bricks: Option<Bricks>,
    pub root: Option<Entity>,
    pub entities: HashMap<UVec3, Entity>,
    pub triangles: HashMap<UVec3, usize>,
    pub dirty: HashSet<UVec3>,
    pub undo: VecDeque<Vec<Change>>,
    /// The stroke being drawn (button held): its changes undo together.
    pub stroke: Option<Vec<Change>>,
    pub generated_with: Option<CaveSettings>,
    pub stats: VoxelStats,
    /// Ground level used to place the grid (voxels below `origin.y`).
    pub base: f32,
    /// Where the grid's centre column at ground level stands in the world (the caves scene has
    /// it at the origin; a composed scene puts it at its `caves` site). Read from the root's
    /// transform when a scene attaches it.
    pub origin: Vec3,
    /// Set by a composed scene: generations make a grid and hill fitted to a site of these half
    /// extents ([`fitted`]), whatever the panel's size and hill (which stay as they were).
    pub fit: Option<Vec2>,
    /// Meshes sample every `mesh_step`-th voxel (`voxels.lod`); 0 until first set.
    pub mesh_step: u32,
    /// Meshes by the book's central differences (`voxels.central_gradient`).
    pub central: bool,
    pending_edit: Option<Instant>,
    whole: Option<WholeJob>,
    remesh: Option<RemeshJob>,
    saving: Option<Task<Result<PathBuf, String>>>,
    material: Option<Handle<StandardMaterial>>,
}

impl VoxelWorld {
    pub fn busy(&self) -> bool {
        self.whole.is_some()
            || self.remesh.is_some()
            || self.saving.is_some()
            || !self.dirty.is_empty()
    }

    /// (done, total, what) of the whole-world job running, if one is.
    pub fn progress(&self) -> Option<(u32, u32, &'static str)> {
        self.whole
            .as_ref()
            .map(|j| (j.progress.load(Ordering::Relaxed), j.total, j.what))
    }

    /// Asks the whole-world job running (generating, loading) to stop; the world stays as it
    /// was. False when none runs.
    pub fn cancel_whole(&self) -> bool {
        self.whole.as_ref().map(|j| j.cancel.cancel()).is_some()
    }

    pub fn generating(&self) -> bool {
        self.whole.is_some()
    }

    /// Grid to world: the grid's centre column at `origin`'s x and z, the ground level at
    /// `origin.y`.
    pub fn transform(&self) -> Transform {
        let d = self
            .grid
            .as_ref()
            .map_or(UVec3::ONE, |g| g.domain)
            .as_vec3();
        Transform::from_translation(
            self.origin
                + Vec3::new(-(d.x - 1.0) / 2.0, -self.base, -(d.z - 1.0) / 2.0) * VOXEL_SIZE,
        )
        .with_scale(Vec3::splat(VOXEL_SIZE))
    }

    pub fn to_voxel(&self, p: Vec3) -> Vec3 {
        let t = self.transform();
        (p - t.translation) / VOXEL_SIZE
    }

    pub fn to_world(&self, v: Vec3) -> Vec3 {
        let t = self.transform();
        t.translation + v * VOXEL_SIZE
    }

    /// Where a world ray first meets the surface, in world coordinates, with the surface normal.
    pub fn ray_hit(&self, origin: Vec3, dir: Vec3) -> Option<(Vec3, Vec3)> {
        let g = self.grid.as_ref()?;
        let v = edit::ray_march(g, self.to_voxel(origin), dir, 0.5)?;
        Some((
            self.to_world(v),
            g.gradient(v).try_normalize().unwrap_or(Vec3::Y),
        ))
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.values().sum()
    }

    fn forget(&mut self) {
        let keep_material = self.material.take();
        *self = VoxelWorld {
            material: keep_material,
            ..default()
        };
    }

    fn push_undo(&mut self, stroke: Vec<Change>) {
        if stroke.is_empty() {
            return;
        }
        self.undo.push_back(stroke);
        let bytes =
            |u: &VecDeque<Vec<Change>>| u.iter().flatten().map(Change::bytes).sum::<usize>();
        while self.undo.len() > UNDO_STROKES
            || (self.undo.len() > 1 && bytes(&self.undo) > UNDO_BYTES)
        {
            self.undo.pop_front();
        }
    }

    /// Is a whole-world job (generating, loading) running?
    pub fn busy_with_whole(&self) -> bool {
        self.whole.is_some()
    }

    pub fn begin_stroke(&mut self) {
        self.end_stroke();
        self.stroke = Some(Vec::new());
    }

    pub fn end_stroke(&mut self) {
        if let Some(s) = self.stroke.take() {
            self.push_undo(s);
        }
    }

    /// Applies a brush at a voxel-space point; returns whether anything changed.
    pub fn apply(&mut self, centre: Vec3, brush: &Brush) -> bool {
        let (Some(grid), Some(bricks)) = (self.grid.as_mut(), self.bricks) else {
            return false;
        };
        let Some(change) = edit::apply(grid, &bricks, centre, brush, &mut self.dirty) else {
            return false;
        };
        self.pending_edit.get_or_insert_with(Instant::now);
        match self.stroke.as_mut() {
            Some(s) => s.push(change),
            None => self.push_undo(vec![change]),
        }
        true
    }

    pub fn undo_last(&mut self) -> bool {
        self.end_stroke();
        let (Some(grid), Some(bricks), Some(stroke)) =
            (self.grid.as_mut(), self.bricks, self.undo.pop_back())
        else {
            return false;
        };
        for change in stroke.iter().rev() {
            edit::revert(grid, &bricks, change, &mut self.dirty);
        }
        self.pending_edit.get_or_insert_with(Instant::now);
        true
    }
}

pub fn cave_settings(p: &VoxelParams) -> CaveSettings {
    CaveSettings {
        dims: UVec3::new(p.size_x, p.size_y, p.size_z).max(UVec3::splat(2)),
        base: p.base,
        k0: p.k0,
        sigma0: p.sigma0,
        k1: p.k1,
        sigma1: p.sigma1,
        s: p.s,
        octaves: p.octaves,
        c: p.c,
        k2: p.k2,
        s1: p.s1,
        seed: p.seed,
    }
}

/// `s` for a grid as wide as a site of `half` extents (0.5 m voxels, at most the size asked
/// for, at least a brick), with a hill that comes down near the ground at its sides.
pub fn fitted(mut s: CaveSettings, half: Vec2) -> CaveSettings {
    let side = |h: f32, most: u32| ((h * 2.0 / VOXEL_SIZE) as u32).clamp(BRICK, most.max(BRICK));
    s.dims.x = side(half.x, s.dims.x);
    s.dims.z = side(half.y, s.dims.z);
    let r = s.dims.x.min(s.dims.z) as f32 / 2.0;
    s.sigma0 = 0.7 * r;
    s.sigma1 = r;
    s.k1 = s.k1.min(12.0);
    s
}

pub fn brush(p: &VoxelParams, tool: Tool) -> Brush {
    Brush {
        tool,
        radius: p.radius,
        transition: p.transition,
        material: p.material,
        smooth_scale: p.smooth_scale,
    }
}

fn threads() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

fn start_whole(
    world: &mut VoxelWorld,
    what: &'static str,
    total: u32,
    work: impl FnOnce(Arc<AtomicU32>, background::Cancel) -> Result<Whole, String> + Send + 'static,
) {
    let progress = Arc::new(AtomicU32::new(0));
    let p = progress.clone();
    let cancel = background::Cancel::default();
    let c = cancel.clone();
    let task = background::spawn_guarded(what, move || work(p, c));
    world.whole = Some(WholeJob {
        task,
        progress,
        cancel,
        total,
        what,
    });
}

/// Starts generating from the parameters (replacing a generation in flight).
pub fn start_generation(world: &mut VoxelWorld, settings: CaveSettings) {
    let step = world.mesh_step.max(1);
    let central = world.central;
    let bricks = Bricks::new(settings.dims, BRICK)
        .with_step(step)
        .with_central(central);
    let n_bricks = bricks.count().element_product();
    start_whole(
        world,
        "generating",
        settings.dims.z + n_bricks,
        move |progress, cancel| {
            let t = Instant::now();
            let grid = generate::generate_cancellable(
                &settings,
                threads(),
                &|d| progress.store(d, Ordering::Relaxed),
                cancel.flag(),
            )
            .ok_or_else(|| background::cancelled("generating the caves"))?;
            let generate_seconds = t.elapsed().as_secs_f32();
            let t = Instant::now();
            let z = settings.dims.z;
            let meshes = mesher::mesh_all(&bricks, &grid, threads(), &|d| {
                progress.store(z + d, Ordering::Relaxed)
            });
            let note = format!(
                "generated {}x{}x{} in {generate_seconds:.2} s",
                settings.dims.x, settings.dims.y, settings.dims.z
            );
            Ok(Whole {
                grid,
                meshes,
                generate_seconds,
                mesh_seconds: t.elapsed().as_secs_f32(),
                settings: Some(settings),
                note,
                step,
                central,
            })
        },
    );
}

fn start_load(world: &mut VoxelWorld, path: PathBuf) {
    let step = world.mesh_step.max(1);
    let central = world.central;
    start_whole(world, "loading", 1, move |progress, _| {
        let grid = file::load(&path)?;
        progress.store(1, Ordering::Relaxed);
        let bricks = Bricks::new(grid.domain, BRICK)
            .with_step(step)
            .with_central(central);
        let t = Instant::now();
        let meshes = mesher::mesh_all(&bricks, &grid, threads(), &|_| {});
        let d = grid.domain;
        let note = format!("loaded {} ({}x{}x{})", path.display(), d.x, d.y, d.z);
        Ok(Whole {
            grid,
            meshes,
            generate_seconds: 0.0,
            mesh_seconds: t.elapsed().as_secs_f32(),
            settings: None,
            note,
            step,
            central,
        })
    });
}

/// Scene builders call this: the root entity for the bricks; generation starts next frame.
/// The root's translation places the grid (see [`VoxelWorld::origin`]).
pub fn attach_root(world: &mut World, root: Entity) {
    let origin = world
        .get::<Transform>(root)
        .map_or(Vec3::ZERO, |t| t.translation);
    let mut vw = world.resource_mut::<VoxelWorld>();
    vw.forget();
    vw.root = Some(root);
    vw.origin = origin;
    world.write_message(VoxelGenerate);
}

/// The terrain's top surface in the core's height fields once it is meshed, again after every
/// edit, withdrawn with the world; particles land on it.
pub(super) fn publish_surface(
    vw: Res<VoxelWorld>,
    mut fields: ResMut<crate::sandbox::HeightFields>,
    mut was_busy: Local<bool>,
    mut published: Local<bool>,
) {
    let busy = vw.busy();
    let settled = *was_busy && !busy;
    *was_busy = busy;
    let Some(grid) = vw.grid.as_ref().filter(|_| vw.root.is_some()) else {
        if std::mem::take(&mut *published) {
            fields.withdraw(ID);
        }
        return;
    };
    if !settled && *published {
        return;
    }
    if busy {
        return;
    }
    const STEP: u32 = 2;
    let (n, heights) = super::grid::top_surface(grid, STEP, 0.0);
    if n < 2 {
        return;
    }
    let t = vw.transform();
    // Column i sits at voxel i * STEP: as cells of STEP voxels whose centres are the columns,
    // the covered square starts half a cell before the first column.
    let cell = STEP as f32 * VOXEL_SIZE;
    let size = n as f32 * cell;
    let first = t.translation;
    let centre = Vec2::new(
        first.x - cell / 2.0 + size / 2.0,
        first.z - cell / 2.0 + size / 2.0,
    );
    let heights = heights
        .into_iter()
        .map(|h| h * VOXEL_SIZE + t.translation.y)
        .collect();
    fields.publish(
        ID,
        crate::sandbox::HeightField::new(n, centre, size, heights),
    );
    *published = true;
}

/// Drops the world when its root is gone (the scene changed).
pub(super) fn track_root(
    mut vw: ResMut<VoxelWorld>,
    roots: Query<(), With<VoxelTerrain>>,
    mut busy: ResMut<Busy>,
) {
    if let Some(root) = vw.root
        && roots.get(root).is_err()
    {
        vw.forget();
    }
    if vw.busy() {
        busy.0.insert(ID);
    } else {
        busy.0.remove(ID);
    }
}

pub(super) fn handle_requests(
    mut vw: ResMut<VoxelWorld>,
    params: Res<VoxelParams>,
    mut generate: MessageReader<VoxelGenerate>,
    mut edits: MessageReader<VoxelEdit>,
    mut undo: MessageReader<VoxelUndo>,
    mut files: MessageReader<VoxelFile>,
    mut toasts: ResMut<toast::Toasts>,
) {
    let step = 1 << params.lod.min(2);
    if vw.mesh_step != step || vw.central != params.central_gradient {
        vw.mesh_step = step;
        vw.central = params.central_gradient;
        follow_mesh_settings(&mut vw);
    }
    if generate.read().count() > 0 && vw.root.is_some() {
        let settings = match vw.fit {
            Some(half) => fitted(cave_settings(&params), half),
            None => cave_settings(&params),
        };
        start_generation(&mut vw, settings);
    }
    for e in edits.read() {
        if vw.whole.is_some() {
            continue;
        }
        let centre = vw.to_voxel(e.at);
        vw.apply(centre, &brush(&params, e.tool));
    }
    for _ in undo.read() {
        if !vw.undo_last() {
            toasts.push("nothing to undo");
        }
    }
    for f in files.read() {
        match f {
            VoxelFile::Save(path) => match (&vw.grid, vw.saving.is_some()) {
                (Some(g), false) => {
                    let (g, path) = (g.clone(), path.clone());
                    vw.saving = Some(background::spawn_guarded("saving", move || {
                        file::save(&path, &g).map(|_| path)
                    }));
                }
                (Some(_), true) => toasts.push("still saving the last one"),
                (None, _) => toasts.push("no voxel world to save: load the caves scene first"),
            },
            VoxelFile::Load(path) => {
                if vw.root.is_none() {
                    toasts.push("load the caves scene first");
                } else {
                    start_load(&mut vw, path.clone());
                }
            }
        }
    }
}

/// Every brick dirty when the bricks are meshed at another step than `mesh_step` or with
/// the other gradient.
fn follow_mesh_settings(vw: &mut VoxelWorld) {
    let Some(bricks) = vw.bricks else { return };
    let want = bricks
        .with_step(vw.mesh_step.max(1))
        .with_central(vw.central);
    if want != bricks {
        vw.bricks = Some(want);
        vw.dirty.extend(want.all());
    }
}

/// Starts a re-mesh of the dirty bricks when none is running.
pub(super) fn launch_remesh(mut vw: ResMut<VoxelWorld>) {
    if vw.remesh.is_some() || vw.dirty.is_empty() || vw.whole.is_some() {
        return;
    }
    let (Some(grid), Some(bricks)) = (vw.grid.as_ref(), vw.bricks) else {
        return;
    };
    let jobs: Vec<(UVec3, VoxelGrid)> = vw
        .dirty
        .iter()
        .map(|&b| (b, bricks.window(grid, b)))
        .collect();
    vw.dirty.clear();
    let first_edit = vw.pending_edit.take();
    let task = background::spawn_guarded("re-meshing", move || {
        Ok(mesher::mesh_windows(&bricks, jobs, threads()))
    });
    vw.remesh = Some(RemeshJob { task, first_edit });
}

pub(super) fn finish_jobs(
    mut commands: Commands,
    mut vw: ResMut<VoxelWorld>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut roots: Query<&mut Transform, With<VoxelTerrain>>,
    mut toasts: ResMut<toast::Toasts>,
) {
    if vw.material.is_none() {
        vw.material = Some(materials.add(StandardMaterial {
            base_color: Color::WHITE,
            perceptual_roughness: 0.92,
            ..default()
        }));
    }
    if let Some(task) = vw.saving.as_mut()
        && let Some(r) = block_on(future::poll_once(task))
    {
        vw.saving = None;
        match r {
            Ok(p) => toasts.push(format!("saved {}", p.display())),
            Err(e) => toasts.push(e),
        }
    }
    if let Some(job) = vw.whole.as_mut()
        && let Some(result) = block_on(future::poll_once(&mut job.task))
    {
        vw.whole = None;
        match result {
            Err(e) => {
                warn!("{e}");
                toasts.push(format!("{e} (the world is unchanged)"));
            }
            Ok(whole) => {
                for (_, e) in vw.entities.drain() {
                    commands.entity(e).try_despawn();
                }
                vw.triangles.clear();
                vw.dirty.clear();
                vw.undo.clear();
                vw.stroke = None;
                vw.remesh = None;
                vw.pending_edit = None;
                if let Some(s) = &whole.settings {
                    vw.base = s.base;
                }
                let bricks = Bricks::new(whole.grid.domain, BRICK)
                    .with_step(whole.step)
                    .with_central(whole.central);
                vw.bricks = Some(bricks);
                vw.grid = Some(whole.grid);
                vw.generated_with = whole.settings;
                vw.stats.generate_seconds = whole.generate_seconds;
                vw.stats.mesh_all_seconds = whole.mesh_seconds;
                if let Some(root) = vw.root
                    && let Ok(mut t) = roots.get_mut(root)
                {
                    *t = vw.transform();
                }
                place_meshes(&mut commands, &mut vw, &mut meshes, whole.meshes);
                // `voxels.lod` or the gradient changed while it was meshed: mesh it again.
                follow_mesh_settings(&mut vw);
                let note = format!(
                    "{}; {} bricks with surface, {} triangles, meshed in {:.2} s",
                    whole.note,
                    vw.stats.bricks_with_surface,
                    vw.stats.triangles,
                    whole.mesh_seconds
                );
                info!("{note}");
                toasts.push(note);
            }
        }
    }
    if let Some(job) = vw.remesh.as_mut()
        && let Some(result) = block_on(future::poll_once(&mut job.task))
    {
        let first_edit = job.first_edit;
        vw.remesh = None;
        let result = match result {
            Ok(r) => r,
            Err(e) => {
                warn!("{e}");
                toasts.push(e);
                return;
            }
        };
        vw.stats.last_remesh_bricks = result.len();
        place_meshes(&mut commands, &mut vw, &mut meshes, result);
        if let Some(t) = first_edit {
            vw.stats.last_edit_latency_ms = Some(t.elapsed().as_secs_f32() * 1000.0);
        }
    }
}

/// Puts brick meshes into the world: new entities under the root, replaced meshes, and
/// bricks left without surface despawned.
fn place_meshes(
    commands: &mut Commands,
    vw: &mut VoxelWorld,
    meshes: &mut Assets<Mesh>,
    result: Vec<(UVec3, SurfaceMesh)>,
) {
    let (Some(root), Some(domain)) = (vw.root, vw.grid.as_ref().map(|g| g.domain)) else {
        return;
    };
    let material = vw.material.clone().expect("made first");
    let base = vw.base;
    for (b, m) in result {
        if m.is_empty() {
            if let Some(e) = vw.entities.remove(&b) {
                commands.entity(e).try_despawn();
            }
            vw.triangles.remove(&b);
            continue;
        }
        vw.triangles.insert(b, m.triangle_count());
        let handle = meshes.add(brick_mesh(&m, domain, base));
        match vw.entities.get(&b) {
            Some(&e) => {
                commands.entity(e).insert(Mesh3d(handle));
            }
            None => {
                let e = commands
                    .spawn((
                        Mesh3d(handle),
                        MeshMaterial3d(material.clone()),
                        VoxelBrick(b),
                        Transform::IDENTITY,
                        ChildOf(root),
                        Name::new(format!("brick {b}")),
                    ))
                    .id();
                vw.entities.insert(b, e);
            }
        }
    }
    vw.stats.bricks_with_surface = vw.entities.len();
    vw.stats.triangles = vw.triangle_count();
}

/// A brick's render mesh: the surface with colours from its normal and height (grass on
/// the flats, rock on the slopes and cave walls, snow on the peaks, strata on the cut faces).
pub fn brick_mesh(m: &SurfaceMesh, domain: UVec3, base: f32) -> Mesh {
    let colors: Vec<[f32; 4]> = m
        .positions
        .iter()
        .zip(&m.normals)
        .map(|(p, n)| surface_color(Vec3::from(*p), Vec3::from(*n), domain, base))
        .collect();
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals.clone())
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, colors)
    .with_inserted_indices(Indices::U32(m.indices.clone()))
}

pub fn surface_color(p: Vec3, n: Vec3, domain: UVec3, base: f32) -> [f32; 4] {
    let lin = |c: [f32; 3]| Color::srgb(c[0], c[1], c[2]).to_linear();
    let top = domain.as_vec3() - Vec3::splat(0.5);
    let on_cut = (0..3).any(|k| p[k] <= -0.5 || p[k] >= top[k]) && p.y > -0.5;
    if on_cut {
        // Layers of soil and rock, darker with depth.
        let band = ((p.y * 0.9).sin() * 0.5 + 0.5) * 0.12;
        let depth = (1.0 - (p.y / top.y.max(1.0))).clamp(0.0, 1.0) * 0.15;
        return lin([
            0.50 + band - depth,
            0.38 + band - depth,
            0.27 + band * 0.5 - depth,
        ])
        .to_f32_array();
    }
    let rock = lin([0.47, 0.44, 0.40]);
    let cave = lin([0.32, 0.29, 0.27]);
    let grass = lin([0.30, 0.50, 0.19]);
    let snow = lin([0.93, 0.94, 0.97]);
    let flat = ((n.y - 0.55) / 0.3).clamp(0.0, 1.0);
    let mut c = rock.mix(&grass, flat);
    if n.y < -0.2 {
        c = rock.mix(&cave, ((-n.y - 0.2) / 0.5).clamp(0.0, 1.0));
    }
    let high = ((p.y - base - 0.62 * (top.y - base)) / 4.0).clamp(0.0, 1.0) * flat;
    c = c.mix(&snow, high);
    c.to_f32_array()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fitted_grid_is_as_wide_as_its_site_and_never_wider_than_asked() {
        let asked = CaveSettings::default();
        let s = fitted(asked.clone(), Vec2::new(36.0, 20.0));
        assert_eq!(s.dims, UVec3::new(144, asked.dims.y, 80));
        // The hill's widths follow the narrower side; its height and the caves stay.
        assert!((s.sigma0 - 28.0).abs() < 1e-4 && (s.sigma1 - 40.0).abs() < 1e-4);
        assert_eq!((s.k0, s.k2, s.seed), (asked.k0, asked.k2, asked.seed));
        let small = fitted(asked.clone(), Vec2::splat(1.0));
        assert_eq!((small.dims.x, small.dims.z), (BRICK, BRICK));
        let mut narrow = asked;
        narrow.dims.x = 100;
        assert_eq!(fitted(narrow, Vec2::splat(400.0)).dims.x, 100);
    }

    /// A `MinimalPlugins` app that finishes the world's jobs, its world holding a small grid
    /// (returned too) for a job to leave untouched.
    fn jobs_app() -> (App, VoxelGrid) {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins)
            .init_resource::<Assets<Mesh>>()
            .init_resource::<Assets<StandardMaterial>>()
            .init_resource::<toast::Toasts>()
            .init_resource::<VoxelWorld>()
            .add_systems(Update, finish_jobs);
        let before = VoxelGrid::filled(UVec3::splat(4), 1.0);
        app.world_mut().resource_mut::<VoxelWorld>().grid = Some(before.clone());
        (app, before)
    }

    /// Steps until the whole-world job is over (at most 500 frames of 5 ms).
    fn wait_for_whole(app: &mut App) {
        for _ in 0..500 {
            app.update();
            if app.world().resource::<VoxelWorld>().whole.is_none() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    /// A job that panics on the task pool (a mesher bug, say) comes back as a toast naming it,
    /// and the world it would have replaced is untouched.
    #[test]
    fn a_panicking_job_is_a_toast_and_the_world_stays() {
        let (mut app, before) = jobs_app();
        {
            let mut vw = app.world_mut().resource_mut::<VoxelWorld>();
            start_whole(&mut vw, "loading", 1, |_, _| {
                panic!("index 99 out of range")
            });
        }
        wait_for_whole(&mut app);
        let vw = app.world().resource::<VoxelWorld>();
        assert!(vw.whole.is_none(), "the job never finished");
        assert_eq!(vw.grid.as_ref().map(|g| g.domain), Some(before.domain));
        let toasts = &app.world().resource::<toast::Toasts>().items;
        assert!(
            toasts
                .iter()
                .any(|(t, _)| t.contains("loading failed") && t.contains("index 99")),
            "{toasts:?}"
        );
    }

    #[test]
    fn a_cancelled_generation_is_a_toast_and_the_world_stays() {
        let (mut app, before) = jobs_app();
        {
            let mut vw = app.world_mut().resource_mut::<VoxelWorld>();
            start_generation(&mut vw, CaveSettings::default());
            assert!(vw.cancel_whole());
        }
        wait_for_whole(&mut app);
        let vw = app.world().resource::<VoxelWorld>();
        assert!(vw.whole.is_none(), "the job never finished");
        assert!(!vw.cancel_whole(), "nothing left to cancel");
        assert_eq!(vw.grid.as_ref().map(|g| g.domain), Some(before.domain));
        let toasts = &app.world().resource::<toast::Toasts>().items;
        assert!(
            toasts
                .iter()
                .any(|(t, _)| t.contains("generating the caves cancelled")),
            "{toasts:?}"
        );
    }
}
