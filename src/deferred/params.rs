//! The deferred modes and chapter 7's parameters.

use super::*;

/// What the full-screen pass draws.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Bevy's forward renderer only; no G-buffer.
    #[default]
    Off = 0,
    /// Deferred Phong: ambient, diffuse, a white highlight scaled by the stored coefficient.
    Phong = 1,
    /// The diffuse sum of all lights quantised into bands, a constant highlight.
    Toon = 2,
    /// Warm towards the light, cool away from it, blended with the object's colour.
    Gooch = 3,
    /// The position target's eye-space depth.
    Depth = 4,
    /// The normal target, n / 2 + 1/2.
    Normal = 5,
    /// The material target's colour.
    Diffuse = 6,
    /// The material target's specular coefficient.
    Specular = 7,
    /// White paper with the strokes only.
    Edges = 8,
    /// The lighting pass's visibility term (the shadows of chapter 8) as grey.
    Visibility = 9,
    /// The lighting pass's occlusion term (the ambient occlusion of chapter 8) as grey.
    Occlusion = 10,
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct DeferredParams {
    #[reflect(@Help("off: Bevy's forward renderer; else the G-buffer and this shading"))]
    pub mode: Mode,
    #[reflect(@Help("strokes where the Laplacian of depth passes its threshold (silhouettes)"))]
    pub depth_edges: bool,
    #[reflect(@ParamRange::new(0.005, 5.0), @Help("depth edges: threshold on |Laplacian of eye-space z|, world units"))]
    pub depth_threshold: f32,
    #[reflect(@Help("strokes where the Laplacian of the normals passes its threshold (creases)"))]
    pub normal_edges: bool,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("normal edges: threshold on the length of the normals' Laplacian"))]
    pub normal_threshold: f32,
    #[reflect(@ParamRange::new(1.0, 4.0), @Help("stroke width: neighbours this many pixels away"))]
    pub edge_width: u32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("how dark a stroke is (1: black)"))]
    pub edge_darkness: f32,
    #[reflect(@ParamRange::new(1.0, 8.0), @Help("toon: tone bands (the book: two or three)"))]
    pub toon_bands: u32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("toon: the highlight shows where (r.v)^shininess passes this"))]
    pub highlight_threshold: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("toon: the constant added in the highlight"))]
    pub highlight: f32,
    #[reflect(@ParamRange::new(1.0, 200.0), @Help("Phong and toon: specular exponent"))]
    pub shininess: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Phong and toon: ambient term"))]
    pub ambient: f32,
    #[reflect(@ParamRange::new(0.0, 4.0), @Help("light strength: a directional light of 8000 lux (or a point light of 100,000 lm at 1 unit) is this"))]
    pub light_scale: f32,
    #[reflect(@Help("Gooch: the warm colour (k_yellow)"))]
    pub k_warm: Srgba,
    #[reflect(@Help("Gooch: the cool colour (k_blue)"))]
    pub k_cold: Srgba,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Gooch: alpha, the object's colour in k_cool = k_blue + alpha k_d"))]
    pub gooch_alpha: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Gooch: beta, the object's colour in k_warm = k_yellow + beta k_d"))]
    pub gooch_beta: f32,
    #[reflect(@ParamRange::new(1.0, 2000.0), @Help("depth view: eye-space depth shown as white"))]
    pub depth_range: f32,
}

impl Default for DeferredParams {
    fn default() -> Self {
        Self {
            mode: Mode::Off,
            depth_edges: true,
            depth_threshold: 0.4,
            normal_edges: true,
            normal_threshold: 0.8,
            edge_width: 1,
            edge_darkness: 1.0,
            toon_bands: 3,
            highlight_threshold: 0.6,
            highlight: 0.35,
            shininess: 30.0,
            ambient: 0.15,
            light_scale: 1.0,
            k_warm: Srgba::new(0.45, 0.4, 0.05, 1.0),
            k_cold: Srgba::new(0.0, 0.05, 0.4, 1.0),
            gooch_alpha: 0.25,
            gooch_beta: 0.5,
            depth_range: 60.0,
        }
    }
}
