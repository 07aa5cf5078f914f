//! Fuzzing Bevy's own glTF loader, the one a claimed file reaches after our checks (the
//! skinning scene plays a dropped or `--model` file through it): mutations of the glTF files
//! the project writes (the two-bone cylinder, the skinned and the morph-target walkers) are
//! loaded by Bevy's `GltfLoader` in an app of its own and, when they load, spawned and run for
//! a few frames. Every case must end loaded or failed within `SANDBOX_FUZZ_HANG_S` (no hang),
//! and nothing may panic on the main thread (spawning the scene, posing its skin, playing its
//! clips). A panic inside the loader itself is caught by Bevy's asset server and becomes a
//! failed load (the app keeps running and the skinning scene says why); those are counted and
//! printed, not failures of ours.

use crate::fuzz::{assert_clean, cases, hang_limit, mutations, run};
use crate::harness;
use bevy::asset::LoadState;
use bevy::gltf::{Gltf, GltfPlugin};
use bevy::prelude::*;
use bevy::world_serialization::WorldAssetRoot;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An app with Bevy's glTF loader and what its assets need, reading files from `dir`.
fn loader_app(dir: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        TransformPlugin,
        bevy::world_serialization::WorldSerializationPlugin,
        bevy::mesh::MeshPlugin,
        bevy::image::ImagePlugin::default(),
        bevy::animation::AnimationPlugin,
        GltfPlugin::default(),
    ));
    app.init_asset::<StandardMaterial>();
    app.finish();
    app.cleanup();
    app
}

/// How one case ended.
#[derive(Debug, PartialEq, Eq)]
enum Outcome {
    /// Loaded, spawned and run.
    Played,
    /// Refused by the loader with an error.
    Refused,
    /// The loader panicked and Bevy caught it.
    LoaderPanicked,
}

/// Loads `file` (a name in the app's folder), then spawns its first scene and runs it.
fn load_and_play(app: &mut App, file: &str, hang: Duration) -> Result<Outcome, String> {
    let handle: Handle<Gltf> = app.world().resource::<AssetServer>().load(file.to_string());
    let started = Instant::now();
    loop {
        app.update();
        match app.world().resource::<AssetServer>().load_state(&handle) {
            LoadState::Loaded => break,
            LoadState::Failed(e) => {
                return Ok(
                    if matches!(*e, bevy::asset::AssetLoadError::AssetLoaderPanic { .. }) {
                        Outcome::LoaderPanicked
                    } else {
                        Outcome::Refused
                    },
                );
            }
            _ if started.elapsed() > hang => {
                return Err(format!("{file}: neither loaded nor failed after {hang:?}"));
            }
            _ => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    let scene = app
        .world()
        .resource::<Assets<Gltf>>()
        .get(&handle)
        .and_then(|g| {
            g.default_scene
                .clone()
                .or_else(|| g.scenes.first().cloned())
        });
    if let Some(scene) = scene {
        let root = app.world_mut().spawn(WorldAssetRoot(scene)).id();
        for _ in 0..5 {
            app.update();
        }
        app.world_mut().despawn(root);
        app.update();
    }
    Ok(Outcome::Played)
}

/// The glTF files the project writes, as bytes.
fn samples(dir: &Path) -> Vec<Vec<u8>> {
    use graphics_sandbox::animation::{gltf_out, player, poses, walker};
    let mut out = Vec::new();
    let two_bone = dir.join("two_bone.glb");
    if player::write_two_bone(&two_bone).is_ok()
        && let Ok(b) = std::fs::read(&two_bone)
    {
        out.push(b);
    }
    let (s, m) = poses::box_figure();
    out.extend(gltf_out::skinned_glb(
        "walker",
        &s,
        &m,
        &walker::walk_clip(&s, &m),
        [1.0; 4],
    ));
    let w = poses::Walk::new();
    out.extend(gltf_out::morph_glb(
        "walker",
        (&w.poses[0].0, &w.poses[0].1),
        &w.poses[1..],
        &w.indices,
        1.28,
        [1.0; 4],
    ));
    out
}

#[test]
fn fuzz_bevys_gltf_loader() {
    let dir = harness::temp_dir("fuzz_bevy_gltf");
    let samples = samples(&dir);
    assert_eq!(samples.len(), 3, "the three sample files are written");
    // And the Khronos samples of the corpus (text glTF, embedded buffers).
    let samples: Vec<Vec<u8>> = samples
        .into_iter()
        .chain(crate::fuzz::corpus_gltf())
        .collect();
    // The unmutated samples load and play: the harness reaches the scene-spawning path.
    let app = RefCell::new(loader_app(&dir));
    for (i, s) in samples.iter().enumerate() {
        let name = crate::fuzz::gltf_name(&format!("sample{i}"), s);
        std::fs::write(dir.join(&name), s).unwrap();
        let r = load_and_play(&mut app.borrow_mut(), &name, Duration::from_secs(30));
        assert_eq!(r, Ok(Outcome::Played), "sample {i}");
    }
    // Half the watchdog's limit: a slow load is reported with its file before the watchdog
    // aborts the binary.
    let hang = hang_limit() / 2;
    let tally = RefCell::new([0usize; 3]);
    let counter = RefCell::new(0usize);
    let folder: PathBuf = dir.clone();
    let failures = run(
        "bevy_gltf",
        cases(),
        mutations(
            &samples,
            &[
                b"JSON",
                b"BIN\0",
                b"\"nodes\"",
                b"\"children\":[0]",
                b"\"joints\":[0,0]",
                b"\"skin\":1",
                b"\"weights\":[1]",
            ],
        ),
        |bytes: &Vec<u8>| {
            let k = {
                let mut c = counter.borrow_mut();
                *c += 1;
                *c
            };
            // Each case its own file name: the asset server keeps what it loaded by path.
            let name = crate::fuzz::gltf_name(&format!("case{k}"), bytes);
            if std::fs::write(folder.join(&name), bytes).is_err() {
                return;
            }
            // A panic on the main thread leaves the app in no state to go on: the next case
            // gets a fresh one.
            let outcome = {
                let mut a = app.borrow_mut();
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    load_and_play(&mut a, &name, hang)
                }))
            };
            let _ = std::fs::remove_file(folder.join(&name));
            match outcome {
                Ok(Ok(o)) => {
                    let i = match o {
                        Outcome::Played => 0,
                        Outcome::Refused => 1,
                        Outcome::LoaderPanicked => 2,
                    };
                    tally.borrow_mut()[i] += 1;
                }
                Ok(Err(hung)) => panic!("{hung}"),
                Err(p) => {
                    *app.borrow_mut() = loader_app(&folder);
                    std::panic::resume_unwind(p);
                }
            }
        },
    );
    let [played, refused, loader_panics] = *tally.borrow();
    println!(
        "fuzz bevy_gltf: {played} loaded and played, {refused} refused, {loader_panics} panics inside Bevy's loader (caught by Bevy, reported as failed loads)"
    );
    assert_clean(failures);
}
