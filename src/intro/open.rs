//! Opening model files on the turntable (the chapter's model handler). The file is read and
//! parsed in the background ([`ModelLoad`]): the panel shows it loading with a Cancel, the
//! scene stays as it was until it is done, and a file that fails to load is reported and
//! changes nothing.

use super::*;
use crate::sandbox::background::{self, Cancel};
use crate::sandbox::scene::CurrentScene;
use crate::sandbox::{self, Busy, toast};
use bevy::prelude::*;
use bevy::tasks::{Task, block_on, poll_once};
use material::phong_mesh;

/// The `Busy` key while a model loads (headless captures wait for it).
pub const BUSY: &str = "intro.model";

/// A model file being read and parsed.
pub struct Loading {
    pub name: String,
    task: Task<Result<MeshData, String>>,
    /// The panel's Cancel: the parser stops within a few thousand lines of an OBJ or at the
    /// next node of a glTF (the gltf crate's own reading of the file runs on), its result is
    /// dropped, and the turntable keeps what it had.
    pub cancel: Cancel,
}

/// The model files being loaded, oldest first.
#[derive(Resource, Default)]
pub struct ModelLoad(pub Vec<Loading>);

/// The turntable shows any model file the sandbox accepts, at the lowest priority (chapters that
/// animate a file claim it first).
pub(super) fn claim_model(path: &std::path::Path) -> Option<i32> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())?
        .to_ascii_lowercase();
    sandbox::MODEL_EXTENSIONS
        .contains(&ext.as_str())
        .then_some(0)
}

/// Opens a model file (`--model`, drag and drop) on the turntable: starts reading it in the
/// background.
pub(super) fn open_model(world: &mut World, path: &std::path::Path) {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let file = path.to_path_buf();
    let cancel = Cancel::default();
    let stop = cancel.clone();
    let task = background::spawn_guarded("loading the model", move || {
        models::load_model_until(&file, stop.flag())
    });
    world.resource_mut::<Busy>().0.insert(BUSY);
    world
        .resource_mut::<ModelLoad>()
        .0
        .push(Loading { name, task, cancel });
}

/// Puts each loaded model on the turntable (or reports why it did not load), in the order the
/// files were opened.
pub(super) fn finish_model_loads(world: &mut World) {
    let mut done = Vec::new();
    let idle = {
        let mut load = world.resource_mut::<ModelLoad>();
        let mut i = 0;
        while i < load.0.len() {
            match block_on(poll_once(&mut load.0[i].task)) {
                Some(r) => {
                    let l = load.0.remove(i);
                    done.push((l.name, l.cancel.is_cancelled(), r));
                }
                None => i += 1,
            }
        }
        load.0.is_empty()
    };
    if idle {
        world.resource_mut::<Busy>().0.remove(BUSY);
    }
    for (name, cancelled, result) in done {
        match result {
            _ if cancelled => {
                toast::push(world, background::cancelled(&format!("opening {name}")));
            }
            Err(e) => {
                error!("{e}");
                toast::push(world, format!("model not opened: {e}"));
                if let Some(mut errors) = world.get_resource_mut::<sandbox::StartupErrors>() {
                    errors.0.push(format!("model not opened: {e}"));
                }
            }
            Ok(data) => show_model(world, name, data),
        }
    }
}

fn show_model(world: &mut World, name: String, data: MeshData) {
    let data = data.fit(1.0);
    let tris = data.triangle_count();
    world.insert_resource(OpenedModel(Some((name.clone(), data.clone()))));
    if world.resource::<CurrentScene>().0 != "intro" {
        if let Err(e) = sandbox::scene::load_scene(world, "intro") {
            error!("{e}");
        }
    } else {
        let handle = world.resource_mut::<Assets<Mesh>>().add(phong_mesh(&data));
        let mut q = world.query_filtered::<&mut Mesh3d, With<Turntable>>();
        for mut m in q.iter_mut(world) {
            m.0 = handle.clone();
        }
    }
    info!("opened {name}: {tris} triangles");
    toast::push(world, format!("opened {name}: {tris} triangles"));
}

/// The panel's line for each file being loaded: a spinner and a Cancel.
pub(super) fn progress_ui(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let jobs: Vec<(String, Cancel)> = world
        .resource::<ModelLoad>()
        .0
        .iter()
        .filter(|l| !l.cancel.is_cancelled())
        .map(|l| (l.name.clone(), l.cancel.clone()))
        .collect();
    for (name, cancel) in jobs {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label(format!("loading {name} ..."));
            if ui
                .button("Cancel")
                .on_hover_text("leave the turntable as it is; the file's result is dropped")
                .clicked()
            {
                cancel.cancel();
            }
        });
    }
}
