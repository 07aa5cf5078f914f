//! Headless rendering: no window, no X server. The sandbox camera renders into an image that is
//! captured after N frames. Used by `--headless`, by `--ab` (two runs that differ in one
//! parameter, composed side by side) and by the tests.

use super::bookmarks::Bookmark;
use super::camera::SandboxCamera;
use super::diagnostics::{self, PassTime};
pub use super::params::ParamSet;
use super::{SandboxConfig, SandboxPlugin, shaders};
use bevy::app::PluginsState;
use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::diagnostic::DiagnosticsStore;
use bevy::prelude::*;
use bevy::render::pipelined_rendering::PipelinedRenderingPlugin;
use bevy::render::render_resource::{
    CachedPipelineState, Extent3d, PipelineCache, PollType, TextureDimension, TextureFormat,
    TextureUsages,
};
use bevy::render::renderer::RenderDevice;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::render::{RenderApp, RenderPlugin};
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use image::RgbaImage;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One headless rendering.
#[derive(Clone, Debug)]
pub struct RenderJob {
    pub scene: String,
    /// Frames rendered before the capture (the first is blank while pipelines compile).
    pub frames: u32,
    pub size: UVec2,
    pub bookmark: Option<Bookmark>,
    pub sets: Vec<ParamSet>,
    /// A model file to open (`--model`).
    pub model: Option<std::path::PathBuf>,
    /// Install Bevy's log output (off in tests, where many apps share one process).
    pub log: bool,
    /// The chapters to add (the composition root's `graphics_sandbox::add_chapters`; the
    /// default is the core alone).
    pub chapters: super::app::Chapters,
    /// What `sandbox.quality` starts as (`high` unless the command line asks for `auto`).
    pub quality: super::quality::Quality,
}

impl Default for RenderJob {
    fn default() -> Self {
        Self {
            scene: "default".into(),
            frames: 10,
            size: UVec2::new(1280, 720),
            bookmark: None,
            sets: Vec::new(),
            model: None,
            log: true,
            chapters: super::app::no_chapters,
            quality: super::quality::Quality::High,
        }
    }
}

/// What a rendering produced.
pub struct Rendered {
    pub image: RgbaImage,
    /// Wall time of each update (main and render world, waiting for the GPU), ms.
    pub frame_ms: Vec<f64>,
    pub passes: Vec<PassTime>,
    /// The chapters' counters of the last frame ([`super::diagnostics::FrameCounters`]).
    pub counters: Vec<(String, f64)>,
    /// The size the 3D view was rendered at (`sandbox.render_scale` of the image size; the
    /// image is scaled up from it), and the quality level in force, in words.
    pub render_size: UVec2,
    pub quality: String,
}

impl Rendered {
    /// Mean frame time over the second half of the frames (after start-up and compilation).
    pub fn steady_frame_ms(&self) -> Option<f64> {
        let tail = &self.frame_ms[self.frame_ms.len() / 2..];
        (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64)
    }
}

/// A render app with no window: `DefaultPlugins` minus winit and pipelined rendering (so each
/// `update` renders its own frame), synchronous pipeline compilation, the core and `chapters`.
pub fn headless_app(config: SandboxConfig, log: bool, chapters: super::app::Chapters) -> App {
    headless_app_with(config, log, chapters)
}

/// A render app with no window and the core, with `extra` (the chapters, and plugins or
/// systems tests add) added before the app is finished.
pub fn headless_app_with(config: SandboxConfig, log: bool, extra: impl FnOnce(&mut App)) -> App {
    build_headless(config, log, None, extra)
}

/// The window's app without winit or a screen: a primary `Window` of `size` logical pixels
/// that nothing presents, with the egui panel, the pointer and keyboard handling and the
/// shortcuts of the real window ([`super::window::SandboxWindowPlugin`]), and `extra` (the
/// chapters). Input comes in as winit would write it ([`super::synthetic_input`]); the 3D view
/// renders into the scaled image the panel paints, at every `sandbox.render_scale`
/// ([`super::render_scale::UnpresentedWindow`]). For the interaction tests and the soak's
/// pointer actions.
pub fn headless_window_app(
    config: SandboxConfig,
    log: bool,
    size: UVec2,
    extra: impl FnOnce(&mut App),
) -> App {
    let window = Window {
        resolution: bevy::window::WindowResolution::new(size.x, size.y)
            .with_scale_factor_override(1.0),
        ..default()
    };
    build_headless(config, log, Some(window), |app| {
        app.add_plugins(bevy_egui::EguiPlugin::default());
        app.insert_resource(super::render_scale::UnpresentedWindow);
        extra(app);
        app.add_plugins(super::window::SandboxWindowPlugin {
            adapter: "headless window (tests)".into(),
        });
    })
}

fn build_headless(
    config: SandboxConfig,
    log: bool,
    primary_window: Option<Window>,
    extra: impl FnOnce(&mut App),
) -> App {
    let mut app = App::new();
    shaders::register_source(&mut app);
    let mut plugins = DefaultPlugins
        .set(WindowPlugin {
            primary_window,
            exit_condition: ExitCondition::DontExit,
            close_when_requested: false,
            ..default()
        })
        .set(RenderPlugin {
            synchronous_pipeline_compilation: true,
            ..default()
        })
        .set(AssetPlugin {
            file_path: shaders::project_dir("assets")
                .to_string_lossy()
                .into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        })
        .disable::<WinitPlugin>()
        .disable::<PipelinedRenderingPlugin>();
    if !log {
        plugins = plugins.disable::<bevy::log::LogPlugin>();
    }
    app.add_plugins(plugins);
    app.add_plugins(SandboxPlugin { config });
    // Every frame advances time by exactly 1/60 s, so animated scenes look the same in both
    // halves of an A/B pair and from run to run.
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    extra(&mut app);
    while app.plugins_state() == PluginsState::Adding {
        bevy::tasks::tick_global_task_pools_on_main_thread();
    }
    app.finish();
    app.cleanup();
    app
}

fn wait_for_gpu(app: &App) {
    if let Some(device) = app.world().get_resource::<RenderDevice>() {
        let _ = device.poll(PollType::wait_indefinitely());
    }
}

/// Steps the app one frame and waits for the GPU. Fails if the renderer reported an error.
pub fn step(app: &mut App) -> Result<(), String> {
    app.update();
    wait_for_gpu(app);
    if let Some(exit) = app.should_exit() {
        return Err(format!(
            "the renderer stopped ({exit:?}); see the log above for the wgpu error"
        ));
    }
    Ok(())
}

/// Attaches an image render target of the given size to the sandbox camera.
pub fn attach_image_target(app: &mut App, size: UVec2) -> Handle<Image> {
    let mut image = Image::new_uninit(
        Extent3d {
            width: size.x,
            height: size.y,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::all(),
    );
    image.texture_descriptor.usage |= TextureUsages::RENDER_ATTACHMENT | TextureUsages::COPY_SRC;
    let handle = app.world_mut().resource_mut::<Assets<Image>>().add(image);
    let world = app.world_mut();
    let cams: Vec<Entity> = world
        .query_filtered::<Entity, With<SandboxCamera>>()
        .iter(world)
        .collect();
    for cam in cams {
        world
            .entity_mut(cam)
            .insert(RenderTarget::from(handle.clone()));
    }
    handle
}

/// Captures the image target; steps frames until the capture arrives.
pub fn capture(app: &mut App, target: &Handle<Image>) -> Result<RgbaImage, String> {
    let slot: Arc<Mutex<Option<Image>>> = Arc::default();
    let s = slot.clone();
    app.world_mut()
        .spawn(Screenshot::image(target.clone()))
        .observe(move |ev: On<ScreenshotCaptured>| {
            *s.lock().unwrap() = Some(ev.image.clone());
        });
    for _ in 0..30 {
        step(app)?;
        if let Some(image) = slot.lock().unwrap().take() {
            let rgba = image
                .try_into_dynamic()
                .map_err(|e| format!("captured image has an unsupported format: {e}"))?
                .to_rgba8();
            return Ok(rgba);
        }
    }
    Err("the screenshot did not arrive within 30 frames".into())
}

/// Pipelines that failed to build (a WGSL error, a layout mismatch), with their labels.
pub fn pipeline_errors(app: &App) -> Vec<String> {
    let Some(render) = app.get_sub_app(RenderApp) else {
        return Vec::new();
    };
    let Some(cache) = render.world().get_resource::<PipelineCache>() else {
        return Vec::new();
    };
    cache
        .pipelines()
        .filter_map(|p| match &p.state {
            CachedPipelineState::Err(e) => {
                Some(format!("{:?}: {e}", pipeline_label(&p.descriptor)))
            }
            _ => None,
        })
        .collect()
}

fn pipeline_label(d: &bevy::render::render_resource::PipelineDescriptor) -> String {
    use bevy::render::render_resource::PipelineDescriptor;
    match d {
        PipelineDescriptor::RenderPipelineDescriptor(r) => {
            r.label.clone().unwrap_or_default().into_owned()
        }
        PipelineDescriptor::ComputePipelineDescriptor(c) => {
            c.label.clone().unwrap_or_default().into_owned()
        }
    }
}

/// Why a render failed: the input (a start configuration, a model file, that could not be
/// applied: the command line's exit status 2) or the run itself (status 1).
#[derive(Debug, Clone, PartialEq)]
pub enum RenderFailure {
    Input(String),
    Runtime(String),
}

impl std::fmt::Display for RenderFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderFailure::Input(e) | RenderFailure::Runtime(e) => f.write_str(e),
        }
    }
}

/// Renders one job from a fresh app and returns the image and timings.
pub fn render(job: &RenderJob) -> Result<Rendered, String> {
    render_job(job).map_err(|e| e.to_string())
}

/// [`render`], telling a bad input from a failed run.
pub fn render_job(job: &RenderJob) -> Result<Rendered, RenderFailure> {
    render_inner(job).map_err(|(input, e)| {
        if input {
            RenderFailure::Input(e)
        } else {
            RenderFailure::Runtime(e)
        }
    })
}

fn render_inner(job: &RenderJob) -> Result<Rendered, (bool, String)> {
    let runtime = |e: String| (false, e);
    let config = SandboxConfig {
        start_scene: job.scene.clone(),
        start_sets: job.sets.clone(),
        start_bookmark: job.bookmark,
        start_model: job.model.clone(),
        start_quality: job.quality,
        ..default()
    };
    let mut app = headless_app(config, job.log, job.chapters);
    // The first update runs Startup: camera spawned, scene built, parameters and bookmark applied.
    step(&mut app).map_err(runtime)?;
    if let Some(e) = app
        .world()
        .get_resource::<super::StartupErrors>()
        .and_then(|e| e.0.first())
    {
        return Err((true, e.clone()));
    }
    // The quality level and the start sets are applied: render at the scale they ask for.
    let scale = app
        .world()
        .get_resource::<super::SandboxParams>()
        .map_or(1.0, |p| p.render_scale);
    let render_size = scaled_size(job.size, scale);
    let quality = app
        .world()
        .get_resource::<super::quality::QualityState>()
        .map(|q| q.reason.clone())
        .unwrap_or_default();
    let target = attach_image_target(&mut app, render_size);
    let mut frame_ms = Vec::with_capacity(job.frames as usize);
    for _ in 0..job.frames.max(1) {
        let t0 = Instant::now();
        step(&mut app).map_err(runtime)?;
        frame_ms.push(t0.elapsed().as_secs_f64() * 1000.0);
    }
    // Wait (up to 10 minutes of frames) for background work such as terrain generation.
    let mut extra = 0;
    while app
        .world()
        .get_resource::<super::Busy>()
        .is_some_and(|b| !b.0.is_empty())
    {
        if extra > 36_000 {
            return Err(runtime("background work did not finish".into()));
        }
        std::thread::sleep(Duration::from_millis(15));
        step(&mut app).map_err(runtime)?;
        extra += 1;
    }
    // Background work can fail as the start configuration does (a `--model` file that does not
    // load): that is bad input.
    if let Some(e) = app
        .world()
        .get_resource::<super::StartupErrors>()
        .and_then(|e| e.0.first())
    {
        return Err((true, e.clone()));
    }
    // One more frame so the finished work is drawn.
    step(&mut app).map_err(runtime)?;
    let mut image = capture(&mut app, &target).map_err(runtime)?;
    if render_size != job.size {
        image = image::imageops::resize(
            &image,
            job.size.x,
            job.size.y,
            image::imageops::FilterType::Triangle,
        );
    }
    let errors = pipeline_errors(&app);
    if !errors.is_empty() {
        return Err(runtime(format!(
            "pipelines failed to build: {}",
            errors.join("; ")
        )));
    }
    let passes = app
        .world()
        .get_resource::<DiagnosticsStore>()
        .map(diagnostics::pass_times)
        .unwrap_or_default();
    let counters = app
        .world()
        .get_resource::<super::diagnostics::FrameCounters>()
        .map(|c| c.0.iter().map(|(k, v)| (k.clone(), *v)).collect())
        .unwrap_or_default();
    Ok(Rendered {
        image,
        frame_ms,
        passes,
        counters,
        render_size,
        quality,
    })
}

/// `size` times `scale` (clamped to 0.25 to 1), each side at least 16 pixels.
pub fn scaled_size(size: UVec2, scale: f32) -> UVec2 {
    let s = if scale.is_finite() {
        scale.clamp(0.25, 1.0)
    } else {
        1.0
    };
    (size.as_vec2() * s)
        .round()
        .as_uvec2()
        .max(UVec2::splat(16))
        .min(size.max(UVec2::splat(16)))
}

/// Two images side by side (left A, right B) with a 4-pixel dark divider.
pub fn side_by_side(a: &RgbaImage, b: &RgbaImage) -> RgbaImage {
    let gap = 4;
    let h = a.height().max(b.height());
    let mut out = RgbaImage::from_pixel(
        a.width() + gap + b.width(),
        h,
        image::Rgba([20, 20, 20, 255]),
    );
    image::imageops::replace(&mut out, a, 0, 0);
    image::imageops::replace(&mut out, b, (a.width() + gap) as i64, 0);
    out
}

/// Writes a PNG through a temporary file in the same folder, then renames it into place.
pub fn write_png(image: &RgbaImage, path: &Path) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut bytes = Vec::new();
    image::DynamicImage::ImageRgba8(image.clone())
        .to_rgb8()
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| format!("cannot encode PNG: {e}"))?;
    super::bookmarks::write_atomic(path, &bytes)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Counts distinct colours (a blank or flat image has very few).
pub fn distinct_colors(image: &RgbaImage) -> usize {
    let mut seen = std::collections::HashSet::new();
    for p in image.pixels() {
        seen.insert([p[0], p[1], p[2]]);
    }
    seen.len()
}
