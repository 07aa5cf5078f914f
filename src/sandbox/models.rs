//! Model files (`--model`, drag and drop) go to the chapter that shows them best: every chapter
//! that opens models registers a handler with [`super::ChapterBuilder::model_handler`], a claim
//! (`Some(priority)` for files it can show) and an open function. The core drains
//! [`super::OpenModel`] once a frame and weighs each file's claims on the task pool (a claim
//! may read the file: the skinning chapter parses a glTF's JSON), then hands the file to the
//! enabled chapter with the highest claim, so no chapter reads another's messages and a large
//! file never stalls a frame.

use super::background::guarded;
use super::registry::{ModelHandler, Registry};
use super::{Busy, OpenModel, StartupErrors, toast};
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, block_on, futures_lite::future};
use std::path::{Path, PathBuf};

/// The id under which weighing claims shows in [`Busy`].
pub const BUSY: &str = "models";

/// The best claim among `handlers` (the first wins a tie), as an index into them.
fn best_claim(handlers: &[ModelHandler], path: &Path) -> Option<usize> {
    let mut best: Option<(i32, usize)> = None;
    for (i, h) in handlers.iter().enumerate() {
        if let Some(p) = (h.claim)(path)
            && best.is_none_or(|(b, _)| p > b)
        {
            best = Some((p, i));
        }
    }
    best.map(|(_, i)| i)
}

fn enabled_handlers(registry: &Registry) -> Vec<ModelHandler> {
    registry
        .model_handlers
        .iter()
        .filter(|h| registry.is_enabled(h.group))
        .copied()
        .collect()
}

/// Files whose claims are being weighed, each with the handlers enabled when it came.
#[derive(Resource, Default)]
pub struct PendingClaims(Vec<Pending>);

struct Pending {
    path: PathBuf,
    handlers: Vec<ModelHandler>,
    task: Task<Result<Option<usize>, String>>,
}

impl PendingClaims {
    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Drains [`OpenModel`] into claims weighed on the task pool (a claim that panics is an error
/// naming the file, not a crash).
pub(crate) fn weigh_claims(world: &mut World) {
    let Some(mut messages) = world.get_resource_mut::<Messages<OpenModel>>() else {
        return;
    };
    let requests: Vec<OpenModel> = messages.drain().collect();
    if requests.is_empty() {
        return;
    }
    let handlers = enabled_handlers(world.resource::<Registry>());
    let pool = AsyncComputeTaskPool::get_or_init(Default::default);
    let mut pending = world.resource_mut::<PendingClaims>();
    for OpenModel(path) in requests {
        let (p, h) = (path.clone(), handlers.clone());
        let task = pool.spawn(async move {
            guarded(&format!("reading {}", p.display()), || best_claim(&h, &p))
        });
        pending.0.push(Pending {
            path,
            handlers: handlers.clone(),
            task,
        });
    }
    world.resource_mut::<Busy>().0.insert(BUSY);
}

fn report(world: &mut World, msg: String) {
    warn!("{msg}");
    toast::push(world, msg.clone());
    if let Some(mut errors) = world.get_resource_mut::<StartupErrors>() {
        errors.0.push(msg);
    }
}

/// Opens each file whose claims are in, in the order the files came, with the chapter that
/// claimed it highest (if it is still switched on).
pub(crate) fn open_claimed(world: &mut World) {
    // Nothing borrowed mutably on the frames with nothing to open (no change ticks on
    // `PendingClaims` or `Busy` every frame).
    if world
        .get_resource::<PendingClaims>()
        .is_none_or(PendingClaims::is_empty)
    {
        return;
    }
    let mut pending = world.resource_mut::<PendingClaims>();
    let mut done = Vec::new();
    while let Some(first) = pending.0.first_mut() {
        match block_on(future::poll_once(&mut first.task)) {
            Some(result) => {
                let p = pending.0.remove(0);
                done.push((p.path, p.handlers, result));
            }
            None => break,
        }
    }
    if pending.0.is_empty() {
        world.resource_mut::<Busy>().0.remove(BUSY);
    }
    for (path, handlers, result) in done {
        let chosen = match result {
            Ok(Some(i)) => handlers[i],
            Ok(None) => {
                report(
                    world,
                    format!(
                        "{}: no chapter of this build that is switched on opens this file",
                        path.display()
                    ),
                );
                continue;
            }
            Err(e) => {
                report(world, e);
                continue;
            }
        };
        if !world.resource::<Registry>().is_enabled(chosen.group) {
            report(
                world,
                format!(
                    "{}: chapter {} was switched off before the file could open",
                    path.display(),
                    chosen.group
                ),
            );
            continue;
        }
        if let Err(e) = guarded(&format!("opening {}", path.display()), || {
            (chosen.open)(world, &path)
        }) {
            report(world, e);
        }
    }
}
