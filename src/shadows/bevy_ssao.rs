//! Bevy's SSAO as the lighting pass's occlusion term (`shadows.ao=bevy`), for the A/B against
//! eq. 8.2 in the same lighting. The sandbox camera gets Bevy's `ScreenSpaceAmbientOcclusion`
//! (with its depth and normal prepasses) at about `shadows.ao_samples` samples a pixel:
//! `samples / 4` slices of 2 steps a side, Bevy counting slices × steps × 2. Its denoised
//! texture is registered for the view each frame ([`ViewTermTextures`]).
//!
//! Bevy's SSAO needs MSAA off, so the view renders without it while the AO is `bevy` (a
//! painted view has none anyway: chapter 7's G-buffer holds one sample a pixel, so both halves
//! of `--ab shadows.ao=alchemy,bevy` are alike; `shadows.msaa` no longer changes anything): the
//! chapter asks the core for it ([`MsaaOff`](crate::sandbox::camera::MsaaOff)), and when the
//! AO goes the camera's MSAA is what `sandbox.msaa` and the painting say then. The prepasses
//! are put back as they were.

use super::{AoMethod, ID, ShadowsParams};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::render::prepare::ViewTermTextures;
use crate::sandbox::lighting::{LightingTerm, Painted};
use bevy::core_pipeline::prepass::{DepthPrepass, NormalPrepass};
use bevy::pbr::{
    ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel,
    ScreenSpaceAmbientOcclusionResources,
};
use bevy::prelude::*;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::{Render, RenderApp, RenderSystems};

/// Bevy's SSAO pass's GPU span (Bevy records it).
pub const SSAO_SPAN: &str = "ssao";

/// On the sandbox camera while Bevy's SSAO is the occlusion term.
#[derive(Component, Clone, Copy, Debug, ExtractComponent)]
pub struct SsaoTerm;

/// What the camera had before the chapter's AO changed it.
#[derive(Component)]
pub(super) struct AoHeld {
    depth_prepass: bool,
    normal_prepass: bool,
}

/// Bevy's SSAO settings for about `samples` samples a pixel.
pub fn ssao_settings(samples: u32) -> ScreenSpaceAmbientOcclusion {
    ScreenSpaceAmbientOcclusion {
        quality_level: ScreenSpaceAmbientOcclusionQualityLevel::Custom {
            slice_count: (samples / 4).max(1),
            samples_per_slice_side: 2,
        },
        ..default()
    }
}

type CameraQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Msaa,
        Has<DepthPrepass>,
        Has<NormalPrepass>,
        Option<&'static AoHeld>,
        Option<&'static ScreenSpaceAmbientOcclusion>,
    ),
    With<SandboxCamera>,
>;

/// MSAA off while Bevy's SSAO is on (or `shadows.msaa` is false with any AO), asked of the core
/// and set at once; Bevy's SSAO on the camera while it is `bevy`, its prepasses back as they
/// were otherwise.
pub(super) fn switch_bevy_ssao(
    mut commands: Commands,
    mut msaa_off: ResMut<crate::sandbox::camera::MsaaOff>,
    registry: Option<Res<crate::sandbox::Registry>>,
    params: Res<ShadowsParams>,
    painted: Query<(), With<Painted>>,
    cameras: CameraQuery,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
) {
    let on = registry.as_deref().is_some_and(|r| r.is_enabled(ID)) && !painted.is_empty();
    let bevy = on && params.ao == AoMethod::Bevy;
    let any = bevy || (on && params.ao != AoMethod::Off && !params.msaa);
    if any {
        msaa_off.0.insert(ID);
    } else {
        msaa_off.0.remove(ID);
    }
    for (e, msaa, depth, normal, held, ssao) in &cameras {
        let mut camera = commands.entity(e);
        if any && held.is_none() {
            camera.insert(AoHeld {
                depth_prepass: depth,
                normal_prepass: normal,
            });
        }
        if any && *msaa != Msaa::Off {
            camera.insert(Msaa::Off);
        }
        let want = ssao_settings(params.ao_samples.clamp(1, 64));
        if bevy {
            if ssao != Some(&want) {
                camera.insert((want, SsaoTerm));
            }
        } else if let Some(held) = held {
            if ssao.is_some() {
                camera.remove::<(ScreenSpaceAmbientOcclusion, SsaoTerm)>();
                if !held.depth_prepass {
                    camera.remove::<DepthPrepass>();
                }
                if !held.normal_prepass {
                    camera.remove::<NormalPrepass>();
                }
            }
            if !any {
                camera.remove::<AoHeld>();
            }
        }
    }
    if !bevy && let Some(mut store) = store {
        crate::sandbox::gpu_job::clear_spans(store.bypass_change_detection(), &[SSAO_SPAN]);
    }
}

/// The render world's half: Bevy's denoised SSAO texture as the view's occlusion term.
pub struct BevySsaoPlugin;

impl Plugin for BevySsaoPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<SsaoTerm>::default());
        if let Some(render) = app.get_sub_app_mut(RenderApp) {
            render.add_systems(
                Render,
                register_ssao.in_set(RenderSystems::PrepareResourcesFlush),
            );
        }
    }
}

fn register_ssao(
    views: Query<(Entity, &ScreenSpaceAmbientOcclusionResources), With<SsaoTerm>>,
    mut terms: ResMut<ViewTermTextures>,
) {
    for (e, ssao) in &views {
        terms.register(
            e,
            LightingTerm::Occlusion,
            ssao.screen_space_ambient_occlusion_texture
                .default_view
                .clone(),
        );
    }
}
