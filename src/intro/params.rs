//! The chapter's parameters, every constant of eq. 2.14 and the wireframe.

use super::*;
use crate::sandbox::{self, Help, ParamRange};
use bevy::prelude::*;

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// Gouraud: Phong evaluated at the vertices, colours interpolated.
    Vertex,
    /// Phong shading: normals interpolated, Phong evaluated per fragment.
    #[default]
    Fragment,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Specular {
    /// (r·v)^p with the reflected light vector.
    #[default]
    Phong,
    /// (h·n)^p with Blinn's half vector.
    Blinn,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WireFill {
    /// Lines over the shaded surface.
    #[default]
    Shaded,
    /// Lines over white, as in the book's wireframe mode.
    White,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BuiltinModel {
    /// A trefoil knot tube.
    #[default]
    Knot,
    /// A low-polygon sphere (12 x 8): Gouraud's faults show plainly.
    Sphere,
}

/// The chapter's knobs: every constant of eq. 2.14 and the wireframe.
#[derive(Resource, Reflect, Clone, Debug)]
pub struct IntroParams {
    #[reflect(@Help("per vertex (Gouraud) or per fragment (Phong shading); key V"))]
    pub shading: Shading,
    #[reflect(@Help("specular term: reflected vector (Phong) or half vector (Blinn)"))]
    pub specular_model: Specular,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("k_a I_a: ambient"))]
    pub ambient: f32,
    #[reflect(@ParamRange::new(0.0, 1.5), @Help("k_d I_d: diffuse weight"))]
    pub diffuse: f32,
    #[reflect(@ParamRange::new(0.0, 1.5), @Help("k_s I_s: specular weight"))]
    pub specular: f32,
    #[reflect(@ParamRange::new(1.0, 512.0), @Help("p: Phong exponent (shininess)"))]
    pub shininess: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("light azimuth, degrees"))]
    pub light_azimuth: f32,
    #[reflect(@ParamRange::new(-30.0, 89.0), @Help("light elevation, degrees"))]
    pub light_elevation: f32,
    #[reflect(@ParamRange::new(1.0, 20.0), @Help("light distance from the model"))]
    pub light_distance: f32,
    #[reflect(@Help("single-pass wireframe with hidden-surface removal; key W"))]
    pub wireframe: bool,
    #[reflect(@ParamRange::new(0.5, 10.0), @Help("wireframe line width in pixels"))]
    pub line_width: f32,
    #[reflect(@Help("what the wireframe is drawn over"))]
    pub wire_fill: WireFill,
    #[reflect(@Help("wireframe line colour"))]
    pub wire_color: Srgba,
    #[reflect(@Help("the turntable model's colour (k_d and k_a are weights on it)"))]
    pub model_color: Srgba,
    #[reflect(@Help("the built-in model on the turntable (a file opened with --model or by drag and drop replaces it)"))]
    pub model: BuiltinModel,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("turntable speed, degrees per second"))]
    pub spin: f32,
}

impl Default for IntroParams {
    fn default() -> Self {
        Self {
            shading: Shading::Fragment,
            specular_model: Specular::Phong,
            ambient: 0.08,
            diffuse: 0.85,
            specular: 0.6,
            shininess: 40.0,
            light_azimuth: 140.0,
            light_elevation: 35.0,
            light_distance: 5.0,
            wireframe: false,
            line_width: 1.5,
            wire_fill: WireFill::Shaded,
            wire_color: Srgba::new(0.02, 0.02, 0.05, 1.0),
            model_color: Srgba::new(0.85, 0.32, 0.18, 1.0),
            model: BuiltinModel::Knot,
            spin: 20.0,
        }
    }
}

impl IntroParams {
    /// The light's world position, around the turntable centre.
    pub fn light_position(&self) -> Vec3 {
        self.light_position_at(TURNTABLE_CENTER)
    }

    /// The light about a turntable at `centre`.
    pub fn light_position_at(&self, centre: Vec3) -> Vec3 {
        centre
            + sandbox::scene::sun_direction(self.light_elevation, self.light_azimuth)
                * self.light_distance
    }
}
