//! Trees planted from the palette grow in the background: the derivation and the mesh are
//! built on the task pool (a custom rule at many steps can take seconds), with their progress
//! and a Cancel in the panel; the planted entity stands where the user clicked and gets its
//! mesh when the job is done. A job that fails or is cancelled leaves an empty marker the user
//! can delete, and says why in a toast; a panic in it comes back as an error.

use super::*;
use crate::sandbox::background::{self, Cancel};
use crate::sandbox::{Busy, SceneCtx, toast};
use bevy::tasks::{Task, block_on, poll_once};
use lsystem::LSystem;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// Progress is kept in thousandths.
const WHOLE: u32 = 1000;

/// The `Busy` key while trees grow (headless captures wait for it).
pub const BUSY: &str = "procedural.trees";

/// A tree being derived and meshed.
#[derive(Component)]
pub struct GrowingTree {
    task: Task<Result<(Mesh, usize), String>>,
    /// Thousandths done: the derivation's steps take 90%, the mesh the rest.
    pub progress: Arc<AtomicU32>,
    pub cancel: Cancel,
    pub spec: TreeSpec,
}

impl GrowingTree {
    /// How far it has come, 0 to 1.
    pub fn done(&self) -> f32 {
        self.progress.load(Ordering::Relaxed) as f32 / WHOLE as f32
    }
}

/// Derives and meshes a tree as [`build_tree`] does, reporting progress and stopping when
/// cancelled.
#[allow(clippy::too_many_arguments)]
pub fn build_tree_cancellable(
    lsys: &LSystem,
    steps: u32,
    scale: f32,
    sides: u32,
    jitter: f32,
    seed: u32,
    progress: &AtomicU32,
    cancel: &Cancel,
) -> Result<(Mesh, usize), String> {
    let what = "growing the tree";
    let stop = |cancel: &Cancel| {
        if cancel.is_cancelled() {
            Err(background::cancelled(what))
        } else {
            Ok(())
        }
    };
    let modules = lsys.derive_with(steps, |k| {
        progress.store(k * WHOLE * 9 / (10 * steps.max(1)), Ordering::Relaxed);
        stop(cancel)
    })?;
    tree::check_drawable(&modules, sides)?;
    stop(cancel)?;
    let segments = tree::interpret_jittered(&modules, jitter, seed);
    let mesh = tree_mesh(&segments, sides, scale);
    stop(cancel)?;
    progress.store(WHOLE, Ordering::Relaxed);
    Ok((mesh, segments.len()))
}

/// Starts growing a tree at `at`: the entity stands there now, its mesh comes when done.
pub(super) fn plant_growing(
    ctx: &mut SceneCtx,
    at: Vec3,
    lsys: LSystem,
    label: String,
    steps: u32,
) -> Entity {
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    let seed = next_seed(ctx.world, p.seed);
    let progress = Arc::new(AtomicU32::new(0));
    let cancel = Cancel::default();
    let (pr, c) = (progress.clone(), cancel.clone());
    let (scale, sides, jitter) = (p.scale, p.sides, p.jitter);
    let task = background::spawn_guarded("growing the tree", move || {
        build_tree_cancellable(&lsys, steps, scale, sides, jitter, seed, &pr, &c)
    });
    let spec = TreeSpec {
        label,
        steps,
        segments: 0,
        seed,
        jitter,
    };
    ctx.world.resource_mut::<Busy>().0.insert(BUSY);
    ctx.spawn((
        Transform::from_translation(at),
        Visibility::default(),
        GrowingTree {
            task,
            progress,
            cancel,
            spec,
        },
        Name::new("tree (growing)"),
    ))
    .id()
}

/// Every tree its own seed: the chapter seed plus the number of trees planted or growing.
pub(super) fn next_seed(world: &mut World, seed: u32) -> u32 {
    let planted = world.query::<&TreeSpec>().iter(world).count()
        + world.query::<&GrowingTree>().iter(world).count();
    seed.wrapping_add((planted as u32).wrapping_mul(7919))
}

/// Gives each finished tree its mesh (or its error as a toast), and keeps `Busy` while any
/// grows.
pub(super) fn finish_growing_trees(world: &mut World) {
    let mut q = world.query::<(Entity, &mut GrowingTree)>();
    let mut done = Vec::new();
    let mut growing = 0;
    for (e, mut g) in q.iter_mut(world) {
        match block_on(poll_once(&mut g.task)) {
            Some(r) => done.push((e, r, g.spec.clone())),
            None => growing += 1,
        }
    }
    for (e, result, mut spec) in done {
        world.entity_mut(e).remove::<GrowingTree>();
        match result {
            Ok((mesh, segments)) => {
                spec.segments = segments;
                let mesh = world.resource_mut::<Assets<Mesh>>().add(mesh);
                let bark = world
                    .resource_mut::<Assets<StandardMaterial>>()
                    .add(bark_material());
                world.entity_mut(e).insert((
                    Mesh3d(mesh),
                    MeshMaterial3d(bark),
                    spec,
                    crate::sandbox::ImpostorCandidate,
                    Name::new("tree"),
                ));
            }
            Err(why) => {
                world.entity_mut(e).insert(Name::new("tree (not planted)"));
                toast::push(world, format!("tree not planted: {why}"));
            }
        }
    }
    if growing == 0 {
        world.resource_mut::<Busy>().0.remove(BUSY);
    }
}

/// The panel's line for each growing tree: its progress and a Cancel.
pub(super) fn progress_ui(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let mut q = world.query::<&GrowingTree>();
    let jobs: Vec<(String, f32, Cancel)> = q
        .iter(world)
        .map(|g| (g.spec.label.clone(), g.done(), g.cancel.clone()))
        .collect();
    for (label, done, cancel) in jobs {
        ui.horizontal(|ui| {
            ui.add(
                bevy_egui::egui::ProgressBar::new(done)
                    .desired_width(150.0)
                    .text(format!("growing {label} ...")),
            );
            if ui
                .button("Cancel")
                .on_hover_text("stop growing it; an empty marker stays where it was planted")
                .clicked()
            {
                cancel.cancel();
            }
        });
    }
}
