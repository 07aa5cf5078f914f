//! Chapter 10's part of the world: a field of LoD rocks scattered over its site, each standing
//! on whatever ground the height fields publish under it (the core's [`OnGround`]), each drawn
//! at the level its distance from the camera picks and cross-faded by the dither masks as the
//! camera moves (`detail.lod_near`, `detail.lod_far`, `detail.lod_view=levels` to see them).

use super::lod_objects::spawn_rock;
use crate::sandbox::SceneCtx;
use crate::sandbox::placement::{OnGround, Site};
use crate::sandbox::random::random;
use bevy::prelude::*;

/// Rocks in the world's field.
pub const ROCKS: u32 = 36;

/// Where rock `i` of the field lies in its site, its scale and its turn (the same every load).
pub fn rock_place(site: &Site, i: u32) -> (Vec3, f32, f32) {
    let (u, v) = (random(i, 0) * 2.0 - 1.0, random(i, 1) * 2.0 - 1.0);
    let at = site.centre + Vec3::new(u * site.half.x, 0.0, v * site.half.y);
    // Mostly small stones, a few boulders.
    let scale = 0.35 + 1.4 * random(i, 2).powi(3);
    let yaw = random(i, 3) * std::f32::consts::TAU;
    (at, scale, yaw)
}

/// Builds the field (the part `rocks`).
pub(super) fn build_rocks_part(ctx: &mut SceneCtx, site: &Site) {
    for i in 0..ROCKS {
        let (at, scale, yaw) = rock_place(site, i);
        let root = spawn_rock(ctx, at);
        ctx.world.entity_mut(root).insert((
            Transform::from_translation(at)
                .with_rotation(Quat::from_rotation_y(yaw))
                .with_scale(Vec3::new(1.0, 0.7, 1.0) * scale),
            // Sunk by a third of its height, so it sits in the ground rather than on it.
            OnGround {
                offset: 0.45 * scale,
            },
            Name::new("LoD rock (world)"),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rocks_lie_inside_their_site_at_scales_from_stones_to_boulders() {
        let site = Site::spot("rocks", Vec3::new(10.0, 2.0, -4.0), Vec2::new(6.0, 3.0));
        let places: Vec<_> = (0..ROCKS).map(|i| rock_place(&site, i)).collect();
        for (at, scale, _) in &places {
            assert!(site.distance(at.x, at.z) == 0.0, "{at} outside");
            assert!((0.35..=1.75).contains(scale));
        }
        assert!(places.iter().any(|p| p.1 < 0.5) && places.iter().any(|p| p.1 > 0.9));
        assert_eq!(rock_place(&site, 5), places[5], "the same field every load");
    }
}
