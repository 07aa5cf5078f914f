//! The WGSL library in `shaders/sandbox/`: modules that chapter shaders import by name
//! (`#import sandbox::random::pcg`, `#import sandbox::phong::phong_terms`,
//! `#import sandbox::common::TAU`).
//!
//! Bevy resolves an `#import` of a `#define_import_path` name only from shaders that are in the
//! pipeline cache, that is, loaded shader assets; a pipeline whose import is missing waits
//! (`ShaderImportNotYetAvailable`) without an error. So the core loads every module at startup
//! from the `shaders` source and keeps the handles (dropping them would unload the modules).
//! Saving a module reloads it (the file watcher, or `R`), and Bevy recompiles every pipeline
//! that imports it.

use bevy::prelude::*;
use bevy::shader::Shader;

/// The library's files, as `shaders://` paths, and the import path each one defines.
pub const MODULES: [(&str, &str); 3] = [
    ("shaders://sandbox/common.wgsl", "sandbox::common"),
    ("shaders://sandbox/random.wgsl", "sandbox::random"),
    ("shaders://sandbox/phong.wgsl", "sandbox::phong"),
];

/// Strong handles to the library's modules, kept for the app's life.
#[derive(Resource, Debug, Clone)]
pub struct ShaderLibrary {
    pub modules: Vec<Handle<Shader>>,
}

impl ShaderLibrary {
    /// Modules not loaded yet (or failed to load), by path.
    pub fn missing(&self, shaders: &Assets<Shader>) -> Vec<&'static str> {
        MODULES
            .iter()
            .zip(&self.modules)
            .filter(|(_, h)| !shaders.contains(*h))
            .map(|((p, _), _)| *p)
            .collect()
    }
}

/// Loads the library. Needs the asset server and the shader asset (a render app); without them
/// it does nothing, so plugins still build under `MinimalPlugins`.
pub struct ShaderLibraryPlugin;

impl Plugin for ShaderLibraryPlugin {
    fn build(&self, app: &mut App) {
        if !app.world().contains_resource::<Assets<Shader>>() {
            return;
        }
        let Some(server) = app.world().get_resource::<AssetServer>() else {
            return;
        };
        let modules = MODULES
            .iter()
            .map(|(path, _)| server.load::<Shader>(*path))
            .collect();
        app.insert_resource(ShaderLibrary { modules });
    }
}

/// Composing and validating WGSL without a GPU, for unit tests of shaders: Bevy's shader cache
/// runs naga_oil (which validates the result in debug builds); the device step is skipped.
#[cfg(test)]
pub(crate) mod compose {
    use bevy::asset::uuid::Uuid;
    use bevy::prelude::*;
    use bevy::render::render_resource::{DownlevelFlags, WgpuFeatures};
    use bevy::shader::{Shader, ShaderCache, ShaderCacheError};

    pub fn id(n: u128) -> AssetId<Shader> {
        AssetId::Uuid {
            uuid: Uuid::from_u128(n),
        }
    }

    /// A shader of the project's `shaders` folder, by its path there.
    pub fn load(rel: &str) -> Shader {
        let dir = super::super::shaders::project_dir(super::super::shaders::SOURCE);
        let text = std::fs::read_to_string(dir.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
        Shader::from_wgsl(text, format!("shaders://{rel}"))
    }

    pub fn cache() -> ShaderCache<(), ()> {
        ShaderCache::new(
            (),
            WgpuFeatures::empty(),
            DownlevelFlags::all(),
            |_, _, _| Ok(()),
        )
    }

    /// Composes shader `shader` as pipeline `n`: the error as text.
    pub fn get(
        cache: &mut ShaderCache<(), ()>,
        n: usize,
        shader: AssetId<Shader>,
    ) -> Result<(), String> {
        match cache.get(n, shader, &[]) {
            Ok(_) => Ok(()),
            Err(ShaderCacheError::ProcessShaderError(e)) => Err(e.emit_to_string(&cache.composer)),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Modules (loaded first, in order) and shaders that import them: each shader composes.
    pub fn assert_compose(modules: &[&str], shaders: &[&str]) {
        let mut cache = cache();
        for (i, m) in modules.iter().enumerate() {
            cache.set_shader(id(1 + i as u128), load(m));
        }
        for (k, rel) in shaders.iter().enumerate() {
            cache.set_shader(id(1000 + k as u128), load(rel));
            if let Err(e) = get(&mut cache, k, id(1000 + k as u128)) {
                panic!("{rel} does not compile:\n{e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::compose::{cache, get, id, load};
    use super::*;
    use bevy::shader::ShaderCacheError;

    #[test]
    fn the_compute_shaders_that_import_the_library_compose_and_validate() {
        let mut cache = cache();
        for (i, (path, name)) in MODULES.iter().enumerate() {
            let shader = load(path.trim_start_matches("shaders://"));
            assert_eq!(
                shader.import_path.module_name().as_str(),
                *name,
                "{path} defines another import path"
            );
            cache.set_shader(id(1 + i as u128), shader);
        }
        // The shaders that import only the library (the others need Bevy's own modules too,
        // and are compiled by the GPU tests).
        for (k, rel) in [
            "sandbox/random_selftest.wgsl",
            "particles/stateful_step.wgsl",
            "animation/boids.wgsl",
            "water/wave.wgsl",
        ]
        .iter()
        .enumerate()
        {
            cache.set_shader(id(100 + k as u128), load(rel));
            if let Err(e) = get(&mut cache, k, id(100 + k as u128)) {
                panic!("{rel} does not compile:\n{e}");
            }
        }
    }

    #[test]
    fn an_import_of_a_module_not_loaded_waits_without_an_error() {
        // Why the core loads the library at startup: without the module, a pipeline neither
        // compiles nor fails; it waits.
        let mut cache = cache();
        cache.set_shader(id(1), load("sandbox/random_selftest.wgsl"));
        assert!(matches!(
            cache.get(0, id(1), &[]),
            Err(ShaderCacheError::ShaderImportNotYetAvailable)
        ));
        cache.set_shader(id(2), load("sandbox/common.wgsl"));
        cache.set_shader(id(3), load("sandbox/random.wgsl"));
        assert_eq!(get(&mut cache, 0, id(1)), Ok(()));
    }
}
