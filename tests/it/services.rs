//! The core's registration rules and shared services, with the core alone and test chapters:
//! the chapter builder's checks, `--set X.enabled`, views, benchmark cases, model handlers,
//! scenes that include other scenes, height fields and splashes; and that the core names no
//! chapter.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::sandbox::camera::View;
use graphics_sandbox::sandbox::params::{ParamSet, ParamValue};
use graphics_sandbox::sandbox::scene::SceneEntity;
use graphics_sandbox::sandbox::{
    self, BenchCase, HeightField, HeightFields, LoadScene, OpenModel, OwnedBy, ParamRange,
    Registry, SandboxAppExt, SceneCtx, StartupErrors, app, bench, cli,
};
use std::path::Path;

#[derive(Resource, Reflect, Clone, Default)]
struct AlphaParams {
    #[reflect(@ParamRange::new(0.0, 10.0))]
    gain: f32,
}
#[derive(Resource, Reflect, Clone, Default)]
struct AlphaMore {
    #[reflect(@ParamRange::new(0.0, 5.0))]
    level: u32,
}
#[derive(Resource, Reflect, Clone, Default)]
struct Clash {
    gain: f32,
}
#[derive(Resource, Default)]
struct Ticks(u32);
#[derive(Resource, Default)]
struct Opened(Vec<(&'static str, String)>);
#[derive(Component)]
struct AlphaThing;

fn tick(mut t: ResMut<Ticks>) {
    t.0 += 1;
}
fn alpha_scene(ctx: &mut SceneCtx) {
    ctx.spawn((AlphaThing, Transform::default(), Visibility::default()));
    ctx.spawn((
        AlphaThing,
        Transform::from_xyz(1.0, 0.0, 0.0),
        Visibility::default(),
    ));
}
fn beta_scene(ctx: &mut SceneCtx) {
    ctx.ground(10.0);
    let included = sandbox::scene::include_scene(ctx, "alpha");
    ctx.world.insert_resource(Included(included));
}
#[derive(Resource)]
struct Included(Vec<Entity>);

fn claim_all(path: &Path) -> Option<i32> {
    path.extension().map(|_| 0)
}
/// A claim that takes as long as the test says: it waits until [`Gate::open`] (at most 60 s,
/// so a failing test cannot hang), and tells that it has begun waiting.
struct Gate {
    state: std::sync::Mutex<(bool, bool)>,
    changed: std::sync::Condvar,
}

impl Gate {
    const fn new() -> Self {
        Self {
            state: std::sync::Mutex::new((false, false)),
            changed: std::sync::Condvar::new(),
        }
    }
    fn hold(&self) {
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        s.0 = true;
        self.changed.notify_all();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while !s.1 && std::time::Instant::now() < deadline {
            s = self
                .changed
                .wait_timeout(s, std::time::Duration::from_millis(50))
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
    fn waiting(&self) -> bool {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).0
    }
    fn open(&self) {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).1 = true;
        self.changed.notify_all();
    }
}

static SLOW_CLAIM: Gate = Gate::new();

fn claim_glb(path: &Path) -> Option<i32> {
    // Claims run on the task pool: one that takes long (reading a large file) or panics (a
    // malformed one) stalls and crashes nothing.
    match path.file_name().and_then(|n| n.to_str()) {
        Some("slow.glb") => SLOW_CLAIM.hold(),
        Some("panic.glb") => panic!("a malformed file"),
        _ => {}
    }
    (path.extension().and_then(|e| e.to_str()) == Some("glb")).then_some(5)
}
fn open_alpha(world: &mut World, path: &Path) {
    world
        .resource_mut::<Opened>()
        .0
        .push(("alpha", path.display().to_string()));
}
fn open_beta(world: &mut World, path: &Path) {
    world
        .resource_mut::<Opened>()
        .0
        .push(("beta", path.display().to_string()));
}

struct AlphaPlugin;
impl Plugin for AlphaPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter("alpha", "Alpha", "a test chapter")
            .params::<AlphaParams>()
            .params_section::<AlphaMore>("more")
            .scene("alpha", "two things", alpha_scene)
            .view(
                "alpha",
                "close",
                "near the things",
                View {
                    focus: Vec3::ZERO,
                    yaw: 0.1,
                    pitch: 0.2,
                    distance: 3.0,
                },
            )
            .bench_case(
                BenchCase::new("close", "the things close up", "alpha", &["alpha.gain=2"])
                    .view("close"),
            )
            .model_handler(claim_all, open_alpha)
            .systems(Update, tick);
        app.init_resource::<Ticks>().init_resource::<Opened>();
    }
}

struct BetaPlugin;
impl Plugin for BetaPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter("beta", "Beta", "another")
            .scene("beta", "includes alpha", beta_scene)
            .model_handler(claim_glb, open_beta);
    }
}

fn two_chapters(app: &mut App) {
    app.add_plugins((AlphaPlugin, BetaPlugin));
}

fn with_test_chapters(tag: &str) -> App {
    let mut app = app::minimal_app(harness::temp_dir(tag).join("b.json"), two_chapters);
    app.update();
    app
}

#[test]
fn sections_share_one_namespace_and_show_in_the_list() {
    let app = with_test_chapters("sections");
    let r = app.world().resource::<Registry>();
    let g = r.group("alpha").unwrap();
    assert_eq!(g.sections.len(), 2);
    assert_eq!(g.param_names(), ["gain", "level"]);
    assert!(r.param("alpha", "level").is_ok());
    let err = r.param("alpha", "nope").err().unwrap();
    assert!(err.contains("gain, level, enabled"), "{err}");
    let list = cli::list(r);
    assert!(
        list.contains("alpha.enabled") && list.contains("[more]") && list.contains("alpha.level"),
        "{list}"
    );
    assert!(
        list.contains("view close") && list.contains("alpha.close"),
        "{list}"
    );
}

#[test]
#[should_panic(expected = "scene 'alpha' is registered twice (first by 'alpha')")]
fn a_scene_registered_twice_stops_the_app_with_both_names() {
    struct Dup;
    impl Plugin for Dup {
        fn build(&self, app: &mut App) {
            app.add_chapter("dup", "Dup", "clash")
                .scene("alpha", "again", alpha_scene);
        }
    }
    let _ = app::minimal_app(harness::temp_dir("dup").join("b.json"), |app| {
        app.add_plugins((AlphaPlugin, Dup));
    });
}

#[test]
#[should_panic(expected = "parameter 'gain' is registered twice")]
fn a_parameter_name_in_two_sections_stops_the_app() {
    struct Two;
    impl Plugin for Two {
        fn build(&self, app: &mut App) {
            app.add_chapter("two", "Two", "clash")
                .params::<AlphaParams>()
                .params_section::<Clash>("clash");
        }
    }
    let _ = app::minimal_app(harness::temp_dir("two").join("b.json"), |app| {
        app.add_plugins(Two);
    });
}

#[test]
#[should_panic(expected = "names scene 'nowhere', which is not registered")]
fn a_view_of_an_unknown_scene_stops_the_app() {
    struct Lost;
    impl Plugin for Lost {
        fn build(&self, app: &mut App) {
            app.add_chapter("lost", "Lost", "clash")
                .view("nowhere", "v", "", View::default());
        }
    }
    let _ = app::minimal_app(harness::temp_dir("lost").join("b.json"), |app| {
        app.add_plugins(Lost);
    });
}

#[test]
fn enabled_false_stops_a_chapter_and_true_resumes_it() {
    let mut app = with_test_chapters("enabled");
    step(&mut app, 3);
    let t0 = app.world().resource::<Ticks>().0;
    assert!(t0 >= 3);
    let set = |on: bool| ParamSet {
        group: "alpha".into(),
        param: "enabled".into(),
        value: ParamValue::Bool(on),
    };
    sandbox::apply_param(app.world_mut(), &set(false)).unwrap();
    step(&mut app, 5);
    assert_eq!(
        app.world().resource::<Ticks>().0,
        t0,
        "no system of a switched-off chapter runs"
    );
    sandbox::apply_param(app.world_mut(), &set(true)).unwrap();
    step(&mut app, 2);
    assert_eq!(
        app.world().resource::<Ticks>().0,
        t0 + 2,
        "switched on, it continues from where it was"
    );
    // The core cannot be switched off, and the value must be a bool.
    let core = ParamSet {
        group: "sandbox".into(),
        ..set(false)
    };
    assert!(
        sandbox::apply_param(app.world_mut(), &core)
            .unwrap_err()
            .contains("cannot be switched off")
    );
    let r = app.world().resource::<Registry>();
    assert!(cli::check_assignment(r, "alpha.enabled=false").is_ok());
    assert!(
        cli::check_assignment(r, "alpha.enabled=maybe")
            .unwrap_err()
            .contains("true or false")
    );
    assert!(cli::check_assignment(r, "sandbox.enabled=false").is_err());
}

#[test]
fn enabled_false_on_the_command_line_applies_at_start_up() {
    let config = sandbox::SandboxConfig {
        bookmarks_file: harness::temp_dir("start-off").join("b.json"),
        start_sets: vec![ParamSet {
            group: "alpha".into(),
            param: "enabled".into(),
            value: ParamValue::Bool(false),
        }],
        ..default()
    };
    let mut app = app::minimal_app_with(
        config,
        std::time::Duration::from_secs_f64(1.0 / 60.0),
        two_chapters,
    );
    step(&mut app, 4);
    assert!(!app.world().resource::<Registry>().is_enabled("alpha"));
    assert!(app.world().resource::<Ticks>().0 <= 1);
}

#[test]
fn a_view_picks_its_scene_and_camera_and_bench_cases_resolve() {
    let app = with_test_chapters("views");
    let r = app.world().resource::<Registry>();
    let args: Vec<String> = ["--headless", "--view", "close"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let plan = cli::plan(&cli::parse(&args).unwrap(), r).unwrap();
    assert_eq!(plan.scene, "alpha");
    assert_eq!(plan.bookmark.unwrap().view.distance, 3.0);
    let wrong: Vec<String> = ["--headless", "--view", "close", "--scene", "empty"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert!(
        cli::plan(&cli::parse(&wrong).unwrap(), r)
            .unwrap_err()
            .contains("belongs to scene 'alpha'")
    );
    let unknown: Vec<String> = ["--view", "far"].iter().map(|s| s.to_string()).collect();
    assert!(
        cli::plan(&cli::parse(&unknown).unwrap(), r)
            .unwrap_err()
            .contains("close (alpha)")
    );

    let all = bench::select(r, &[]).unwrap();
    assert!(
        all.iter().any(|c| c.name == "sandbox.default")
            && all.iter().any(|c| c.name == "alpha.close")
    );
    let alpha = bench::select(r, &["alpha".to_string()]).unwrap();
    assert_eq!(
        alpha.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(),
        ["alpha.close"]
    );
    assert!(
        bench::select(r, &["gamma".to_string()])
            .unwrap_err()
            .contains("alpha.close")
    );
    let job = bench::job(r, alpha[0], two_chapters).unwrap();
    assert_eq!(job.scene, "alpha");
    assert_eq!(job.bookmark.unwrap().view.distance, 3.0);
    assert_eq!(job.sets[0].value, ParamValue::Float(2.0));
}

#[test]
fn model_files_go_to_the_highest_claim_of_an_enabled_chapter() {
    let mut app = with_test_chapters("models");
    app.world_mut().write_message(OpenModel("a.glb".into()));
    app.world_mut().write_message(OpenModel("b.obj".into()));
    harness::until_models_open(&mut app, &[]);
    assert_eq!(
        app.world().resource::<Opened>().0,
        [
            ("beta", "a.glb".to_string()),
            ("alpha", "b.obj".to_string())
        ]
    );
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("beta", false);
    app.world_mut().write_message(OpenModel("c.glb".into()));
    harness::until_models_open(&mut app, &[]);
    assert_eq!(
        app.world().resource::<Opened>().0.last().unwrap(),
        &("alpha", "c.glb".to_string())
    );
    // Nobody claims a file without an extension: reported, not lost silently.
    app.world_mut().write_message(OpenModel("README".into()));
    harness::until_models_open(&mut app, &[]);
    assert_eq!(app.world().resource::<Opened>().0.len(), 3);
    assert!(
        app.world()
            .resource::<StartupErrors>()
            .0
            .iter()
            .any(|e| e.contains("README") && e.contains("no chapter"))
    );
    // Frames go on while a slow claim is weighed; the file opens when it is in.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("beta", true);
    app.world_mut().write_message(OpenModel("slow.glb".into()));
    // The claim is held (a file that takes long to read) until frames have gone on past it.
    let mut frames = 0;
    while !SLOW_CLAIM.waiting() {
        assert!(frames < 5000, "the slow claim never started");
        step(&mut app, 1);
        std::thread::sleep(std::time::Duration::from_millis(1));
        frames += 1;
    }
    step(&mut app, 5);
    assert_eq!(app.world().resource::<Opened>().0.len(), 3);
    assert!(
        app.world()
            .resource::<graphics_sandbox::sandbox::Busy>()
            .0
            .contains(graphics_sandbox::sandbox::models::BUSY)
    );
    SLOW_CLAIM.open();
    harness::until_models_open(&mut app, &[]);
    assert_eq!(
        app.world().resource::<Opened>().0.last().unwrap(),
        &("beta", "slow.glb".to_string())
    );
    // A claim that panics is reported naming the file; nothing opens, the app runs on.
    app.world_mut().write_message(OpenModel("panic.glb".into()));
    harness::until_models_open(&mut app, &[]);
    assert_eq!(app.world().resource::<Opened>().0.len(), 4);
    let errors = &app.world().resource::<StartupErrors>().0;
    assert!(
        errors
            .iter()
            .any(|e| e.contains("panic.glb") && e.contains("a malformed file")),
        "{errors:?}"
    );
}

#[test]
fn a_scene_includes_another_chapters_scene_which_owns_its_entities() {
    let mut app = with_test_chapters("include");
    app.world_mut().write_message(LoadScene("beta".into()));
    step(&mut app, 1);
    let included = app.world().resource::<Included>().0.clone();
    assert_eq!(included.len(), 2);
    for e in &included {
        assert!(app.world().get::<AlphaThing>(*e).is_some());
        assert_eq!(app.world().get::<OwnedBy>(*e).unwrap().0, "alpha");
        assert!(app.world().get::<SceneEntity>(*e).is_some());
    }
    // With alpha off, beta builds without it.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("alpha", false);
    app.world_mut().write_message(LoadScene("empty".into()));
    step(&mut app, 1);
    app.world_mut().write_message(LoadScene("beta".into()));
    step(&mut app, 1);
    assert!(app.world().resource::<Included>().0.is_empty());
}

#[test]
fn height_fields_follow_their_chapters_switch() {
    let mut app = with_test_chapters("fields");
    app.world_mut()
        .resource_mut::<HeightFields>()
        .publish("alpha", HeightField::new(2, Vec2::ZERO, 10.0, vec![1.5; 4]));
    step(&mut app, 1);
    assert_eq!(
        app.world().resource::<HeightFields>().height_at(1.0, 1.0),
        Some(1.5)
    );
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("alpha", false);
    step(&mut app, 1);
    assert_eq!(
        app.world().resource::<HeightFields>().height_at(1.0, 1.0),
        None,
        "a switched-off chapter's surface is not under anything"
    );
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("alpha", true);
    step(&mut app, 1);
    assert_eq!(
        app.world().resource::<HeightFields>().height_at(1.0, 1.0),
        Some(1.5)
    );
}

/// The core depends on no chapter: no chapter module path and no chapter feature in src/sandbox.
#[test]
fn the_core_names_no_chapter() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/sandbox");
    let chapters = [
        "intro",
        "procedural",
        "voxels",
        "efficient",
        "deferred",
        "shadows",
        "sky",
        "detail",
        "water",
        "animation",
        "particles",
    ];
    let mut files = vec![dir.clone()];
    let mut offences = Vec::new();
    while let Some(p) = files.pop() {
        if p.is_dir() {
            files.extend(std::fs::read_dir(&p).unwrap().map(|e| e.unwrap().path()));
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        for c in chapters {
            for needle in [
                format!("crate::{c}::"),
                format!("graphics_sandbox::{c}::"),
                format!("feature = \"{c}\""),
            ] {
                if text.contains(&needle) {
                    offences.push(format!("{} names {needle}", p.display()));
                }
            }
        }
    }
    assert!(offences.is_empty(), "{offences:#?}");
}
