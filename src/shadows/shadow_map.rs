//! The shadow map of section 8.1 in plain math: the sun's view V_l, the orthographic box P_l
//! fitted to the scene's bounds or to a slice of the view, the bias matrix T S from clip space
//! to the map's texture space, and the whole eye-space-to-light-texture transform
//! T S P_l V_l V_e^-1 that the visibility pass applies to the G-buffer's eye-space positions;
//! which meshes cast into the box; the PCF kernels; and a ray test against boxes, the CPU
//! reference the tests compare the shadow factor with.

use bevy::math::{Affine3A, Mat4, Vec2, Vec3, Vec4Swizzles};

/// The light's view V_l: from the origin looking along `-towards_sun` (a right-handed view
/// looking down its -z), with an up vector that is never parallel to it.
pub fn light_from_world(towards_sun: Vec3) -> Mat4 {
    let d = -towards_sun.normalize_or(Vec3::Y);
    let up = if d.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    Mat4::look_to_rh(Vec3::ZERO, d, up)
}

/// The orthographic box in light space: x and y across the map, z along the light (the light
/// looks down -z, so larger z is nearer the sun).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBox {
    pub light_from_world: Mat4,
    pub min: Vec3,
    pub max: Vec3,
}

/// Light-space bounds of points.
pub fn bounds(
    light_from_world: Mat4,
    points: impl IntoIterator<Item = Vec3>,
) -> Option<(Vec3, Vec3)> {
    let mut it = points
        .into_iter()
        .map(|p| light_from_world.transform_point3(p));
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// The eight corners of a world-space box.
pub fn corners(min: Vec3, max: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        )
    })
}

impl LightBox {
    /// The box around `scene` (world-space min and max): the map covers the whole scene.
    pub fn fit_scene(towards_sun: Vec3, scene: (Vec3, Vec3)) -> Self {
        let light_from_world = light_from_world(towards_sun);
        let (min, max) = bounds(light_from_world, corners(scene.0, scene.1)).unwrap_or_default();
        Self {
            light_from_world,
            min,
            max,
        }
        .padded()
    }

    /// The box around a slice of the view (`slice`: its eight world-space corners), as a
    /// sphere so that its size does not change as the view turns, its x and y snapped to whole
    /// texels of a `resolution`-texel map so that the shadows do not shimmer as the view moves,
    /// and its z reaching back to the scene's bounds so that every caster between the sun and
    /// the slice is in it.
    pub fn fit_view(
        towards_sun: Vec3,
        slice: &[Vec3; 8],
        scene: (Vec3, Vec3),
        resolution: u32,
    ) -> Self {
        let light_from_world = light_from_world(towards_sun);
        let centre = slice.iter().copied().sum::<Vec3>() / 8.0;
        let radius = slice
            .iter()
            .map(|p| p.distance(centre))
            .fold(0.0f32, f32::max)
            .max(1e-3);
        let c = light_from_world.transform_point3(centre);
        let texel = 2.0 * radius / resolution.max(1) as f32;
        let snap = |v: f32| (v / texel).floor() * texel;
        let lo = Vec2::new(snap(c.x - radius), snap(c.y - radius));
        let hi = lo + Vec2::splat(2.0 * radius);
        let (_, scene_hi) = bounds(light_from_world, corners(scene.0, scene.1)).unwrap_or((c, c));
        Self {
            light_from_world,
            min: lo.extend(c.z - radius),
            max: hi.extend(scene_hi.z.max(c.z + radius)),
        }
        .padded_z()
    }

    /// A little room around the scene in every direction (a box around a flat plane has no
    /// depth otherwise).
    fn padded(self) -> Self {
        let pad = ((self.max - self.min).max_element() * 0.01).max(0.01);
        Self {
            min: self.min - Vec3::splat(pad),
            max: self.max + Vec3::splat(pad),
            ..self
        }
    }

    fn padded_z(self) -> Self {
        let pad = ((self.max.z - self.min.z) * 0.01).max(0.01);
        Self {
            min: self.min - Vec3::Z * pad,
            max: self.max + Vec3::Z * pad,
            ..self
        }
    }

    /// P_l: light space to clip space, the box to x, y in [-1, 1] and depth in [0, 1] (0 nearest
    /// the sun).
    pub fn clip_from_light(&self) -> Mat4 {
        Mat4::orthographic_rh(
            self.min.x,
            self.max.x,
            self.min.y,
            self.max.y,
            -self.max.z,
            -self.min.z,
        )
    }

    /// P_l V_l.
    pub fn clip_from_world(&self) -> Mat4 {
        self.clip_from_light() * self.light_from_world
    }

    /// T S P_l V_l: world space to the map's texture space (u right, v down, depth).
    pub fn texture_from_world(&self) -> Mat4 {
        texture_from_clip() * self.clip_from_world()
    }

    /// The book's T S P_l V_l V_e^-1: eye space (the G-buffer's positions) to the map's
    /// texture space, for a camera whose world-from-view is `world_from_view` (V_e^-1).
    pub fn texture_from_view(&self, world_from_view: Mat4) -> Mat4 {
        self.texture_from_world() * world_from_view
    }

    /// The world size of one texel of a `resolution`-texel map (the larger of x and y).
    pub fn texel_size(&self, resolution: u32) -> f32 {
        let extent = (self.max - self.min).truncate();
        extent.max_element() / resolution.max(1) as f32
    }

    /// The box's depth along the light, in world units (depth 0 to 1 in the map).
    pub fn depth_range(&self) -> f32 {
        (self.max.z - self.min.z).max(1e-6)
    }

    /// The texel a world point falls in for a `resolution`-texel map and its depth, or `None`
    /// outside the box (the domain test: such points are lit).
    pub fn texel_of(&self, p: Vec3, resolution: u32) -> Option<(u32, u32, f32)> {
        let t = self.texture_from_world() * p.extend(1.0);
        let t = t.xyz() / t.w;
        if t.x < 0.0 || t.x >= 1.0 || t.y < 0.0 || t.y >= 1.0 || t.z < 0.0 || t.z > 1.0 {
            return None;
        }
        let n = resolution as f32;
        Some(((t.x * n) as u32, (t.y * n) as u32, t.z))
    }

    /// Does a mesh's box (local `min`, `max` under `world_from_local`) reach into the light box?
    /// Casters are the meshes that do.
    pub fn reaches(&self, world_from_local: &Affine3A, min: Vec3, max: Vec3) -> bool {
        let centre = (min + max) * 0.5;
        let half = (max - min) * 0.5;
        let light = Affine3A::from_mat4(self.light_from_world) * *world_from_local;
        let c = light.transform_point3(centre);
        let m = bevy::math::Mat3::from(light.matrix3);
        // The box's half extents in light space: |M| h.
        let h = Vec3::new(
            m.row(0).abs().dot(half),
            m.row(1).abs().dot(half),
            m.row(2).abs().dot(half),
        );
        (c - h).cmple(self.max).all() && (c + h).cmpge(self.min).all()
    }
}

/// T S: clip space to texture space, x and y from [-1, 1] to [0, 1] with v downwards (the
/// texture's rows start at the top), depth unchanged.
pub fn texture_from_clip() -> Mat4 {
    Mat4::from_cols_array(&[
        0.5, 0.0, 0.0, 0.0, //
        0.0, -0.5, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0, //
        0.5, 0.5, 0.0, 1.0,
    ])
}

/// The world-space corners of the slice of a view between view depths `near` and `far`
/// (positive distances in front of the eye), for any projection `clip_from_view` (Bevy's
/// reverse-Z and infinite ones included).
pub fn view_slice(clip_from_view: Mat4, world_from_view: Mat4, near: f32, far: f32) -> [Vec3; 8] {
    let view_from_clip = clip_from_view.inverse();
    let ndc_z = |d: f32| {
        let c = clip_from_view * Vec3::new(0.0, 0.0, -d).extend(1.0);
        c.z / c.w
    };
    let (zn, zf) = (ndc_z(near), ndc_z(far));
    std::array::from_fn(|i| {
        let ndc = Vec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { zn } else { zf },
        );
        let v = view_from_clip * ndc.extend(1.0);
        world_from_view.transform_point3(v.xyz() / v.w)
    })
}

/// The depth bias of a pixel whose normal makes cos(theta) = `n_dot_l` with the light: the
/// constant part plus the slope-scaled part, `slope` texels' worth of the surface's rise over
/// one texel (tan theta, at most 10), grown by the PCF kernel's reach in texels (a tap that far
/// away sees the surface that much higher), in world units.
pub fn bias(constant: f32, slope: f32, texel: f32, n_dot_l: f32, reach: f32) -> f32 {
    let c = n_dot_l.clamp(1e-3, 1.0);
    let tan = ((1.0 - c * c).sqrt() / c).min(10.0);
    constant + slope * texel * tan * (1.0 + reach)
}

/// How far a kernel's taps reach from the centre, in texels.
pub fn kernel_reach(kernel: Kernel, radius: f32) -> f32 {
    match kernel {
        Kernel::Nearest | Kernel::Hardware => 0.0,
        Kernel::Box3 => 1.0,
        Kernel::Box5 => 2.0,
        Kernel::Poisson => radius,
    }
}

/// The PCF kernels of the visibility pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// One depth compare at the nearest texel: hard, blocky edges.
    Nearest,
    /// One compare through the comparison sampler: the hardware's 2x2 PCF, bilinear.
    Hardware,
    /// 3x3 hardware taps one texel apart.
    Box3,
    /// 5x5 hardware taps.
    Box5,
    /// Hardware taps at the points of a Poisson disc.
    Poisson,
}

/// The Poisson disc's points.
pub const POISSON_POINTS: usize = 16;

/// The offsets (in texels) of a kernel's taps; for the Poisson disc, `radius` texels wide.
pub fn kernel_offsets(kernel: Kernel, radius: f32) -> Vec<Vec2> {
    let grid = |n: i32| {
        let h = n / 2;
        (-h..=h)
            .flat_map(|y| (-h..=h).map(move |x| Vec2::new(x as f32, y as f32)))
            .collect()
    };
    match kernel {
        Kernel::Nearest | Kernel::Hardware => vec![Vec2::ZERO],
        Kernel::Box3 => grid(3),
        Kernel::Box5 => grid(5),
        Kernel::Poisson => poisson_disc().iter().map(|p| *p * radius).collect(),
    }
}

/// A Poisson disc of [`POISSON_POINTS`] points in the unit disc, no two nearer than 0.3: dart
/// throwing from a fixed seed (the same disc every run).
pub fn poisson_disc() -> [Vec2; POISSON_POINTS] {
    let mut state = 0x9e37_79b9u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32
    };
    let mut points: Vec<Vec2> = Vec::with_capacity(POISSON_POINTS);
    let mut min_distance = 0.3f32;
    let mut tries = 0;
    while points.len() < POISSON_POINTS {
        let p = Vec2::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0);
        tries += 1;
        if tries > 10_000 {
            // Never reached with these constants; loosen rather than loop for ever.
            min_distance *= 0.9;
            tries = 0;
        }
        if p.length() <= 1.0 && points.iter().all(|q| q.distance(p) >= min_distance) {
            points.push(p);
        }
    }
    std::array::from_fn(|i| points[i])
}

/// Where a ray first meets a box (slab test): the distance along `dir`, if it does at a
/// positive distance.
pub fn ray_box(origin: Vec3, dir: Vec3, min: Vec3, max: Vec3) -> Option<f32> {
    let inv = dir.recip();
    let t0 = (min - origin) * inv;
    let t1 = (max - origin) * inv;
    let near = t0.min(t1).max_element();
    let far = t0.max(t1).min_element();
    (far >= near.max(0.0)).then_some(near.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SUN: Vec3 = Vec3::new(0.3, 0.8, 0.5);

    #[test]
    fn a_point_straight_under_the_sun_lands_where_its_caster_does() {
        let b = LightBox::fit_scene(SUN, (Vec3::splat(-10.0), Vec3::splat(10.0)));
        let top = Vec3::new(1.0, 3.0, -2.0);
        let below = top - SUN.normalize() * 4.0;
        let (tx, ty, tz) = b.texel_of(top, 1024).unwrap();
        let (bx, by, bz) = b.texel_of(below, 1024).unwrap();
        assert!(tx.abs_diff(bx) <= 1 && ty.abs_diff(by) <= 1);
        // Nearer the sun: smaller depth, by the distance over the box's depth.
        assert!(tz < bz);
        assert!(((bz - tz) * b.depth_range() - 4.0).abs() < 1e-3);
    }

    #[test]
    fn the_scene_box_maps_its_corners_into_the_unit_cube_and_outside_is_outside() {
        let scene = (Vec3::new(-5.0, 0.0, -3.0), Vec3::new(5.0, 2.0, 3.0));
        let b = LightBox::fit_scene(SUN, scene);
        let m = b.texture_from_world();
        for c in corners(scene.0, scene.1) {
            let t = m.project_point3(c);
            assert!(t.cmpge(Vec3::ZERO).all() && t.cmple(Vec3::ONE).all(), "{t}");
        }
        assert!(b.texel_of(Vec3::new(50.0, 0.0, 0.0), 512).is_none());
        // The light's up is +y in the map's v downwards: a point higher along light-space y
        // has a smaller v.
        let light_up = b.light_from_world.inverse().transform_vector3(Vec3::Y);
        let (_, v0, _) = b.texel_of(Vec3::ZERO, 512).unwrap();
        let (_, v1, _) = b.texel_of(light_up, 512).unwrap();
        assert!(v1 < v0);
    }

    #[test]
    fn the_eye_space_transform_is_the_world_one_after_the_inverse_view() {
        let b = LightBox::fit_scene(SUN, (Vec3::splat(-4.0), Vec3::splat(4.0)));
        let world_from_view =
            Mat4::from_rotation_y(0.7) * Mat4::from_translation(Vec3::new(1.0, 2.0, 9.0));
        let p_world = Vec3::new(0.5, 1.0, -1.5);
        let p_eye = world_from_view.inverse().transform_point3(p_world);
        let a = b.texture_from_view(world_from_view).project_point3(p_eye);
        let w = b.texture_from_world().project_point3(p_world);
        assert!(a.distance(w) < 1e-5);
    }

    #[test]
    fn the_view_fit_covers_the_slice_stays_square_and_moves_in_whole_texels() {
        let clip = Mat4::perspective_infinite_reverse_rh(0.8, 16.0 / 9.0, 0.1);
        let scene = (
            Vec3::new(-100.0, -1.0, -100.0),
            Vec3::new(100.0, 20.0, 100.0),
        );
        let fit = |x: f32| {
            let world_from_view = Mat4::from_translation(Vec3::new(x, 3.0, 10.0));
            let slice = view_slice(clip, world_from_view, 0.1, 30.0);
            (LightBox::fit_view(SUN, &slice, scene, 1024), slice)
        };
        let (b, slice) = fit(0.0);
        for c in slice {
            let t = b.texture_from_world().project_point3(c);
            assert!(t.cmpge(Vec3::ZERO).all() && t.cmple(Vec3::ONE).all(), "{t}");
        }
        let e = b.max - b.min;
        assert!((e.x - e.y).abs() < 1e-3);
        // The scene's top is in (every caster above the slice).
        let top = b
            .texture_from_world()
            .project_point3(Vec3::new(0.0, 20.0, 0.0));
        assert!(top.z >= 0.0);
        let (b2, _) = fit(0.37);
        let texel = b.texel_size(1024);
        let shift = (b2.min.x - b.min.x) / texel;
        assert!((shift - shift.round()).abs() < 1e-2, "moved {shift} texels");
    }

    #[test]
    fn casters_are_the_boxes_that_reach_into_the_light_box() {
        let b = LightBox::fit_scene(SUN, (Vec3::splat(-2.0), Vec3::splat(2.0)));
        let inside = Affine3A::from_translation(Vec3::new(1.0, 0.0, 0.0));
        let far = Affine3A::from_translation(Vec3::new(40.0, 0.0, 0.0));
        let turned = Affine3A::from_rotation_translation(
            bevy::math::Quat::from_rotation_y(0.8),
            Vec3::new(3.0, 0.0, 0.0),
        );
        assert!(b.reaches(&inside, Vec3::splat(-0.5), Vec3::splat(0.5)));
        assert!(!b.reaches(&far, Vec3::splat(-0.5), Vec3::splat(0.5)));
        assert!(b.reaches(&turned, Vec3::splat(-1.5), Vec3::splat(1.5)));
    }

    #[test]
    fn the_bias_grows_with_the_slope() {
        assert_eq!(bias(0.02, 1.0, 0.1, 1.0, 0.0), 0.02);
        let b45 = bias(0.02, 1.0, 0.1, std::f32::consts::FRAC_1_SQRT_2, 0.0);
        assert!((b45 - 0.12).abs() < 1e-4);
        assert!(bias(0.0, 1.0, 0.1, 0.0, 0.0) <= 1.0 + 1e-6);
        // A 5x5 kernel reaches two texels: three times the slope part.
        let wide = bias(
            0.02,
            1.0,
            0.1,
            std::f32::consts::FRAC_1_SQRT_2,
            kernel_reach(Kernel::Box5, 0.0),
        );
        assert!((wide - 0.32).abs() < 1e-4);
    }

    #[test]
    fn the_kernels_have_their_taps_and_the_disc_is_a_poisson_disc() {
        assert_eq!(kernel_offsets(Kernel::Hardware, 1.0).len(), 1);
        assert_eq!(kernel_offsets(Kernel::Box3, 1.0).len(), 9);
        assert_eq!(kernel_offsets(Kernel::Box5, 1.0).len(), 25);
        assert!(kernel_offsets(Kernel::Box5, 1.0).contains(&Vec2::new(-2.0, 2.0)));
        let d = poisson_disc();
        assert_eq!(d, poisson_disc());
        for (i, p) in d.iter().enumerate() {
            assert!(p.length() <= 1.0);
            for q in &d[i + 1..] {
                assert!(p.distance(*q) >= 0.3 * 0.9f32.powi(3), "{p} {q}");
            }
        }
        let wide = kernel_offsets(Kernel::Poisson, 3.0);
        assert!(wide.iter().all(|p| p.length() <= 3.0 + 1e-5));
    }

    #[test]
    fn the_ray_test_meets_boxes_ahead_only() {
        let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
        assert_eq!(
            ray_box(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y, lo, hi),
            Some(4.0)
        );
        assert_eq!(ray_box(Vec3::new(0.0, 5.0, 0.0), Vec3::Y, lo, hi), None);
        assert_eq!(ray_box(Vec3::new(3.0, 5.0, 0.0), -Vec3::Y, lo, hi), None);
        assert!(
            ray_box(
                Vec3::new(2.0, -0.5, 0.0),
                Vec3::new(-1.0, 0.5, 0.0).normalize(),
                lo,
                hi
            )
            .is_some()
        );
    }
}
