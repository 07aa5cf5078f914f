//! The pool scene and the buoy.

use super::*;

pub(super) fn spawn_buoy(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let mesh = ctx.mesh(Sphere::new(0.35).mesh().uv(24, 16));
    let mat = ctx.color(Color::srgb(0.95, 0.35, 0.15));
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at),
        Floating { offset: 0.1 },
        Name::new("buoy"),
    ))
    .id()
}

/// The composed scenes' pool: its water at rest at the site's centre, the deck out to the
/// site's half width, the buoy and a few drops.
pub(super) fn build_pool_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    let c = site.centre;
    render::spawn_pool(ctx, c, site.half.min_element());
    spawn_buoy(ctx, c + Vec3::new(2.5, 0.0, -1.5));
    opening_drops(ctx, c);
}

/// A few drops, so the water is moving at first sight.
fn opening_drops(ctx: &mut SceneCtx, centre: Vec3) {
    for (x, z, r) in [(-3.0, -2.0, 0.35), (3.5, 2.5, 0.25), (0.5, 4.0, 0.3)] {
        ctx.world.write_message(WaterSplash {
            at: centre + Vec3::new(x, 0.0, z),
            radius: r,
            height: 0.12,
        });
    }
}

pub(super) fn build_pool(ctx: &mut SceneCtx) {
    ctx.sun(9000.0);
    render::spawn_pool(ctx, Vec3::ZERO, render::DECK);
    spawn_buoy(ctx, Vec3::new(2.5, 0.0, -1.5));
    // With the particles chapter in the build and on: a fountain in the middle, its jet
    // splashing the water.
    if crate::sandbox::spawn::spawn_at(ctx.world, "fountain", Vec3::new(0.0, -0.3, 0.0)).is_ok() {
        ctx.world
            .insert_resource(crate::sandbox::spawn::Selection(None));
    }
    opening_drops(ctx, Vec3::ZERO);
    ctx.set_view(View {
        focus: Vec3::new(0.0, 0.0, 0.0),
        yaw: 0.6,
        pitch: 0.32,
        distance: 20.0,
    });
}
