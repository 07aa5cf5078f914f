//! The sky's parameters: the place, the day and time, the atmosphere and the exposure.

use super::background::Background;
use super::sun::Place;
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

/// Which terms of eq. 9.9 the sky gives the lighting pass, term by term, for the book's "more
/// and more terms added" pictures (`--ab sky.terms=sun,all`).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum SkyTerms {
    /// The sun alone (direct diffuse and specular); ambient and reflection stay flat.
    Sun,
    /// Plus the sky's irradiance as the ambient term, E_sky(n_w).
    Irradiance,
    /// Plus the sky in the specular reflection, L_sky(r_w): all of eq. 9.9.
    #[default]
    All,
}

/// The sky to light with.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SkyModel {
    /// Preetham et al.'s daylight for the place, time and turbidity.
    #[default]
    Preetham,
    /// The same radiance (1) everywhere: the furnace test, whose irradiance map must come out
    /// as pi everywhere (stored as E / pi, so white).
    Uniform,
}

/// The tone mapping from the HDR image to the screen while the sky is on (Bevy's operators).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SkyTonemapping {
    /// Clipped at 1.
    None,
    Reinhard,
    /// Narkowicz's fit of ACES.
    #[default]
    Aces,
    Agx,
    /// Tomasz Stachowiak's (Bevy's default): neutral, desaturates bright colours.
    Tony,
    Filmic,
}

impl SkyTonemapping {
    pub fn bevy(self) -> bevy::core_pipeline::tonemapping::Tonemapping {
        use bevy::core_pipeline::tonemapping::Tonemapping as T;
        match self {
            SkyTonemapping::None => T::None,
            SkyTonemapping::Reinhard => T::Reinhard,
            SkyTonemapping::Aces => T::AcesFitted,
            SkyTonemapping::Agx => T::AgX,
            SkyTonemapping::Tony => T::TonyMcMapface,
            SkyTonemapping::Filmic => T::BlenderFilmic,
        }
    }
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct SkyParams {
    #[reflect(@Help("the sky: preetham (the place, the time, the turbidity) or uniform (radiance 1 everywhere: the furnace test)"))]
    pub model: SkyModel,
    #[reflect(@Help("the background: the sky cube or the irradiance cube (Part 2's debugging view)"))]
    pub background: Background,
    #[reflect(@Help("the background over the whole view in latitude-longitude layout (Fig. 9.5, 9.6): azimuth across from north, zenith at the top"))]
    pub lat_long: bool,
    #[reflect(@Help("the terms of eq. 9.9 given to the lighting pass (deferred modes): sun, irradiance (+ sky ambient), all (+ sky reflection)"))]
    pub terms: SkyTerms,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("the sky's specular reflection, rho_s L_sky(r_w) of eq. 9.9, times this (the book's extra specular reflectance coefficient)"))]
    pub reflection: f32,
    #[reflect(@ParamRange::new(-90.0, 90.0), @Help("latitude, degrees (north positive)"))]
    pub latitude: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("longitude, degrees (east positive)"))]
    pub longitude: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("the time zone's standard meridian, degrees (east positive, 15 an hour)"))]
    pub meridian: f32,
    #[reflect(@ParamRange::new(1.0, 365.0), @Help("day of the year (Julian day, 1 to 365)"))]
    pub day: f32,
    #[reflect(@ParamRange::new(0.0, 24.0), @Help("local standard time, hours (h / H: half an hour on / back)"))]
    pub time: f32,
    #[reflect(@ParamRange::new(1.7, 10.0), @Help("turbidity T: 2 clear, 10 hazy"))]
    pub turbidity: f32,
    #[reflect(@Help("tone mapping of the HDR image to the screen while the sky is on"))]
    pub tonemapping: SkyTonemapping,
    #[reflect(@ParamRange::new(0.001, 1.0), @Help("exposure: screen units per kcd/m^2 of sky (the sun's light is scaled alike)"))]
    pub exposure: f32,
    #[reflect(@Help("time-lapse: play the day"))]
    pub time_lapse: bool,
    #[reflect(@ParamRange::new(5.0, 600.0), @Help("time-lapse: seconds for a whole day"))]
    pub day_seconds: f32,
    #[reflect(@ParamRange::new(8.0, 256.0), @Help("sky cube map: texels along a face's side"))]
    pub cube_resolution: u32,
    #[reflect(@ParamRange::new(1.0, 65536.0), @Help("irradiance map: samples a texel to converge to (N of eq. 9.8)"))]
    pub irradiance_samples: u32,
    #[reflect(@ParamRange::new(1.0, 1024.0), @Help("irradiance map: samples a texel added each frame (the progressive refinement)"))]
    pub irradiance_samples_per_frame: u32,
}

impl Default for SkyParams {
    fn default() -> Self {
        // The book's Fig. 9.2: Julian day 200 at 45 degrees north.
        Self {
            model: SkyModel::Preetham,
            background: Background::Sky,
            lat_long: false,
            terms: SkyTerms::All,
            reflection: 0.2,
            latitude: 45.0,
            longitude: 0.0,
            meridian: 0.0,
            day: 200.0,
            time: 10.0,
            turbidity: 2.5,
            exposure: 0.05,
            tonemapping: SkyTonemapping::Aces,
            time_lapse: false,
            day_seconds: 60.0,
            cube_resolution: 64,
            irradiance_samples: 512,
            irradiance_samples_per_frame: 16,
        }
    }
}

impl SkyParams {
    pub fn place(&self) -> Place {
        Place {
            latitude: self.latitude as f64,
            longitude: self.longitude as f64,
            meridian: self.meridian as f64,
            day: self.day as f64,
            time: self.time as f64,
        }
    }
}
