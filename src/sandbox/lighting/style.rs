//! What the lighting pass paints: a [`LightingStyle`] (the shading model of chapter 7 and its
//! knobs) and the uniform made of it and the scene's lights in the camera's eye space.

use bevy::math::Affine3A;
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::render_resource::ShaderType;

/// The shading the lighting pass applies from the G-buffer. The values are those of
/// `shaders/sandbox/lighting.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Reflect)]
pub enum Shading {
    /// Ambient, diffuse and a white highlight scaled by the stored specular coefficient; every
    /// term applies.
    #[default]
    Phong = 1,
    /// The lights' diffuse terms (times visibility) summed, then quantised into bands; a
    /// constant highlight; the ambient band times irradiance and occlusion.
    Toon = 2,
    /// Warm towards the light, cool away (in shadow: cool), scaled by occlusion.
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
    /// The visibility term as grey.
    Visibility = 9,
    /// The occlusion term as grey.
    Occlusion = 10,
}

/// How the lighting pass paints: the shading model and its parameters, the strokes of section
/// 7.2 (drawn in every shading), and how strong the scene's lights are.
#[derive(Clone, Debug, PartialEq, Reflect)]
pub struct LightingStyle {
    pub shading: Shading,
    /// Strokes where |Laplacian of eye-space z| passes this (world units); `None`: off.
    pub depth_edges: Option<f32>,
    /// Strokes where the length of the normals' Laplacian passes this; `None`: off.
    pub normal_edges: Option<f32>,
    /// Neighbours this many pixels away in the Laplacians.
    pub edge_width: u32,
    /// How dark a stroke is (1: black).
    pub edge_darkness: f32,
    /// Toon: tone bands.
    pub toon_bands: u32,
    /// Toon: the highlight shows where (r.v)^shininess passes this.
    pub highlight_threshold: f32,
    /// Toon: the constant added in the highlight.
    pub highlight: f32,
    /// Phong and toon: specular exponent.
    pub shininess: f32,
    /// Phong and toon: the ambient term (times irradiance and occlusion).
    pub ambient: f32,
    /// A directional light of 8000 lux, or a point light of 100,000 lm at 1 unit, is this.
    pub light_scale: f32,
    /// Gooch: k_yellow and k_blue, and alpha and beta (the object's colour in each).
    pub warm: LinearRgba,
    pub cool: LinearRgba,
    pub gooch_alpha: f32,
    pub gooch_beta: f32,
    /// Depth view: eye-space depth shown as white.
    pub depth_range: f32,
}

impl Default for LightingStyle {
    fn default() -> Self {
        Self {
            shading: Shading::Phong,
            depth_edges: None,
            normal_edges: None,
            edge_width: 1,
            edge_darkness: 1.0,
            toon_bands: 3,
            highlight_threshold: 0.6,
            highlight: 0.35,
            shininess: 30.0,
            ambient: 0.15,
            light_scale: 1.0,
            warm: LinearRgba::from(Srgba::new(0.45, 0.4, 0.05, 1.0)),
            cool: LinearRgba::from(Srgba::new(0.0, 0.05, 0.4, 1.0)),
            gooch_alpha: 0.25,
            gooch_beta: 0.5,
            depth_range: 60.0,
        }
    }
}

/// The lighting pass's constants (the WGSL struct `Lighting`).
#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct LightingUniform {
    /// The camera's projection (the pass no longer writes depth from it: the G-buffer pass
    /// writes the view's depth itself; kept for the shading's and terms' use).
    pub clip_from_view: Mat4,
    /// Eye space to world space, for the cube terms' directions.
    pub world_from_view: Mat4,
    /// Towards each directional light in eye space; w: its strength.
    pub directional: [Vec4; 4],
    /// Each point light's eye-space position; w: its strength.
    pub points: [Vec4; 4],
    pub warm: Vec4,
    pub cool: Vec4,
    pub mode: u32,
    pub bands: u32,
    pub directional_count: u32,
    pub point_count: u32,
    pub depth_edges: u32,
    pub normal_edges: u32,
    pub edge_width: u32,
    pub _pad0: u32,
    pub ambient: f32,
    pub shininess: f32,
    pub highlight_threshold: f32,
    pub highlight: f32,
    pub alpha: f32,
    pub beta: f32,
    pub depth_threshold: f32,
    pub normal_threshold: f32,
    pub edge_darkness: f32,
    pub depth_range: f32,
    /// What the irradiance and reflection terms' samples are multiplied by (their providers'
    /// scales, [`super::LightingTerms::scale`]; set by the render world).
    pub irradiance_scale: f32,
    pub reflection_scale: f32,
}

/// The lighting pass's constants on a camera, while someone paints.
#[derive(Component, Clone, Copy, Debug, ExtractComponent)]
pub struct ViewLighting(pub LightingUniform);

/// A directional light seen from the camera: towards it in eye space, and its strength.
pub struct EyeLights {
    pub directional: Vec<Vec4>,
    pub points: Vec<Vec4>,
}

/// Lights in eye space (the first four of each kind): directions towards directional lights
/// (against the way they shine), positions of point lights; w is the strength (8000 lux or
/// 100,000 lm is 1) times `scale`.
pub fn eye_lights(
    view_from_world: Affine3A,
    directional: impl IntoIterator<Item = (Vec3, f32)>,
    points: impl IntoIterator<Item = (Vec3, f32)>,
    scale: f32,
) -> EyeLights {
    let directional = directional
        .into_iter()
        .take(4)
        .map(|(forward, lux)| {
            view_from_world
                .transform_vector3(-forward)
                .normalize_or_zero()
                .extend(lux / 8000.0 * scale)
        })
        .collect();
    let points = points
        .into_iter()
        .take(4)
        .map(|(at, lm)| {
            view_from_world
                .transform_point3(at)
                .extend(lm / 100_000.0 * scale)
        })
        .collect();
    EyeLights {
        directional,
        points,
    }
}

/// The uniform for `style` seen through a camera at `world_from_view` with `clip_from_view`.
pub fn lighting_uniform(
    style: &LightingStyle,
    world_from_view: Affine3A,
    clip_from_view: Mat4,
    lights: &EyeLights,
) -> LightingUniform {
    let mut directional = [Vec4::ZERO; 4];
    for (d, l) in directional.iter_mut().zip(&lights.directional) {
        *d = *l;
    }
    let mut points = [Vec4::ZERO; 4];
    for (p, l) in points.iter_mut().zip(&lights.points) {
        *p = *l;
    }
    let rgb = |c: LinearRgba| Vec4::new(c.red, c.green, c.blue, 1.0);
    LightingUniform {
        clip_from_view,
        world_from_view: Mat4::from(world_from_view),
        directional,
        points,
        warm: rgb(style.warm),
        cool: rgb(style.cool),
        mode: style.shading as u32,
        bands: style.toon_bands,
        directional_count: lights.directional.len().min(4) as u32,
        point_count: lights.points.len().min(4) as u32,
        depth_edges: style.depth_edges.is_some() as u32,
        normal_edges: style.normal_edges.is_some() as u32,
        edge_width: style.edge_width,
        _pad0: 0,
        ambient: style.ambient,
        shininess: style.shininess,
        highlight_threshold: style.highlight_threshold,
        highlight: style.highlight,
        alpha: style.gooch_alpha,
        beta: style.gooch_beta,
        depth_threshold: style.depth_edges.unwrap_or(0.0),
        normal_threshold: style.normal_edges.unwrap_or(0.0),
        edge_darkness: style.edge_darkness,
        depth_range: style.depth_range,
        irradiance_scale: 1.0,
        reflection_scale: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_are_taken_into_eye_space_and_scaled() {
        // A camera at (0, 0, 5) looking down -z: eye space is world space moved by -5 in z.
        let world_from_view = Affine3A::from_translation(Vec3::new(0.0, 0.0, 5.0));
        let sun_shining_down = (Vec3::NEG_Y, 8000.0);
        let lamp = (Vec3::new(1.0, 0.0, 0.0), 50_000.0);
        let l = eye_lights(
            world_from_view.inverse(),
            [sun_shining_down; 6],
            [lamp],
            2.0,
        );
        assert_eq!(l.directional.len(), 4, "four directional lights at most");
        assert!((l.directional[0] - Vec4::new(0.0, 1.0, 0.0, 2.0)).length() < 1e-6);
        assert!((l.points[0] - Vec4::new(1.0, 0.0, -5.0, 1.0)).length() < 1e-6);
        let style = LightingStyle {
            shading: Shading::Toon,
            depth_edges: Some(0.3),
            ..default()
        };
        let u = lighting_uniform(&style, world_from_view, Mat4::IDENTITY, &l);
        assert_eq!(
            (
                u.mode,
                u.directional_count,
                u.point_count,
                u.depth_edges,
                u.normal_edges
            ),
            (2, 4, 1, 1, 0)
        );
        assert_eq!(u.depth_threshold, 0.3);
        assert_eq!(
            u.world_from_view.transform_point3(Vec3::ZERO),
            Vec3::new(0.0, 0.0, 5.0)
        );
    }
}
