//! Sections 2.2.2 and 2.2.4: the view transformation from the eye, the line of sight and the
//! up vector (eqs. 2.1 to 2.4), and the viewport transformation (eq. 2.7).

use bevy::math::{Mat4, Vec3, Vec4};

/// The eye coordinate system's basis in world coordinates: `c^x`, `c^y`, `c^z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeBasis {
    pub x: Vec3,
    pub y: Vec3,
    pub z: Vec3,
}

/// Eqs. 2.1 to 2.3: `c^z = -d / |d|`, `c^x = d x u / |d x u|`, `c^y = c^z x c^x`. `None` when
/// the line of sight is zero or parallel to the up vector (no basis).
pub fn eye_basis(d: Vec3, u: Vec3) -> Option<EyeBasis> {
    let z = -d.try_normalize()?;
    let x = d.cross(u).try_normalize()?;
    Some(EyeBasis {
        x,
        y: z.cross(x),
        z,
    })
}

/// Eq. 2.4: the basis change (the basis vectors as rows) times the translation by `-e`.
pub fn view_matrix(e: Vec3, d: Vec3, u: Vec3) -> Option<Mat4> {
    let b = eye_basis(d, u)?;
    let rotation = Mat4::from_cols(
        Vec4::new(b.x.x, b.y.x, b.z.x, 0.0),
        Vec4::new(b.x.y, b.y.y, b.z.y, 0.0),
        Vec4::new(b.x.z, b.y.z, b.z.z, 0.0),
        Vec4::W,
    );
    Some(rotation * Mat4::from_translation(-e))
}

/// Eq. 2.7: normalized device coordinates to window coordinates in a `w` x `h` window (the
/// window's depth from 0 to 1 for NDC depth from -1 to 1).
pub fn viewport(ndc: Vec3, w: f32, h: f32) -> Vec3 {
    Vec3::new(
        w * (ndc.x + 1.0) * 0.5,
        h * (ndc.y + 1.0) * 0.5,
        (ndc.z + 1.0) * 0.5,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_eye_sits_at_the_origin_looking_down_negative_z_with_up_as_y() {
        let e = Vec3::new(3.0, 2.0, 5.0);
        let d = Vec3::new(-3.0, -1.0, -5.0);
        let u = Vec3::Y;
        let v = view_matrix(e, d, u).unwrap();
        assert!(v.transform_point3(e).length() < 1e-5);
        let ahead = v.transform_point3(e + d.normalize() * 2.0);
        assert!(ahead.distance(Vec3::new(0.0, 0.0, -2.0)) < 1e-5, "{ahead}");
        let b = eye_basis(d, u).unwrap();
        for (a, c) in [(b.x, b.y), (b.y, b.z), (b.z, b.x)] {
            assert!(a.dot(c).abs() < 1e-6);
        }
        assert!(b.x.cross(b.y).distance(b.z) < 1e-6, "right handed");
        assert!(b.y.dot(u) > 0.0, "up projects to the window's y");
        // The same as glam's look-to, which solves the same problem.
        let glam = Mat4::look_to_rh(e, d.normalize(), u);
        assert!(v.abs_diff_eq(glam, 1e-5), "{v} against {glam}");
    }

    #[test]
    fn no_basis_when_looking_along_up() {
        assert!(eye_basis(Vec3::Y, Vec3::Y).is_none());
        assert!(eye_basis(Vec3::ZERO, Vec3::Y).is_none());
        assert!(view_matrix(Vec3::ZERO, Vec3::NEG_Y * 2.0, Vec3::Y).is_none());
    }

    #[test]
    fn the_viewport_maps_the_ndc_cube_onto_the_window() {
        assert_eq!(viewport(Vec3::splat(-1.0), 640.0, 360.0), Vec3::ZERO);
        assert_eq!(
            viewport(Vec3::ONE, 640.0, 360.0),
            Vec3::new(640.0, 360.0, 1.0)
        );
        assert_eq!(
            viewport(Vec3::ZERO, 640.0, 360.0),
            Vec3::new(320.0, 180.0, 0.5)
        );
    }
}
