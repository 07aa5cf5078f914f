//! Chapter 9, the sky: Preetham's skylight ([`preetham`]), the sun's position from a place
//! and a time ([`sun`]) and the sky's irradiance by Monte Carlo ([`irradiance`]) as plain
//! math, each the CPU reference of a shader. The plugin drives the core's sun (direction,
//! light and colour through the atmosphere) and the background and fog colour from them;
//! `h` / `H` and a time-lapse move the time; `sandbox sky --json` prints the model's numbers.
//! [`render`] keeps the sky cube and the irradiance cube, made on the GPU by the jobs of
//! [`gpu`] (on the CPU without a render app) and handed to the lighting pass as its reflection
//! and irradiance terms (eq. 9.9, term by term with `sky.terms`); [`background_render`] draws
//! the sky behind every scene by the inverse projection-view ([`background`]), or either cube
//! in latitude-longitude layout. While on, the cameras render in HDR with tone mapping. It
//! starts switched off (it changes every scene): `--set sky.enabled=true`.

pub mod background;
pub mod background_render;
pub mod cli;
pub mod cubemap;
pub mod gpu;
pub mod irradiance;
mod panel;
mod params;
pub mod preetham;
pub mod render;
mod scenes;
pub mod sun;
pub mod systems;

pub use background::Background;
pub use params::{SkyModel, SkyParams, SkyTerms, SkyTonemapping};

use crate::sandbox::camera::View;
use crate::sandbox::gpu_job::GpuJobPlugin;
use crate::sandbox::{BenchCase, SandboxAppExt, SandboxSystems};
use bevy::prelude::*;

pub const ID: &str = "sky";

/// The shader module `sky::model`, kept loaded for the cube shaders that import it.
#[derive(Resource)]
pub struct SkyShaders(pub Handle<bevy::shader::Shader>);

pub struct SkyPlugin;

impl Plugin for SkyPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Sky (ch. 9)",
            "Preetham skylight, the sun from a place and a time, sky irradiance (eq. 9.9)",
        )
        .starts_off()
        .params::<SkyParams>()
        .quality("cube_resolution", ["32", "64", "64"])
        .panel(panel::panel)
        .scene(
            "sky",
            "the default scene under the sky (loading it switches the sky on)",
            scenes::build_sky_scene,
        )
        .part(
            "sky",
            "the sky switched on, its sun moving through the afternoon",
            scenes::build_sky_part,
        )
        .view(
            "sky",
            "sky_up",
            "looking up at the sky, towards the north (east on the right)",
            View {
                focus: Vec3::new(0.0, 6.0, 0.0),
                yaw: 0.0,
                pitch: -0.4,
                distance: 12.0,
            },
        )
        .shortcut("h / H", "sky: half an hour on / back")
        .bench_case(BenchCase::new(
            "sky",
            "the default scene under the sky (cubes built once)",
            "sky",
            &[],
        ))
        .bench_case(BenchCase::new(
            "sky_lapse",
            "a time-lapse: the sky cube (64) rebuilt and the irradiance (16 samples) restarted every frame",
            "sky",
            &["sky.time_lapse=true", "sky.day_seconds=5"],
        ))
        .bench_case(BenchCase::new(
            "sky_lapse_fine",
            "the time-lapse with a 256 sky cube and 256 irradiance samples a frame",
            "sky",
            &[
                "sky.time_lapse=true",
                "sky.day_seconds=5",
                "sky.cube_resolution=256",
                "sky.irradiance_samples_per_frame=256",
            ],
        ))
        .subcommand(
            "sky",
            "the sky model's numbers as JSON: sandbox sky --help",
            cli::run,
        )
        .systems(
            Update,
            (
                systems::keys_and_time_lapse,
                systems::drive_sun,
                systems::hdr_cameras,
                render::update_cubes,
            )
                .chain()
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        );
        if app.get_sub_app(bevy::render::RenderApp).is_some() {
            app.add_plugins((
                GpuJobPlugin::<gpu::SkyCubesGpu>::default(),
                background_render::SkyBackgroundPlugin,
            ));
            // The WGSL module the cube shaders import, kept loaded.
            if let Some(server) = app.world().get_resource::<AssetServer>() {
                let model = server.load::<bevy::shader::Shader>(gpu::MODEL_SHADER);
                app.insert_resource(SkyShaders(model));
            }
        }
        app.init_resource::<ClearColor>().add_systems(
            Update,
            (systems::give_back_when_off, render::remove_cubes).after(SandboxSystems::Requests),
        );
    }
}
