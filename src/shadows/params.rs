//! The chapter's parameters: the shadow map's and the ambient occlusion's constants (every one
//! the exercise asks to experiment with is a slider).

use super::ao::AoSettings;
use super::shadow_map::Kernel;
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

/// Which ambient occlusion the lighting pass gets.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AoMethod {
    /// None: the occlusion term stays 1.
    Off,
    /// The book's eq. 8.2 (Alchemy AO) from the G-buffer.
    #[default]
    Alchemy,
    /// Bevy's SSAO (its compute passes from its depth and normal prepasses, `shadows.ao_samples`
    /// directions-times-steps), as the same occlusion term.
    Bevy,
}

/// Whose shadows the sun casts.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadowMethod {
    /// None: the visibility term stays 1 and Bevy's shadow maps are off.
    Off,
    /// The book's shadow map (section 8.1) as the lighting pass's visibility term; Bevy's
    /// own shadow maps are off, so they are not paid twice.
    #[default]
    Ours,
    /// Bevy's cascaded shadow maps with its filtering, shown by Bevy's forward renderer
    /// (the lighting pass stands aside for it).
    Bevy,
}

/// How the shadow map's box is fitted.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadowFit {
    /// Around the whole scene's bounds.
    Scene,
    /// Around the view out to `shadows.distance`, reaching back to the scene's casters.
    #[default]
    View,
}

/// The PCF kernel (`shadows.pcf`).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Pcf {
    /// One compare at the nearest texel (hard, blocky).
    Nearest,
    /// The comparison sampler's 2x2 hardware PCF.
    Hardware,
    /// 3x3 hardware taps.
    #[default]
    Three,
    /// 5x5 hardware taps.
    Five,
    /// 16 hardware taps on a Poisson disc `shadows.pcf_radius` texels wide.
    Poisson,
}

impl Pcf {
    pub fn kernel(self) -> Kernel {
        match self {
            Pcf::Nearest => Kernel::Nearest,
            Pcf::Hardware => Kernel::Hardware,
            Pcf::Three => Kernel::Box3,
            Pcf::Five => Kernel::Box5,
            Pcf::Poisson => Kernel::Poisson,
        }
    }
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct ShadowsParams {
    #[reflect(@Help("the sun's shadows: off, ours (the book's shadow map in the lighting pass) or bevy (Bevy's cascaded shadow maps, forward)"))]
    pub method: ShadowMethod,
    #[reflect(@ParamRange::new(256.0, 8192.0), @Help("shadow map: texels a side"))]
    pub resolution: u32,
    #[reflect(@Help("shadow map box: around the scene or around the view out to the distance"))]
    pub fit: ShadowFit,
    #[reflect(@ParamRange::new(2.0, 500.0), @Help("shadow map: how far from the eye the view fit reaches"))]
    pub distance: f32,
    #[reflect(@ParamRange::new(0.0, 0.5), @Help("shadow map: the constant depth bias, world units"))]
    pub bias: f32,
    #[reflect(@ParamRange::new(0.0, 8.0), @Help("shadow map: the slope-scaled bias, texels of rise at the surface's slope to the light"))]
    pub slope_bias: f32,
    #[reflect(@Help("shadow map filtering: nearest, hardware (2x2), three (3x3), five (5x5) or poisson"))]
    pub pcf: Pcf,
    #[reflect(@ParamRange::new(0.5, 8.0), @Help("Poisson PCF: the disc's radius in texels"))]
    pub pcf_radius: f32,
    #[reflect(@Help("show the shadow map in the bottom-left corner"))]
    pub show_map: bool,
    #[reflect(@Help("ambient occlusion for the lighting pass (shows in the deferred modes): off, alchemy (eq. 8.2) or bevy (Bevy's SSAO; the view then renders without MSAA)"))]
    pub ao: AoMethod,
    #[reflect(@ParamRange::new(1.0, 64.0), @Help("AO: disc points a pixel, N"))]
    pub ao_samples: u32,
    #[reflect(@ParamRange::new(0.02, 5.0), @Help("AO: the world radius R of eq. 8.2"))]
    pub ao_radius: f32,
    #[reflect(@ParamRange::new(0.1, 4.0), @Help("AO: the window radius as a multiple of R projected at the pixel's depth (so it shrinks with distance)"))]
    pub ao_window: f32,
    #[reflect(@ParamRange::new(0.0, 0.3), @Help("AO: beta, the small brightening of eq. 8.2"))]
    pub ao_bias: f32,
    #[reflect(@ParamRange::new(0.0, 4.0), @Help("AO: intensity, scaling the occlusion sum"))]
    pub ao_intensity: f32,
    #[reflect(@ParamRange::new(0.25, 4.0), @Help("AO: contrast, the exponent on A"))]
    pub ao_contrast: f32,
    #[reflect(@Help("AO: at half the view's resolution (the book's choice; off: full)"))]
    pub ao_half_resolution: bool,
    #[reflect(@Help("no effect now: the AO runs only in a painted view, which renders without MSAA (kept so that old command lines still work)"))]
    pub msaa: bool,
    #[reflect(@Help("AO: the depth-aware 5x5 blur of the raw AO"))]
    pub ao_blur: bool,
    #[reflect(@ParamRange::new(0.005, 0.5), @Help("AO blur: texels whose depth differs by more than this fraction are left out"))]
    pub ao_blur_depth: f32,
}

impl Default for ShadowsParams {
    fn default() -> Self {
        let s = AoSettings::default();
        Self {
            method: ShadowMethod::Ours,
            resolution: 2048,
            fit: ShadowFit::View,
            distance: 40.0,
            bias: 0.02,
            slope_bias: 1.5,
            pcf: Pcf::Three,
            pcf_radius: 2.5,
            show_map: false,
            ao: AoMethod::Alchemy,
            ao_samples: s.samples,
            ao_radius: s.radius,
            ao_window: s.window_scale,
            ao_bias: s.bias,
            ao_intensity: s.intensity,
            ao_contrast: s.contrast,
            ao_half_resolution: true,
            msaa: true,
            ao_blur: true,
            ao_blur_depth: 0.05,
        }
    }
}

impl ShadowsParams {
    pub fn ao_settings(&self) -> AoSettings {
        AoSettings {
            samples: self.ao_samples.clamp(1, 64),
            radius: self.ao_radius,
            window_scale: self.ao_window,
            bias: self.ao_bias,
            intensity: self.ao_intensity,
            contrast: self.ao_contrast,
        }
    }
}
