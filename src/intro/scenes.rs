//! The intro scene and the palette's Phong objects.

use super::*;
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::View;
use bevy::prelude::*;
use material::{PhongMaterial, phong_mesh};
use models::MeshData;

/// The built-in model for a choice.
pub fn builtin_mesh(model: BuiltinModel) -> MeshData {
    match model {
        BuiltinModel::Knot => models::torus_knot(2.0, 3.0, 192, 16, 0.42).fit(1.0),
        BuiltinModel::Sphere => models::uv_sphere(12, 8),
    }
}

pub(super) fn phong_material(ctx: &mut SceneCtx, color: Color) -> Handle<PhongMaterial> {
    let params = ctx
        .world
        .get_resource::<IntroParams>()
        .cloned()
        .unwrap_or_default();
    let mut m = PhongMaterial::new(color.to_linear());
    apply_params(&params, TURNTABLE_CENTER, &mut m);
    ctx.world.resource_mut::<Assets<PhongMaterial>>().add(m)
}

pub(super) fn build_scene(ctx: &mut SceneCtx) {
    ctx.ground(2000.0);
    ctx.sun(6000.0);
    let data = ctx
        .world
        .resource::<OpenedModel>()
        .0
        .clone()
        .map(|(_, d)| d);
    spawn_turntable_model(ctx, data, Transform::from_translation(TURNTABLE_CENTER));
    let bulb = ctx.mesh(Sphere::new(0.08).mesh().ico(2).unwrap());
    let bulb_mat = ctx.material(StandardMaterial {
        base_color: Color::WHITE,
        emissive: LinearRgba::rgb(6.0, 6.0, 4.0),
        unlit: true,
        ..default()
    });
    let light = ctx
        .world
        .get_resource::<IntroParams>()
        .map(|p| p.light_position())
        .unwrap_or(Vec3::Y * 4.0);
    ctx.spawn((
        Mesh3d(bulb),
        MeshMaterial3d(bulb_mat),
        Transform::from_translation(light),
        LightMarker,
        bevy::light::NotShadowCaster,
    ));
    ctx.set_view(View {
        focus: TURNTABLE_CENTER,
        yaw: 0.35,
        pitch: 0.25,
        distance: 3.7,
    });
}

/// The chapter's part of the world: the turntable's model on a stone plinth at the site, lit by
/// the chapter's own point light about it, spinning; drag it to turn it, W and V as in the
/// `intro` scene.
pub(super) fn build_turntable_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    const PLINTH: f32 = 1.0;
    let stone = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.62, 0.6, 0.56),
        perceptual_roughness: 0.9,
        ..default()
    });
    let plinth = ctx.mesh(Cylinder::new(0.55, PLINTH).mesh().resolution(24).build());
    ctx.spawn((
        Mesh3d(plinth),
        MeshMaterial3d(stone),
        Transform::from_translation(site.centre + Vec3::Y * (PLINTH / 2.0)),
        Name::new("turntable plinth"),
    ));
    spawn_turntable_model(
        ctx,
        None,
        Transform::from_translation(site.centre + Vec3::Y * (PLINTH + 0.55))
            .with_scale(Vec3::splat(0.5)),
    );
}

/// The turntable's model (an opened file's, else the built-in `intro.model`) in the panel's
/// colour, Phong-shaded, at `transform`.
fn spawn_turntable_model(ctx: &mut SceneCtx, data: Option<MeshData>, transform: Transform) {
    let data = data.unwrap_or_else(|| {
        builtin_mesh(
            ctx.world
                .get_resource::<IntroParams>()
                .map(|p| p.model)
                .unwrap_or_default(),
        )
    });
    let mesh = ctx.mesh(phong_mesh(&data));
    let color = ctx
        .world
        .get_resource::<IntroParams>()
        .map(|p| Color::from(p.model_color))
        .unwrap_or(Color::WHITE);
    let mat = phong_material(ctx, color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        transform,
        Turntable,
        Name::new("turntable model"),
    ));
}

pub(super) fn spawn_phong(
    ctx: &mut SceneCtx,
    at: Vec3,
    data: MeshData,
    color: Color,
    lift: f32,
) -> Entity {
    let mesh = ctx.mesh(phong_mesh(&data));
    let mat = phong_material(ctx, color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(at + Vec3::Y * lift).with_scale(Vec3::splat(0.6)),
    ))
    .id()
}

pub(super) fn spawn_knot(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    spawn_phong(
        ctx,
        at,
        builtin_mesh(BuiltinModel::Knot),
        Color::srgb(0.3, 0.6, 0.9),
        0.6,
    )
}

pub(super) fn spawn_sphere(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    spawn_phong(
        ctx,
        at,
        builtin_mesh(BuiltinModel::Sphere),
        Color::srgb(0.9, 0.75, 0.3),
        0.6,
    )
}
