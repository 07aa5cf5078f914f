//! Chapter 13, particles. So far: the stateless fountain of section 13.3 ([`stateless`], the
//! CPU reference of the vertex shader; [`fountain`], its mesh and material), stateful
//! particles of section 13.4 ([`stateful`], the CPU reference; [`gpu`], the compute pass;
//! [`emitter`], the ECS shell) with collisions against the ground, balls and the water, the
//! `fountain` scene with both side by side, and the palette's fountain and emitter; with
//! `water` on, jets splash the water where they land. Also billboards ([`billboards`]), point
//! clouds as continuous level of detail ([`points`], [`cloud`]) and the die in a box
//! ([`die`], [`die_world`]), with the `die` scene.

pub mod billboards;
pub mod cloud;
pub mod die;
pub mod die_world;
pub mod emitter;
pub mod far_trees;
pub mod fountain;
pub mod gpu;
pub mod impostors;
mod params;
pub mod points;
mod scenes;
pub mod stateful;
pub mod stateless;
mod systems;

pub use params::*;
use scenes::*;
use systems::*;

use crate::sandbox::{
    BenchCase, Help, ParamRange, SandboxAppExt, SandboxSystems, SceneCtx, camera::View,
};
use bevy::camera::visibility::NoFrustumCulling;
use bevy::prelude::*;
use bevy::render::RenderApp;
use fountain::{FountainMaterial, FountainUniform};
use stateless::Fountain;

pub const ID: &str = "particles";

/// A stateless fountain; its nozzle is at the entity's translation. The particle mesh is a
/// child.
#[derive(Component, Debug, Clone, Copy)]
pub struct StatelessFountain {
    /// Particles in its mesh.
    pub count: u32,
}

/// The particle mesh child of a fountain.
#[derive(Component)]
pub struct FountainParticles;

pub struct ParticlesPlugin;

impl Plugin for ParticlesPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Particles (ch. 13)",
            "fountains, stateful jets with collisions, billboards, point-cloud LoD and the die",
        )
        .params::<ParticlesParams>()
        .quality("count", ["15000", "50000", "200000"])
        .quality("stateful_count", ["5000", "10000", "20000"])
        .quality("cloud_points", ["25000", "50000", "100000"])
        .params_section::<die_world::DieParams>("die")
        .params_section::<cloud::CloudParams>("point cloud")
        .params_section::<billboards::BillboardParams>("billboards and impostors")
        .scene("fountain", "a stateless particle fountain", build_scene)
        .spawnable("fountain", "Fountain", spawn_fountain)
        .spawnable("emitter", "Particle emitter", emitter::spawn_emitter)
        .spawnable("die_box", "Die in a box", die_world::spawn_die_box)
        .spawnable("point_cloud", "Point-cloud object", cloud::spawn_cloud)
        .spawnable("grove", "Billboard grove", billboards::spawn_grove)
        .part(
            "fountain",
            "a fountain standing at the site",
            build_fountain_part,
        )
        .part("table", "a table with the die in its box", build_table_part)
        .panel(cloud::panel)
        .scene(
            "die",
            "cast the die: tilt the box with the arrows or a left drag, Space throws",
            build_die_scene,
        )
        .shortcut(
            "Arrows, left drag (die scene), gamepad stick",
            "tilt the die's box",
        )
        .shortcut("Space", "throw the die again")
        .shortcut(
            "Palette: Particle emitter",
            "place a stateful jet that bounces off the ground, balls and water",
        )
        .shortcut(
            "Palette: Fountain",
            "place a stateless fountain (in the pool its jet splashes the water)",
        )
        .bench_case(BenchCase::new(
            "fountain",
            "the fountain scene as it opens",
            "fountain",
            &[],
        ))
        .bench_case(BenchCase::new(
            "stateless_100k",
            "100,000 stateless particles",
            "fountain",
            &["particles.count=100000"],
        ))
        .bench_case(BenchCase::new("die", "the die in its box", "die", &[]))
        .systems(
            Update,
            (
                rebuild_meshes,
                update_materials,
                emitter::step_emitters,
                die_world::drive_dice,
                die_world::light_dice,
                cloud::update_clouds,
                billboards::update_groves,
            )
                .chain()
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        )
        .systems(
            Update,
            (
                impostors::make_impostors,
                impostors::swap_impostors,
                impostors::finish_portraits,
                impostors::drop_orphans,
                far_trees::take_far_trees,
            )
                .chain()
                .after(SandboxSystems::Camera),
        )
        .systems(
            Update,
            splash_water
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        );
        app.init_resource::<far_trees::FarForest>();
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins((
                MaterialPlugin::<FountainMaterial>::default(),
                MaterialPlugin::<emitter::StatefulMaterial>::default(),
                MaterialPlugin::<cloud::PointCloudMaterial>::default(),
                MaterialPlugin::<billboards::BillboardMaterial>::default(),
                MaterialPlugin::<die_world::DieMaterial>::default(),
                crate::sandbox::gpu_job::GpuJobPlugin::<gpu::StatefulGpu>::default(),
            ));
        } else {
            app.init_asset::<FountainMaterial>()
                .init_asset::<billboards::BillboardMaterial>();
        }
    }
}
