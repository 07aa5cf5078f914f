//! The fish scene.

use super::*;

pub(super) fn build_fish_scene(ctx: &mut SceneCtx) {
    ctx.ground(200.0);
    ctx.sun(8000.0);
    let p = ctx
        .world
        .get_resource::<AnimationParams>()
        .cloned()
        .unwrap_or_default();
    school::spawn_school_in(
        ctx,
        Vec3::new(0.0, 0.6, 0.0),
        Vec2::new(p.basin_x, p.basin_z) / 2.0,
        0.6,
        true,
    );
    ctx.set_view(View {
        focus: Vec3::new(0.0, 0.5, 0.0),
        yaw: 0.0,
        pitch: 1.0,
        distance: 19.0,
    });
}

/// The composed scenes' school: swimming in the site's rectangle at its centre's height (the
/// world gives it the pool's water, half way down).
pub(super) fn build_school_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    school::spawn_school_in(ctx, site.centre, site.half, site.centre.y, false);
}

/// The composed scenes' walkers: the skinned figure (section 12.2) and, a step beside it, the
/// pose-blended one (section 12.1), along the site's length from its west end, each standing
/// on whatever ground is published under it.
pub(super) fn build_walker_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    let start = site.centre - Vec3::X * walker::LANE / 2.0;
    let blended = walker::spawn_walker(ctx, start + Vec3::Z * 0.8);
    let skinned = walker::spawn_skinned_walker(ctx, start - Vec3::Z * 0.8);
    for e in [Some(blended), skinned].into_iter().flatten() {
        ctx.world
            .entity_mut(e)
            .insert(crate::sandbox::placement::OnGround::default());
    }
}
