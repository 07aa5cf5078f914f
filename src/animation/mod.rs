//! Chapter 12, animation. So far: the school of fish of section 12.3 and the chapter's project:
//! [`boids`] (the CPU reference of the rules), [`boids_gpu`] (the same step as compute passes
//! over two ping-pong buffers, with a counting-sort grid above a few thousand fish), [`fish`]
//! (the fish, its swinging tail), [`fish_draw`] (the school instanced, its state buffer as the
//! instance buffer) and [`school`] (the ECS shell: schools,
//! the cursor as predator); the `fish` scene and the palette's fish school.

pub mod boids;
pub mod boids_gpu;
pub mod fish;
pub mod fish_draw;
pub mod gltf_out;
mod params;
pub mod player;
pub mod poses;
mod scenes;
pub mod school;
pub mod skin;
pub mod walker;

pub use params::*;
use scenes::*;

use crate::sandbox::{
    BenchCase, ChapterSystems, Help, ParamRange, SandboxAppExt, SandboxSystems, SceneCtx,
    camera::View,
};
use bevy::prelude::*;
use bevy::render::RenderApp;

pub const ID: &str = "animation";

/// Where this process writes the glTF files the chapter generates and loads back.
pub fn generated_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("graphics-sandbox-{}", std::process::id()))
}

pub struct AnimationPlugin;

impl Plugin for AnimationPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(ID, "Animation (ch. 12)", "a school of fish (boids on the GPU), skinned and morphing glTF models")
            .params::<AnimationParams>()
            .quality("fish_count", ["150", "400", "400"])
            .params_section::<player::SkinningParams>("skinning")
            .params_section::<walker::WalkParams>("walk")
            .check(check_params)
            .scene("fish", "a school of fish in the book's basin; the cursor is a predator", build_fish_scene)
            .scene("skinning", "skeletal animation: Fig. 12.3's two-bone cylinder, or the glTF model opened with --model", player::build_scene)
            .panel(player::panel)
            .scene("walk", "pose interpolation: a walk cycle blended in the vertex shader (blue) and as glTF morph targets (orange)", walker::build_scene)
            .spawnable("walker", "Walker (pose blending)", walker::spawn_walker)
            .spawnable("fish_school", "Fish school", school::spawn_school)
            .part("school", "a school swimming in the site", build_school_part)
            .part("walker", "the skinned walker and the pose-blended one on the ground", build_walker_part)
            .shortcut("--model FILE, or drop a .gltf/.glb", "a file with skins, animations or morph targets plays in the skinning scene")
            .shortcut("Cursor over the basin", "the predator: the fish flee it (animation.chase)")
            .model_handler(player::claim_model, player::open_model)
            .bench_case(BenchCase::new("fish", "the fish scene's school", "fish", &[]))
            .bench_case(BenchCase::new("fish_16k", "16,000 fish through the GPU grid", "fish", &["animation.fish_count=16000"]))
            .systems(Update, walker::animate_walkers.after(SandboxSystems::Requests).before(SandboxSystems::Camera))
            .systems(
                Update,
                (
                    school::follow_moves,
                    school::track_predator,
                    school::resize_schools,
                    school::step_schools,
                    school::fit_bounds,
                )
                    .chain()
                    .after(SandboxSystems::Requests)
                    .before(SandboxSystems::Camera),
            );
        app.init_resource::<school::FishPredator>()
            .init_resource::<player::ModelPlayer>();
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins((
                fish_draw::FishDrawPlugin,
                MaterialPlugin::<walker::PoseMaterial>::default(),
                crate::sandbox::gpu_job::GpuJobPlugin::<boids_gpu::BoidsGpu>::default(),
            ));
            app.add_systems(
                Update,
                walker::drive_morph_walkers
                    .after(SandboxSystems::Requests)
                    .before(SandboxSystems::Camera)
                    .in_set(ChapterSystems(ID)),
            );
            app.init_gizmo_group::<player::BoneGizmos>()
                .add_systems(Startup, player::init_bone_gizmos);
            app.add_systems(
                Update,
                (school::draw_predator, player::draw_bones)
                    .after(SandboxSystems::Camera)
                    .in_set(ChapterSystems(ID)),
            );
            app.add_systems(
                Update,
                (
                    player::prepare_clips,
                    player::drive_players,
                    player::frame_model,
                )
                    .chain()
                    .after(SandboxSystems::Requests)
                    .before(SandboxSystems::Camera)
                    .in_set(ChapterSystems(ID)),
            );
        }
    }
}
