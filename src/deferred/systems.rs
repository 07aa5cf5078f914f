//! The M key that steps through the modes.

use super::*;

pub(super) const MODES: [Mode; 11] = [
    Mode::Off,
    Mode::Phong,
    Mode::Toon,
    Mode::Gooch,
    Mode::Depth,
    Mode::Normal,
    Mode::Diffuse,
    Mode::Specular,
    Mode::Edges,
    Mode::Visibility,
    Mode::Occlusion,
];

pub(super) fn next_mode(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Res<crate::sandbox::input::PointerState>,
    mut params: ResMut<DeferredParams>,
    mut toasts: ResMut<crate::sandbox::toast::Toasts>,
) {
    if pointer.keyboard_captured || !keys.just_pressed(KeyCode::KeyM) {
        return;
    }
    let i = MODES.iter().position(|m| *m == params.mode).unwrap_or(0);
    params.mode = MODES[(i + 1) % MODES.len()];
    toasts.push(format!("deferred mode: {:?}", params.mode));
}
