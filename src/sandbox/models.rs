//! Model files (`--model`, drag and drop) go to the chapter that shows them best: every chapter
//! that opens models registers a handler with [`super::ChapterBuilder::model_handler`], a claim
//! (`Some(priority)` for files it can show) and an open function. The core drains
//! [`super::OpenModel`] once a frame and hands each file to the enabled chapter with the
//! highest claim, so no chapter reads another's messages.

use super::registry::{ModelHandler, Registry};
use super::{OpenModel, StartupErrors, toast};
use bevy::prelude::*;
use std::path::Path;

/// The handler that opens `path`: the highest claim among enabled chapters (the first
/// registered wins a tie).
pub fn choose(registry: &Registry, path: &Path) -> Option<ModelHandler> {
    let mut best: Option<(i32, ModelHandler)> = None;
    for h in registry
        .model_handlers
        .iter()
        .filter(|h| registry.is_enabled(h.group))
    {
        if let Some(p) = (h.claim)(path)
            && best.is_none_or(|(b, _)| p > b)
        {
            best = Some((p, *h));
        }
    }
    best.map(|(_, h)| h)
}

pub(crate) fn dispatch_open_model(world: &mut World) {
    let Some(mut messages) = world.get_resource_mut::<Messages<OpenModel>>() else {
        return;
    };
    let requests: Vec<OpenModel> = messages.drain().collect();
    for OpenModel(path) in requests {
        let handler = choose(world.resource::<Registry>(), &path);
        match handler {
            Some(h) => (h.open)(world, &path),
            None => {
                let msg = format!(
                    "{}: no chapter of this build that is switched on opens this file",
                    path.display()
                );
                warn!("{msg}");
                toast::push(world, msg.clone());
                if let Some(mut errors) = world.get_resource_mut::<StartupErrors>() {
                    errors.0.push(msg);
                }
            }
        }
    }
}
