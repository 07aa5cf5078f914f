//! The soak: every chapter together, headless, for `SANDBOX_SOAK_FRAMES` frames (500 by
//! default, so every CI run has it; 10000 for the long soak) driven by a seeded script
//! (`SANDBOX_SOAK_SEED`): random spawns and deletes, parameter changes near their defaults and
//! within their ranges, chapter switches, scene loads and splashes. It asserts that the
//! renderer never stops and no pipeline fails to build; it prints the resident memory every
//! `SANDBOX_SOAK_EVERY` frames (100), and with `SANDBOX_SOAK_ASSERT_RSS=1` asserts that it
//! stays flat after the warm-up (it does not yet: see the test's note).
//! `SANDBOX_SOAK_ACTIONS` narrows the script to some of `scene,spawn,delete,switch,splash,param`
//! (all by default; `none` for frames alone), to find which action a leak follows.

use crate::harness::{self, Rng};
use bevy::prelude::*;
use graphics_sandbox::sandbox::capture;
use graphics_sandbox::sandbox::params::{ParamKind, ParamValue};
use graphics_sandbox::sandbox::scene::load_scene;
use graphics_sandbox::sandbox::spawn::{Spawned, spawn_at};
use graphics_sandbox::sandbox::{Registry, SandboxConfig, Splash, apply_assignment};

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Resident memory in MiB (Linux; 0 elsewhere).
fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(0.0, |pages| pages * 4096.0 / (1024.0 * 1024.0))
}

/// A value near the default and within the range: integers from half to twice the default,
/// numbers within a tenth of the range of it, any choice, any colour, either bool.
fn nearby(rng: &mut Rng, kind: &ParamKind, default: &ParamValue) -> String {
    match (kind, default) {
        (ParamKind::Int { min, max }, ParamValue::Int(d)) => {
            let v = (*d as f64 * (0.5 + 1.5 * rng.unit())).round() as i64;
            v.clamp(*min, *max).to_string()
        }
        (ParamKind::Float { min, max }, ParamValue::Float(d)) => {
            let v = d + (rng.unit() * 2.0 - 1.0) * 0.1 * (max - min);
            format!("{}", v.clamp(*min, *max) as f32)
        }
        (ParamKind::Choice(names), _) => names[rng.below(names.len())].to_lowercase(),
        (ParamKind::Color, _) => format!("#{:06x}", rng.next() & 0xff_ffff),
        _ => (rng.below(2) == 0).to_string(),
    }
}

#[test]
fn soak_every_chapter_with_random_spawns_parameters_switches_and_scenes() {
    if !harness::gpu_or_skip("soak") {
        return;
    }
    let _g = harness::gpu_lock();
    let frames = env("SANDBOX_SOAK_FRAMES", 500);
    let every = env("SANDBOX_SOAK_EVERY", 100).max(1);
    let mut rng = Rng::new(env("SANDBOX_SOAK_SEED", 0x50a_c0de));
    let mut app = harness::headless_app_with(SandboxConfig::default(), false, |_| {});
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, UVec2::new(160, 90));
    let (scenes, spawnables, chapters, params) = {
        let r = app.world().resource::<Registry>();
        let params: Vec<(String, ParamKind, ParamValue)> = r
            .groups
            .iter()
            .flat_map(|g| {
                g.param_names().into_iter().filter_map(move |name| {
                    let (_, spec) = g.param(name)?;
                    Some((
                        format!("{}.{}", g.id, name),
                        spec.kind.clone(),
                        spec.default.clone(),
                    ))
                })
            })
            .collect();
        (
            r.scene_names()
                .into_iter()
                .map(String::from)
                .collect::<Vec<_>>(),
            r.spawnables
                .iter()
                .map(|s| s.id.to_string())
                .collect::<Vec<_>>(),
            r.groups
                .iter()
                .filter(|g| g.toggleable)
                .map(|g| g.id)
                .collect::<Vec<_>>(),
            params,
        )
    };
    let actions = std::env::var("SANDBOX_SOAK_ACTIONS")
        .unwrap_or_else(|_| "scene,spawn,delete,switch,splash,param".into());
    let allowed = |a: &str| actions.split(',').any(|x| x.trim() == a);
    let mut curve: Vec<(u64, f64)> = Vec::new();
    let (mut spawned, mut deleted, mut set, mut switched, mut loaded, mut splashes) =
        (0, 0, 0, 0, 0, 0);
    for frame in 0..frames {
        if frame % 100 == 50 && allowed("scene") {
            let name = &scenes[rng.below(scenes.len())];
            if load_scene(app.world_mut(), name).is_ok() {
                loaded += 1;
                println!("soak: frame {frame}: scene {name}, {:.0} MiB", rss_mib());
            }
        } else if frame % 4 == 0 {
            let world = app.world_mut();
            let kind = rng.below(6);
            let names = ["spawn", "delete", "switch", "splash", "param", "param"];
            match kind {
                _ if !allowed(names[kind]) => {}
                0 => {
                    let id = &spawnables[rng.below(spawnables.len())];
                    let at = Vec3::new(
                        rng.unit() as f32 * 16.0 - 8.0,
                        0.0,
                        rng.unit() as f32 * 16.0 - 8.0,
                    );
                    spawned += usize::from(spawn_at(world, id, at).is_ok());
                }
                1 => {
                    let mut q = world.query_filtered::<Entity, With<Spawned>>();
                    let all: Vec<Entity> = q.iter(world).collect();
                    if !all.is_empty() {
                        world.entity_mut(all[rng.below(all.len())]).despawn();
                        deleted += 1;
                    }
                }
                2 if frame % 40 == 0 => {
                    let id = chapters[rng.below(chapters.len())];
                    let mut r = world.resource_mut::<Registry>();
                    let on = r.is_enabled(id);
                    r.set_enabled(id, !on);
                    switched += 1;
                }
                3 => {
                    world.write_message(Splash {
                        at: Vec3::new(
                            rng.unit() as f32 * 8.0 - 4.0,
                            0.0,
                            rng.unit() as f32 * 8.0 - 4.0,
                        ),
                        radius: 0.5 + rng.unit() as f32,
                        height: 0.3,
                    });
                    splashes += 1;
                }
                _ => {
                    let (name, kind, default) = &params[rng.below(params.len())];
                    let value = nearby(&mut rng, kind, default);
                    if apply_assignment(world, &format!("{name}={value}")).is_ok() {
                        set += 1;
                    }
                }
            }
        }
        if let Err(e) = capture::step(&mut app) {
            panic!("frame {frame}: {e}");
        }
        if frame % every == 0 || frame + 1 == frames {
            curve.push((frame, rss_mib()));
        }
    }
    let errors = capture::pipeline_errors(&app);
    println!(
        "soak: {frames} frames; {spawned} spawns, {deleted} deletes, {set} parameter changes, {switched} chapter switches, {loaded} scene loads, {splashes} splashes; RSS MiB by frame: {}",
        curve
            .iter()
            .map(|(f, m)| format!("{f}: {m:.0}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    assert!(errors.is_empty(), "pipelines failed: {errors:?}");
    // Flat after the warm-up (the first fifth): the peak afterwards within a quarter of it
    // (and 64 MiB, for the allocator's slack). Not yet asserted by default: resident memory
    // grows by about 3 MB a frame while the lighting pass paints (found by this soak, still
    // open, see the README's Limits); SANDBOX_SOAK_ASSERT_RSS=1 asserts it.
    if std::env::var("SANDBOX_SOAK_ASSERT_RSS").as_deref() != Ok("1") {
        return;
    }
    let warm = curve[curve.len() / 5].1;
    let peak = curve[curve.len() / 5..]
        .iter()
        .map(|c| c.1)
        .fold(0.0, f64::max);
    assert!(
        peak <= warm * 1.25 + 64.0,
        "resident memory grew from {warm:.0} MiB after the warm-up to {peak:.0} MiB"
    );
}

/// Narrowing the leak the soak found (resident memory grows by some 3 MB a frame, whatever the
/// image size, while the lighting pass paints): neither world grows in entities, images or
/// meshes meanwhile, so what grows is below the ECS. Prints the resident memory and the wgpu
/// objects the application holds (which stay the same too) beside.
#[test]
fn painting_frames_add_no_entities_or_assets_in_either_world() {
    if !harness::gpu_or_skip("soak_counts") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut app = harness::headless_app_with(SandboxConfig::default(), false, |_| {});
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, UVec2::new(160, 90));
    if apply_assignment(app.world_mut(), "deferred.mode=phong").is_err() {
        println!("painting_frames: skipped: chapter 7 is not compiled in");
        return;
    }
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
}
