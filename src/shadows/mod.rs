//! Chapter 8, shadows and ambient occlusion, both as terms of the core's lighting pass:
//! - the shadow map of section 8.1 ([`shadow_map`] is its plain math; [`shadow_targets`] the
//!   box, the casters and the sun camera; [`shadow_render`] the depth pass and the visibility
//!   pass) as the visibility term, multiplying the direct light;
//! - the ambient occlusion of section 8.3, the book's eq. 8.2 after Alchemy AO ([`ao`] is its
//!   CPU reference), from the G-buffer at half resolution with a depth-aware blur
//!   ([`ao_render`], [`ao_targets`]) as the occlusion term, multiplying the ambient light;
//! - Bevy's own in the same places, for the A/B: its cascaded shadow maps ([`bevy_shadows`])
//!   and its SSAO ([`bevy_ssao`]).

pub mod ao;
pub mod ao_render;
pub mod ao_targets;
pub mod bevy_shadows;
pub mod bevy_ssao;
mod params;
pub mod scenes;
pub mod shadow_map;
pub mod shadow_render;
pub mod shadow_targets;

pub use params::{AoMethod, Pcf, ShadowFit, ShadowMethod, ShadowsParams};

use crate::sandbox::camera::View;
use crate::sandbox::{BenchCase, SandboxAppExt};
use bevy::prelude::*;

pub const ID: &str = "shadows";

pub struct ShadowsPlugin;

impl Plugin for ShadowsPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(
            ID,
            "Shadows and AO (ch. 8)",
            "the shadow map of section 8.1 with PCF and Alchemy AO (eq. 8.2), in the deferred modes; A/B against Bevy's shadows and SSAO",
        )
        .params::<ShadowsParams>()
        .quality("resolution", ["512", "2048", "2048"])
        .quality("ao_samples", ["8", "16", "16"])
        .scene(
            "ao",
            "blocks in a corner under deferred Phong, to see the ambient occlusion (Fig. 8.1's idea)",
            scenes::build_ao_scene,
        )
        .scene(
            "shadows",
            "a box, a column, a sphere and a ring on a plane in a low sun, to see the shadow map's bias and PCF",
            scenes::build_shadows_scene,
        )
        .scene(
            "shadow_box",
            "one box on a plane in a low sun: the simplest shadow",
            scenes::build_shadow_box_scene,
        )
        .view(
            "ao",
            "ao_corner",
            "close to the corner where the blocks meet the walls",
            View {
                focus: Vec3::new(-2.0, 0.5, -2.0),
                yaw: 0.7,
                pitch: 0.35,
                distance: 6.0,
            },
        )
        .bench_case(BenchCase::new(
            "ao",
            "the ao scene with eq. 8.2 at half resolution and the blur",
            "ao",
            &[],
        ))
        .bench_case(BenchCase::new(
            "ao_off",
            "the ao scene without ambient occlusion",
            "ao",
            &["shadows.ao=off"],
        ))
        .bench_case(BenchCase::new(
            "ao_no_msaa",
            "the ao scene with eq. 8.2 and MSAA off, like for like with ao_bevy",
            "ao",
            &["shadows.msaa=false"],
        ))
        .bench_case(BenchCase::new(
            "ao_bevy",
            "the ao scene with Bevy's SSAO at 16 samples instead (it turns MSAA off)",
            "ao",
            &["shadows.ao=bevy"],
        ))
        .bench_case(BenchCase::new(
            "map",
            "the shadows scene: our 2048 map, 3x3 PCF, AO on",
            "shadows",
            &[],
        ))
        .bench_case(BenchCase::new(
            "map_poisson_4096",
            "our map at 4096 with the 16-tap Poisson disc",
            "shadows",
            &["shadows.resolution=4096", "shadows.pcf=poisson"],
        ))
        .bench_case(BenchCase::new(
            "map_bevy",
            "Bevy's cascaded shadow maps as the visibility term instead",
            "shadows",
            &["shadows.method=bevy"],
        ))
        .bench_case(BenchCase::new(
            "map_off",
            "the shadows scene without shadows",
            "shadows",
            &["shadows.method=off"],
        ))
        .bench_case(BenchCase::new(
            "ao_full_64",
            "eq. 8.2 at full resolution with 64 samples",
            "ao",
            &["shadows.ao_half_resolution=false", "shadows.ao_samples=64"],
        ));
        // Runs whether the chapter is on or off: off, it gives the G-buffer and the term back.
        app.init_resource::<shadow_targets::ShadowState>()
            .init_resource::<shadow_targets::ShadowCasters>();
        app.add_systems(
            PostUpdate,
            (
                ao_targets::update_ao.before(bevy::transform::TransformSystems::Propagate),
                (
                    shadow_targets::switch_bevy_shadows,
                    bevy_ssao::switch_bevy_ssao,
                    shadow_targets::request_gbuffer.after(ao_targets::update_ao),
                )
                    .before(bevy::transform::TransformSystems::Propagate),
                shadow_targets::update_shadows
                    .in_set(bevy::camera::visibility::VisibilitySystems::CheckVisibility),
            ),
        );
        if app.get_sub_app(bevy::render::RenderApp).is_some() {
            app.add_plugins((
                ao_render::AoRenderPlugin,
                shadow_render::ShadowRenderPlugin,
                bevy_shadows::BevyShadowsPlugin,
                bevy_ssao::BevySsaoPlugin,
            ));
        }
    }
}
