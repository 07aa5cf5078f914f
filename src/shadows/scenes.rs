//! The `ao` scene: two walls meeting the floor in a corner, blocks against them and on each
//! other, a sphere on the floor, under deferred Phong (when chapter 7 is compiled in), so the
//! occlusion in the creases shows.

use crate::sandbox::camera::View;
use crate::sandbox::{SceneCtx, apply_assignment};
use bevy::prelude::*;

pub(super) fn build_ao_scene(ctx: &mut SceneCtx) {
    // Deferred Phong with a strong ambient term, which the occlusion darkens.
    for set in ["deferred.mode=phong", "deferred.ambient=0.45"] {
        if let Err(e) = apply_assignment(ctx.world, set) {
            info!("ao scene: the occlusion shows in the deferred modes, and {e}");
        }
    }
    ctx.ground(40.0);
    ctx.sun(5000.0);
    let white = ctx.color(Color::srgb(0.85, 0.85, 0.82));
    let warm = ctx.color(Color::srgb(0.9, 0.6, 0.4));
    let blue = ctx.color(Color::srgb(0.4, 0.55, 0.9));
    let wall = ctx.mesh(Cuboid::new(8.0, 4.0, 0.2));
    let side = ctx.mesh(Cuboid::new(0.2, 4.0, 8.0));
    ctx.spawn((
        Mesh3d(wall),
        MeshMaterial3d(white.clone()),
        Transform::from_xyz(0.0, 2.0, -4.0),
    ));
    ctx.spawn((
        Mesh3d(side),
        MeshMaterial3d(white.clone()),
        Transform::from_xyz(-4.0, 2.0, 0.0),
    ));
    let block = ctx.mesh(Cuboid::new(1.0, 1.0, 1.0));
    for (p, m) in [
        (Vec3::new(-3.4, 0.5, -3.4), warm.clone()),
        (Vec3::new(-2.3, 0.5, -3.4), blue.clone()),
        (Vec3::new(-3.4, 1.5, -3.4), white.clone()),
        (Vec3::new(-3.4, 0.5, -2.3), blue),
        (Vec3::new(0.5, 0.5, -1.0), warm),
    ] {
        ctx.spawn((
            Mesh3d(block.clone()),
            MeshMaterial3d(m),
            Transform::from_translation(p),
        ));
    }
    let ball = ctx.mesh(Sphere::new(0.8).mesh().uv(48, 24));
    ctx.spawn((
        Mesh3d(ball),
        MeshMaterial3d(white),
        Transform::from_xyz(1.5, 0.8, 1.5),
    ));
    ctx.set_view(View {
        focus: Vec3::new(-1.0, 1.0, -1.0),
        yaw: 0.75,
        pitch: 0.45,
        distance: 10.0,
    });
}
