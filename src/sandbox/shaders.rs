//! The `shaders` asset source: WGSL files in the top-level `shaders/` folder, loaded as
//! `shaders://chapter/file.wgsl` and hot-reloaded when saved (Bevy's file watcher). `R` reloads
//! every shader of that source at once.

use bevy::asset::io::{AssetSourceBuilder, AssetSourceId};
use bevy::prelude::*;
use bevy::shader::Shader;
use std::path::PathBuf;

pub const SOURCE: &str = "shaders";

/// Finds a project folder (`shaders` or `assets`): `$SANDBOX_<NAME>` if set, then the working
/// directory, then the folder next to this crate's manifest at build time.
pub fn project_dir(name: &str) -> PathBuf {
    if let Some(p) = std::env::var_os(format!("SANDBOX_{}", name.to_uppercase())) {
        return PathBuf::from(p);
    }
    let here = PathBuf::from(name);
    if here.is_dir() {
        return std::fs::canonicalize(&here).unwrap_or(here);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(name)
}

/// Registers the `shaders` source. Must run before `AssetPlugin` (that is, before
/// `DefaultPlugins`).
pub fn register_source(app: &mut App) {
    let dir = project_dir(SOURCE);
    let dir = dir.to_string_lossy().into_owned();
    app.register_asset_source(SOURCE, AssetSourceBuilder::platform_default(&dir, None));
    // `files://abs/path`: any file on disk, read only and not watched (models opened with
    // `--model` or dropped on the window, and files the chapters generate).
    app.register_asset_source(
        FILES,
        AssetSourceBuilder::new(bevy::asset::io::AssetSource::get_default_reader("/".into())),
    );
}

/// The source that reads absolute paths.
pub const FILES: &str = "files";

/// Asks the asset server to reload every loaded shader that came from `shaders/`.
pub fn reload_all(world: &mut World) -> usize {
    let ids: Vec<AssetId<Shader>> = world.resource::<Assets<Shader>>().ids().collect();
    let server = world.resource::<AssetServer>().clone();
    let mut n = 0;
    for id in ids {
        let Some(path) = server.get_path(id) else {
            continue;
        };
        if *path.source() == AssetSourceId::Name(SOURCE.into()) {
            server.reload(path.into_owned());
            n += 1;
        }
    }
    n
}
