//! Chapter 6, efficient rendering: a forest of up to a million trees drawn four ways and timed
//! side by side (the exercise's three parts and Bevy's own batching as the baseline).
//!
//! - [`tree_mesh`]: the tree as truncated cones, tessellated as indexed triangle lists or as
//!   one degenerate triangle strip, interleaved (section 6.1);
//! - [`forest`]: the seeded layout and the per-instance record (matrix, normal matrix, colour);
//! - [`cull`]: frustum planes and the bounding-sphere test (section 6.4), the CPU reference of
//!   `shaders/efficient/cull.wgsl`;
//! - [`lighting`]: the sun and ambient of a view, in Bevy's PBR units in an HDR view;
//! - [`state_sort`]: the draw order and the pipeline and bind-group switches it costs (6.5);
//! - [`systems`]: the main world: the forest rebuilt when its parameters change, culled on
//!   the CPU each frame, Bevy entities for the `bevy` strategy, the counters;
//! - [`render`]: our pipelines, the GPU culling pass and the forest's passes, forward and into
//!   the core's G-buffer (added only with a render app).

pub mod cull;
pub mod forest;
pub mod lighting;
mod panel;
mod params;
pub mod render;
mod scenes;
pub mod state_sort;
pub mod systems;
pub mod tree_mesh;

pub use params::{Culling, EfficientParams, Strategy};

use crate::sandbox::{BenchCase, SandboxAppExt, SandboxSystems};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::storage::ShaderBuffer;
use std::sync::Arc;

pub const ID: &str = "efficient";

/// The forest's scene root: while one exists, the forest is drawn.
#[derive(Component, Debug, Clone, Copy)]
pub struct ForestRoot;

/// A tree of the `bevy` strategy (a plain entity).
#[derive(Component, Debug, Clone, Copy)]
pub struct BevyTree(pub u32);

/// What a frame drew, for the panel and the counters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForestStats {
    pub trees: u32,
    /// Trees that passed the culling (all of them without it; for `gpu`, the count read back,
    /// all trees until it arrives).
    pub visible: u32,
    /// The GPU culling's own count, read back (a few frames late).
    pub gpu_visible: Option<u32>,
    pub draw_calls: u32,
    pub triangles: u64,
    pub pipeline_switches: u32,
    pub material_switches: u32,
    /// CPU time spent preparing the forest this frame (culling, draw order), ms.
    pub prepare_ms: f64,
}

/// The forest in the main world.
#[derive(Resource, Default)]
pub struct Forest {
    /// What the layout was made from (trees, spacing, seed, materials, shaders).
    pub layout_key: Option<(u32, u32, u32, u32, u32)>,
    /// What the geometry was made from (sides, L-system tree).
    pub mesh_key: Option<(u32, bool, bool)>,
    pub placements: Vec<forest::Placement>,
    /// Trees drawn by shader 0 (the GPU culling puts shader 1's after them).
    pub shader0_trees: u32,
    pub palette: Vec<Vec3>,
    /// The tree's own bounding sphere.
    pub local_sphere: (Vec3, f32),
    pub spheres: Vec<Vec4>,
    pub instances: Arc<Vec<forest::TreeInstance>>,
    /// Bumped when `instances` change.
    pub generation: u64,
    pub list: Arc<tree_mesh::TreeList>,
    pub strip: Arc<Vec<tree_mesh::TreeVertex>>,
    /// Bumped when the geometry changes.
    pub mesh_generation: u64,
    /// The surfaces the trees stand on, as last seen.
    pub ground_signature: Vec<(String, u32, u32)>,
    /// This frame's draw list: tree indices, shader 0's first, then (from `split`) shader 1's,
    /// in draw order (sorted by state where asked). Empty for GPU culling and `bevy`.
    pub draw_list: Arc<Vec<systems::DrawItem>>,
    pub split: u32,
    /// The buffers the GPU culling writes: visible tree indices and the two indirect draws.
    pub gpu_visible: Option<Handle<ShaderBuffer>>,
    pub gpu_args: Option<Handle<ShaderBuffer>>,
    /// The Bevy entities of the `bevy` strategy, and the generation they show.
    pub bevy_trees: Vec<Entity>,
    pub bevy_generation: Option<(u64, u64, bool)>,
    pub bevy_mesh: Option<Handle<Mesh>>,
    pub bevy_materials: Vec<Handle<StandardMaterial>>,
    pub stats: ForestStats,
    /// Why the L-system tree could not be used, if it could not.
    pub skeleton_error: Option<String>,
    /// The sites the layout kept out of (in a composed scene).
    pub sites: crate::sandbox::placement::Sites,
    /// (asked, planted) when the triangle budget planted fewer trees than asked.
    pub budget_cut: Option<(u32, u32)>,
    /// At most this many trees, whatever `efficient.trees` says (a composed scene's forest
    /// fills its site; the parameter stays for the forest scene).
    pub cap: Option<u32>,
}

impl Forest {
    /// Triangles of one tree (degenerate ones of the strip not counted).
    pub fn tree_triangles(&self) -> u64 {
        (self.list.indices.len() / 3) as u64
    }
}

pub struct EfficientPlugin;

impl Plugin for EfficientPlugin {
    fn build(&self, app: &mut App) {
        let mut chapter = app
            .add_chapter(
                ID,
                "Efficient rendering (ch. 6)",
                "a forest of up to a million trees: per-draw, strips, instancing, culling, state sorting",
            )
            .params::<EfficientParams>()
            .quality("trees", ["1500", "10000", "10000"])
            .quality("triangle_budget", ["2", "50", "500"])
            .scene(
                "forest",
                "N seeded trees on the terrain (flat ground without chapter 4), drawn by efficient.strategy",
                scenes::build_forest,
            )
            .part(
                "forest",
                "an instanced forest filling the site, out of the other parts' sites",
                scenes::build_forest_part,
            )
            .view(
                "forest",
                "forest_edge",
                "standing at the forest's edge, looking in",
                crate::sandbox::camera::View {
                    focus: Vec3::new(0.0, 6.0, 0.0),
                    yaw: 0.7,
                    pitch: 0.18,
                    distance: 90.0,
                },
            )
            .view(
                "forest",
                "forest_above",
                "high above the forest, most of it in view",
                crate::sandbox::camera::View {
                    focus: Vec3::ZERO,
                    yaw: 0.5,
                    pitch: 0.9,
                    distance: 400.0,
                },
            )
            .panel(panel::panel)
            .shortcut("Panel: efficient.strategy", "per_draw, strip, instanced, bevy")
            .systems(
                Update,
                (
                    systems::rebuild_forest,
                    systems::sync_bevy_trees,
                    systems::prepare_draws,
                    systems::publish_counters,
                )
                    .chain()
                    .after(SandboxSystems::Camera),
            );
        for &(name, about, sets) in BENCH_STRATEGIES {
            for &(count, tag) in BENCH_COUNTS {
                let mut case = BenchCase::new(
                    &format!("{name}_{tag}"),
                    about,
                    "forest",
                    // Every case draws its whole count, whatever the quality's triangle budget.
                    &[
                        "efficient.terrain=false",
                        "efficient.sides=8",
                        "efficient.triangle_budget=2000",
                    ],
                )
                .view("forest_above");
                case.sets.extend(sets.iter().map(|s| s.to_string()));
                case.sets.push(format!("efficient.trees={count}"));
                case = case.frames(if count >= 100_000 { 6 } else { 12 });
                chapter = chapter.bench_case(case);
            }
        }
        let _ = chapter;
        app.init_resource::<Forest>();
        app.add_systems(
            Update,
            systems::clear_when_off.run_if(not(crate::sandbox::registry::chapter_enabled(ID))),
        );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(render::ForestRenderPlugin);
        }
    }
}

/// The strategies the benchmark compares: a case name, what it is, its settings.
const BENCH_STRATEGIES: &[(&str, &str, &[&str])] = &[
    (
        "per_draw",
        "one draw per tree, indexed lists, CPU culling",
        &["efficient.strategy=per_draw", "efficient.culling=cpu"],
    ),
    (
        "strip",
        "one draw per tree, one degenerate strip, CPU culling",
        &["efficient.strategy=strip", "efficient.culling=cpu"],
    ),
    (
        "instanced",
        "one instanced indirect draw of the indexed list, GPU culling",
        &["efficient.strategy=instanced", "efficient.culling=gpu"],
    ),
    (
        "instanced_strip",
        "one instanced indirect draw of the strip, GPU culling",
        &[
            "efficient.strategy=instanced",
            "efficient.culling=gpu",
            "efficient.instanced_strip=true",
        ],
    ),
    (
        "bevy",
        "Bevy entities: automatic instancing, Bevy's CPU culling",
        &["efficient.strategy=bevy", "efficient.culling=cpu"],
    ),
];

/// The forest sizes of the table.
const BENCH_COUNTS: &[(u32, &str)] = &[
    (100, "100"),
    (10_000, "10k"),
    (100_000, "100k"),
    (1_000_000, "1m"),
];
