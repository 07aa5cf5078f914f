//! The forest scene: the terrain of chapter 4 where it is in the build (and asked for), flat
//! ground as far as the forest reaches, the sun, and the forest's root.

use super::*;
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::View;

pub(super) fn build_forest(ctx: &mut SceneCtx) {
    let p = ctx.world.resource::<EfficientParams>().clone();
    let on_terrain = p.terrain && !crate::sandbox::scene::include_scene(ctx, "terrain").is_empty();
    if !on_terrain {
        ctx.sun(9000.0);
    }
    // Flat ground under (and beyond) the whole forest; the terrain, where there is one, rises
    // out of it in the middle.
    ctx.ground(forest::extent(p.trees, p.spacing) * 1.2 + 60.0);
    ctx.spawn((ForestRoot, Transform::default(), Name::new("forest")));
    ctx.world.resource_mut::<Forest>().layout_key = None;
    ctx.set_view(View {
        focus: Vec3::new(0.0, 6.0, 0.0),
        yaw: 0.7,
        pitch: 0.3,
        distance: 140.0,
    });
}
