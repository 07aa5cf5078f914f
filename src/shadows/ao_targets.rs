//! The ambient occlusion's main-world side: while the chapter is on, AO is `alchemy` and the
//! lighting pass paints, the sandbox camera carries [`AoTargets`] (the raw and the blurred AO,
//! Bevy images at half or full the G-buffer's size, so tests can read them back) and the
//! blurred image is the lighting pass's occlusion term; otherwise neither exists.

use super::ao::AoSettings;
use super::{AoMethod, ID, ShadowsParams};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{
    GBufferTargets, LightingRequests, LightingTerm, LightingTerms, Painted,
};
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::render_resource::{ShaderType, TextureFormat, TextureUsages};

/// `ao.wgsl`'s `Ao`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ShaderType)]
pub struct AoUniform {
    pub clip_y: f32,
    pub width: f32,
    pub height: f32,
    pub samples: u32,
    pub radius: f32,
    pub window_scale: f32,
    pub bias: f32,
    pub intensity: f32,
    pub contrast: f32,
    pub depth_tolerance: f32,
    pub blur_off: u32,
    pub _pad: u32,
}

impl AoUniform {
    /// The constants for a G-buffer of `size` pixels seen through a projection whose (1, 1) is
    /// `clip_y`.
    pub fn new(s: &AoSettings, clip_y: f32, size: UVec2, blur: bool, depth_tolerance: f32) -> Self {
        Self {
            clip_y,
            width: size.x as f32,
            height: size.y as f32,
            samples: s.samples,
            radius: s.radius,
            window_scale: s.window_scale,
            bias: s.bias,
            intensity: s.intensity,
            contrast: s.contrast,
            depth_tolerance,
            blur_off: u32::from(!blur),
            _pad: 0,
        }
    }
}

/// A camera's AO images and constants.
#[derive(Component, Clone, Debug, ExtractComponent)]
pub struct AoTargets {
    /// Eq. 8.2 per texel (red).
    pub raw: Handle<Image>,
    /// After the depth-aware blur: the occlusion term.
    pub blurred: Handle<Image>,
    pub size: UVec2,
    pub uniform: AoUniform,
}

/// The AO's texel format.
pub const AO_FORMAT: TextureFormat = TextureFormat::R16Float;

fn target(images: &mut Assets<Image>, size: UVec2) -> Handle<Image> {
    let mut image = Image::new_target_texture(size.x, size.y, AO_FORMAT, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC | TextureUsages::TEXTURE_BINDING;
    images.add(image)
}

/// Is AO wanted: the chapter on, `alchemy`, and someone painting with the lighting pass.
fn wanted(
    registry: Option<&crate::sandbox::Registry>,
    params: &ShadowsParams,
    painted: bool,
) -> bool {
    registry.is_some_and(|r| r.is_enabled(ID)) && params.ao == AoMethod::Alchemy && painted
}

/// Asks for the G-buffer, keeps the camera's AO images sized and their constants current, and
/// registers the occlusion term; gives all of it back when AO is not wanted.
pub(super) fn update_ao(
    mut commands: Commands,
    registry: Option<Res<crate::sandbox::Registry>>,
    params: Res<ShadowsParams>,
    mut requests: ResMut<LightingRequests>,
    painted: Query<(), With<Painted>>,
    mut terms: ResMut<LightingTerms>,
    mut images: ResMut<Assets<Image>>,
    mut cameras: Query<
        (
            Entity,
            &Camera,
            Option<&GBufferTargets>,
            Option<&mut AoTargets>,
        ),
        With<SandboxCamera>,
    >,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
) {
    if !wanted(registry.as_deref(), &params, !painted.is_empty()) {
        // Touch the shared resources only when there is something to give back, so an idle
        // chapter marks nothing changed (and nothing is extracted again) frame after frame.
        if requests.reads(ID) {
            requests.drop_gbuffer(ID);
        }
        if terms.provider(LightingTerm::Occlusion) == Some(ID) {
            terms.unregister(LightingTerm::Occlusion, ID);
        }
        // The passes stop, and their times leave the overlay.
        if let Some(mut store) = store {
            crate::sandbox::gpu_job::clear_spans(
                store.bypass_change_detection(),
                &[super::ao_render::AO_SPAN, super::ao_render::BLUR_SPAN],
            );
        }
        for (e, _, _, ao) in &cameras {
            if ao.is_some() {
                commands.entity(e).remove::<AoTargets>();
            }
        }
        return;
    }
    if !requests.reads(ID) {
        requests.ask_gbuffer(ID);
    }
    let s = params.ao_settings();
    for (e, camera, gbuffer, ao) in &mut cameras {
        let Some(g) = gbuffer else { continue };
        let size = if params.ao_half_resolution {
            (g.size / 2).max(UVec2::ONE)
        } else {
            g.size.max(UVec2::ONE)
        };
        let uniform = AoUniform::new(
            &s,
            camera.clip_from_view().y_axis.y,
            g.size,
            params.ao_blur,
            params.ao_blur_depth,
        );
        match ao {
            Some(mut ao) if ao.size == size => {
                if ao.uniform != uniform {
                    ao.uniform = uniform;
                }
            }
            _ => {
                let ao = AoTargets {
                    raw: target(&mut images, size),
                    blurred: target(&mut images, size),
                    size,
                    uniform,
                };
                commands.entity(e).insert(ao);
            }
        }
    }
    let blurred = cameras
        .iter()
        .find_map(|(_, _, _, ao)| ao.map(|a| a.blurred.clone()));
    match blurred {
        Some(b) if terms.image(LightingTerm::Occlusion) != Some(&b) => {
            terms.register(LightingTerm::Occlusion, ID, b);
        }
        None if terms.provider(LightingTerm::Occlusion) == Some(ID) => {
            terms.unregister(LightingTerm::Occlusion, ID);
        }
        _ => {}
    }
}
