//! The Phong illumination model, eq. 2.14 of the book, on the CPU: the reference the shader
//! mirrors (`shaders/intro/phong.wgsl`), and what the tests check renderings against.
//!
//! L = k_a I_a + k_d (n·l) I_d + k_s (r·v)^p I_s, with r = 2(l·n)n - l (Phong), or with
//! (h·n)^p, h = (v + l)/|v + l| (Blinn).

use bevy::math::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhongTerms {
    /// k_a I_a, already multiplied.
    pub ambient: Vec3,
    /// k_d I_d.
    pub diffuse: Vec3,
    /// k_s I_s.
    pub specular: Vec3,
    /// The Phong exponent p.
    pub shininess: f32,
    /// Use Blinn's half vector instead of the reflected light vector.
    pub blinn: bool,
}

/// Radiance at a point with normal `n`, seen from `eye`, lit by a point light at `light`.
pub fn shade(t: &PhongTerms, p: Vec3, n: Vec3, eye: Vec3, light: Vec3) -> Vec3 {
    let n = n.normalize_or_zero();
    let v = (eye - p).normalize_or_zero(); // eq. 2.12 (in world space)
    let l = (light - p).normalize_or_zero(); // eq. 2.13
    let ndotl = n.dot(l);
    let diffuse = t.diffuse * ndotl.max(0.0);
    let spec_base = if ndotl <= 0.0 {
        0.0 // no highlight on the side facing away from the light
    } else if t.blinn {
        let h = (v + l).normalize_or_zero();
        h.dot(n).max(0.0)
    } else {
        let r = 2.0 * ndotl * n - l;
        r.dot(v).max(0.0)
    };
    t.ambient + diffuse + t.specular * spec_base.powf(t.shininess)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(blinn: bool) -> PhongTerms {
        PhongTerms {
            ambient: Vec3::splat(0.1),
            diffuse: Vec3::splat(0.6),
            specular: Vec3::splat(0.3),
            shininess: 32.0,
            blinn,
        }
    }

    #[test]
    fn head_on_light_and_eye_give_every_term_in_full() {
        // Light and eye straight above: n·l = 1, r·v = 1, h·n = 1.
        for blinn in [false, true] {
            let c = shade(
                &terms(blinn),
                Vec3::ZERO,
                Vec3::Y,
                Vec3::Y * 5.0,
                Vec3::Y * 3.0,
            );
            assert!((c - Vec3::splat(1.0)).abs().max_element() < 1e-5, "{c}");
        }
    }

    #[test]
    fn away_from_the_light_only_ambient_remains() {
        let c = shade(
            &terms(false),
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y * 5.0,
            Vec3::NEG_Y * 3.0,
        );
        assert!((c - Vec3::splat(0.1)).abs().max_element() < 1e-6);
    }

    #[test]
    fn the_highlight_narrows_with_the_exponent() {
        // Light at 45 degrees, eye slightly off the mirror direction.
        let light = Vec3::new(-1.0, 1.0, 0.0) * 4.0;
        let eye = Vec3::new(1.0, 1.2, 0.0) * 4.0;
        let mut t = terms(false);
        t.ambient = Vec3::ZERO;
        t.diffuse = Vec3::ZERO;
        t.shininess = 4.0;
        let wide = shade(&t, Vec3::ZERO, Vec3::Y, eye, light).x;
        t.shininess = 128.0;
        let sharp = shade(&t, Vec3::ZERO, Vec3::Y, eye, light).x;
        assert!(wide > sharp && sharp > 0.0, "{wide} {sharp}");
    }
}
