//! The turntable, the light marker, the keys, the materials following the parameters.

use super::*;
use crate::sandbox::camera::CameraRig;
use crate::sandbox::input::PointerState;
use bevy::input::mouse::AccumulatedMouseMotion;
use bevy::prelude::*;
use material::{PhongMaterial, phong_mesh};

/// Trackball state while the user drags the model.
#[derive(Resource, Default)]
pub(super) struct Trackball {
    dragging: bool,
}

/// Copies the chapter parameters into a material's uniform.
/// The panel's knobs into a material, its light placed about the turntable at `centre`.
pub fn apply_params(p: &IntroParams, centre: Vec3, m: &mut PhongMaterial) {
    let u = &mut m.uniform;
    let base = m.base_color.to_vec4();
    u.ambient = (base.truncate() * p.ambient).extend(1.0);
    u.diffuse = (base.truncate() * p.diffuse).extend(1.0);
    u.specular = Vec4::new(p.specular, p.specular, p.specular, 1.0);
    u.shininess = p.shininess;
    u.light_position = p.light_position_at(centre).extend(1.0);
    u.per_fragment = (p.shading == Shading::Fragment) as u32;
    u.blinn = (p.specular_model == Specular::Blinn) as u32;
    u.wireframe = p.wireframe as u32;
    u.line_width = p.line_width;
    u.white_fill = (p.wire_fill == WireFill::White) as u32;
    u.wire_color = LinearRgba::from(p.wire_color).to_vec4();
}

pub(super) fn sync_materials(
    params: Res<IntroParams>,
    mut materials: ResMut<Assets<PhongMaterial>>,
    added: Query<(), Added<MeshMaterial3d<PhongMaterial>>>,
    turntables: Query<&MeshMaterial3d<PhongMaterial>, With<Turntable>>,
    new_turntables: Query<(), Added<Turntable>>,
    centres: Query<&Transform, With<Turntable>>,
) {
    if !params.is_changed() && added.is_empty() && new_turntables.is_empty() {
        return;
    }
    // The light stands about the turntable wherever it is (the world puts one by the table).
    let centre = centres
        .iter()
        .next()
        .map_or(TURNTABLE_CENTER, |t| t.translation);
    for t in &turntables {
        if let Some(mut m) = materials.get_mut(&t.0) {
            m.base_color = LinearRgba::from(params.model_color);
        }
    }
    for (_, m) in materials.iter_mut() {
        apply_params(&params, centre, m);
    }
}

pub(super) fn place_light_marker(
    params: Res<IntroParams>,
    mut markers: Query<&mut Transform, With<LightMarker>>,
) {
    if !params.is_changed() {
        return;
    }
    for mut t in &mut markers {
        t.translation = params.light_position();
    }
}

pub(super) fn keys(
    keys: Res<ButtonInput<KeyCode>>,
    buttons: Res<ButtonInput<MouseButton>>,
    pointer: Res<PointerState>,
    mut params: ResMut<IntroParams>,
) {
    // Right-held is fly mode's WASD: W then moves the camera, it does not toggle.
    if pointer.keyboard_captured || buttons.pressed(MouseButton::Right) {
        return;
    }
    if keys.just_pressed(KeyCode::KeyW) {
        params.wireframe = !params.wireframe;
    }
    if keys.just_pressed(KeyCode::KeyV) {
        params.shading = match params.shading {
            Shading::Vertex => Shading::Fragment,
            Shading::Fragment => Shading::Vertex,
        };
    }
}

/// Replaces the turntable model when the `model` parameter changes (dropping a file's model).
pub(super) fn swap_builtin_model(
    params: Res<IntroParams>,
    mut last: Local<Option<BuiltinModel>>,
    mut opened: ResMut<OpenedModel>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut turntables: Query<&mut Mesh3d, With<Turntable>>,
) {
    let prev = last.replace(params.model);
    if prev.is_none() || prev == Some(params.model) {
        return;
    }
    opened.0 = None;
    let handle = meshes.add(phong_mesh(&builtin_mesh(params.model)));
    for mut m in &mut turntables {
        m.0 = handle.clone();
    }
}

/// Left-drag that starts on the turntable model spins it about the axis perpendicular to the
/// drag in the view plane (a virtual trackball); the camera does not orbit meanwhile.
pub(super) fn trackball(world: &mut World) {
    let buttons = world.resource::<ButtonInput<MouseButton>>().clone();
    let ray = crate::sandbox::input::cursor_ray(world);
    let blocked = world.resource::<PointerState>().blocks(ray.map(|(c, _)| c));
    if buttons.just_pressed(MouseButton::Left) && !blocked {
        let hit =
            ray.and_then(|(_, ray)| crate::sandbox::spawn::pick(world, ray.origin, *ray.direction));
        let on_model = hit.is_some_and(|h| world.get::<Turntable>(h.entity).is_some());
        world.resource_mut::<Trackball>().dragging = on_model;
        if on_model {
            world.resource_mut::<PointerState>().drag_orbits = false;
        }
    }
    if !buttons.pressed(MouseButton::Left) {
        world.resource_mut::<Trackball>().dragging = false;
        return;
    }
    if !world.resource::<Trackball>().dragging {
        return;
    }
    let delta = world.resource::<AccumulatedMouseMotion>().delta;
    if delta == Vec2::ZERO {
        return;
    }
    let cam_rot = {
        let mut q = world.query::<&CameraRig>();
        q.iter(world)
            .next()
            .map(|r| r.current.rotation())
            .unwrap_or_default()
    };
    let axis = (cam_rot * Vec3::Y) * delta.x + (cam_rot * Vec3::X) * delta.y;
    let angle = delta.length() * 0.01;
    if let Some(axis) = axis.try_normalize() {
        let mut q = world.query_filtered::<&mut Transform, With<Turntable>>();
        for mut t in q.iter_mut(world) {
            t.rotation = Quat::from_axis_angle(axis, angle) * t.rotation;
        }
    }
}

pub(super) fn turntable_spin(
    time: Res<Time>,
    params: Res<IntroParams>,
    ball: Res<Trackball>,
    mut q: Query<&mut Transform, With<Turntable>>,
) {
    if ball.dragging || params.spin == 0.0 {
        return;
    }
    let a = params.spin.to_radians() * time.delta_secs();
    for mut t in &mut q {
        t.rotate_y(a);
    }
}
