//! The chapter's parameters: the forest's size and look, the strategy that draws it, the
//! tessellation, the culling and the state sorting (every knob of the exercise's three parts).

use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

/// How the forest is drawn (`efficient.strategy`).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Strategy {
    /// One draw call per tree, its matrix as per-draw data (a uniform at a dynamic offset) and
    /// its material's colour in a bind group (part 1, the appendix's `draw_trees`), indexed
    /// triangle lists.
    PerDraw,
    /// As `per_draw`, the tree one degenerate triangle strip with interleaved attributes
    /// (part 2).
    Strip,
    /// One instanced draw for all trees, per-instance matrix, normal matrix and colour from a
    /// storage buffer (part 3); with GPU culling the draw is indirect.
    #[default]
    Instanced,
    /// Plain Bevy entities (mesh, `StandardMaterial` per palette colour, transform): Bevy's
    /// automatic batching and instancing and its CPU frustum culling, the baseline.
    Bevy,
}

/// Frustum culling of the trees by their bounding spheres (`efficient.culling`).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Culling {
    /// Every tree is drawn (for `bevy`: `NoFrustumCulling` on each tree).
    Off,
    /// On the CPU each frame, only the visible trees drawn.
    Cpu,
    /// In a compute pass before the draw, writing the visible trees and the indirect draw
    /// (`instanced`; the per-draw strategies and `bevy` cull on the CPU).
    #[default]
    Gpu,
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct EfficientParams {
    #[reflect(@ParamRange::new(1.0, 1_000_000.0), @Help("trees in the forest (the book's 100 up to a million); the forest grows to keep its density"))]
    pub trees: u32,
    #[reflect(@Help("how the trees are drawn: per_draw, strip, instanced or bevy"))]
    pub strategy: Strategy,
    #[reflect(@ParamRange::new(3.0, 32.0), @Help("sides of each truncated cone (the tessellation of part 2)"))]
    pub sides: u32,
    #[reflect(@Help("frustum culling by bounding spheres: off, cpu, gpu"))]
    pub culling: Culling,
    #[reflect(@ParamRange::new(1.5, 20.0), @Help("mean distance between neighbouring trees"))]
    pub spacing: f32,
    #[reflect(@ParamRange::new(1.0, 16.0), @Help("materials (palette colours): bind groups to switch between"))]
    pub materials: u32,
    #[reflect(@Help("draw half the trees with a second shader (hemisphere lighting): pipelines to switch between"))]
    pub two_shaders: bool,
    #[reflect(@Help("per_draw and strip: issue the draws sorted by shader and material instead of in tree order"))]
    pub sort_by_state: bool,
    #[reflect(@Help("instanced: draw each tree as the one strip instead of the indexed list"))]
    pub instanced_strip: bool,
    #[reflect(@Help("stand the forest on the procedural terrain where chapter 4 is in the build (flat ground otherwise)"))]
    pub terrain: bool,
    #[reflect(@Help("draw chapter 4's L-system tree where it is in the build, instead of our own conifer"))]
    pub lsystem_tree: bool,
    #[reflect(@ParamRange::new(0.0, 100_000.0), @Help("seed of the positions, rotations, scales and colours"))]
    pub seed: u32,
    #[reflect(@ParamRange::new(1.0, 2000.0), @Help("millions of triangles the forest may draw a frame before culling (trees x one tree's triangles); past it fewer trees are planted and the panel says how many"))]
    pub triangle_budget: u32,
}

impl Default for EfficientParams {
    fn default() -> Self {
        Self {
            trees: 10_000,
            strategy: Strategy::Instanced,
            sides: 8,
            culling: Culling::Gpu,
            spacing: 4.5,
            materials: 8,
            two_shaders: false,
            sort_by_state: true,
            instanced_strip: false,
            terrain: true,
            lsystem_tree: false,
            seed: 1,
            triangle_budget: 500,
        }
    }
}

impl EfficientParams {
    /// The culling that actually runs: GPU culling is the instanced path's; the others fall
    /// back to the CPU.
    pub fn effective_culling(&self) -> Culling {
        match (self.culling, self.strategy) {
            (Culling::Gpu, Strategy::Instanced) => Culling::Gpu,
            (Culling::Gpu, _) => Culling::Cpu,
            (c, _) => c,
        }
    }

    /// The trees planted when `efficient.trees` asks for `asked` of `per_tree` triangles each:
    /// as many as the triangle budget allows, at least one.
    pub fn trees_within_budget(&self, asked: u32, per_tree: u64) -> u32 {
        let budget = self.triangle_budget.clamp(1, 2000) as u64 * 1_000_000;
        let allowed = (budget / per_tree.max(1)).clamp(1, u32::MAX as u64) as u32;
        asked.min(allowed)
    }

    pub fn shaders(&self) -> u32 {
        if self.two_shaders { 2 } else { 1 }
    }
}
