//! Chapter 2, the pipeline, made visible. Chapter 2 has no exercise project: its plugin is a
//! set of live demonstrations of the chapter's figures. So far:
//!
//! - [`transform`]: section 2.2.1's S, R and T, composed in any order (Fig. 2.4), and the robot
//!   arm of Fig. 2.3 as a chain of model matrices; scene `transforms` shows both ([`scenes`]).
//! - [`view`]: the eye basis and the view matrix (eqs. 2.1 to 2.4), the viewport (eq. 2.7).
//! - [`projection`]: O, eq. 2.5's perspective and an oblique projection, to wgpu's depth range
//!   and reverse Z.
//! - [`depth`]: window depth and the depth buffer's resolution per format (section 2.3.4).
//! - [`raster`]: barycentric coordinates (eq. 2.8), affine and perspective-correct
//!   interpolation (eqs. 2.9 to 2.11), a CPU rasterizer of a checkered quad.
//! - [`mip`]: the box-filtered mipmap pyramid, bilinear interpolation (eq. 2.15), a pixel's
//!   footprint, trilinear and anisotropic levels (section 2.5.1).
//!
//! - [`depth_scene`] and [`depth_render`]: scene `depth` (Figs. 2.13 and 2.14), the red cube in
//!   front of the blue one drawn by a pass of our own with eq. 2.5's projection into a depth
//!   buffer of the chosen format, the depth test on or off.
//!
//! The scenes for projection, interpolation, texture filtering and anti-aliasing (drawn by
//! passes of our own) are still to come: the functional core above is their CPU reference.

pub mod depth;
pub mod depth_render;
pub mod depth_scene;
pub mod mip;
mod panel;
mod params;
pub mod projection;
pub mod raster;
pub mod scenes;
mod systems;
pub mod transform;
pub mod view;

pub use depth_scene::{DepthFormatChoice, DepthParams};
pub use params::{PipelineParams, TransformOrder};

use crate::sandbox::{SandboxAppExt, SandboxSystems};
use bevy::prelude::*;
use bevy::render::RenderApp;

pub const ID: &str = "pipeline";

pub struct PipelinePlugin;

impl Plugin for PipelinePlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Pipeline (ch. 2)",
            "the order of transformations, the robot arm's chain of model matrices",
        )
        .params::<PipelineParams>()
        .params_section::<DepthParams>("depth buffer (Figs. 2.13, 2.14)")
        .scene(
            "transforms",
            "Fig. 2.4's box scaled, rotated and translated in three orders, a fourth in pipeline.order, and Fig. 2.3's robot arm",
            scenes::build_transforms,
        )
        .view(
            "transforms",
            "robot_arm",
            "the robot arm holding its teapot (Fig. 2.3)",
            crate::sandbox::camera::View {
                focus: scenes::ARM_BASE + Vec3::Y * 2.2,
                yaw: 0.5,
                pitch: 0.25,
                distance: 8.0,
            },
        )
        .scene(
            "depth",
            "Fig. 2.14's red cube in front of a blue one, drawn with eq. 2.5 into a depth buffer of pipeline.depth_format, the depth test on or off (Fig. 2.13)",
            depth_scene::build_depth,
        )
        .panel(panel::panel)
        .systems(
            Update,
            systems::sync_transforms
                .after(SandboxSystems::Requests)
                .before(SandboxSystems::Camera),
        );
        // Not in the chapter's set: it also takes the pass's inputs off when the chapter goes.
        app.add_systems(
            PostUpdate,
            depth_scene::update_views.after(bevy::transform::TransformSystems::Propagate),
        );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(depth_render::DepthDemoRenderPlugin);
            app.add_systems(
                Update,
                systems::draw_guides
                    .after(SandboxSystems::Camera)
                    .in_set(crate::sandbox::ChapterSystems(ID)),
            );
        }
    }
}
