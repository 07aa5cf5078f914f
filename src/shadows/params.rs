//! The chapter's parameters: the ambient occlusion's constants (every one the exercise asks to
//! experiment with is a slider).

use super::ao::AoSettings;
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
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct ShadowsParams {
    #[reflect(@Help("ambient occlusion for the lighting pass (shows in the deferred modes): off or alchemy (eq. 8.2)"))]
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
    #[reflect(@Help("AO: the depth-aware 5x5 blur of the raw AO"))]
    pub ao_blur: bool,
    #[reflect(@ParamRange::new(0.005, 0.5), @Help("AO blur: texels whose depth differs by more than this fraction are left out"))]
    pub ao_blur_depth: f32,
}

impl Default for ShadowsParams {
    fn default() -> Self {
        let s = AoSettings::default();
        Self {
            ao: AoMethod::Alchemy,
            ao_samples: s.samples,
            ao_radius: s.radius,
            ao_window: s.window_scale,
            ao_bias: s.bias,
            ao_intensity: s.intensity,
            ao_contrast: s.contrast,
            ao_half_resolution: true,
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
