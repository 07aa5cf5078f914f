//! The water as a portal: the reflection and refraction can only show through the water's
//! surface, so each renders just the rectangle the surface covers on screen (Bevy's
//! `SubCameraView`, a viewport of that size and a frustum cut to it, so Bevy culls everything
//! outside it for these cameras) and nothing at all while the pool is off screen
//! (`water.mirror_fit`). The water's shader clamps its two lookups to the rectangle drawn.

use bevy::camera::primitives::Frustum;
use bevy::camera::{CameraProjection, SubCameraView};
use bevy::math::primitives::ViewFrustum;
use bevy::prelude::*;

/// How far the surface may rise or fall from rest (m): the box the rectangle is fitted to.
pub const WAVE_REACH: f32 = 0.5;
/// Pixels added on each side of the fitted rectangle, for the warped lookups near its edge.
pub const MARGIN_PX: u32 = 2;

/// The part of the screen (`0..1`, y down, over the viewport) the box `lo..hi` covers, seen
/// through `clip_from_view` from `view_from_world` with its near plane at `near`; `None`
/// when none of it is in front of the camera and inside the view. Conservative: the
/// rectangle bounds the box's projected corners, with each edge that crosses the near
/// plane cut there.
pub fn screen_rect(
    clip_from_view: Mat4,
    view_from_world: Mat4,
    near: f32,
    lo: Vec3,
    hi: Vec3,
) -> Option<Rect> {
    let corner = |i: usize| {
        let p = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        view_from_world.transform_point3(p)
    };
    let corners: [Vec3; 8] = std::array::from_fn(corner);
    // In front of the near plane: view z at most -near (Bevy's cameras look down -z).
    let plane = -near;
    let mut points: Vec<Vec3> = corners.iter().copied().filter(|c| c.z <= plane).collect();
    for a in 0..8 {
        for bit in [1, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            let (p, q) = (corners[a], corners[b]);
            if (p.z <= plane) != (q.z <= plane) {
                let t = (plane - p.z) / (q.z - p.z);
                points.push(p.lerp(q, t));
            }
        }
    }
    if points.is_empty() {
        return None;
    }
    let mut min = Vec2::splat(f32::INFINITY);
    let mut max = Vec2::splat(f32::NEG_INFINITY);
    for p in points {
        let c = clip_from_view * p.extend(1.0);
        let ndc = c.truncate().truncate() / c.w.max(f32::EPSILON);
        let uv = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        min = min.min(uv);
        max = max.max(uv);
    }
    let min = min.max(Vec2::ZERO);
    let max = max.min(Vec2::ONE);
    (min.x < max.x && min.y < max.y).then(|| Rect::from_corners(min, max))
}

/// `rect` (`0..1` over a viewport of `size` pixels) in whole pixels of that viewport, grown by
/// `margin` on each side and kept inside it: the sub-view's offset and size. `None` when it
/// covers no pixel.
pub fn pixel_rect(rect: Rect, size: UVec2, margin: u32) -> Option<URect> {
    if size.x == 0 || size.y == 0 {
        return None;
    }
    let s = size.as_vec2();
    let min = (rect.min * s).floor().max(Vec2::ZERO).as_uvec2();
    let max = (rect.max * s).ceil().min(s).as_uvec2();
    let min = min.saturating_sub(UVec2::splat(margin));
    let max = (max + UVec2::splat(margin)).min(size);
    (min.x < max.x && min.y < max.y).then_some(URect::from_corners(min, max))
}

/// The sub-view of a viewport of `full` pixels that `px` picks.
pub fn sub_view(full: UVec2, px: URect) -> SubCameraView {
    SubCameraView {
        full_size: full,
        offset: px.min.as_vec2(),
        size: px.size(),
    }
}

/// After Bevy fits each camera's frustum to its whole projection, a water camera with a
/// sub-view gets the frustum of that sub-view, so Bevy culls for it all the sub-view leaves
/// out (Bevy 0.19's `update_frusta` ignores sub-views).
pub fn fit_frusta(
    mut cameras: Query<
        (&Camera, &Projection, &GlobalTransform, &mut Frustum),
        With<super::render::WaterCamera>,
    >,
) {
    for (camera, projection, transform, mut frustum) in &mut cameras {
        let (Some(sub), Projection::Perspective(p)) = (camera.sub_camera_view, projection) else {
            continue;
        };
        let clip_from_world = p.get_clip_from_view_for_sub(&sub) * transform.affine().inverse();
        *frustum = Frustum(ViewFrustum::from_clip_from_world_custom_far(
            &clip_from_world,
            &transform.translation(),
            &transform.back(),
            p.far,
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: Vec3, target: Vec3) -> (Mat4, Mat4, f32) {
        let p = PerspectiveProjection {
            aspect_ratio: 16.0 / 9.0,
            ..default()
        };
        let view_from_world = Transform::from_translation(eye)
            .looking_at(target, Vec3::Y)
            .to_matrix()
            .inverse();
        (p.get_clip_from_view(), view_from_world, p.near)
    }

    fn on_screen(clip_from_view: Mat4, view_from_world: Mat4, p: Vec3) -> Vec2 {
        let c = clip_from_view * view_from_world * p.extend(1.0);
        let ndc = c.truncate().truncate() / c.w;
        Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5)
    }

    #[test]
    fn a_box_ahead_gets_the_rectangle_of_its_corners() {
        let (clip, view, near) = camera(Vec3::new(0.0, 8.0, 20.0), Vec3::ZERO);
        let (lo, hi) = (Vec3::new(-2.0, -0.5, -2.0), Vec3::new(2.0, 0.5, 2.0));
        let r = screen_rect(clip, view, near, lo, hi).unwrap();
        assert!(r.width() < 0.5 && r.height() < 0.5, "{r:?}");
        for i in 0..8 {
            let p = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let s = on_screen(clip, view, p);
            assert!(r.contains(s), "corner {p} at {s} outside {r:?}");
        }
        // The box's centre is inside, and the box is centred across the view as it stands.
        let centre = on_screen(clip, view, Vec3::ZERO);
        assert!(r.contains(centre));
        assert!((r.center().x - 0.5).abs() < 1e-3, "{r:?}");
    }

    #[test]
    fn a_box_behind_or_beside_the_camera_covers_nothing() {
        let (clip, view, near) = camera(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, 2.0, -10.0));
        let behind = screen_rect(
            clip,
            view,
            near,
            Vec3::new(-3.0, 0.0, 5.0),
            Vec3::new(3.0, 1.0, 9.0),
        );
        assert_eq!(behind, None);
        let beside = screen_rect(
            clip,
            view,
            near,
            Vec3::new(40.0, 0.0, -12.0),
            Vec3::new(46.0, 1.0, -8.0),
        );
        assert_eq!(beside, None);
    }

    #[test]
    fn standing_in_the_box_the_rectangle_is_cut_at_the_near_plane() {
        // Just above a wide pool, looking down across it: part of it is behind the camera.
        let (clip, view, near) = camera(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, -10.0));
        let r = screen_rect(
            clip,
            view,
            near,
            Vec3::new(-10.0, -0.5, -10.0),
            Vec3::new(10.0, 0.5, 10.0),
        )
        .unwrap();
        // The water below the eye fills the bottom of the view edge to edge.
        assert_eq!(r.max, Vec2::ONE, "{r:?}");
        assert_eq!(r.min.x, 0.0, "{r:?}");
        // The far edge, 10 m ahead and 1 m below the eye, is below the middle.
        assert!(r.min.y > 0.4 && r.min.y < 0.6, "{r:?}");
    }

    #[test]
    fn pixels_grow_by_the_margin_and_stay_inside() {
        let size = UVec2::new(200, 100);
        let px = pixel_rect(
            Rect::from_corners(Vec2::new(0.1, 0.2), Vec2::new(0.5, 1.0)),
            size,
            2,
        )
        .unwrap();
        assert_eq!(px, URect::new(18, 18, 102, 100));
        let whole = pixel_rect(Rect::from_corners(Vec2::ZERO, Vec2::ONE), size, 2).unwrap();
        assert_eq!(whole, URect::new(0, 0, 200, 100));
        assert_eq!(
            pixel_rect(Rect::from_corners(Vec2::ZERO, Vec2::ONE), UVec2::ZERO, 2),
            None
        );
        let sub = sub_view(size, px);
        assert_eq!(sub.size, UVec2::new(84, 82));
        assert_eq!(sub.offset, Vec2::new(18.0, 18.0));
    }

    #[test]
    fn the_sub_view_of_the_rectangle_sees_what_the_whole_view_sees_there() {
        // A point inside the rectangle lands at the same place of the sub-view's image.
        let p = PerspectiveProjection {
            aspect_ratio: 2.0,
            ..default()
        };
        let full = UVec2::new(200, 100);
        let px = URect::new(40, 20, 140, 90);
        let sub = sub_view(full, px);
        let world = Vec3::new(0.7, -0.3, -6.0);
        let whole = p.get_clip_from_view() * world.extend(1.0);
        let part = p.get_clip_from_view_for_sub(&sub) * world.extend(1.0);
        let to_px = |c: Vec4, size: Vec2| {
            let ndc = c.truncate().truncate() / c.w;
            Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * size
        };
        let in_whole = to_px(whole, full.as_vec2());
        let in_part = to_px(part, px.size().as_vec2()) + px.min.as_vec2();
        assert!(in_whole.distance(in_part) < 1e-3, "{in_whole} vs {in_part}");
    }
}
