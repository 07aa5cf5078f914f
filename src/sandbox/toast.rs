//! Short messages shown in the window's corner (and logged): "screenshot saved to ...",
//! "unknown scene ...". Headless runs just log them.

use bevy::prelude::*;

#[derive(Resource, Default, Debug)]
pub struct Toasts {
    /// Message and seconds left on screen.
    pub items: Vec<(String, f32)>,
}

impl Toasts {
    /// Shows a message for five seconds (the newest six at most).
    pub fn push(&mut self, text: impl Into<String>) {
        self.items.push((text.into(), 5.0));
        let n = self.items.len();
        if n > 6 {
            self.items.drain(..n - 6);
        }
    }
}

pub fn push(world: &mut World, text: impl Into<String>) {
    if let Some(mut t) = world.get_resource_mut::<Toasts>() {
        t.push(text);
    }
}

pub(crate) fn expire(time: Res<Time>, mut toasts: ResMut<Toasts>) {
    if toasts.items.is_empty() {
        return;
    }
    let dt = time.delta_secs();
    for (_, left) in toasts.items.iter_mut() {
        *left -= dt;
    }
    toasts.items.retain(|(_, left)| *left > 0.0);
}
