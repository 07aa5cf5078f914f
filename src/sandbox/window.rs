//! What only the window has: the egui panel, mouse interaction in the world, F1/F12/R/Tab.

use super::input::{self, PointerState};
use super::toast::Toasts;
use super::ui::{self, UiState};
use super::{SandboxSystems, shaders, toast};
use bevy::camera::CameraOutputMode;
use bevy::camera::visibility::RenderLayers;
use bevy::prelude::*;
use bevy::render::render_resource::BlendState;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy_egui::{EguiGlobalSettings, EguiPrimaryContextPass, PrimaryEguiContext};
use std::path::{Path, PathBuf};

pub struct SandboxWindowPlugin {
    /// Shown at the top of the panel: the adapter the renderer uses.
    pub adapter: String,
}

impl Plugin for SandboxWindowPlugin {
    fn build(&self, app: &mut App) {
        // egui gets a camera of its own, drawn over the 3D view, so the 3D camera's viewport can
        // be narrowed to the space beside the panel without moving the panel with it.
        app.insert_resource(EguiGlobalSettings {
            auto_create_primary_context: false,
            ..default()
        })
        .add_systems(Startup, spawn_ui_camera)
        .init_resource::<super::render_scale::ScaledView>()
        .init_resource::<ui::PanelLayout>()
        .add_systems(
            Update,
            super::render_scale::follow_render_scale.after(SandboxSystems::Camera),
        )
        .insert_resource(UiState {
            adapter: self.adapter.clone(),
            ..default()
        })
        .add_systems(EguiPrimaryContextPass, ui::draw_ui)
        .add_systems(
            Update,
            (input::pointer_interaction, global_shortcuts)
                .before(SandboxSystems::Requests)
                .run_if(input::has_pointer_input),
        )
        .add_systems(
            Update,
            input::draw_pointer_gizmos.after(SandboxSystems::Camera),
        );
        // `SANDBOX_PANIC_AT_FRAME=N` panics in frame N, to see what a user sees when a frame
        // panics (`panic_exit`: the message, then the process ends with status 101).
        if let Some(n) = std::env::var("SANDBOX_PANIC_AT_FRAME")
            .ok()
            .and_then(|v| v.parse::<u32>().ok())
        {
            app.add_systems(Update, move |frames: Res<bevy::diagnostic::FrameCount>| {
                if frames.0 >= n {
                    panic!(
                        "SANDBOX_PANIC_AT_FRAME={n}: a panic on purpose in frame {}",
                        frames.0
                    );
                }
            });
        }
    }
}

fn spawn_ui_camera(mut commands: Commands) {
    commands.spawn((
        PrimaryEguiContext,
        Camera2d,
        RenderLayers::none(),
        // Nothing but egui is drawn here: no multisampling, so no MSAA write-back pass.
        Msaa::Off,
        Camera {
            order: 1,
            output_mode: CameraOutputMode::Write {
                blend_state: Some(BlendState::ALPHA_BLENDING),
                clear_color: ClearColorConfig::None,
            },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
        Name::new("egui camera"),
    ));
}

fn global_shortcuts(world: &mut World) {
    if world.resource::<PointerState>().keyboard_captured {
        return;
    }
    let keys = world.resource::<ButtonInput<KeyCode>>().clone();
    if keys.just_pressed(KeyCode::F1) {
        let mut s = world.resource_mut::<UiState>();
        s.help_open = !s.help_open;
    }
    if keys.just_pressed(KeyCode::Tab) {
        let mut s = world.resource_mut::<UiState>();
        s.panel_open = !s.panel_open;
    }
    if keys.just_pressed(KeyCode::KeyR) {
        let n = shaders::reload_all(world);
        toast::push(world, format!("reloading {n} shaders from shaders/"));
    }
    if keys.just_pressed(KeyCode::F12) {
        let path = next_screenshot_path(Path::new("screenshots"));
        world.spawn(Screenshot::primary_window()).observe(
            move |ev: On<ScreenshotCaptured>, mut toasts: ResMut<Toasts>| {
                let msg = match save_image(&ev.image, &path) {
                    Ok(()) => format!("screenshot saved to {}", path.display()),
                    Err(e) => format!("screenshot not saved: {e}"),
                };
                info!("{msg}");
                toasts.items.push((msg, 6.0));
            },
        );
    }
}

/// `screenshots/screenshot-0001.png`, the first number not taken.
pub fn next_screenshot_path(dir: &Path) -> PathBuf {
    (1..)
        .map(|i| dir.join(format!("screenshot-{i:04}.png")))
        .find(|p| !p.exists())
        .expect("unbounded range")
}

/// Saves a captured image as PNG (RGB, alpha dropped), atomically, creating the folder.
pub fn save_image(image: &Image, path: &Path) -> Result<(), String> {
    let rgba = image
        .clone()
        .try_into_dynamic()
        .map_err(|e| format!("unsupported image format: {e}"))?
        .to_rgba8();
    super::capture::write_png(&rgba, path)
}
