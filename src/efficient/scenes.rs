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
    let mut forest = ctx.world.resource_mut::<Forest>();
    forest.layout_key = None;
    forest.cap = None;
    ctx.set_view(View {
        focus: Vec3::new(0.0, 6.0, 0.0),
        yaw: 0.7,
        pitch: 0.3,
        distance: 140.0,
    });
}

/// The composed scenes' forest: as many trees as fill the site's square at the chapter's
/// spacing (at most `efficient.trees`), on whatever ground is published, out of the other
/// parts' sites. The layout is centred on the origin, as the forest scene's.
pub(super) fn build_forest_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    let spacing = ctx.world.resource::<EfficientParams>().spacing.max(0.1);
    let side = 2.0 * site.half.min_element() / spacing;
    ctx.spawn((ForestRoot, Transform::default(), Name::new("forest")));
    let mut forest = ctx.world.resource_mut::<Forest>();
    forest.cap = Some(((side * side) as u32).max(1));
    forest.layout_key = None;
}
