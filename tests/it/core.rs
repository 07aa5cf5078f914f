//! The core under MinimalPlugins: chapter switches, scenes, the spawn palette, selection,
//! bookmarks, the camera rig, parameters.

use crate::harness::{self, step};
use bevy::input::mouse::MouseMotion;
use bevy::prelude::*;
use graphics_sandbox::sandbox::bookmarks::{Bookmark, Bookmarks};
use graphics_sandbox::sandbox::camera::{CameraMode, CameraRig, View};
use graphics_sandbox::sandbox::params::{ParamSet, ParamValue};
use graphics_sandbox::sandbox::scene::{CurrentScene, SceneEntity};
use graphics_sandbox::sandbox::spawn::{self, Selection, SpawnRequest, Spawned};
use graphics_sandbox::sandbox::{
    self, LoadScene, OwnedBy, ParamRange, Registry, SandboxAppExt, SandboxParams, SceneCtx,
};

// A chapter made for the test: a counter system, a parameter, a scene and a spawnable.
#[derive(Resource, Reflect, Clone)]
struct ProbeParams {
    #[reflect(@ParamRange::new(0.0, 10.0))]
    gain: f32,
}
impl Default for ProbeParams {
    fn default() -> Self {
        Self { gain: 1.0 }
    }
}
#[derive(Resource, Default)]
struct Ticks(u32);
#[derive(Component)]
struct ProbeThing;

fn tick(mut t: ResMut<Ticks>) {
    t.0 += 1;
}
fn probe_scene(ctx: &mut SceneCtx) {
    ctx.ground(20.0);
    ctx.spawn((ProbeThing, Transform::default(), Visibility::default()));
}
fn probe_spawn(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    ctx.spawn((
        ProbeThing,
        Transform::from_translation(at),
        Visibility::default(),
    ))
    .id()
}

struct ProbePlugin;
impl Plugin for ProbePlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter("probe", "Probe", "a test chapter")
            .params::<ProbeParams>()
            .scene("probe", "test", probe_scene)
            .spawnable("probe_thing", "Probe", probe_spawn)
            .systems(Update, tick);
        app.init_resource::<Ticks>();
    }
}

fn with_probe(tag: &str) -> App {
    let mut app = graphics_sandbox::sandbox::app::minimal_app(
        harness::temp_dir(tag).join("b.json"),
        graphics_sandbox::sandbox::app::no_chapters,
    );
    app.add_plugins(ProbePlugin);
    app.update();
    app
}

#[test]
fn a_chapter_switches_off_and_on_at_run_time() {
    let mut app = with_probe("toggle");
    app.world_mut().write_message(LoadScene("probe".into()));
    step(&mut app, 3);
    let t0 = app.world().resource::<Ticks>().0;
    assert!(t0 >= 3, "the chapter's system runs while on");

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("probe", false);
    step(&mut app, 1);
    let t1 = app.world().resource::<Ticks>().0;
    step(&mut app, 5);
    assert!(t1 <= t0 + 1, "at most the update that switched it runs");
    assert_eq!(app.world().resource::<Ticks>().0, t1, "then nothing");
    let mut q = app
        .world_mut()
        .query_filtered::<&Visibility, With<ProbeThing>>();
    assert!(
        q.iter(app.world()).all(|v| *v == Visibility::Hidden),
        "its entities are hidden"
    );

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("probe", true);
    step(&mut app, 2);
    assert!(app.world().resource::<Ticks>().0 > t1);
    let mut q = app
        .world_mut()
        .query_filtered::<&Visibility, With<ProbeThing>>();
    assert!(q.iter(app.world()).all(|v| *v == Visibility::Inherited));
    let mut owned = app.world_mut().query::<&OwnedBy>();
    assert!(owned.iter(app.world()).all(|o| o.0 == "probe"));

    // The core cannot be switched off.
    assert!(
        !app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled(sandbox::CORE_GROUP, false)
    );
}

#[test]
fn loading_a_scene_replaces_the_old_one() {
    let mut app = harness::minimal_core("scenes");
    assert_eq!(app.world().resource::<CurrentScene>().0, "default");
    let count = |app: &mut App| {
        app.world_mut()
            .query_filtered::<(), With<SceneEntity>>()
            .iter(app.world())
            .count()
    };
    let full = count(&mut app);
    spawn::spawn_at(app.world_mut(), "cube", Vec3::ZERO).unwrap();
    assert_eq!(count(&mut app), full + 1);
    app.world_mut().write_message(LoadScene("empty".into()));
    step(&mut app, 1);
    assert_eq!(app.world().resource::<CurrentScene>().0, "empty");
    let empty = count(&mut app);
    assert!(
        empty < full,
        "empty ({empty}) has fewer entities than default ({full})"
    );
    let spawned = app
        .world_mut()
        .query::<&Spawned>()
        .iter(app.world())
        .count();
    assert_eq!(spawned, 0, "things spawned into the old scene are gone");
    // An unknown scene changes nothing.
    app.world_mut().write_message(LoadScene("atlantis".into()));
    step(&mut app, 1);
    assert_eq!(app.world().resource::<CurrentScene>().0, "empty");
    assert_eq!(count(&mut app), empty);
}

#[test]
fn palette_spawns_at_the_point_and_selection_moves_and_deletes() {
    let mut app = harness::minimal_core("spawn");
    app.world_mut().write_message(LoadScene("empty".into()));
    step(&mut app, 1);
    let at = Vec3::new(3.0, 0.0, -2.0);
    app.world_mut().write_message(SpawnRequest {
        id: "sphere".into(),
        at,
    });
    step(&mut app, 1);
    let mut q = app.world_mut().query::<(Entity, &Spawned, &Transform)>();
    let (e, s, t) = q.single(app.world()).expect("one spawned sphere");
    assert_eq!(s.kind, "sphere");
    assert!(
        t.translation.abs_diff_eq(at + Vec3::Y * 0.5, 1e-5),
        "rests on the point: {:?}",
        t.translation
    );
    assert_eq!(
        app.world().resource::<Selection>().0,
        Some(e),
        "a new thing is selected"
    );

    // A ray from above onto the sphere picks it; a ray elsewhere falls on the ground.
    step(&mut app, 1); // transforms propagate
    let hit = spawn::pick(app.world_mut(), at + Vec3::Y * 10.0, Vec3::NEG_Y).unwrap();
    assert_eq!(hit.spawned_root, Some(e));
    assert!(
        (hit.point.y - 1.0).abs() < 0.02,
        "hits the top of the unit-diameter sphere: {}",
        hit.point.y
    );
    let ground = spawn::pick(
        app.world_mut(),
        Vec3::new(-5.0, 10.0, 5.0),
        Vec3::new(0.0, -1.0, 0.1),
    )
    .unwrap();
    assert_eq!(ground.spawned_root, None);
    assert!(ground.point.y.abs() < 1e-3);

    // Clicking empty ground clears the selection, clicking the sphere selects it.
    spawn::select(app.world_mut(), Vec3::new(-5.0, 10.0, 5.0), Vec3::NEG_Y);
    assert_eq!(app.world().resource::<Selection>().0, None);
    spawn::select(app.world_mut(), at + Vec3::Y * 10.0, Vec3::NEG_Y);
    assert_eq!(app.world().resource::<Selection>().0, Some(e));
    assert!(spawn::move_selected_to(
        app.world_mut(),
        Vec3::new(1.0, 0.5, 1.0)
    ));
    assert_eq!(
        app.world().get::<Transform>(e).unwrap().translation,
        Vec3::new(1.0, 0.5, 1.0)
    );
    assert_eq!(spawn::delete_selected(app.world_mut()), Some(e));
    assert!(app.world().get_entity(e).is_err());

    // Unknown spawnables and switched-off chapters are refused with a reason.
    let err = spawn::spawn_at(app.world_mut(), "dragon", Vec3::ZERO).unwrap_err();
    assert!(
        err.contains("unknown spawnable 'dragon'") && err.contains("sphere"),
        "{err}"
    );
}

#[test]
fn spawning_from_a_switched_off_chapter_is_refused() {
    let mut app = with_probe("spawn-off");
    assert!(spawn::spawn_at(app.world_mut(), "probe_thing", Vec3::ZERO).is_ok());
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("probe", false);
    let err = spawn::spawn_at(app.world_mut(), "probe_thing", Vec3::ZERO).unwrap_err();
    assert!(err.contains("switched off"), "{err}");
}

#[test]
fn bookmarks_are_saved_and_loaded_by_a_new_app() {
    let dir = harness::temp_dir("bookmarks");
    let file = dir.join("bookmarks.json");
    let view = View {
        focus: Vec3::new(1.0, 2.0, 3.0),
        yaw: 0.7,
        pitch: 0.2,
        distance: 9.0,
    };
    {
        let mut app = graphics_sandbox::sandbox::app::minimal_app(
            &file,
            graphics_sandbox::sandbox::app::no_chapters,
        );
        app.update();
        let mut b = app.world_mut().resource_mut::<Bookmarks>();
        b.put(
            "front",
            Bookmark {
                view,
                mode: CameraMode::Fly,
            },
        )
        .unwrap();
    }
    let mut app = graphics_sandbox::sandbox::app::minimal_app(
        &file,
        graphics_sandbox::sandbox::app::no_chapters,
    );
    app.update();
    let b = app.world().resource::<Bookmarks>();
    assert_eq!(b.load_error, None);
    assert_eq!(b.get("front").unwrap().view, view);
    assert_eq!(b.get("front").unwrap().mode, CameraMode::Fly);
}

#[test]
fn a_corrupt_bookmarks_file_is_reported_and_not_overwritten() {
    let dir = harness::temp_dir("bookmarks-bad");
    let file = dir.join("bookmarks.json");
    let junk = "{\"version\": 1, \"bookmarks\": {\"a\": {\"view\": 12}}}";
    std::fs::write(&file, junk).unwrap();
    let mut app = graphics_sandbox::sandbox::app::minimal_app(
        &file,
        graphics_sandbox::sandbox::app::no_chapters,
    );
    app.update();
    let mut b = app.world_mut().resource_mut::<Bookmarks>();
    let err = b.load_error.clone().expect("the error is kept");
    assert!(
        err.contains("bookmarks.json") && err.contains("not valid"),
        "{err}"
    );
    let r = b.put(
        "x",
        Bookmark {
            view: View::default(),
            mode: CameraMode::Orbit,
        },
    );
    assert!(r.unwrap_err().contains("not saved"));
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        junk,
        "the file is untouched"
    );
}

#[test]
fn dragging_with_the_right_button_orbits_and_the_wheel_zooms() {
    let mut app = harness::minimal_core("camera");
    step(&mut app, 1);
    let rig0 = app
        .world_mut()
        .query::<&CameraRig>()
        .single(app.world())
        .unwrap()
        .clone();
    app.world_mut()
        .resource_mut::<ButtonInput<MouseButton>>()
        .press(MouseButton::Right);
    app.world_mut().write_message(MouseMotion {
        delta: Vec2::new(100.0, 0.0),
    });
    step(&mut app, 1);
    let rig1 = app
        .world_mut()
        .query::<&CameraRig>()
        .single(app.world())
        .unwrap()
        .clone();
    assert!(
        (rig1.target.yaw - rig0.target.yaw).abs() > 0.1,
        "yaw changed: {} -> {}",
        rig0.target.yaw,
        rig1.target.yaw
    );
    assert_eq!(
        rig1.target.focus, rig0.target.focus,
        "orbit keeps the focus"
    );
    // The current view eases towards the target over frames, it does not jump.
    assert!((rig1.current.yaw - rig1.target.yaw).abs() > 1e-3);
    app.world_mut()
        .resource_mut::<ButtonInput<MouseButton>>()
        .release(MouseButton::Right);
    step(&mut app, 120);
    let rig2 = app
        .world_mut()
        .query::<&CameraRig>()
        .single(app.world())
        .unwrap()
        .clone();
    assert!(rig2.current.approx_eq(&rig2.target, 1e-3));
    let cam = app
        .world_mut()
        .query_filtered::<&Transform, With<Camera3d>>()
        .single(app.world())
        .unwrap();
    assert!(cam.translation.abs_diff_eq(rig2.current.eye(), 1e-4));

    app.world_mut()
        .write_message(bevy::input::mouse::MouseWheel {
            unit: bevy::input::mouse::MouseScrollUnit::Line,
            x: 0.0,
            y: 2.0,
            window: Entity::PLACEHOLDER,
            phase: bevy::input::touch::TouchPhase::Moved,
        });
    step(&mut app, 1);
    let rig3 = app
        .world_mut()
        .query::<&CameraRig>()
        .single(app.world())
        .unwrap()
        .clone();
    assert!(
        rig3.target.distance < rig2.target.distance * 0.9,
        "wheel up zooms in"
    );
}

#[test]
fn parameters_are_set_through_the_registry_with_checks() {
    let mut app = harness::minimal_core("params");
    let set = ParamSet {
        group: "sandbox".into(),
        param: "fov".into(),
        value: ParamValue::Float(70.0),
    };
    sandbox::apply_param(app.world_mut(), &set).unwrap();
    assert_eq!(app.world().resource::<SandboxParams>().fov, 70.0);
    let bad = ParamSet {
        value: ParamValue::Float(500.0),
        ..set.clone()
    };
    let err = sandbox::apply_param(app.world_mut(), &bad).unwrap_err();
    assert!(err.contains("20 to 100"), "{err}");
    assert_eq!(
        app.world().resource::<SandboxParams>().fov,
        70.0,
        "a refused value changes nothing"
    );
    step(&mut app, 1);
    let p = app
        .world_mut()
        .query::<&Projection>()
        .single(app.world())
        .unwrap()
        .clone();
    let Projection::Perspective(p) = p else {
        panic!()
    };
    assert!(
        (p.fov - 70f32.to_radians()).abs() < 1e-5,
        "the camera follows the parameter"
    );
}
