//! The soak (`sandbox soak`, src/sandbox/soak.rs): every chapter together, headless, for
//! `SANDBOX_SOAK_PASSES` passes (2 by default) of `SANDBOX_SOAK_FRAMES` frames (250 by
//! default, so every CI run has it; 10000 for the long soak) under a seeded script (`SANDBOX_SOAK_SEED`) of random spawns and deletes, parameter
//! changes near their defaults and within their ranges, chapter switches, scene loads and
//! splashes. It runs the binary (a process of its own, so the memory it reads is the soak's
//! alone): no renderer error, no failed pipeline, and resident memory flat after the warm-up
//! (the last pass of the same script peaking within 64 MiB of the pass before it). `SANDBOX_SOAK_EVERY` sets how often memory is
//! printed, `SANDBOX_SOAK_ACTIONS` narrows the script (`scene,param`, or `none`).

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::sandbox::capture;
use graphics_sandbox::sandbox::registry::Registry;
use graphics_sandbox::sandbox::soak::{WARM_UP_FRAMES, rss_mib, show_until_settled};
use graphics_sandbox::sandbox::{Busy, SandboxConfig, apply_assignment};
use std::process::Command;

#[test]
#[ignore = "long: the soak, every chapter under a scripted user for 500 frames"]
fn soak_every_chapter_with_random_spawns_parameters_switches_and_scenes() {
    if !harness::gpu_or_skip("soak") {
        return;
    }
    let _g = harness::gpu_lock();
    let var = |name: &str, default: &str| std::env::var(name).unwrap_or_else(|_| default.into());
    let out = Command::new(harness::sandbox_bin())
        .args(["soak", "--assert-flat", "--frames"])
        .arg(var("SANDBOX_SOAK_FRAMES", "250"))
        .arg("--passes")
        .arg(var("SANDBOX_SOAK_PASSES", "2"))
        .arg("--every")
        .arg(var("SANDBOX_SOAK_EVERY", "100"))
        .arg("--seed")
        .arg(var("SANDBOX_SOAK_SEED", "0x50ac0de"))
        .arg("--actions")
        .arg(var(
            "SANDBOX_SOAK_ACTIONS",
            "scene,spawn,delete,switch,splash,param,edit,pointer",
        ))
        .output()
        .expect("the sandbox binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "sandbox soak failed ({}): {stderr}",
        out.status
    );
    let summary = stdout
        .lines()
        .find(|l| l.starts_with("soak: ") && l.contains("RSS MiB by frame"))
        .unwrap_or_else(|| panic!("no summary line in: {stdout}"));
    // The script did something of every kind it was allowed.
    if var("SANDBOX_SOAK_ACTIONS", "all") == "all" {
        // Edits are chapter 5's brush strokes, made where a voxel world is loaded (the
        // passes start in the world, which has the caves).
        let edits = cfg!(feature = "voxels");
        for what in [
            "spawns",
            "deletes",
            "parameter changes",
            "chapter switches",
            "scene loads",
            "splashes",
            "edits",
            "pointer actions",
        ]
        .into_iter()
        .filter(|w| edits || *w != "edits")
        {
            assert!(
                !summary.contains(&format!(" 0 {what}")),
                "no {what} in the soak: {summary}"
            );
        }
    }
}

/// Work in the background for the frames left, as a chapter's generation marks itself in
/// `Busy` (for a test, where the real caves may be done within the warm-up's ten frames).
#[derive(Resource)]
struct ProbeWork(u32);

fn probe_work(mut work: ResMut<ProbeWork>, mut busy: ResMut<Busy>) {
    if work.0 > 0 {
        work.0 -= 1;
        busy.0.insert("soak_probe");
    } else {
        busy.0.remove("soak_probe");
    }
}

/// The warm-up shows a scene until its background work is done, so the memory the script is
/// measured against includes what the scene makes in full; loading the next scene
/// mid-generation would leave the generation's memory to rise into the script's samples.
#[test]
fn the_soak_warm_up_waits_for_a_scenes_background_work() {
    if !harness::gpu_or_skip("soak_warm_up") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut app = harness::headless_app_with(SandboxConfig::default(), false, |app| {
        app.insert_resource(ProbeWork(0))
            .add_systems(Update, probe_work);
    });
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, UVec2::new(160, 90));
    // Work that outlasts the warm-up's frames is waited for, however long it takes here.
    app.world_mut().resource_mut::<ProbeWork>().0 = 3 * WARM_UP_FRAMES;
    let frames = show_until_settled(&mut app, "empty").unwrap();
    assert!(frames > 3 * WARM_UP_FRAMES, "{frames}");
    assert!(app.world().resource::<Busy>().0.is_empty());
    // And a scene's own generation (the caves', chapter 5; else the terrain's).
    if let Some(scene) = ["caves", "terrain"]
        .into_iter()
        .find(|s| app.world().resource::<Registry>().scene(s).is_some())
    {
        let frames = show_until_settled(&mut app, scene).unwrap();
        println!("warm-up: scene {scene} settled after {frames} frames");
        assert!(frames >= WARM_UP_FRAMES);
        assert!(
            app.world().resource::<Busy>().0.is_empty(),
            "background work still running after the warm-up of {scene}: {:?}",
            app.world().resource::<Busy>().0
        );
    }
    // An unknown scene is an error, not a panic or an endless wait.
    let e = show_until_settled(&mut app, "no-such-scene").unwrap_err();
    assert!(e.contains("no-such-scene"), "{e}");
}

/// Painting frames (the lighting pass on) add nothing to either world: no entities, images
/// or meshes, and no wgpu objects (the resident memory printed beside). Only with chapter 7,
/// whose modes paint (without it the test does not exist, rather than passing silently).
#[cfg(feature = "deferred")]
#[test]
fn painting_frames_add_no_entities_or_assets_in_either_world() {
    if !harness::gpu_or_skip("soak_counts") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut app = harness::headless_app_with(SandboxConfig::default(), false, |_| {});
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, UVec2::new(160, 90));
    apply_assignment(app.world_mut(), "deferred.mode=phong").unwrap();
    let wgpu_counts = |app: &App| {
        let render = app.get_sub_app(bevy::render::RenderApp).unwrap().world();
        let instance = render.resource::<bevy::render::renderer::RenderInstance>();
        instance.0.generate_report().map(|r| {
            let h = r.hub_report();
            [
                ("buffers", h.buffers.num_kept_from_user),
                ("textures", h.textures.num_kept_from_user),
                ("views", h.texture_views.num_kept_from_user),
                ("bind groups", h.bind_groups.num_kept_from_user),
                ("render pipelines", h.render_pipelines.num_kept_from_user),
                ("compute pipelines", h.compute_pipelines.num_kept_from_user),
                ("shader modules", h.shader_modules.num_kept_from_user),
                ("query sets", h.query_sets.num_kept_from_user),
                ("samplers", h.samplers.num_kept_from_user),
            ]
        })
    };
    let counts = |app: &App| {
        let w = app.world();
        let render = app.get_sub_app(bevy::render::RenderApp).unwrap().world();
        (
            w.entities().count_spawned(),
            render.entities().count_spawned(),
            w.resource::<Assets<Image>>().len(),
            w.resource::<Assets<Mesh>>().len(),
        )
    };
    for _ in 0..20 {
        capture::step(&mut app).unwrap();
    }
    let (before, rss_before, gpu_before) = (counts(&app), rss_mib(), wgpu_counts(&app));
    for _ in 0..100 {
        capture::step(&mut app).unwrap();
    }
    let (after, rss_after, gpu_after) = (counts(&app), rss_mib(), wgpu_counts(&app));
    println!("wgpu objects held: {gpu_before:?} -> {gpu_after:?}");
    println!(
        "painting 100 frames: (main entities, render entities, images, meshes) {before:?} -> {after:?}; resident {rss_before:.0} -> {rss_after:.0} MiB"
    );
    assert_eq!(before, after);
    let (Some(gpu_before), Some(gpu_after)) = (gpu_before, gpu_after) else {
        panic!("wgpu gave no report of the objects it holds");
    };
    assert_eq!(gpu_before, gpu_after, "wgpu objects held before and after");
}
