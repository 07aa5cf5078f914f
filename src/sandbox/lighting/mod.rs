//! Screen-space lighting, a service of the core owned by no chapter: a G-buffer produced
//! whenever a consumer asks for it, and one lighting pass that paints the picture from it by
//! composing documented terms, each with a neutral default.
//!
//! # Asking for it
//!
//! - [`LightingRequests`] (a main-world resource) holds the readers, by id:
//!   `ask_gbuffer(id)` / `drop_gbuffer(id)`; while any asks, every sandbox camera carries a
//!   G-buffer.
//! - [`Painted`] (a camera component, reflected) asks the lighting pass to paint that camera's
//!   view with a [`LightingStyle`], from that camera's transform and projection; it implies the
//!   camera's G-buffer. Each camera has its own: two cameras can be painted in two styles, or
//!   one painted and one not. [`paint_cameras`] puts a painter's style on a set of cameras and
//!   takes it back, leaving other painters' cameras alone.
//!
//! While nobody asks, no camera carries a G-buffer, meshes have no rows, and neither the
//! G-buffer pass nor the lighting pass runs.
//!
//! # The G-buffer
//!
//! A camera that wants one carries [`GBufferTargets`]: three Bevy images the
//! size of its target, written each frame by the G-buffer pass in the `Core3d` schedule
//! (before Bevy's main opaque pass) for every visible mesh that has positions and normals,
//! whoever spawned it:
//!
//! | target | format | contents |
//! |---|---|---|
//! | 0 `position` | rgba16f | eye-space position, w = 1; the background is (0, 0, -1000, 0), as in the book |
//! | 1 `normal` | rgba16f | eye-space unit normal (facing the eye), w = 1; background 0 |
//! | 2 `material` | rgba8 | diffuse colour (rgb) and the specular coefficient (a) |
//!
//! A mesh's material is its `StandardMaterial` base colour (specular 0.9 - 0.8 roughness), or
//! a [`GBufferColor`] on its entity, or light grey, kept in a table of rows ([`GBufferMaterials`];
//! a mesh's row is its [`GBufferRow`], rewritten only when the mesh's sources change). The row
//! reaches the shader in the mesh's `MeshTag`, marked as the G-buffer's
//! ([`gbuffer::row_tag`]), so draws still batch; a mesh that carries someone else's tag keeps
//! it, and its row goes with each of its draws instead ([`gbuffer::RowPerDraw`]: it is drawn
//! one by one).
//! Skinned meshes are skinned as Bevy does; morph targets are not applied. Meshes without
//! normals (whose shaders build their own geometry) and meshes marked
//! [`crate::sandbox::ForwardOnly`] stay out. A mesh can also give:
//! - [`GBufferTextures`]: a base-colour texture (multiplying its colour), a tangent-space
//!   normal map and a depth map for parallax occlusion mapping, sampled per pixel through a
//!   pipeline variant (needs UVs; the maps need tangents);
//! - [`GBufferCoverage`]: screen-door transparency, the G-buffer keeping about that fraction of
//!   the mesh's pixels by a 4x4 ordered dither ([`dither`]), for LoD fading.
//!
//! Shaders read the G-buffer through `#import sandbox::gbuffer::{...}`
//! (`shaders/sandbox/gbuffer_read.wgsl`: `read_gbuffer`, `GBufferSample`, `is_geometry`,
//! `dither_threshold`), loaded at startup with the render plugin. A render-world pass that
//! reads the G-buffer queries [`render::prepare::ViewGBuffer`] on the view, and runs in the
//! view's `Core3d` schedule in [`LightingSystems::Terms`], after the G-buffer pass and before
//! the lighting pass.
//!
//! # The lighting pass and its terms
//!
//! In a painted view ([`render::painted`]) the G-buffer pass writes the view's depth and the
//! meshes it draws are kept out of Bevy's opaque phases, so each is drawn once. Then one
//! full-screen pass, before Bevy's main opaque pass, paints the G-buffer's pixels (the
//! background keeps the clear colour); the forward pass draws what the G-buffer leaves out,
//! tested against its depth, so forward-only objects in front stay. A painted view renders
//! without MSAA. For each pixel of geometry the pass composes ([`terms::compose`] is the CPU
//! reference):
//!
//! ```text
//! colour = direct × visibility + (ambient × irradiance(n) + specular × reflection(r)) × occlusion
//! ```
//!
//! where `direct` is the sum over the scene's lights (up to four directional and four point
//! lights) of the style's diffuse and specular terms, `ambient` is the surface colour times the
//! style's `ambient`, `n` the world-space normal and `r` the world-space reflected view ray.
//! That is the core's shading, Phong of section 2.4 ([`Shading::Phong`]). A chapter can register
//! a shading of its own ([`LightingShadings`]: a fragment shader importing `sandbox::lighting`,
//! `shaders/sandbox/lighting_pass.wgsl`, which gives every shading the pixel's inputs, the
//! lights and Phong) and paint with it ([`Shading::Registered`], its constants in
//! [`LightingStyle::params`]); chapter 7's toon, Gooch, views and strokes are one. A name nobody
//! registered is painted with Phong, so a chapter that asks for Phong gets it whichever chapters
//! are built.
//!
//! | slot | neutral (nothing registered) | supplied by |
//! |---|---|---|
//! | visibility (screen, red) | 1 | chapter 8's shadows |
//! | occlusion (screen, red) | 1 | chapter 8's ambient occlusion |
//! | irradiance (cube, rgb, by n) | white: the style's flat ambient | chapter 9's sky |
//! | reflection (cube, rgb, by r) | black: none | chapter 9's sky |
//!
//! **How a term joins the lighting pass.** A chapter registers a texture for a slot; the pass
//! binds something in every slot every frame, so nothing in the pass changes:
//! - a main-world image: `LightingTerms::register(LightingTerm::Occlusion, "ssao", handle)`
//!   ([`LightingTerms`], a resource), and `unregister(term, "ssao")` to give the slot back;
//! - or, for a term computed in the render world (ambient occlusion at half resolution, say):
//!   every frame, `ViewTermTextures::register(view_entity, term, texture_view)`
//!   ([`render::prepare::ViewTermTextures`], a render-world resource) before
//!   `RenderSystems::PrepareBindGroups`, and write the texture in the view's `Core3d` schedule
//!   in [`LightingSystems::Terms`]. This comes before a main-world image for the same slot.
//!
//! A screen-space term may have any size (read at the pixel's relative position, nearest
//! texel) and any float format; a cube term must be filterable, with a cube view or square
//! with six layers. A texture that does not fit is refused with a warning and the neutral
//! default stays.

pub mod dither;
pub mod gbuffer;
pub mod render;
pub mod requests;
pub mod style;
pub mod terms;

pub use gbuffer::{
    GBufferColor, GBufferCoverage, GBufferCoverageComplement, GBufferMaterials, GBufferRow,
    GBufferTargets, GBufferTextures, RowPerDraw,
};
pub use requests::{LightingRequests, Painted, any_painted, paint_cameras};
pub use style::{LightingShadings, LightingStyle, Shading, ViewLighting};
pub use terms::{LightingTerm, LightingTerms};

use bevy::prelude::*;
use bevy::render::RenderApp;

/// The service's passes in each view's `Core3d` schedule, in this order, before Bevy's main
/// opaque pass (after its prepass and Bevy's SSAO).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub enum LightingSystems {
    /// The G-buffer pass (it clears the targets, then draws every mesh).
    GBuffer,
    /// Chapters' passes that add geometry of their own to the G-buffer (the forest's trees).
    Geometry,
    /// Chapters' passes that read the G-buffer and write terms.
    Terms,
    /// The lighting pass.
    Lighting,
}

/// The screen-space lighting service. Runs under `MinimalPlugins` too (requests, targets and
/// the material table are plain ECS); the passes are added when a render app exists.
pub struct LightingPlugin;

impl Plugin for LightingPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<Painted>()
            .init_resource::<LightingRequests>()
            .init_resource::<LightingTerms>()
            .init_resource::<LightingShadings>()
            .init_resource::<GBufferMaterials>()
            .add_systems(
                PostUpdate,
                (
                    gbuffer::update_rows.run_if(gbuffer::gbuffer_wanted),
                    gbuffer::clear_rows.run_if(not(gbuffer::gbuffer_wanted)),
                ),
            )
            .add_systems(
                PostUpdate,
                gbuffer::update_targets.after(bevy::transform::TransformSystems::Propagate),
            );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(render::LightingRenderPlugin);
        }
    }
}
