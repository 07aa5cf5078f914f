//! Helpers for the integration tests: a `MinimalPlugins` app stepped with fixed time, a headless
//! render that returns the image, and the GPU gate.

use bevy::prelude::*;
use graphics_sandbox::sandbox::{app, capture, gpu};
use std::path::PathBuf;
use std::sync::Mutex;

/// A fresh temporary folder for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sandbox-it-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The core and every chapter under `MinimalPlugins`, no renderer, 60 Hz fixed steps. The first
/// update (Startup: camera, default scene) has already run.
pub fn minimal(tag: &str) -> App {
    let mut app = app::minimal_app(
        temp_dir(tag).join("bookmarks.json"),
        graphics_sandbox::add_chapters,
    );
    app.update();
    app
}

/// The core alone under `MinimalPlugins` (the core's own tests run without any chapter).
#[allow(dead_code)]
pub fn minimal_core(tag: &str) -> App {
    let mut app = app::minimal_app(temp_dir(tag).join("bookmarks.json"), app::no_chapters);
    app.update();
    app
}

/// A headless render app with the core and every chapter, `extra` added before it is finished.
#[allow(dead_code)]
pub fn headless_app_with(
    config: graphics_sandbox::sandbox::SandboxConfig,
    log: bool,
    extra: impl FnOnce(&mut App),
) -> App {
    capture::headless_app_with(config, log, |app| {
        graphics_sandbox::add_chapters(app);
        extra(app);
    })
}

/// The registry of the core and every chapter.
#[allow(dead_code)]
pub fn registry_app() -> App {
    app::registry_app(graphics_sandbox::add_chapters)
}

/// `group.param=value` as the command line's `--set` reads it (the value parsed by the
/// parameter's kind).
#[allow(dead_code)]
pub fn param_set(text: &str) -> graphics_sandbox::sandbox::params::ParamSet {
    let r = registry_app();
    let registry = r
        .world()
        .resource::<graphics_sandbox::sandbox::registry::Registry>();
    graphics_sandbox::sandbox::cli::check_assignment(registry, text).unwrap()
}

/// Spawns an L-system tree from the palette at `at` and steps until it has grown (trees are
/// derived and meshed in the background).
#[cfg(feature = "procedural")]
#[allow(dead_code)]
pub fn plant_tree(app: &mut App, at: Vec3) -> Entity {
    use graphics_sandbox::procedural::growing::GrowingTree;
    let e = graphics_sandbox::sandbox::spawn::spawn_at(app.world_mut(), "tree", at).unwrap();
    for _ in 0..5000 {
        if app.world().get::<GrowingTree>(e).is_none() {
            return e;
        }
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    panic!("the tree did not grow");
}

/// Runs `n` updates.
pub fn step(app: &mut App, n: usize) {
    for _ in 0..n {
        app.update();
    }
}

/// Steps until `done` holds (a millisecond's sleep between frames, for background work), at
/// most `frames` frames; false if it never did.
pub fn step_until(app: &mut App, frames: usize, mut done: impl FnMut(&App) -> bool) -> bool {
    for _ in 0..frames {
        app.update();
        if done(app) {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    false
}

/// Steps until the model files sent are claimed and opened (the core weighs a file's claims
/// on the task pool), and `also` (a chapter's own loading, by its `Busy` id) is done.
pub fn until_models_open(app: &mut App, also: &[&str]) {
    use graphics_sandbox::sandbox::{Busy, models};
    let idle = |app: &App| {
        let busy = &app.world().resource::<Busy>().0;
        !busy.contains(models::BUSY) && also.iter().all(|id| !busy.contains(id))
    };
    assert!(step_until(app, 5000, idle), "the model files did not open");
    app.update();
}

/// Is there an adapter? Without one a GPU test fails, naming itself and why, so a run on a
/// machine without an adapter ends counting the GPU tests that did not run among its failures.
/// With `SANDBOX_ALLOW_NO_GPU=1` it prints that it skipped and passes instead (for a quick run
/// of the CPU tests where there is no adapter; `.ci/run` never sets it).
pub fn gpu_or_skip(test: &str) -> bool {
    match gpu::probe() {
        Ok(_) => true,
        Err(e) => {
            if std::env::var("SANDBOX_ALLOW_NO_GPU").is_ok_and(|v| v == "1") {
                println!("skipped {test}: {e} (SANDBOX_ALLOW_NO_GPU=1)");
                return false;
            }
            panic!(
                "{test} did not run: {e}. Install a Vulkan driver (bash .ci/run installs \
                 lavapipe), or set SANDBOX_ALLOW_NO_GPU=1 to skip the GPU tests"
            );
        }
    }
}

/// Render apps are built one at a time: lavapipe on two cores gains nothing from more.
static GPU_LOCK: Mutex<()> = Mutex::new(());

/// The GPU lock, held by a test. With `SANDBOX_TEST_TIMES=FILE` each test that held it
/// appends a line to FILE as it lets go: the seconds it held it, then the test's name.
pub struct GpuGuard {
    _lock: std::sync::MutexGuard<'static, ()>,
    since: std::time::Instant,
}

impl Drop for GpuGuard {
    fn drop(&mut self) {
        if let Some(file) = std::env::var_os("SANDBOX_TEST_TIMES") {
            use std::io::Write;
            let name = std::thread::current()
                .name()
                .unwrap_or("(unnamed)")
                .to_string();
            if let Ok(mut f) = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(file)
            {
                let _ = writeln!(f, "{:8.2} {name}", self.since.elapsed().as_secs_f64());
            }
        }
    }
}

pub fn gpu_lock() -> GpuGuard {
    GpuGuard {
        _lock: GPU_LOCK.lock().unwrap_or_else(|p| p.into_inner()),
        since: std::time::Instant::now(),
    }
}

/// Renders a job headless and returns the image and timings.
pub fn render(job: capture::RenderJob) -> capture::Rendered {
    let _g = gpu_lock();
    capture::render(&capture::RenderJob {
        log: false,
        chapters: graphics_sandbox::add_chapters,
        ..job
    })
    .unwrap_or_else(|e| panic!("render failed: {e}"))
}

/// Path of the built `sandbox` binary.
pub fn sandbox_bin() -> &'static str {
    env!("CARGO_BIN_EXE_sandbox")
}

/// Reads a GPU buffer back: steps the app until a `ReadbackComplete` for it arrives.
pub fn read_buffer(app: &mut App, buffer: Handle<bevy::render::storage::ShaderBuffer>) -> Vec<u8> {
    read_back(app, bevy::render::gpu_readback::Readback::buffer(buffer))
}

/// Reads a texture back, `rows` rows of `row_bytes` each. The GPU copy pads every row to a
/// multiple of 256 bytes; the padding is taken out here. For chapters' GPU tests.
#[allow(dead_code)]
pub fn read_texture(app: &mut App, image: Handle<Image>, row_bytes: usize, rows: usize) -> Vec<u8> {
    let bytes = read_back(app, bevy::render::gpu_readback::Readback::texture(image));
    let padded = row_bytes.div_ceil(256) * 256;
    if padded == row_bytes {
        return bytes;
    }
    bytes
        .chunks(padded)
        .take(rows)
        .flat_map(|r| r[..row_bytes.min(r.len())].to_vec())
        .collect()
}

fn read_back(app: &mut App, readback: bevy::render::gpu_readback::Readback) -> Vec<u8> {
    use bevy::render::gpu_readback::ReadbackComplete;
    use std::sync::Arc;
    let slot: Arc<Mutex<Option<Vec<u8>>>> = Arc::default();
    let s = slot.clone();
    let e = app
        .world_mut()
        .spawn(readback)
        .observe(move |ev: On<ReadbackComplete>| {
            *s.lock().unwrap() = Some(ev.data.clone());
        })
        .id();
    for _ in 0..30 {
        capture::step(app).unwrap();
        if let Some(data) = slot.lock().unwrap().take() {
            app.world_mut().entity_mut(e).despawn();
            return data;
        }
    }
    panic!("no readback within 30 frames");
}

/// The Khronos glTF validator's node_modules folder, when `.ci/run` has installed the npm
/// package `gltf-validator` (`SANDBOX_GLTF_VALIDATOR` names it). Without it the test fails
/// saying so, unless `SANDBOX_ALLOW_NO_VALIDATOR=1`, where it says it skipped.
#[allow(dead_code)]
pub fn gltf_validator_or_skip(test: &str) -> Option<std::ffi::OsString> {
    let modules = std::env::var_os("SANDBOX_GLTF_VALIDATOR");
    if modules.is_none() {
        if !std::env::var("SANDBOX_ALLOW_NO_VALIDATOR").is_ok_and(|v| v == "1") {
            panic!(
                "{test} did not run: SANDBOX_GLTF_VALIDATOR does not name the validator's \
                 node_modules (bash .ci/run installs the npm package gltf-validator and sets it), \
                 or set SANDBOX_ALLOW_NO_VALIDATOR=1 to skip it"
            );
        }
        println!(
            "skipped {test}: SANDBOX_GLTF_VALIDATOR is not set (SANDBOX_ALLOW_NO_VALIDATOR=1)"
        );
    }
    modules
}

/// The Khronos glTF validator's report (its `issues`) on a file (see
/// [`gltf_validator_or_skip`]; `None` where that skips).
#[allow(dead_code)]
pub fn gltf_validator_issues(file: &std::path::Path) -> Option<serde_json::Value> {
    let modules = gltf_validator_or_skip("gltf_validator")?;
    let script = "const v = require('gltf-validator'); const fs = require('fs');\n\
        v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])))\n\
         .then(r => { console.log(JSON.stringify(r.issues)); process.exit(0); })\n\
         .catch(e => { console.error(String(e)); process.exit(1); });";
    let run = std::process::Command::new("node")
        .arg("-e")
        .arg(script)
        .arg(file)
        .env("NODE_PATH", &modules)
        .output()
        .expect("node runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    Some(serde_json::from_slice(&run.stdout).unwrap())
}

/// When the GPU span `name` was last measured (its CPU time, which every adapter records), if
/// the diagnostics hold a measurement of it.
#[allow(dead_code)]
pub fn span_measured(app: &App, name: &str) -> Option<std::time::Instant> {
    use bevy::diagnostic::{DiagnosticPath, DiagnosticsStore};
    let store = app.world().get_resource::<DiagnosticsStore>()?;
    store
        .get(&DiagnosticPath::new(format!("render/{name}/elapsed_cpu")))
        .and_then(|d| d.measurement())
        .map(|m| m.time)
}

/// Mean absolute difference of two images' channels, 0 to 255.
#[allow(dead_code)]
pub fn mean_difference(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let total: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    total as f64 / a.as_raw().len().max(1) as f64
}

/// Does the timings' list (the overlay's, `--headless`'s) show the pass `name`?
#[allow(dead_code)]
pub fn span_listed(app: &App, name: &str) -> bool {
    use graphics_sandbox::sandbox::diagnostics::pass_times;
    app.world()
        .get_resource::<bevy::diagnostic::DiagnosticsStore>()
        .is_some_and(|s| pass_times(s).iter().any(|p| p.name == name))
}

/// Steps a render app until every one of `spans` has a new measurement (at most 10 frames).
#[allow(dead_code)]
pub fn assert_spans_recorded(app: &mut App, spans: &[&str]) {
    let before: Vec<_> = spans.iter().map(|s| span_measured(app, s)).collect();
    for _ in 0..10 {
        capture::step(app).unwrap();
        if spans
            .iter()
            .zip(&before)
            .all(|(s, b)| span_measured(app, s).is_some_and(|t| Some(t) != *b))
        {
            assert!(
                spans.iter().all(|s| span_listed(app, s)),
                "{spans:?} measured but not listed"
            );
            return;
        }
    }
    panic!("the spans {spans:?} were not recorded within 10 frames");
}

/// Switches `chapter` off, lets three frames pass (measurements of the frames before arrive
/// late), then steps `frames` frames checking after each that none of `spans` was measured
/// or is listed in the timings.
#[allow(dead_code)]
pub fn switch_off_and_assert_spans_stay_off(
    app: &mut App,
    chapter: &str,
    spans: &[&str],
    frames: usize,
) {
    use graphics_sandbox::sandbox::Registry;
    assert!(
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled(chapter, false)
    );
    for _ in 0..3 {
        capture::step(app).unwrap();
    }
    for f in 0..frames {
        capture::step(app).unwrap();
        for s in spans {
            assert!(
                span_measured(app, s).is_none(),
                "{chapter} is off but its span {s} was recorded ({} frames after)",
                f + 3
            );
            assert!(
                !span_listed(app, s),
                "{chapter} is off but the timings list {s}"
            );
        }
    }
}

/// The seeded generator of the fuzz harness and the soak (the library's, so `sandbox soak`
/// runs the same script).
pub use graphics_sandbox::sandbox::soak::ScriptRng as Rng;

/// Every parameter's value and every chapter's switch now, to put back with
/// [`restore_params`] (scenes set parameters as they load, so scenes shown one after another
/// in one app start from the same values).
#[allow(dead_code)]
pub struct ParamValues {
    values: Vec<graphics_sandbox::sandbox::params::ParamSet>,
    enabled: Vec<(&'static str, bool)>,
}

#[allow(dead_code)]
pub fn param_values(world: &World) -> ParamValues {
    use graphics_sandbox::sandbox::params::ParamSet;
    let registry = world.resource::<graphics_sandbox::sandbox::Registry>();
    let mut values = Vec::new();
    for g in &registry.groups {
        for section in &g.sections {
            for spec in &section.access.specs {
                if let Some(value) = section.access.get(world, spec.name) {
                    values.push(ParamSet {
                        group: g.id.into(),
                        param: spec.name.into(),
                        value,
                    });
                }
            }
        }
    }
    let enabled = registry
        .groups
        .iter()
        .map(|g| (g.id, registry.is_enabled(g.id)))
        .collect();
    ParamValues { values, enabled }
}

/// Writes back what [`param_values`] took (only what differs, so nothing else sees a change).
#[allow(dead_code)]
pub fn restore_params(world: &mut World, saved: &ParamValues) {
    use graphics_sandbox::sandbox::Registry;
    for &(g, on) in &saved.enabled {
        if world.resource::<Registry>().is_enabled(g) != on {
            world.resource_mut::<Registry>().set_enabled(g, on);
        }
    }
    let now = param_values(world).values;
    for v in &saved.values {
        if !now.contains(v) {
            graphics_sandbox::sandbox::apply_param(world, v)
                .unwrap_or_else(|e| panic!("putting {}.{} back: {e}", v.group, v.param));
        }
    }
}

/// One headless render app that shows scene after scene, parameters changed between
/// pictures, in place of an app built for each picture; it holds the GPU lock while it lives.
/// Pictures are taken as [`capture::render`] takes them: at the start configuration's render
/// scale, once background work (`Busy`) is done, scaled to `size`.
#[allow(dead_code)]
pub struct Viewer {
    pub app: App,
    pub size: UVec2,
    target: Handle<Image>,
    render_size: UVec2,
    _gpu: GpuGuard,
}

#[allow(dead_code)]
impl Viewer {
    /// At `quality`, with `sets` (as `--set` writes them) applied at the start.
    pub fn open(
        size: UVec2,
        quality: graphics_sandbox::sandbox::quality::Quality,
        sets: &[&str],
    ) -> Self {
        let gpu = gpu_lock();
        let config = graphics_sandbox::sandbox::SandboxConfig {
            start_quality: quality,
            // Without the sky chapter there is no sky to switch off.
            start_sets: sets
                .iter()
                .filter(|s| cfg!(feature = "sky") || !s.starts_with("sky."))
                .map(|s| param_set(s))
                .collect(),
            ..Default::default()
        };
        let mut app = headless_app_with(config, false, |_| {});
        capture::step(&mut app).unwrap_or_else(|e| panic!("{e}"));
        if let Some(e) = app
            .world()
            .get_resource::<graphics_sandbox::sandbox::StartupErrors>()
            .and_then(|e| e.0.first())
        {
            panic!("the start configuration: {e}");
        }
        let scale = app
            .world()
            .resource::<graphics_sandbox::sandbox::SandboxParams>()
            .render_scale;
        let render_size = capture::scaled_size(size, scale);
        let target = capture::attach_image_target(&mut app, render_size);
        Self {
            app,
            size,
            target,
            render_size,
            _gpu: gpu,
        }
    }

    pub fn step(&mut self, frames: usize) {
        for _ in 0..frames {
            capture::step(&mut self.app).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    /// `group.param=value`, checked as the command line checks it.
    pub fn set(&mut self, assignment: &str) {
        graphics_sandbox::sandbox::apply_assignment(self.app.world_mut(), assignment)
            .unwrap_or_else(|e| panic!("{assignment}: {e}"));
    }

    /// Loads `scene` (one frame: it is built; [`Viewer::picture`] renders the frames a
    /// capture would and waits for its background work).
    pub fn show(&mut self, scene: &str) {
        graphics_sandbox::sandbox::scene::load_scene(self.app.world_mut(), scene)
            .unwrap_or_else(|e| panic!("{e}"));
        self.step(1);
    }

    /// Puts the camera at one of the scene's views.
    pub fn view(&mut self, name: &str) {
        use graphics_sandbox::sandbox::camera::CameraRig;
        let view = self
            .app
            .world()
            .resource::<graphics_sandbox::sandbox::Registry>()
            .view(name)
            .unwrap_or_else(|| panic!("no view '{name}'"))
            .view;
        let mut rigs = self.app.world_mut().query::<&mut CameraRig>();
        for mut rig in rigs.iter_mut(self.app.world_mut()) {
            rig.snap_to(view);
        }
    }

    /// Steps until no background work runs (at most 10 minutes of frames, as a capture waits),
    /// failing the test if it never ends.
    pub fn settle(&mut self) {
        use graphics_sandbox::sandbox::Busy;
        let mut frames = 0;
        while !self.app.world().resource::<Busy>().0.is_empty() {
            assert!(
                frames < 36_000,
                "background work did not finish: {:?}",
                self.app.world().resource::<Busy>().0
            );
            std::thread::sleep(std::time::Duration::from_millis(15));
            self.step(1);
            frames += 1;
        }
    }

    /// `frames` frames, then (background work done, and one more frame) the picture, at
    /// `size`. Fails the test if a pipeline failed to build.
    pub fn picture(&mut self, frames: usize) -> image::RgbaImage {
        self.step(frames);
        self.settle();
        self.step(1);
        let mut image =
            capture::capture(&mut self.app, &self.target).unwrap_or_else(|e| panic!("{e}"));
        if self.render_size != self.size {
            image = image::imageops::resize(
                &image,
                self.size.x,
                self.size.y,
                image::imageops::FilterType::Triangle,
            );
        }
        let errors = capture::pipeline_errors(&self.app);
        assert!(errors.is_empty(), "pipelines failed to build: {errors:?}");
        image
    }

    /// The passes' times as `--timings` lists them now.
    pub fn passes(&self) -> Vec<graphics_sandbox::sandbox::diagnostics::PassTime> {
        self.app
            .world()
            .get_resource::<bevy::diagnostic::DiagnosticsStore>()
            .map(graphics_sandbox::sandbox::diagnostics::pass_times)
            .unwrap_or_default()
    }

    /// A counter of the frame (`FrameCounters`), as `--timings` lists it.
    pub fn counter(&self, name: &str) -> Option<f64> {
        self.app
            .world()
            .get_resource::<graphics_sandbox::sandbox::diagnostics::FrameCounters>()
            .and_then(|c| c.0.get(name).copied())
    }
}
