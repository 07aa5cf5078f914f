//! The `ao` scene: two walls meeting the floor in a corner, blocks against them and on each
//! other, a sphere on the floor, under deferred Phong (when chapter 7 is compiled in), so the
//! occlusion in the creases shows.

use crate::sandbox::camera::View;
use crate::sandbox::{SceneCtx, apply_assignment};
use bevy::prelude::*;

/// Deferred Phong with this ambient term (when chapter 7 is compiled in: the chapter's terms
/// show in the lighting pass).
fn deferred_phong(ctx: &mut SceneCtx, scene: &str, ambient: f32) {
    for set in [
        "deferred.mode=phong".to_string(),
        format!("deferred.ambient={ambient}"),
    ] {
        if let Err(e) = apply_assignment(ctx.world, &set) {
            info!(
                "{scene} scene: the shadows and the occlusion show in the deferred modes, and {e}"
            );
        }
    }
}

pub(super) fn build_ao_scene(ctx: &mut SceneCtx) {
    // Deferred Phong with a strong ambient term, which the occlusion darkens.
    deferred_phong(ctx, "ao", 0.45);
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

/// The `shadows` scene: a box, a column, a sphere and a torus on a plane under deferred Phong,
/// the sun low enough that the shadows are long, to see the shadow map, its bias and its PCF.
pub(super) fn build_shadows_scene(ctx: &mut SceneCtx) {
    deferred_phong(ctx, "shadows", 0.3);
    ctx.ground(40.0);
    ctx.sun(6000.0);
    let white = ctx.color(Color::srgb(0.85, 0.85, 0.82));
    let warm = ctx.color(Color::srgb(0.9, 0.6, 0.4));
    let blue = ctx.color(Color::srgb(0.4, 0.55, 0.9));
    let block = ctx.mesh(Cuboid::new(1.5, 1.5, 1.5));
    ctx.spawn((
        Mesh3d(block),
        MeshMaterial3d(warm),
        Transform::from_xyz(0.0, 0.75, 0.0),
    ));
    let column = ctx.mesh(Cylinder::new(0.3, 4.0));
    ctx.spawn((
        Mesh3d(column),
        MeshMaterial3d(white.clone()),
        Transform::from_xyz(-3.0, 2.0, -1.5),
    ));
    let ball = ctx.mesh(Sphere::new(0.9).mesh().uv(48, 24));
    ctx.spawn((
        Mesh3d(ball),
        MeshMaterial3d(blue),
        Transform::from_xyz(2.5, 0.9, 2.0),
    ));
    let ring = ctx.mesh(Torus::new(0.45, 0.9));
    ctx.spawn((
        Mesh3d(ring),
        MeshMaterial3d(white),
        Transform::from_xyz(-1.5, 1.6, 3.0).with_rotation(Quat::from_rotation_x(1.2)),
    ));
    ctx.set_view(View {
        focus: Vec3::new(-1.0, 0.5, -0.5),
        yaw: 2.3,
        pitch: 0.5,
        distance: 13.0,
    });
}

/// The box in the `shadow_box` scene: its centre and half extents.
pub const SHADOW_BOX: (Vec3, Vec3) = (Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 1.0));

/// The `shadow_box` scene: one box on a plane in a low sun, the simplest shadow (and the tests'
/// scene: its shadow is where a ray towards the sun meets [`SHADOW_BOX`]).
pub(super) fn build_shadow_box_scene(ctx: &mut SceneCtx) {
    deferred_phong(ctx, "shadow_box", 0.3);
    ctx.ground(30.0);
    ctx.sun(6000.0);
    let white = ctx.color(Color::srgb(0.85, 0.85, 0.82));
    let (centre, half) = SHADOW_BOX;
    let block = ctx.mesh(Cuboid::from_size(half * 2.0));
    ctx.spawn((
        Mesh3d(block),
        MeshMaterial3d(white),
        Transform::from_translation(centre),
    ));
    ctx.set_view(View {
        focus: Vec3::new(-1.0, 0.5, -1.0),
        yaw: 2.3,
        pitch: 0.6,
        distance: 11.0,
    });
}
