//! Chapter 4, procedural content. So far: the L-system engine ([`lsystem`]), the tree rule of
//! Prusinkiewicz et al. with its nine presets and the turtle mesher ([`tree`]), trees in the
//! palette and the `trees` scene, the rule editor in the panel, and `sandbox lsystem`.
//! Also the noise toolbox ([`noise`]: LCG, random-wave noise, turbulence, bias, gain) and the
//! turbulence terrain ([`terrain`], drawn by [`terrain_render`]) in the `terrain` scene.
//! Wood ([`wood`]), fur shells ([`fur`]) and noise textures ([`NoiseTextures`]).
//! Not yet: glTF export (see the README).

pub mod cli;
pub mod export;
pub mod fur;
pub mod lsystem;
pub mod near_trees;
pub mod noise;
mod params;
pub mod terrain;
pub mod terrain_render;
pub mod tree;
pub mod wood;
pub use params::*;
mod editor;
pub use editor::*;
pub mod growing;
mod scenes;
pub use scenes::*;
mod textures;
pub use textures::*;
mod panel;
use panel::*;

use crate::sandbox::camera::View;
use crate::sandbox::{BenchCase, SandboxAppExt};
use bevy::prelude::*;

pub const ID: &str = "procedural";

/// What a planted tree was made from.
#[derive(Component, Clone, Debug)]
pub struct TreeSpec {
    pub label: String,
    pub steps: u32,
    pub segments: usize,
    /// Seed of the angle jitter (`procedural.jitter`).
    pub seed: u32,
    pub jitter: f32,
}

pub struct ProceduralPlugin;

impl Plugin for ProceduralPlugin {
    fn build(&self, app: &mut App) {
        app.world_mut()
            .get_resource_or_init::<crate::sandbox::skeletons::TreeSkeletons>()
            .provide(
                "lsystem",
                "Table 1's tree a, derived and read by the turtle (chapter 4)",
                tree::skeleton_a,
            );
        app.add_chapter(ID, "Procedural (ch. 4)", "L-system trees, noise, turbulence terrain, wood, fur shells, glTF export")
            .params::<ProceduralParams>()
            .quality("terrain_resolution", ["65", "256", "256"])
            .quality("sides", ["5", "8", "8"])
            .panel(panel)
            .scene("trees", "the nine trees of Prusinkiewicz et al. 1996 (Fig. 8, Table 1), a to i", build_trees_scene)
            .scene("terrain", "turbulence terrain with the book's colouring: water, green, brown, grey by height and slope", terrain_render::build_terrain_scene)
            .view("terrain", "overview", "high above the whole terrain", View { focus: Vec3::new(0.0, 0.0, 0.0), yaw: 0.6, pitch: 1.1, distance: 230.0 })
            .view("terrain", "ground", "standing on the terrain, looking across the hills", View { focus: Vec3::new(0.0, 8.0, 0.0), yaw: 2.2, pitch: 0.12, distance: 60.0 })
            .spawnable("tree", "L-system tree", spawn_tree)
            .part("terrain", "the turbulence terrain, pressed flat at the other parts' sites", terrain_render::build_terrain_part)
            .part("trees", "three of Table 1's trees on the ground", build_trees_part)
            .spawnable("wood_block", "Wooden block", spawn_wood_block)
            .spawnable("fur_ball", "Furry ball", spawn_fur)
            .systems(Update, (update_wood, near_trees::take_near_trees))
            .shortcut("Palette: L-system tree", "plant the tree chosen in procedural.tree")
            .subcommand("lsystem", "derive an L-system and print it: sandbox lsystem --help", cli::run)
            .bench_case(BenchCase::new("trees", "the nine trees of Table 1", "trees", &[]))
            .bench_case(BenchCase::new("terrain", "turbulence terrain at its default resolution", "terrain", &[]));
        // Not in the chapter's set: a tree that was growing when the chapter was switched off
        // still finishes (and `Busy` empties).
        app.add_systems(Update, growing::finish_growing_trees)
            .init_resource::<RuleEditor>()
            .init_resource::<near_trees::NearTrees>()
            .add_plugins(terrain_render::TerrainPlugin);
    }
}
