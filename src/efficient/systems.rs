//! The forest's main-world systems: rebuild what changed (geometry, layout, heights), keep the
//! `bevy` strategy's entities, cull on the CPU and put the draws in order, and report what
//! the frame drew.

use super::forest::{self, Placement};
use super::state_sort::{self, DrawState};
use super::tree_mesh;
use super::*;
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::diagnostics::FrameCounters;
use crate::sandbox::scene::SceneEntity;
use crate::sandbox::skeletons::TreeSkeletons;
use crate::sandbox::tree_handoff::{HandedTree, Tier, TreeHandOff};
use crate::sandbox::{HeightFields, OwnedBy};
use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use std::time::Instant;

/// The height our conifer and a grown L-system tree stand at.
const TREE_HEIGHT: f32 = 4.2;
/// In a composed scene no tree stands below this (the terrain's sea, a pool's deck edge).
const SEA_LEVEL: f32 = 0.4;

/// One draw of the per-draw strategies, or one tree of the instanced draw list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrawItem {
    pub tree: u32,
    pub shader: u16,
    pub material: u16,
}

/// The solid surfaces the trees stand on, cheaply fingerprinted (the water's surface, which
/// changes every frame, is not one).
fn ground_signature(fields: &HeightFields) -> Vec<(String, u32, u32)> {
    fields
        .fields
        .iter()
        .filter(|f| f.active && !f.liquid)
        .map(|f| {
            let h = &f.field.heights;
            let step = (h.len() / 61).max(1);
            let bits = h.iter().step_by(step).fold(f.field.size.to_bits(), |a, x| {
                a.rotate_left(5) ^ x.to_bits()
            });
            (f.source.to_string(), h.len() as u32, bits)
        })
        .collect()
}

/// In a composed scene the forest draws chapter 4's tree with its branches narrower than this
/// fraction of the trunk left out: the middle of the three levels of detail the core's tree
/// hand-off makes (chapter 4's whole mesh near, this, chapter 13's impostors far).
pub const COMPOSED_KEEP: f32 = 0.2;

/// The tree's cones: chapter 4's L-system tree through the core's skeletons where asked (or in a
/// composed scene, pruned) and provided, our conifer otherwise (with the reason kept for the
/// panel).
fn tree_cones(
    p: &EfficientParams,
    skeletons: &TreeSkeletons,
    composed: bool,
) -> (Vec<tree_mesh::Cone>, Option<String>) {
    if !p.lsystem_tree && !composed {
        return (tree_mesh::own_tree(), None);
    }
    let keep = if composed { COMPOSED_KEEP } else { 0.0 };
    match skeletons.grow("lsystem") {
        Some(Ok(branches)) if !branches.is_empty() => (
            tree_mesh::cones_from_branches_pruned(&branches, TREE_HEIGHT, keep),
            None,
        ),
        Some(Ok(_)) => (
            tree_mesh::own_tree(),
            Some("the L-system tree has no branches".into()),
        ),
        Some(Err(e)) => (tree_mesh::own_tree(), Some(format!("L-system tree: {e}"))),
        None if composed && !p.lsystem_tree => (tree_mesh::own_tree(), None),
        None => (
            tree_mesh::own_tree(),
            Some("no L-system tree in this build (chapter 4, procedural, provides it)".into()),
        ),
    }
}

/// What the panel and a toast say when the triangle budget plants fewer trees than asked.
pub fn budget_message(p: &EfficientParams, asked: u32, planted: u32, per_tree: u64) -> String {
    format!(
        "forest: {asked} trees of {per_tree} triangles would be {:.1} million a frame, over efficient.triangle_budget ({} million at this quality): {planted} planted",
        asked as f64 * per_tree as f64 / 1e6,
        p.triangle_budget
    )
}

/// The forest's trees for the core's hand-off (a composed scene's forest only: the forest
/// scene draws all its trees itself).
fn publish_trees(forest: &Forest, handoff: &mut TreeHandOff) {
    let trees = forest
        .placements
        .iter()
        .map(|t| HandedTree {
            position: t.position,
            yaw: t.yaw,
            scale: t.scale,
            color: forest
                .palette
                .get(t.material as usize)
                .copied()
                .unwrap_or(Vec3::splat(0.5)),
        })
        .collect();
    handoff.publish(ID, trees, TREE_HEIGHT);
}

/// Rebuilds what the parameters or the ground changed: the geometry, the layout, the heights,
/// the instance records and the bounding spheres.
pub fn rebuild_forest(
    params: Res<EfficientParams>,
    mut forest: ResMut<Forest>,
    roots: Query<(), With<ForestRoot>>,
    fields: Res<HeightFields>,
    skeletons: Res<TreeSkeletons>,
    sites: Res<crate::sandbox::placement::Sites>,
    mut handoff: ResMut<TreeHandOff>,
    mut toasts: ResMut<crate::sandbox::toast::Toasts>,
) {
    let composed = forest.cap.is_some();
    if (roots.is_empty() || !composed) && handoff.publisher == Some(ID) {
        handoff.withdraw(ID);
    }
    if roots.is_empty() {
        if !forest.placements.is_empty() {
            *forest = Forest {
                generation: forest.generation + 1,
                mesh_generation: forest.mesh_generation + 1,
                ..default()
            };
        }
        return;
    }
    let p = &*params;
    let mut changed = false;
    let mesh_key = (p.sides.clamp(3, 32), p.lsystem_tree, composed);
    if forest.mesh_key != Some(mesh_key) {
        let (cones, error) = tree_cones(p, &skeletons, composed);
        forest.list = Arc::new(tree_mesh::list(&cones, mesh_key.0));
        forest.strip = Arc::new(tree_mesh::strip(&cones, mesh_key.0));
        forest.local_sphere = tree_mesh::bounding_sphere(&cones);
        forest.skeleton_error = error;
        forest.mesh_key = Some(mesh_key);
        forest.mesh_generation += 1;
        changed = true;
    }
    let asked = p
        .trees
        .clamp(1, 1_000_000)
        .min(forest.cap.unwrap_or(u32::MAX));
    let planted = p.trees_within_budget(asked, forest.tree_triangles());
    let cut = (planted < asked).then_some((asked, planted));
    if cut != forest.budget_cut {
        if let Some((asked, planted)) = cut {
            let text = budget_message(p, asked, planted, forest.tree_triangles());
            warn!("{text}");
            toasts.push(text);
        }
        forest.budget_cut = cut;
    }
    let layout_key = (
        planted,
        p.spacing.to_bits(),
        p.seed,
        p.materials.clamp(1, 16),
        p.shaders(),
    );
    // In a composed scene the trees keep out of the other parts' sites and out of the sea, so
    // the layout is made again when the ground changes.
    let keeps_out = sites.0.iter().any(|s| s.keeps_out);
    let signature = ground_signature(&fields);
    if forest.layout_key != Some(layout_key)
        || forest.sites != *sites
        || (keeps_out && signature != forest.ground_signature)
    {
        forest.placements = forest::layout(
            layout_key.0,
            p.spacing.max(0.1),
            p.seed,
            layout_key.3,
            layout_key.4,
        );
        if keeps_out {
            forest
                .placements
                .retain(|t| sites.is_clear(t.position.x, t.position.z, 1.5));
        }
        forest.sites = sites.clone();
        forest.shader0_trees = forest.placements.iter().filter(|t| t.shader == 0).count() as u32;
        forest.palette = forest::palette(layout_key.3, p.seed);
        forest.layout_key = Some(layout_key);
        forest.ground_signature.clear();
        forest.ground_signature.push(("(new layout)".into(), 0, 0));
        changed = true;
    }
    if signature != forest.ground_signature {
        let f = &mut *forest;
        for t in &mut f.placements {
            t.position.y = fields
                .floor_below(t.position.x, t.position.z, f32::INFINITY)
                .unwrap_or(0.0);
        }
        if keeps_out {
            f.placements.retain(|t| t.position.y >= SEA_LEVEL);
            f.shader0_trees = f.placements.iter().filter(|t| t.shader == 0).count() as u32;
        }
        f.ground_signature = signature;
        changed = true;
    }
    if changed {
        let f = &mut *forest;
        let (centre, radius) = f.local_sphere;
        f.instances = Arc::new(
            f.placements
                .iter()
                .map(|t| t.instance(&f.palette))
                .collect(),
        );
        f.spheres = f
            .placements
            .iter()
            .map(|t| t.sphere(centre, radius))
            .collect();
        f.generation += 1;
        if composed {
            publish_trees(f, &mut handoff);
        }
    }
}

/// The `bevy` strategy's plain entities: one per tree, the list mesh with the bark and needle
/// shades as vertex colours, a `StandardMaterial` per palette colour. Spawned when the
/// strategy is chosen or the forest changed, despawned when another strategy is.
#[allow(clippy::too_many_arguments)]
pub fn sync_bevy_trees(
    mut commands: Commands,
    params: Res<EfficientParams>,
    mut forest: ResMut<Forest>,
    roots: Query<(), With<ForestRoot>>,
    trees: Query<Entity, With<BevyTree>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let want = !roots.is_empty() && params.strategy == Strategy::Bevy;
    let no_culling = params.culling == Culling::Off;
    let key = (forest.generation, forest.mesh_generation, no_culling);
    if want && forest.bevy_generation == Some(key) {
        return;
    }
    for e in &trees {
        commands.entity(e).try_despawn();
    }
    forest.bevy_generation = None;
    if !want {
        forest.bevy_mesh = None;
        forest.bevy_materials.clear();
        return;
    }
    let list = &forest.list;
    let colours: Vec<[f32; 4]> = list
        .vertices
        .iter()
        .map(|v| v.shade.map(|c| c as f32 / 255.0))
        .collect();
    let mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_POSITION,
        list.vertices.iter().map(|v| v.position).collect::<Vec<_>>(),
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_NORMAL,
        list.vertices.iter().map(|v| v.normal).collect::<Vec<_>>(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, colours)
    .with_inserted_indices(Indices::U32(list.indices.clone()));
    let mesh = meshes.add(mesh);
    let mats: Vec<Handle<StandardMaterial>> = forest
        .palette
        .iter()
        .map(|c| {
            materials.add(StandardMaterial {
                base_color: Color::linear_rgb(c.x, c.y, c.z),
                perceptual_roughness: 0.8,
                cull_mode: None,
                double_sided: true,
                ..default()
            })
        })
        .collect();
    let Some(fallback) = mats.first().cloned() else {
        return;
    };
    let batch: Vec<_> = forest
        .placements
        .iter()
        .enumerate()
        .map(|(i, t)| {
            (
                Mesh3d(mesh.clone()),
                MeshMaterial3d(
                    mats.get(t.material as usize)
                        .cloned()
                        .unwrap_or(fallback.clone()),
                ),
                Transform {
                    translation: t.position,
                    rotation: Quat::from_rotation_y(t.yaw),
                    scale: t.scale,
                },
                BevyTree(i as u32),
                SceneEntity,
                OwnedBy(ID),
            )
        })
        .collect();
    if no_culling {
        commands.spawn_batch(batch.into_iter().map(|b| (b, NoFrustumCulling)));
    } else {
        commands.spawn_batch(batch);
    }
    forest.bevy_mesh = Some(mesh);
    forest.bevy_materials = mats;
    forest.bevy_generation = Some(key);
}

/// The sandbox camera's frustum, its far plane at the projection's `far` as Bevy culls.
pub fn camera_frustum(
    camera: &Camera,
    transform: &GlobalTransform,
    projection: &Projection,
) -> cull::Frustum {
    let clip_from_world = camera.clip_from_view() * transform.to_matrix().inverse();
    let mut f = cull::Frustum::from_clip_from_world(&clip_from_world);
    if let Projection::Perspective(p) = projection {
        f.set_far(
            transform.translation(),
            transform.forward().as_vec3(),
            p.far,
        );
    }
    f
}

/// Splits the visible trees by shader (shader 0's first) for the instanced draws, or orders
/// them for the per-draw strategies (tree order, or sorted by state), and counts the frame.
pub fn order_draws(
    visible: &[u32],
    placements: &[Placement],
    strategy: Strategy,
    sorted: bool,
) -> (Vec<DrawItem>, u32, state_sort::Switches) {
    let item = |i: u32| {
        let t = placements.get(i as usize);
        DrawItem {
            tree: i,
            shader: t.map_or(0, |t| t.shader as u16),
            material: t.map_or(0, |t| t.material as u16),
        }
    };
    let items: Vec<DrawItem> = visible.iter().map(|&i| item(i)).collect();
    let states: Vec<DrawState> = items
        .iter()
        .map(|d| DrawState {
            shader: d.shader as u32,
            material: d.material as u32,
        })
        .collect();
    match strategy {
        Strategy::PerDraw | Strategy::Strip => {
            let order = state_sort::order(&states, sorted);
            let switches = state_sort::switches(&states, &order);
            let list: Vec<DrawItem> = order
                .iter()
                .filter_map(|&k| items.get(k as usize).copied())
                .collect();
            let n = list.len() as u32;
            (list, n, switches)
        }
        _ => {
            let (mut first, second): (Vec<DrawItem>, Vec<DrawItem>) =
                items.into_iter().partition(|d| d.shader == 0);
            let split = first.len() as u32;
            let switches = state_sort::Switches {
                pipelines: (split > 0) as u32 + (!second.is_empty()) as u32,
                materials: 0,
            };
            first.extend(second);
            (first, split, switches)
        }
    }
}

/// Culls on the CPU (where that is the culling), orders the draws and fills the stats.
pub fn prepare_draws(
    params: Res<EfficientParams>,
    mut forest: ResMut<Forest>,
    gpu_count: Option<Res<super::render::GpuVisibleCount>>,
    cameras: Query<(&Camera, &GlobalTransform, &Projection), With<SandboxCamera>>,
    bevy_trees: Query<(&ViewVisibility, &BevyTree)>,
    handoff: Res<TreeHandOff>,
) {
    let t0 = Instant::now();
    // The trees the core's hand-off gives to other chapters this frame are not drawn here.
    let ring = (handoff.publisher == Some(ID) && handoff.ring.hands_over()).then_some(handoff.ring);
    let f = &mut *forest;
    let n = f.placements.len() as u32;
    if n == 0 {
        f.stats = ForestStats::default();
        f.draw_list = Arc::default();
        return;
    }
    let p = &*params;
    let culling = p.effective_culling();
    let per_tree = f.tree_triangles();
    let mut stats = ForestStats {
        trees: n,
        ..default()
    };
    match (p.strategy, culling) {
        (Strategy::Bevy, _) => {
            // Bevy's own culling decided; Bevy batches the visible trees into one instanced
            // draw per material (its bins).
            let mut used = [false; 16];
            let mut visible = 0;
            for (v, t) in &bevy_trees {
                if v.get() {
                    visible += 1;
                    if let Some(pl) = f.placements.get(t.0 as usize) {
                        used[(pl.material as usize).min(15)] = true;
                    }
                }
            }
            stats.visible = visible;
            stats.draw_calls = used.iter().filter(|u| **u).count() as u32;
            stats.pipeline_switches = stats.draw_calls.min(1);
            stats.material_switches = stats.draw_calls;
            f.draw_list = Arc::default();
        }
        (Strategy::Instanced, Culling::Gpu) => {
            // The compute pass decides; its count comes back a few frames late.
            stats.gpu_visible = gpu_count.and_then(|c| c.count);
            stats.visible = stats.gpu_visible.unwrap_or(n);
            stats.draw_calls = p.shaders();
            stats.pipeline_switches = p.shaders();
            f.draw_list = Arc::default();
        }
        (strategy, culling) => {
            let mut visible: Vec<u32> = match (culling, cameras.single()) {
                (Culling::Off, _) | (_, Err(_)) => (0..n).collect(),
                (_, Ok((camera, transform, projection))) => {
                    let threads = std::thread::available_parallelism().map_or(2, |t| t.get());
                    camera_frustum(camera, transform, projection)
                        .visible_parallel(&f.spheres, threads)
                }
            };
            if let Some(ring) = ring {
                visible.retain(|&i| {
                    f.placements
                        .get(i as usize)
                        .is_some_and(|t| ring.tier(t.position) == Tier::Middle)
                });
            }
            let (list, split, switches) =
                order_draws(&visible, &f.placements, strategy, p.sort_by_state);
            stats.visible = list.len() as u32;
            stats.draw_calls = match strategy {
                Strategy::Instanced => switches.pipelines,
                _ => list.len() as u32,
            };
            stats.pipeline_switches = switches.pipelines;
            stats.material_switches = switches.materials;
            f.split = split;
            f.draw_list = Arc::new(list);
        }
    }
    stats.triangles = stats.visible as u64 * per_tree;
    stats.prepare_ms = t0.elapsed().as_secs_f64() * 1000.0;
    f.stats = stats;
}

/// The frame's figures as the core's counters (`--timings`, `sandbox bench`).
pub fn publish_counters(
    params: Res<EfficientParams>,
    forest: Res<Forest>,
    mut counters: ResMut<FrameCounters>,
) {
    let s = forest.stats;
    if s.trees == 0 {
        counters.clear_chapter(ID);
        return;
    }
    let gpu_culled =
        params.strategy == Strategy::Instanced && params.effective_culling() == Culling::Gpu;
    counters.set("efficient.trees", s.trees as f64);
    if gpu_culled && s.gpu_visible.is_none() {
        counters.0.remove("efficient.visible");
        counters.0.remove("efficient.triangles");
    } else {
        counters.set("efficient.visible", s.visible as f64);
        counters.set("efficient.triangles", s.triangles as f64);
    }
    counters.set("efficient.draw_calls", s.draw_calls as f64);
    counters.set("efficient.pipeline_switches", s.pipeline_switches as f64);
    counters.set("efficient.material_switches", s.material_switches as f64);
    counters.set("efficient.prepare_us", (s.prepare_ms * 1000.0).round());
}

/// While the chapter is off: nothing counted.
pub fn clear_when_off(mut counters: ResMut<FrameCounters>, mut forest: ResMut<Forest>) {
    if forest.stats != ForestStats::default() {
        forest.stats = ForestStats::default();
        counters.clear_chapter(ID);
    }
}
