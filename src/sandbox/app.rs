//! Building the app in its three shapes: the window, the plain ECS app for tests and for
//! checking the command line, and (in [`super::capture`]) the headless renderer.

use super::cli::Plan;
use super::window::SandboxWindowPlugin;
use super::{SandboxConfig, SandboxPlugin, shaders};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy::window::WindowResolution;
use bevy_egui::EguiPlugin;
use std::time::Duration;

/// Adds chapter plugins to an app. The core names no chapter: the composition root
/// (`graphics_sandbox::add_chapters`, the `ChaptersPlugin` group) is passed in by whoever builds
/// the app (the binary, the tests, the benchmarks).
pub type Chapters = fn(&mut App);

/// The core alone.
pub fn no_chapters(_: &mut App) {}

/// `MinimalPlugins` plus what scenes and spawnables need without a renderer (assets, meshes,
/// materials as data, transforms, input), the core and `chapters`. Time advances by exactly
/// `step` per update.
pub fn minimal_app_with(config: SandboxConfig, step: Duration, chapters: Chapters) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::image::ImagePlugin::default(),
        TransformPlugin,
        bevy::input::InputPlugin,
    ));
    app.init_asset::<StandardMaterial>();
    app.insert_resource(TimeUpdateStrategy::ManualDuration(step));
    app.add_plugins(SandboxPlugin { config });
    chapters(&mut app);
    app
}

/// A minimal app at 60 Hz with the default configuration and bookmarks in `bookmarks_file`.
pub fn minimal_app(bookmarks_file: impl Into<std::path::PathBuf>, chapters: Chapters) -> App {
    let config = SandboxConfig {
        bookmarks_file: bookmarks_file.into(),
        ..default()
    };
    minimal_app_with(config, Duration::from_secs_f64(1.0 / 60.0), chapters)
}

/// Only what is needed to read the registry (no update is ever run on it).
pub fn registry_app(chapters: Chapters) -> App {
    let dir = std::env::temp_dir().join("sandbox-registry-probe.json");
    minimal_app(dir, chapters)
}

/// Opens the window and runs until it is closed. Returns the exit status.
pub fn run_window(plan: &Plan, adapter: String, chapters: Chapters) -> i32 {
    // A panic in any frame ends the process with its message instead of freezing the window.
    super::panic_exit::install();
    let mut app = App::new();
    shaders::register_source(&mut app);
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "Graphics sandbox: Hands On Real-Time Graphics".into(),
                    resolution: WindowResolution::new(1280, 720),
                    ..default()
                }),
                ..default()
            })
            .set(AssetPlugin {
                file_path: shaders::project_dir("assets")
                    .to_string_lossy()
                    .into_owned(),
                watch_for_changes_override: Some(true),
                ..default()
            }),
    );
    app.add_plugins(EguiPlugin::default());
    app.add_plugins(SandboxPlugin {
        config: plan.config(),
    });
    chapters(&mut app);
    app.add_plugins(SandboxWindowPlugin { adapter });
    // The window's frame rate in the log every second, for measuring it where nobody looks
    // (under Xvfb): SANDBOX_LOG_FPS=1.
    if std::env::var_os("SANDBOX_LOG_FPS").is_some_and(|v| v != "0") {
        use bevy::diagnostic::{FrameTimeDiagnosticsPlugin, LogDiagnosticsPlugin};
        app.add_plugins(LogDiagnosticsPlugin::filtered(
            [FrameTimeDiagnosticsPlugin::FPS].into_iter().collect(),
        ));
    }
    match app.run() {
        AppExit::Success => 0,
        AppExit::Error(_) => super::cli::EXIT_RUNTIME,
    }
}
