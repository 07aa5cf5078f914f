//! The lighting pass's term slots: what each one means, its neutral default, which textures
//! fit it, the main-world registry of terms given as images, and the composition the pass
//! applies (its CPU reference, [`compose`]).
//!
//! | term | space | read as | neutral |
//! |---|---|---|---|
//! | [`LightingTerm::Visibility`] | screen | red channel, 0..1 | 1 (lit everywhere) |
//! | [`LightingTerm::Occlusion`] | screen | red channel, 0..1 | 1 (nothing occluded) |
//! | [`LightingTerm::Irradiance`] | cube, by world normal | rgb | white (the style's flat ambient) |
//! | [`LightingTerm::Reflection`] | cube, by world reflected view ray | rgb | black (no reflection) |
//!
//! A screen-space term may have any size (it is read at the pixel's relative position, nearest
//! texel, so a half-resolution term works) and any float format. A cube term must be a
//! filterable float format, either with a cube view or square with six layers.

use bevy::math::{UVec3, Vec3};
use bevy::prelude::*;
use bevy::render::extract_resource::ExtractResource;
use bevy::render::render_resource::{
    TextureDimension, TextureFormat, TextureSampleType, TextureViewDimension,
};
use std::collections::BTreeMap;

/// A slot of the lighting pass. Each has a neutral default, so the pass runs the same with
/// none, some or all of them registered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Reflect)]
pub enum LightingTerm {
    /// Per-pixel visibility of the direct lights (shadows, chapter 8): multiplies direct light
    /// only, never ambient.
    Visibility,
    /// Per-pixel ambient occlusion (chapter 8): multiplies ambient and environment light only.
    Occlusion,
    /// Irradiance from the environment (the sky, chapter 9), looked up by the world-space
    /// normal: multiplies the style's ambient.
    Irradiance,
    /// Radiance from the environment (chapter 9), looked up by the world-space reflected view
    /// ray: added, scaled by the surface's specular coefficient.
    Reflection,
}

/// Where a term is looked up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TermSpace {
    /// A 2D texture over the view, read at the pixel's relative position.
    Screen,
    /// A cube map, read by a world-space direction.
    Cube,
}

impl LightingTerm {
    /// Every slot, in binding order.
    pub const ALL: [LightingTerm; 4] = [
        LightingTerm::Visibility,
        LightingTerm::Occlusion,
        LightingTerm::Irradiance,
        LightingTerm::Reflection,
    ];

    /// How the term is looked up.
    pub fn space(self) -> TermSpace {
        match self {
            LightingTerm::Visibility | LightingTerm::Occlusion => TermSpace::Screen,
            LightingTerm::Irradiance | LightingTerm::Reflection => TermSpace::Cube,
        }
    }

    /// The 1x1 texel bound while nothing is registered (rgba8 unorm): white for the
    /// multiplying terms, black for the added reflection.
    pub fn neutral_texel(self) -> [u8; 4] {
        match self {
            LightingTerm::Reflection => [0, 0, 0, 255],
            _ => [255, 255, 255, 255],
        }
    }

    /// The slot's name in logs.
    pub fn name(self) -> &'static str {
        match self {
            LightingTerm::Visibility => "visibility",
            LightingTerm::Occlusion => "occlusion",
            LightingTerm::Irradiance => "irradiance",
            LightingTerm::Reflection => "reflection",
        }
    }
}

/// Terms given as main-world images, by slot: the image a provider registered last is bound
/// in every view with a G-buffer (a render-world texture registered for a view comes first;
/// see the module doc of [`super`]).
#[derive(Resource, Clone, Default, Debug, ExtractResource)]
pub struct LightingTerms {
    slots: BTreeMap<LightingTerm, (&'static str, Handle<Image>, f32)>,
}

impl LightingTerms {
    /// `provider` (a chapter id) supplies `term` with `image` from now on, unscaled.
    pub fn register(&mut self, term: LightingTerm, provider: &'static str, image: Handle<Image>) {
        self.slots.insert(term, (provider, image, 1.0));
    }

    /// Takes `term` back to its neutral default, if `provider` is the one supplying it.
    pub fn unregister(&mut self, term: LightingTerm, provider: &'static str) {
        if self.slots.get(&term).is_some_and(|(p, ..)| *p == provider) {
            self.slots.remove(&term);
        }
    }

    /// The image registered for `term`.
    pub fn image(&self, term: LightingTerm) -> Option<&Handle<Image>> {
        self.slots.get(&term).map(|(_, h, _)| h)
    }

    /// Who supplies `term`.
    pub fn provider(&self, term: LightingTerm) -> Option<&'static str> {
        self.slots.get(&term).map(|(p, ..)| *p)
    }

    /// Scales what `provider`'s image for `term` gives by `scale` (a cube term only: the
    /// pass multiplies its samples; a screen-space term is never scaled). Nothing happens if
    /// `provider` does not supply `term`.
    pub fn set_scale(&mut self, term: LightingTerm, provider: &'static str, scale: f32) {
        if let Some(slot) = self.slots.get_mut(&term).filter(|(p, ..)| *p == provider) {
            slot.2 = if scale.is_finite() {
                scale.max(0.0)
            } else {
                1.0
            };
        }
    }

    /// The scale of `term`'s samples: 1 unless its provider set one (and for the neutral
    /// default).
    pub fn scale(&self, term: LightingTerm) -> f32 {
        match term.space() {
            TermSpace::Screen => 1.0,
            TermSpace::Cube => self.slots.get(&term).map_or(1.0, |(.., k)| *k),
        }
    }
}

/// What the pass needs to know of a texture to bind it in a slot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermTexture {
    pub format: TextureFormat,
    pub dimension: TextureDimension,
    /// Width, height, layers.
    pub size: UVec3,
    /// The dimension of the view the texture comes with, if it says.
    pub view: Option<TextureViewDimension>,
}

/// Whether a texture can be bound in a slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TermFit {
    /// Its own view fits.
    Bind,
    /// A cube view has to be made of its six layers.
    CubeView,
    /// It does not fit; the neutral default is bound instead.
    Reject(&'static str),
}

/// Can `texture` fill `term`?
pub fn fit(term: LightingTerm, texture: &TermTexture) -> TermFit {
    let sample = texture.format.sample_type(None, None);
    match term.space() {
        TermSpace::Screen => {
            if !matches!(sample, Some(TextureSampleType::Float { .. })) {
                return TermFit::Reject(
                    "a screen-space term must be a float (or unorm) colour format",
                );
            }
            let view_2d = texture.view.is_none_or(|v| v == TextureViewDimension::D2);
            if texture.dimension != TextureDimension::D2 || texture.size.z != 1 || !view_2d {
                return TermFit::Reject("a screen-space term must be a 2D texture of one layer");
            }
            TermFit::Bind
        }
        TermSpace::Cube => {
            if sample != Some(TextureSampleType::Float { filterable: true }) {
                return TermFit::Reject("a cube term must be a filterable float format");
            }
            if texture.dimension != TextureDimension::D2
                || texture.size.z != 6
                || texture.size.x != texture.size.y
                || texture.size.x == 0
            {
                return TermFit::Reject("a cube term must be square with six layers");
            }
            if texture.view == Some(TextureViewDimension::Cube) {
                TermFit::Bind
            } else {
                TermFit::CubeView
            }
        }
    }
}

/// The terms at one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelTerms {
    pub visibility: f32,
    pub occlusion: f32,
    pub irradiance: Vec3,
    pub reflection: Vec3,
}

impl Default for PixelTerms {
    /// The neutral terms.
    fn default() -> Self {
        Self {
            visibility: 1.0,
            occlusion: 1.0,
            irradiance: Vec3::ONE,
            reflection: Vec3::ZERO,
        }
    }
}

/// The lighting pass's composition (the core's Phong), as `phong` in
/// `shaders/sandbox/lighting_pass.wgsl` does it:
/// `direct × visibility + (ambient × irradiance + specular × reflection) × occlusion`, where
/// `direct` is the sum of the lights' diffuse and specular terms and `ambient` the surface
/// colour times the style's ambient.
pub fn compose(direct: Vec3, ambient: Vec3, specular: f32, t: &PixelTerms) -> Vec3 {
    direct * t.visibility + (ambient * t.irradiance + t.reflection * specular) * t.occlusion
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_term_is_scaled_by_its_provider_only() {
        let mut t = LightingTerms::default();
        let image = Handle::<Image>::default();
        assert_eq!(t.scale(LightingTerm::Reflection), 1.0);
        t.register(LightingTerm::Reflection, "sky", image.clone());
        t.set_scale(LightingTerm::Reflection, "other", 0.5);
        assert_eq!(t.scale(LightingTerm::Reflection), 1.0);
        t.set_scale(LightingTerm::Reflection, "sky", 0.25);
        assert_eq!(t.scale(LightingTerm::Reflection), 0.25);
        t.set_scale(LightingTerm::Reflection, "sky", f32::NAN);
        assert_eq!(t.scale(LightingTerm::Reflection), 1.0);
        t.register(LightingTerm::Occlusion, "shadows", image.clone());
        t.set_scale(LightingTerm::Occlusion, "shadows", 0.5);
        assert_eq!(
            t.scale(LightingTerm::Occlusion),
            1.0,
            "screen terms are never scaled"
        );
        // Registered again: unscaled until the provider says.
        t.register(LightingTerm::Reflection, "sky", image);
        assert_eq!(t.scale(LightingTerm::Reflection), 1.0);
    }

    #[test]
    fn neutral_terms_change_nothing_and_each_term_touches_only_its_part() {
        let (direct, ambient) = (Vec3::new(0.5, 0.4, 0.3), Vec3::new(0.1, 0.2, 0.05));
        let neutral = PixelTerms::default();
        assert_eq!(compose(direct, ambient, 0.7, &neutral), direct + ambient);
        // Occlusion 0.5 halves the ambient part and leaves the direct part.
        let half = compose(
            direct,
            ambient,
            0.7,
            &PixelTerms {
                occlusion: 0.5,
                ..neutral
            },
        );
        assert!((half - (direct + ambient * 0.5)).length() < 1e-6);
        // Visibility 0 leaves only ambient.
        let shadow = compose(
            direct,
            ambient,
            0.7,
            &PixelTerms {
                visibility: 0.0,
                ..neutral
            },
        );
        assert_eq!(shadow, ambient);
        // Reflection is added in proportion to the specular coefficient, and occluded too.
        let refl = PixelTerms {
            reflection: Vec3::ONE,
            occlusion: 0.5,
            ..neutral
        };
        assert!((compose(Vec3::ZERO, Vec3::ZERO, 0.4, &refl) - Vec3::splat(0.2)).length() < 1e-6);
        // Irradiance tints the ambient part only.
        let sky = PixelTerms {
            irradiance: Vec3::new(0.0, 0.0, 2.0),
            ..neutral
        };
        assert_eq!(
            compose(direct, ambient, 0.0, &sky),
            direct + Vec3::new(0.0, 0.0, 0.1)
        );
    }

    #[test]
    fn textures_fit_their_slots_or_are_refused() {
        let tex = |format, layers, view| TermTexture {
            format,
            dimension: TextureDimension::D2,
            size: UVec3::new(16, 16, layers),
            view,
        };
        // Screen-space: any float format, one layer, even unfilterable ones and half size.
        assert_eq!(
            fit(
                LightingTerm::Occlusion,
                &tex(TextureFormat::R8Unorm, 1, None)
            ),
            TermFit::Bind
        );
        assert_eq!(
            fit(
                LightingTerm::Visibility,
                &tex(TextureFormat::R32Float, 1, Some(TextureViewDimension::D2))
            ),
            TermFit::Bind
        );
        assert!(matches!(
            fit(
                LightingTerm::Occlusion,
                &tex(TextureFormat::R32Uint, 1, None)
            ),
            TermFit::Reject(_)
        ));
        assert!(matches!(
            fit(
                LightingTerm::Occlusion,
                &tex(TextureFormat::Depth32Float, 1, None)
            ),
            TermFit::Reject(_)
        ));
        assert!(matches!(
            fit(
                LightingTerm::Visibility,
                &tex(TextureFormat::Rgba8Unorm, 6, None)
            ),
            TermFit::Reject(_)
        ));
        // Cubes: six square layers of a filterable format, with or without their own cube view.
        assert_eq!(
            fit(
                LightingTerm::Irradiance,
                &tex(
                    TextureFormat::Rgba16Float,
                    6,
                    Some(TextureViewDimension::Cube)
                )
            ),
            TermFit::Bind
        );
        assert_eq!(
            fit(
                LightingTerm::Reflection,
                &tex(TextureFormat::Rgba8UnormSrgb, 6, None)
            ),
            TermFit::CubeView
        );
        assert!(matches!(
            fit(
                LightingTerm::Irradiance,
                &tex(TextureFormat::Rgba8Unorm, 1, None)
            ),
            TermFit::Reject(_)
        ));
        assert!(matches!(
            fit(
                LightingTerm::Irradiance,
                &tex(TextureFormat::Rgba32Float, 6, None)
            ),
            TermFit::Reject(_)
        ));
        let wide = TermTexture {
            size: UVec3::new(32, 16, 6),
            ..tex(TextureFormat::Rgba8Unorm, 6, None)
        };
        assert!(matches!(
            fit(LightingTerm::Reflection, &wide),
            TermFit::Reject(_)
        ));
    }

    #[test]
    fn a_provider_takes_back_only_its_own_term() {
        let mut terms = LightingTerms::default();
        let h = Handle::<Image>::default();
        terms.register(LightingTerm::Occlusion, "a", h.clone());
        terms.unregister(LightingTerm::Occlusion, "b");
        assert_eq!(terms.provider(LightingTerm::Occlusion), Some("a"));
        terms.register(LightingTerm::Occlusion, "b", h);
        assert_eq!(terms.provider(LightingTerm::Occlusion), Some("b"));
        terms.unregister(LightingTerm::Occlusion, "b");
        assert!(terms.image(LightingTerm::Occlusion).is_none());
        assert!(
            LightingTerm::ALL
                .iter()
                .all(|t| t.neutral_texel()[3] == 255)
        );
    }
}
