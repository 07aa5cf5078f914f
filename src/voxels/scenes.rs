//! The caves scene.

use super::*;

pub(super) fn build_caves(ctx: &mut SceneCtx) {
    ctx.sun(9000.0);
    spawn_terrain_at(ctx, Vec3::ZERO);
    ctx.set_view(View {
        focus: Vec3::new(10.0, 8.0, 20.0),
        yaw: 0.5,
        pitch: 0.38,
        distance: 95.0,
    });
}

/// The composed scenes' caves: a grid as wide as the site (0.5 m voxels, at most the panel's
/// size), a hill that falls to the site's level at its sides, generated at the site
/// ([`world::fitted`]; the panel's own size and hill stay for the caves scene).
pub(super) fn build_caves_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    spawn_terrain_at(ctx, site.centre);
    ctx.world.resource_mut::<VoxelWorld>().fit = Some(site.half);
}

/// The voxel terrain's root (the grid is generated next frame, centred on `at`) and its
/// brush cursor.
fn spawn_terrain_at(ctx: &mut SceneCtx, at: Vec3) {
    let root = ctx
        .spawn((
            VoxelTerrain,
            Transform::from_translation(at),
            Visibility::default(),
            Name::new("voxel terrain"),
        ))
        .id();
    let cursor_mesh = ctx.mesh(Sphere::new(1.0).mesh().ico(3).expect("ico 3 is valid"));
    let cursor_mat = ctx.material(StandardMaterial {
        base_color: Color::srgba(1.0, 0.4, 0.2, 0.25),
        alpha_mode: AlphaMode::Blend,
        unlit: true,
        ..default()
    });
    ctx.spawn((
        Mesh3d(cursor_mesh),
        MeshMaterial3d(cursor_mat),
        Transform::from_scale(Vec3::ZERO),
        crate::sandbox::HiddenBy::chapter(super::ID),
        bevy::light::NotShadowCaster,
        tools::CursorBall,
        Name::new("voxel cursor"),
    ));
    world::attach_root(ctx.world, root);
}
