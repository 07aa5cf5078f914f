//! Input as a person makes it, for an app without winit (the interaction tests, the soak's
//! pointer actions): each call writes the messages bevy_winit writes for the same OS event,
//! into the same queues, so Bevy's input systems, the egui panel and the sandbox read it as
//! they read a real mouse and keyboard. The cursor is moved on the `Window` as winit moves it;
//! button, wheel and key events go both to their own message queue and to `WindowEvent`, which
//! egui reads to keep their order.
//!
//! Nothing here steps the app: the caller runs a frame between the events that a person would
//! spread over frames (a press and its release, a drag's moves).

use bevy::input::ButtonState;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::input::mouse::{MouseButtonInput, MouseMotion, MouseScrollUnit, MouseWheel};
use bevy::math::DVec2;
use bevy::prelude::*;
use bevy::window::{CursorLeft, CursorMoved, PrimaryWindow, WindowEvent};

/// The pointer and keyboard of the primary window.
#[derive(Debug, Clone, Copy)]
pub struct Person {
    pub window: Entity,
}

impl Person {
    /// The person at the primary window, if the app has one.
    pub fn at_primary_window(world: &mut World) -> Option<Self> {
        let window = world
            .query_filtered::<Entity, With<PrimaryWindow>>()
            .iter(world)
            .next()?;
        Some(Self { window })
    }

    /// The window's size in logical pixels.
    pub fn window_size(&self, world: &World) -> Vec2 {
        world
            .get::<Window>(self.window)
            .map_or(Vec2::ZERO, |w| w.size())
    }

    /// Where the cursor is now, in logical pixels, if it is over the window.
    pub fn cursor(&self, world: &World) -> Option<Vec2> {
        world
            .get::<Window>(self.window)
            .and_then(|w| w.cursor_position())
    }

    /// Moves the cursor to `to` (logical pixels from the window's top left).
    pub fn move_to(&self, world: &mut World, to: Vec2) {
        let Some(mut window) = world.get_mut::<Window>(self.window) else {
            return;
        };
        let scale = window.resolution.scale_factor();
        let last = window.physical_cursor_position();
        let physical = to.as_dvec2() * scale as f64;
        let delta = last.map(|l| (physical.as_vec2() - l) / scale);
        window.set_physical_cursor_position(Some(physical));
        let moved = CursorMoved {
            window: self.window,
            position: to,
            delta,
        };
        if let Some(d) = delta {
            send(world, MouseMotion { delta: d * scale });
        }
        send(world, moved);
    }

    /// The cursor leaves the window.
    pub fn leave(&self, world: &mut World) {
        if let Some(mut window) = world.get_mut::<Window>(self.window) {
            window.set_physical_cursor_position(None::<DVec2>);
        }
        send(
            world,
            CursorLeft {
                window: self.window,
            },
        );
    }

    /// Presses (`down`) or releases a mouse button where the cursor is.
    pub fn button(&self, world: &mut World, button: MouseButton, down: bool) {
        send(
            world,
            MouseButtonInput {
                button,
                state: state(down),
                window: self.window,
            },
        );
    }

    /// Turns the wheel by `lines` notches (positive: away from the user, zooming in).
    pub fn wheel(&self, world: &mut World, lines: f32) {
        send(
            world,
            MouseWheel {
                unit: MouseScrollUnit::Line,
                x: 0.0,
                y: lines,
                window: self.window,
                phase: bevy::input::touch::TouchPhase::Moved,
            },
        );
    }

    /// Presses or releases a key.
    pub fn key(&self, world: &mut World, key: KeyCode, down: bool) {
        send(
            world,
            KeyboardInput {
                key_code: key,
                logical_key: logical_key(key),
                state: state(down),
                text: None,
                repeat: false,
                window: self.window,
            },
        );
    }
}

fn state(down: bool) -> ButtonState {
    if down {
        ButtonState::Pressed
    } else {
        ButtonState::Released
    }
}

/// Writes `message` to its own queue and, as winit does, to `WindowEvent`.
fn send<M: Message + Clone + Into<WindowEvent>>(world: &mut World, message: M) {
    if let Some(mut queue) = world.get_resource_mut::<Messages<M>>() {
        queue.write(message.clone());
    }
    if let Some(mut all) = world.get_resource_mut::<Messages<WindowEvent>>() {
        all.write(message.into());
    }
}

/// The logical key a US layout gives for `key` (what egui and text fields read).
pub fn logical_key(key: KeyCode) -> Key {
    let letter = |c: char| Key::Character(c.to_string().into());
    match key {
        KeyCode::Escape => Key::Escape,
        KeyCode::Tab => Key::Tab,
        KeyCode::Enter => Key::Enter,
        KeyCode::Space => Key::Space,
        KeyCode::Backspace => Key::Backspace,
        KeyCode::Delete => Key::Delete,
        KeyCode::ArrowUp => Key::ArrowUp,
        KeyCode::ArrowDown => Key::ArrowDown,
        KeyCode::ArrowLeft => Key::ArrowLeft,
        KeyCode::ArrowRight => Key::ArrowRight,
        KeyCode::ShiftLeft | KeyCode::ShiftRight => Key::Shift,
        KeyCode::ControlLeft | KeyCode::ControlRight => Key::Control,
        KeyCode::AltLeft | KeyCode::AltRight => Key::Alt,
        KeyCode::F1 => Key::F1,
        KeyCode::F2 => Key::F2,
        KeyCode::F3 => Key::F3,
        KeyCode::F4 => Key::F4,
        KeyCode::F5 => Key::F5,
        KeyCode::F6 => Key::F6,
        KeyCode::F7 => Key::F7,
        KeyCode::F8 => Key::F8,
        KeyCode::F9 => Key::F9,
        KeyCode::F10 => Key::F10,
        KeyCode::F11 => Key::F11,
        KeyCode::F12 => Key::F12,
        KeyCode::BracketLeft => letter('['),
        KeyCode::BracketRight => letter(']'),
        other => {
            let name = format!("{other:?}");
            match name
                .strip_prefix("Key")
                .or_else(|| name.strip_prefix("Digit"))
            {
                Some(c) if c.len() == 1 => {
                    letter(c.to_ascii_lowercase().chars().next().unwrap_or('?'))
                }
                _ => Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
            }
        }
    }
}

/// The key chords an entry of the help overlay (the registry's shortcut keys, such as "F1",
/// "h / H", "Ctrl+Z", "[ and ]", "Right drag + WASD, Q/E", "Arrows, left drag") names, each
/// a list of keys held together; empty for an entry that names only the mouse, the panel, the
/// palette, a file drop or the command line.
pub fn key_chords(keys: &str) -> Vec<Vec<KeyCode>> {
    let lower = keys.to_ascii_lowercase();
    if [
        "palette:", "panel:", "drop ", "--model", "cursor", "click", "drag a",
    ]
    .iter()
    .any(|p| lower.starts_with(p))
    {
        return Vec::new();
    }
    let mut chords = Vec::new();
    let words: Vec<&str> = keys
        .split(|c: char| c.is_whitespace() || c == ',' || c == '/')
        .filter(|w| !w.is_empty())
        .collect();
    for word in &words {
        if let Some(rest) = word.strip_prefix("Ctrl+") {
            if let Some(k) = single_key(rest) {
                chords.push(vec![KeyCode::ControlLeft, k]);
            }
            continue;
        }
        match *word {
            "WASD" => {
                for c in ["W", "A", "S", "D"] {
                    chords.extend(single_key(c).map(|k| vec![k]));
                }
            }
            "Arrows" => {
                for k in [
                    KeyCode::ArrowUp,
                    KeyCode::ArrowDown,
                    KeyCode::ArrowLeft,
                    KeyCode::ArrowRight,
                ] {
                    chords.push(vec![k]);
                }
            }
            w if w.len() == 1 && w.chars().all(|c| c.is_ascii_lowercase()) => {
                // A lower-case letter is a key; upper case beside it means with Shift.
                chords.extend(single_key(w).map(|k| vec![k]));
            }
            w if w.len() == 1
                && w.chars().all(|c| c.is_ascii_uppercase())
                && words.contains(&w.to_ascii_lowercase().as_str()) =>
            {
                chords.extend(single_key(w).map(|k| vec![KeyCode::ShiftLeft, k]));
            }
            w => chords.extend(single_key(w).map(|k| vec![k])),
        }
    }
    chords
}

/// One key by the name the help overlay gives it.
fn single_key(name: &str) -> Option<KeyCode> {
    let named = match name {
        "Esc" => Some(KeyCode::Escape),
        "Tab" => Some(KeyCode::Tab),
        "Space" => Some(KeyCode::Space),
        "Delete" => Some(KeyCode::Delete),
        "Enter" => Some(KeyCode::Enter),
        "[" => Some(KeyCode::BracketLeft),
        "]" => Some(KeyCode::BracketRight),
        _ => None,
    };
    if named.is_some() {
        return named;
    }
    if let Some(n) = name.strip_prefix('F').and_then(|n| n.parse::<u8>().ok()) {
        return [
            KeyCode::F1,
            KeyCode::F2,
            KeyCode::F3,
            KeyCode::F4,
            KeyCode::F5,
            KeyCode::F6,
            KeyCode::F7,
            KeyCode::F8,
            KeyCode::F9,
            KeyCode::F10,
            KeyCode::F11,
            KeyCode::F12,
        ]
        .get(usize::from(n).checked_sub(1)?)
        .copied();
    }
    let mut chars = name.chars();
    let (Some(c), None) = (chars.next(), chars.next()) else {
        return None;
    };
    let letters = [
        KeyCode::KeyA,
        KeyCode::KeyB,
        KeyCode::KeyC,
        KeyCode::KeyD,
        KeyCode::KeyE,
        KeyCode::KeyF,
        KeyCode::KeyG,
        KeyCode::KeyH,
        KeyCode::KeyI,
        KeyCode::KeyJ,
        KeyCode::KeyK,
        KeyCode::KeyL,
        KeyCode::KeyM,
        KeyCode::KeyN,
        KeyCode::KeyO,
        KeyCode::KeyP,
        KeyCode::KeyQ,
        KeyCode::KeyR,
        KeyCode::KeyS,
        KeyCode::KeyT,
        KeyCode::KeyU,
        KeyCode::KeyV,
        KeyCode::KeyW,
        KeyCode::KeyX,
        KeyCode::KeyY,
        KeyCode::KeyZ,
    ];
    c.is_ascii_alphabetic()
        .then(|| letters[(c.to_ascii_lowercase() as u8 - b'a') as usize])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_help_overlays_key_names_become_chords() {
        use KeyCode::*;
        assert_eq!(key_chords("F1"), vec![vec![F1]]);
        assert_eq!(key_chords("F12"), vec![vec![F12]]);
        assert_eq!(key_chords("h / H"), vec![vec![KeyH], vec![ShiftLeft, KeyH]]);
        assert_eq!(key_chords("Ctrl+Z"), vec![vec![ControlLeft, KeyZ]]);
        assert_eq!(
            key_chords("[ and ]"),
            vec![vec![BracketLeft], vec![BracketRight]]
        );
        assert_eq!(
            key_chords("Right drag + WASD, Q/E"),
            vec![
                vec![KeyW],
                vec![KeyA],
                vec![KeyS],
                vec![KeyD],
                vec![KeyQ],
                vec![KeyE]
            ]
        );
        assert_eq!(
            key_chords("Arrows, left drag (die scene), gamepad stick").len(),
            4
        );
        assert_eq!(key_chords("Esc"), vec![vec![Escape]]);
        for mouse_only in [
            "Left or right drag",
            "Middle drag",
            "Wheel",
            "Click",
            "Drag a selected object",
            "Palette: L-system tree",
            "Panel: detail.mode",
            "Drop a .gltf/.glb/.obj file",
            "--model FILE, or drop a .gltf/.glb",
            "Cursor over the basin",
            "Left drag on the voxel terrain",
            "Click or drag on the water",
        ] {
            assert!(key_chords(mouse_only).is_empty(), "{mouse_only}");
        }
        assert_eq!(logical_key(KeyH), Key::Character("h".into()));
        assert_eq!(logical_key(Digit3), Key::Character("3".into()));
        assert_eq!(logical_key(F12), Key::F12);
    }
}
