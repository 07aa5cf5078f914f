//! Chapter 3, getting started: a model on a turntable, spun with the mouse, shaded by the
//! textbook Phong model per vertex or per fragment, with the single-pass wireframe.
//!
//! - [`phong`]: eq. 2.14 on the CPU (the shader's reference).
//! - [`wire`]: window-space edge distances, and why per-corner attributes replace the book's
//!   geometry shader.
//! - [`models`]: the default knot and sphere, and OBJ/glTF loading.
//! - [`material`]: the `PhongMaterial` and its mesh layout; `shaders/intro/phong.wgsl`.

pub mod material;
pub mod models;
mod params;
pub mod phong;
pub mod wire;
pub use params::*;
mod panel;
use panel::*;
mod scenes;
pub use scenes::*;
mod systems;
pub use systems::*;
mod open;
use open::*;
pub use open::{Loading, ModelLoad};

use crate::sandbox::{SandboxAppExt, SandboxSystems};
use bevy::prelude::*;
use bevy::render::RenderApp;
use material::PhongMaterial;
use models::MeshData;

pub const ID: &str = "intro";

/// Where the turntable model sits.
pub const TURNTABLE_CENTER: Vec3 = Vec3::new(0.0, 1.4, 0.0);

/// The model on the turntable.
#[derive(Component)]
pub struct Turntable;

/// The small bulb that shows where the light is.
#[derive(Component)]
pub struct LightMarker;

/// A model opened from a file, which replaces the built-in one until the `model` parameter
/// changes.
#[derive(Resource, Default, Clone)]
pub struct OpenedModel(pub Option<(String, MeshData)>);

pub struct IntroPlugin;

impl Plugin for IntroPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Intro (ch. 3)",
            "Phong per vertex and per fragment, single-pass wireframe",
        )
        .params::<IntroParams>()
        .scene(
            "intro",
            "a model on a turntable, Phong-shaded; drag it to spin it",
            build_scene,
        )
        .spawnable("phong_knot", "Phong knot", spawn_knot)
        .part(
            "turntable",
            "the turntable's Phong model on a plinth",
            build_turntable_part,
        )
        .spawnable("phong_sphere", "Phong sphere", spawn_sphere)
        .panel(panel)
        .shortcut("W", "wireframe on/off (every mesh with the Phong material)")
        .shortcut("V", "shading per vertex / per fragment")
        .shortcut("Left drag on the model", "spin it (trackball)")
        .shortcut("Drop a .gltf/.glb/.obj file", "put it on the turntable")
        .model_handler(claim_model, open_model)
        .systems(
            Update,
            (
                keys.run_if(crate::sandbox::input::has_pointer_input),
                swap_builtin_model,
                sync_materials,
                place_light_marker,
                (
                    trackball.run_if(crate::sandbox::input::has_pointer_input),
                    turntable_spin,
                )
                    .chain(),
            )
                .chain()
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        );
        // Not in the chapter's set: a file that was loading when the chapter was switched off
        // still finishes (and `Busy` empties).
        app.add_systems(Update, finish_model_loads.after(SandboxSystems::Requests))
            .init_resource::<OpenedModel>()
            .init_resource::<ModelLoad>()
            .init_resource::<Trackball>();
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(MaterialPlugin::<PhongMaterial>::default());
        } else {
            // No renderer (tests): the materials are plain data.
            app.init_asset::<PhongMaterial>();
        }
    }
}
