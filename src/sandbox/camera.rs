//! The sandbox camera: one view state, two controllers.
//!
//! A [`View`] is a focus point, yaw, pitch and distance; the eye sits `distance` behind the
//! focus. Orbit turns the view about the focus; fly turns it about the eye and moves both. The
//! rig keeps a target view and eases the current one towards it, so every motion is smooth.

use super::SandboxParams;
use super::input::PointerState;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use serde::{Deserialize, Serialize};

const MAX_PITCH: f32 = 1.54; // about 88 degrees

#[derive(Clone, Copy, Debug, PartialEq, Reflect, Serialize, Deserialize)]
pub struct View {
    pub focus: Vec3,
    /// Radians about +Y; 0 puts the eye on +Z of the focus.
    pub yaw: f32,
    /// Radians; positive puts the eye above the focus, looking down.
    pub pitch: f32,
    pub distance: f32,
}

impl Default for View {
    fn default() -> Self {
        Self {
            focus: Vec3::new(0.0, 0.5, 0.0),
            yaw: 0.5,
            pitch: 0.4,
            distance: 12.0,
        }
    }
}

impl View {
    /// The camera's orientation (looking along -Z of this rotation).
    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_y(self.yaw) * Quat::from_rotation_x(-self.pitch)
    }

    pub fn forward(&self) -> Vec3 {
        self.rotation() * Vec3::NEG_Z
    }

    pub fn eye(&self) -> Vec3 {
        self.focus - self.forward() * self.distance
    }

    pub fn transform(&self) -> Transform {
        Transform::from_translation(self.eye()).with_rotation(self.rotation())
    }

    /// Orbit: turn about the focus.
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw += d_yaw;
        self.pitch = (self.pitch + d_pitch).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Zoom by a factor (below 1 moves closer), keeping the focus.
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(0.2, 2000.0);
    }

    /// Fly: turn about the eye, keeping it where it is.
    pub fn look(&mut self, d_yaw: f32, d_pitch: f32) {
        let eye = self.eye();
        self.orbit(d_yaw, d_pitch);
        self.focus = eye + self.forward() * self.distance;
    }

    /// Moves eye and focus together, in the camera's frame (x right, y world up, z forward).
    pub fn translate_local(&mut self, local: Vec3) {
        let rot = self.rotation();
        let right = rot * Vec3::X;
        let forward = self.forward();
        self.focus += right * local.x + Vec3::Y * local.y + forward * local.z;
    }

    /// Pans in the image plane, scaled by distance so the point under the cursor follows it.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let rot = self.rotation();
        self.focus += (rot * Vec3::NEG_X * dx + rot * Vec3::Y * dy) * self.distance;
    }

    /// Eases towards `target`; `rate` is in 1/s (larger is snappier), `dt` in seconds.
    pub fn ease_towards(&mut self, target: &View, rate: f32, dt: f32) {
        let k = if rate <= 0.0 {
            1.0
        } else {
            1.0 - (-rate * dt).exp()
        };
        self.focus = self.focus.lerp(target.focus, k);
        self.yaw += (target.yaw - self.yaw) * k;
        self.pitch += (target.pitch - self.pitch) * k;
        // Ease distance in log space so zooming feels even at every scale.
        let (a, b) = (self.distance.ln(), target.distance.ln());
        self.distance = (a + (b - a) * k).exp();
    }

    pub fn approx_eq(&self, other: &View, eps: f32) -> bool {
        self.focus.distance(other.focus) < eps
            && (self.yaw - other.yaw).abs() < eps
            && (self.pitch - other.pitch).abs() < eps
            && (self.distance - other.distance).abs() < eps
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Reflect, Serialize, Deserialize)]
pub enum CameraMode {
    #[default]
    Orbit,
    Fly,
}

impl CameraMode {
    pub fn label(self) -> &'static str {
        match self {
            CameraMode::Orbit => "orbit",
            CameraMode::Fly => "fly",
        }
    }
}

/// The controller state on the sandbox camera.
#[derive(Component, Clone, Debug, Default, Reflect)]
pub struct CameraRig {
    pub mode: CameraMode,
    pub current: View,
    pub target: View,
}

impl CameraRig {
    /// Jumps to a view with no easing.
    pub fn snap_to(&mut self, view: View) {
        self.current = view;
        self.target = view;
    }
}

/// The render layer of view-only effects (the particles): the sandbox camera sees it beside
/// layer 0, and a chapter's secondary camera (a mirror, a shadow map) draws it only when that
/// chapter chooses, so the quality presets can leave such effects out of the extra views.
pub const EFFECTS_LAYER: usize = 2;

/// Marks the one camera the core controls (and captures from).
#[derive(Component)]
pub struct SandboxCamera;

pub(crate) fn spawn_camera(mut commands: Commands) {
    let view = View::default();
    commands.spawn((
        Camera3d::default(),
        Projection::Perspective(PerspectiveProjection {
            fov: 50f32.to_radians(),
            far: 2000.0,
            ..default()
        }),
        view.transform(),
        CameraRig {
            mode: CameraMode::Orbit,
            current: view,
            target: view,
        },
        SandboxCamera,
        bevy::camera::visibility::RenderLayers::from_layers(&[0, EFFECTS_LAYER]),
        Name::new("sandbox camera"),
    ));
}

/// Chapters that need the sandbox camera's MSAA off for now, by id (chapter 8's AO: Bevy's SSAO
/// needs it off). While any does, the camera renders without MSAA whatever `sandbox.msaa`
/// says; when none does, as `sandbox.msaa` says then.
#[derive(Resource, Default, Debug)]
pub struct MsaaOff(pub std::collections::HashSet<&'static str>);

/// The sandbox camera's MSAA, from `sandbox.msaa`, [`MsaaOff`] and whether the lighting pass
/// paints the camera alone: the same settings give the same camera whatever order they were
/// changed in (so the same view never needs a pipeline variant of its own for where it came
/// from). A painted camera renders without MSAA: its G-buffer holds one sample a pixel, and
/// deferred shading and anti-aliasing do not mix (section 7.1.3).
pub(crate) fn apply_msaa(
    params: Res<SandboxParams>,
    off: Res<MsaaOff>,
    cameras: Query<
        (Entity, &Msaa, Has<crate::sandbox::lighting::ViewLighting>),
        With<SandboxCamera>,
    >,
    mut commands: Commands,
) {
    for (camera, msaa, painted) in &cameras {
        let want = if params.msaa && off.0.is_empty() && !painted {
            Msaa::Sample4
        } else {
            Msaa::Off
        };
        if *msaa != want {
            commands.entity(camera).insert(want);
        }
    }
}

/// Reads mouse and keyboard into the rig's target view. Skipped while egui has the pointer.
pub(crate) fn drive_camera(
    time: Res<Time>,
    params: Res<SandboxParams>,
    keys: Res<ButtonInput<KeyCode>>,
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    pointer: Res<PointerState>,
    windows: Query<&Window, With<bevy::window::PrimaryWindow>>,
    mut rigs: Query<&mut CameraRig>,
) {
    let Ok(mut rig) = rigs.single_mut() else {
        return;
    };
    if keys.just_pressed(KeyCode::KeyC) && !pointer.keyboard_captured {
        rig.mode = match rig.mode {
            CameraMode::Orbit => CameraMode::Fly,
            CameraMode::Fly => CameraMode::Orbit,
        };
    }
    let dt = time.delta_secs();
    let sens = params.mouse_sensitivity * 0.005;
    let delta = motion.delta;
    let mut target = rig.target;
    let cursor = windows.iter().next().and_then(|w| w.cursor_position());
    let pointer_free = !pointer.blocks(cursor);
    match rig.mode {
        CameraMode::Orbit => {
            let orbiting = pointer.drag_orbits
                && (buttons.pressed(MouseButton::Left) || buttons.pressed(MouseButton::Right));
            if orbiting && pointer_free {
                target.orbit(-delta.x * sens, delta.y * sens);
            }
            if buttons.pressed(MouseButton::Middle) && pointer_free {
                target.pan(delta.x * 0.0015, delta.y * 0.0015);
            }
        }
        CameraMode::Fly => {
            if buttons.pressed(MouseButton::Right) && pointer_free {
                target.look(-delta.x * sens, -delta.y * sens);
            }
            if !pointer.keyboard_captured && buttons.pressed(MouseButton::Right) {
                let mut local = Vec3::ZERO;
                if keys.pressed(KeyCode::KeyW) {
                    local.z += 1.0;
                }
                if keys.pressed(KeyCode::KeyS) {
                    local.z -= 1.0;
                }
                if keys.pressed(KeyCode::KeyD) {
                    local.x += 1.0;
                }
                if keys.pressed(KeyCode::KeyA) {
                    local.x -= 1.0;
                }
                if keys.pressed(KeyCode::KeyE) {
                    local.y += 1.0;
                }
                if keys.pressed(KeyCode::KeyQ) {
                    local.y -= 1.0;
                }
                let boost = if keys.pressed(KeyCode::ShiftLeft) {
                    4.0
                } else {
                    1.0
                };
                target.translate_local(local.normalize_or_zero() * params.fly_speed * boost * dt);
            }
        }
    }
    if pointer_free && scroll.delta.y != 0.0 {
        let notches = match scroll.unit {
            MouseScrollUnit::Line => scroll.delta.y,
            MouseScrollUnit::Pixel => scroll.delta.y / 40.0,
        };
        match rig.mode {
            CameraMode::Orbit => target.zoom(0.88f32.powf(notches)),
            CameraMode::Fly => target.translate_local(Vec3::Z * notches * params.fly_speed * 0.1),
        }
    }
    rig.target = target;
}

/// Eases the current view towards the target and writes the transform.
pub(crate) fn apply_rig(
    time: Res<Time>,
    params: Res<SandboxParams>,
    mut rigs: Query<(&mut CameraRig, &mut Transform, &mut Projection)>,
) {
    for (mut rig, mut transform, mut projection) in &mut rigs {
        let target = rig.target;
        let rate = params.camera_smoothing_rate();
        if !rig.current.approx_eq(&target, 1e-5) {
            rig.current.ease_towards(&target, rate, time.delta_secs());
        }
        let t = rig.current.transform();
        if *transform != t {
            *transform = t;
        }
        if let Projection::Perspective(p) = projection.as_mut() {
            let fov = params.fov.to_radians();
            if (p.fov - fov).abs() > 1e-6 {
                p.fov = fov;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eye_is_behind_focus() {
        let v = View {
            focus: Vec3::ZERO,
            yaw: 0.0,
            pitch: 0.0,
            distance: 5.0,
        };
        assert!(v.eye().abs_diff_eq(Vec3::new(0.0, 0.0, 5.0), 1e-5));
        assert!(v.forward().abs_diff_eq(Vec3::NEG_Z, 1e-5));
        let up = View { pitch: 0.5, ..v };
        assert!(up.eye().y > 0.0, "positive pitch puts the eye above");
        // The transform looks at the focus.
        let t = up.transform();
        let f = t.forward();
        assert!((f.dot((up.focus - t.translation).normalize()) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn look_keeps_the_eye_and_orbit_keeps_the_focus() {
        let mut v = View::default();
        let eye = v.eye();
        v.look(0.3, -0.2);
        assert!(v.eye().abs_diff_eq(eye, 1e-4));
        let focus = v.focus;
        v.orbit(1.0, 0.3);
        assert_eq!(v.focus, focus);
        v.orbit(0.0, 10.0);
        assert!(v.pitch <= MAX_PITCH);
    }

    #[test]
    fn easing_converges_and_is_frame_rate_independent() {
        let start = View::default();
        let target = View {
            focus: Vec3::new(3.0, 0.0, -2.0),
            yaw: 2.0,
            pitch: -0.3,
            distance: 30.0,
        };
        let mut a = start;
        for _ in 0..120 {
            a.ease_towards(&target, 10.0, 1.0 / 60.0);
        }
        let mut b = start;
        for _ in 0..240 {
            b.ease_towards(&target, 10.0, 1.0 / 120.0);
        }
        assert!(a.approx_eq(&b, 1e-3), "{a:?} vs {b:?}");
        assert!(a.approx_eq(&target, 1e-3));
    }
}
