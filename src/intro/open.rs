//! Opening model files on the turntable (the chapter's model handler).

use super::*;
use crate::sandbox::scene::CurrentScene;
use crate::sandbox::{self, toast};
use bevy::prelude::*;
use material::phong_mesh;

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

/// Opens a model file (`--model`, drag and drop) on the turntable. A file that fails to load is
/// reported and changes nothing.
pub(super) fn open_model(world: &mut World, path: &std::path::Path) {
    let path = path.to_path_buf();
    {
        match models::load_model(&path) {
            Err(e) => {
                error!("{e}");
                toast::push(world, format!("model not opened: {e}"));
                if let Some(mut errors) = world.get_resource_mut::<sandbox::StartupErrors>() {
                    errors.0.push(format!("model not opened: {e}"));
                }
            }
            Ok(data) => {
                let data = data.fit(1.0);
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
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
        }
    }
}
