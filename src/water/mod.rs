//! Chapter 11, water: the wave equation on a grid ([`solver`], the CPU reference, and
//! [`gpu`], the same step as a compute shader ping-ponging two storage textures), splashes
//! from clicks and from any plugin ([`WaterSplash`]), the height field for everyone
//! ([`WaterSurface`]), and the rendering of section 11.2 ([`render`]): refraction and
//! reflection textures combined by the full Fresnel equations in `shaders/water/surface.wgsl`.

pub mod gpu;
mod panel;
mod params;
pub mod portal;
pub mod render;
mod scenes;
pub mod solver;
mod systems;

pub use params::WaterParams;
pub use systems::check_params;

use crate::sandbox::clock::FixedClock;
use crate::sandbox::gpu_job::{ChapterReadback, GpuJobPlugin};
use crate::sandbox::{BenchCase, SandboxAppExt, SandboxSystems, SceneCtx, camera::View, toast};
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::gpu_readback::{Readback, ReadbackComplete};
use solver::{Splash, WaveField};

pub const ID: &str = "water";
/// The pool: a square basin this wide (world units), the water at rest at the height of
/// [`PoolPlacement`]'s centre (y = 0 in the pool scene).
pub const POOL_SIZE: f32 = 16.0;
pub const POOL_DEPTH: f32 = 1.6;
/// The source name of the pool floor's height field.
const FLOOR_SOURCE: &str = "water.floor";

/// Splashes come as the core's [`crate::sandbox::Splash`] message, from clicks here and from
/// any chapter (particles that land, the fountain's jet).
pub use crate::sandbox::Splash as WaterSplash;

/// Where the pool stands: the centre of its water at rest. The pool scene has it at the origin;
/// a composed scene puts it at its `pool` site.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct PoolPlacement {
    pub centre: Vec3,
}

/// Is world (x, z) over the water of a pool centred at `centre`?
pub fn over_pool(centre: Vec3, x: f32, z: f32) -> bool {
    (x - centre.x).abs() < POOL_SIZE / 2.0 && (z - centre.z).abs() < POOL_SIZE / 2.0
}

/// The height field as the main world knows it (a frame or two behind the GPU), for anything
/// that floats or lands on the water.
#[derive(Resource, Debug, Clone, Default)]
pub struct WaterSurface {
    pub n: u32,
    pub h: Vec<f32>,
    /// Steps simulated so far.
    pub steps: u64,
    /// The pool is in the world.
    pub present: bool,
    /// The centre of the water at rest (see [`PoolPlacement`]).
    pub centre: Vec3,
}

impl WaterSurface {
    /// World (x, z) to cell coordinates.
    pub fn cell(&self, x: f32, z: f32) -> Vec2 {
        let n = self.n as f32;
        Vec2::new(
            ((x - self.centre.x) / POOL_SIZE + 0.5) * n - 0.5,
            ((z - self.centre.z) / POOL_SIZE + 0.5) * n - 0.5,
        )
    }

    /// Is world (x, z) over the water?
    pub fn inside(&self, x: f32, z: f32) -> bool {
        over_pool(self.centre, x, z)
    }

    /// The water's displacement from rest at world (x, z), bilinear; 0 outside the pool or
    /// before any data (the surface is at `centre.y` plus this).
    pub fn height_at(&self, x: f32, z: f32) -> f32 {
        crate::sandbox::heightfield::sample_grid(self.n, self.centre.xz(), POOL_SIZE, &self.h, x, z)
            .map_or(0.0, |(h, _)| h)
    }

    /// The surface as the core's height field (its level the water's rest height).
    pub fn field(&self) -> crate::sandbox::HeightField {
        let mut f =
            crate::sandbox::HeightField::new(self.n, self.centre.xz(), POOL_SIZE, self.h.clone());
        f.level = self.centre.y;
        f
    }
}

/// The simulation's state in the main world.
#[derive(Resource, Default)]
pub struct WaterSim {
    /// The CPU solver, used when there is no renderer (tests, `MinimalPlugins`).
    pub cpu: Option<WaveField>,
    /// The two GPU state textures; `current` holds the latest state.
    pub images: Option<[Handle<Image>; 2]>,
    pub current: usize,
    pub n: u32,
    /// Splashes waiting for the next step, in cell units.
    pub pending: Vec<Splash>,
    /// Steps a frame: the step is `dt`, at most `max_steps`, paused with `paused` (its
    /// `fixed_steps` fix the steps a frame for tests and benchmarks).
    pub clock: FixedClock,
    /// The last parameters that passed the CFL check.
    pub last_good: Option<WaterParams>,
    pub refused: Option<String>,
    readback: Option<Entity>,
}

/// Bobs on the water: its y follows the surface (plus `offset`).
#[derive(Component, Debug, Clone, Copy)]
pub struct Floating {
    pub offset: f32,
}

/// Marks the pool's water surface entity.
#[derive(Component)]
pub struct WaterBody;

pub struct WaterPlugin;

impl Plugin for WaterPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Water (ch. 11)",
            "wave-equation water on the GPU, reflected and refracted with Fresnel",
        )
        .params::<WaterParams>()
        .quality("resolution", ["256", "512", "512"])
        .quality("target_scale", ["0.35", "0.75", "1"])
        .quality("mirror_effects", ["false", "true", "true"])
        .quality("mirror_distance", ["60", "150", "400"])
        .quality("mirror_interval", ["2", "1", "1"])
        .quality("mesh_detail", ["64", "256", "256"])
        .scene(
            "pool",
            "a tiled basin of water; click or drag on it to make ripples",
            scenes::build_pool,
        )
        .part(
            "pool",
            "the pool with its water at rest at the site's centre",
            scenes::build_pool_part,
        )
        .view(
            "pool",
            "waterline",
            "just above the water, looking across it: reflection and Fresnel at grazing angles",
            View {
                focus: Vec3::new(0.0, 0.2, 0.0),
                yaw: 0.6,
                pitch: 0.07,
                distance: 13.0,
            },
        )
        .view(
            "pool",
            "above",
            "straight down onto the water: refraction of the tiles",
            View {
                focus: Vec3::ZERO,
                yaw: 0.0,
                pitch: 1.45,
                distance: 16.0,
            },
        )
        .spawnable("buoy", "Floating buoy", scenes::spawn_buoy)
        .panel(panel::panel)
        .check(check_params)
        .shortcut(
            "Click or drag on the water",
            "splash (water.splash_radius, water.splash_height)",
        )
        .shortcut("P", "pause or run the water")
        .bench_case(BenchCase::new(
            "pool",
            "the pool with reflection and refraction",
            "pool",
            &[],
        ))
        .bench_case(
            BenchCase::new("waterline", "the pool from the waterline", "pool", &[])
                .view("waterline"),
        )
        .bench_case(BenchCase::new(
            "pool_flat",
            "the pool without the reflection and refraction cameras",
            "pool",
            &["water.reflections=false"],
        ))
        .systems(
            Update,
            (
                (systems::keys, systems::click_splash)
                    .run_if(crate::sandbox::input::has_pointer_input),
                systems::refuse_unstable,
                systems::simulate,
                systems::publish_surface,
                systems::bob,
                render::follow_mesh_detail,
            )
                .chain()
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        );
        app.init_resource::<WaterSim>()
            .init_resource::<WaterSurface>()
            .init_resource::<PoolPlacement>();
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins((
                GpuJobPlugin::<gpu::WaterGpu>::default(),
                render::WaterRenderPlugin,
            ));
        }
    }
}
