//! What the lighting pass paints: a [`LightingStyle`] (which shading, and the constants every
//! shading shares), the shadings chapters register ([`LightingShadings`]), and the uniform
//! made of the style and the scene's lights in the camera's eye space.
//!
//! The core has one shading, Phong of section 2.4 with every term slot
//! (`shaders/sandbox/lighting.wgsl`). A chapter adds its own the way it supplies a term: it
//! registers a fragment shader under a name, the shader imports `sandbox::lighting`
//! (`shaders/sandbox/lighting_pass.wgsl`: the bindings, the pixel's inputs, the lights, Phong)
//! and reads its own constants from `lighting.params`, which the chapter fills
//! ([`LightingStyle::params`]). Chapter 7's toon, Gooch, G-buffer views and strokes are such a
//! shading (`src/deferred/shading.rs`).

use bevy::math::Affine3A;
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::extract_resource::ExtractResource;
use bevy::render::render_resource::ShaderType;
use std::collections::BTreeMap;

/// The core's shading: Phong with every term.
pub const PHONG_SHADER: &str = "shaders://sandbox/lighting.wgsl";

/// How many vec4s of constants a registered shading gets (`lighting.params` in WGSL).
pub const SHADING_PARAMS: usize = 6;

/// Which shading the lighting pass applies from the G-buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Reflect)]
pub enum Shading {
    /// The core's: ambient, diffuse and a white highlight scaled by the stored specular
    /// coefficient; every term applies.
    #[default]
    Phong,
    /// The shading registered under this name in [`LightingShadings`] (a chapter's); Phong
    /// while nothing is registered under it.
    Registered(&'static str),
}

/// How the lighting pass paints: the shading, the constants every shading shares, and the
/// registered shading's own.
#[derive(Clone, Debug, PartialEq, Reflect)]
pub struct LightingStyle {
    pub shading: Shading,
    /// Specular exponent.
    pub shininess: f32,
    /// The ambient term (times irradiance and occlusion).
    pub ambient: f32,
    /// A directional light of 8000 lux, or a point light of 100,000 lm at 1 unit, is this.
    pub light_scale: f32,
    /// A registered shading's constants, laid out as it reads them; Phong reads none.
    pub params: [Vec4; SHADING_PARAMS],
}

impl Default for LightingStyle {
    fn default() -> Self {
        Self {
            shading: Shading::Phong,
            shininess: 30.0,
            ambient: 0.15,
            light_scale: 1.0,
            params: [Vec4::ZERO; SHADING_PARAMS],
        }
    }
}

/// The shadings chapters registered, by name: each is a fragment shader (a `shaders://`
/// path) importing `sandbox::lighting`.
#[derive(Resource, Clone, Default, Debug, ExtractResource)]
pub struct LightingShadings {
    shaders: BTreeMap<&'static str, &'static str>,
}

impl LightingShadings {
    /// `name` is painted with the fragment shader at `shader` from now on.
    pub fn register(&mut self, name: &'static str, shader: &'static str) {
        self.shaders.insert(name, shader);
    }

    /// The shader `shading` is painted with: the registered one, the core's Phong for
    /// [`Shading::Phong`], and Phong for a name nothing registered (say, the chapter that
    /// registers it is not built); `false` in that last case.
    pub fn shader(&self, shading: Shading) -> (&'static str, bool) {
        match shading {
            Shading::Phong => (PHONG_SHADER, true),
            Shading::Registered(name) => match self.shaders.get(name) {
                Some(shader) => (shader, true),
                None => (PHONG_SHADER, false),
            },
        }
    }

    /// The registered names.
    pub fn names(&self) -> Vec<&'static str> {
        self.shaders.keys().copied().collect()
    }
}

/// The lighting pass's constants (the WGSL struct `Lighting` of `sandbox::lighting`).
#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct LightingUniform {
    /// The camera's projection (the pass does not write depth: the G-buffer pass writes the
    /// view's depth itself; kept for the shadings' and terms' use).
    pub clip_from_view: Mat4,
    /// Eye space to world space, for the cube terms' directions.
    pub world_from_view: Mat4,
    /// Towards each directional light in eye space; w: its strength.
    pub directional: [Vec4; 4],
    /// Each point light's eye-space position; w: its strength.
    pub points: [Vec4; 4],
    /// The registered shading's constants ([`LightingStyle::params`]).
    pub params: [Vec4; SHADING_PARAMS],
    pub directional_count: u32,
    pub point_count: u32,
    pub ambient: f32,
    pub shininess: f32,
    /// What the irradiance and reflection terms' samples are multiplied by (their providers'
    /// scales, [`super::LightingTerms::scale`]; set by the render world).
    pub irradiance_scale: f32,
    pub reflection_scale: f32,
}

/// What the lighting pass paints a camera's view with, while it is painted: the constants,
/// and the shading's fragment shader.
#[derive(Component, Clone, Copy, Debug, PartialEq, ExtractComponent)]
pub struct ViewLighting {
    pub uniform: LightingUniform,
    pub shader: &'static str,
}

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
    LightingUniform {
        clip_from_view,
        world_from_view: Mat4::from(world_from_view),
        directional,
        points,
        params: style.params,
        directional_count: lights.directional.len().min(4) as u32,
        point_count: lights.points.len().min(4) as u32,
        ambient: style.ambient,
        shininess: style.shininess,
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
        let mut params = [Vec4::ZERO; SHADING_PARAMS];
        params[2] = Vec4::new(2.0, 3.0, 1.0, 1.0);
        let style = LightingStyle {
            shading: Shading::Registered("a chapter's"),
            ambient: 0.25,
            params,
            ..default()
        };
        let u = lighting_uniform(&style, world_from_view, Mat4::IDENTITY, &l);
        assert_eq!((u.directional_count, u.point_count), (4, 1));
        assert_eq!(u.params, params, "the shading's constants pass through");
        assert_eq!((u.ambient, u.shininess), (0.25, 30.0));
        assert_eq!(
            u.world_from_view.transform_point3(Vec3::ZERO),
            Vec3::new(0.0, 0.0, 5.0)
        );
    }

    #[test]
    fn a_shading_nobody_registered_is_painted_with_phong() {
        let mut shadings = LightingShadings::default();
        assert_eq!(shadings.shader(Shading::Phong), (PHONG_SHADER, true));
        let npr = Shading::Registered("npr");
        assert_eq!(shadings.shader(npr), (PHONG_SHADER, false));
        shadings.register("npr", "shaders://npr/shading.wgsl");
        assert_eq!(shadings.shader(npr), ("shaders://npr/shading.wgsl", true));
        assert_eq!(shadings.names(), vec!["npr"]);
    }
}
