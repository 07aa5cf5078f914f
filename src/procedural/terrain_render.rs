//! The terrain in the world: generated in the background (all cores, progress in the panel) and
//! coloured by `shaders/procedural/terrain.wgsl`, the book's procedural colouring on top of
//! Bevy's lit `StandardMaterial`.

use super::noise::WaveNoise;
use super::terrain::{self, HeightField, TerrainSettings};
use super::{ID, ProceduralParams};
use crate::sandbox::toast::Toasts;
use crate::sandbox::{Busy, SceneCtx, background, camera::View};
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::pbr::{ExtendedMaterial, MaterialExtension};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::shader::ShaderRef;
use bevy::tasks::{Task, block_on, futures_lite::future};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

pub const SHADER: &str = "shaders://procedural/terrain.wgsl";
/// Waves of the colour noise, mirrored by `TerrainColoring::waves` in the shader.
pub const COLOR_WAVES: usize = 16;

#[derive(Clone, Copy, Debug, ShaderType, Reflect)]
pub struct TerrainColoring {
    /// Frequency (xyz, z = 0) and phase (w) of each wave of the colour noise: the same
    /// `WaveNoise` the Rust side uses (`WaveNoise::packed`).
    pub waves: [Vec4; COLOR_WAVES],
    /// Amplitude of the noise added to the height before the colour lookup.
    pub height_noise: f32,
    /// Height of the terrain (colour bands are fractions of it).
    pub height: f32,
    pub _pad: Vec2,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct TerrainExtension {
    #[uniform(100)]
    pub coloring: TerrainColoring,
}

impl MaterialExtension for TerrainExtension {
    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }
    fn deferred_fragment_shader() -> ShaderRef {
        SHADER.into()
    }
}

pub type TerrainMaterial = ExtendedMaterial<StandardMaterial, TerrainExtension>;

pub fn coloring(p: &ProceduralParams) -> TerrainColoring {
    let waves = WaveNoise::new(p.seed.wrapping_add(7), COLOR_WAVES, 0.5, 2).packed();
    TerrainColoring {
        waves,
        height_noise: p.color_noise,
        height: p.terrain_height,
        _pad: Vec2::ZERO,
    }
}

/// Marks the terrain entity.
#[derive(Component)]
pub struct Terrain;

/// The heights of the terrain in the world, for anything that lands on it (particles).
#[derive(Resource, Default, Clone)]
pub struct TerrainHeights(pub Option<Arc<HeightField>>);

/// The generation running in the background, and what was last generated.
#[derive(Resource, Default)]
pub struct TerrainJob {
    task: Option<(Task<Result<HeightField, String>>, TerrainSettings)>,
    pub progress: Arc<AtomicU32>,
    pub total: u32,
    pub last: Option<TerrainSettings>,
    /// The sites (and the terrain's place) the last generation was shaped for.
    last_shape: Option<(crate::sandbox::placement::Sites, Vec2)>,
    /// Time the last generation took, seconds.
    pub last_seconds: f32,
    started: Option<std::time::Instant>,
    /// The running generation's cancel switch (the panel's Cancel).
    pub cancel: background::Cancel,
    /// Why the last generation gave no terrain (cancelled, failed), if it did not.
    pub last_error: Option<String>,
}

impl TerrainJob {
    pub fn running(&self) -> bool {
        self.task.is_some()
    }
}

pub struct TerrainPlugin;

impl Plugin for TerrainPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<TerrainJob>()
            .init_resource::<TerrainHeights>()
            .add_systems(
                Update,
                (
                    start_generation,
                    finish_generation,
                    update_coloring,
                    publish_heights,
                )
                    .chain()
                    .after(crate::sandbox::SandboxSystems::Requests)
                    .in_set(crate::sandbox::ChapterSystems(ID)),
            );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins((
                MaterialPlugin::<TerrainMaterial>::default(),
                MaterialPlugin::<super::wood::WoodMaterial>::default(),
            ));
        }
    }
}

pub fn heightfield_mesh(field: &HeightField) -> Mesh {
    let (p, n, i) = terrain::mesh(field);
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, p)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, n)
    .with_inserted_indices(Indices::U32(i))
}

pub fn build_terrain_scene(ctx: &mut SceneCtx) {
    spawn_terrain(ctx, Vec3::ZERO);
    ctx.sun(9000.0);
    ctx.set_view(View {
        focus: Vec3::new(0.0, 5.0, 0.0),
        yaw: 0.6,
        pitch: 0.55,
        distance: 150.0,
    });
}

/// The composed scenes' terrain, centred on the site, its ground pressed to the level of every
/// site that asks (the core's placement service).
pub fn build_terrain_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    spawn_terrain(ctx, site.centre);
}

/// The terrain entity at `at`: flat until the background job delivers the heights.
fn spawn_terrain(ctx: &mut SceneCtx, at: Vec3) {
    let place = Transform::from_translation(at);
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    // A flat placeholder until the background job delivers the heights.
    let flat = HeightField {
        resolution: 2,
        extent: 200.0,
        heights: vec![0.0; 4],
    };
    let mesh = ctx.mesh(heightfield_mesh(&flat));
    let base = StandardMaterial {
        base_color: Color::WHITE,
        perceptual_roughness: 0.95,
        ..default()
    };
    if let Some(mut mats) = ctx.world.get_resource_mut::<Assets<TerrainMaterial>>() {
        let m = mats.add(ExtendedMaterial {
            base,
            extension: TerrainExtension {
                coloring: coloring(&p),
            },
        });
        ctx.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(m),
            place,
            Terrain,
            Name::new("terrain"),
        ));
    } else {
        let m = ctx.material(StandardMaterial {
            base_color: Color::srgb(0.3, 0.5, 0.25),
            ..base
        });
        ctx.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(m),
            place,
            Terrain,
            Name::new("terrain"),
        ));
    }
    // Regenerate for the new terrain entity.
    ctx.world.resource_mut::<TerrainJob>().last = None;
}

fn start_generation(
    params: Res<ProceduralParams>,
    mut job: ResMut<TerrainJob>,
    terrains: Query<&Transform, With<Terrain>>,
    sites: Res<crate::sandbox::placement::Sites>,
    mut busy: ResMut<Busy>,
) {
    let Some(place) = terrains.iter().next().map(|t| t.translation.xz()) else {
        return;
    };
    if job.running() {
        return;
    }
    let settings = params.terrain_settings();
    let shape = (sites.clone(), place);
    if job.last.as_ref() == Some(&settings) && job.last_shape.as_ref() == Some(&shape) {
        return;
    }
    job.last_shape = Some(shape);
    let progress = Arc::new(AtomicU32::new(0));
    job.progress = progress.clone();
    job.total = settings.resolution;
    job.started = Some(std::time::Instant::now());
    let s = settings.clone();
    let sites = sites.clone();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let cancel = background::Cancel::default();
    job.cancel = cancel.clone();
    let task = background::spawn_guarded("generating the terrain", move || {
        terrain::generate_cancellable(
            &s,
            threads,
            &|d, _| progress.store(d, Ordering::Relaxed),
            cancel.flag(),
        )
        .map(|f| shaped(f, &sites, place))
        .ok_or_else(|| background::cancelled("generating the terrain"))
    });
    job.task = Some((task, settings));
    busy.0.insert(ID);
}

/// The generated heights pressed to the sites' levels (the terrain's centre at `place`).
fn shaped(
    mut field: HeightField,
    sites: &crate::sandbox::placement::Sites,
    place: Vec2,
) -> HeightField {
    if sites.0.iter().all(|s| !s.shapes_ground) {
        return field;
    }
    let n = field.resolution;
    for j in 0..n {
        for i in 0..n {
            let p = field.point(i, j) + place;
            let k = (j * n + i) as usize;
            if let Some(h) = field.heights.get_mut(k) {
                *h = sites.shape_ground(p.x, p.y, *h);
            }
        }
    }
    field
}

fn finish_generation(
    mut job: ResMut<TerrainJob>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut terrains: Query<&mut Mesh3d, With<Terrain>>,
    mut busy: ResMut<Busy>,
    mut heights: ResMut<TerrainHeights>,
    mut toasts: ResMut<Toasts>,
) {
    let Some((task, _)) = job.task.as_mut() else {
        return;
    };
    let Some(result) = block_on(future::poll_once(task)) else {
        return;
    };
    let Some((_, settings)) = job.task.take() else {
        return;
    };
    job.last_seconds = job
        .started
        .take()
        .map_or(0.0, |t| t.elapsed().as_secs_f32());
    // Not retried until the settings change; a failure leaves the terrain as it was.
    job.last = Some(settings);
    let field = match result {
        Ok(f) => f,
        Err(e) => {
            warn!("{e}");
            job.last_error = Some(e.clone());
            toasts.push(e);
            busy.0.remove(ID);
            return;
        }
    };
    job.last_error = None;
    let handle = meshes.add(heightfield_mesh(&field));
    heights.0 = Some(Arc::new(field));
    for mut m in &mut terrains {
        m.0 = handle.clone();
    }
    busy.0.remove(ID);
}

/// The terrain's surface in the core's height fields (where it stands, as generated), for
/// anything that lands on it; withdrawn when no terrain is in the world.
fn publish_heights(
    heights: Res<TerrainHeights>,
    terrains: Query<&GlobalTransform, With<Terrain>>,
    mut fields: ResMut<crate::sandbox::HeightFields>,
    mut published: Local<Option<(usize, Vec3)>>,
) {
    let (Some(field), Some(t)) = (heights.0.as_ref(), terrains.iter().next()) else {
        if published.take().is_some() {
            fields.withdraw(ID);
        }
        return;
    };
    let key = (Arc::as_ptr(field) as usize, t.translation());
    if *published == Some(key) {
        return;
    }
    *published = Some(key);
    let at = t.translation();
    let mut f = crate::sandbox::HeightField::from_corner_samples(
        field.resolution,
        at.xz(),
        field.extent,
        field.heights.clone(),
    );
    f.level = at.y;
    fields.publish(ID, f);
}

fn update_coloring(
    params: Res<ProceduralParams>,
    materials: Option<ResMut<Assets<TerrainMaterial>>>,
) {
    let Some(mut materials) = materials else {
        return;
    };
    if !params.is_changed() {
        return;
    }
    let c = coloring(&params);
    for (_, m) in materials.iter_mut() {
        m.extension.coloring = c;
    }
}

/// The panel's terrain line: a progress bar while generating, the last time otherwise.
pub fn progress_ui(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let job = world.resource::<TerrainJob>();
    if job.running() {
        let done = job.progress.load(Ordering::Relaxed) as f32 / job.total.max(1) as f32;
        let cancel = job.cancel.clone();
        ui.horizontal(|ui| {
            ui.add(
                bevy_egui::egui::ProgressBar::new(done)
                    .desired_width(150.0)
                    .text(format!("terrain {}² ...", job.total)),
            );
            if ui
                .button("Cancel")
                .on_hover_text("stop the generation; the terrain stays as it was")
                .clicked()
            {
                cancel.cancel();
            }
        });
    } else if let Some(e) = &job.last_error {
        ui.small(format!("terrain: {e} (change a setting to generate again)"));
    } else if let Some(s) = &job.last {
        ui.small(format!(
            "terrain {}² generated in {:.2} s",
            s.resolution, job.last_seconds
        ));
    }
}
