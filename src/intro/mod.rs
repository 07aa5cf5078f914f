//! Chapter 3, getting started: a model on a turntable, spun with the mouse, shaded by the
//! textbook Phong model per vertex or per fragment, with the single-pass wireframe.
//!
//! - [`phong`]: eq. 2.14 on the CPU (the shader's reference).
//! - [`wire`]: window-space edge distances, and why per-corner attributes replace the book's
//!   geometry shader.
//! - [`models`]: the default knot and sphere, and OBJ/glTF loading.
//! - [`material`]: the `PhongMaterial` and its mesh layout; `shaders/intro/phong.wgsl`.

pub mod material;
pub mod models;
pub mod phong;
pub mod wire;

use crate::sandbox::camera::{CameraRig, View};
use crate::sandbox::input::PointerState;
use crate::sandbox::scene::CurrentScene;
use crate::sandbox::{
    self, Help, OpenModel, ParamRange, SandboxAppExt, SandboxSystems, SceneCtx, SceneDef,
    SpawnableDef, chapter_enabled, toast,
};
use bevy::input::mouse::AccumulatedMouseMotion;
use bevy::prelude::*;
use bevy::render::RenderApp;
use material::{PhongMaterial, phong_mesh};
use models::MeshData;

pub const ID: &str = "intro";

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// Gouraud: Phong evaluated at the vertices, colours interpolated.
    Vertex,
    /// Phong shading: normals interpolated, Phong evaluated per fragment.
    #[default]
    Fragment,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Specular {
    /// (r·v)^p with the reflected light vector.
    #[default]
    Phong,
    /// (h·n)^p with Blinn's half vector.
    Blinn,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WireFill {
    /// Lines over the shaded surface.
    #[default]
    Shaded,
    /// Lines over white, as in the book's wireframe mode.
    White,
}

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BuiltinModel {
    /// A trefoil knot tube.
    #[default]
    Knot,
    /// A low-polygon sphere (12 x 8): Gouraud's faults show plainly.
    Sphere,
}

/// The chapter's knobs: every constant of eq. 2.14 and the wireframe.
#[derive(Resource, Reflect, Clone, Debug)]
pub struct IntroParams {
    #[reflect(@Help("per vertex (Gouraud) or per fragment (Phong shading); key V"))]
    pub shading: Shading,
    #[reflect(@Help("specular term: reflected vector (Phong) or half vector (Blinn)"))]
    pub specular_model: Specular,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("k_a I_a: ambient"))]
    pub ambient: f32,
    #[reflect(@ParamRange::new(0.0, 1.5), @Help("k_d I_d: diffuse weight"))]
    pub diffuse: f32,
    #[reflect(@ParamRange::new(0.0, 1.5), @Help("k_s I_s: specular weight"))]
    pub specular: f32,
    #[reflect(@ParamRange::new(1.0, 512.0), @Help("p: Phong exponent (shininess)"))]
    pub shininess: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("light azimuth, degrees"))]
    pub light_azimuth: f32,
    #[reflect(@ParamRange::new(-30.0, 89.0), @Help("light elevation, degrees"))]
    pub light_elevation: f32,
    #[reflect(@ParamRange::new(1.0, 20.0), @Help("light distance from the model"))]
    pub light_distance: f32,
    #[reflect(@Help("single-pass wireframe with hidden-surface removal; key W"))]
    pub wireframe: bool,
    #[reflect(@ParamRange::new(0.5, 10.0), @Help("wireframe line width in pixels"))]
    pub line_width: f32,
    #[reflect(@Help("what the wireframe is drawn over"))]
    pub wire_fill: WireFill,
    #[reflect(@Help("wireframe line colour"))]
    pub wire_color: Srgba,
    #[reflect(@Help("the turntable model's colour (k_d and k_a are weights on it)"))]
    pub model_color: Srgba,
    #[reflect(@Help("the built-in model on the turntable (a file opened with --model or by drag and drop replaces it)"))]
    pub model: BuiltinModel,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("turntable speed, degrees per second"))]
    pub spin: f32,
}

impl Default for IntroParams {
    fn default() -> Self {
        Self {
            shading: Shading::Fragment,
            specular_model: Specular::Phong,
            ambient: 0.08,
            diffuse: 0.85,
            specular: 0.6,
            shininess: 40.0,
            light_azimuth: 40.0,
            light_elevation: 35.0,
            light_distance: 5.0,
            wireframe: false,
            line_width: 1.5,
            wire_fill: WireFill::Shaded,
            wire_color: Srgba::new(0.02, 0.02, 0.05, 1.0),
            model_color: Srgba::new(0.85, 0.32, 0.18, 1.0),
            model: BuiltinModel::Knot,
            spin: 20.0,
        }
    }
}

impl IntroParams {
    /// The light's world position, around the turntable centre.
    pub fn light_position(&self) -> Vec3 {
        TURNTABLE_CENTER + sandbox::scene::sun_direction(self.light_elevation, self.light_azimuth) * self.light_distance
    }
}

/// Where the turntable model sits.
pub const TURNTABLE_CENTER: Vec3 = Vec3::new(0.0, 1.4, 0.0);

/// The model on the turntable.
#[derive(Component)]
pub struct Turntable;

/// The small bulb that shows where the light is.
#[derive(Component)]
pub struct LightMarker;

/// A model opened from a file, which replaces the built-in one until the `model` parameter
/// changes.
#[derive(Resource, Default, Clone)]
pub struct OpenedModel(pub Option<(String, MeshData)>);

/// Trackball state while the user drags the model.
#[derive(Resource, Default)]
struct Trackball {
    dragging: bool,
}

pub struct IntroPlugin;

impl Plugin for IntroPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(ID, "Intro (ch. 3)", "Phong per vertex and per fragment, single-pass wireframe")
            .add_params::<IntroParams>(ID)
            .add_scene(SceneDef {
                name: "intro",
                group: ID,
                about: "a model on a turntable, Phong-shaded; drag it to spin it",
                build: build_scene,
            })
            .add_spawnable(SpawnableDef { id: "phong_knot", label: "Phong knot", group: ID, spawn: spawn_knot })
            .add_spawnable(SpawnableDef { id: "phong_sphere", label: "Phong sphere", group: ID, spawn: spawn_sphere })
            .add_panel(ID, panel)
            .add_shortcut(ID, "W", "wireframe on/off (every mesh with the Phong material)")
            .add_shortcut(ID, "V", "shading per vertex / per fragment")
            .add_shortcut(ID, "Left drag on the model", "spin it (trackball)")
            .add_shortcut(ID, "Drop a .gltf/.glb/.obj file", "put it on the turntable")
            .init_resource::<OpenedModel>()
            .init_resource::<Trackball>()
            .add_systems(
                Update,
                (
                    keys.run_if(crate::sandbox::input::has_pointer_input),
                    open_models,
                    swap_builtin_model,
                    sync_materials,
                    place_light_marker,
                    (trackball.run_if(crate::sandbox::input::has_pointer_input), turntable_spin).chain(),
                )
                    .chain()
                    .after(SandboxSystems::Requests)
                    .before(SandboxSystems::Camera)
                    .run_if(chapter_enabled(ID)),
            );
        if app.get_sub_app(RenderApp).is_some() {
            app.add_plugins(MaterialPlugin::<PhongMaterial>::default());
        } else {
            // No renderer (tests): the materials are plain data.
            app.init_asset::<PhongMaterial>();
        }
    }
}

/// Below the generated widgets: which model is on the turntable.
fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let opened = world.resource::<OpenedModel>().0.as_ref().map(|(n, d)| (n.clone(), d.triangle_count()));
    match opened {
        Some((name, tris)) => {
            ui.horizontal(|ui| {
                ui.label(format!("on the turntable: {name} ({tris} triangles)"));
                if ui.button("built-in").on_hover_text("put the built-in model back").clicked() {
                    world.resource_mut::<OpenedModel>().0 = None;
                    let model = world.resource::<IntroParams>().model;
                    let handle = world.resource_mut::<Assets<Mesh>>().add(phong_mesh(&builtin_mesh(model)));
                    let mut q = world.query_filtered::<&mut Mesh3d, With<Turntable>>();
                    for mut m in q.iter_mut(world) {
                        m.0 = handle.clone();
                    }
                }
            });
        }
        None => {
            ui.small("drop a .gltf, .glb or .obj file on the window to put it on the turntable");
        }
    }
}

/// The built-in model for a choice.
pub fn builtin_mesh(model: BuiltinModel) -> MeshData {
    match model {
        BuiltinModel::Knot => models::torus_knot(2.0, 3.0, 192, 16, 0.42).fit(1.0),
        BuiltinModel::Sphere => models::uv_sphere(12, 8),
    }
}

fn phong_material(ctx: &mut SceneCtx, color: Color) -> Handle<PhongMaterial> {
    let params = ctx.world.get_resource::<IntroParams>().cloned().unwrap_or_default();
    let mut m = PhongMaterial::new(color.to_linear());
    apply_params(&params, &mut m);
    ctx.world.resource_mut::<Assets<PhongMaterial>>().add(m)
}

fn build_scene(ctx: &mut SceneCtx) {
    ctx.ground(2000.0);
    ctx.sun(6000.0);
    let data = match ctx.world.resource::<OpenedModel>().0.clone() {
        Some((_, data)) => data,
        None => builtin_mesh(ctx.world.get_resource::<IntroParams>().map(|p| p.model).unwrap_or_default()),
    };
    let mesh = ctx.mesh(phong_mesh(&data));
    let color = ctx.world.get_resource::<IntroParams>().map(|p| Color::from(p.model_color)).unwrap_or(Color::WHITE);
    let mat = phong_material(ctx, color);
    ctx.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(mat),
        Transform::from_translation(TURNTABLE_CENTER),
        Turntable,
        Name::new("turntable model"),
    ));
    let bulb = ctx.mesh(Sphere::new(0.08).mesh().ico(2).unwrap());
    let bulb_mat = ctx.material(StandardMaterial {
        base_color: Color::WHITE,
        emissive: LinearRgba::rgb(6.0, 6.0, 4.0),
        unlit: true,
        ..default()
    });
    let light = ctx.world.get_resource::<IntroParams>().map(|p| p.light_position()).unwrap_or(Vec3::Y * 4.0);
    ctx.spawn((
        Mesh3d(bulb),
        MeshMaterial3d(bulb_mat),
        Transform::from_translation(light),
        LightMarker,
        bevy::light::NotShadowCaster,
    ));
    ctx.set_view(View { focus: TURNTABLE_CENTER, yaw: 0.35, pitch: 0.25, distance: 3.7 });
}

fn spawn_phong(ctx: &mut SceneCtx, at: Vec3, data: MeshData, color: Color, lift: f32) -> Entity {
    let mesh = ctx.mesh(phong_mesh(&data));
    let mat = phong_material(ctx, color);
    ctx.spawn((Mesh3d(mesh), MeshMaterial3d(mat), Transform::from_translation(at + Vec3::Y * lift).with_scale(Vec3::splat(0.6))))
        .id()
}

fn spawn_knot(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    spawn_phong(ctx, at, builtin_mesh(BuiltinModel::Knot), Color::srgb(0.3, 0.6, 0.9), 0.6)
}

fn spawn_sphere(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    spawn_phong(ctx, at, builtin_mesh(BuiltinModel::Sphere), Color::srgb(0.9, 0.75, 0.3), 0.6)
}

/// Copies the chapter parameters into a material's uniform.
pub fn apply_params(p: &IntroParams, m: &mut PhongMaterial) {
    let u = &mut m.uniform;
    let base = m.base_color.to_vec4();
    u.ambient = (base.truncate() * p.ambient).extend(1.0);
    u.diffuse = (base.truncate() * p.diffuse).extend(1.0);
    u.specular = Vec4::new(p.specular, p.specular, p.specular, 1.0);
    u.shininess = p.shininess;
    u.light_position = p.light_position().extend(1.0);
    u.per_fragment = (p.shading == Shading::Fragment) as u32;
    u.blinn = (p.specular_model == Specular::Blinn) as u32;
    u.wireframe = p.wireframe as u32;
    u.line_width = p.line_width;
    u.white_fill = (p.wire_fill == WireFill::White) as u32;
    u.wire_color = LinearRgba::from(p.wire_color).to_vec4();
}

fn sync_materials(
    params: Res<IntroParams>,
    mut materials: ResMut<Assets<PhongMaterial>>,
    added: Query<(), Added<MeshMaterial3d<PhongMaterial>>>,
    turntables: Query<&MeshMaterial3d<PhongMaterial>, With<Turntable>>,
) {
    if !params.is_changed() && added.is_empty() {
        return;
    }
    for t in &turntables {
        if let Some(mut m) = materials.get_mut(&t.0) {
            m.base_color = LinearRgba::from(params.model_color);
        }
    }
    for (_, m) in materials.iter_mut() {
        apply_params(&params, m);
    }
}

fn place_light_marker(params: Res<IntroParams>, mut markers: Query<&mut Transform, With<LightMarker>>) {
    if !params.is_changed() {
        return;
    }
    for mut t in &mut markers {
        t.translation = params.light_position();
    }
}

fn keys(keys: Res<ButtonInput<KeyCode>>, buttons: Res<ButtonInput<MouseButton>>, pointer: Res<PointerState>, mut params: ResMut<IntroParams>) {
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
fn swap_builtin_model(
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

/// Opens model files (`--model`, drag and drop). A file that fails to load is reported and
/// changes nothing.
fn open_models(world: &mut World) {
    let requests: Vec<OpenModel> = world.resource_mut::<Messages<OpenModel>>().drain().collect();
    for OpenModel(path) in requests {
        match models::load_model(&path) {
            Err(e) => {
                error!("{e}");
                toast::push(world, format!("model not opened: {e}"));
                if let Some(mut errors) = world.get_resource_mut::<sandbox::StartupErrors>() {
                    errors.0.push(format!("model not opened: {e}"));
                }
            }
            Ok(data) => {
                let data = data.fit(1.0);
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let tris = data.triangle_count();
                world.insert_resource(OpenedModel(Some((name.clone(), data.clone()))));
                if world.resource::<CurrentScene>().0 != "intro" {
                    if let Err(e) = sandbox::scene::load_scene(world, "intro") {
                        error!("{e}");
                    }
                } else {
                    let handle = world.resource_mut::<Assets<Mesh>>().add(phong_mesh(&data));
                    let mut q = world.query_filtered::<&mut Mesh3d, With<Turntable>>();
                    for mut m in q.iter_mut(world) {
                        m.0 = handle.clone();
                    }
                }
                info!("opened {name}: {tris} triangles");
                toast::push(world, format!("opened {name}: {tris} triangles"));
            }
        }
    }
}

/// Left-drag that starts on the turntable model spins it about the axis perpendicular to the
/// drag in the view plane (a virtual trackball); the camera does not orbit meanwhile.
fn trackball(world: &mut World) {
    let buttons = world.resource::<ButtonInput<MouseButton>>().clone();
    let ray = crate::sandbox::input::cursor_ray(world);
    let blocked = world.resource::<PointerState>().blocks(ray.map(|(c, _)| c));
    if buttons.just_pressed(MouseButton::Left) && !blocked {
        let hit = ray.and_then(|(_, ray)| crate::sandbox::spawn::pick(world, ray.origin, *ray.direction));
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
        q.iter(world).next().map(|r| r.current.rotation()).unwrap_or_default()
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

fn turntable_spin(time: Res<Time>, params: Res<IntroParams>, ball: Res<Trackball>, mut q: Query<&mut Transform, With<Turntable>>) {
    if ball.dragging || params.spin == 0.0 {
        return;
    }
    let a = params.spin.to_radians() * time.delta_secs();
    for mut t in &mut q {
        t.rotate_y(a);
    }
}
