//! The forest's light in a view: the sun's colour and the ambient its Phong shader multiplies
//! the trees' colours by.
//!
//! In an HDR view the forest is drawn into the same linear target as Bevy's PBR meshes and
//! tone-mapped with them, so it takes their units: the sun's illuminance (lux) times the
//! camera's exposure over pi (Bevy's Lambert term, `Fd_Burley`'s 1/pi) and the ambient light's
//! brightness (cd/m^2) times the exposure, as `bevy_pbr` shades a diffuse surface. Chapter 4's
//! near trees (Bevy meshes) and the forest's pruned trees then match across the hand-off, and
//! the sky chapter's sun and ambient light them alike. An LDR view has no tone mapping pass the
//! forest could go through (Bevy's materials tone-map in their own shaders), so there it keeps
//! the display-referred light the forest scene was made with: the sun at 9,000 lux is 1, the
//! ambient a constant.

use bevy::math::Vec3;

/// The ambient of an LDR view.
pub const LDR_AMBIENT: Vec3 = Vec3::new(0.28, 0.30, 0.33);
/// The illuminance that is 1 in an LDR view, and the most it goes to.
pub const LDR_UNIT_LUX: f32 = 9000.0;
pub const LDR_MAX: f32 = 1.5;

/// What a view's forest is lit by, in the units of its target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewLight {
    pub sun: Vec3,
    pub ambient: Vec3,
}

/// The sun as the main world has it: linear colour and illuminance (lux); `None`: no sun in the
/// scene (a white light of 1 from a fixed direction, as the forest scene had before suns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    pub color: Vec3,
    pub lux: f32,
}

/// An HDR view's exposure (Bevy's `Exposure::exposure()`, 1/998 at EV100 9.7) and its ambient
/// light: the camera's own `AmbientLight` or the `GlobalAmbientLight`, linear colour times
/// brightness (cd/m^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrView {
    pub exposure: f32,
    pub ambient: Vec3,
}

pub fn view_light(sun: Option<Sun>, hdr: Option<HdrView>) -> ViewLight {
    match (sun, hdr) {
        (Some(s), Some(v)) => ViewLight {
            sun: s.color * s.lux.max(0.0) * v.exposure / std::f32::consts::PI,
            ambient: v.ambient * v.exposure,
        },
        (None, Some(v)) => ViewLight {
            sun: Vec3::ONE,
            ambient: v.ambient * v.exposure,
        },
        (Some(s), None) => ViewLight {
            sun: s.color * (s.lux / LDR_UNIT_LUX).clamp(0.0, LDR_MAX),
            ambient: LDR_AMBIENT,
        },
        (None, None) => ViewLight {
            sun: Vec3::ONE,
            ambient: LDR_AMBIENT,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bevy's exposure at EV100 9.7 (`Exposure::exposure`: 1 / (2^ev100 * 1.2)).
    fn bevy_default_exposure() -> f32 {
        1.0 / (2f32.powf(9.7) * 1.2)
    }

    #[test]
    fn an_hdr_view_lights_the_trees_as_bevys_pbr_lights_a_diffuse_surface() {
        let exposure = bevy_default_exposure();
        let hdr = HdrView {
            exposure,
            ambient: Vec3::new(0.9, 0.95, 1.0) * 400.0,
        };
        let sun = Sun {
            color: Vec3::new(1.0, 0.9, 0.8),
            lux: 5000.0,
        };
        let l = view_light(Some(sun), Some(hdr));
        // A white surface facing the sun: Bevy's diffuse is albedo/pi * colour * lux * n.l,
        // times the exposure; its ambient albedo * colour * brightness * exposure.
        let lit = 5000.0 * exposure / std::f32::consts::PI;
        assert!((l.sun.x - lit).abs() < 1e-5 && (l.sun.z - 0.8 * lit).abs() < 1e-5);
        assert!((l.ambient.y - 0.95 * 400.0 * exposure).abs() < 1e-5);
        // About 1.6 and 0.38 on the screen before tone mapping: the shade a quarter of the sun.
        assert!((1.5..1.7).contains(&l.sun.x), "{}", l.sun.x);
        assert!((0.3..0.45).contains(&l.ambient.z), "{}", l.ambient.z);
    }

    #[test]
    fn an_ldr_view_keeps_the_display_referred_light() {
        let sun = Sun {
            color: Vec3::ONE,
            lux: 4500.0,
        };
        assert_eq!(
            view_light(Some(sun), None),
            ViewLight {
                sun: Vec3::splat(0.5),
                ambient: LDR_AMBIENT
            }
        );
        let bright = Sun {
            color: Vec3::ONE,
            lux: 1e6,
        };
        assert_eq!(view_light(Some(bright), None).sun, Vec3::splat(LDR_MAX));
        assert_eq!(view_light(None, None).sun, Vec3::ONE);
        // A sun below the horizon (the sky gives it 0 lux) lights nothing in either.
        let set = Sun {
            color: Vec3::ONE,
            lux: 0.0,
        };
        assert_eq!(view_light(Some(set), None).sun, Vec3::ZERO);
        let hdr = HdrView {
            exposure: 0.001,
            ambient: Vec3::splat(80.0),
        };
        assert_eq!(view_light(Some(set), Some(hdr)).sun, Vec3::ZERO);
    }
}
