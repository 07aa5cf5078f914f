//! Chapter 7, deferred shading and non-photorealistic rendering.
//!
//! The G-buffer and the full-screen lighting pass are the core's screen-space lighting
//! service ([`crate::sandbox::lighting`], where the G-buffer's layout is documented; chapters 8
//! and 9 read the same G-buffer and add their terms to the same pass). This chapter is one of
//! its consumers: it registers a shading of its own with the pass ([`shading`],
//! `shaders/deferred/shading.wgsl`), and while `deferred.mode` is not `off` paints the sandbox
//! cameras with it ([`lighting`]): deferred Phong, toon, Gooch, views of each G-buffer
//! component, or edges only, each with the Laplacian strokes of section 7.2 on depth and
//! normals ([`npr`] is their CPU reference). In a painted view the meshes go through one geometry pass, the
//! G-buffer's, which writes the view's depth; Bevy's forward pass then draws only what the
//! G-buffer leaves out (particles, water, the sky, the fish, `ForwardOnly` meshes), tested
//! against that depth, so forward-only objects in front of G-buffer geometry stay in the
//! picture. A painted view renders without MSAA (section 7.1.3). The `gbuffer` and `lighting`
//! passes show their GPU times in the overlay beside Bevy's `main_opaque_pass_3d`.

pub mod lighting;
pub mod npr;
mod params;
mod scenes;
pub mod shading;
mod systems;

pub use params::*;
use scenes::*;
use systems::*;

use crate::sandbox::{
    BenchCase, Help, ParamRange, SandboxAppExt, SandboxSystems, SceneCtx, camera::View,
    chapter_enabled,
};
use bevy::prelude::*;

pub const ID: &str = "deferred";

pub struct DeferredPlugin;

impl Plugin for DeferredPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(ID, "Deferred shading (ch. 7)", "a G-buffer of every mesh, then Phong, toon or Gooch from it, with Laplacian edge strokes")
            .params::<DeferredParams>()
            .scene("toon", "toon shading with silhouette and crease strokes (Fig. 7.7)", build_toon_scene)
            .shortcut("M", "next deferred mode (off, Phong, toon, Gooch, the G-buffer views, edges)")
            .bench_case(BenchCase::new("forward", "the toon scene drawn forward (deferred off)", "toon", &["deferred.mode=off"]))
            .bench_case(BenchCase::new("toon", "the toon scene through the G-buffer and the toon pass", "toon", &["deferred.mode=toon"]))
            .systems(Update, (next_mode.run_if(crate::sandbox::input::has_pointer_input), lighting::request_lighting).chain().after(SandboxSystems::Requests));
        app.add_systems(
            Update,
            lighting::release_lighting.run_if(not(chapter_enabled(ID))),
        );
        shading::register(app);
    }
}
